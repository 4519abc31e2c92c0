/*
 * The controller step, fed with recorded inputs (see recording.h).
 *
 *   controller_step time  [--steps N] --out PREFIX REC...
 *   controller_step count [--steps M] REC...          (under valgrind --tool=callgrind)
 *   controller_step export --out FILE REC             (two-point pipeline inputs, bench/peers)
 *
 * For each recording: a controller is initialised from the recording's
 * configuration file (the same one the recorder used) and fed the whole
 * recorded sequence up to the replay window, exactly as recorded: every
 * frame to sc_ctrl_rx() in arrival order, sc_ctrl_step() where the recorder
 * called it. That brings it into steady contact with the task armed, the
 * bias tared and the normals tracked. The controller struct is then copied
 * (the snapshot; sc_ctrl is caller-owned and holds no pointers into itself),
 * and the window is replayed in passes: restore the snapshot, then per
 * cycle feed that cycle's received frames and call sc_ctrl_step(). The
 * snapshot keeps the alive counters and the state consistent from pass to
 * pass, so every pass is the recorded run again. Every step's frames are
 * compared with the recorded ones (ID, length, flags, payload), in every
 * mode; a single difference is an error (exit 1), since the benchmark would
 * then not be measuring the recorded run.
 *
 * time: each sc_ctrl_step() is timed alone with clock_gettime
 * (CLOCK_MONOTONIC) before and after; the received frames of the cycle are
 * fed before the first clock read and timed separately (rx_ns). Passes
 * continue until at least N steps (default 100000) are timed. Writes
 * PREFIX_<task>.u32 (ns of every step, uint32, native endian) and
 * PREFIX_<task>.meta (key value lines).
 *
 * count: the window's first M steps (default 300, contiguous, so the
 * periodic CTRL_STATUS / CTRL_MODEL cycles are in proportion) each between
 * CALLGRIND_ZERO_STATS and CALLGRIND_DUMP_STATS_AT("SCB ctrl_<task> <i> frames<n>"),
 * n the number of frames the step returned;
 * one warm-up dump per task first ("... -1 warm"), as bench_core does.
 *
 * -DBENCH_PAD=N: the code-layout padding of bench_util.h.
 */
#define _POSIX_C_SOURCE 199309L

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_util.h"
#include "recording.h"
#include "seamctl/controller.h"
#include "seamctl/kvconf.h"
#include "seamctl/proc.h"

#define DEFAULT_STEPS 100000u
#define DEFAULT_COUNT_STEPS 300u

/* ---- a loaded recording --------------------------------------------------- */

typedef struct {
    rec_header h;
    rec_event *ev;
    sc_ctrl_params params;
    sc_ctrl_tool tool;
    sc_arm arm;
} bench_rec;

static sc_ctrl g_ctrl, g_snapshot;
static unsigned long g_mismatch;

static void bench_die(const char *what, const char *detail)
{
    fprintf(stderr, "controller_step: %s%s%s\n", what, detail ? ": " : "", detail ? detail : "");
    exit(1);
}

static void bench_load(const char *path, bench_rec *r)
{
    static sc_kv kv, tkv;
    char tool_path[SC_CTRL_PATH_MAX];
    FILE *f = fopen(path, "rb");
    memset(r, 0, sizeof *r);
    if (f == NULL || fread(&r->h, sizeof r->h, 1, f) != 1) {
        bench_die("cannot read", path);
    }
    if (strcmp(r->h.magic, REC_MAGIC) != 0 || r->h.sizeof_frame != sizeof(sc_can_frame) ||
        r->h.window_begin >= r->h.window_end || r->h.window_end > r->h.n_events || r->h.window_steps == 0u) {
        bench_die("not a recording of this build (remake it)", path);
    }
    r->ev = malloc((size_t)r->h.n_events * sizeof *r->ev);
    if (r->ev == NULL || fread(r->ev, sizeof *r->ev, r->h.n_events, f) != r->h.n_events) {
        bench_die("truncated recording", path);
    }
    fclose(f);
    if (sc_kv_load(&kv, r->h.config) != SC_OK || sc_ctrl_config_from_kv(&kv, &r->params, tool_path) != SC_OK) {
        bench_die(r->h.config, sc_kv_message(&kv));
    }
    if (sc_kv_load(&tkv, tool_path) != SC_OK || sc_ctrl_tool_from_kv(&tkv, &r->tool) != SC_OK) {
        bench_die(tool_path, sc_kv_message(&tkv));
    }
    sc_arm_ur5e(&r->arm);
}

