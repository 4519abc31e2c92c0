/* proto_codec: the C side of the Python cross-checks (the pytest files in tests/protocol).
 * Reads commands on stdin, one per line, answers one line each:
 *
 *   E NAME COUNTER sig=value ...  encode (DBC signal names; missing ones 0)
 *        -> OK ID LEN HEXBYTES   |  ERR STATUS_NAME
 *   D ID HEXBYTES                 decode an FD frame (ID in hex)
 *        -> OK NAME COUNTER sig=value ...  |  ERR STATUS_NAME
 *   I    -> one line per message: NAME ID LEN CYCLE_MS, then END
 *
 * Over a real bus (SocketCAN):
 *   proto_codec send IFNAME            E lines from stdin, each frame sent
 *        -> OK ID LEN HEXBYTES | ERR STATUS_NAME message
 *   proto_codec recv IFNAME N TIMEOUT_MS  receive N protocol frames
 *        -> TS_NS followed by the D answer, per frame; ERR on a timeout
 *
 * The table below says which struct field carries which DBC signal: it is
 * what the cross-check verifies (together with the bytes). */
#include <errno.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "seamctl/protocol.h"
#include "seamctl/port_socketcan.h"

typedef struct {
    const char *signal;
    char type;       /* 'r' sc_real, 'b' uint8_t, 'h' uint16_t, 'w' uint32_t */
    size_t offset;   /* within the message struct */
} field;

#define FR(S, T, F) {S, 'r', offsetof(T, F)}
#define FB(S, T, F) {S, 'b', offsetof(T, F)}
#define FH(S, T, F) {S, 'h', offsetof(T, F)}
#define FW(S, T, F) {S, 'w', offsetof(T, F)}
#define END {NULL, 0, 0}

static const field f_joint_cmd[] = {
    FR("qd1", sc_proto_joint_cmd, qd_radps[0]), FR("qd2", sc_proto_joint_cmd, qd_radps[1]),
    FR("qd3", sc_proto_joint_cmd, qd_radps[2]), FR("qd4", sc_proto_joint_cmd, qd_radps[3]),
    FR("qd5", sc_proto_joint_cmd, qd_radps[4]), FR("qd6", sc_proto_joint_cmd, qd_radps[5]),
    FH("step", sc_proto_joint_cmd, step), FB("mode", sc_proto_joint_cmd, mode), END};
static const field f_joint_state[] = {
    FR("q1", sc_proto_joint_state, q_rad[0]), FR("q2", sc_proto_joint_state, q_rad[1]),
    FR("q3", sc_proto_joint_state, q_rad[2]), FR("q4", sc_proto_joint_state, q_rad[3]),
    FR("q5", sc_proto_joint_state, q_rad[4]), FR("q6", sc_proto_joint_state, q_rad[5]),
    FR("qd1", sc_proto_joint_state, qd_radps[0]), FR("qd2", sc_proto_joint_state, qd_radps[1]),
    FR("qd3", sc_proto_joint_state, qd_radps[2]), FR("qd4", sc_proto_joint_state, qd_radps[3]),
    FR("qd5", sc_proto_joint_state, qd_radps[4]), FR("qd6", sc_proto_joint_state, qd_radps[5]),
    FR("tau1", sc_proto_joint_state, tau_nm[0]), FR("tau2", sc_proto_joint_state, tau_nm[1]),
    FR("tau3", sc_proto_joint_state, tau_nm[2]), FR("tau4", sc_proto_joint_state, tau_nm[3]),
    FR("tau5", sc_proto_joint_state, tau_nm[4]), FR("tau6", sc_proto_joint_state, tau_nm[5]),
    FH("step", sc_proto_joint_state, step), FB("drive_status", sc_proto_joint_state, drive_status), END};
