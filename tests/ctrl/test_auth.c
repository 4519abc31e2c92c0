/*
 * SecOC at the controller (docs/security.md): only authentic, fresh TASK_*
 * frames act; a forged frame never reaches the range checks or the alive
 * counters; JOINT_CMD is signed for the epoch the drives announce, and the
 * announced epoch of the controller is on the wire in CTRL_STATUS.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>
#include <cmocka.h>

#include "harness.h"
#include "scenes.h"
#include "seamctl/secoc.h"

static harness H;

static void start(void)
{
    sc_ctrl_params p;
    sc_ctrl_tool tool;
    h_params(&p);
    h_load_tool("sim/tools/fork2.tool", &tool);
    h_init(&H, &tool, &p);
    h_cycle(&H);
}

static sc_can_frame task_cmd(uint8_t command)
{
    sc_proto_task_cmd m;
    sc_can_frame f;
    memset(&m, 0, sizeof m);
    m.command = command;
    assert_int_equal(sc_proto_encode_task_cmd(&m, sc_e2e_tx_next(&H.tx_task[0]), &f), SC_OK);
    return f;
}

/* frames rejected since init (CTRL_STATUS.rejects): here all for their tag or freshness */
static uint32_t rejects(void)
{
    return H.ctrl.diag.rejects;
}

static void test_unsigned_wrong_key_and_replayed_frames_do_nothing(void **state)
{
    sc_ctrl_params p;
    sc_can_frame f, signed_arm;
    sc_secoc_tx rogue;
    uint8_t other[SC_SECOC_KEY_LEN];
    unsigned i;
    (void)state;
    h_params(&p);
    scene_plate(&H, &p, 5.0); /* a valid task, sent by the operator */
    h_cycle(&H);
    /* a node without the key: an ARM with a valid CRC but no tag */
    f = task_cmd(SC_TASK_COMMAND_ARM);
    assert_int_equal(sc_ctrl_rx(&H.ctrl, &f), SC_ERR_MAC);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_IDLE);
    /* a node with another key, for the right epoch */
    for (i = 0; i < SC_SECOC_KEY_LEN; ++i) {
        other[i] = (uint8_t)(H.keys.operator_key[i] ^ (i == 5u ? 0x01u : 0x00u));
    }
    sc_secoc_tx_init(&rogue, other);
    sc_secoc_tx_epoch(&rogue, H.keys.ctrl_epoch);
    rogue.fv = 1000000u; /* fresh enough: the tag is what fails */
    f = task_cmd(SC_TASK_COMMAND_ARM);
    assert_int_equal(sc_secoc_sign(&rogue, &f), SC_OK);
    assert_int_equal(sc_ctrl_rx(&H.ctrl, &f), SC_ERR_MAC);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_IDLE);
    assert_int_equal(rejects(), 2u);
    assert_int_equal(H.ctrl.diag.reject_reason, SC_REJECT_MAC);
    /* the real key, for an earlier epoch of the controller (a recording): refused */
    sc_secoc_tx_init(&rogue, H.keys.operator_key);
    sc_secoc_tx_epoch(&rogue, H.keys.ctrl_epoch + 1u);
    rogue.fv = 2000000u;
    f = task_cmd(SC_TASK_COMMAND_ARM);
    assert_int_equal(sc_secoc_sign(&rogue, &f), SC_OK);
    assert_int_equal(sc_ctrl_rx(&H.ctrl, &f), SC_ERR_MAC);
    assert_int_equal(h_run(&H, 50u, SC_CTRL_STATE_ARMED), 50u);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_IDLE);
    /* the operator: accepted once; the same frame again is a replay */
    signed_arm = task_cmd(SC_TASK_COMMAND_ARM);
    h_sign(&H, &signed_arm);
    h_send_raw(&H, &signed_arm);
    h_run(&H, 500u, SC_CTRL_STATE_ARMED);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_ARMED);
    h_send_cmd(&H, SC_TASK_COMMAND_STOP);
    h_cycle(&H);
    h_run(&H, 200u, SC_CTRL_STATE_IDLE);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_IDLE);
    assert_int_equal(sc_ctrl_rx(&H.ctrl, &signed_arm), SC_ERR_FRESHNESS);
    assert_int_equal(h_run(&H, 50u, SC_CTRL_STATE_ARMED), 50u);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_IDLE);
    assert_int_equal(rejects(), 4u);
    assert_int_equal(H.ctrl.diag.reject_reason, SC_REJECT_FRESHNESS);
}

static void test_forged_out_of_range_command_does_not_fault(void **state)
{
    sc_can_frame f;
    (void)state;
    start();
    /* command 200 is out of the DBC range: from the operator it latches COMMAND,
     * from a node without the key it is only a rejected frame */
    f = task_cmd(SC_TASK_COMMAND_NONE);
    f.data[0] = 200u;
    assert_int_equal(sc_e2e_seal(&f), SC_OK);
    assert_int_equal(sc_ctrl_rx(&H.ctrl, &f), SC_ERR_MAC);
    h_cycle(&H);
    assert_int_equal(h_state(&H), SC_CTRL_STATE_IDLE);
    assert_int_equal(h_fault(&H), SC_CTRL_FAULT_NONE);
    f = task_cmd(SC_TASK_COMMAND_NONE);
    f.data[0] = 200u;
    h_sign(&H, &f);
    assert_int_equal(sc_ctrl_rx(&H.ctrl, &f), SC_ERR_RANGE);
    h_cycle(&H);
    assert_int_equal(h_fault(&H), SC_CTRL_FAULT_COMMAND);
}

