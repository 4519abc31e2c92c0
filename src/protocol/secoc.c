/* SecOC-style authentication of the secured frames (secoc.h): freshness
 * value and truncated AES-128-CMAC, laid out as the DBC's fv and mac
 * signals say (protocol_wire.h, generated from the DBC). */
#include <string.h>
#include "seamctl/protocol.h"
#include "seamctl/secoc.h"

typedef struct {
    uint32_t id;
    uint8_t len;
    uint8_t fv_byte;
    uint8_t mac_byte;
} secured_msg;

#define SECURED_ROW(NAME) \
    { SC_PROTO_##NAME##_ID, (uint8_t)SC_PROTO_##NAME##_LEN, (uint8_t)SC_PROTO_##NAME##_FV_BYTE, (uint8_t)SC_PROTO_##NAME##_MAC_BYTE },
static const secured_msg secured[] = {SC_PROTO_SECURED_TABLE(SECURED_ROW)};

typedef char secoc_msgs_match[(sizeof secured / sizeof secured[0] == SC_SECOC_MSGS) ? 1 : -1];

/* The MAC input: ID (2 bytes LE), epoch (4 bytes LE), payload up to the tag. */
#define MAC_HEAD 6u

int sc_secoc_layout(uint32_t id, unsigned *index, unsigned *fv_byte, unsigned *mac_byte)
{
    unsigned k;
    for (k = 0; k < SC_SECOC_MSGS; ++k) {
        if (secured[k].id == id) {
            if (index != NULL) {
                *index = k;
            }
            if (fv_byte != NULL) {
                *fv_byte = secured[k].fv_byte;
            }
            if (mac_byte != NULL) {
                *mac_byte = secured[k].mac_byte;
            }
            return 1;
        }
    }
    return 0;
}

static const secured_msg *find(const sc_can_frame *frame, unsigned *index)
{
    unsigned k;
    if (!sc_secoc_layout(frame->id, &k, NULL, NULL) || frame->len != secured[k].len) {
        return NULL;
    }
    *index = k;
    return &secured[k];
}

static void put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)((v >> 8) & 0xFFu);
    p[2] = (uint8_t)((v >> 16) & 0xFFu);
    p[3] = (uint8_t)(v >> 24);
}

static uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

/* The full 16-byte CMAC of the frame's authenticated bytes for `epoch`. */
static void frame_mac(const sc_cmac_key *key, uint32_t epoch, const sc_can_frame *frame, const secured_msg *m,
                      uint8_t mac[16])
{
    uint8_t buf[MAC_HEAD + SC_CAN_MAX_LEN];
    buf[0] = (uint8_t)(frame->id & 0xFFu);
    buf[1] = (uint8_t)((frame->id >> 8) & 0xFFu);
    put_u32(&buf[2], epoch);
    memcpy(&buf[MAC_HEAD], frame->data, m->mac_byte);
    sc_cmac(key, buf, MAC_HEAD + (size_t)m->mac_byte, mac);
}

void sc_secoc_tx_init(sc_secoc_tx *tx, const uint8_t *key)
{
    if (tx == NULL) {
        return;
    }
    memset(tx, 0, sizeof *tx);
    if (key != NULL) {
        sc_cmac_init(&tx->key, key);
    }
}

void sc_secoc_tx_epoch(sc_secoc_tx *tx, uint32_t epoch)
{
    if (tx != NULL) {
        tx->epoch = epoch;
        tx->has_epoch = 1;
    }
}

sc_status sc_secoc_sign(sc_secoc_tx *tx, sc_can_frame *frame)
{
    const secured_msg *m;
    unsigned k;
    uint8_t mac[16];
    if (tx == NULL || frame == NULL) {
        return SC_ERR_NULL_ARG;
    }
    m = find(frame, &k);
    if (m == NULL) {
        return SC_ERR_BAD_FRAME;
    }
    if (!tx->has_epoch || tx->fv == UINT32_MAX) {
        return SC_ERR_FRESHNESS;
    }
    tx->fv += 1u;
    put_u32(&frame->data[m->fv_byte], tx->fv);
    frame_mac(&tx->key, tx->epoch, frame, m, mac);
    memcpy(&frame->data[m->mac_byte], mac, SC_SECOC_TAG_LEN);
    return sc_e2e_seal(frame);
}

void sc_secoc_rx_init(sc_secoc_rx *rx, const uint8_t *key, uint32_t epoch)
{
    if (rx == NULL) {
        return;
    }
    memset(rx, 0, sizeof *rx);
    rx->epoch = epoch;
    if (key != NULL) {
        sc_cmac_init(&rx->key, key);
        rx->keyed = 1;
    }
}

sc_status sc_secoc_verify(sc_secoc_rx *rx, const sc_can_frame *frame)
{
    const secured_msg *m;
    unsigned k;
    uint32_t fv;
    uint8_t mac[16];
    int ok;
    if (rx == NULL || frame == NULL) {
        return SC_ERR_NULL_ARG;
    }
    m = find(frame, &k);
    if (m == NULL) {
        return SC_ERR_BAD_FRAME;
    }
    if (!rx->keyed) {
        return SC_ERR_MAC;
    }
    fv = get_u32(&frame->data[m->fv_byte]);
    if (fv == 0u) {
        return SC_ERR_MAC; /* never signed: senders start at 1 */
    }
    if (fv <= rx->last_fv[k]) {
        return SC_ERR_FRESHNESS;
    }
    frame_mac(&rx->key, rx->epoch, frame, m, mac);
    ok = sc_ct_equal(mac, &frame->data[m->mac_byte], SC_SECOC_TAG_LEN);
    if (!ok) {
        return SC_ERR_MAC;
    }
    rx->last_fv[k] = fv;
    return SC_OK;
}

uint32_t sc_secoc_frame_fv(const sc_can_frame *frame)
{
    unsigned k;
    if (frame == NULL) {
        return 0u;
    }
    if (find(frame, &k) == NULL) {
        return 0u;
    }
    return get_u32(&frame->data[secured[k].fv_byte]);
}
