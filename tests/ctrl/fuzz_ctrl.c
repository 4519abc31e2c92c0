/*
 * libFuzzer target of the controller: arbitrary sequences of frames (raw,
 * CRC-sealed, well-formed task frames, a plant's sensor frames), plant
 * faults, parameter sets, bus errors and step calls (format: fuzz_ctrl.h).
 * After every step it checks what leaves the controller: 1..3 frames that
 * decode, a JOINT_CMD whose every velocity is finite and within the
 * configured caps (joint speed, joint acceleration, tool-point speed, tool
 * rate: check_caps() states the tolerances), mode STOP with zero
 * velocities whenever the controller is not moving, and finite
 * diagnostics. Any violation aborts (a crash for libFuzzer); ASan and
 * UBSan catch the rest. At exit it prints how many inputs reached each
 * state and each latched fault. Built in both precisions (double, and
 * float with -DSC_REAL_FLOAT as the firmware). docs/fuzzing.md.
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_ctrl.h"
#include "seamctl/controller.h"
#include "seamctl/protocol.h"
#include "seamctl/screw.h"
#include "fuzz_stats.h"
#include "seamctl/kinematics.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define CHECK(cond) FZ_CHECK("fuzz_ctrl", cond)

typedef struct {
    const uint8_t *p;
    size_t n;
} reader;

static int take(reader *r, uint8_t *out)
{
    if (r->n == 0u) {
        return 0;
    }
    *out = *r->p++;
    --r->n;
    return 1;
}

static int take_n(reader *r, uint8_t *out, size_t n)
{
    if (r->n < n) {
        return 0;
    }
    memcpy(out, r->p, n);
    r->p += n;
    r->n -= n;
    return 1;
}

/* ---- the world ---------------------------------------------------------- */

static sc_ctrl ctrl;
static sc_arm arm;
static sc_ctrl_tool tool;
static sc_ctrl_params params;
static double q[6];
static uint16_t step_no;
static double plane_dz;
static sc_e2e_tx tx_js, tx_ft, tx_task[6];
static sc_secoc_tx op_tx; /* the script side's signer (fixed-key per run: see reset) */
static uint8_t last_counter_js;
static unsigned steps; /* sc_ctrl_step() calls of this input (<= FZ_MAX_STEPS) */

/* the plant's standing faults (FZ_DISTURB) */
static struct {
    uint8_t drive_status; /* SC_DRIVE_* bits reported besides ENABLED */
    uint8_t sensor_status;
    int stuck;           /* the arm ignores the command (measured qd 0) */
    unsigned drift_joint;
    double drift_radps;  /* unexpected motion of one joint, measured and integrated */
} dist;

/* the controller's parameters: the defaults, or the fast timing of FZ_PARAMS */
static void setup_params(const uint8_t *o)
{
    static const double accel[4] = {2.0, 0.5, 20.0, 1000.0};
    static const double speed[4] = {0.1, 0.02, 0.5, 2.0};
    static const double jspeed[4] = {1.0, 0.3, 2.0, 3.0};
    static const double rate[4] = {0.5, 0.1, 2.0, 5.0};
    static const uint32_t period[4] = {1000u, 2000u, 5000u, 10000u};
    sc_ctrl_params_default(&params);
    params.tare_cycles = 10u;
    if (o == NULL) {
        return;
    }
    params.tare_cycles = 1u + (o[0] & 7u);
    params.contact_on_cycles = 1u + ((o[0] >> 3) & 3u);
    params.contact_lost_cycles = 1u + ((o[0] >> 5) & 7u);
    params.tracking_cycles = o[1] & 15u;
    params.stale_cycles = (o[1] >> 4) & 3u;
    params.lockstep = (o[1] >> 6) & 1u;
    params.task_counter_strict = (o[1] >> 7) & 1u;
    params.reject_window_max = 1u + (o[2] & 3u);               /* 1..4 rejects ... */
    params.reject_window_cycles = 1u + 40u * ((o[2] >> 2) & 3u); /* ... within 1..121 cycles */
    params.joint_accel_max_radps2 = (sc_real)accel[(o[2] >> 4) & 3u];
    params.speed_max_mps = (sc_real)speed[(o[2] >> 6) & 3u];
    params.joint_speed_max_radps = (sc_real)jspeed[o[3] & 3u];
    params.rate_max_radps = (sc_real)rate[(o[3] >> 2) & 3u];
    params.reapproach_travel_m = (sc_real)(0.001 * (double)(1u + ((o[3] >> 4) & 1u)));
    params.period_us = period[(o[3] >> 6) & 3u];
    /* bit 5 of d: a task timeout of FZ_TASK_TIMEOUT_CYCLES, so TASK_TIMEOUT is
     * reachable within an input (the default, 2 s, is longer than any input) */
    if ((o[3] >> 5) & 1u) {
        params.task_timeout_ms = FZ_TASK_TIMEOUT_CYCLES * params.period_us / 1000u;
    }
}

