/*
 * libFuzzer target of the protocol decoders: raw frames of any ID (or a
 * protocol ID), any length 0..64, any flags, any payload, optionally with a
 * correct E2E CRC, through every typed decoder sc_proto_decode_<msg>() and
 * sc_proto_decode(). Checks the decoder contract (seamctl/protocol.h): a
 * status of the contract, *msg and *counter zeroed on failure, the typed
 * decoder of the frame's ID agreeing with sc_proto_decode(), every other
 * typed decoder refusing the frame, and on success the round trip: the
 * message encodes, and decodes again to the same message. Any violation
 * aborts. At exit: how many frames ended in each status and how many
 * decoded as each message. Input (a short input is padded with zeros):
 *   i0 i1   id = (i1 << 8 | i0) & 0x7FF; bit 7 of i1: the ID of message i0 % SC_PROTO_MSG_COUNT
 *   l       length l % 65
 *   f       flags f & 7 (SC_CAN_FLAG_*)
 *   s       bit 0: seal (correct CRC in the last two bytes)
 *   d...    the payload
 * FUZZ_PROTO_SEED=DIR: writes one valid frame per message into DIR first.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_stats.h"
#include "seamctl/protocol.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerInitialize(int *argc, char ***argv);

#define CHECK(cond) FZ_CHECK("fuzz_proto", cond)

#define HDR 5u

/* the statuses of the decoder contract (any other aborts) */
static const char *status_name(unsigned i)
{
    const int in_contract = i == (unsigned)SC_OK || i == (unsigned)SC_ERR_BAD_FRAME || i == (unsigned)SC_ERR_CRC ||
                            i == (unsigned)SC_ERR_RANGE;
    return in_contract ? sc_status_name((sc_status)i) : NULL;
}
static const char *kind_name(unsigned i)
{
    const sc_proto_info *info = sc_proto_msg_info((sc_proto_kind)i);
    return info != NULL ? info->name : NULL;
}
static fz_table status_tab = {"statuses", 32u, status_name, {0}};
static fz_table kind_tab = {"messages decoded", 32u, kind_name, {0}};
static unsigned long long frames;

static void print_stats(void)
{
    fprintf(stderr, "fuzz_proto: %llu frames\n", frames);
    fz_table_print(stderr, "fuzz_proto", &status_tab);
    fz_table_print(stderr, "fuzz_proto", &kind_tab);
}

static void write_seeds(const char *dir)
{
    unsigned k;
    for (k = 0; k < (unsigned)SC_PROTO_MSG_COUNT; ++k) {
        sc_proto_msg m;
        sc_can_frame f;
        uint8_t buf[HDR + SC_CAN_MAX_LEN];
        char path[1024];
        FILE *out;
        memset(&m, 0, sizeof m);
        m.kind = (sc_proto_kind)k;
        m.counter = (uint8_t)(k + 1u);
        if (sc_proto_encode(&m, &f) != SC_OK) {
            continue; /* zero is outside this message's ranges */
        }
        buf[0] = (uint8_t)k;
        buf[1] = 0x80u;
        buf[2] = f.len;
        buf[3] = f.flags;
        buf[4] = 0u;
        memcpy(buf + HDR, f.data, f.len);
        (void)snprintf(path, sizeof path, "%s/%s", dir, kind_name(k));
        out = fopen(path, "wb");
        if (out == NULL || fwrite(buf, 1u, HDR + f.len, out) != HDR + f.len) {
            perror(path);
            exit(1);
        }
        fclose(out);
    }
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    const char *seed = getenv("FUZZ_PROTO_SEED");
    (void)argc;
    (void)argv;
    if (seed != NULL) {
        write_seeds(seed);
    }
    (void)atexit(print_stats);
    return 0;
}

