/*
 * The controller process's loop (src/app/app.c) over the loopback port with
 * a fake clock: a step as soon as a JOINT_STATE/FT_SENSOR pair is in, a
 * stale step when the deadline passes without one, the execution time fed
 * back into CTRL_STATUS, bus-off from the port, the final STOP, the port's
 * kernel drop count in CTRL_STATUS, and the candump -L log: flushed every
 * report period, failed writes reported and counted, rotation at the cap,
 * whole lines only after SIGKILL.
 */
#define _DEFAULT_SOURCE 1 /* MAP_ANONYMOUS, usleep */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "app.h"
#include "harness.h"

static harness H;
static uint64_t fake_now;
static uint64_t clock_step_ns; /* added on every read: the step "takes" time */

static uint64_t fake_clock(void *ctx)
{
    (void)ctx;
    fake_now += clock_step_ns;
    return fake_now;
}

static void publish_pair(uint16_t step)
{
    sc_proto_joint_state js;
    sc_proto_ft_sensor ft;
    sc_can_frame f;
    unsigned i;
    memset(&js, 0, sizeof js);
    memset(&ft, 0, sizeof ft);
    for (i = 0; i < 6u; ++i) {
        js.q_rad[i] = (sc_real)H.q[i];
    }
    js.step = step;
    ft.step = step;
    assert_int_equal(sc_proto_encode_joint_state(&js, sc_e2e_tx_next(&H.tx_js), &f), SC_OK);
    h_send_raw(&H, &f);
    assert_int_equal(sc_proto_encode_ft_sensor(&ft, sc_e2e_tx_next(&H.tx_ft), &f), SC_OK);
    h_send_raw(&H, &f);
}

/* frames the controller sent: count JOINT_CMDs, remember the last one */
static unsigned drain_cmds(sc_proto_joint_cmd *last, sc_proto_ctrl_status *status)
{
    sc_can_frame f;
    unsigned n = 0;
    while (H.pa.recv(&H.pa, &f, 0u) == SC_OK) {
        sc_proto_msg m;
        assert_int_equal(sc_proto_decode(&f, &m), SC_OK);
        if (m.kind == SC_PROTO_JOINT_CMD) {
            *last = m.u.joint_cmd;
            ++n;
        } else if (m.kind == SC_PROTO_CTRL_STATUS && status != NULL) {
            *status = m.u.ctrl_status;
        }
    }
    return n;
}

static void setup(sc_app *app, sc_app_log *log)
{
    sc_ctrl_params p;
    sc_ctrl_tool tool;
    h_params(&p);
    h_load_tool("sim/tools/probe.tool", &tool);
    h_init(&H, &tool, &p);
    fake_now = 1000000000u;
    clock_step_ns = 0u;
    sc_app_init(app, &H.ctrl, &H.pc, fake_clock, NULL, 1500u);
    app->log = log;
    app->ifname = "vcan0";
}

static void test_step_on_ready(void **state)
{
    sc_app app;
    sc_proto_joint_cmd cmd;
    (void)state;
    setup(&app, NULL);
    publish_pair(41u);
    assert_int_equal(sc_app_iterate(&app), SC_OK); /* JOINT_STATE in */
    assert_int_equal(app.steps, 0u);
    assert_int_equal(sc_app_iterate(&app), SC_OK); /* FT_SENSOR in: ready, step */
    assert_int_equal(app.steps, 1u);
    assert_int_equal(app.timeout_steps, 0u);
    assert_int_equal(drain_cmds(&cmd, NULL), 1u);
    assert_int_equal(cmd.step, 41u);
    assert_int_equal(cmd.mode, SC_JOINT_MODE_STOP);
    /* nothing more: no step before the deadline */
    assert_int_equal(sc_app_iterate(&app), SC_OK);
    assert_int_equal(app.steps, 1u);
}