static void setup(const uint8_t *param_ops)
{
    static const double q0[6] = {0.0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966,
                                 -1.5707963267948966, 0.0};
    unsigned i, j;
    sc_arm_ur5e(&arm);
    memset(&tool, 0, sizeof tool);
    tool.n_vertices = 3u;
    tool.vertex_flange[0][0] = (sc_real)0.015;
    tool.vertex_flange[0][2] = (sc_real)0.16;
    tool.vertex_flange[1][0] = (sc_real)-0.015;
    tool.vertex_flange[1][2] = (sc_real)0.16;
    tool.vertex_flange[2][1] = (sc_real)0.015;
    tool.vertex_flange[2][2] = (sc_real)0.16;
    tool.vertex_radius_m = (sc_real)0.003;
    tool.mass_kg = (sc_real)1.2;
    tool.com_flange[2] = (sc_real)0.065;
    for (i = 0; i < 3u; ++i) {
        for (j = 0; j < 3u; ++j) {
            tool.sensor_flange.rot[i][j] = (i == j) ? (sc_real)1 : (sc_real)0;
            tool.tcp_flange.rot[i][j] = (i == j) ? (sc_real)1 : (sc_real)0;
        }
    }
    tool.sensor_flange.origin[2] = (sc_real)0.0375;
    tool.tcp_flange.origin[2] = (sc_real)0.16;
    setup_params(param_ops);
    CHECK(sc_ctrl_init(&ctrl, &arm, &tool, &params) == SC_OK);
    {
        /* the run's keys (made here, none stored): the well-formed task frames are authentic;
         * the raw frames (FZ_RAW) are not, so they exercise the rejection path */
        uint8_t k[SC_SECOC_KEY_LEN];
        unsigned i;
        for (i = 0; i < SC_SECOC_KEY_LEN; ++i) {
            k[i] = (uint8_t)(0x5Au + 13u * i);
        }
        CHECK(sc_ctrl_set_keys(&ctrl, k, k, 0x600dF00Du) == SC_OK);
        sc_secoc_tx_init(&op_tx, k);
        sc_secoc_tx_epoch(&op_tx, 0x600dF00Du);
    }
    memset(&dist, 0, sizeof dist);
    memcpy(q, q0, sizeof q);
    step_no = 0;
    plane_dz = 0.0;
    memset(&tx_js, 0, sizeof tx_js);
    memset(&tx_ft, 0, sizeof tx_ft);
    memset(tx_task, 0, sizeof tx_task);
}