static int bench_same_frame(const sc_can_frame *a, const sc_can_frame *b)
{
    return a->id == b->id && a->len == b->len && a->flags == b->flags && a->len <= SC_CAN_MAX_LEN &&
           memcmp(a->data, b->data, a->len) == 0;
}

/* Compare a step's frames with the OUT events that follow event `i` (the
 * STEP); returns the index after them. */
static uint32_t bench_check_out(const bench_rec *r, uint32_t i, const sc_ctrl_out *out)
{
    unsigned k = 0;
    for (++i; i < r->h.n_events && r->ev[i].kind == REC_OUT; ++i, ++k) {
        if (k >= out->n_frames || !bench_same_frame(&r->ev[i].frame, &out->frame[k])) {
            ++g_mismatch;
        }
    }
    if (k != out->n_frames) {
        ++g_mismatch;
    }
    return i;
}

/* Initialise and replay events [0, window_begin); leaves g_snapshot. */
static void bench_prefix(const bench_rec *r)
{
    sc_ctrl_out out;
    uint32_t i = 0;
    if (sc_ctrl_init(&g_ctrl, &r->arm, &r->tool, &r->params) != SC_OK) {
        bench_die("sc_ctrl_init", sc_ctrl_init_error(&g_ctrl));
    }
    if (sc_ctrl_set_keys(&g_ctrl, r->h.operator_key, r->h.drive_key, r->h.ctrl_epoch) != SC_OK) {
        bench_die("sc_ctrl_set_keys", r->h.task);
    }
    while (i < r->h.window_begin) {
        const rec_event *e = &r->ev[i];
        if (e->kind == REC_RX) {
            (void)sc_ctrl_rx(&g_ctrl, &e->frame);
            ++i;
        } else if (e->kind == REC_STEP) {
            (void)sc_ctrl_step(&g_ctrl, &out);
            i = bench_check_out(r, i, &out);
        } else {
            bench_die("unexpected event before the window", r->h.task);
        }
    }
    if (g_mismatch != 0u) {
        bench_die("the replay differs from the recording before the window", r->h.task);
    }
    g_snapshot = g_ctrl;
}

/* ---- time ------------------------------------------------------------------ */

