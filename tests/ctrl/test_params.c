/*
 * The parameter table (include/seamctl/ctrl_params.def) against the code
 * that follows from it: sc_ctrl_params_default() gives every row's default
 * (the same bits), the default lies in the row's range, sc_ctrl_params_check()
 * accepts each row's minimum and maximum and refuses the next value outside
 * (naming the key), and the configuration reader does the same for the text
 * of a file. The wire limits the table names are what the frames carry,
 * and docs/controller.md's key table gives the C code's numbers
 * (scripts/gen_params.py --check compares the generated text with the
 * table: the fields in controller.h, docs/controller.md, config/vgroove.conf;
 * test_config.c reads config/vgroove.conf back as the C defaults).
 */
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "seamctl/controller.h"
#include "seamctl/kvconf.h"

enum { K_U32, K_REAL, K_SIGN, K_BOOL };

typedef struct {
    const char *name;
    int kind;
    size_t offset;
    sc_real def, min, max;        /* K_REAL: as the C code sees them */
    double def_d, min_d, max_d;   /* as the configuration reader sees them */
} row;

static const row rows[] = {
#define SC_PARAM_U32(name, unit, def, min, max, doc)                                                               \
    {#name, K_U32, offsetof(sc_ctrl_params, name), (sc_real)(def), (sc_real)(min), (sc_real)(max), (double)(def), \
     (double)(min), (double)(max)},
#define SC_PARAM_REAL(name, unit, def, min, max, doc)                                                               \
    {#name, K_REAL, offsetof(sc_ctrl_params, name), (sc_real)(def), (sc_real)(min), (sc_real)(max), (double)(def), \
     (double)(min), (double)(max)},
#define SC_PARAM_SIGN(name, def, doc) {#name, K_SIGN, offsetof(sc_ctrl_params, name), 0, 0, 0, (double)(def), -1, 1},
#define SC_PARAM_BOOL(name, def, doc) {#name, K_BOOL, offsetof(sc_ctrl_params, name), 0, 0, 0, (double)(def), 0, 1},
#include "seamctl/ctrl_params.def"
};
#define N_ROWS (sizeof rows / sizeof rows[0])

static const row *find(const char *name)
{
    unsigned i;
    for (i = 0; i < N_ROWS; ++i) {
        if (strcmp(rows[i].name, name) == 0) {
            return &rows[i];
        }
    }
    fail_msg("no row %s", name);
    return NULL;
}

static sc_real *real_at(sc_ctrl_params *p, const row *r)
{
    return (sc_real *)(void *)((char *)p + r->offset);
}

static uint32_t *u32_at(sc_ctrl_params *p, const row *r)
{
    return (uint32_t *)(void *)((char *)p + r->offset);
}

static int *int_at(sc_ctrl_params *p, const row *r)
{
    return (int *)(void *)((char *)p + r->offset);
}

static sc_real next_real(sc_real x, int up)
{
#if SC_REAL_IS_FLOAT
    return nextafterf(x, up ? INFINITY : -INFINITY);
#else
    return nextafter(x, up ? INFINITY : -INFINITY);
#endif
}

/* The partners of the cross-parameter checks (params.c), each at its most
 * permissive end of the table: gain x period <= 1, contact_off_n <
 * contact_on_n, force_setpoint_n <= force_max_n, retract_speed_mps <=
 * speed_max_mps. */
static const struct {
    const char *name;
    int at_max;
} relax[] = {{"period_us", 0},     {"contact_on_n", 1},     {"contact_off_n", 0},     {"force_max_n", 1},
             {"force_setpoint_n", 0}, {"speed_max_mps", 1}, {"retract_speed_mps", 0}};
#define N_RELAX (sizeof relax / sizeof relax[0])

/* Defaults with every partner relaxed except the key under test: then only
 * that key's own range decides. */
static void relaxed(sc_ctrl_params *p, const char *key)
{
    unsigned i;
    sc_ctrl_params_default(p);
    for (i = 0; i < N_RELAX; ++i) {
        const row *r = find(relax[i].name);
        if (strcmp(key, r->name) == 0) {
            continue;
        }
        if (r->kind == K_U32) {
            *u32_at(p, r) = (uint32_t)(relax[i].at_max ? r->max_d : r->min_d);
        } else {
            *real_at(p, r) = relax[i].at_max ? r->max : r->min;
        }
    }
}

