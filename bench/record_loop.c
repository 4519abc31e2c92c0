/*
 * Records closed-loop runs of the controller for the controller-step
 * benchmark (see recording.h): the controller (src/ctrl, the -O2 release
 * library) against the simulator (sim/: ODE arm, sensor noise, friction) in
 * one process over the loopback port, lockstep, with the shipped
 * configurations and scenes: the closed loop of tests/support/closed_loop.h,
 * which tests/ctrl/test_closed_loop.c runs too.
 *
 *   record_loop one_point   OUT.rec   plane:  press 6 N, then slide 5 mm/s along the contact frame's X
 *   record_loop two_point   OUT.rec   vgroove: press 8 N per flank, then Slide 10 mm/s along the seam
 *   record_loop three_point OUT.rec   corner:  press 5 N on each of the three walls
 *
 * Each run: 20 idle cycles, the task frames (normals from the simulator's
 * geometry), ARM (tare), START, approach until CONTACT, 2000 cycles to
 * settle, the motion command if any and 300 cycles more, then the window of
 * WINDOW_STEPS cycles. The recording fails (exit 1) if the controller is not
 * in CONTACT with every expected contact made and no fault through the
 * whole window. Deterministic: the simulator reads no clock.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "closed_loop.h"
#include "recording.h"

#define WINDOW_STEPS 2000u
#define MAX_EVENTS 400000u

typedef struct {
    const char *task, *scene, *config;
    double force_n, tilt_rad;
    uint8_t motion_mask;   /* basis-rate mask after settling (0: none) */
    double motion[6];      /* basis rates */
} task_spec;

static const task_spec specs[] = {
    {"one_point", "sim/scenes/plane.scene", "config/plane.conf", 6.0, 0.05, 0x08u, {0, 0, 0, 0.005, 0, 0}},
    {"two_point", "sim/scenes/vgroove.scene", "config/vgroove.conf", 8.0, 0.0, 0x0Fu, {0, 0, 0, 0.01, 0, 0}},
    {"three_point", "sim/scenes/corner.scene", "config/corner.conf", 5.0, 0.0, 0u, {0, 0, 0, 0, 0, 0}},
};

typedef struct {
    cl_loop cl;
    rec_event *ev;
    uint32_t n_ev;
} rec_loop;

static rec_loop L;

static void die(const char *what, const char *detail)
{
    fprintf(stderr, "record_loop: %s%s%s\n", what, detail ? ": " : "", detail ? detail : "");
    exit(1);
}

static void check(rec_loop *l, sc_status st)
{
    if (st != SC_OK) {
        die(l->cl.error, NULL);
    }
}

static void add_event(rec_loop *l, uint32_t kind, const sc_can_frame *f)
{
    rec_event *e;
    if (l->n_ev >= MAX_EVENTS) {
        die("too many events", NULL);
    }
    e = &l->ev[l->n_ev++];
    memset(e, 0, sizeof *e);
    e->kind = kind;
    e->cycle = l->cl.cycles;
    if (f != NULL) {
        e->frame = *f;
    }
}

/* the loop's observers: every frame the controller receives, every step, every frame it sends */
static void on_rx(void *user, const sc_can_frame *f)
{
    add_event(user, REC_RX, f);
}

static void on_step(void *user)
{
    add_event(user, REC_STEP, NULL);
}

static void on_out(void *user, const sc_ctrl_out *out)
{
    unsigned i;
    for (i = 0; i < out->n_frames; ++i) {
        add_event(user, REC_OUT, &out->frame[i]);
    }
}

static void run_until(rec_loop *l, unsigned n, int state)
{
    sc_status st;
    const sc_ctrl_diag *d;
    (void)cl_run(&l->cl, n, state, &st);
    check(l, st);
    d = sc_ctrl_diagnostics(&l->cl.ctrl);
    if (d->state != state) {
        fprintf(stderr, "record_loop: cycle %u: state %s fault %s (%s), wanted %s\n", l->cl.cycles,
                sc_ctrl_state_name(d->state), sc_ctrl_fault_name(d->fault), sc_status_name(d->fault_status),
                sc_ctrl_state_name((unsigned)state));
        exit(1);
    }
}

