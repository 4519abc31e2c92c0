/* Scripted in-process command source (see script.h). */
#include "script.h"

#include <string.h>

void sim_script_init(sim_script *s, sc_can_port *port, sim_script_policy policy, void *ctx)
{
    memset(s, 0, sizeof *s);
    s->port = port;
    s->policy = policy;
    s->ctx = ctx;
    sc_e2e_tx_init(&s->tx);
}

void sim_script_set_key(sim_script *s, const uint8_t *key)
{
    sc_secoc_tx_init(&s->sec, key);
}

int sim_script_respond(sim_script *s)
{
    int got_state = 0, got_ft = 0;
    unsigned i;
    for (i = 0; i < 256u; ++i) {
        sc_can_frame fr;
        sc_proto_msg msg;
        if (s->port->recv(s->port, &fr, 0u) != SC_OK) {
            break;
        }
        if (sc_proto_decode(&fr, &msg) != SC_OK) {
            s->bad++;
            continue;
        }
        if (msg.kind == SC_PROTO_JOINT_STATE) {
            s->js = msg.u.joint_state;
            s->states++;
            got_state = 1;
            got_ft = 0;
        } else if (msg.kind == SC_PROTO_DRIVE_STATUS) {
            sc_secoc_tx_epoch(&s->sec, msg.u.drive_status.epoch);
        } else if (msg.kind == SC_PROTO_FT_SENSOR) {
            s->ft = msg.u.ft_sensor;
            s->fts++;
            got_ft = 1;
        }
    }
    if (got_state) {
        double qd[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        uint8_t mode = SC_JOINT_MODE_STOP;
        sc_proto_joint_cmd cmd;
        sc_can_frame fr;
        const int ft_ok = got_ft && s->ft.step == s->js.step;
        if (s->policy != NULL && s->policy(s->ctx, &s->js, ft_ok ? &s->ft : NULL, qd, &mode) != 0) {
            return 0;
        }
        memset(&cmd, 0, sizeof cmd);
        for (i = 0; i < 6u; ++i) {
            cmd.qd_radps[i] = qd[i];
        }
        cmd.step = s->js.step;
        cmd.mode = mode;
        if (sc_proto_encode_joint_cmd(&cmd, sc_e2e_tx_next(&s->tx), &fr) != SC_OK) {
            return 0;
        }
        (void)sc_secoc_sign(&s->sec, &fr); /* unsigned without a key or an epoch */
        if (s->port->send(s->port, &fr) == SC_OK) {
            s->sent++;
            return 1;
        }
    }
    return 0;
}