/* the V-groove under the fork at the start pose (seam along base x) */
static void plant_wrench(sc_real reading[6], const int8_t w[6])
{
    static const double s = 0.70710678118654752;
    const double n[2][3] = {{0.0, -s, s}, {0.0, s, s}};
    const double seam[3] = {-0.4919, -0.1333, 0.4879 - 0.16 - 0.015 - 0.003 * 1.41421356 - 0.004};
    sc_real qr[6], ws[6], wb[6];
    sc_frame fl, sensor;
    double acc[6] = {0, 0, 0, 0, 0, 0};
    unsigned i, v, k;
    for (i = 0; i < 6u; ++i) {
        qr[i] = (sc_real)q[i];
    }
    if (sc_kin_fk(&arm, qr, &fl, NULL) != SC_OK) {
        memset(reading, 0, 6u * sizeof reading[0]);
        return;
    }
    for (v = 0; v < tool.n_vertices; ++v) {
        double c[3];
        for (i = 0; i < 3u; ++i) {
            c[i] = (double)(fl.rot[i][0] * tool.vertex_flange[v][0] + fl.rot[i][1] * tool.vertex_flange[v][1] +
                            fl.rot[i][2] * tool.vertex_flange[v][2] + fl.origin[i]);
        }
        for (k = 0; k < 2u; ++k) {
            const double d = n[k][0] * (c[0] - seam[0]) + n[k][1] * (c[1] - seam[1]) +
                             n[k][2] * (c[2] - seam[2] - plane_dz);
            const double pen = 0.003 - d;
            if (pen > 0.0) {
                const double lam = 2e4 * (pen < 0.05 ? pen : 0.05);
                const double pt[3] = {c[0] - 0.003 * n[k][0], c[1] - 0.003 * n[k][1], c[2] - 0.003 * n[k][2]};
                const double f[3] = {lam * n[k][0], lam * n[k][1], lam * n[k][2]};
                acc[0] += f[0];
                acc[1] += f[1];
                acc[2] += f[2];
                acc[3] += pt[1] * f[2] - pt[2] * f[1];
                acc[4] += pt[2] * f[0] - pt[0] * f[2];
                acc[5] += pt[0] * f[1] - pt[1] * f[0];
            }
        }
    }
    {
        double com[3];
        for (i = 0; i < 3u; ++i) {
            com[i] = (double)(fl.rot[i][2] * tool.com_flange[2] + fl.origin[i]);
        }
        acc[2] += -1.2 * 9.81;
        acc[3] += com[1] * (-1.2 * 9.81);
        acc[4] += -com[0] * (-1.2 * 9.81);
    }
    for (i = 0; i < 6u; ++i) {
        wb[i] = (sc_real)acc[i];
    }
    sensor = fl;
    for (i = 0; i < 3u; ++i) {
        sensor.origin[i] = fl.origin[i] + fl.rot[i][2] * tool.sensor_flange.origin[2];
    }
    sc_wrench_to_child(&sensor, wb, ws);
    for (i = 0; i < 6u; ++i) {
        reading[i] = ws[i] + (sc_real)(0.05 * (double)w[i]);
        if (!(reading[i] > (sc_real)-800) || !(reading[i] < (sc_real)800)) {
            reading[i] = (sc_real)0; /* keep inside the wire range */
        }
    }
}

static sc_proto_joint_cmd last_cmd;
static unsigned states_seen, faults_seen; /* bit masks of this input */

/* over the run, printed at exit */
static const char *state_name(unsigned i)
{
    const char *n = sc_ctrl_state_name(i);
    return strcmp(n, "?") == 0 ? NULL : n;
}
static const char *fault_name(unsigned i)
{
    const char *n = sc_ctrl_fault_name(i);
    return (i == SC_CTRL_FAULT_NONE || strcmp(n, "?") == 0) ? NULL : n;
}
static fz_table states_tab = {"states", 32u, state_name, {0}};
static fz_table faults_tab = {"latches", 32u, fault_name, {0}};
static fz_ratios ratios = {{"tool-point speed", "tool rate", "joint speed", "joint acceleration"}, {0, 0, 0, 0}};
static unsigned long long inputs, total_steps, inputs_jumped;
static int trace_steps; /* FUZZ_CTRL_TRACE=steps: one line per step */

static void print_stats(void)
{
    fprintf(stderr, "fuzz_ctrl: %llu inputs (%s), %.1f controller steps per input (at most %u)\n", inputs,
            sizeof(sc_real) == sizeof(float) ? "float" : "double",
            inputs > 0u ? (double)total_steps / (double)inputs : 0.0, FZ_MAX_STEPS);
    fprintf(stderr, "fuzz_ctrl: tool caps unchecked after a jump of the joint state in %llu inputs\n", inputs_jumped);
    fz_table_print(stderr, "fuzz_ctrl", &states_tab);
    fz_table_print(stderr, "fuzz_ctrl", &faults_tab);
    fz_ratios_print(stderr, "fuzz_ctrl", &ratios);
}

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    trace_steps = getenv("FUZZ_CTRL_TRACE") != NULL && strcmp(getenv("FUZZ_CTRL_TRACE"), "steps") == 0;
    (void)atexit(print_stats);
    return 0;
}

