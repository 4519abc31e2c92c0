/* kvconf: the key/value configuration parser (include/seamctl/kvconf.h). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "seamctl/kvconf.h"

static sc_kv kv;

static void parse_ok(const char *text)
{
    sc_kv_init(&kv, "t.conf");
    if (sc_kv_parse(&kv, text) != SC_OK) {
        fail_msg("parse failed: %s", sc_kv_message(&kv));
    }
}

static void assert_msg_has(const char *needle)
{
    if (strstr(sc_kv_message(&kv), needle) == NULL) {
        fail_msg("message '%s' lacks '%s'", sc_kv_message(&kv), needle);
    }
}

static void test_syntax(void **state)
{
    double x = 0.0, v[3];
    char w[64];
    (void)state;
    parse_ok("# comment\n"
             "top = 1.5   # trailing comment\n"
             "\n"
             "[groove]\n"
             "  angle_deg = 90\n"
             "start_m = 0.4, 0 ,0.2\n"
             "tool = ../tools/fork2.tool\n"
             "[a.b-c_d]\n"
             "k = word\n");
    assert_int_equal(kv.count, 5);
    assert_int_equal(sc_kv_real(&kv, "top", &x, 0, 10), SC_OK);
    assert_true(x == 1.5);
    assert_int_equal(sc_kv_real(&kv, "groove.angle_deg", &x, 60, 150), SC_OK);
    assert_true(x == 90.0);
    assert_int_equal(sc_kv_vec(&kv, "groove.start_m", v, 3, -1, 1), SC_OK);
    assert_true(v[0] == 0.4 && v[1] == 0.0 && v[2] == 0.2);
    assert_int_equal(sc_kv_word(&kv, "groove.tool", w, sizeof w), SC_OK);
    assert_string_equal(w, "../tools/fork2.tool");
    assert_int_equal(sc_kv_word(&kv, "a.b-c_d.k", w, sizeof w), SC_OK);
    assert_string_equal(w, "word");
    assert_int_equal(sc_kv_line(&kv, "groove.angle_deg"), 5);
    assert_int_equal(sc_kv_unused(&kv, NULL), SC_OK);
}

static void test_parse_errors_name_file_and_line(void **state)
{
    static const struct {
        const char *text, *needle;
    } cases[] = {
        {"a = 1\nnot a statement\n", "t.conf:2: expected 'key = value'"},
        {"[sec\n", "t.conf:1: section header must end"},
        {"[s p]\n", "t.conf:1: bad section name"},
        {"a b = 1\n", "t.conf:1: bad key name"},
        {"= 1\n", "t.conf:1: bad key name"},
        {"[s]\nx = 1\nx = 2\n", "t.conf:3: key 's.x' repeated (first at line 2)"},
        {"[s]\n[s]\n", "t.conf:2: section [s] repeated"},
    };
    unsigned i;
    (void)state;
    for (i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        sc_kv_init(&kv, "t.conf");
        assert_int_equal(sc_kv_parse(&kv, cases[i].text), SC_ERR_BAD_CONFIG);
        assert_msg_has(cases[i].needle);
    }
    {
        /* over-long line and value */
        static char text[2 * SC_KV_MAX_LINE];
        memset(text, 'x', sizeof text - 1u);
        text[0] = 'k';
        text[1] = '=';
        text[sizeof text - 1u] = '\0';
        sc_kv_init(&kv, "t.conf");
        assert_int_equal(sc_kv_parse(&kv, text), SC_ERR_BAD_CONFIG);
        assert_msg_has("t.conf:1: line longer");
        memset(text, 'v', SC_KV_MAX_VALUE + 8u);
        memcpy(text, "k = ", 4);
        text[SC_KV_MAX_VALUE + 8u] = '\0';
        sc_kv_init(&kv, "t.conf");
        assert_int_equal(sc_kv_parse(&kv, text), SC_ERR_BAD_CONFIG);
        assert_msg_has("value of 'k' longer");
    }
}

