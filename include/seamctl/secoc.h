/**
 * @file secoc.h
 * @brief Authenticated frames in the style of AUTOSAR SecOC: a freshness
 *        value and a truncated AES-128-CMAC on every frame that can move
 *        the arm or change the controller's state (docs/security.md).
 *
 * Secured messages are those of SC_PROTO_SECURED_TABLE (protocol_wire.h,
 * generated from the DBC: the messages with `fv` and `mac` signals):
 * JOINT_CMD (controller -> drives), the six TASK_* frames (operator ->
 * controller) and, where the sensor streams are authenticated (sensor_auth),
 * JOINT_STATE_SEC and FT_SENSOR_SEC (drives and F/T sensor -> controller, the
 * sensor link's key). Layout of a secured frame's payload, in byte order:
 *
 *     authentic payload (the signals, incl. the E2E alive counter)
 *     fv   4 bytes LE   freshness value, at SC_PROTO_<MSG>_FV_BYTE
 *     mac  8 bytes      the first 8 bytes of the CMAC, at SC_PROTO_<MSG>_MAC_BYTE
 *     (padding to the FD length, zero)
 *     crc  2 bytes LE   the E2E CRC over everything before it (protocol.h)
 *
 * The authenticator is the first SC_SECOC_TAG_LEN bytes of
 *
 *     CMAC(key, ID lo, ID hi, epoch (4 bytes LE), payload[0 .. mac byte - 1])
 *
 * i.e. it covers the ID, the receiver's epoch, every signal and the
 * freshness value; the E2E CRC is computed over the tag as well, so a
 * receiver checks the CRC first (cheap: noise) and the MAC second.
 *
 * Freshness: every sender keeps one counter per link (sc_secoc_tx), +1 per
 * secured frame it sends, and every receiver keeps the last accepted value
 * per secured message (sc_secoc_rx.last_fv). A frame is fresh when its fv
 * is greater than the last accepted fv of its ID: a replayed frame never
 * is. The epoch is a random value the receiver draws when it starts and
 * announces (CTRL_STATUS.epoch for the controller, DRIVE_STATUS.epoch for
 * the drives); senders put it into the MAC, so frames recorded in an earlier
 * session of the receiver fail the MAC after its restart. A sender whose
 * counter reaches 0xFFFFFFFF stops signing (SC_ERR_FRESHNESS): at 1 kHz
 * that is after 49.7 days on one key and epoch; restart the receiver (new
 * epoch) and the sender.
 *
 * Pure C99: no OS, no clock, no heap; the key material lives in the
 * caller's structs. Cost (the CMAC of 2 + 4 + mac-byte bytes): 2 AES blocks
 * for JOINT_CMD, TASK_CMD, TASK_FORCE and FT_SENSOR_SEC; 3 for TASK_NORMAL,
 * TASK_CONFIG and TASK_MOTION; 4 for JOINT_STATE_SEC (cmac.h has the
 * instruction cost per block on the M4F).
 */
#ifndef SEAMCTL_SECOC_H
#define SEAMCTL_SECOC_H

#include <stddef.h>
#include <stdint.h>
#include "seamctl/cmac.h"
#include "seamctl/core.h"
#include "seamctl/port.h"

/** Key length (bytes): AES-128. */
#define SC_SECOC_KEY_LEN 16u
/** Freshness value on the wire (bytes, little-endian). */
#define SC_SECOC_FV_LEN 4u
/** Truncated MAC on the wire (bytes): 64 bits, the minimum SecOC recommends for CAN FD. */
#define SC_SECOC_TAG_LEN 8u
/** Number of secured messages (SC_PROTO_SECURED_TABLE). */
#define SC_SECOC_MSGS 9u

/** Sender side of one link (zero-initialise and call sc_secoc_tx_init). */
typedef struct {
    sc_cmac_key key;     /**< the link's key, expanded */
    uint32_t epoch;      /**< the receiver's announced epoch (sc_secoc_tx_epoch) */
    uint32_t fv;         /**< freshness value of the last frame signed (0: none yet) */
    int has_epoch;       /**< an epoch was announced: signing is possible */
} sc_secoc_tx;

/** Receiver side of one link (sc_secoc_rx_init). */
typedef struct {
    sc_cmac_key key;                 /**< the link's key, expanded */
    uint32_t epoch;                  /**< this receiver's epoch (announced by its owner) */
    uint32_t last_fv[SC_SECOC_MSGS]; /**< last accepted freshness value per secured message (0: none) */
    int keyed;                       /**< a key was installed: 0 rejects every secured frame (SC_ERR_MAC) */
} sc_secoc_rx;

/**
 * Layout of a secured message: 1 and its index (0..SC_SECOC_MSGS-1, the
 * SC_PROTO_SECURED_TABLE order), fv byte and mac byte when `id` is one,
 * else 0 (outputs untouched; any may be NULL). O(SC_SECOC_MSGS). Cannot fail.
 */
int sc_secoc_layout(uint32_t id, unsigned *index, unsigned *fv_byte, unsigned *mac_byte);

/** Install `key` (SC_SECOC_KEY_LEN bytes) into a sender; no epoch yet, fv = 0.
 *  NULL tx is ignored; NULL key leaves it unable to sign. Cost: one key expansion and one AES block. */
void sc_secoc_tx_init(sc_secoc_tx *tx, const uint8_t *key);

/** The receiver announced `epoch`: sign for it from now on (the freshness counter
 *  keeps counting). NULL ignored. O(1). */
void sc_secoc_tx_epoch(sc_secoc_tx *tx, uint32_t epoch);

/**
 * Sign a frame just encoded (sc_proto_encode_*): write fv = tx->fv + 1 and
 * the tag, and re-seal the E2E CRC.
 * @retval SC_OK
 * @retval SC_ERR_NULL_ARG
 * @retval SC_ERR_BAD_FRAME not a secured ID, or not its DBC length
 * @retval SC_ERR_FRESHNESS no epoch announced yet, or the counter is exhausted
 * On failure the frame is unchanged (its fv and mac stay zero: every receiver rejects it).
 * Cost: one CMAC (2 or 3 AES blocks) plus one CRC.
 */
sc_status sc_secoc_sign(sc_secoc_tx *tx, sc_can_frame *frame);

/** Install `key` and this receiver's `epoch`; no frame accepted yet. NULL key:
 *  every secured frame is rejected (SC_ERR_MAC). NULL rx ignored. Cost: as sc_secoc_tx_init. */
void sc_secoc_rx_init(sc_secoc_rx *rx, const uint8_t *key, uint32_t epoch);

/**
 * Check a secured frame whose length and CRC were already checked:
 * freshness first (no AES for a replay), then the tag, compared in
 * constant time. Accepting a frame sets last_fv of its ID.
 * @retval SC_OK authentic and fresh
 * @retval SC_ERR_NULL_ARG
 * @retval SC_ERR_BAD_FRAME not a secured ID, or not its DBC length
 * @retval SC_ERR_FRESHNESS fv not greater than the last accepted fv of its ID
 * @retval SC_ERR_MAC no key, an unsigned frame (fv 0), or the tag does not match
 * Cost: one CMAC (2 or 3 AES blocks) when the frame is fresh, O(1) otherwise.
 */
sc_status sc_secoc_verify(sc_secoc_rx *rx, const sc_can_frame *frame);

/** The freshness value carried by a frame (0 for a non-secured ID or a short frame). O(1). */
uint32_t sc_secoc_frame_fv(const sc_can_frame *frame);

#endif /* SEAMCTL_SECOC_H */
