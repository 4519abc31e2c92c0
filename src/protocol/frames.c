/* Typed encode/decode of every seamctl frame on top of the code that
 * cantools generates from src/protocol/seamctl.dbc (build/gen/seamctl_dbc.h).
 * This file knows no bit position, scale or range: those all come from the
 * generated code. What it adds: physical units in sc_real, range checks
 * before anything is packed, frame id/len/flags, the E2E CRC.
 *
 * Scaling: the double build uses cantools' double functions
 * (seamctl_dbc_*_encode/_decode); the float build (SC_REAL_FLOAT, the
 * firmware) uses the exact integer/single-precision routines of scale.h with
 * the constants gen_scale.py generates from the DBC (build/gen/seamctl_scale.h),
 * which give the same raw values and decoded floats and use no double. */
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include "seamctl/protocol.h"
#include "seamctl_dbc.h"
#ifdef SC_REAL_FLOAT
#include "scale.h"
#include "seamctl_scale.h"
#else
#include <math.h>
#endif

/* FRAME_COLD: the decoders of the script's frames (TASK_*, taken a few
 * times per task, TASK_MOTION at most at its stream rate) and the
 * controller's rare ones (DRIVE_STATUS at 100 Hz): optimised for size
 * (GCC's cold), out of the 1 kHz path (JOINT_STATE, FT_SENSOR, the
 * JOINT_CMD encode and the report stages). */
#if defined(__GNUC__)
#define FRAME_COLD __attribute__((cold))
#else
#define FRAME_COLD
#endif

/* ---- the constants of protocol.h must equal the DBC's -------------------- */
#define SC_STATIC_ASSERT(cond, name) typedef char sc_static_assert_##name[(cond) ? 1 : -1]

