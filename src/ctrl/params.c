/*
 * The controller's parameters: the defaults and the checks of
 * include/seamctl/ctrl_params.def (one row per key), plus the checks of one
 * key against another, which the table cannot express. Portable like the
 * step: no OS, no heap, <string.h> (memcpy) only. The table's units and doc
 * strings are not expanded here, so they do not reach the firmware image.
 * Every name here is param_* / PARAM_* (the step may be built as one unit).
 */
#include <stddef.h>
#include <string.h>
#include "ctrl_internal.h"
#include "ctrl_math.h"

/* The defaults, as one constant (padding and the POINT rows zero, the key not given). */
static const sc_ctrl_params param_defaults = {
#define SC_PARAM_U32(name, unit, def, min, max, doc) .name = (uint32_t)(def),
#define SC_PARAM_REAL(name, unit, def, min, max, doc) .name = (sc_real)(def),
#define SC_PARAM_SIGN(name, def, doc) .name = (def),
#define SC_PARAM_BOOL(name, def, doc) .name = (def),
#include "seamctl/ctrl_params.def"
};

void sc_ctrl_params_default(sc_ctrl_params *p)
{
    if (p != NULL) {
        memcpy(p, &param_defaults, sizeof *p);
    }
}

/* The per-key ranges, one row per key in the table's order: data rather
 * than code, which is what keeps the check small in flash. */
enum { PARAM_U32, PARAM_REAL, PARAM_SIGN, PARAM_BOOL, PARAM_POINT };

typedef union {
    uint32_t u;
    sc_real r;
} param_bound;

typedef struct {
    const char *name;       /* the key */
    uint16_t offset;        /* of the field in sc_ctrl_params */
    uint16_t kind_flag;     /* PARAM_* << 12 | the offset of PARAM_POINT's int (16 bytes a row, not 20) */
    param_bound min, max;   /* PARAM_U32: .u; PARAM_REAL: .r; PARAM_POINT: max.r bounds the norm */
} param_row;
#define PARAM_KF(kind, flag) ((uint16_t)((unsigned)(kind) << 12 | (unsigned)(flag)))
/* every offset fits in kind_flag's 12 bits */
typedef char param_offsets_fit[sizeof(sc_ctrl_params) <= 0xFFFu ? 1 : -1];

#define PARAM_OFF(name) ((uint16_t)offsetof(sc_ctrl_params, name))
static const param_row param_rows[] = {
#define SC_PARAM_U32(name, unit, def, min, max, doc) \
    {#name, PARAM_OFF(name), PARAM_KF(PARAM_U32, 0u), {.u = (uint32_t)(min)}, {.u = (uint32_t)(max)}},
#define SC_PARAM_REAL(name, unit, def, min, max, doc) \
    {#name, PARAM_OFF(name), PARAM_KF(PARAM_REAL, 0u), {.r = (sc_real)(min)}, {.r = (sc_real)(max)}},
#define SC_PARAM_SIGN(name, def, doc) {#name, PARAM_OFF(name), PARAM_KF(PARAM_SIGN, 0u), {.u = 0u}, {.u = 0u}},
#define SC_PARAM_BOOL(name, def, doc) {#name, PARAM_OFF(name), PARAM_KF(PARAM_BOOL, 0u), {.u = 0u}, {.u = 0u}},
#define SC_PARAM_POINT(name, flag, key, unit, norm_max, doc) \
    {#key, PARAM_OFF(name), PARAM_KF(PARAM_POINT, PARAM_OFF(flag)), {.u = 0u}, {.r = (sc_real)(norm_max)}},
#include "seamctl/ctrl_params.def"
};
#undef PARAM_OFF

/* the row's own range */
static int param_row_ok(const sc_ctrl_params *p, const param_row *r)
{
    const char *at = (const char *)p + r->offset;
    switch (r->kind_flag >> 12) {
    case PARAM_U32: {
        const uint32_t v = *(const uint32_t *)(const void *)at;
        return v >= r->min.u && v <= r->max.u;
    }
    case PARAM_REAL:
        return cm_in_range(*(const sc_real *)(const void *)at, r->min.r, r->max.r);
    case PARAM_SIGN:
        return *(const int *)(const void *)at == 1 || *(const int *)(const void *)at == -1;
    case PARAM_BOOL:
        return *(const int *)(const void *)at == 0 || *(const int *)(const void *)at == 1;
    default: {
        const sc_real *v = (const sc_real *)(const void *)at;
        const int given = *(const int *)(const void *)((const char *)p + (r->kind_flag & 0xFFFu));
        return (given == 0 || given == 1) && cm_finite(v, 3u) && sc_v3_norm(v) <= r->max.r;
    }
    }
}

sc_real sc_ctrl_force_bandwidth_max(const sc_ctrl_params *p)
{
    const sc_real lag = ((p->force_filter_hz > CM_ZERO) ? CM_ONE / ((sc_real)2 * SC_PI * p->force_filter_hz) : CM_ZERO) +
                        (sc_real)(1u + p->force_delay_cycles) * (sc_real)p->period_us * (sc_real)1e-6;
    return (sc_real)0.25 * SC_PI / lag;
}

CTRL_COLD sc_status sc_ctrl_params_check(const sc_ctrl_params *p, const char **field)
{
    sc_real t;
    unsigned i;
    if (field != NULL) {
        *field = NULL;
    }
    if (p == NULL) {
        return SC_ERR_NULL_ARG;
    }
    for (i = 0; i < sizeof param_rows / sizeof param_rows[0]; ++i) {
        CTRL_REQUIRE(param_row_ok(p, &param_rows[i]), param_rows[i].name);
    }

    /* one key against another (docs/controller.md, section 6) */
    t = (sc_real)p->period_us * (sc_real)1e-6;
    CTRL_REQUIRE(p->contact_off_n < p->contact_on_n, "contact_off_n");
    CTRL_REQUIRE(p->normal_gain_vel_per_s * t <= CM_ONE, "normal_gain_vel_per_s");
    CTRL_REQUIRE(p->normal_gain_force_per_s * t <= CM_ONE, "normal_gain_force_per_s");
    CTRL_REQUIRE(p->normal_gain_multi_per_s * t <= CM_ONE, "normal_gain_multi_per_s");
    CTRL_REQUIRE(p->normal_gain_rest_per_s * t <= CM_ONE, "normal_gain_rest_per_s");
    CTRL_REQUIRE(p->distance_gain_per_s * t <= CM_ONE, "distance_gain_per_s");
    CTRL_REQUIRE(p->force_setpoint_n <= p->force_max_n, "force_setpoint_n");
    CTRL_REQUIRE(p->retract_speed_mps <= p->speed_max_mps, "retract_speed_mps");

    return SC_OK;
}
