/*
 * libFuzzer target of the key = value parser (src/util/kvconf.c) and the
 * readers on top of it: the input as a text (sc_kv_parse() up to its
 * first NUL) and as a file (sc_kv_load() of the input written byte for
 * byte, NULs and over-long lines included), then the controller's
 * configuration and tool readers (sc_ctrl_config_from_kv(),
 * sc_ctrl_tool_from_kv()) on what parsed, and sc_ctrl_init() with what
 * they accepted. Checks: a status of kvconf's failure model; a failure's
 * message one line that starts with the file's name; parameters accepted
 * by the reader pass sc_ctrl_params_check(); an accepted tool is finite.
 * No hang (libFuzzer's -timeout), ASan and UBSan for the rest. At exit:
 * how many inputs ended in each outcome. Seeds: the shipped
 * configurations, tools and scenes (tests/fuzz/module.mk).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fuzz_stats.h"
#include "seamctl/controller.h"
#include "seamctl/kvconf.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerInitialize(int *argc, char ***argv);

#define CHECK(cond) FZ_CHECK("fuzz_kvconf", cond)

enum {
    O_PARSE_OK, O_PARSE_REFUSED, O_LOAD_OK, O_LOAD_REFUSED, O_CONFIG_OK, O_CONFIG_REFUSED,
    O_TOOL_OK, O_TOOL_REFUSED, O_INIT_OK, O_INIT_REFUSED, O_COUNT
};
static const char *outcome_name(unsigned i)
{
    static const char *const names[O_COUNT] = {"parse ok", "parse refused", "load ok", "load refused",
                                               "config ok", "config refused", "tool ok", "tool refused",
                                               "init ok", "init refused"};
    return i < O_COUNT ? names[i] : NULL;
}
static fz_table outcomes = {"outcomes", O_COUNT, outcome_name, {0}};
static unsigned long long inputs;
static char path[64];
static sc_kv kv, kv_tool;
static char text[8192];

static void print_stats(void)
{
    fprintf(stderr, "fuzz_kvconf: %llu inputs\n", inputs);
    fz_table_print(stderr, "fuzz_kvconf", &outcomes);
    if (path[0] != '\0') {
        (void)remove(path);
    }
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    (void)snprintf(path, sizeof path, "/tmp/fuzz_kvconf.%ld.conf", (long)getpid());
    (void)atexit(print_stats);
    return 0;
}

/* a failure's message: not empty, one line, starting with "NAME:" */
static void check_message(const sc_kv *k, const char *name)
{
    const char *m = sc_kv_message(k);
    size_t n = strlen(name);
    CHECK(m[0] != '\0');
    CHECK(strchr(m, '\n') == NULL);
    CHECK(strncmp(m, name, n) == 0 && m[n] == ':');
}

static void readers(void)
{
    static sc_ctrl ctrl;
    sc_ctrl_params params;
    sc_ctrl_tool tool;
    sc_arm arm;
    char tool_path[SC_CTRL_PATH_MAX];
    const char *field = NULL;
    sc_status st;
    unsigned i;
    memcpy(&kv_tool, &kv, sizeof kv);
    sc_arm_ur5e(&arm);
    st = sc_ctrl_config_from_kv(&kv, &params, tool_path);
    CHECK(st == SC_OK || st == SC_ERR_BAD_CONFIG);
    fz_table_hit(&outcomes, st == SC_OK ? O_CONFIG_OK : O_CONFIG_REFUSED);
    if (st == SC_OK) {
        CHECK(sc_ctrl_params_check(&params, &field) == SC_OK);
        CHECK(memchr(tool_path, '\0', sizeof tool_path) != NULL);
    } else {
        check_message(&kv, path);
    }
    st = sc_ctrl_tool_from_kv(&kv_tool, &tool);
    CHECK(st == SC_OK || st == SC_ERR_BAD_CONFIG);
    fz_table_hit(&outcomes, st == SC_OK ? O_TOOL_OK : O_TOOL_REFUSED);
    if (st != SC_OK) {
        check_message(&kv_tool, path);
        return;
    }
    CHECK(isfinite((double)tool.mass_kg) && isfinite((double)tool.vertex_radius_m));
    for (i = 0; i < 3u; ++i) {
        CHECK(isfinite((double)tool.com_flange[i]) && isfinite((double)tool.tcp_flange.origin[i]));
    }
    if (sc_kv_has(&kv, "period_us") || sc_kv_has(&kv, "tool")) {
        /* a configuration with its tool in one file: the controller with both */
        st = sc_ctrl_config_from_kv(&kv_tool, &params, tool_path) == SC_OK ? sc_ctrl_init(&ctrl, &arm, &tool, &params)
                                                                         : SC_ERR_BAD_CONFIG;
    } else {
        sc_ctrl_params_default(&params);
        st = sc_ctrl_init(&ctrl, &arm, &tool, &params);
    }
    fz_table_hit(&outcomes, st == SC_OK ? O_INIT_OK : O_INIT_REFUSED);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    FILE *f;
    sc_status st;
    const size_t n = size < sizeof text - 1u ? size : sizeof text - 1u;
    ++inputs;
    /* as a text, up to the first NUL */
    memcpy(text, data, n);
    text[n] = '\0';
    sc_kv_init(&kv, path);
    st = sc_kv_parse(&kv, text);
    CHECK(st == SC_OK || st == SC_ERR_BAD_CONFIG);
    fz_table_hit(&outcomes, st == SC_OK ? O_PARSE_OK : O_PARSE_REFUSED);
    if (st != SC_OK) {
        check_message(&kv, path);
    }
    /* as a file, every byte */
    f = fopen(path, "wb");
    CHECK(f != NULL);
    CHECK(fwrite(data, 1u, size, f) == size);
    CHECK(fclose(f) == 0);
    st = sc_kv_load(&kv, path);
    CHECK(st == SC_OK || st == SC_ERR_BAD_CONFIG);
    fz_table_hit(&outcomes, st == SC_OK ? O_LOAD_OK : O_LOAD_REFUSED);
    if (st != SC_OK) {
        check_message(&kv, path);
        return 0;
    }
    readers();
    return 0;
}