/* The caps of ctrl_params.def on every JOINT_CMD (the wire's values), with
 * the tolerances the command's construction allows (src/ctrl/command.c):
 *  - joint speed: |qd_i| <= min(joint_speed_max_radps, the arm's qd_max_i),
 *    exactly (the rounding clamps to whole QD_RES steps below the cap);
 *  - joint acceleration: |qd_i - previous qd_i| <= joint_accel_max_radps2 x
 *    period + 4 QD_RES (the rounding's fed-back residual is at most QD_RES
 *    and enters the difference of two commands at most four times; a
 *    STOP counts as zero; stops themselves are not limited);
 *  - tool-point speed <= speed_max_mps and tool rate <= rate_max_radps,
 *    both of the twist J(q) qd at the controller's latest joint state and
 *    its tool point, times 1 + FZ_TWIST_REL_TOL (the damped solution with
 *    its refinement step, and the acceleration blend with the previous
 *    command, which was solved at the previous joint state), plus the
 *    rounding: sum_i |column_i| QD_RES. The acceleration limit blends the
 *    new command with joint velocities solved at earlier joint states, so
 *    this holds while the controller's joint state moves as an arm can:
 *    after a jump (a joint faster than twice its qd_max between two checks:
 *    a forged JOINT_STATE, FZ_D_JOINT_JUMP) the input's later commands are
 *    checked against the joint caps only (counted: "tool caps unchecked"). */
#define FZ_TWIST_REL_TOL 0.01
static sc_real q_checked[6]; /* the controller's joint state at the last check */
static unsigned step_checked; /* ... and the step count then */
static int q_jumped;          /* the joint state jumped in this input */
static void check_caps(const sc_proto_joint_cmd *cmd, const sc_proto_joint_cmd *prev)
{
    const double res = (double)SC_PROTO_JOINT_CMD_QD_RES;
    const double dmax = (double)params.joint_accel_max_radps2 * 1e-6 * (double)params.period_us + 4.0 * res;
    sc_basis jac;
    sc_real tw[6] = {0, 0, 0, 0, 0, 0}, tp[6];
    double round_v = 0.0, round_w = 0.0, v, w;
    unsigned i, k;
    if (cmd->mode != SC_JOINT_MODE_VELOCITY) {
        return;
    }
    for (i = 0; i < 6u; ++i) {
        const double cap = fmin((double)params.joint_speed_max_radps, (double)arm.qd_max_rad_s[i]);
        const double q_prev = (prev->mode == SC_JOINT_MODE_VELOCITY) ? (double)prev->qd_radps[i] : 0.0;
        fz_ratio(&ratios, 2u, fabs((double)cmd->qd_radps[i]) / cap);
        fz_ratio(&ratios, 3u, fabs((double)cmd->qd_radps[i] - q_prev) / dmax);
        CHECK(fabs((double)cmd->qd_radps[i]) <= cap * (1.0 + 1e-6));
        CHECK(fabs((double)cmd->qd_radps[i] - q_prev) <= dmax * (1.0 + 1e-6));
    }
    for (i = 0; i < 6u; ++i) {
        const double dt = 1e-6 * (double)params.period_us * (double)(steps - step_checked);
        if (step_checked > 0u && !(fabs((double)(ctrl.js.q_rad[i] - q_checked[i])) <= 2.0 * (double)arm.qd_max_rad_s[i] * dt)) {
            q_jumped = 1;
        }
        q_checked[i] = ctrl.js.q_rad[i];
    }
    step_checked = steps;
    if (q_jumped) {
        return;
    }
    CHECK(sc_kin_jacobian(&arm, ctrl.js.q_rad, &jac) == SC_OK);
    for (i = 0; i < 6u; ++i) {
        sc_real col[6];
        sc_twist_at_point(jac.col[i], ctrl.diag.tool_point_base, col);
        for (k = 0; k < 6u; ++k) {
            tw[k] += jac.col[i][k] * cmd->qd_radps[i];
        }
        round_w += res * sqrt((double)(col[0] * col[0] + col[1] * col[1] + col[2] * col[2]));
        round_v += res * sqrt((double)(col[3] * col[3] + col[4] * col[4] + col[5] * col[5]));
    }
    sc_twist_at_point(tw, ctrl.diag.tool_point_base, tp);
    w = sqrt((double)(tp[0] * tp[0] + tp[1] * tp[1] + tp[2] * tp[2]));
    v = sqrt((double)(tp[3] * tp[3] + tp[4] * tp[4] + tp[5] * tp[5]));
    fz_ratio(&ratios, 0u, v / (double)params.speed_max_mps);
    fz_ratio(&ratios, 1u, w / (double)params.rate_max_radps);
    CHECK(v <= (double)params.speed_max_mps * (1.0 + FZ_TWIST_REL_TOL) + round_v);
    CHECK(w <= (double)params.rate_max_radps * (1.0 + FZ_TWIST_REL_TOL) + round_w);
}

