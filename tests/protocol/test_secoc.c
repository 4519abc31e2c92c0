/* SecOC layer (secoc.h): layout from the DBC, the tag over exactly the
 * documented bytes, freshness per ID, epochs, keys, and the CRC on top. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "seamctl/cmac.h"
#include "seamctl/protocol.h"
#include "seamctl/secoc.h"

/* keys made by the test (a fixed pattern, no secret) */
static void make_key(uint8_t key[SC_SECOC_KEY_LEN], uint8_t seed)
{
    unsigned i;
    for (i = 0; i < SC_SECOC_KEY_LEN; ++i) {
        key[i] = (uint8_t)(seed * 37u + i * 11u + 1u);
    }
}

static sc_can_frame task_cmd_frame(uint8_t command, uint8_t counter)
{
    sc_proto_task_cmd m;
    sc_can_frame f;
    memset(&m, 0, sizeof m);
    m.command = command;
    assert_int_equal(sc_proto_encode_task_cmd(&m, counter, &f), SC_OK);
    return f;
}

static uint32_t le32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static void test_layout_is_the_dbc(void **state)
{
    unsigned idx, fv, mac;
    (void)state;
    assert_true(sc_secoc_layout(SC_PROTO_JOINT_CMD_ID, &idx, &fv, &mac));
    assert_int_equal(idx, 0u);
    assert_int_equal(fv, SC_PROTO_JOINT_CMD_FV_BYTE);
    assert_int_equal(mac, fv + SC_SECOC_FV_LEN);
    assert_true(mac + SC_SECOC_TAG_LEN <= SC_PROTO_JOINT_CMD_LEN - 2u);
    assert_true(sc_secoc_layout(SC_PROTO_TASK_MOTION_ID, NULL, NULL, NULL));
    /* the sensor streams, the reports and DRIVE_STATUS are not secured */
    assert_true(sc_secoc_layout(SC_PROTO_JOINT_STATE_SEC_ID, NULL, &fv, &mac));
    assert_int_equal(fv, SC_PROTO_JOINT_STATE_LEN - 2u); /* right after JOINT_STATE's signals */
    assert_int_equal(mac, SC_PROTO_JOINT_STATE_SEC_MAC_BYTE);
    assert_true(sc_secoc_layout(SC_PROTO_FT_SENSOR_SEC_ID, NULL, NULL, NULL));
    assert_false(sc_secoc_layout(SC_PROTO_JOINT_STATE_ID, &idx, &fv, &mac));
    assert_false(sc_secoc_layout(SC_PROTO_FT_SENSOR_ID, NULL, NULL, NULL));
    assert_false(sc_secoc_layout(SC_PROTO_CTRL_STATUS_ID, NULL, NULL, NULL));
    assert_false(sc_secoc_layout(SC_PROTO_DRIVE_STATUS_ID, NULL, NULL, NULL));
}

static void test_tag_covers_id_epoch_payload_and_fv(void **state)
{
    uint8_t key[SC_SECOC_KEY_LEN], buf[64], mac[16];
    sc_secoc_tx tx;
    sc_cmac_key ck;
    sc_can_frame f = task_cmd_frame(SC_TASK_COMMAND_ARM, 9u);
    const unsigned fvb = SC_PROTO_TASK_CMD_FV_BYTE, macb = SC_PROTO_TASK_CMD_MAC_BYTE;
    (void)state;
    make_key(key, 1u);
    sc_secoc_tx_init(&tx, key);
    assert_int_equal(sc_secoc_sign(&tx, &f), SC_ERR_FRESHNESS); /* no epoch announced yet */
    assert_int_equal(le32(&f.data[fvb]), 0u);
    sc_secoc_tx_epoch(&tx, 0xA1B2C3D4u);
    assert_int_equal(sc_secoc_sign(&tx, &f), SC_OK);
    assert_int_equal(le32(&f.data[fvb]), 1u);
    assert_int_equal(sc_secoc_frame_fv(&f), 1u);
    assert_int_equal(sc_e2e_verify(&f), SC_OK); /* re-sealed over the tag */
    /* recompute from the definition: ID lo, ID hi, epoch LE, bytes 0 .. mac-1 */
    buf[0] = (uint8_t)(SC_PROTO_TASK_CMD_ID & 0xFFu);
    buf[1] = (uint8_t)(SC_PROTO_TASK_CMD_ID >> 8);
    buf[2] = 0xD4u;
    buf[3] = 0xC3u;
    buf[4] = 0xB2u;
    buf[5] = 0xA1u;
    memcpy(&buf[6], f.data, macb);
    sc_cmac_init(&ck, key);
    sc_cmac(&ck, buf, 6u + macb, mac);
    assert_memory_equal(mac, &f.data[macb], SC_SECOC_TAG_LEN);
    /* the decode still sees the same command */
    {
        sc_proto_task_cmd m;
        uint8_t counter = 0;
        assert_int_equal(sc_proto_decode_task_cmd(&f, &m, &counter), SC_OK);
        assert_int_equal(m.command, SC_TASK_COMMAND_ARM);
        assert_int_equal(counter, 9u);
    }
}