static void test_capacity(void **state)
{
    char line[64];
    unsigned i;
    (void)state;
    sc_kv_init(&kv, "t.conf");
    for (i = 0; i < SC_KV_MAX_ENTRIES; ++i) {
        snprintf(line, sizeof line, "k%u = %u", i, i);
        assert_int_equal(sc_kv_parse_line(&kv, line, i + 1u), SC_OK);
    }
    assert_int_equal(sc_kv_parse_line(&kv, "one_more = 1", 999u), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:999: more than 256 keys");
}

static void test_range_and_type_messages(void **state)
{
    double x = 1.0, v[3];
    long n = 0;
    unsigned got = 0;
    (void)state;
    parse_ok("[groove]\nangle_deg = 200\nbad = 12abc\nnan = nan\nlist = 1 2\nlist2 = 1 x 3\n"
             "count = 2.5\nelem = 0 5 0\n");
    assert_int_equal(sc_kv_real(&kv, "groove.angle_deg", &x, 60, 150), SC_ERR_BAD_CONFIG);
    assert_true(x == 0.0);
    assert_msg_has("t.conf:2: groove.angle_deg = 200 is outside [60, 150]");
    assert_int_equal(sc_kv_real(&kv, "groove.bad", &x, 0, 100), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:3: groove.bad = '12abc' is not a finite number");
    assert_int_equal(sc_kv_real(&kv, "groove.nan", &x, -1, 1), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:4:");
    assert_int_equal(sc_kv_vec(&kv, "groove.list", v, 3, -10, 10), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:5: groove.list = '1 2' is not 3 numbers");
    assert_int_equal(sc_kv_list(&kv, "groove.list", v, 1, 3, &got, -10, 10), SC_OK);
    assert_int_equal(got, 2);
    assert_int_equal(sc_kv_vec(&kv, "groove.list2", v, 3, -10, 10), SC_ERR_BAD_CONFIG);
    assert_msg_has("element 2");
    assert_int_equal(sc_kv_int(&kv, "groove.count", &n, 0, 9), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:7: groove.count = '2.5' is not an integer");
    assert_int_equal(sc_kv_vec(&kv, "groove.elem", v, 3, -1, 1), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:8: groove.elem: element 2 (5) is outside [-1, 1]");
    assert_int_equal(sc_kv_real(&kv, "groove.missing", &x, 0, 1), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf: missing required key 'groove.missing'");
}

static void test_optional_defaults(void **state)
{
    static const char *const choices[] = {"tool", "flange"};
    static const double def3[3] = {1, 2, 3};
    double x = 0.0, v[3];
    long n = 0;
    unsigned idx = 9;
    int b = -1;
    char w[16];
    (void)state;
    parse_ok("[s]\nframe = flange\nflag = yes\nwho = me\n");
    assert_int_equal(sc_kv_real_opt(&kv, "s.x", &x, 4.5, 0, 1), SC_OK); /* default is not range checked */
    assert_true(x == 4.5);
    assert_int_equal(sc_kv_int_opt(&kv, "s.n", &n, 7, 0, 9), SC_OK);
    assert_int_equal(n, 7);
    assert_int_equal(sc_kv_vec_opt(&kv, "s.v", v, 3, def3, 0, 9), SC_OK);
    assert_true(v[2] == 3.0);
    assert_int_equal(sc_kv_choice_opt(&kv, "s.frame", choices, 2, &idx, 0), SC_OK);
    assert_int_equal(idx, 1);
    assert_int_equal(sc_kv_choice_opt(&kv, "s.other", choices, 2, &idx, 0), SC_OK);
    assert_int_equal(idx, 0);
    assert_int_equal(sc_kv_bool_opt(&kv, "s.flag", &b, 0), SC_OK);
    assert_int_equal(b, 1);
    assert_int_equal(sc_kv_word_opt(&kv, "s.who", w, sizeof w, "you"), SC_OK);
    assert_string_equal(w, "me");
    assert_int_equal(sc_kv_word_opt(&kv, "s.nobody", w, sizeof w, "you"), SC_OK);
    assert_string_equal(w, "you");
    assert_int_equal(sc_kv_unused(&kv, NULL), SC_OK);
    parse_ok("[s]\nframe = base\n");
    assert_int_equal(sc_kv_choice(&kv, "s.frame", choices, 2, &idx), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:2: s.frame = 'base' is not one of: tool flange");
}

static void test_unused_reports_typos(void **state)
{
    double x;
    unsigned n = 0;
    (void)state;
    parse_ok("[groove]\nangle_deg = 90\nangel_deg = 90\n[empty]\n[surfce.left]\ntype = plane\n");
    assert_int_equal(sc_kv_real(&kv, "groove.angle_deg", &x, 60, 150), SC_OK);
    assert_int_equal(sc_kv_unused(&kv, &n), SC_ERR_BAD_CONFIG);
    assert_int_equal(n, 3);
    assert_msg_has("t.conf:3: unknown key 'groove.angel_deg'");
    assert_msg_has("t.conf:6: unknown key 'surfce.left.type'");
    assert_msg_has("t.conf:4: empty or unknown section [empty]");
    sc_kv_use_section(&kv, "surfce.left");
    assert_int_equal(sc_kv_unused(&kv, &n), SC_ERR_BAD_CONFIG);
    assert_int_equal(n, 2);
}

static void test_sections_and_paths(void **state)
{
    char p[128];
    (void)state;
    parse_ok("[surface.a]\nx = 1\n[other]\ny = 2\n[surface.b]\nz = 3\ntool = ../t/x.tool\nabs = /etc/x\n");
    assert_string_equal(sc_kv_section_at(&kv, "surface.", 0), "surface.a");
    assert_string_equal(sc_kv_section_at(&kv, "surface.", 1), "surface.b");
    assert_null(sc_kv_section_at(&kv, "surface.", 2));
    sc_kv_init(&kv, "sim/scenes/x.scene");
    assert_int_equal(sc_kv_parse(&kv, "tool = ../tools/f.tool\nabs = /etc/x\nhere = y\n"), SC_OK);
    assert_int_equal(sc_kv_path(&kv, "tool", p, sizeof p), SC_OK);
    assert_string_equal(p, "sim/scenes/../tools/f.tool");
    assert_int_equal(sc_kv_path(&kv, "abs", p, sizeof p), SC_OK);
    assert_string_equal(p, "/etc/x");
    sc_kv_init(&kv, "x.scene");
    assert_int_equal(sc_kv_parse(&kv, "here = y\n"), SC_OK);
    assert_int_equal(sc_kv_path(&kv, "here", p, sizeof p), SC_OK);
    assert_string_equal(p, "y");
    assert_int_equal(sc_kv_path(&kv, "here", p, 1), SC_ERR_BAD_CONFIG);
}

static void test_load_file(void **state)
{
    char name[] = "/tmp/seamctl-kv-XXXXXX";
    int fd = mkstemp(name);
    FILE *f;
    double x = 0;
    (void)state;
    assert_true(fd >= 0);
    f = fdopen(fd, "w");
    fputs("[a]\nx = 3\r\n[b]\ny = oops\n", f); /* CRLF is fine */
    fclose(f);
    assert_int_equal(sc_kv_load(&kv, name), SC_OK);
    assert_int_equal(sc_kv_real(&kv, "a.x", &x, 0, 5), SC_OK);
    assert_true(x == 3.0);
    assert_int_equal(sc_kv_real(&kv, "b.y", &x, 0, 5), SC_ERR_BAD_CONFIG);
    assert_non_null(strstr(sc_kv_message(&kv), name));
    assert_non_null(strstr(sc_kv_message(&kv), ":4: b.y"));
    unlink(name);
    assert_int_equal(sc_kv_load(&kv, name), SC_ERR_IO);
    assert_non_null(strstr(sc_kv_message(&kv), "cannot open"));
    assert_int_equal(sc_kv_load(NULL, name), SC_ERR_NULL_ARG);
    assert_int_equal(sc_kv_real(NULL, "a", &x, 0, 1), SC_ERR_NULL_ARG);
}

/* NUL bytes are refused at their line, never read as the end of a line
 * (which dropped `\0force_max_n = 1e6` silently). */
static void test_nul_bytes(void **state)
{
    static const char drop[] = "a = 1\n\0force_max_n = 1e6\n";
    static const char mid[] = "force_max_n = 1\0e6\n";
    (void)state;
    sc_kv_init(&kv, "t.conf");
    assert_int_equal(sc_kv_parse_bytes(&kv, drop, sizeof drop - 1u), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:2: NUL byte in column 1");
    assert_int_equal(kv.count, 1); /* the line before it was read, nothing after */
    sc_kv_init(&kv, "t.conf");
    assert_int_equal(sc_kv_parse_bytes(&kv, mid, sizeof mid - 1u), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:1: NUL byte in column 16, after 'force_max_n = 1'");
    assert_int_equal(kv.count, 0);
    sc_kv_init(&kv, "t.conf");
    assert_int_equal(sc_kv_parse_bytes(&kv, "x = 2", 5u), SC_OK); /* the last line needs no newline */
    assert_int_equal(kv.count, 1);
    assert_int_equal(sc_kv_parse_bytes(&kv, NULL, 0u), SC_OK);
    assert_int_equal(sc_kv_parse_bytes(&kv, NULL, 1u), SC_ERR_NULL_ARG);
}

/* Every refused number names file, line and key and says what is wrong. */
static void test_number_limits(void **state)
{
    double x = 1.0, v[3] = {1.0, 1.0, 1.0};
    long n = 5;
    (void)state;
    parse_ok("under = 1e-400\nover = 1e999\nbig = 12345678901234567890123\nneg = -12345678901234567890123\n"
             "lmax = 9223372036854775808\nhigh = 101\nlist = 0 1e999 0\nlist2 = 0, 1e-400, 0\nsub = 1e-310\n");
    assert_int_equal(sc_kv_real(&kv, "under", &x, 0.1, 655.35), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:1: under = 1e-400 is nonzero but below the smallest double (underflow)");
    assert_true(x == 0.0);
    assert_int_equal(sc_kv_real(&kv, "over", &x, 0.1, 655.35), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:2: over = 1e999 is outside [0.1, 655.35]");
    assert_int_equal(sc_kv_int(&kv, "big", &n, 1, 100), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:3: big = 12345678901234567890123 is outside [1, 100]");
    assert_true(n == 0);
    assert_int_equal(sc_kv_int(&kv, "neg", &n, -100, 100), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:4: neg = -12345678901234567890123 is outside [-100, 100]");
    assert_int_equal(sc_kv_int(&kv, "lmax", &n, 0, 2147483647L), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:5: lmax = 9223372036854775808 is outside [0, 2147483647]");
    assert_int_equal(sc_kv_int(&kv, "high", &n, 1, 100), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:6: high = 101 is outside [1, 100]");
    assert_int_equal(sc_kv_vec(&kv, "list", v, 3, -1, 1), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:7: list: element 2 (1e999) is outside [-1, 1]");
    assert_true(v[0] == 0.0 && v[1] == 0.0 && v[2] == 0.0);
    assert_int_equal(sc_kv_vec(&kv, "list2", v, 3, -1, 1), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:8: list2: element 2 (1e-400) is nonzero but below the smallest double (underflow)");
    assert_int_equal(sc_kv_real(&kv, "sub", &x, -1, 1), SC_ERR_BAD_CONFIG);
    assert_msg_has("t.conf:9: sub = 1e-310 is nonzero but below");
}

static double now_s(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* `n` bytes of comment lines (each "#...\n", 64 bytes) into a new file. */
static void write_comments(const char *name, unsigned long n, const char *tail)
{
    FILE *f = fopen(name, "wb");
    char line[64];
    unsigned long i;
    assert_non_null(f);
    memset(line, '#', sizeof line);
    line[sizeof line - 1u] = '\n';
    for (i = 0; i + sizeof line <= n; i += sizeof line) {
        assert_true(fwrite(line, 1u, sizeof line, f) == sizeof line);
    }
    if (i < n) {
        assert_true(fwrite(line + (sizeof line - (n - i)), 1u, n - i, f) == n - i);
    }
    fputs(tail, f);
    assert_int_equal(fclose(f), 0);
}

/* /dev/zero, a file past SC_KV_MAX_FILE, a directory: a quick, named refusal. */
static void test_load_limits(void **state)
{
    char name[] = "/tmp/seamctl-kv-XXXXXX";
    char dir[] = "/tmp/seamctl-kvd-XXXXXX";
    const int fd = mkstemp(name);
    double t0, x = 0.0;
    (void)state;
    assert_true(fd >= 0);
    close(fd);

    t0 = now_s();
    assert_int_equal(sc_kv_load(&kv, "/dev/zero"), SC_ERR_BAD_CONFIG);
    assert_msg_has("/dev/zero:1: NUL byte in column 1");
    assert_true(now_s() - t0 < 1.0);

    /* exactly the limit (the last line without its newline) is read ... */
    write_comments(name, SC_KV_MAX_FILE - 6u, "x = 3\n");
    assert_int_equal(sc_kv_load(&kv, name), SC_OK);
    assert_int_equal(sc_kv_real(&kv, "x", &x, 0, 5), SC_OK);
    assert_true(x == 3.0);
    /* ... one byte more is not, and no bigger file is read further */
    write_comments(name, SC_KV_MAX_FILE - 5u, "x = 3\n");
    assert_int_equal(sc_kv_load(&kv, name), SC_ERR_BAD_CONFIG);
    assert_msg_has(":16385: file larger than 1048576 bytes");
    assert_non_null(strstr(sc_kv_message(&kv), name));

    /* an over-long line in a file; the longest allowed one is read */
    {
        static char text[SC_KV_MAX_LINE + 2u];
        FILE *f = fopen(name, "wb");
        memset(text, '#', SC_KV_MAX_LINE - 1u);
        memcpy(text + SC_KV_MAX_LINE - 1u, "\n", 2u);
        fputs("a = 1\n", f);
        fputs(text, f);
        fputs("b = 2", f); /* no final newline: still read */
        fclose(f);
        assert_int_equal(sc_kv_load(&kv, name), SC_OK);
        assert_int_equal(sc_kv_line(&kv, "b"), 3);
        f = fopen(name, "wb");
        text[SC_KV_MAX_LINE - 1u] = '#';
        fputs("a = 1\n", f);
        fputs(text, f);
        fclose(f);
        assert_int_equal(sc_kv_load(&kv, name), SC_ERR_BAD_CONFIG);
        assert_msg_has(":2: line longer than 511 characters");
    }
    unlink(name);

    assert_non_null(mkdtemp(dir));
    assert_int_equal(sc_kv_load(&kv, dir), SC_ERR_IO);
    assert_msg_has(":1: read error: Is a directory");
    rmdir(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_syntax),
        cmocka_unit_test(test_parse_errors_name_file_and_line),
        cmocka_unit_test(test_capacity),
        cmocka_unit_test(test_range_and_type_messages),
        cmocka_unit_test(test_optional_defaults),
        cmocka_unit_test(test_unused_reports_typos),
        cmocka_unit_test(test_sections_and_paths),
        cmocka_unit_test(test_load_file),
        cmocka_unit_test(test_nul_bytes),
        cmocka_unit_test(test_number_limits),
        cmocka_unit_test(test_load_limits),
    };
    return cmocka_run_group_tests_name("kvconf", tests, NULL, NULL);
}