static void check_out(const sc_ctrl_out *out)
{
    const sc_ctrl_diag *d = sc_ctrl_diagnostics(&ctrl);
    sc_proto_msg m;
    unsigned i;
    int moving;
    CHECK(out->n_frames >= 1u && out->n_frames <= SC_CTRL_MAX_TX);
    CHECK(sc_proto_decode(&out->frame[0], &m) == SC_OK);
    CHECK(m.kind == SC_PROTO_JOINT_CMD);
    check_caps(&m.u.joint_cmd, &last_cmd);
    last_cmd = m.u.joint_cmd;
    moving = d->state == SC_CTRL_STATE_APPROACH || d->state == SC_CTRL_STATE_CONTACT ||
             d->state == SC_CTRL_STATE_RETRACT;
    for (i = 0; i < 6u; ++i) {
        const double v = (double)m.u.joint_cmd.qd_radps[i];
        CHECK(isfinite(v));
        CHECK(fabs(v) <= (double)params.joint_speed_max_radps + 1e-4);
        if (m.u.joint_cmd.mode == SC_JOINT_MODE_STOP) {
            CHECK(v == 0.0);
        }
        CHECK(isfinite((double)d->qd_cmd[i]));
        CHECK(isfinite((double)d->twist_cmd_base[i]));
        CHECK(isfinite((double)d->twist_motion_base[i]));
        CHECK(isfinite((double)d->wrench_env_base[i]));
    }
    if (!moving) {
        CHECK(m.u.joint_cmd.mode == SC_JOINT_MODE_STOP);
    }
    if (d->state == SC_CTRL_STATE_FAULT) {
        CHECK(d->fault != SC_CTRL_FAULT_NONE);
    }
    if (trace_steps) {
        fprintf(stderr, "fuzz_ctrl: step %u state %s fault %s travel %.4f m force %.2f %.2f N\n", steps,
                sc_ctrl_state_name(d->state), sc_ctrl_fault_name(d->fault), (double)d->travel_m,
                (double)d->force_n[0], (double)d->force_n[1]);
    }
    states_seen |= 1u << (d->state & 31u);
    faults_seen |= 1u << (d->fault & 31u);
    for (i = 0; i < SC_CTRL_SLOTS; ++i) {
        CHECK(isfinite((double)d->force_n[i]));
        CHECK(isfinite((double)d->normal_base[i][0]) && isfinite((double)d->normal_base[i][1]) &&
              isfinite((double)d->normal_base[i][2]));
    }
    for (i = 1; i < out->n_frames; ++i) {
        CHECK(sc_proto_decode(&out->frame[i], &m) == SC_OK);
        CHECK(m.kind == SC_PROTO_CTRL_STATUS || m.kind == SC_PROTO_CTRL_MODEL);
    }
}

static void do_step(uint8_t exec)
{
    sc_ctrl_out out;
    ++steps;
    CHECK(sc_ctrl_step(&ctrl, &out) == SC_OK);
    check_out(&out);
    sc_ctrl_report_exec(&ctrl, (uint32_t)exec * 10000u);
}

static void rx(const sc_can_frame *f)
{
    (void)sc_ctrl_rx(&ctrl, f);
}