#define CHECK_MSG(NAME, name)                                                         \
    SC_STATIC_ASSERT(SC_PROTO_##NAME##_ID == SEAMCTL_DBC_##NAME##_FRAME_ID, name##_id); \
    SC_STATIC_ASSERT(SC_PROTO_##NAME##_LEN == SEAMCTL_DBC_##NAME##_LENGTH, name##_len); \
    SC_STATIC_ASSERT(SEAMCTL_DBC_##NAME##_LENGTH <= SC_CAN_MAX_LEN, name##_fits);     \
    SC_STATIC_ASSERT(SEAMCTL_DBC_##NAME##_IS_EXTENDED == 0, name##_std)
CHECK_MSG(JOINT_CMD, joint_cmd);
CHECK_MSG(JOINT_STATE, joint_state);
CHECK_MSG(JOINT_STATE_SEC, joint_state_sec);
CHECK_MSG(FT_SENSOR, ft_sensor);
CHECK_MSG(FT_SENSOR_SEC, ft_sensor_sec);
CHECK_MSG(DRIVE_STATUS, drive_status);
CHECK_MSG(CTRL_STATUS, ctrl_status);
CHECK_MSG(CTRL_MODEL, ctrl_model);
CHECK_MSG(TASK_CMD, task_cmd);
CHECK_MSG(TASK_CONFIG, task_config);
CHECK_MSG(TASK_NORMAL, task_normal);
CHECK_MSG(TASK_FORCE, task_force);
CHECK_MSG(TASK_MOTION, task_motion);
CHECK_MSG(TASK_SEGMENT, task_segment);

#define CHECK_CHOICE(ENUMERATOR, GENERATED, name) \
    SC_STATIC_ASSERT((unsigned)(ENUMERATOR) == (GENERATED), name)
CHECK_CHOICE(SC_JOINT_MODE_STOP, SEAMCTL_DBC_JOINT_CMD_MODE_STOP_CHOICE, c_stop);
CHECK_CHOICE(SC_JOINT_MODE_VELOCITY, SEAMCTL_DBC_JOINT_CMD_MODE_VELOCITY_CHOICE, c_velocity);
CHECK_CHOICE(SC_CTRL_STATE_IDLE, SEAMCTL_DBC_CTRL_STATUS_STATE_IDLE_CHOICE, s_idle);
CHECK_CHOICE(SC_CTRL_STATE_ARMED, SEAMCTL_DBC_CTRL_STATUS_STATE_ARMED_CHOICE, s_armed);
CHECK_CHOICE(SC_CTRL_STATE_APPROACH, SEAMCTL_DBC_CTRL_STATUS_STATE_APPROACH_CHOICE, s_approach);
CHECK_CHOICE(SC_CTRL_STATE_CONTACT, SEAMCTL_DBC_CTRL_STATUS_STATE_CONTACT_CHOICE, s_contact);
CHECK_CHOICE(SC_CTRL_STATE_RETRACT, SEAMCTL_DBC_CTRL_STATUS_STATE_RETRACT_CHOICE, s_retract);
CHECK_CHOICE(SC_CTRL_STATE_FAULT, SEAMCTL_DBC_CTRL_STATUS_STATE_FAULT_CHOICE, s_fault);
CHECK_CHOICE(SC_CTRL_FAULT_NONE, SEAMCTL_DBC_CTRL_STATUS_FAULT_NONE_CHOICE, f_none);
CHECK_CHOICE(SC_CTRL_FAULT_STATE_STALE, SEAMCTL_DBC_CTRL_STATUS_FAULT_STATE_STALE_CHOICE, f_state_stale);
CHECK_CHOICE(SC_CTRL_FAULT_FT_STALE, SEAMCTL_DBC_CTRL_STATUS_FAULT_FT_STALE_CHOICE, f_ft_stale);
CHECK_CHOICE(SC_CTRL_FAULT_COUNTER, SEAMCTL_DBC_CTRL_STATUS_FAULT_COUNTER_CHOICE, f_counter);
CHECK_CHOICE(SC_CTRL_FAULT_CRC, SEAMCTL_DBC_CTRL_STATUS_FAULT_CRC_CHOICE, f_crc);
CHECK_CHOICE(SC_CTRL_FAULT_FORCE_LIMIT, SEAMCTL_DBC_CTRL_STATUS_FAULT_FORCE_LIMIT_CHOICE, f_force);
CHECK_CHOICE(SC_CTRL_FAULT_SPEED_LIMIT, SEAMCTL_DBC_CTRL_STATUS_FAULT_SPEED_LIMIT_CHOICE, f_speed);
CHECK_CHOICE(SC_CTRL_FAULT_JOINT_LIMIT, SEAMCTL_DBC_CTRL_STATUS_FAULT_JOINT_LIMIT_CHOICE, f_joint);
CHECK_CHOICE(SC_CTRL_FAULT_GEOMETRY, SEAMCTL_DBC_CTRL_STATUS_FAULT_GEOMETRY_CHOICE, f_geometry);
CHECK_CHOICE(SC_CTRL_FAULT_BUS_OFF, SEAMCTL_DBC_CTRL_STATUS_FAULT_BUS_OFF_CHOICE, f_bus_off);
CHECK_CHOICE(SC_CTRL_FAULT_TRAVEL_LIMIT, SEAMCTL_DBC_CTRL_STATUS_FAULT_TRAVEL_LIMIT_CHOICE, f_travel);
CHECK_CHOICE(SC_CTRL_FAULT_CONTACT_LOST, SEAMCTL_DBC_CTRL_STATUS_FAULT_CONTACT_LOST_CHOICE, f_lost);
CHECK_CHOICE(SC_CTRL_FAULT_CONFIG, SEAMCTL_DBC_CTRL_STATUS_FAULT_CONFIG_CHOICE, f_config);
CHECK_CHOICE(SC_CTRL_FAULT_ABORTED, SEAMCTL_DBC_CTRL_STATUS_FAULT_ABORTED_CHOICE, f_aborted);
CHECK_CHOICE(SC_CTRL_FAULT_TRACKING, SEAMCTL_DBC_CTRL_STATUS_FAULT_TRACKING_CHOICE, f_tracking);
CHECK_CHOICE(SC_CTRL_FAULT_SENSOR_FAULT, SEAMCTL_DBC_CTRL_STATUS_FAULT_SENSOR_FAULT_CHOICE, f_sensor);
CHECK_CHOICE(SC_CTRL_FAULT_COMMAND, SEAMCTL_DBC_CTRL_STATUS_FAULT_COMMAND_CHOICE, f_command);
CHECK_CHOICE(SC_CTRL_FAULT_TASK_TIMEOUT, SEAMCTL_DBC_CTRL_STATUS_FAULT_TASK_TIMEOUT_CHOICE, f_task_timeout);
CHECK_CHOICE(SC_TASK_COMMAND_NONE, SEAMCTL_DBC_TASK_CMD_COMMAND_NONE_CHOICE, t_none);
CHECK_CHOICE(SC_TASK_COMMAND_ARM, SEAMCTL_DBC_TASK_CMD_COMMAND_ARM_CHOICE, t_arm);
CHECK_CHOICE(SC_TASK_COMMAND_START, SEAMCTL_DBC_TASK_CMD_COMMAND_START_CHOICE, t_start);
CHECK_CHOICE(SC_TASK_COMMAND_STOP, SEAMCTL_DBC_TASK_CMD_COMMAND_STOP_CHOICE, t_stop);
CHECK_CHOICE(SC_TASK_COMMAND_ABORT, SEAMCTL_DBC_TASK_CMD_COMMAND_ABORT_CHOICE, t_abort);
CHECK_CHOICE(SC_TASK_COMMAND_RESET, SEAMCTL_DBC_TASK_CMD_COMMAND_RESET_CHOICE, t_reset);
CHECK_CHOICE(SC_TASK_COMMAND_RETRACT, SEAMCTL_DBC_TASK_CMD_COMMAND_RETRACT_CHOICE, t_retract);
CHECK_CHOICE(SC_TASK_COMMAND_CLEAR_DIAG, SEAMCTL_DBC_TASK_CMD_COMMAND_CLEAR_DIAG_CHOICE, t_clear_diag);
CHECK_CHOICE(SC_MOTION_MODE_BASIS_RATES, SEAMCTL_DBC_TASK_CONFIG_MOTION_MODE_BASIS_RATES_CHOICE, cm_basis);
CHECK_CHOICE(SC_MOTION_MODE_LOCAL, SEAMCTL_DBC_TASK_CONFIG_MOTION_MODE_LOCAL_CHOICE, cm_local);
CHECK_CHOICE(SC_MOTION_MODE_DISTANCES, SEAMCTL_DBC_TASK_CONFIG_MOTION_MODE_DISTANCES_CHOICE, cm_dist);
CHECK_CHOICE(SC_MOTION_MODE_BASIS_RATES, SEAMCTL_DBC_TASK_MOTION_MODE_BASIS_RATES_CHOICE, mm_basis);
CHECK_CHOICE(SC_MOTION_MODE_LOCAL, SEAMCTL_DBC_TASK_MOTION_MODE_LOCAL_CHOICE, mm_local);
CHECK_CHOICE(SC_MOTION_MODE_DISTANCES, SEAMCTL_DBC_TASK_MOTION_MODE_DISTANCES_CHOICE, mm_dist);

/* ---- per-signal helpers --------------------------------------------------- */

#define GEN(M, S, F) seamctl_dbc_##M##_##S##_##F
#ifndef SC_REAL_FLOAT
/* True when v is finite and round(v / lsb) lies inside the raw field's C type
 * (phys_lo, phys_hi: the physical values of the type's extremes), so that the
 * generated encoder's float-to-integer conversion is defined. The DBC range
 * itself is checked afterwards on the raw value (`*_is_in_range`). */
static int fits_raw_type(double v, double phys_lo, double phys_hi, double lsb)
{
    const double margin = 0.49 * lsb;
    return isfinite(v) && v > phys_lo - margin && v < phys_hi + margin;
}

/* physical -> raw for a scaled signal whose raw field has C type limits LO, HI */
#define ENC_SCALED(M, S, LO, HI, VALUE)                                                  \
    (fits_raw_type((double)(VALUE), GEN(M, S, decode)(LO), GEN(M, S, decode)(HI),        \
                   GEN(M, S, decode)(1) - GEN(M, S, decode)(0)) &&                       \
     ((raw.S = GEN(M, S, encode)((double)(VALUE))), GEN(M, S, is_in_range)(raw.S)))
/* raw -> physical (sc_real), after the DBC range check */
#define DEC_SCALED(M, S, DST) (GEN(M, S, is_in_range)(raw.S) && (((DST) = (sc_real)GEN(M, S, decode)(raw.S)), 1))
#else
/* The same in the float build: scale.h's exact routines (the type limits are
 * in the generated constants, SEAMCTL_SCALE_<m>_<s>; the raw type is _T). */
#define SCALE(M, S) SEAMCTL_SCALE_##M##_##S
#define ENC_SCALED(M, S, LO, HI, VALUE)                                                        \
    (sc_scale_encode(SCALE(M, S), (VALUE), &wide) &&                                           \
     ((raw.S = (SEAMCTL_SCALE_##M##_##S##_T)wide), GEN(M, S, is_in_range)(raw.S)))
#define DEC_SCALED(M, S, DST) \
    (GEN(M, S, is_in_range)(raw.S) && (((DST) = sc_scale_decode(SCALE(M, S), (int32_t)raw.S)), 1))
#endif
#define ENC_I16(M, S, VALUE) ENC_SCALED(M, S, INT16_MIN, INT16_MAX, VALUE)
#define ENC_U16(M, S, VALUE) ENC_SCALED(M, S, 0u, UINT16_MAX, VALUE)
#define ENC_I32(M, S, VALUE) ENC_SCALED(M, S, INT32_MIN, INT32_MAX, VALUE)
/* an integer signal (scale 1, offset 0) carried in the same C type */
#define ENC_INT(M, S, VALUE) (((raw.S = (VALUE))), GEN(M, S, is_in_range)(raw.S))
/* integer -> raw, for a signal whose DBC range is its type's full range
 * (nothing to check: saves the generated check's call on the target) */
#define ENC_FULL(M, S, VALUE) ((raw.S = (VALUE)), 1)
/* raw -> integer, after the DBC range check */
#define DEC_INT(M, S, DST) (GEN(M, S, is_in_range)(raw.S) && (((DST) = raw.S), 1))
/* raw -> integer, for a signal whose DBC range is its type's full range
 * (checked by its user instead: a program's fields are checked at ARM) */
#define DEC_FULL(M, S, DST) (((DST) = raw.S), 1)

/* The frame's head after a pack, its CRC bytes left as packed (zero). */
static sc_status pack_tail(int ok, int packed, uint32_t id, uint8_t len, sc_can_frame *out)
{
    if (!ok || packed != (int)len) {
        memset(out, 0, sizeof *out);
        return SC_ERR_RANGE;
    }
    out->id = id;
    out->len = len;
    out->flags = (uint8_t)(SC_CAN_FLAG_FD | SC_CAN_FLAG_BRS);
    out->timestamp_ns = 0u;
    return SC_OK;
}

static sc_status encode_tail(int ok, int packed, uint32_t id, uint8_t len, sc_can_frame *out)
{
    const sc_status st = pack_tail(ok, packed, id, len, out);
    return (st == SC_OK) ? sc_e2e_seal(out) : st;
}

static sc_status decode_head(const sc_can_frame *frame, const void *msg, uint32_t id, uint8_t len)
{
    if (frame == NULL || msg == NULL) {
        return SC_ERR_NULL_ARG;
    }
    if ((frame->flags & SC_CAN_FLAG_ERR) != 0u || (frame->flags & SC_CAN_FLAG_FD) == 0u ||
        frame->id != id || frame->len != len) {
        return SC_ERR_BAD_FRAME;
    }
    return sc_e2e_verify(frame);
}

static sc_status decode_tail(int ok, uint8_t raw_counter, void *msg, size_t size, uint8_t *counter)
{
    if (!ok) {
        memset(msg, 0, size);
        return SC_ERR_RANGE;
    }
    if (counter != NULL) {
        *counter = raw_counter;
    }
    return SC_OK;
}

/* Common prologue of every encoder / decoder (the float build's scaled
 * encoders go through one int32_t; `(void)wide` for those with none). */
#ifdef SC_REAL_FLOAT
#define ENCODE_WIDE int32_t wide = 0; (void)wide;
#else
#define ENCODE_WIDE
#endif
#define ENCODE_BEGIN(M)                         \
    struct seamctl_dbc_##M##_t raw;             \
    int ok;                                     \
    ENCODE_WIDE                                 \
    if (out != NULL) {                          \
        memset(out, 0, sizeof *out);            \
    }                                           \
    if (msg == NULL || out == NULL) {           \
        return SC_ERR_NULL_ARG;                 \
    }                                           \
    memset(&raw, 0, sizeof raw)
#define ENCODE_END(M, NAME)                                                            \
    raw.counter = counter;                                                             \
    raw.crc = 0u;                                                                      \
    return encode_tail(ok, ok ? seamctl_dbc_##M##_pack(out->data, &raw, sizeof out->data) : 0, \
                       SC_PROTO_##NAME##_ID, (uint8_t)SC_PROTO_##NAME##_LEN, out)
#define DECODE_BEGIN(M, NAME) DECODE_BEGIN_AT(M, SC_PROTO_##NAME##_ID, SC_PROTO_##NAME##_LEN)
/* the same for a frame of ID and LEN: a message's or its secured variant's
 * (the variant carries the same signals at the same bits, gen_wire.py) */
#define DECODE_BEGIN_AT(M, ID, LEN)                                                     \
    struct seamctl_dbc_##M##_t raw;                                                     \
    int ok;                                                                             \
    sc_status st;                                                                       \
    if (counter != NULL) {                                                              \
        *counter = 0u;                                                                  \
    }                                                                                   \
    if (msg != NULL) {                                                                  \
        memset(msg, 0, sizeof *msg);                                                    \
    }                                                                                   \
    st = decode_head(frame, msg, (ID), (uint8_t)(LEN));                                 \
    if (st != SC_OK) {                                                                  \
        return st;                                                                      \
    }                                                                                   \
    if (seamctl_dbc_##M##_unpack(&raw, frame->data, frame->len) != 0) {                 \
        return SC_ERR_BAD_FRAME;                                                        \
    }
#define DECODE_END() return decode_tail(ok, raw.counter, msg, sizeof *msg, counter)

/* The encoder and decoder of NAME_SEC, the secured variant of NAME: the
 * base's encoder with to_variant(), the base's decoder at the variant's ID
 * and length (decode_<name>_at, defined with the base). */
#define SECURED_VARIANT_CODEC(name, NAME)                                                              \
    sc_status sc_proto_encode_##name##_sec(const sc_proto_##name *msg, uint8_t counter, sc_can_frame *out) \
    {                                                                                                  \
        return to_variant(sc_proto_encode_##name(msg, counter, out), SC_PROTO_##NAME##_SEC_ID,         \
                          (uint8_t)SC_PROTO_##NAME##_SEC_LEN, out);                                    \
    }                                                                                                  \
    sc_status sc_proto_decode_##name##_sec(const sc_can_frame *frame, sc_proto_##name *msg, uint8_t *counter) \
    {                                                                                                  \
        return decode_##name##_at(frame, msg, counter, SC_PROTO_##NAME##_SEC_ID, SC_PROTO_##NAME##_SEC_LEN); \
    }

/* A secured variant from its base message's frame (encoded, CRC sealed):
 * the variant's ID and length, fv, mac and padding zero, the CRC re-sealed.
 * The base's CRC bytes are overwritten: the variant's fv starts there. */
static sc_status to_variant(sc_status st, uint32_t id, uint8_t len, sc_can_frame *out)
{
    if (st != SC_OK) {
        return st;
    }
    memset(&out->data[out->len - 2u], 0, (size_t)len - (size_t)(out->len - 2u));
    out->id = id;
    out->len = len;
    return sc_e2e_seal(out);
}

/* ---- JOINT_CMD ------------------------------------------------------------ */
sc_status sc_proto_encode_joint_cmd(const sc_proto_joint_cmd *msg, uint8_t counter, sc_can_frame *out)
{
    ENCODE_BEGIN(joint_cmd);
    ok = ENC_I16(joint_cmd, qd1, msg->qd_radps[0]) && ENC_I16(joint_cmd, qd2, msg->qd_radps[1]) &&
         ENC_I16(joint_cmd, qd3, msg->qd_radps[2]) && ENC_I16(joint_cmd, qd4, msg->qd_radps[3]) &&
         ENC_I16(joint_cmd, qd5, msg->qd_radps[4]) && ENC_I16(joint_cmd, qd6, msg->qd_radps[5]) &&
         ENC_INT(joint_cmd, step, msg->step) && ENC_INT(joint_cmd, mode, msg->mode);
    ENCODE_END(joint_cmd, JOINT_CMD);
}

sc_status sc_proto_pack_joint_cmd_raw(const int16_t qd_raw[6], uint16_t step, uint8_t mode, uint8_t counter,
                                      sc_can_frame *out)
{
    struct seamctl_dbc_joint_cmd_t raw;
    int ok;
    if (out != NULL) {
        memset(out, 0, sizeof *out);
    }
    if (qd_raw == NULL || out == NULL) {
        return SC_ERR_NULL_ARG;
    }
    /* every member of raw is written (no memset of it: this is the cycle's
     * path); fv and mac are the SecOC fields, written by the signing */
    ok = ENC_INT(joint_cmd, qd1, qd_raw[0]) && ENC_INT(joint_cmd, qd2, qd_raw[1]) &&
         ENC_INT(joint_cmd, qd3, qd_raw[2]) && ENC_INT(joint_cmd, qd4, qd_raw[3]) &&
         ENC_INT(joint_cmd, qd5, qd_raw[4]) && ENC_INT(joint_cmd, qd6, qd_raw[5]) &&
         ENC_INT(joint_cmd, step, step) && ENC_INT(joint_cmd, mode, mode);
    raw.counter = counter;
    raw.fv = 0u;
    raw.mac = 0u;
    raw.crc = 0u;
    return pack_tail(ok, ok ? seamctl_dbc_joint_cmd_pack(out->data, &raw, sizeof out->data) : 0,
                     SC_PROTO_JOINT_CMD_ID, (uint8_t)SC_PROTO_JOINT_CMD_LEN, out);
}

sc_status sc_proto_encode_joint_cmd_raw(const int16_t qd_raw[6], uint16_t step, uint8_t mode, uint8_t counter,
                                        sc_can_frame *out)
{
    const sc_status st = sc_proto_pack_joint_cmd_raw(qd_raw, step, mode, counter, out);
    return (st == SC_OK) ? sc_e2e_seal(out) : st;
}

sc_status sc_proto_decode_joint_cmd(const sc_can_frame *frame, sc_proto_joint_cmd *msg, uint8_t *counter)
{
    DECODE_BEGIN(joint_cmd, JOINT_CMD);
    ok = DEC_SCALED(joint_cmd, qd1, msg->qd_radps[0]) && DEC_SCALED(joint_cmd, qd2, msg->qd_radps[1]) &&
         DEC_SCALED(joint_cmd, qd3, msg->qd_radps[2]) && DEC_SCALED(joint_cmd, qd4, msg->qd_radps[3]) &&
         DEC_SCALED(joint_cmd, qd5, msg->qd_radps[4]) && DEC_SCALED(joint_cmd, qd6, msg->qd_radps[5]) &&
         DEC_INT(joint_cmd, step, msg->step) && DEC_INT(joint_cmd, mode, msg->mode);
    DECODE_END();
}

/* ---- JOINT_STATE ---------------------------------------------------------- */
sc_status sc_proto_encode_joint_state(const sc_proto_joint_state *msg, uint8_t counter, sc_can_frame *out)
{
    ENCODE_BEGIN(joint_state);
    ok = ENC_I32(joint_state, q1, msg->q_rad[0]) && ENC_I32(joint_state, q2, msg->q_rad[1]) &&
         ENC_I32(joint_state, q3, msg->q_rad[2]) && ENC_I32(joint_state, q4, msg->q_rad[3]) &&
         ENC_I32(joint_state, q5, msg->q_rad[4]) && ENC_I32(joint_state, q6, msg->q_rad[5]) &&
         ENC_I16(joint_state, qd1, msg->qd_radps[0]) && ENC_I16(joint_state, qd2, msg->qd_radps[1]) &&
         ENC_I16(joint_state, qd3, msg->qd_radps[2]) && ENC_I16(joint_state, qd4, msg->qd_radps[3]) &&
         ENC_I16(joint_state, qd5, msg->qd_radps[4]) && ENC_I16(joint_state, qd6, msg->qd_radps[5]) &&
         ENC_I16(joint_state, tau1, msg->tau_nm[0]) && ENC_I16(joint_state, tau2, msg->tau_nm[1]) &&
         ENC_I16(joint_state, tau3, msg->tau_nm[2]) && ENC_I16(joint_state, tau4, msg->tau_nm[3]) &&
         ENC_I16(joint_state, tau5, msg->tau_nm[4]) && ENC_I16(joint_state, tau6, msg->tau_nm[5]) &&
         ENC_INT(joint_state, step, msg->step) && ENC_INT(joint_state, drive_status, msg->drive_status);
    ENCODE_END(joint_state, JOINT_STATE);
}

static sc_status decode_joint_state_at(const sc_can_frame *frame, sc_proto_joint_state *msg, uint8_t *counter,
                                       uint32_t id, unsigned len)
{
    DECODE_BEGIN_AT(joint_state, id, len);
    ok = DEC_SCALED(joint_state, q1, msg->q_rad[0]) && DEC_SCALED(joint_state, q2, msg->q_rad[1]) &&
         DEC_SCALED(joint_state, q3, msg->q_rad[2]) && DEC_SCALED(joint_state, q4, msg->q_rad[3]) &&
         DEC_SCALED(joint_state, q5, msg->q_rad[4]) && DEC_SCALED(joint_state, q6, msg->q_rad[5]) &&
         DEC_SCALED(joint_state, qd1, msg->qd_radps[0]) && DEC_SCALED(joint_state, qd2, msg->qd_radps[1]) &&
         DEC_SCALED(joint_state, qd3, msg->qd_radps[2]) && DEC_SCALED(joint_state, qd4, msg->qd_radps[3]) &&
         DEC_SCALED(joint_state, qd5, msg->qd_radps[4]) && DEC_SCALED(joint_state, qd6, msg->qd_radps[5]) &&
         DEC_SCALED(joint_state, tau1, msg->tau_nm[0]) && DEC_SCALED(joint_state, tau2, msg->tau_nm[1]) &&
         DEC_SCALED(joint_state, tau3, msg->tau_nm[2]) && DEC_SCALED(joint_state, tau4, msg->tau_nm[3]) &&
         DEC_SCALED(joint_state, tau5, msg->tau_nm[4]) && DEC_SCALED(joint_state, tau6, msg->tau_nm[5]) &&
         DEC_INT(joint_state, step, msg->step) && DEC_INT(joint_state, drive_status, msg->drive_status);
    DECODE_END();
}

sc_status sc_proto_decode_joint_state(const sc_can_frame *frame, sc_proto_joint_state *msg, uint8_t *counter)
{
    return decode_joint_state_at(frame, msg, counter, SC_PROTO_JOINT_STATE_ID, SC_PROTO_JOINT_STATE_LEN);
}

SECURED_VARIANT_CODEC(joint_state, JOINT_STATE)

/* ---- FT_SENSOR ------------------------------------------------------------ */
sc_status sc_proto_encode_ft_sensor(const sc_proto_ft_sensor *msg, uint8_t counter, sc_can_frame *out)
{
    ENCODE_BEGIN(ft_sensor);
    ok = ENC_I32(ft_sensor, fx, msg->wrench_sensor[0]) && ENC_I32(ft_sensor, fy, msg->wrench_sensor[1]) &&
         ENC_I32(ft_sensor, fz, msg->wrench_sensor[2]) && ENC_I32(ft_sensor, mx, msg->wrench_sensor[3]) &&
         ENC_I32(ft_sensor, my, msg->wrench_sensor[4]) && ENC_I32(ft_sensor, mz, msg->wrench_sensor[5]) &&
         ENC_INT(ft_sensor, step, msg->step) && ENC_INT(ft_sensor, sensor_status, msg->sensor_status);
    ENCODE_END(ft_sensor, FT_SENSOR);
}

static sc_status decode_ft_sensor_at(const sc_can_frame *frame, sc_proto_ft_sensor *msg, uint8_t *counter, uint32_t id,
                                     unsigned len)
{
    DECODE_BEGIN_AT(ft_sensor, id, len);
    ok = DEC_SCALED(ft_sensor, fx, msg->wrench_sensor[0]) && DEC_SCALED(ft_sensor, fy, msg->wrench_sensor[1]) &&
         DEC_SCALED(ft_sensor, fz, msg->wrench_sensor[2]) && DEC_SCALED(ft_sensor, mx, msg->wrench_sensor[3]) &&
         DEC_SCALED(ft_sensor, my, msg->wrench_sensor[4]) && DEC_SCALED(ft_sensor, mz, msg->wrench_sensor[5]) &&
         DEC_INT(ft_sensor, step, msg->step) && DEC_INT(ft_sensor, sensor_status, msg->sensor_status);
    DECODE_END();
}

sc_status sc_proto_decode_ft_sensor(const sc_can_frame *frame, sc_proto_ft_sensor *msg, uint8_t *counter)
{
    return decode_ft_sensor_at(frame, msg, counter, SC_PROTO_FT_SENSOR_ID, SC_PROTO_FT_SENSOR_LEN);
}

SECURED_VARIANT_CODEC(ft_sensor, FT_SENSOR)

/* ---- DRIVE_STATUS --------------------------------------------------------- */
sc_status sc_proto_encode_drive_status(const sc_proto_drive_status *msg, uint8_t counter, sc_can_frame *out)
{
    ENCODE_BEGIN(drive_status);
    ok = ENC_INT(drive_status, epoch, msg->epoch) && ENC_INT(drive_status, rejected, msg->rejected) &&
         ENC_INT(drive_status, reject_id, msg->reject_id) && ENC_INT(drive_status, reject_reason, msg->reject_reason);
    ENCODE_END(drive_status, DRIVE_STATUS);
}

FRAME_COLD sc_status sc_proto_decode_drive_status(const sc_can_frame *frame, sc_proto_drive_status *msg, uint8_t *counter)
{
    DECODE_BEGIN(drive_status, DRIVE_STATUS);
    ok = DEC_INT(drive_status, epoch, msg->epoch) && DEC_INT(drive_status, rejected, msg->rejected) &&
         DEC_INT(drive_status, reject_id, msg->reject_id) && DEC_INT(drive_status, reject_reason, msg->reject_reason);
    DECODE_END();
}

/* ---- CTRL_STATUS ---------------------------------------------------------- */
sc_status sc_proto_decode_ctrl_status(const sc_can_frame *frame, sc_proto_ctrl_status *msg, uint8_t *counter)
{
    DECODE_BEGIN(ctrl_status, CTRL_STATUS);
    ok = DEC_INT(ctrl_status, state, msg->state) && DEC_INT(ctrl_status, model, msg->model) &&
         DEC_INT(ctrl_status, fault, msg->fault) && DEC_INT(ctrl_status, contacts, msg->contacts) &&
         DEC_SCALED(ctrl_status, f1, msg->force_n[0]) && DEC_SCALED(ctrl_status, f2, msg->force_n[1]) &&
         DEC_SCALED(ctrl_status, f3, msg->force_n[2]) && DEC_SCALED(ctrl_status, residual, msg->residual_n) &&
         DEC_INT(ctrl_status, cycle, msg->cycle) && DEC_INT(ctrl_status, rx_errors, msg->rx_errors) &&
         DEC_INT(ctrl_status, stale, msg->stale) && DEC_INT(ctrl_status, late, msg->late) &&
         DEC_SCALED(ctrl_status, exec_us, msg->exec_us) && DEC_SCALED(ctrl_status, travel, msg->travel_m) &&
         DEC_INT(ctrl_status, rx_dropped, msg->rx_dropped) &&
         DEC_INT(ctrl_status, rejects, msg->rejects) && DEC_INT(ctrl_status, reject_id, msg->reject_id) &&
         DEC_INT(ctrl_status, reject_reason, msg->reject_reason) &&
         DEC_INT(ctrl_status, reject_window, msg->reject_window) &&
         DEC_INT(ctrl_status, reset_refused, msg->reset_refused) &&
         DEC_INT(ctrl_status, epoch, msg->epoch) &&
         DEC_INT(ctrl_status, task_fv, msg->task_fv) && DEC_INT(ctrl_status, segment, msg->segment) &&
         DEC_INT(ctrl_status, segment_event, msg->segment_event);
    DECODE_END();
}

/* ---- CTRL_MODEL ----------------------------------------------------------- */
sc_status sc_proto_decode_ctrl_model(const sc_can_frame *frame, sc_proto_ctrl_model *msg, uint8_t *counter)
{
    DECODE_BEGIN(ctrl_model, CTRL_MODEL);
    ok = DEC_SCALED(ctrl_model, sigma, msg->sigma_rad) && DEC_SCALED(ctrl_model, d1, msg->d1_m) &&
         DEC_SCALED(ctrl_model, d2, msg->d2_m) &&
         DEC_SCALED(ctrl_model, qd1, msg->rate[0]) && DEC_SCALED(ctrl_model, qd2, msg->rate[1]) &&
         DEC_SCALED(ctrl_model, qd3, msg->rate[2]) && DEC_SCALED(ctrl_model, qd4, msg->rate[3]) &&
         DEC_SCALED(ctrl_model, qd5, msg->rate[4]) && DEC_SCALED(ctrl_model, qd6, msg->rate[5]) &&
         DEC_SCALED(ctrl_model, n1x, msg->normal_base[0][0]) && DEC_SCALED(ctrl_model, n1y, msg->normal_base[0][1]) &&
         DEC_SCALED(ctrl_model, n1z, msg->normal_base[0][2]) && DEC_SCALED(ctrl_model, n2x, msg->normal_base[1][0]) &&
         DEC_SCALED(ctrl_model, n2y, msg->normal_base[1][1]) && DEC_SCALED(ctrl_model, n2z, msg->normal_base[1][2]) &&
         DEC_SCALED(ctrl_model, n3x, msg->normal_base[2][0]) && DEC_SCALED(ctrl_model, n3y, msg->normal_base[2][1]) &&
         DEC_SCALED(ctrl_model, n3z, msg->normal_base[2][2]) &&
         DEC_SCALED(ctrl_model, fsp1, msg->force_setpoint_n[0]) &&
         DEC_SCALED(ctrl_model, fsp2, msg->force_setpoint_n[1]) &&
         DEC_SCALED(ctrl_model, fsp3, msg->force_setpoint_n[2]) &&
         DEC_INT(ctrl_model, model_status, msg->model_status) &&
         DEC_INT(ctrl_model, program_error, msg->program_error) &&
         DEC_INT(ctrl_model, program_error_segment, msg->program_error_segment);
    DECODE_END();
}

/* ---- staged encodes of the two reports (protocol.h) ----------------------- */

/* Stage `stage` of a staged encode: stage 0 starts the generated codec's raw
 * struct (all zero, the counter); every stage scales its own signals into
 * it; between stages it lives in the caller's sc_proto_staged (copied, so
 * that storage needs no knowledge of the generated type); the last stage
 * packs it into the frame. */
SC_STATIC_ASSERT(sizeof(struct seamctl_dbc_ctrl_status_t) <= sizeof(sc_proto_staged), staged_status_fits);
SC_STATIC_ASSERT(sizeof(struct seamctl_dbc_ctrl_model_t) <= sizeof(sc_proto_staged), staged_model_fits);
#define STAGE_BEGIN(M, STAGES)                                                      \
    struct seamctl_dbc_##M##_t raw;                                                 \
    int ok = 1;                                                                     \
    ENCODE_WIDE                                                                     \
    if (msg == NULL || work == NULL || out == NULL) {                               \
        return SC_ERR_NULL_ARG;                                                     \
    }                                                                               \
    if (stage >= (STAGES)) {                                                        \
        return SC_ERR_BAD_INDEX;                                                    \
    }                                                                               \
    if (stage == 0u) {                                                              \
        memset(&raw, 0, sizeof raw);                                                \
        raw.counter = counter;                                                      \
    } else {                                                                        \
        memcpy(&raw, work->raw, sizeof raw);                                        \
    }
#define STAGE_END(M, NAME, STAGES)                                                  \
    if (!ok) {                                                                      \
        memset(out, 0, sizeof *out);                                                \
        return SC_ERR_RANGE;                                                        \
    }                                                                               \
    if (stage + 1u < (STAGES)) {                                                    \
        memcpy(work->raw, &raw, sizeof raw);                                        \
        return SC_OK;                                                               \
    }                                                                               \
    memset(out, 0, sizeof *out);                                                    \
    raw.crc = 0u;                                                                   \
    if (seamctl_dbc_##M##_pack(out->data, &raw, sizeof out->data) != (int)SC_PROTO_##NAME##_LEN) { \
        memset(out, 0, sizeof *out);                                                \
        return SC_ERR_RANGE;                                                        \
    }                                                                               \
    out->id = SC_PROTO_##NAME##_ID;                                                 \
    out->len = (uint8_t)SC_PROTO_##NAME##_LEN;                                      \
    out->flags = (uint8_t)(SC_CAN_FLAG_FD | SC_CAN_FLAG_BRS);                       \
    return SC_OK

sc_status sc_proto_encode_ctrl_status_stage(const sc_proto_ctrl_status *msg, uint8_t counter, unsigned stage,
                                            sc_proto_staged *work, sc_can_frame *out)
{
    STAGE_BEGIN(ctrl_status, SC_PROTO_CTRL_STATUS_STAGES);
    if (stage == 0u) {
        ok = ENC_INT(ctrl_status, state, msg->state) && ENC_INT(ctrl_status, model, msg->model) &&
             ENC_INT(ctrl_status, fault, msg->fault) && ENC_INT(ctrl_status, contacts, msg->contacts) &&
             ENC_I16(ctrl_status, f1, msg->force_n[0]) && ENC_I16(ctrl_status, f2, msg->force_n[1]) &&
             ENC_I16(ctrl_status, f3, msg->force_n[2]) && ENC_INT(ctrl_status, cycle, msg->cycle) &&
             ENC_INT(ctrl_status, reject_reason, msg->reject_reason) &&
             ENC_FULL(ctrl_status, reject_window, msg->reject_window) &&
             ENC_FULL(ctrl_status, reset_refused, msg->reset_refused) &&
             ENC_FULL(ctrl_status, segment, msg->segment) && ENC_FULL(ctrl_status, segment_event, msg->segment_event);
    } else {
        ok = ENC_U16(ctrl_status, residual, msg->residual_n) && ENC_INT(ctrl_status, rx_errors, msg->rx_errors) &&
             ENC_INT(ctrl_status, stale, msg->stale) && ENC_INT(ctrl_status, late, msg->late) &&
             ENC_U16(ctrl_status, exec_us, msg->exec_us) && ENC_U16(ctrl_status, travel, msg->travel_m) &&
             ENC_INT(ctrl_status, rx_dropped, msg->rx_dropped) &&
             ENC_FULL(ctrl_status, rejects, msg->rejects) && ENC_INT(ctrl_status, reject_id, msg->reject_id) &&
             ENC_INT(ctrl_status, epoch, msg->epoch) &&
             ENC_INT(ctrl_status, task_fv, msg->task_fv);
    }
    STAGE_END(ctrl_status, CTRL_STATUS, SC_PROTO_CTRL_STATUS_STAGES);
}

sc_status sc_proto_encode_ctrl_model_stage(const sc_proto_ctrl_model *msg, uint8_t counter, unsigned stage,
                                           sc_proto_staged *work, sc_can_frame *out)
{
    STAGE_BEGIN(ctrl_model, SC_PROTO_CTRL_MODEL_STAGES);
    switch (stage) {
    case 0u:
        ok = ENC_U16(ctrl_model, sigma, msg->sigma_rad) && ENC_I16(ctrl_model, d1, msg->d1_m);
        break;
    case 1u:
        ok = ENC_I16(ctrl_model, d2, msg->d2_m) && ENC_I16(ctrl_model, qd1, msg->rate[0]) &&
             ENC_I16(ctrl_model, qd2, msg->rate[1]) && ENC_I16(ctrl_model, qd3, msg->rate[2]);
        break;
    case 2u:
        ok = ENC_I16(ctrl_model, qd4, msg->rate[3]) && ENC_I16(ctrl_model, qd5, msg->rate[4]) &&
             ENC_I16(ctrl_model, qd6, msg->rate[5]) && ENC_I16(ctrl_model, n1x, msg->normal_base[0][0]);
        break;
    case 3u:
        ok = ENC_I16(ctrl_model, n1y, msg->normal_base[0][1]) && ENC_I16(ctrl_model, n1z, msg->normal_base[0][2]) &&
             ENC_I16(ctrl_model, n2x, msg->normal_base[1][0]) && ENC_I16(ctrl_model, n2y, msg->normal_base[1][1]);
        break;
    case 4u:
        ok = ENC_I16(ctrl_model, n2z, msg->normal_base[1][2]) && ENC_I16(ctrl_model, n3x, msg->normal_base[2][0]) &&
             ENC_I16(ctrl_model, n3y, msg->normal_base[2][1]) && ENC_I16(ctrl_model, n3z, msg->normal_base[2][2]);
        break;
    default:
        ok = ENC_I16(ctrl_model, fsp1, msg->force_setpoint_n[0]) &&
             ENC_I16(ctrl_model, fsp2, msg->force_setpoint_n[1]) &&
             ENC_I16(ctrl_model, fsp3, msg->force_setpoint_n[2]) &&
             ENC_FULL(ctrl_model, model_status, msg->model_status) &&
             ENC_INT(ctrl_model, program_error, msg->program_error) &&
             ENC_FULL(ctrl_model, program_error_segment, msg->program_error_segment);
        break;
    }
    STAGE_END(ctrl_model, CTRL_MODEL, SC_PROTO_CTRL_MODEL_STAGES);
}

/* The one-call encoders of the reports: every stage, then the CRC (one
 * definition of each report's signals, the stages'). */
#define ENCODE_BY_STAGES(M, NAME)                                                               \
    sc_status sc_proto_encode_##M(const sc_proto_##M *msg, uint8_t counter, sc_can_frame *out) \
    {                                                                                           \
        sc_proto_staged work;                                                                   \
        unsigned k;                                                                             \
        sc_status st = SC_OK;                                                                   \
        if (out != NULL) {                                                                      \
            memset(out, 0, sizeof *out);                                                        \
        }                                                                                       \
        for (k = 0; st == SC_OK && k < SC_PROTO_##NAME##_STAGES; ++k) {                         \
            st = sc_proto_encode_##M##_stage(msg, counter, k, &work, out);                      \
        }                                                                                       \
        return (st == SC_OK) ? sc_e2e_seal(out) : st;                                           \
    }
ENCODE_BY_STAGES(ctrl_status, CTRL_STATUS)
ENCODE_BY_STAGES(ctrl_model, CTRL_MODEL)

/* ---- TASK_CMD ------------------------------------------------------------- */
sc_status sc_proto_encode_task_cmd(const sc_proto_task_cmd *msg, uint8_t counter, sc_can_frame *out)
{
    ENCODE_BEGIN(task_cmd);
    ok = ENC_INT(task_cmd, command, msg->command) && ENC_INT(task_cmd, arg, msg->arg);
    ENCODE_END(task_cmd, TASK_CMD);
}

FRAME_COLD sc_status sc_proto_decode_task_cmd(const sc_can_frame *frame, sc_proto_task_cmd *msg, uint8_t *counter)
{
    DECODE_BEGIN(task_cmd, TASK_CMD);
    ok = DEC_INT(task_cmd, command, msg->command) && DEC_INT(task_cmd, arg, msg->arg);
    DECODE_END();
}

/* ---- TASK_CONFIG ---------------------------------------------------------- */
sc_status sc_proto_encode_task_config(const sc_proto_task_config *msg, uint8_t counter, sc_can_frame *out)
{
    ENCODE_BEGIN(task_config);
    ok = ENC_INT(task_config, model, msg->model) && ENC_INT(task_config, vertices, msg->vertices) &&
         ENC_INT(task_config, base_i, msg->base_i) && ENC_INT(task_config, motion_mode, msg->motion_mode) &&
         ENC_U16(task_config, approach_speed, msg->approach_speed_mps) &&
         ENC_I16(task_config, approach_x, msg->approach_dir_base[0]) &&
         ENC_I16(task_config, approach_y, msg->approach_dir_base[1]) &&
         ENC_I16(task_config, approach_z, msg->approach_dir_base[2]) &&
         ENC_U16(task_config, travel_max, msg->travel_max_m) && ENC_U16(task_config, force_max, msg->force_max_n) &&
         ENC_U16(task_config, speed_max, msg->speed_max_mps);
    ENCODE_END(task_config, TASK_CONFIG);
}

FRAME_COLD sc_status sc_proto_decode_task_config(const sc_can_frame *frame, sc_proto_task_config *msg, uint8_t *counter)
{
    DECODE_BEGIN(task_config, TASK_CONFIG);
    ok = DEC_INT(task_config, model, msg->model) && DEC_INT(task_config, vertices, msg->vertices) &&
         DEC_INT(task_config, base_i, msg->base_i) && DEC_INT(task_config, motion_mode, msg->motion_mode) &&
         DEC_SCALED(task_config, approach_speed, msg->approach_speed_mps) &&
         DEC_SCALED(task_config, approach_x, msg->approach_dir_base[0]) &&
         DEC_SCALED(task_config, approach_y, msg->approach_dir_base[1]) &&
         DEC_SCALED(task_config, approach_z, msg->approach_dir_base[2]) &&
         DEC_SCALED(task_config, travel_max, msg->travel_max_m) &&
         DEC_SCALED(task_config, force_max, msg->force_max_n) &&
         DEC_SCALED(task_config, speed_max, msg->speed_max_mps);
    DECODE_END();
}

/* ---- TASK_NORMAL ---------------------------------------------------------- */
sc_status sc_proto_encode_task_normal(const sc_proto_task_normal *msg, uint8_t counter, sc_can_frame *out)
{
    ENCODE_BEGIN(task_normal);
    ok = ENC_INT(task_normal, slot, msg->slot) && ENC_INT(task_normal, vertex, msg->vertex) &&
         ENC_I16(task_normal, nx, msg->normal_base[0]) && ENC_I16(task_normal, ny, msg->normal_base[1]) &&
         ENC_I16(task_normal, nz, msg->normal_base[2]);
    ENCODE_END(task_normal, TASK_NORMAL);
}

FRAME_COLD sc_status sc_proto_decode_task_normal(const sc_can_frame *frame, sc_proto_task_normal *msg, uint8_t *counter)
{
    DECODE_BEGIN(task_normal, TASK_NORMAL);
    ok = DEC_INT(task_normal, slot, msg->slot) && DEC_INT(task_normal, vertex, msg->vertex) &&
         DEC_SCALED(task_normal, nx, msg->normal_base[0]) && DEC_SCALED(task_normal, ny, msg->normal_base[1]) &&
         DEC_SCALED(task_normal, nz, msg->normal_base[2]);
    DECODE_END();
}

/* ---- TASK_FORCE ----------------------------------------------------------- */
sc_status sc_proto_encode_task_force(const sc_proto_task_force *msg, uint8_t counter, sc_can_frame *out)
{
    ENCODE_BEGIN(task_force);
    ok = ENC_I16(task_force, f1, msg->force_n[0]) && ENC_I16(task_force, f2, msg->force_n[1]) &&
         ENC_I16(task_force, f3, msg->force_n[2]);
    ENCODE_END(task_force, TASK_FORCE);
}

FRAME_COLD sc_status sc_proto_decode_task_force(const sc_can_frame *frame, sc_proto_task_force *msg, uint8_t *counter)
{
    DECODE_BEGIN(task_force, TASK_FORCE);
    ok = DEC_SCALED(task_force, f1, msg->force_n[0]) && DEC_SCALED(task_force, f2, msg->force_n[1]) &&
         DEC_SCALED(task_force, f3, msg->force_n[2]);
    DECODE_END();
}

/* ---- TASK_MOTION ---------------------------------------------------------- */
sc_status sc_proto_encode_task_motion(const sc_proto_task_motion *msg, uint8_t counter, sc_can_frame *out)
{
    ENCODE_BEGIN(task_motion);
    ok = ENC_INT(task_motion, mode, msg->mode) && ENC_INT(task_motion, slot, msg->slot) &&
         ENC_INT(task_motion, mask, msg->mask) && ENC_INT(task_motion, segment, msg->segment) &&
         ENC_I32(task_motion, v1, msg->value[0]) && ENC_I32(task_motion, v2, msg->value[1]) &&
         ENC_I32(task_motion, v3, msg->value[2]) && ENC_I32(task_motion, v4, msg->value[3]) &&
         ENC_I32(task_motion, v5, msg->value[4]) && ENC_I32(task_motion, v6, msg->value[5]);
    ENCODE_END(task_motion, TASK_MOTION);
}

FRAME_COLD sc_status sc_proto_decode_task_motion(const sc_can_frame *frame, sc_proto_task_motion *msg, uint8_t *counter)
{
    DECODE_BEGIN(task_motion, TASK_MOTION);
    ok = DEC_INT(task_motion, mode, msg->mode) && DEC_INT(task_motion, slot, msg->slot) &&
         DEC_INT(task_motion, mask, msg->mask) && DEC_INT(task_motion, segment, msg->segment) &&
         DEC_SCALED(task_motion, v1, msg->value[0]) && DEC_SCALED(task_motion, v2, msg->value[1]) &&
         DEC_SCALED(task_motion, v3, msg->value[2]) && DEC_SCALED(task_motion, v4, msg->value[3]) &&
         DEC_SCALED(task_motion, v5, msg->value[4]) && DEC_SCALED(task_motion, v6, msg->value[5]);
    DECODE_END();
}

/* ---- TASK_SEGMENT --------------------------------------------------------- */
/* condition N (1..3) into msg->cond[K]: full-range bytes, checked at ARM
 * (ctrl_program_check names the field) */
#define SEG_COND(X, N, K)                                                                           \
    X##_FULL(task_segment, kind##N, msg->cond[K].kind) && X##_FULL(task_segment, arg##N, msg->cond[K].arg) && \
        X##_FULL(task_segment, action##N, msg->cond[K].action) &&                                   \
        X##_FULL(task_segment, target##N, msg->cond[K].target)
sc_status sc_proto_encode_task_segment(const sc_proto_task_segment *msg, uint8_t counter, sc_can_frame *out)
{
    ENCODE_BEGIN(task_segment);
    ok = ENC_INT(task_segment, index, msg->index) && ENC_FULL(task_segment, hold, msg->hold) &&
         ENC_I16(task_segment, f1, msg->force_n[0]) && ENC_I16(task_segment, f2, msg->force_n[1]) &&
         ENC_I16(task_segment, f3, msg->force_n[2]) && SEG_COND(ENC, 1, 0) &&
         ENC_I32(task_segment, value1, msg->cond[0].value) && SEG_COND(ENC, 2, 1) &&
         ENC_I32(task_segment, value2, msg->cond[1].value) && SEG_COND(ENC, 3, 2) &&
         ENC_I32(task_segment, value3, msg->cond[2].value);
    ENCODE_END(task_segment, TASK_SEGMENT);
}

FRAME_COLD sc_status sc_proto_decode_task_segment(const sc_can_frame *frame, sc_proto_task_segment *msg, uint8_t *counter)
{
    DECODE_BEGIN(task_segment, TASK_SEGMENT);
    ok = DEC_INT(task_segment, index, msg->index) && DEC_FULL(task_segment, hold, msg->hold) &&
         DEC_SCALED(task_segment, f1, msg->force_n[0]) && DEC_SCALED(task_segment, f2, msg->force_n[1]) &&
         DEC_SCALED(task_segment, f3, msg->force_n[2]) && SEG_COND(DEC, 1, 0) &&
         DEC_SCALED(task_segment, value1, msg->cond[0].value) && SEG_COND(DEC, 2, 1) &&
         DEC_SCALED(task_segment, value2, msg->cond[1].value) && SEG_COND(DEC, 3, 2) &&
         DEC_SCALED(task_segment, value3, msg->cond[2].value);
    DECODE_END();
}

/* ---- message table and dispatch ------------------------------------------- */
/* Cycle times: cantools emits *_CYCLE_TIME_MS only for cyclic messages. */
#ifndef SEAMCTL_DBC_TASK_CMD_CYCLE_TIME_MS
#define SEAMCTL_DBC_TASK_CMD_CYCLE_TIME_MS 0u
#endif
#ifndef SEAMCTL_DBC_TASK_CONFIG_CYCLE_TIME_MS
#define SEAMCTL_DBC_TASK_CONFIG_CYCLE_TIME_MS 0u
#endif
#ifndef SEAMCTL_DBC_TASK_NORMAL_CYCLE_TIME_MS
#define SEAMCTL_DBC_TASK_NORMAL_CYCLE_TIME_MS 0u
#endif
#ifndef SEAMCTL_DBC_TASK_FORCE_CYCLE_TIME_MS
#define SEAMCTL_DBC_TASK_FORCE_CYCLE_TIME_MS 0u
#endif
#ifndef SEAMCTL_DBC_TASK_MOTION_CYCLE_TIME_MS
#define SEAMCTL_DBC_TASK_MOTION_CYCLE_TIME_MS 0u
#endif
#ifndef SEAMCTL_DBC_TASK_SEGMENT_CYCLE_TIME_MS
#define SEAMCTL_DBC_TASK_SEGMENT_CYCLE_TIME_MS 0u
#endif

#define INFO(NAME) \
    { SC_PROTO_##NAME##_ID, (uint8_t)SC_PROTO_##NAME##_LEN, (uint16_t)(SEAMCTL_DBC_##NAME##_CYCLE_TIME_MS), SEAMCTL_DBC_##NAME##_NAME }
static const sc_proto_info msg_info[SC_PROTO_MSG_COUNT] = {
    INFO(JOINT_CMD),   INFO(JOINT_STATE), INFO(JOINT_STATE_SEC), INFO(FT_SENSOR),  INFO(FT_SENSOR_SEC),
    INFO(DRIVE_STATUS), INFO(CTRL_STATUS), INFO(CTRL_MODEL),    INFO(TASK_CMD),   INFO(TASK_CONFIG),
    INFO(TASK_NORMAL), INFO(TASK_FORCE),  INFO(TASK_MOTION), INFO(TASK_SEGMENT),
};

const sc_proto_info *sc_proto_msg_info(sc_proto_kind kind)
{
    const unsigned k = (unsigned)kind;
    return k < (unsigned)SC_PROTO_MSG_COUNT ? &msg_info[k] : NULL;
}

sc_proto_kind sc_proto_kind_of(uint32_t id)
{
    unsigned k;
    for (k = 0; k < (unsigned)SC_PROTO_MSG_COUNT; ++k) {
        if (msg_info[k].id == id) {
            return (sc_proto_kind)k;
        }
    }
    return SC_PROTO_MSG_COUNT;
}

sc_status sc_proto_decode(const sc_can_frame *frame, sc_proto_msg *msg)
{
    sc_status st;
    if (msg == NULL) {
        return SC_ERR_NULL_ARG;
    }
    memset(msg, 0, sizeof *msg);
    msg->kind = SC_PROTO_MSG_COUNT;
    if (frame == NULL) {
        return SC_ERR_NULL_ARG;
    }
    switch (sc_proto_kind_of(frame->id)) {
    case SC_PROTO_JOINT_CMD: st = sc_proto_decode_joint_cmd(frame, &msg->u.joint_cmd, &msg->counter); break;
    case SC_PROTO_JOINT_STATE: st = sc_proto_decode_joint_state(frame, &msg->u.joint_state, &msg->counter); break;
    case SC_PROTO_JOINT_STATE_SEC:
        st = sc_proto_decode_joint_state_sec(frame, &msg->u.joint_state, &msg->counter);
        break;
    case SC_PROTO_FT_SENSOR: st = sc_proto_decode_ft_sensor(frame, &msg->u.ft_sensor, &msg->counter); break;
    case SC_PROTO_FT_SENSOR_SEC: st = sc_proto_decode_ft_sensor_sec(frame, &msg->u.ft_sensor, &msg->counter); break;
    case SC_PROTO_DRIVE_STATUS: st = sc_proto_decode_drive_status(frame, &msg->u.drive_status, &msg->counter); break;
    case SC_PROTO_CTRL_STATUS: st = sc_proto_decode_ctrl_status(frame, &msg->u.ctrl_status, &msg->counter); break;
    case SC_PROTO_CTRL_MODEL: st = sc_proto_decode_ctrl_model(frame, &msg->u.ctrl_model, &msg->counter); break;
    case SC_PROTO_TASK_CMD: st = sc_proto_decode_task_cmd(frame, &msg->u.task_cmd, &msg->counter); break;
    case SC_PROTO_TASK_CONFIG: st = sc_proto_decode_task_config(frame, &msg->u.task_config, &msg->counter); break;
    case SC_PROTO_TASK_NORMAL: st = sc_proto_decode_task_normal(frame, &msg->u.task_normal, &msg->counter); break;
    case SC_PROTO_TASK_FORCE: st = sc_proto_decode_task_force(frame, &msg->u.task_force, &msg->counter); break;
    case SC_PROTO_TASK_MOTION: st = sc_proto_decode_task_motion(frame, &msg->u.task_motion, &msg->counter); break;
    case SC_PROTO_TASK_SEGMENT: st = sc_proto_decode_task_segment(frame, &msg->u.task_segment, &msg->counter); break;
    case SC_PROTO_MSG_COUNT:
    default: st = SC_ERR_BAD_FRAME; break;
    }
    if (st == SC_OK) {
        msg->kind = sc_proto_kind_of(frame->id);
    } else {
        memset(msg, 0, sizeof *msg);
        msg->kind = SC_PROTO_MSG_COUNT;
    }
    return st;
}

sc_status sc_proto_encode(const sc_proto_msg *msg, sc_can_frame *out)
{
    if (msg == NULL || out == NULL) {
        if (out != NULL) {
            memset(out, 0, sizeof *out);
        }
        return SC_ERR_NULL_ARG;
    }
    switch (msg->kind) {
    case SC_PROTO_JOINT_CMD: return sc_proto_encode_joint_cmd(&msg->u.joint_cmd, msg->counter, out);
    case SC_PROTO_JOINT_STATE: return sc_proto_encode_joint_state(&msg->u.joint_state, msg->counter, out);
    case SC_PROTO_JOINT_STATE_SEC: return sc_proto_encode_joint_state_sec(&msg->u.joint_state, msg->counter, out);
    case SC_PROTO_FT_SENSOR: return sc_proto_encode_ft_sensor(&msg->u.ft_sensor, msg->counter, out);
    case SC_PROTO_FT_SENSOR_SEC: return sc_proto_encode_ft_sensor_sec(&msg->u.ft_sensor, msg->counter, out);
    case SC_PROTO_DRIVE_STATUS: return sc_proto_encode_drive_status(&msg->u.drive_status, msg->counter, out);
    case SC_PROTO_CTRL_STATUS: return sc_proto_encode_ctrl_status(&msg->u.ctrl_status, msg->counter, out);
    case SC_PROTO_CTRL_MODEL: return sc_proto_encode_ctrl_model(&msg->u.ctrl_model, msg->counter, out);
    case SC_PROTO_TASK_CMD: return sc_proto_encode_task_cmd(&msg->u.task_cmd, msg->counter, out);
    case SC_PROTO_TASK_CONFIG: return sc_proto_encode_task_config(&msg->u.task_config, msg->counter, out);
    case SC_PROTO_TASK_NORMAL: return sc_proto_encode_task_normal(&msg->u.task_normal, msg->counter, out);
    case SC_PROTO_TASK_FORCE: return sc_proto_encode_task_force(&msg->u.task_force, msg->counter, out);
    case SC_PROTO_TASK_MOTION: return sc_proto_encode_task_motion(&msg->u.task_motion, msg->counter, out);
    case SC_PROTO_TASK_SEGMENT: return sc_proto_encode_task_segment(&msg->u.task_segment, msg->counter, out);
    case SC_PROTO_MSG_COUNT:
    default:
        memset(out, 0, sizeof *out);
        return SC_ERR_BAD_INDEX;
    }
}