static void test_step_on_timeout(void **state)
{
    sc_app app;
    sc_proto_joint_cmd cmd;
    sc_proto_ctrl_status status;
    unsigned i;
    (void)state;
    setup(&app, NULL);
    publish_pair(1u);
    (void)sc_app_iterate(&app);
    (void)sc_app_iterate(&app);
    assert_int_equal(app.steps, 1u);
    /* silence: every 1.5 ms a stale step; after stale_cycles of them the fault */
    for (i = 0; i < 22u; ++i) {
        fake_now += 1500000u;
        assert_int_equal(sc_app_iterate(&app), SC_OK);
    }
    /* the fault's CTRL_STATUS (step 7) went out on step 9; step 11's periodic
     * one made way for the CTRL_MODEL that waited for it; step 21's goes out
     * on step 23 (docs/controller.md, "Report schedule") */
    assert_int_equal(app.steps, 23u);
    assert_int_equal(app.timeout_steps, 22u);
    (void)drain_cmds(&cmd, &status);
    assert_int_equal(cmd.mode, SC_JOINT_MODE_STOP);
    assert_int_equal(status.state, SC_CTRL_STATE_FAULT);
    assert_int_equal(status.fault, SC_CTRL_FAULT_STATE_STALE);
    assert_true(status.stale >= 10u);
}

static void test_exec_time_reported(void **state)
{
    sc_app app;
    sc_proto_joint_cmd cmd;
    sc_proto_ctrl_status status;
    unsigned i;
    (void)state;
    setup(&app, NULL);
    clock_step_ns = 300000u; /* every clock read advances 300 us: a step "takes" 300 us */
    for (i = 0; i < 13u; ++i) { /* step 11's CTRL_STATUS goes out on step 13 */
        publish_pair((uint16_t)i);
        (void)sc_app_iterate(&app);
        (void)sc_app_iterate(&app);
    }
    memset(&status, 0, sizeof status);
    (void)drain_cmds(&cmd, &status);
    if (!(fabs((double)status.exec_us - 300.0) < 0.11)) {
        print_error("exec_us %g after %u steps (%u on timeout)\n", (double)status.exec_us, (unsigned)app.steps,
                    (unsigned)app.timeout_steps);
    }
    assert_true(fabs((double)status.exec_us - 300.0) < 0.11);
    assert_int_equal(status.late, 0u); /* late_us = 500 */
    clock_step_ns = 600000u;
    for (i = 13u; i < 23u; ++i) {
        publish_pair((uint16_t)i);
        (void)sc_app_iterate(&app);
        (void)sc_app_iterate(&app);
    }
    (void)drain_cmds(&cmd, &status);
    assert_true(status.late >= 5u);
    assert_true(sc_ctrl_diagnostics(&H.ctrl)->late_total >= 9u); /* the diagnostics are of the last step */
}

static uint64_t bus_off_clock(void *ctx)
{
    (void)ctx;
    return fake_now;
}

static void test_bus_off_and_stop(void **state)
{
    sc_app app;
    sc_proto_joint_cmd cmd;
    sc_can_frame f;
    uint8_t ctr;
    (void)state;
    setup(&app, NULL);
    app.now_ns = bus_off_clock;
    sc_loopback_set_bus_off(&H.lb, 1);
    assert_int_equal(sc_app_iterate(&app), SC_OK);
    sc_loopback_set_bus_off(&H.lb, 0);
    fake_now += 2000000u; /* the deadline passes: a step, which reports it */
    assert_int_equal(sc_app_iterate(&app), SC_OK);
    assert_int_equal(app.steps, 1u);
    assert_int_equal(sc_ctrl_diagnostics(&H.ctrl)->fault, SC_CTRL_FAULT_BUS_OFF);
    assert_int_equal(drain_cmds(&cmd, NULL), 1u);
    assert_int_equal(cmd.mode, SC_JOINT_MODE_STOP);
    /* the final STOP */
    assert_int_equal(sc_app_send_stop(&app), SC_OK);
    assert_int_equal(H.pa.recv(&H.pa, &f, 0u), SC_OK);
    assert_int_equal(sc_proto_decode_joint_cmd(&f, &cmd, &ctr), SC_OK);
    assert_int_equal(cmd.mode, SC_JOINT_MODE_STOP);
}