static void test_verify_accepts_fresh_rejects_replay_forgery_other_epoch(void **state)
{
    uint8_t key[SC_SECOC_KEY_LEN], other[SC_SECOC_KEY_LEN];
    sc_secoc_tx tx;
    sc_secoc_rx rx, rx_restarted, rx_other_key, rx_nokey;
    sc_can_frame a = task_cmd_frame(SC_TASK_COMMAND_ARM, 0u), b = task_cmd_frame(SC_TASK_COMMAND_START, 1u), c;
    unsigned bit, idx = 0;
    (void)state;
    make_key(key, 2u);
    make_key(other, 3u);
    sc_secoc_tx_init(&tx, key);
    sc_secoc_tx_epoch(&tx, 77u);
    sc_secoc_rx_init(&rx, key, 77u);
    sc_secoc_rx_init(&rx_restarted, key, 78u);
    sc_secoc_rx_init(&rx_other_key, other, 77u);
    sc_secoc_rx_init(&rx_nokey, NULL, 77u);
    assert_int_equal(sc_secoc_sign(&tx, &a), SC_OK);
    assert_int_equal(sc_secoc_sign(&tx, &b), SC_OK);
    assert_int_equal(sc_secoc_verify(&rx_restarted, &a), SC_ERR_MAC); /* recorded for another epoch */
    assert_int_equal(sc_secoc_verify(&rx_other_key, &a), SC_ERR_MAC);
    assert_int_equal(sc_secoc_verify(&rx_nokey, &a), SC_ERR_MAC);
    assert_int_equal(sc_secoc_verify(&rx, &b), SC_OK);
    assert_true(sc_secoc_layout(SC_PROTO_TASK_CMD_ID, &idx, NULL, NULL));
    assert_int_equal(rx.last_fv[idx], 2u);
    assert_int_equal(sc_secoc_verify(&rx, &b), SC_ERR_FRESHNESS); /* replay */
    assert_int_equal(sc_secoc_verify(&rx, &a), SC_ERR_FRESHNESS); /* older than the last accepted */
    /* every single-bit change of payload, fv or tag is caught (CRC re-sealed, as a forger would) */
    for (bit = 0; bit < 8u * (SC_PROTO_TASK_CMD_LEN - 2u); ++bit) {
        sc_secoc_rx fresh;
        sc_secoc_rx_init(&fresh, key, 77u);
        c = b;
        c.data[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
        assert_int_equal(sc_e2e_seal(&c), SC_OK);
        if (bit / 8u >= SC_PROTO_TASK_CMD_MAC_BYTE + SC_SECOC_TAG_LEN) {
            assert_int_equal(sc_secoc_verify(&fresh, &c), SC_OK); /* padding is not authenticated... */
            continue;
        }
        assert_int_not_equal(sc_secoc_verify(&fresh, &c), SC_OK);
    }
    /* the frame under another secured ID of the same length fails too */
    c = b;
    c.id = SC_PROTO_JOINT_CMD_ID;
    assert_int_equal(sc_secoc_verify(&rx, &c), SC_ERR_BAD_FRAME); /* JOINT_CMD is 32 bytes, TASK_CMD 20 */
}

static void test_freshness_per_id_and_exhaustion(void **state)
{
    uint8_t key[SC_SECOC_KEY_LEN];
    sc_secoc_tx tx;
    sc_secoc_rx rx;
    sc_proto_task_force tf;
    sc_can_frame cmd = task_cmd_frame(SC_TASK_COMMAND_NONE, 0u), force;
    (void)state;
    make_key(key, 4u);
    memset(&tf, 0, sizeof tf);
    assert_int_equal(sc_proto_encode_task_force(&tf, 0u, &force), SC_OK);
    sc_secoc_tx_init(&tx, key);
    sc_secoc_tx_epoch(&tx, 5u);
    sc_secoc_rx_init(&rx, key, 5u);
    assert_int_equal(sc_secoc_sign(&tx, &force), SC_OK); /* fv 1 */
    assert_int_equal(sc_secoc_sign(&tx, &cmd), SC_OK);   /* fv 2 */
    /* the later TASK_CMD overtakes the TASK_FORCE (another ID): both accepted */
    assert_int_equal(sc_secoc_verify(&rx, &cmd), SC_OK);
    assert_int_equal(sc_secoc_verify(&rx, &force), SC_OK);
    /* a counter at its end stops signing instead of wrapping */
    tx.fv = UINT32_MAX - 1u;
    assert_int_equal(sc_secoc_sign(&tx, &cmd), SC_OK);
    assert_int_equal(sc_secoc_frame_fv(&cmd), UINT32_MAX);
    assert_int_equal(sc_secoc_sign(&tx, &cmd), SC_ERR_FRESHNESS);
    assert_int_equal(sc_secoc_frame_fv(&cmd), UINT32_MAX); /* unchanged */
}

static void test_bad_arguments(void **state)
{
    uint8_t key[SC_SECOC_KEY_LEN];
    sc_secoc_tx tx;
    sc_secoc_rx rx;
    sc_can_frame f = task_cmd_frame(SC_TASK_COMMAND_NONE, 0u);
    sc_proto_ft_sensor ft;
    (void)state;
    make_key(key, 5u);
    sc_secoc_tx_init(&tx, key);
    sc_secoc_tx_epoch(&tx, 1u);
    sc_secoc_rx_init(&rx, key, 1u);
    assert_int_equal(sc_secoc_sign(NULL, &f), SC_ERR_NULL_ARG);
    assert_int_equal(sc_secoc_sign(&tx, NULL), SC_ERR_NULL_ARG);
    assert_int_equal(sc_secoc_verify(NULL, &f), SC_ERR_NULL_ARG);
    assert_int_equal(sc_secoc_verify(&rx, NULL), SC_ERR_NULL_ARG);
    f.len = 8u; /* the old, unsecured TASK_CMD length */
    assert_int_equal(sc_secoc_sign(&tx, &f), SC_ERR_BAD_FRAME);
    assert_int_equal(sc_secoc_verify(&rx, &f), SC_ERR_BAD_FRAME);
    memset(&ft, 0, sizeof ft);
    assert_int_equal(sc_proto_encode_ft_sensor(&ft, 0u, &f), SC_OK);
    assert_int_equal(sc_secoc_sign(&tx, &f), SC_ERR_BAD_FRAME);
    assert_int_equal(sc_secoc_frame_fv(&f), 0u);
    assert_int_equal(sc_secoc_frame_fv(NULL), 0u);
    assert_int_equal(tx.fv, 0u); /* nothing consumed */
    sc_secoc_tx_init(NULL, key);
    sc_secoc_rx_init(NULL, key, 0u);
    sc_secoc_tx_epoch(NULL, 0u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_layout_is_the_dbc),
        cmocka_unit_test(test_tag_covers_id_epoch_payload_and_fv),
        cmocka_unit_test(test_verify_accepts_fresh_rejects_replay_forgery_other_epoch),
        cmocka_unit_test(test_freshness_per_id_and_exhaustion),
        cmocka_unit_test(test_bad_arguments),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