static const field f_ft_sensor[] = {
    FR("fx", sc_proto_ft_sensor, wrench_sensor[0]), FR("fy", sc_proto_ft_sensor, wrench_sensor[1]),
    FR("fz", sc_proto_ft_sensor, wrench_sensor[2]), FR("mx", sc_proto_ft_sensor, wrench_sensor[3]),
    FR("my", sc_proto_ft_sensor, wrench_sensor[4]), FR("mz", sc_proto_ft_sensor, wrench_sensor[5]),
    FH("step", sc_proto_ft_sensor, step), FB("sensor_status", sc_proto_ft_sensor, sensor_status), END};
static const field f_ctrl_status[] = {
    FB("state", sc_proto_ctrl_status, state), FB("model", sc_proto_ctrl_status, model),
    FB("fault", sc_proto_ctrl_status, fault), FB("contacts", sc_proto_ctrl_status, contacts),
    FR("f1", sc_proto_ctrl_status, force_n[0]), FR("f2", sc_proto_ctrl_status, force_n[1]),
    FR("f3", sc_proto_ctrl_status, force_n[2]), FR("residual", sc_proto_ctrl_status, residual_n),
    FW("cycle", sc_proto_ctrl_status, cycle), FH("rx_errors", sc_proto_ctrl_status, rx_errors),
    FH("stale", sc_proto_ctrl_status, stale), FH("late", sc_proto_ctrl_status, late),
    FR("exec_us", sc_proto_ctrl_status, exec_us), FR("travel", sc_proto_ctrl_status, travel_m),
    FH("rx_dropped", sc_proto_ctrl_status, rx_dropped),
    FH("rejects", sc_proto_ctrl_status, rejects), FH("reject_id", sc_proto_ctrl_status, reject_id),
    FB("reject_reason", sc_proto_ctrl_status, reject_reason), FB("reject_window", sc_proto_ctrl_status, reject_window),
    FB("reset_refused", sc_proto_ctrl_status, reset_refused),
    FW("epoch", sc_proto_ctrl_status, epoch), FW("task_fv", sc_proto_ctrl_status, task_fv),
    FB("segment", sc_proto_ctrl_status, segment), FB("segment_event", sc_proto_ctrl_status, segment_event), END};
static const field f_drive_status[] = {
    FW("epoch", sc_proto_drive_status, epoch), FH("rejected", sc_proto_drive_status, rejected),
    FH("reject_id", sc_proto_drive_status, reject_id), FB("reject_reason", sc_proto_drive_status, reject_reason), END};
static const field f_ctrl_model[] = {
    FR("sigma", sc_proto_ctrl_model, sigma_rad), FR("d1", sc_proto_ctrl_model, d1_m),
    FR("d2", sc_proto_ctrl_model, d2_m),
    FR("qd1", sc_proto_ctrl_model, rate[0]), FR("qd2", sc_proto_ctrl_model, rate[1]),
    FR("qd3", sc_proto_ctrl_model, rate[2]), FR("qd4", sc_proto_ctrl_model, rate[3]),
    FR("qd5", sc_proto_ctrl_model, rate[4]), FR("qd6", sc_proto_ctrl_model, rate[5]),
    FR("n1x", sc_proto_ctrl_model, normal_base[0][0]), FR("n1y", sc_proto_ctrl_model, normal_base[0][1]),
    FR("n1z", sc_proto_ctrl_model, normal_base[0][2]), FR("n2x", sc_proto_ctrl_model, normal_base[1][0]),
    FR("n2y", sc_proto_ctrl_model, normal_base[1][1]), FR("n2z", sc_proto_ctrl_model, normal_base[1][2]),
    FR("n3x", sc_proto_ctrl_model, normal_base[2][0]), FR("n3y", sc_proto_ctrl_model, normal_base[2][1]),
    FR("n3z", sc_proto_ctrl_model, normal_base[2][2]),
    FR("fsp1", sc_proto_ctrl_model, force_setpoint_n[0]), FR("fsp2", sc_proto_ctrl_model, force_setpoint_n[1]),
    FR("fsp3", sc_proto_ctrl_model, force_setpoint_n[2]), FB("model_status", sc_proto_ctrl_model, model_status),
    FB("program_error", sc_proto_ctrl_model, program_error),
    FB("program_error_segment", sc_proto_ctrl_model, program_error_segment), END};