static void test_joint_cmd_signed_for_the_drives_epoch(void **state)
{
    sc_proto_drive_status ds;
    sc_secoc_rx drives, stale_drives;
    sc_can_frame f;
    uint32_t fv0;
    (void)state;
    start();
    /* the harness's drives announced keys.drive_epoch at step 0: every command since is signed for it */
    sc_secoc_rx_init(&drives, H.keys.drive_key, H.keys.drive_epoch);
    assert_int_equal(sc_secoc_verify(&drives, &H.cmd_frame), SC_OK);
    {
        /* a controller that has heard no DRIVE_STATUS sends unsigned commands the drives reject */
        static sc_ctrl bare;
        sc_can_frame stop;
        assert_int_equal(sc_ctrl_init(&bare, &H.arm, &H.tool, &H.params), SC_OK);
        assert_int_equal(sc_ctrl_set_keys(&bare, H.keys.operator_key, H.keys.drive_key, 7u), SC_OK);
        assert_int_equal(sc_ctrl_stop_frame(&bare, &stop), SC_OK);
        assert_int_equal(sc_secoc_frame_fv(&stop), 0u);
        assert_int_equal(sc_secoc_verify(&drives, &stop), SC_ERR_MAC);
    }
    sc_secoc_rx_init(&drives, H.keys.drive_key, 0x5eed1234u);
    memset(&ds, 0, sizeof ds);
    ds.epoch = 0x5eed1234u;
    assert_int_equal(sc_proto_encode_drive_status(&ds, sc_e2e_tx_next(&H.tx_drive), &f), SC_OK);
    h_send_raw(&H, &f);
    h_cycle(&H);
    assert_int_equal(sc_secoc_verify(&drives, &H.cmd_frame), SC_OK);
    fv0 = sc_secoc_frame_fv(&H.cmd_frame);
    h_cycle(&H);
    assert_int_equal(sc_secoc_frame_fv(&H.cmd_frame), fv0 + 1u);
    assert_int_equal(sc_secoc_verify(&drives, &H.cmd_frame), SC_OK);
    /* drives restarted with a new epoch: the controller follows their announcement */
    sc_secoc_rx_init(&stale_drives, H.keys.drive_key, 0x5eed1234u);
    ds.epoch = 0x0badcafeu;
    assert_int_equal(sc_proto_encode_drive_status(&ds, sc_e2e_tx_next(&H.tx_drive), &f), SC_OK);
    h_send_raw(&H, &f);
    h_cycle(&H);
    sc_secoc_rx_init(&drives, H.keys.drive_key, 0x0badcafeu);
    assert_int_equal(sc_secoc_verify(&drives, &H.cmd_frame), SC_OK);
    assert_int_equal(sc_secoc_verify(&stale_drives, &H.cmd_frame), SC_ERR_MAC);
}

static void test_epoch_is_announced(void **state)
{
    unsigned i;
    (void)state;
    start();
    for (i = 0; i < 12u; ++i) {
        h_cycle(&H);
    }
    assert_true(H.n_status > 0u);
    assert_int_equal(H.status.epoch, H.keys.ctrl_epoch);
    /* the largest accepted freshness value, for a script that starts after this one */
    assert_true(H.op_tx.fv > 0u);
    assert_int_equal(H.status.task_fv, H.op_tx.fv);
}

static void test_no_keys_rejects_everything(void **state)
{
    sc_ctrl c;
    sc_ctrl_params p;
    sc_ctrl_tool tool;
    sc_arm arm;
    sc_can_frame f;
    sc_secoc_tx op;
    (void)state;
    h_params(&p);
    h_load_tool("sim/tools/fork2.tool", &tool);
    sc_arm_ur5e(&arm);
    assert_int_equal(sc_ctrl_init(&c, &arm, &tool, &p), SC_OK);
    f = task_cmd(SC_TASK_COMMAND_ARM);
    sc_secoc_tx_init(&op, H.keys.operator_key);
    sc_secoc_tx_epoch(&op, 0u);
    assert_int_equal(sc_secoc_sign(&op, &f), SC_OK);
    assert_int_equal(sc_ctrl_rx(&c, &f), SC_ERR_MAC); /* no key installed yet */
    assert_int_equal(sc_ctrl_set_keys(NULL, H.keys.operator_key, H.keys.drive_key, 1u), SC_ERR_NULL_ARG);
    assert_int_equal(sc_ctrl_set_keys(&c, NULL, H.keys.drive_key, 1u), SC_ERR_NULL_ARG);
    memset(&c, 0, sizeof c);
    assert_int_equal(sc_ctrl_set_keys(&c, H.keys.operator_key, H.keys.drive_key, 1u), SC_ERR_BAD_PARAM);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_unsigned_wrong_key_and_replayed_frames_do_nothing),
        cmocka_unit_test(test_forged_out_of_range_command_does_not_fault),
        cmocka_unit_test(test_joint_cmd_signed_for_the_drives_epoch),
        cmocka_unit_test(test_epoch_is_announced),
        cmocka_unit_test(test_no_keys_rejects_everything),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