/* a log file in /tmp: its path in `path` (PATH_MAX) */
static void temp_path(char *path, const char *tag)
{
    int fd;
    (void)snprintf(path, 256, "/tmp/seamctl-test-app-%s-XXXXXX", tag);
    fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
}

/* the whole file into buf (NUL-terminated); returns its length */
static size_t slurp(const char *path, char *buf, size_t cap)
{
    FILE *f = fopen(path, "rb");
    size_t n;
    assert_non_null(f);
    n = fread(buf, 1u, cap - 1u, f);
    buf[n] = '\0';
    fclose(f);
    return n;
}

/* 1 if every line of buf is a whole candump -L line of ours */
static int whole_lines(const char *buf, size_t n, unsigned *lines)
{
    size_t i = 0;
    *lines = 0;
    while (i < n) {
        const char *e = memchr(buf + i, '\n', n - i);
        unsigned sec, usec;
        char ifn[32], frame[200];
        if (e == NULL || sscanf(buf + i, "(%u.%u) %31s %199s", &sec, &usec, ifn, frame) != 4 ||
            strchr(frame, '#') == NULL) {
            return 0;
        }
        {   /* the hex digits after the ID: an even number, then the newline */
            const char *h = strchr(buf + i, '#');
            size_t k = 0;
            h += (h[1] == '#') ? 3 : 1;
            while (h + k < e) {
                if (strchr("0123456789ABCDEF", h[k]) == NULL) {
                    return 0;
                }
                ++k;
            }
            if ((k % 2u) != 0u) {
                return 0;
            }
        }
        ++*lines;
        i = (size_t)(e - buf) + 1u;
    }
    return 1;
}

static void test_candump_log(void **state)
{
    sc_app app;
    sc_app_log log;
    sc_proto_joint_cmd cmd;
    static char buf[65536];
    char path[256];
    size_t n;
    unsigned i, lines;
    (void)state;
    temp_path(path, "log");
    assert_int_equal(sc_app_log_open(&log, path, "vcan0", 0u, stderr), 0);
    setup(&app, &log);
    for (i = 0; i < 3u; ++i) { /* step 1's CTRL_STATUS goes out on step 3 */
        publish_pair((uint16_t)(5u + i));
        (void)sc_app_iterate(&app);
        (void)sc_app_iterate(&app);
    }
    (void)drain_cmds(&cmd, NULL);
    /* less than a report period: nothing written yet */
    assert_int_equal(slurp(path, buf, sizeof buf), 0u);
    fake_now += 10000000u; /* the report period passes: the next iteration writes the buffer */
    (void)sc_app_iterate(&app);
    n = slurp(path, buf, sizeof buf);
    assert_true(whole_lines(buf, n, &lines));
    assert_int_equal(lines, log.frames);
    assert_int_equal(log.used, 0u);
    /* (1.000000) vcan0 100##1<96 hex digits> ... then the controller's frames */
    assert_non_null(strstr(buf, "(0000000001.000000) vcan0 100##1"));
    assert_non_null(strstr(buf, " vcan0 110##1"));
    assert_non_null(strstr(buf, " vcan0 080##1"));
    assert_non_null(strstr(buf, " vcan0 200##1"));
    {
        /* the JOINT_CMD line: SC_PROTO_JOINT_CMD_LEN bytes, two hex digits each */
        const char *l = strstr(buf, " vcan0 080##1");
        const char *e = strchr(l, '\n');
        assert_int_equal((int)(e - l), (int)strlen(" vcan0 080##1") + 2 * (int)SC_PROTO_JOINT_CMD_LEN);
    }
    assert_int_equal(sc_app_log_close(&log), 0);
    unlink(path);
}

