/*
 * The controller's parameters: the defaults and the checks of
 * include/seamctl/ctrl_params.def (one row per key), plus the checks of one
 * key against another, which the table cannot express. Portable like the
 * step: no OS, no heap, <string.h> (memset) only. The table's units and doc
 * strings are not expanded here, so they do not reach the firmware image.
 */
#include <string.h>
#include "seamctl/controller.h"
#include "ctrl_math.h"

void sc_ctrl_params_default(sc_ctrl_params *p)
{
    if (p == NULL) {
        return;
    }
    memset(p, 0, sizeof *p);
#define SC_PARAM_U32(name, unit, def, min, max, doc) p->name = (uint32_t)(def);
#define SC_PARAM_REAL(name, unit, def, min, max, doc) p->name = (sc_real)(def);
#define SC_PARAM_SIGN(name, def, doc) p->name = (def);
#define SC_PARAM_BOOL(name, def, doc) p->name = (def);
#include "seamctl/ctrl_params.def"
    /* POINT rows: zero and not given (memset) */
}

/* lo <= x <= hi, false for NaN */
static int in_range(sc_real x, sc_real lo, sc_real hi)
{
    return x >= lo && x <= hi;
}

/* lo <= x <= hi (a function, so that lo = 0 is no always-true comparison) */
static int in_range_u32(uint32_t x, uint32_t lo, uint32_t hi)
{
    return x >= lo && x <= hi;
}

#define REQUIRE(cond, name)           \
    do {                              \
        if (!(cond)) {                \
            if (field != NULL) {      \
                *field = (name);      \
            }                         \
            return SC_ERR_BAD_CONFIG; \
        }                             \
    } while (0)

sc_status sc_ctrl_params_check(const sc_ctrl_params *p, const char **field)
{
    sc_real t;
    if (field != NULL) {
        *field = NULL;
    }
    if (p == NULL) {
        return SC_ERR_NULL_ARG;
    }
    /* every key in its own range, in the table's order */
#define SC_PARAM_U32(name, unit, def, min, max, doc) \
    REQUIRE(in_range_u32(p->name, (uint32_t)(min), (uint32_t)(max)), #name);
#define SC_PARAM_REAL(name, unit, def, min, max, doc) \
    REQUIRE(in_range(p->name, (sc_real)(min), (sc_real)(max)), #name);
#define SC_PARAM_SIGN(name, def, doc) REQUIRE(p->name == 1 || p->name == -1, #name);
#define SC_PARAM_BOOL(name, def, doc) REQUIRE(p->name == 0 || p->name == 1, #name);
#define SC_PARAM_POINT(name, flag, key, unit, norm_max, doc)                                                   \
    REQUIRE((p->flag == 0 || p->flag == 1) && cm_finite(p->name, 3u) && sc_v3_norm(p->name) <= (sc_real)(norm_max), \
            #key);
#include "seamctl/ctrl_params.def"

    /* one key against another (docs/controller.md, section 6) */
    t = (sc_real)p->period_us * (sc_real)1e-6;
    REQUIRE(p->contact_off_n < p->contact_on_n, "contact_off_n");
    REQUIRE(p->normal_gain_vel_per_s * t <= CM_ONE, "normal_gain_vel_per_s");
    REQUIRE(p->normal_gain_force_per_s * t <= CM_ONE, "normal_gain_force_per_s");
    REQUIRE(p->normal_gain_multi_per_s * t <= CM_ONE, "normal_gain_multi_per_s");
    REQUIRE(p->distance_gain_per_s * t <= CM_ONE, "distance_gain_per_s");
    REQUIRE(p->force_setpoint_n <= p->force_max_n, "force_setpoint_n");
    REQUIRE(p->retract_speed_mps <= p->speed_max_mps, "retract_speed_mps");
    return SC_OK;
}