/* The one extreme of the table no consistent set of keys reaches:
 * contact_off_n < contact_on_n <= contact_on_n's maximum (300 N). */
static int unreachable(const row *r, int at_max)
{
    return at_max && strcmp(r->name, "contact_off_n") == 0;
}

static void expect_verdict(const sc_ctrl_params *p, const row *r, int ok, const char *what)
{
    const char *field = NULL;
    const sc_status st = sc_ctrl_params_check(p, &field);
    if (ok && st != SC_OK) {
        fail_msg("%s %s: refused (%s, field %s)", r->name, what, sc_status_name(st), field ? field : "-");
    }
    if (!ok && (st != SC_ERR_BAD_CONFIG || field == NULL || strcmp(field, r->name) != 0)) {
        fail_msg("%s %s: not refused by name (%s, field %s)", r->name, what, sc_status_name(st),
                 field ? field : "-");
    }
}

static void test_defaults_are_the_table(void **state)
{
    sc_ctrl_params p, want;
    unsigned i;
    (void)state;
    sc_ctrl_params_default(&p);
    memset(&want, 0, sizeof want);
    for (i = 0; i < N_ROWS; ++i) {
        const row *r = &rows[i];
        switch (r->kind) {
        case K_U32:
            *u32_at(&want, r) = (uint32_t)r->def_d;
            assert_true(r->def_d >= r->min_d && r->def_d <= r->max_d);
            break;
        case K_REAL:
            *real_at(&want, r) = r->def;
            assert_true(r->def >= r->min && r->def <= r->max);
            assert_true(r->def_d >= r->min_d && r->def_d <= r->max_d);
            break;
        default:
            *int_at(&want, r) = (int)r->def_d;
            break;
        }
    }
    /* every byte: the rows above, the point key zero and not given, padding zero */
    assert_memory_equal(&p, &want, sizeof p);
    assert_int_equal(sc_ctrl_params_check(&p, NULL), SC_OK);
}

static void test_check_accepts_the_range_and_refuses_outside(void **state)
{
    sc_ctrl_params p;
    unsigned i, n_unreachable = 0;
    (void)state;
    for (i = 0; i < N_ROWS; ++i) {
        const row *r = &rows[i];
        int at_max;
        for (at_max = 0; at_max <= 1; ++at_max) {
            const char *end = at_max ? "max" : "min";
            relaxed(&p, r->name);
            if (r->kind == K_REAL) {
                const sc_real edge = at_max ? r->max : r->min;
                *real_at(&p, r) = edge;
                if (unreachable(r, at_max)) {
                    expect_verdict(&p, r, 0, "at its unreachable max");
                    ++n_unreachable;
                } else {
                    expect_verdict(&p, r, 1, end);
                }
                *real_at(&p, r) = next_real(edge, at_max);
                expect_verdict(&p, r, 0, at_max ? "just above max" : "just below min");
                *real_at(&p, r) = (sc_real)NAN;
                expect_verdict(&p, r, 0, "NaN");
            } else if (r->kind == K_U32) {
                const uint32_t edge = (uint32_t)(at_max ? r->max_d : r->min_d);
                *u32_at(&p, r) = edge;
                expect_verdict(&p, r, 1, end);
                if (at_max || edge > 0u) {
                    *u32_at(&p, r) = at_max ? edge + 1u : edge - 1u;
                    expect_verdict(&p, r, 0, at_max ? "max + 1" : "min - 1");
                }
            } else {
                *int_at(&p, r) = at_max ? 1 : (r->kind == K_SIGN ? -1 : 0);
                expect_verdict(&p, r, 1, end);
                *int_at(&p, r) = at_max ? 2 : (r->kind == K_SIGN ? 0 : -1);
                expect_verdict(&p, r, 0, "outside");
            }
        }
    }
    assert_int_equal(n_unreachable, 1u);
}

static void test_point_key(void **state)
{
    sc_ctrl_params p;
    const char *field = NULL;
    (void)state;
    sc_ctrl_params_default(&p);
    p.tool_point_override = 1;
    p.tool_point_flange[2] = (sc_real)2;
    assert_int_equal(sc_ctrl_params_check(&p, &field), SC_OK);
    p.tool_point_flange[2] = next_real((sc_real)2, 1);
    assert_int_equal(sc_ctrl_params_check(&p, &field), SC_ERR_BAD_CONFIG);
    assert_string_equal(field, "tool_point_m");
    p.tool_point_flange[2] = (sc_real)0.1;
    p.tool_point_override = 2;
    assert_int_equal(sc_ctrl_params_check(&p, &field), SC_ERR_BAD_CONFIG);
    assert_string_equal(field, "tool_point_m");
}