/* one cycle, then: still CONTACT, every expected contact made, no fault */
static void cycle_in_contact(rec_loop *l)
{
    const sc_ctrl_diag *d;
    check(l, cl_cycle(&l->cl));
    d = sc_ctrl_diagnostics(&l->cl.ctrl);
    if (d->state != SC_CTRL_STATE_CONTACT || d->fault != 0u || d->model != l->cl.scene.expect_count) {
        fprintf(stderr, "record_loop: cycle %u: state %s fault %s model %u of %u\n", l->cl.cycles,
                sc_ctrl_state_name(d->state), sc_ctrl_fault_name(d->fault), (unsigned)d->model,
                l->cl.scene.expect_count);
        exit(1);
    }
}

static void put_name(char *dst, size_t cap, const char *src)
{
    if (strlen(src) >= cap) {
        die("name too long", src);
    }
    strcpy(dst, src);
}

int main(int argc, char **argv)
{
    const task_spec *t = NULL;
    rec_header h;
    uint32_t begin;
    unsigned i;
    FILE *f;
    if (argc != 3) {
        fprintf(stderr, "usage: record_loop one_point|two_point|three_point OUT.rec\n");
        return 2;
    }
    for (i = 0; i < sizeof specs / sizeof specs[0]; ++i) {
        if (strcmp(argv[1], specs[i].task) == 0) {
            t = &specs[i];
        }
    }
    if (t == NULL) {
        die("unknown task", argv[1]);
    }
    L.ev = calloc(MAX_EVENTS, sizeof *L.ev);
    if (L.ev == NULL) {
        die("out of memory", NULL);
    }
    if (cl_setup(&L.cl, t->scene, t->config) != SC_OK) {
        die(L.cl.error, NULL);
    }
    L.cl.hooks.rx = on_rx;
    L.cl.hooks.step = on_step;
    L.cl.hooks.out = on_out;
    L.cl.user = &L;
    for (i = 0; i < 20u; ++i) {
        check(&L, cl_cycle(&L.cl));
    }
    check(&L, cl_send_task_from_scene(&L.cl, t->force_n, t->tilt_rad));
    check(&L, cl_send_cmd(&L.cl, SC_TASK_COMMAND_ARM));
    run_until(&L, 1000u, SC_CTRL_STATE_ARMED);
    check(&L, cl_send_cmd(&L.cl, SC_TASK_COMMAND_START));
    run_until(&L, 8000u, SC_CTRL_STATE_CONTACT);
    for (i = 0; i < 2000u; ++i) {
        cycle_in_contact(&L);
    }
    if (t->motion_mask != 0u) {
        check(&L, cl_send_rates(&L.cl, t->motion_mask, t->motion));
    }
    for (i = 0; i < 300u; ++i) {
        cycle_in_contact(&L);
    }
    begin = L.n_ev;
    for (i = 0; i < WINDOW_STEPS; ++i) {
        cycle_in_contact(&L);
    }
    memset(&h, 0, sizeof h);
    put_name(h.magic, sizeof h.magic, REC_MAGIC);
    put_name(h.task, sizeof h.task, t->task);
    put_name(h.scene, sizeof h.scene, t->scene);
    put_name(h.config, sizeof h.config, t->config);
    h.n_events = L.n_ev;
    h.window_begin = begin;
    h.window_end = L.n_ev;
    h.window_steps = WINDOW_STEPS;
    h.expect_model = L.cl.scene.expect_count;
    h.sizeof_frame = (uint32_t)sizeof(sc_can_frame);
    memcpy(h.operator_key, L.cl.keys.operator_key, sizeof h.operator_key);
    memcpy(h.drive_key, L.cl.keys.drive_key, sizeof h.drive_key);
    h.ctrl_epoch = L.cl.keys.ctrl_epoch;
    f = fopen(argv[2], "wb");
    if (f == NULL || fwrite(&h, sizeof h, 1, f) != 1 || fwrite(L.ev, sizeof *L.ev, L.n_ev, f) != L.n_ev ||
        fclose(f) != 0) {
        die("cannot write", argv[2]);
    }
    printf("record_loop: %s: %u events, %u cycles, window of %u steps from event %u (scene %s, %s)\n", t->task,
           (unsigned)L.n_ev, L.cl.cycles, WINDOW_STEPS, (unsigned)begin, t->scene, t->config);
    cl_destroy(&L.cl);
    free(L.ev);
    return 0;
}