static void plant(uint8_t faults, const int8_t w[6])
{
    sc_proto_joint_state js;
    sc_proto_ft_sensor ft;
    sc_can_frame f, fj;
    unsigned i;
    int js_ok;
    if (faults & FZ_PF_PLANE_UP) {
        plane_dz += 0.001;
    }
    if (faults & FZ_PF_PLANE_DOWN) {
        plane_dz -= 0.001;
    }
    memset(&js, 0, sizeof js);
    memset(&ft, 0, sizeof ft);
    for (i = 0; i < 6u; ++i) {
        js.q_rad[i] = (sc_real)q[i];
        js.qd_radps[i] = (last_cmd.mode == SC_JOINT_MODE_VELOCITY && !dist.stuck) ? last_cmd.qd_radps[i] : (sc_real)0;
    }
    js.qd_radps[dist.drift_joint] += (sc_real)dist.drift_radps;
    js.step = step_no;
    js.drive_status = (uint8_t)(SC_DRIVE_ENABLED | dist.drive_status);
    ft.sensor_status = dist.sensor_status;
    plant_wrench(ft.wrench_sensor, w);
    ft.step = (faults & FZ_PF_STEP_MISMATCH) ? (uint16_t)(step_no + 1u) : step_no;
    if (faults & FZ_PF_SKIP) {
        (void)sc_e2e_tx_next(&tx_js);
    }
    last_counter_js = (faults & FZ_PF_REPEAT) ? last_counter_js : sc_e2e_tx_next(&tx_js);
    js_ok = sc_proto_encode_joint_state(&js, last_counter_js, &fj) == SC_OK;
    if (js_ok && !(faults & FZ_PF_DROP_JS)) {
        if (faults & FZ_PF_CORRUPT) {
            fj.data[5] ^= 0x01u;
        }
        rx(&fj);
    }
    if (!(faults & FZ_PF_DROP_FT) && sc_proto_encode_ft_sensor(&ft, sc_e2e_tx_next(&tx_ft), &f) == SC_OK) {
        rx(&f);
    }
    do_step(20u);
    for (i = 0; i < 6u; ++i) {
        if (last_cmd.mode == SC_JOINT_MODE_VELOCITY && !dist.stuck) {
            q[i] += (double)last_cmd.qd_radps[i] * 1e-6 * (double)params.period_us;
        }
        if (i == dist.drift_joint) {
            q[i] += dist.drift_radps * 1e-6 * (double)params.period_us;
        }
        if (q[i] > 8.0) { /* beyond every joint limit, inside the wire's range */
            q[i] = 8.0;
        } else if (q[i] < -8.0) {
            q[i] = -8.0;
        }
    }
    ++step_no;
}

static void send_task(sc_proto_msg *m, unsigned idx)
{
    sc_can_frame f;
    m->counter = sc_e2e_tx_next(&tx_task[idx]);
    if (sc_proto_encode(m, &f) == SC_OK && sc_secoc_sign(&op_tx, &f) == SC_OK) {
        rx(&f);
    }
}

