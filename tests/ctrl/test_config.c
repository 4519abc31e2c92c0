/*
 * Configuration and tool files of the controller: the simulator's tool
 * files read into the controller's tool (same keys, same frames), every key
 * of the controller configuration, and refusals that name the key and the
 * line. `test_config --check FILE` loads one configuration with its tool and
 * initialises a controller with it (make check-ctrl-configs runs it on each
 * file config/NAME.conf).
 */
#include <dirent.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "harness.h"
#include "seamctl/kvconf.h"

static sc_kv KV;

/* what a value read as double and stored as sc_real keeps */
#if SC_REAL_IS_FLOAT
#define EPS 1e-7
#else
#define EPS 1e-12
#endif

static sc_status parse_config(const char *name, const char *text, sc_ctrl_params *p, char *tool_path)
{
    sc_status st;
    sc_kv_init(&KV, name);
    st = sc_kv_parse(&KV, text);
    if (st == SC_OK) {
        st = sc_ctrl_config_from_kv(&KV, p, tool_path);
    }
    return st;
}

static void test_sim_tools_read(void **state)
{
    DIR *d = opendir("sim/tools");
    struct dirent *e;
    unsigned n = 0;
    (void)state;
    assert_non_null(d);
    while ((e = readdir(d)) != NULL) {
        char path[512];
        const size_t l = strlen(e->d_name);
        sc_ctrl_tool tool;
        const char *field = NULL;
        if (l < 6u || strcmp(e->d_name + l - 5u, ".tool") != 0) {
            continue;
        }
        (void)snprintf(path, sizeof path, "sim/tools/%s", e->d_name);
        h_load_tool(path, &tool);
        assert_int_equal(sc_ctrl_tool_check(&tool, &field), SC_OK);
        ++n;
    }
    closedir(d);
    assert_true(n >= 3u);
}

static void test_fork2_values(void **state)
{
    sc_ctrl_tool t;
    (void)state;
    h_load_tool("sim/tools/fork2.tool", &t);
    assert_int_equal(t.n_vertices, 2u);
    assert_true(fabs((double)t.vertex_radius_m - 0.003) < EPS);
    assert_true(fabs((double)t.mass_kg - 1.2) < EPS);
    assert_true(fabs((double)t.com_flange[2] - 0.065) < EPS);
    assert_true(fabs((double)t.vertex_flange[0][0] - 0.015) < EPS);
    assert_true(fabs((double)t.vertex_flange[1][0] + 0.015) < EPS);
    assert_true(fabs((double)t.vertex_flange[1][2] - 0.16) < EPS);
    assert_true(fabs((double)t.sensor_flange.origin[2] - 0.0375) < EPS);
    assert_true(fabs((double)t.sensor_flange.rot[0][0] - 1.0) < EPS);
    assert_true(fabs((double)t.tcp_flange.origin[2] - 0.16) < EPS);
}

static void test_tool_rpy_convention(void **state)
{
    /* R = Rz(yaw) Ry(pitch) Rx(roll): yaw 90 turns the sensor's x onto the flange's y */
    static const char text[] = "[tool]\nmass_kg = 1\ncom_m = 0 0 0.05\npoint_m = 0 0 0.1\n"
                               "[sensor]\norigin_m = 0 0 0.01\nrpy_deg = 0 0 90\n"
                               "[vertices]\ncount = 1\nradius_m = 0.002\nv0 = 0 0 0.1\n";
    sc_ctrl_tool t;
    (void)state;
    sc_kv_init(&KV, "t.tool");
    assert_int_equal(sc_kv_parse(&KV, text), SC_OK);
    assert_int_equal(sc_ctrl_tool_from_kv(&KV, &t), SC_OK);
    assert_true(fabs((double)t.sensor_flange.rot[1][0] - 1.0) < EPS); /* x axis -> flange y */
    assert_true(fabs((double)t.sensor_flange.rot[0][1] + 1.0) < EPS); /* y axis -> flange -x */
}

static void test_tool_refusals_name_key_and_line(void **state)
{
    static const char bad_radius[] = "[tool]\nmass_kg = 1\ncom_m = 0 0 0.05\npoint_m = 0 0 0.1\n"
                                     "[sensor]\norigin_m = 0 0 0.01\n"
                                     "[vertices]\ncount = 1\nradius_m = -0.002\nv0 = 0 0 0.1\n";
    static const char unknown[] = "[tool]\nmass_kg = 1\ncom_m = 0 0 0.05\npoint_m = 0 0 0.1\n"
                                  "[sensor]\norigin_m = 0 0 0.01\n"
                                  "[vertices]\ncount = 1\nradius_m = 0.002\nv0 = 0 0 0.1\nv1 = 0 0 0.2\n";
    sc_ctrl_tool t;
    (void)state;
    sc_kv_init(&KV, "bad.tool");
    assert_int_equal(sc_kv_parse(&KV, bad_radius), SC_OK);
    assert_int_equal(sc_ctrl_tool_from_kv(&KV, &t), SC_ERR_BAD_CONFIG);
    assert_non_null(strstr(sc_kv_message(&KV), "vertices.radius_m"));
    assert_non_null(strstr(sc_kv_message(&KV), "bad.tool:9"));
    sc_kv_init(&KV, "bad.tool");
    assert_int_equal(sc_kv_parse(&KV, unknown), SC_OK);
    assert_int_equal(sc_ctrl_tool_from_kv(&KV, &t), SC_ERR_BAD_CONFIG);
    assert_non_null(strstr(sc_kv_message(&KV), "vertices.v1"));
}