/* /dev/full: every write fails with ENOSPC; reported once, counted, the loop goes on */
static void test_log_write_failure(void **state)
{
    sc_app app;
    sc_app_log log;
    sc_proto_joint_cmd cmd;
    char msg[1024];
    size_t n;
    unsigned i;
    FILE *err = tmpfile();
    (void)state;
    assert_non_null(err);
    assert_int_equal(sc_app_log_open(&log, "/dev/full", "vcan0", 0u, err), 0);
    setup(&app, &log);
    for (i = 0; i < 30u; ++i) {
        publish_pair((uint16_t)i);
        assert_int_equal(sc_app_iterate(&app), SC_OK);
        assert_int_equal(sc_app_iterate(&app), SC_OK);
        fake_now += 1000000u;
        (void)drain_cmds(&cmd, NULL);
    }
    assert_int_equal(app.steps, 30u); /* the loop went on */
    (void)sc_app_log_close(&log);
    assert_int_equal(log.frames, 0u);
    assert_true(log.dropped >= 90u); /* 2 received + 1 JOINT_CMD per step, plus the reports */
    assert_true(log.write_errors >= 2u);
    assert_int_equal(log.last_errno, ENOSPC);
    rewind(err);
    n = fread(msg, 1u, sizeof msg - 1u, err);
    msg[n] = '\0';
    fclose(err);
    assert_non_null(strstr(msg, "--log /dev/full: write failed: "));
    assert_int_equal((int)(strchr(msg, '\n') - msg) + 1, (int)n); /* one line */
}

/* the cap: FILE.1 and FILE, each at most max_bytes, every frame in one of them */
static void test_log_rotation(void **state)
{
    sc_app_log log;
    sc_can_frame f;
    static char buf[65536];
    char path[256], old[300];
    unsigned i, a, b;
    size_t n;
    struct stat st;
    (void)state;
    temp_path(path, "rot");
    (void)snprintf(old, sizeof old, "%s.1", path);
    assert_int_equal(sc_app_log_open(&log, path, "vcan0", 3000u, stderr), -1); /* under the minimum */
    assert_int_equal(errno, EINVAL);
    assert_int_equal(sc_app_log_open(&log, path, "vcan0", 4096u, stderr), 0);
    memset(&f, 0, sizeof f);
    f.flags = SC_CAN_FLAG_FD | SC_CAN_FLAG_BRS;
    f.len = 64u;
    for (i = 0; i < 100u; ++i) { /* 100 lines of 161 bytes: 25 a file */
        f.id = 0x100u + (i % 7u);
        f.data[0] = (uint8_t)i;
        sc_app_log_frame(&log, 1000000000ull * i, &f);
    }
    assert_int_equal(sc_app_log_close(&log), 0);
    assert_true(log.rotations >= 3u);
    assert_int_equal(stat(path, &st), 0);
    assert_true(st.st_size <= 4096);
    n = slurp(path, buf, sizeof buf);
    assert_true(whole_lines(buf, n, &a));
    assert_int_equal(stat(old, &st), 0);
    assert_true(st.st_size <= 4096);
    n = slurp(old, buf, sizeof buf);
    assert_true(whole_lines(buf, n, &b));
    assert_int_equal(log.frames, 100u);
    assert_int_equal(log.dropped, 0u);
    /* .1 is full (as many whole lines as fit), the newest holds the rest */
    {
        char line[SC_APP_LOG_LINE_MAX];
        const unsigned per = 4096u / sc_app_log_format(line, "vcan0", 0u, &f);
        assert_int_equal(b, per);
        assert_int_equal(log.rotations, (100u - 1u) / per);
        assert_int_equal(a + b, 100u - per * (unsigned)(log.rotations - 1u));
    }
    unlink(path);
    unlink(old);
}