static void task(const uint8_t o[5])
{
    static const double s = 0.70710678118654752;
    static const double normals[6][3] = {{0, 0, 1}, {0, -s, s}, {0, s, s}, {1, 0, 0}, {0, 0, -1}, {s, 0, s}};
    static const double dirs[4][3] = {{0, 0, -1}, {0, 0, 1}, {1, 0, 0}, {0, -s, -s}};
    sc_proto_msg m;
    unsigned i;
    memset(&m, 0, sizeof m);
    switch (o[0] % 6u) {
    case FZ_T_CMD:
        m.kind = SC_PROTO_TASK_CMD;
        /* 0..6, and (bit 7 of o[1]) PROGRAM with a count up to 19 (17..19: refused at ARM) */
        m.u.task_cmd.command = (o[1] & 0x80u) ? (uint8_t)SC_TASK_COMMAND_PROGRAM : (uint8_t)(o[1] % 7u);
        m.u.task_cmd.arg = (o[1] & 0x80u) ? (uint8_t)(o[2] % 20u) : o[2];
        send_task(&m, 0u);
        break;
    case FZ_T_CONFIG: {
        static const uint8_t masks[4] = {0x00u, 0x01u, 0x03u, 0x07u};
        const unsigned model = o[1] % 4u;
        m.kind = SC_PROTO_TASK_CONFIG;
        m.u.task_config.model = (uint8_t)model;
        m.u.task_config.vertices = (o[2] & 0x80u) ? (uint8_t)(o[2] & 0x0Fu) : masks[model];
        m.u.task_config.base_i = (uint8_t)(o[2] % 3u);
        m.u.task_config.motion_mode = (uint8_t)(o[3] % 3u);
        for (i = 0; i < 3u; ++i) {
            m.u.task_config.approach_dir_base[i] = (sc_real)dirs[o[4] % 4u][i];
        }
        m.u.task_config.approach_speed_mps = (sc_real)(0.002 + 0.0015 * (double)(o[3] >> 2));
        m.u.task_config.travel_max_m = (sc_real)(0.001 * (double)(o[4] >> 2) + 0.001);
        m.u.task_config.force_max_n = (sc_real)(10.0 + (double)(o[1] >> 2));
        m.u.task_config.speed_max_mps = (sc_real)0.1;
        send_task(&m, 1u);
        break;
    }
    case FZ_T_NORMAL:
        m.kind = SC_PROTO_TASK_NORMAL;
        m.u.task_normal.slot = (uint8_t)(o[1] % 3u);
        m.u.task_normal.vertex = (o[2] & 0x80u) ? (uint8_t)(o[2] % 8u) : m.u.task_normal.slot;
        for (i = 0; i < 3u; ++i) {
            m.u.task_normal.normal_base[i] = (sc_real)normals[o[3] % 6u][i];
        }
        if (o[4] & 1u) {
            m.u.task_normal.normal_base[0] += (sc_real)(0.002 * (double)(int8_t)o[4]);
        }
        send_task(&m, 2u);
        break;
    case FZ_T_FORCE:
        m.kind = SC_PROTO_TASK_FORCE;
        m.u.task_force.force_n[0] = (sc_real)(0.2 * (double)o[1]);
        m.u.task_force.force_n[1] = (sc_real)(0.2 * (double)o[2]);
        m.u.task_force.force_n[2] = (sc_real)(0.2 * (double)o[3]);
        send_task(&m, 3u);
        break;
    case FZ_T_SEGMENT: {
        /* a program segment: every condition kind and action, slots and
         * axes in and out of the task's range, values around the checks' bounds */
        static const double values[8] = {0.0, 0.5, 1.0, 3.0, 20.0, 0.002, 150.0, -2.0};
        m.kind = SC_PROTO_TASK_SEGMENT;
        m.u.task_segment.index = (uint8_t)(o[1] % 16u);
        m.u.task_segment.hold = (uint8_t)(o[2] & 15u);
        for (i = 0; i < 3u; ++i) {
            m.u.task_segment.force_n[i] = (sc_real)(0.2 * (double)((o[3] >> (2u * i)) & 63u));
        }
        for (i = 0; i < 2u; ++i) {
            const uint8_t b = (uint8_t)(o[4] + 91u * i);
            m.u.task_segment.cond[i].kind = (uint8_t)(b % 9u);
            m.u.task_segment.cond[i].arg = (uint8_t)((b >> 2) % 12u);
            m.u.task_segment.cond[i].action = (uint8_t)((b >> 4) % 5u);
            m.u.task_segment.cond[i].target = (uint8_t)((o[1] >> 4) + i);
            m.u.task_segment.cond[i].value = (sc_real)values[(b >> 5) & 7u];
        }
        send_task(&m, 5u);
        break;
    }
    default:
        m.kind = SC_PROTO_TASK_MOTION;
        m.u.task_motion.mode = (uint8_t)(o[1] % 3u);
        m.u.task_motion.slot = (uint8_t)(o[2] % 3u);
        m.u.task_motion.mask = (uint8_t)(o[3] & 63u);
        m.u.task_motion.segment = (o[2] & 0x80u) ? (uint8_t)(1u + (o[2] >> 3) % 16u) : 0u; /* a program segment's motion */
        for (i = 0; i < 6u; ++i) { /* bit 7 of o[1]: up to 0.128 (beyond the caps), else 0.0128 */
            m.u.task_motion.value[i] =
                (sc_real)(((o[1] & 0x80u) ? 1e-3 : 1e-4) * (double)(int8_t)(uint8_t)(o[4] + 37u * i));
        }
        send_task(&m, 4u);
        break;
    }
}

/* FZ_DISTURB: the plant's standing faults (bits FZ_D_*), d: joint and size */
static void disturb(uint8_t f, uint8_t d)
{
    dist.drive_status = (uint8_t)(((f & FZ_D_AT_LIMIT) ? SC_DRIVE_AT_JOINT_LIMIT : 0u) |
                                  ((f & FZ_D_WATCHDOG) ? SC_DRIVE_WATCHDOG_STOP : 0u));
    dist.sensor_status = (uint8_t)(((f & FZ_D_SENSOR_FAULT) ? SC_SENSOR_FAULT : 0u) |
                                   ((f & FZ_D_SATURATED) ? SC_SENSOR_SATURATED : 0u));
    dist.stuck = (f & FZ_D_STUCK) != 0u;
    dist.drift_joint = d % 6u;
    dist.drift_radps = (f & FZ_D_DRIFT) ? 0.02 * (double)((int)(d >> 3) - 16) : 0.0;
    if (f & FZ_D_PLANE_DROP) {
        plane_dz -= 0.02;
    }
    if (f & FZ_D_JOINT_JUMP) {
        const double jump = 0.5 * (double)(1u + ((d >> 3) & 15u));
        q[d % 6u] += (d & 0x80u) ? -jump : jump;
    }
}

