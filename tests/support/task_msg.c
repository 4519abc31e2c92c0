/* The task side's TASK_* messages (see task_msg.h). */
#include "task_msg.h"

#include <string.h>

static unsigned tx_index(sc_proto_kind kind)
{
    switch (kind) {
    case SC_PROTO_TASK_CONFIG:
        return 1u;
    case SC_PROTO_TASK_NORMAL:
        return 2u;
    case SC_PROTO_TASK_FORCE:
        return 3u;
    case SC_PROTO_TASK_MOTION:
        return 4u;
    case SC_PROTO_TASK_SEGMENT:
        return 5u;
    default:
        return 0u;
    }
}

static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

void task_keys_make(uint64_t seed, task_keys *k)
{
    uint64_t x = seed;
    unsigned i;
    for (i = 0; i < SC_SECOC_KEY_LEN; ++i) {
        k->operator_key[i] = (uint8_t)(splitmix64(&x) >> 56);
        k->drive_key[i] = (uint8_t)(splitmix64(&x) >> 56);
    }
    k->ctrl_epoch = (uint32_t)(splitmix64(&x) >> 32) | 1u;
    k->drive_epoch = (uint32_t)(splitmix64(&x) >> 32) | 1u;
    for (i = 0; i < SC_SECOC_KEY_LEN; ++i) { /* drawn last: the other keys stay what recorded runs used */
        k->sensor_key[i] = (uint8_t)(splitmix64(&x) >> 56);
    }
}

sc_status task_msg_encode(sc_e2e_tx tx[TASK_TX_COUNT], sc_secoc_tx *sec, sc_proto_msg *m, sc_can_frame *f)
{
    sc_status st;
    m->counter = sc_e2e_tx_next(&tx[tx_index(m->kind)]);
    st = sc_proto_encode(m, f);
    if (st == SC_OK && sec != NULL) {
        st = sc_secoc_sign(sec, f);
    }
    return st;
}

void task_msg_cmd(sc_proto_msg *m, uint8_t command)
{
    memset(m, 0, sizeof *m);
    m->kind = SC_PROTO_TASK_CMD;
    m->u.task_cmd.command = command;
}

void task_msg_config(sc_proto_msg *m, uint8_t model, uint8_t vertices, uint8_t base_i, uint8_t motion_mode,
                     const double approach_dir_base[3], double approach_speed_mps, double travel_max_m,
                     double force_max_n, double speed_max_mps)
{
    unsigned i;
    memset(m, 0, sizeof *m);
    m->kind = SC_PROTO_TASK_CONFIG;
    m->u.task_config.model = model;
    m->u.task_config.vertices = vertices;
    m->u.task_config.base_i = base_i;
    m->u.task_config.motion_mode = motion_mode;
    m->u.task_config.approach_speed_mps = (sc_real)approach_speed_mps;
    for (i = 0; i < 3u; ++i) {
        m->u.task_config.approach_dir_base[i] = (sc_real)approach_dir_base[i];
    }
    m->u.task_config.travel_max_m = (sc_real)travel_max_m;
    m->u.task_config.force_max_n = (sc_real)force_max_n;
    m->u.task_config.speed_max_mps = (sc_real)speed_max_mps;
}

void task_msg_normal(sc_proto_msg *m, uint8_t slot, uint8_t vertex, const double normal_base[3])
{
    unsigned i;
    memset(m, 0, sizeof *m);
    m->kind = SC_PROTO_TASK_NORMAL;
    m->u.task_normal.slot = slot;
    m->u.task_normal.vertex = vertex;
    for (i = 0; i < 3u; ++i) {
        m->u.task_normal.normal_base[i] = (sc_real)normal_base[i];
    }
}

void task_msg_force(sc_proto_msg *m, const double force_n[3])
{
    unsigned i;
    memset(m, 0, sizeof *m);
    m->kind = SC_PROTO_TASK_FORCE;
    for (i = 0; i < 3u; ++i) {
        m->u.task_force.force_n[i] = (sc_real)force_n[i];
    }
}

void task_msg_segment(sc_proto_msg *m, uint8_t index, uint8_t hold, const double force_n[3])
{
    unsigned i;
    memset(m, 0, sizeof *m);
    m->kind = SC_PROTO_TASK_SEGMENT;
    m->u.task_segment.index = index;
    m->u.task_segment.hold = hold;
    for (i = 0; i < SC_PROTO_SLOTS; ++i) {
        m->u.task_segment.force_n[i] = (sc_real)force_n[i];
    }
}

void task_msg_condition(sc_proto_msg *m, unsigned k, uint8_t kind, uint8_t arg, uint8_t action, uint8_t target,
                        double value)
{
    sc_proto_condition *q = &m->u.task_segment.cond[k];
    q->kind = kind;
    q->arg = arg;
    q->action = action;
    q->target = target;
    q->value = (sc_real)value;
}

void task_msg_motion(sc_proto_msg *m, uint8_t mode, uint8_t slot, uint8_t mask, const double value[6])
{
    unsigned i;
    memset(m, 0, sizeof *m);
    m->kind = SC_PROTO_TASK_MOTION;
    m->u.task_motion.mode = mode;
    m->u.task_motion.slot = slot;
    m->u.task_motion.mask = mask;
    for (i = 0; i < 6u; ++i) {
        m->u.task_motion.value[i] = (sc_real)value[i];
    }
}