static void test_config_defaults(void **state)
{
    sc_ctrl_params p, def;
    char tool[SC_CTRL_PATH_MAX];
    (void)state;
    assert_int_equal(parse_config("config/x.conf", "tool = ../sim/tools/fork2.tool\n", &p, tool), SC_OK);
    assert_string_equal(tool, "config/../sim/tools/fork2.tool");
    sc_ctrl_params_default(&def);
    assert_memory_equal(&p, &def, sizeof p);
}

static void test_config_every_key(void **state)
{
    static const char text[] =
        "tool = /abs/x.tool\n"
        "period_us = 2000\nlate_us = 900\ntool_point_m = 0 0 0.1\nmetric_length_m = 0.05\ngravity_mps2 = 9.8\n"
        "ft_sign = -1\nforce_gain_mps_per_n = 0.0003\nforce_speed_max_mps = 0.01\nforce_setpoint_n = 4\n"
        "contact_on_n = 3\ncontact_off_n = 1\ncontact_lost_cycles = 30\nreapproach_travel_m = 0.02\n"
        "normal_gain_vel_per_s = 4\nnormal_gain_force_per_s = 1\nnormal_gain_multi_per_s = 0.5\n"
        "normal_speed_min_mps = 0.003\nnormal_force_rate_max_nps = 10\nnormal_speed_ratio_max = 0.3\n"
        "normal_deviation_max_rad = 0.4\n"
        "distance_gain_per_s = 3\ndistance_rate_max_mps = 0.01\ndls_damping = 0.02\nspeed_max_mps = 0.08\n"
        "rate_max_radps = 0.4\njoint_speed_max_radps = 0.8\njoint_margin_rad = 0.1\nforce_max_n = 60\n"
        "travel_max_m = 0.3\nspeed_fault_factor = 2\nstale_cycles = 3\nreject_window_cycles = 500\n"
        "reject_window_max = 2\ntask_timeout_ms = 750\ntask_timeout_retract = yes\ntask_counter_strict = yes\nlockstep = off\ntare_cycles = 100\n"
        "tare_speed_max_radps = 0.02\nretract_distance_m = 0.03\nretract_speed_mps = 0.02\n"
        "tracking_error_max_radps = 0.2\ntracking_cycles = 0\ncontact_on_cycles = 7\njoint_accel_max_radps2 = 3\n"
        "friction_coefficient = 0.3\nfriction_damping_n_s_m = 5e3\n";
    sc_ctrl_params p;
    char tool[SC_CTRL_PATH_MAX];
    (void)state;
    if (parse_config("config/x.conf", text, &p, tool) != SC_OK) {
        print_error("%s\n", sc_kv_message(&KV));
        fail();
    }
    assert_string_equal(tool, "/abs/x.tool");
    assert_int_equal(p.period_us, 2000u);
    assert_int_equal(p.late_us, 900u);
    assert_int_equal(p.tool_point_override, 1);
    assert_true(fabs((double)p.tool_point_flange[2] - 0.1) < EPS);
    assert_int_equal(p.ft_sign, -1);
    assert_true(fabs((double)p.normal_gain_multi_per_s - 0.5) < EPS);
    assert_true(fabs((double)p.normal_speed_ratio_max - 0.3) < EPS);
    assert_int_equal(p.contact_lost_cycles, 30u);
    assert_int_equal(p.reject_window_cycles, 500u);
    assert_int_equal(p.reject_window_max, 2u);
    assert_int_equal(p.task_timeout_ms, 750u);
    assert_int_equal(p.task_timeout_retract, 1);
    assert_int_equal(p.task_counter_strict, 1);
    assert_int_equal(p.lockstep, 0);
    assert_true(fabs((double)p.retract_speed_mps - 0.02) < EPS);
    assert_true(fabs((double)p.speed_fault_factor - 2.0) < EPS);
    assert_int_equal(p.tracking_cycles, 0u);
    assert_int_equal(p.contact_on_cycles, 7u);
    assert_true(fabs((double)p.joint_accel_max_radps2 - 3.0) < EPS);
    assert_true(fabs((double)p.tracking_error_max_radps - 0.2) < EPS);
    assert_true(fabs((double)p.friction_coefficient - 0.3) < EPS);
    assert_true(fabs((double)p.friction_damping_n_s_m - 5e3) < 1e-6);
}