/* The configuration reader: KEY = the table's min and max read back as the
 * C code's value; the next double outside is refused naming key and line. */
static sc_kv KV;

/* A file with KEY = v and the relaxed partners (as relaxed()) */
static sc_status read_text(const row *r, double v, sc_ctrl_params *out)
{
    static char text[4096];
    char tool[SC_CTRL_PATH_MAX];
    size_t n = 0;
    unsigned i;
    n += (size_t)snprintf(text + n, sizeof text - n, "tool = x.tool\n%s = %.17g\n", r->name, v);
    for (i = 0; i < N_RELAX; ++i) {
        const row *o = find(relax[i].name);
        if (o != r) {
            n += (size_t)snprintf(text + n, sizeof text - n, "%s = %.17g\n", o->name,
                                  relax[i].at_max ? o->max_d : o->min_d);
        }
    }
    assert_true(n < sizeof text);
    sc_kv_init(&KV, "t.conf");
    assert_int_equal(sc_kv_parse(&KV, text), SC_OK);
    return sc_ctrl_config_from_kv(&KV, out, tool);
}

static void test_reader_accepts_the_range_and_refuses_outside(void **state)
{
    sc_ctrl_params p;
    unsigned i;
    (void)state;
    for (i = 0; i < N_ROWS; ++i) {
        const row *r = &rows[i];
        int at_max;
        if (r->kind != K_REAL && r->kind != K_U32) {
            continue;
        }
        for (at_max = 0; at_max <= 1; ++at_max) {
            const double edge = at_max ? r->max_d : r->min_d;
            /* the next double outside (below 0: the first normal one, kvconf refuses subnormals as such) */
            const double out = (r->kind != K_REAL) ? (at_max ? edge + 1.0 : edge - 1.0)
                               : (edge == 0.0)     ? -DBL_MIN
                                                   : nextafter(edge, at_max ? INFINITY : -INFINITY);
            if (!unreachable(r, at_max)) {
                if (read_text(r, edge, &p) != SC_OK) {
                    fail_msg("%s = %.17g refused: %s", r->name, edge, sc_kv_message(&KV));
                }
                if (r->kind == K_REAL) {
                    assert_true(*real_at(&p, r) == (at_max ? r->max : r->min));
                } else {
                    assert_true(*u32_at(&p, r) == (uint32_t)edge);
                }
            }
            if (r->kind == K_U32 && !at_max && edge == 0.0) {
                continue; /* -1 is no uint32_t: kvconf's integer range, not the table's */
            }
            if (read_text(r, out, &p) != SC_ERR_BAD_CONFIG || strstr(sc_kv_message(&KV), r->name) == NULL ||
                strstr(sc_kv_message(&KV), "t.conf:2") == NULL || strstr(sc_kv_message(&KV), "is outside") == NULL) {
                /* refused by the reader's own range, not only by the check after it */
                fail_msg("%s = %.17g not refused by key, line and range: %s", r->name, out, sc_kv_message(&KV));
            }
        }
    }
}

/* The limits the table takes from the wire are what the frames carry: a
 * frame with the value encodes, one resolution step more does not. The
 * joint speed cap is the command's safe maximum, one step inside: the cap
 * plus the one step of rounding the command stage may add still encodes,
 * two steps more do not. */