static int bench_cmp_u32(const void *a, const void *b)
{
    const uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

static void bench_time(const bench_rec *r, unsigned steps, const char *prefix, double clock_ns)
{
    const unsigned passes = (steps + r->h.window_steps - 1u) / r->h.window_steps;
    const unsigned total = passes * r->h.window_steps;
    uint32_t *ns = malloc((size_t)total * sizeof *ns);
    uint32_t *rx = malloc((size_t)total * sizeof *rx);
    uint32_t *sorted = malloc((size_t)total * sizeof *sorted);
    char path[512];
    unsigned pass, n = 0;
    uint32_t rx_median;
    sc_ctrl_out out;
    FILE *f;
    if (ns == NULL || rx == NULL || sorted == NULL) {
        bench_die("out of memory", NULL);
    }
    bench_prefix(r);
    for (pass = 0; pass < passes; ++pass) {
        uint32_t i = r->h.window_begin;
        g_ctrl = g_snapshot;
        while (i < r->h.window_end) {
            uint64_t t0, t1, t2;
            t0 = bench_now_ns();
            while (r->ev[i].kind == REC_RX) {
                (void)sc_ctrl_rx(&g_ctrl, &r->ev[i].frame);
                ++i;
            }
            if (r->ev[i].kind != REC_STEP) {
                bench_die("malformed window", r->h.task);
            }
            t1 = bench_now_ns();
            (void)sc_ctrl_step(&g_ctrl, &out);
            t2 = bench_now_ns();
            ns[n] = (uint32_t)(t2 - t1);
            rx[n] = (uint32_t)(t1 - t0);
            ++n;
            i = bench_check_out(r, i, &out);
        }
    }
    if (g_mismatch != 0u) {
        bench_die("the replay differs from the recording", r->h.task);
    }
    (void)snprintf(path, sizeof path, "%s_%s.u32", prefix, r->h.task);
    f = fopen(path, "wb");
    if (f == NULL || fwrite(ns, sizeof ns[0], n, f) != n || fclose(f) != 0) {
        bench_die("cannot write", path);
    }
    memcpy(sorted, rx, (size_t)n * sizeof *sorted);
    qsort(sorted, n, sizeof sorted[0], bench_cmp_u32);
    (void)snprintf(path, sizeof path, "%s_%s.meta", prefix, r->h.task);
    f = fopen(path, "w");
    if (f == NULL) {
        bench_die("cannot write", path);
    }
    fprintf(f, "task %s\nscene %s\nconfig %s\nwindow_steps %u\npasses %u\nsteps %u\n", r->h.task, r->h.scene,
            r->h.config, (unsigned)r->h.window_steps, passes, n);
    fprintf(f, "prefix_events %u\nlayout_pad_bytes %u\nclock_overhead_ns %.1f\n", (unsigned)r->h.window_begin,
            (unsigned)BENCH_PAD, clock_ns);
    rx_median = sorted[n / 2u];
    fprintf(f, "rx_median_ns %u\nrx_p99_ns %u\nverified_steps %u\nmismatches %lu\n", (unsigned)rx_median,
            (unsigned)sorted[(99u * (n / 100u)) - 1u], n, g_mismatch);
    fprintf(f, "sizeof_ctrl %u\n", (unsigned)sizeof(sc_ctrl));
    fclose(f);
    memcpy(sorted, ns, (size_t)n * sizeof *sorted);
    qsort(sorted, n, sizeof sorted[0], bench_cmp_u32);
    printf("controller_step: %-12s pad %3u: %u steps (%u passes of %u), median %u ns, max %u ns, rx median %u ns\n",
           r->h.task, (unsigned)BENCH_PAD, n, passes, (unsigned)r->h.window_steps, (unsigned)sorted[n / 2u],
           (unsigned)sorted[n - 1u], (unsigned)rx_median);
    free(ns);
    free(rx);
    free(sorted);
}

/* ---- count ------------------------------------------------------------------ */

static void bench_count(const bench_rec *r, unsigned steps)
{
    char label[96];
    sc_ctrl_out out;
    uint32_t i;
    unsigned n = 0;
    bench_prefix(r);
    if (steps > r->h.window_steps) {
        steps = r->h.window_steps;
    }
    /* warm-up dumps (not used): the first SC_CTRL_REPORT_CYCLES + 1 steps
     * of the window, so that every call context of a step (the periodic
     * reports too) has been dumped once before the counted pass; callgrind's
     * first dump of a new context can carry stray costs (see
     * docs/performance.md) */
    g_ctrl = g_snapshot;
    i = r->h.window_begin;
    for (n = 0; n <= SC_CTRL_REPORT_CYCLES && i < r->h.window_end; ++n) {
        while (r->ev[i].kind == REC_RX) {
            (void)sc_ctrl_rx(&g_ctrl, &r->ev[i].frame);
            ++i;
        }
        (void)snprintf(label, sizeof label, "SCB ctrl_%s %u warm", r->h.task, n);
        CALLGRIND_ZERO_STATS;
        (void)sc_ctrl_step(&g_ctrl, &out);
        CALLGRIND_DUMP_STATS_AT(label);
        i = bench_check_out(r, i, &out);
    }
    n = 0;
    /* the counted pass */
    g_ctrl = g_snapshot;
    i = r->h.window_begin;
    while (i < r->h.window_end && n < steps) {
        while (r->ev[i].kind == REC_RX) {
            (void)sc_ctrl_rx(&g_ctrl, &r->ev[i].frame);
            ++i;
        }
        {
            /* the label names the frames this step returns, as recorded
             * (1: JOINT_CMD only; 3: with the periodic CTRL_STATUS and
             * CTRL_MODEL); formatted before CALLGRIND_ZERO_STATS, so that
             * snprintf's cost is not in the dump */
            uint32_t j = i + 1u;
            while (j < r->h.n_events && r->ev[j].kind == REC_OUT) {
                ++j;
            }
            (void)snprintf(label, sizeof label, "SCB ctrl_%s %u frames%u", r->h.task, n, (unsigned)(j - i - 1u));
        }
        CALLGRIND_ZERO_STATS;
        (void)sc_ctrl_step(&g_ctrl, &out);
        CALLGRIND_DUMP_STATS_AT(label);
        i = bench_check_out(r, i, &out);
        ++n;
    }
    if (g_mismatch != 0u) {
        bench_die("the replay differs from the recording", r->h.task);
    }
    printf("# count_%s %u\n", r->h.task, n);
}

/* ---- export: inputs of the two-point pipeline (bench/peers) ------------------- */

static void bench_put(FILE *f, const char *key, const sc_real *v, unsigned n)
{
    unsigned i;
    fprintf(f, "%s", key);
    for (i = 0; i < n; ++i) {
        fprintf(f, " %.17g", (double)v[i]);
    }
    fputc('\n', f);
}

static void bench_export(const bench_rec *r, const char *path)
{
    const sc_ctrl_params *p = &r->params;
    const sc_ctrl_diag *d = sc_ctrl_diagnostics(&g_ctrl);
    sc_proto_task_config task;
    sc_proto_task_motion motion;
    sc_proto_joint_state js;
    sc_proto_ft_sensor ft;
    sc_real v[12], rates[4] = {0, 0, 0, 0}, speed_max, scale = 1.0;
    sc_ctrl_out out;
    uint32_t i;
    unsigned k, j, have_task = 0, have_motion = 0;
    FILE *f;
    if (r->h.expect_model != 2u) {
        bench_die("export wants the two-point recording", r->h.task);
    }
    memset(&task, 0, sizeof task);
    memset(&motion, 0, sizeof motion);
    for (i = 0; i < r->h.window_begin; ++i) {
        sc_proto_msg m;
        if (r->ev[i].kind == REC_RX && sc_proto_decode(&r->ev[i].frame, &m) == SC_OK) {
            if (m.kind == SC_PROTO_TASK_CONFIG) {
                task = m.u.task_config;
                have_task = 1;
            } else if (m.kind == SC_PROTO_TASK_MOTION) {
                motion = m.u.task_motion;
                have_motion = 1;
            }
        }
    }
    if (!have_task || !have_motion || motion.mode != SC_MOTION_MODE_BASIS_RATES) {
        bench_die("the two-point recording has no TASK_CONFIG / basis-rate TASK_MOTION", NULL);
    }
    for (k = 0; k < 4u; ++k) {
        rates[k] = ((motion.mask >> k) & 1u) ? motion.value[k] : 0.0;
    }
    speed_max = task.speed_max_mps < p->speed_max_mps ? task.speed_max_mps : p->speed_max_mps;
    for (k = 0; k < SC_ARM_JOINTS; ++k) {
        const sc_real s = p->joint_speed_max_radps / r->arm.qd_max_rad_s[k];
        scale = s < scale ? s : scale;
    }
    bench_prefix(r);
    f = fopen(path, "w");
    if (f == NULL) {
        bench_die("cannot write", path);
    }
    fprintf(f, "# two-point pipeline inputs: bench/controller_step export of %s (%s, %s)\n", r->h.task, r->h.scene,
            r->h.config);
    bench_put(f, "arm_a", r->arm.a_m, 6u);
    bench_put(f, "arm_d", r->arm.d_m, 6u);
    bench_put(f, "arm_alpha", r->arm.alpha_rad, 6u);
    bench_put(f, "arm_offset", r->arm.offset_rad, 6u);
    bench_put(f, "arm_qd_max", r->arm.qd_max_rad_s, 6u);
    bench_put(f, "tool_point_flange", p->tool_point_override ? p->tool_point_flange : r->tool.tcp_flange.origin, 3u);
    /* the slots' vertices (slot k = k-th set bit of TASK_CONFIG.vertices) */
    for (k = 0, j = 0; k < 8u && j < 2u; ++k) {
        if ((task.vertices >> k) & 1u) {
            memcpy(v + 3u * j, r->tool.vertex_flange[k], 3u * sizeof(sc_real));
            ++j;
        }
    }
    bench_put(f, "vertex_flange", v, 6u);
    bench_put(f, "vertex_radius_m", &r->tool.vertex_radius_m, 1u);
    for (k = 0; k < 3u; ++k) {
        for (j = 0; j < 3u; ++j) {
            v[3u * k + j] = r->tool.sensor_flange.rot[k][j];
        }
    }
    bench_put(f, "sensor_rot", v, 9u);
    bench_put(f, "sensor_origin", r->tool.sensor_flange.origin, 3u);
    bench_put(f, "mass_kg", &r->tool.mass_kg, 1u);
    bench_put(f, "com_flange", r->tool.com_flange, 3u);
    bench_put(f, "metric_length_m", &p->metric_length_m, 1u);
    bench_put(f, "gravity_mps2", &p->gravity_mps2, 1u);
    v[0] = (sc_real)p->ft_sign;
    bench_put(f, "ft_sign", v, 1u);
    bench_put(f, "dls_damping", &p->dls_damping, 1u);
    bench_put(f, "speed_max_mps", &speed_max, 1u);
    bench_put(f, "rate_max_radps", &p->rate_max_radps, 1u);
    bench_put(f, "joint_speed_scale", &scale, 1u);
    bench_put(f, "force_gain_mps_per_n", &p->force_gain_mps_per_n, 1u);
    bench_put(f, "force_speed_max_mps", &p->force_speed_max_mps, 1u);
    bench_put(f, "rates", rates, 4u);
    fprintf(f, "cycles %u\n", (unsigned)r->h.window_steps);
    fprintf(f, "# c q[6] qd[6] wrench_sensor[6] bias_sensor[6] normal[2][3] force_setpoint[2] | controller's own:"
               " twist_meas[6] wrench_env_base[6] tool_point[3] contact_point[2][3]\n");
    g_ctrl = g_snapshot;
    i = r->h.window_begin;
    while (i < r->h.window_end) {
        memset(&js, 0, sizeof js);
        memset(&ft, 0, sizeof ft);
        for (; r->ev[i].kind == REC_RX; ++i) {
            sc_proto_msg m;
            (void)sc_ctrl_rx(&g_ctrl, &r->ev[i].frame);
            if (sc_proto_decode(&r->ev[i].frame, &m) == SC_OK) {
                if (m.kind == SC_PROTO_JOINT_STATE) {
                    js = m.u.joint_state;
                } else if (m.kind == SC_PROTO_FT_SENSOR) {
                    ft = m.u.ft_sensor;
                }
            }
        }
        (void)sc_ctrl_step(&g_ctrl, &out);
        i = bench_check_out(r, i, &out);
        fprintf(f, "c");
        for (k = 0; k < 6u; ++k) {
            fprintf(f, " %.17g", (double)js.q_rad[k]);
        }
        for (k = 0; k < 6u; ++k) {
            fprintf(f, " %.17g", (double)js.qd_radps[k]);
        }
        for (k = 0; k < 6u; ++k) {
            fprintf(f, " %.17g", (double)ft.wrench_sensor[k]);
        }
        for (k = 0; k < 6u; ++k) {
            fprintf(f, " %.17g", (double)d->bias_sensor[k]);
        }
        for (k = 0; k < 6u; ++k) {
            fprintf(f, " %.17g", (double)d->normal_base[k / 3u][k % 3u]);
        }
        fprintf(f, " %.17g %.17g", (double)d->force_setpoint_n[0], (double)d->force_setpoint_n[1]);
        for (k = 0; k < 6u; ++k) {
            fprintf(f, " %.17g", (double)d->twist_meas_base[k]);
        }
        for (k = 0; k < 6u; ++k) {
            fprintf(f, " %.17g", (double)d->wrench_env_base[k]);
        }
        for (k = 0; k < 3u; ++k) {
            fprintf(f, " %.17g", (double)d->tool_point_base[k]);
        }
        for (k = 0; k < 6u; ++k) {
            fprintf(f, " %.17g", (double)d->contact_base[k / 3u][k % 3u]);
        }
        fputc('\n', f);
    }
    if (fclose(f) != 0 || g_mismatch != 0u) {
        bench_die("export failed", path);
    }
    printf("controller_step: wrote %s (%u cycles)\n", path, (unsigned)r->h.window_steps);
}

/* ---- main -------------------------------------------------------------------- */

int main(int argc, char **argv)
{
    const char *mode, *out = NULL;
    unsigned steps = 0, a;
    bench_rec r;
    double clock_ns = 0.0;
    if (argc < 3) {
        fprintf(stderr, "usage: controller_step time|count|export [--steps N] [--out PREFIX|FILE] REC...\n");
        return 2;
    }
    mode = argv[1];
    for (a = 2; a < (unsigned)argc && argv[a][0] == '-'; a += 2) {
        if (a + 1u >= (unsigned)argc) {
            bench_die("missing value of", argv[a]);
        }
        if (strcmp(argv[a], "--steps") == 0) {
            uint64_t n = 0;
            if (sc_proc_opt_u64("controller_step", argv[a], argv[a + 1u], 0u, 1u, 100000000u, &n) != SC_EXIT_OK) {
                return SC_EXIT_USAGE;
            }
            steps = (unsigned)n;
        } else if (strcmp(argv[a], "--out") == 0) {
            out = argv[a + 1u];
        } else {
            bench_die("unknown option", argv[a]);
        }
    }
    if (strcmp(mode, "time") == 0) {
        if (out == NULL) {
            bench_die("time needs --out PREFIX", NULL);
        }
        clock_ns = bench_clock_overhead_ns();
    } else if (strcmp(mode, "count") == 0) {
        printf("# count_steps %u\n", steps ? steps : DEFAULT_COUNT_STEPS);
    } else if (strcmp(mode, "export") == 0) {
        if (out == NULL || argc - (int)a != 1) {
            bench_die("export needs --out FILE and one recording", NULL);
        }
    } else {
        bench_die("unknown mode", mode);
    }
    for (; a < (unsigned)argc; ++a) {
        bench_load(argv[a], &r);
        g_mismatch = 0;
        if (strcmp(mode, "time") == 0) {
            bench_time(&r, steps ? steps : DEFAULT_STEPS, out, clock_ns);
        } else if (strcmp(mode, "count") == 0) {
            bench_count(&r, steps ? steps : DEFAULT_COUNT_STEPS);
        } else {
            bench_export(&r, out);
        }
        free(r.ev);
    }
    return 0;
}