static int one_record(reader *r, uint8_t op)
{
    uint8_t b[80];
    sc_can_frame f;
    switch (op % FZ_OP_COUNT) {
    case FZ_STEP:
        if (!take(r, b)) {
            return 0;
        }
        do_step(b[0]);
        break;
    case FZ_RAW: {
        static const uint8_t lens[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
        if (!take_n(r, b, 4u)) {
            return 0;
        }
        memset(&f, 0, sizeof f);
        f.id = (uint32_t)((b[1] << 8) | b[0]) & 0x7FFu;
        f.len = lens[b[2] % 16u];
        f.flags = (uint8_t)(b[3] & 7u);
        if (!take_n(r, f.data, f.len)) {
            return 0;
        }
        rx(&f);
        break;
    }
    case FZ_SEALED: {
        const sc_proto_info *info;
        if (!take(r, b)) {
            return 0;
        }
        info = sc_proto_msg_info((sc_proto_kind)(b[0] % 10u));
        if (info == NULL) {
            return 0;
        }
        memset(&f, 0, sizeof f);
        f.id = info->id;
        f.len = info->len;
        f.flags = SC_CAN_FLAG_FD | SC_CAN_FLAG_BRS;
        if (!take_n(r, f.data, f.len)) {
            return 0;
        }
        (void)sc_e2e_seal(&f);
        rx(&f);
        break;
    }
    case FZ_PLANT: {
        int8_t w[6];
        unsigned i;
        if (!take_n(r, b, 7u)) {
            return 0;
        }
        for (i = 0; i < 6u; ++i) {
            w[i] = (int8_t)b[1 + i];
        }
        plant(b[0], w);
        break;
    }
    case FZ_TASK:
        if (!take_n(r, b, 5u)) {
            return 0;
        }
        task(b);
        break;
    case FZ_BUS:
        if (!take(r, b)) {
            return 0;
        }
        sc_ctrl_bus_error(&ctrl, (sc_status)(b[0] % (unsigned)SC_STATUS_COUNT));
        break;
    case FZ_PARAMS:
        if (!take_n(r, b, 4u)) {
            return 0;
        }
        setup(b);
        memset(&last_cmd, 0, sizeof last_cmd);
        break;
    case FZ_DISTURB:
        if (!take_n(r, b, 2u)) {
            return 0;
        }
        disturb(b[0], b[1]);
        break;
    case FZ_ERRFRM:
        if (!take(r, b)) {
            return 0;
        }
        memset(&f, 0, sizeof f);
        f.id = b[0];
        f.len = 8u;
        f.flags = SC_CAN_FLAG_ERR;
        rx(&f);
        break;
    default:
        break;
    }
    return 1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    reader r;
    uint8_t op;
    r.p = data;
    r.n = size;
    setup(NULL);
    memset(&last_cmd, 0, sizeof last_cmd);
    states_seen = 0;
    faults_seen = 0;
    steps = 0;
    step_checked = 0;
    q_jumped = 0;
    while (steps < FZ_MAX_STEPS && take(&r, &op)) {
        if (op % FZ_OP_COUNT == FZ_REPEAT) {
            uint8_t n, next;
            unsigned i;
            reader saved;
            if (!take(&r, &n) || !take(&r, &next)) {
                break;
            }
            saved = r;
            for (i = 0; i <= (unsigned)(n % 64u) && steps < FZ_MAX_STEPS; ++i) {
                r = saved;
                if (!one_record(&r, next)) {
                    break;
                }
            }
            continue;
        }
        if (!one_record(&r, op)) {
            break;
        }
    }
    ++inputs;
    inputs_jumped += q_jumped ? 1u : 0u;
    total_steps += steps;
    fz_table_mask(&states_tab, states_seen);
    fz_table_mask(&faults_tab, faults_seen);
    if (getenv("FUZZ_CTRL_TRACE") != NULL) {
        fprintf(stderr, "fuzz_ctrl: %zu bytes, states seen 0x%02x, faults seen 0x%05x, %u cycles\n", size,
                states_seen, faults_seen, (unsigned)sc_ctrl_diagnostics(&ctrl)->cycle);
    }
    return 0;
}