static void test_wire_limits_are_the_frames(void **state)
{
    sc_can_frame f;
    sc_proto_joint_cmd jc;
    sc_proto_task_config tc;
    sc_proto_task_force tf;
    unsigned i;
    (void)state;
    memset(&jc, 0, sizeof jc);
    for (i = 0; i < 6u; ++i) {
        jc.qd_radps[i] = find("joint_speed_max_radps")->max;
    }
    assert_int_equal(sc_proto_encode_joint_cmd(&jc, 0u, &f), SC_OK);
    jc.qd_radps[0] = find("joint_speed_max_radps")->max + (sc_real)SC_PROTO_JOINT_CMD_QD_RES;
    assert_int_equal(sc_proto_encode_joint_cmd(&jc, 0u, &f), SC_OK);
    jc.qd_radps[0] = find("joint_speed_max_radps")->max + (sc_real)2 * (sc_real)SC_PROTO_JOINT_CMD_QD_RES;
    assert_int_equal(sc_proto_encode_joint_cmd(&jc, 0u, &f), SC_ERR_RANGE);

    memset(&tc, 0, sizeof tc);
    tc.model = 1u;
    tc.vertices = 1u;
    tc.approach_dir_base[2] = (sc_real)-1;
    tc.force_max_n = find("force_max_n")->max;
    tc.travel_max_m = find("travel_max_m")->max;
    assert_int_equal(sc_proto_encode_task_config(&tc, 0u, &f), SC_OK);
    tc.force_max_n = find("force_max_n")->max + (sc_real)SC_PROTO_TASK_CONFIG_FORCE_MAX_RES;
    assert_int_equal(sc_proto_encode_task_config(&tc, 0u, &f), SC_ERR_RANGE);
    tc.force_max_n = find("force_max_n")->max;
    tc.travel_max_m = find("travel_max_m")->max + (sc_real)SC_PROTO_TASK_CONFIG_TRAVEL_MAX_RES;
    assert_int_equal(sc_proto_encode_task_config(&tc, 0u, &f), SC_ERR_RANGE);

    memset(&tf, 0, sizeof tf);
    for (i = 0; i < SC_PROTO_SLOTS; ++i) {
        tf.force_n[i] = find("force_setpoint_n")->max;
    }
    assert_int_equal(sc_proto_encode_task_force(&tf, 0u, &f), SC_OK);
    tf.force_n[0] = find("force_setpoint_n")->max + (sc_real)SC_PROTO_TASK_FORCE_F_RES;
    assert_int_equal(sc_proto_encode_task_force(&tf, 0u, &f), SC_ERR_RANGE);
}

/* docs/controller.md's key table (written by scripts/gen_params.py) says
 * what the C code does: each numeric key's default and range, as numbers. */
static double doc_number(const char *text, size_t len, const char *key)
{
    char buf[64], *end = NULL;
    double v;
    if (len == 2u && strncmp(text, "pi", 2u) == 0) {
        return acos(-1.0);
    }
    assert_true(len > 0u && len < sizeof buf);
    memcpy(buf, text, len);
    buf[len] = '\0';
    v = strtod(buf, &end);
    if (end != buf + len) {
        fail_msg("docs/controller.md: %s: '%s' is no number", key, buf);
    }
    return v;
}

static void test_docs_table_is_the_c_code(void **state)
{
    static char doc[262144];
    FILE *f = fopen("docs/controller.md", "r");
    size_t n;
    unsigned i;
    (void)state;
    assert_non_null(f);
    n = fread(doc, 1u, sizeof doc - 1u, f);
    fclose(f);
    assert_true(n < sizeof doc - 1u); /* the whole page, not a truncated one */
    doc[n] = '\0';
    for (i = 0; i < N_ROWS; ++i) {
        const row *r = &rows[i];
        char head[96];
        const char *line, *cell[5];
        unsigned c;
        if (r->kind != K_REAL && r->kind != K_U32) {
            continue;
        }
        (void)snprintf(head, sizeof head, "\n| `%s` | ", r->name);
        line = strstr(doc, head);
        if (line == NULL) {
            fail_msg("docs/controller.md has no row for %s", r->name);
        }
        /* cells: key, unit, default, range, meaning */
        cell[0] = line + 3;
        for (c = 1; c < 5u; ++c) {
            cell[c] = strstr(cell[c - 1], " | ");
            assert_non_null(cell[c]);
            cell[c] += 3;
        }
        {
            const char *dots = strstr(cell[3], "..");
            assert_true(dots != NULL && dots < cell[4]);
            assert_true(doc_number(cell[2], (size_t)(cell[3] - 3 - cell[2]), r->name) == r->def_d);
            assert_true(doc_number(cell[3], (size_t)(dots - cell[3]), r->name) == r->min_d);
            assert_true(doc_number(dots + 2, (size_t)(cell[4] - 3 - (dots + 2)), r->name) == r->max_d);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_are_the_table),
        cmocka_unit_test(test_check_accepts_the_range_and_refuses_outside),
        cmocka_unit_test(test_point_key),
        cmocka_unit_test(test_reader_accepts_the_range_and_refuses_outside),
        cmocka_unit_test(test_wire_limits_are_the_frames),
        cmocka_unit_test(test_docs_table_is_the_c_code),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