/* the typed decoder of kind k into m; *n: the size of its union member */
static sc_status decode_as(unsigned k, const sc_can_frame *f, sc_proto_msg *m, size_t *n)
{
    sc_status st;
    switch (k) {
    case SC_PROTO_JOINT_CMD: st = sc_proto_decode_joint_cmd(f, &m->u.joint_cmd, &m->counter); *n = sizeof m->u.joint_cmd; break;
    case SC_PROTO_JOINT_STATE: st = sc_proto_decode_joint_state(f, &m->u.joint_state, &m->counter); *n = sizeof m->u.joint_state; break;
    case SC_PROTO_JOINT_STATE_SEC: st = sc_proto_decode_joint_state_sec(f, &m->u.joint_state, &m->counter); *n = sizeof m->u.joint_state; break;
    case SC_PROTO_FT_SENSOR: st = sc_proto_decode_ft_sensor(f, &m->u.ft_sensor, &m->counter); *n = sizeof m->u.ft_sensor; break;
    case SC_PROTO_FT_SENSOR_SEC: st = sc_proto_decode_ft_sensor_sec(f, &m->u.ft_sensor, &m->counter); *n = sizeof m->u.ft_sensor; break;
    case SC_PROTO_DRIVE_STATUS: st = sc_proto_decode_drive_status(f, &m->u.drive_status, &m->counter); *n = sizeof m->u.drive_status; break;
    case SC_PROTO_CTRL_STATUS: st = sc_proto_decode_ctrl_status(f, &m->u.ctrl_status, &m->counter); *n = sizeof m->u.ctrl_status; break;
    case SC_PROTO_CTRL_MODEL: st = sc_proto_decode_ctrl_model(f, &m->u.ctrl_model, &m->counter); *n = sizeof m->u.ctrl_model; break;
    case SC_PROTO_TASK_CMD: st = sc_proto_decode_task_cmd(f, &m->u.task_cmd, &m->counter); *n = sizeof m->u.task_cmd; break;
    case SC_PROTO_TASK_CONFIG: st = sc_proto_decode_task_config(f, &m->u.task_config, &m->counter); *n = sizeof m->u.task_config; break;
    case SC_PROTO_TASK_NORMAL: st = sc_proto_decode_task_normal(f, &m->u.task_normal, &m->counter); *n = sizeof m->u.task_normal; break;
    case SC_PROTO_TASK_FORCE: st = sc_proto_decode_task_force(f, &m->u.task_force, &m->counter); *n = sizeof m->u.task_force; break;
    case SC_PROTO_TASK_MOTION: st = sc_proto_decode_task_motion(f, &m->u.task_motion, &m->counter); *n = sizeof m->u.task_motion; break;
    default: st = sc_proto_decode_task_segment(f, &m->u.task_segment, &m->counter); *n = sizeof m->u.task_segment; break;
    }
    m->kind = (sc_proto_kind)k;
    return st;
}

/* the first n bytes of the union (a member, or all of it) and the counter zero */
static int zeroed(const sc_proto_msg *m, size_t n)
{
    const uint8_t *p = (const uint8_t *)&m->u;
    size_t i;
    for (i = 0; i < n; ++i) {
        if (p[i] != 0u) {
            return 0;
        }
    }
    return m->counter == 0u;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uint8_t in[HDR + SC_CAN_MAX_LEN];
    sc_can_frame f, g;
    sc_proto_msg any, typed, again;
    sc_proto_kind kind;
    sc_status st;
    unsigned k;
    memset(in, 0, sizeof in);
    memcpy(in, data, size < sizeof in ? size : sizeof in);
    memset(&f, 0, sizeof f);
    if (in[1] & 0x80u) {
        f.id = sc_proto_msg_info((sc_proto_kind)(in[0] % (unsigned)SC_PROTO_MSG_COUNT))->id;
    } else {
        f.id = ((uint32_t)in[1] << 8 | in[0]) & 0x7FFu;
    }
    f.len = (uint8_t)(in[2] % (SC_CAN_MAX_LEN + 1u));
    f.flags = (uint8_t)(in[3] & 7u);
    memcpy(f.data, in + HDR, SC_CAN_MAX_LEN);
    if ((in[4] & 1u) && f.len >= 2u) {
        CHECK(sc_e2e_seal(&f) == SC_OK);
    }
    ++frames;

    memset(&any, 0xA5, sizeof any);
    st = sc_proto_decode(&f, &any);
    fz_table_hit(&status_tab, (unsigned)st);
    CHECK(st == SC_OK || st == SC_ERR_BAD_FRAME || st == SC_ERR_CRC || st == SC_ERR_RANGE);
    kind = sc_proto_kind_of(f.id);
    if (st != SC_OK) {
        CHECK(any.kind == SC_PROTO_MSG_COUNT && zeroed(&any, sizeof any.u));
    } else {
        CHECK(any.kind == kind && kind < SC_PROTO_MSG_COUNT);
        fz_table_hit(&kind_tab, (unsigned)kind);
    }
    for (k = 0; k < (unsigned)SC_PROTO_MSG_COUNT; ++k) {
        sc_status ts;
        size_t n = 0;
        memset(&typed, 0xA5, sizeof typed);
        ts = decode_as(k, &f, &typed, &n);
        CHECK(ts == SC_OK || ts == SC_ERR_BAD_FRAME || ts == SC_ERR_CRC || ts == SC_ERR_RANGE);
        if (k == (unsigned)kind) {
            CHECK(ts == st);
        } else {
            CHECK(ts == SC_ERR_BAD_FRAME); /* another message's ID */
        }
        if (ts != SC_OK) {
            CHECK(zeroed(&typed, n));
        } else {
            CHECK(memcmp(&typed.u, &any.u, n) == 0 && typed.counter == any.counter);
        }
    }
    if (st == SC_OK) {
        /* the round trip: what was accepted encodes, and decodes to itself */
        CHECK(sc_proto_encode(&any, &g) == SC_OK);
        CHECK(g.id == f.id && g.len == f.len);
        memset(&again, 0xA5, sizeof again);
        CHECK(sc_proto_decode(&g, &again) == SC_OK);
        CHECK(again.kind == any.kind && again.counter == any.counter);
        CHECK(memcmp(&again.u, &any.u, sizeof any.u) == 0); /* both start as 0xA5 */
    }
    return 0;
}