static uint64_t mono_clock(void *ctx)
{
    struct timespec ts;
    (void)ctx;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

#define KILL_FRAMES 200000u
typedef struct {
    volatile uint64_t logged;            /* frames handed to the log so far */
    volatile uint64_t at_ns[KILL_FRAMES]; /* when frame i was handed over (after its iteration) */
} kill_shared;

/* SIGKILL at a random moment: the file holds whole lines only, and every
 * frame logged at least one flush period before the child's last iteration */
static void test_log_sigkill(void **state)
{
    kill_shared *sh = mmap(NULL, sizeof *sh, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    static char buf[1 << 24];
    char path[256];
    unsigned round;
    (void)state;
    assert_true(sh != MAP_FAILED);
    srand((unsigned)time(NULL));
    for (round = 0; round < 4u; ++round) {
        pid_t pid;
        int status;
        size_t n;
        unsigned lines;
        uint64_t i, logged, last, due = 0;
        temp_path(path, "kill");
        memset((void *)sh, 0, sizeof *sh);
        pid = fork();
        assert_true(pid >= 0);
        if (pid == 0) {
            sc_app app;
            sc_app_log log;
            sc_proto_joint_cmd cmd;
            uint16_t step = 0;
            if (sc_app_log_open(&log, path, "vcan0", 0u, stderr) != 0) {
                _exit(3);
            }
            setup(&app, &log);
            app.now_ns = mono_clock;
            app.last_step_ns = app.log_flushed_ns = mono_clock(NULL);
            for (;;) {
                uint64_t k, now;
                publish_pair(step++);
                (void)sc_app_iterate(&app);
                (void)sc_app_iterate(&app);
                (void)drain_cmds(&cmd, NULL);
                now = mono_clock(NULL);
                for (k = sh->logged; k < log.frames + log.lines && k < KILL_FRAMES; ++k) {
                    sh->at_ns[k] = now;
                }
                sh->logged = k;
                if (k >= KILL_FRAMES) {
                    _exit(4);
                }
                usleep(1000u); /* the 1 kHz loop: fewer lines per report period than the buffer holds */
            }
        }
        usleep(50000u + (unsigned)(rand() % 200000));
        assert_int_equal(kill(pid, SIGKILL), 0);
        assert_int_equal(waitpid(pid, &status, 0), pid);
        assert_true(WIFSIGNALED(status));
        logged = sh->logged;
        assert_true(logged > 100u);
        last = sh->at_ns[logged - 1u];
        for (i = 0; i < logged; ++i) {
            if (sh->at_ns[i] + 10000000u <= last) {
                due = i + 1u;
            }
        }
        n = slurp(path, buf, sizeof buf);
        assert_true(n > 0u && buf[n - 1u] == '\n');
        assert_true(whole_lines(buf, n, &lines));
        if (!(lines >= due && lines <= logged + 8u)) {
            print_error("round %u: %u lines in the file, %llu logged, %llu due\n", round, lines,
                        (unsigned long long)logged, (unsigned long long)due);
        }
        assert_true(lines >= due);
        assert_true(lines <= logged + 8u); /* one iteration may have logged more after the last record */
        unlink(path);
    }
    munmap(sh, sizeof *sh);
}

/* the port's kernel drop count reaches CTRL_STATUS.rx_dropped, saturating */
static void test_rx_dropped_reported(void **state)
{
    sc_app app;
    sc_proto_joint_cmd cmd;
    sc_proto_ctrl_status status;
    uint32_t dropped = 1234u;
    unsigned i;
    (void)state;
    setup(&app, NULL);
    app.rx_dropped = &dropped;
    memset(&status, 0, sizeof status);
    for (i = 0; i < 13u; ++i) {
        publish_pair((uint16_t)i);
        (void)sc_app_iterate(&app);
        (void)sc_app_iterate(&app);
        (void)drain_cmds(&cmd, &status);
    }
    assert_int_equal(status.rx_dropped, 1234u);
    assert_int_equal(sc_ctrl_diagnostics(&H.ctrl)->rx_dropped, 1234u);
    dropped = 70000u;
    for (i = 13u; i < 26u; ++i) {
        publish_pair((uint16_t)i);
        (void)sc_app_iterate(&app);
        (void)sc_app_iterate(&app);
        (void)drain_cmds(&cmd, &status);
    }
    assert_int_equal(status.rx_dropped, 65535u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_step_on_ready),
        cmocka_unit_test(test_step_on_timeout),
        cmocka_unit_test(test_exec_time_reported),
        cmocka_unit_test(test_bus_off_and_stop),
        cmocka_unit_test(test_candump_log),
        cmocka_unit_test(test_log_write_failure),
        cmocka_unit_test(test_log_rotation),
        cmocka_unit_test(test_log_sigkill),
        cmocka_unit_test(test_rx_dropped_reported),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