static const field f_task_cmd[] = {
    FB("command", sc_proto_task_cmd, command), FB("arg", sc_proto_task_cmd, arg), END};
static const field f_task_config[] = {
    FB("model", sc_proto_task_config, model), FB("vertices", sc_proto_task_config, vertices),
    FB("base_i", sc_proto_task_config, base_i), FB("motion_mode", sc_proto_task_config, motion_mode),
    FR("approach_speed", sc_proto_task_config, approach_speed_mps),
    FR("approach_x", sc_proto_task_config, approach_dir_base[0]),
    FR("approach_y", sc_proto_task_config, approach_dir_base[1]),
    FR("approach_z", sc_proto_task_config, approach_dir_base[2]),
    FR("travel_max", sc_proto_task_config, travel_max_m), FR("force_max", sc_proto_task_config, force_max_n),
    FR("speed_max", sc_proto_task_config, speed_max_mps), END};
static const field f_task_normal[] = {
    FB("slot", sc_proto_task_normal, slot), FB("vertex", sc_proto_task_normal, vertex),
    FR("nx", sc_proto_task_normal, normal_base[0]), FR("ny", sc_proto_task_normal, normal_base[1]),
    FR("nz", sc_proto_task_normal, normal_base[2]), END};
static const field f_task_force[] = {
    FR("f1", sc_proto_task_force, force_n[0]), FR("f2", sc_proto_task_force, force_n[1]),
    FR("f3", sc_proto_task_force, force_n[2]), END};
static const field f_task_motion[] = {
    FB("mode", sc_proto_task_motion, mode), FB("slot", sc_proto_task_motion, slot),
    FB("mask", sc_proto_task_motion, mask), FB("segment", sc_proto_task_motion, segment),
    FR("v1", sc_proto_task_motion, value[0]), FR("v2", sc_proto_task_motion, value[1]),
    FR("v3", sc_proto_task_motion, value[2]), FR("v4", sc_proto_task_motion, value[3]),
    FR("v5", sc_proto_task_motion, value[4]), FR("v6", sc_proto_task_motion, value[5]), END};