static void expect_refused(const char *text, const char *key, const char *where)
{
    sc_ctrl_params p;
    char tool[SC_CTRL_PATH_MAX];
    assert_int_equal(parse_config("config/bad.conf", text, &p, tool), SC_ERR_BAD_CONFIG);
    if (strstr(sc_kv_message(&KV), key) == NULL || strstr(sc_kv_message(&KV), where) == NULL) {
        print_error("message '%s' lacks '%s' or '%s'\n", sc_kv_message(&KV), key, where);
        fail();
    }
}

static void test_config_refusals(void **state)
{
    (void)state;
    expect_refused("tool = x.tool\n# comment\nforce_gain_mps_per_n = 5\n", "force_gain_mps_per_n", "bad.conf:3");
    expect_refused("tool = x.tool\nperiod_us = 1.5\n", "period_us", "bad.conf:2");
    expect_refused("tool = x.tool\nforce_gian_mps_per_n = 0.001\n", "force_gian_mps_per_n", "bad.conf:2");
    expect_refused("force_gain_mps_per_n = 0.001\n", "tool", "bad.conf");
    expect_refused("tool = x.tool\nft_sign = 0\n", "ft_sign", "bad.conf:2");
    expect_refused("tool = x.tool\nlockstep = maybe\n", "lockstep", "bad.conf:2");
    expect_refused("tool = x.tool\ntool_point_m = 0 0\n", "tool_point_m", "bad.conf:2");
    /* cross-checks name the key too */
    expect_refused("tool = x.tool\ncontact_on_n = 2\ncontact_off_n = 3\n", "contact_off_n", "bad.conf:3");
    expect_refused("tool = x.tool\nnormal_gain_vel_per_s = 2000\n", "normal_gain_vel_per_s", "bad.conf:2");
    expect_refused("tool = x.tool\nspeed_max_mps = 0.005\n", "retract_speed_mps", "bad.conf");
}

/* config/vgroove.conf lists every key at its default, and docs/controller.md
 * documents every one of them */
static void test_shipped_example_and_docs(void **state)
{
    static char doc[262144];
    sc_ctrl_params p, def;
    char tool[SC_CTRL_PATH_MAX];
    FILE *f;
    size_t n;
    unsigned i;
    (void)state;
    if (sc_kv_load(&KV, "config/vgroove.conf") != SC_OK || sc_ctrl_config_from_kv(&KV, &p, tool) != SC_OK) {
        print_error("%s\n", sc_kv_message(&KV));
        fail();
    }
    sc_ctrl_params_default(&def);
    assert_memory_equal(&p, &def, sizeof p);
    assert_true(KV.count >= 45u);
    f = fopen("docs/controller.md", "r");
    assert_non_null(f);
    n = fread(doc, 1u, sizeof doc - 1u, f);
    fclose(f);
    assert_true(n < sizeof doc - 1u); /* the whole page, not a truncated one */
    doc[n] = '\0';
    for (i = 0; i < KV.count; ++i) {
        char quoted[SC_KV_MAX_KEY + 4];
        (void)snprintf(quoted, sizeof quoted, "`%s`", KV.entry[i].key);
        if (strstr(doc, quoted) == NULL) {
            print_error("docs/controller.md does not document %s\n", quoted);
            fail();
        }
    }
}

/* --check FILE: load a configuration and its tool, initialise a controller */
static int check_file(const char *path)
{
    static sc_kv tkv;
    static sc_ctrl c;
    sc_ctrl_params p;
    sc_ctrl_tool t;
    sc_arm arm;
    char tool[SC_CTRL_PATH_MAX];
    sc_status st = sc_kv_load(&KV, path);
    if (st == SC_OK) {
        st = sc_ctrl_config_from_kv(&KV, &p, tool);
    }
    if (st != SC_OK) {
        fprintf(stderr, "check-ctrl-configs: %s\n", sc_kv_message(&KV));
        return 1;
    }
    st = sc_kv_load(&tkv, tool);
    if (st == SC_OK) {
        st = sc_ctrl_tool_from_kv(&tkv, &t);
    }
    if (st != SC_OK) {
        fprintf(stderr, "check-ctrl-configs: %s\n", sc_kv_message(&tkv));
        return 1;
    }
    sc_arm_ur5e(&arm);
    st = sc_ctrl_init(&c, &arm, &t, &p);
    if (st != SC_OK) {
        fprintf(stderr, "check-ctrl-configs: %s: %s (%s)\n", path, sc_ctrl_init_error(&c), sc_status_name(st));
        return 1;
    }
    printf("check-ctrl-configs: %s: ok (tool %s, %u vertices)\n", path, tool, t.n_vertices);
    return 0;
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sim_tools_read),
        cmocka_unit_test(test_fork2_values),
        cmocka_unit_test(test_tool_rpy_convention),
        cmocka_unit_test(test_tool_refusals_name_key_and_line),
        cmocka_unit_test(test_config_defaults),
        cmocka_unit_test(test_config_every_key),
        cmocka_unit_test(test_config_refusals),
        cmocka_unit_test(test_shipped_example_and_docs),
    };
    if (argc == 3 && strcmp(argv[1], "--check") == 0) {
        return check_file(argv[2]);
    }
    return cmocka_run_group_tests(tests, NULL, NULL);
}