#define SEG_COND_FIELDS(N, K)                                                                 \
    FB("kind" #N, sc_proto_task_segment, cond[K].kind), FB("arg" #N, sc_proto_task_segment, cond[K].arg), \
        FB("action" #N, sc_proto_task_segment, cond[K].action),                                \
        FB("target" #N, sc_proto_task_segment, cond[K].target), FR("value" #N, sc_proto_task_segment, cond[K].value)
static const field f_task_segment[] = {
    FB("index", sc_proto_task_segment, index), FB("hold", sc_proto_task_segment, hold),
    FR("f1", sc_proto_task_segment, force_n[0]), FR("f2", sc_proto_task_segment, force_n[1]),
    FR("f3", sc_proto_task_segment, force_n[2]),
    SEG_COND_FIELDS(1, 0), SEG_COND_FIELDS(2, 1), SEG_COND_FIELDS(3, 2), END};

static const field *const fields[SC_PROTO_MSG_COUNT] = {
    f_joint_cmd, f_joint_state, f_joint_state /* _SEC */, f_ft_sensor, f_ft_sensor /* _SEC */, f_drive_status,
    f_ctrl_status, f_ctrl_model,
    f_task_cmd, f_task_config, f_task_normal, f_task_force, f_task_motion, f_task_segment};

static sc_proto_kind kind_by_name(const char *name)
{
    unsigned k;
    for (k = 0; k < (unsigned)SC_PROTO_MSG_COUNT; ++k) {
        if (strcmp(sc_proto_msg_info((sc_proto_kind)k)->name, name) == 0) {
            return (sc_proto_kind)k;
        }
    }
    return SC_PROTO_MSG_COUNT;
}

static int set_field(sc_proto_msg *m, const char *sig, const char *value)
{
    const field *f;
    unsigned char *base = (unsigned char *)&m->u;
    for (f = fields[m->kind]; f->signal != NULL; ++f) {
        if (strcmp(f->signal, sig) == 0) {
            char *end;
            if (f->type == 'r') {
                const sc_real v = (sc_real)strtod(value, &end);
                memcpy(base + f->offset, &v, sizeof v);
            } else {
                const unsigned long v = strtoul(value, &end, 10);
                if (f->type == 'b') {
                    const uint8_t x = (uint8_t)v;
                    memcpy(base + f->offset, &x, 1u);
                } else if (f->type == 'h') {
                    const uint16_t x = (uint16_t)v;
                    memcpy(base + f->offset, &x, 2u);
                } else {
                    const uint32_t x = (uint32_t)v;
                    memcpy(base + f->offset, &x, 4u);
                }
            }
            return *end == '\0';
        }
    }
    return 0;
}

static void print_fields(const sc_proto_msg *m)
{
    const field *f;
    const unsigned char *base = (const unsigned char *)&m->u;
    for (f = fields[m->kind]; f->signal != NULL; ++f) {
        if (f->type == 'r') {
            sc_real v;
            memcpy(&v, base + f->offset, sizeof v);
            printf(" %s=%.17g", f->signal, (double)v);
        } else if (f->type == 'b') {
            printf(" %s=%u", f->signal, (unsigned)base[f->offset]);
        } else if (f->type == 'h') {
            uint16_t x;
            memcpy(&x, base + f->offset, 2u);
            printf(" %s=%u", f->signal, (unsigned)x);
        } else {
            uint32_t x;
            memcpy(&x, base + f->offset, 4u);
            printf(" %s=%lu", f->signal, (unsigned long)x);
        }
    }
}

static void print_frame(const sc_can_frame *f)
{
    unsigned i;
    printf("OK %03X %u ", (unsigned)f->id, (unsigned)f->len);
    for (i = 0; i < f->len; ++i) {
        printf("%02X", (unsigned)f->data[i]);
    }
}

/* "E NAME COUNTER sig=v ..." -> frame; prints ERR itself on failure */
static sc_status encode_line(char *line, sc_can_frame *out)
{
    sc_proto_msg m;
    char *tok = strtok(line, " \t\n");
    sc_status st;
    memset(&m, 0, sizeof m);
    tok = strtok(NULL, " \t\n");
    m.kind = tok != NULL ? kind_by_name(tok) : SC_PROTO_MSG_COUNT;
    if (m.kind == SC_PROTO_MSG_COUNT || (tok = strtok(NULL, " \t\n")) == NULL) {
        printf("ERR usage");
        return SC_ERR_BAD_PARAM;
    }
    m.counter = (uint8_t)strtoul(tok, NULL, 10);
    while ((tok = strtok(NULL, " \t\n")) != NULL) {
        char *eq = strchr(tok, '=');
        if (eq == NULL) {
            printf("ERR usage");
            return SC_ERR_BAD_PARAM;
        }
        *eq = '\0';
        if (!set_field(&m, tok, eq + 1)) {
            printf("ERR unknown_signal_%s", tok);
            return SC_ERR_BAD_PARAM;
        }
    }
    st = sc_proto_encode(&m, out);
    if (st != SC_OK) {
        printf("ERR %s", sc_status_name(st));
    }
    return st;
}

static void decode_and_print(const sc_can_frame *f)
{
    sc_proto_msg m;
    const sc_status st = sc_proto_decode(f, &m);
    if (st != SC_OK) {
        printf("ERR %s", sc_status_name(st));
        return;
    }
    printf("OK %s %u", sc_proto_msg_info(m.kind)->name, (unsigned)m.counter);
    print_fields(&m);
}

static int hexval(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

static void decode_line(char *line)
{
    sc_can_frame f;
    char *tok = strtok(line, " \t\n");
    size_t i, n;
    memset(&f, 0, sizeof f);
    tok = strtok(NULL, " \t\n");
    if (tok == NULL) {
        printf("ERR usage");
        return;
    }
    f.id = (uint32_t)strtoul(tok, NULL, 16);
    f.flags = SC_CAN_FLAG_FD | SC_CAN_FLAG_BRS;
    tok = strtok(NULL, " \t\n");
    n = tok != NULL ? strlen(tok) : 0u;
    if (n % 2u != 0u || n / 2u > SC_CAN_MAX_LEN) {
        printf("ERR usage");
        return;
    }
    for (i = 0; i < n / 2u; ++i) {
        const int hi = hexval(tok[2u * i]), lo = hexval(tok[2u * i + 1u]);
        if (hi < 0 || lo < 0) {
            printf("ERR usage");
            return;
        }
        f.data[i] = (uint8_t)(hi * 16 + lo);
    }
    f.len = (uint8_t)(n / 2u);
    decode_and_print(&f);
}

static int open_bus(sc_socketcan *s, sc_can_port *p, const char *ifname, int receive)
{
    uint32_t ids[SC_PROTO_MSG_COUNT];
    sc_socketcan_config cfg;
    unsigned k;
    sc_status st;
    for (k = 0; k < (unsigned)SC_PROTO_MSG_COUNT; ++k) {
        ids[k] = sc_proto_msg_info((sc_proto_kind)k)->id;
    }
    cfg.ifname = ifname;
    cfg.rx_ids = receive ? ids : NULL;
    cfg.n_rx_ids = receive ? (uint32_t)SC_PROTO_MSG_COUNT : 0u;
    cfg.send_timeout_us = 0u;
    st = sc_socketcan_open(s, p, &cfg);
    if (st != SC_OK) {
        fprintf(stderr, "proto_codec: %s: %s\n", sc_status_name(st), s->message);
        return 0;
    }
    return 1;
}

int main(int argc, char **argv)
{
    static char line[4096];
    if (argc >= 3 && strcmp(argv[1], "send") == 0) {
        sc_socketcan s;
        sc_can_port p;
        if (!open_bus(&s, &p, argv[2], 0)) {
            return 2;
        }
        while (fgets(line, sizeof line, stdin) != NULL) {
            sc_can_frame f;
            if (encode_line(line, &f) == SC_OK) {
                const sc_status st = p.send(&p, &f);
                if (st == SC_OK) {
                    print_frame(&f);
                } else {
                    printf("ERR %s %s", sc_status_name(st), s.message);
                }
            }
            printf("\n");
            fflush(stdout);
        }
        p.close(&p);
        return 0;
    }
    if (argc >= 5 && strcmp(argv[1], "recv") == 0) {
        sc_socketcan s;
        sc_can_port p;
        const long n = strtol(argv[3], NULL, 10);
        const uint32_t timeout_us = (uint32_t)(strtoul(argv[4], NULL, 10) * 1000u);
        long i;
        if (!open_bus(&s, &p, argv[2], 1)) {
            return 2;
        }
        printf("READY\n");
        fflush(stdout);
        for (i = 0; i < n; ++i) {
            sc_can_frame f;
            const sc_status st = p.recv(&p, &f, timeout_us);
            if (st != SC_OK) {
                printf("ERR %s\n", sc_status_name(st));
                break;
            }
            printf("%llu ", (unsigned long long)f.timestamp_ns);
            decode_and_print(&f);
            printf("\n");
            fflush(stdout);
        }
        p.close(&p);
        return 0;
    }
    while (fgets(line, sizeof line, stdin) != NULL) {
        if (line[0] == 'E') {
            sc_can_frame f;
            if (encode_line(line, &f) == SC_OK) {
                print_frame(&f);
            }
        } else if (line[0] == 'D') {
            decode_line(line);
        } else if (line[0] == 'I') {
            unsigned k;
            for (k = 0; k < (unsigned)SC_PROTO_MSG_COUNT; ++k) {
                const sc_proto_info *info = sc_proto_msg_info((sc_proto_kind)k);
                printf("%s %03X %u %u\n", info->name, (unsigned)info->id, (unsigned)info->len,
                       (unsigned)info->cycle_ms);
            }
            printf("END");
        } else {
            printf("ERR usage");
        }
        printf("\n");
        fflush(stdout);
    }
    (void)errno;
    return 0;
}
