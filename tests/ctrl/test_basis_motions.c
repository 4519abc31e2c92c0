/*
 * Every basis motion of the paper, physically (issue 13, item 7): in
 * closed loop with the simulator, each basis twist commanded alone (and
 * back) while the contacts are force-controlled, and the tool's realised
 * twist, from the simulated flange body's pose in consecutive steps,
 * expressed in the basis the core builds from the TRUE contacts (the
 * simulator's contact points and surface normals, not the controller's
 * tracked ones):
 * - one contact (the plane): the classic task frame's five directions,
 *   rotations about the contact frame's axes through the contact point and
 *   translations of the contact point along its x and y;
 * - two contacts (the V-groove): Roll, Pitch, Yaw, Slide (sc_two_point),
 *   and Slip (value 4 of the basis rates, in the basis with Slip in place
 *   of the column its coordinates weigh most);
 * - three contacts (the corner): Slide_ij, Slide_ik, Rot_i (sc_three_point).
 * Each motion starts from rest. The criteria: over each motion after its
 * first SKIP cycles (the acceleration limit's ramp), the mean of
 * the commanded coordinate within 5 % of the command; every other
 * coordinate at most 5 % of it, angular ones compared as the speed they
 * give at the metric's length L (rad/s x L against m/s); the twist's part
 * outside the true twist space at most 5 % too; every contact made in
 * every cycle (the state stays CONTACT); the true force RMS at most 5 % of
 * the set-point. SEAMCTL_FORCE_TABLE=1 prints one row per motion.
 * Then LOCAL specifications with two and three contacts against the same
 * truth, and over-specified and contradictory ones refused with their
 * named status.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "cl_test.h"
#include "seamctl/frame.h"
#include "seamctl/screw.h"
#include "seamctl/three_point.h"
#include "seamctl/two_point.h"

#define SETPOINT_N 5.0
#define SETTLE_CYCLES 400u
#define SKIP 250u
#define HOLD 300u
#define MEASURE 450u
#define TOL 0.05
#define MAX_COLS 5u

/* the true basis of the made contacts: n columns [w; v] (base frame, v of
 * the base origin), `angular[c]`: column c is a rotation (rad/s) */
typedef struct {
    unsigned n;
    double col[MAX_COLS][6];
    int angular[MAX_COLS];
} truth_basis;

/* one motion: value `rate` of column `col` (col 4 of two contacts: Slip) */
typedef struct {
    const char *label;
    unsigned col;
    double rate;
} basis_motion;

static sc_contact true_contact(const cl_loop *l, unsigned slot)
{
    const sim_vertex_truth *v = &sim_world_state(l->world)->vertex[l->scene.expect[slot].vertex];
    sc_contact c;
    unsigned a;
    for (a = 0; a < 3u; ++a) {
        c.point[a] = (sc_real)v->point[a];
        c.normal[a] = (sc_real)v->normal[a];
    }
    return c;
}

static void put_col(truth_basis *b, unsigned c, const sc_real t[6], int angular)
{
    unsigned r;
    for (r = 0; r < 6u; ++r) {
        b->col[c][r] = (double)t[r];
    }
    b->angular[c] = angular;
}

/* the model's basis from the simulator's contacts; with slip (two
 * contacts), Slip replaces column *slip_col, chosen by the first call
 * (*slip_col >= 4 on entry) as the column of its largest coordinate */
static void true_basis(cl_loop *l, int slip, truth_basis *b, unsigned *slip_col)
{
    const unsigned n = l->scene.expect_count;
    sc_contact c[3];
    unsigned k, a;
    memset(b, 0, sizeof *b);
    for (k = 0; k < n; ++k) {
        c[k] = true_contact(l, k);
    }
    if (n == 1u) {
        /* rotations about the contact frame's axes through the contact
         * point, translations of the contact point along its x and y */
        const sc_frame *fl = &sim_world_state(l->world)->flange;
        const sc_real hint[3] = {fl->rot[0][0], fl->rot[1][0], fl->rot[2][0]};
        sc_frame f;
        check(l, sc_contact_frame(&c[0], hint, &f));
        for (a = 0; a < 3u; ++a) {
            const sc_real u[3] = {f.rot[0][a], f.rot[1][a], f.rot[2][a]};
            sc_real t[6];
            sc_screw_line(f.origin, u, t);
            put_col(b, a, t, 1);
        }
        for (a = 0; a < 2u; ++a) {
            const sc_real t[6] = {0, 0, 0, f.rot[0][a], f.rot[1][a], f.rot[2][a]};
            put_col(b, 3u + a, t, 0);
        }
        b->n = 5u;
    } else if (n == 2u) {
        sc_two_point m;
        check(l, sc_two_point_compute(c, &m));
        for (k = 0; k < 4u; ++k) {
            put_col(b, k, m.twist.col[k], k != SC_SLIDE);
        }
        b->n = 4u;
        if (slip) {
            /* the first call picks the column (kept for the motion): the
             * largest coordinate as a speed at the metric's length */
            const double len = (double)l->params.metric_length_m;
            if (*slip_col >= 4u) {
                unsigned best = 0;
                for (k = 1; k < 4u; ++k) {
                    const double wk = fabs((double)m.slip_coords[k]) * (k != SC_SLIDE ? len : 1.0);
                    const double wb = fabs((double)m.slip_coords[best]) * (best != SC_SLIDE ? len : 1.0);
                    best = (wk > wb) ? k : best;
                }
                *slip_col = best;
            }
            put_col(b, *slip_col, m.slip, 1);
        }
    } else {
        sc_three_point m;
        check(l, sc_three_point_compute(c, 0u, &m));
        for (k = 0; k < 3u; ++k) {
            put_col(b, k, m.twist.col[k], k == SC_ROT_I);
        }
        b->n = 3u;
    }
}

/* the flange body's twist [w; v of the base origin] from its poses a step
 * apart (dt s) */
static void body_twist(const sc_frame *f0, const sc_frame *f1, double dt, double t[6])
{
    double d[3][3], mid[3];
    unsigned i, j, k;
    for (i = 0; i < 3u; ++i) {
        for (j = 0; j < 3u; ++j) {
            d[i][j] = 0.0; /* R1 R0^T */
            for (k = 0; k < 3u; ++k) {
                d[i][j] += (double)f1->rot[i][k] * (double)f0->rot[j][k];
            }
        }
    }
    t[0] = 0.5 * (d[2][1] - d[1][2]) / dt;
    t[1] = 0.5 * (d[0][2] - d[2][0]) / dt;
    t[2] = 0.5 * (d[1][0] - d[0][1]) / dt;
    for (i = 0; i < 3u; ++i) {
        mid[i] = 0.5 * ((double)f0->origin[i] + (double)f1->origin[i]);
    }
    for (i = 0; i < 3u; ++i) { /* v(origin) = v(mid) + w x (0 - mid) */
        const unsigned a = (i + 1u) % 3u, b = (i + 2u) % 3u;
        t[3u + i] = ((double)f1->origin[i] - (double)f0->origin[i]) / dt - (t[a] * mid[b] - t[b] * mid[a]);
    }
}

/* the metric's weights about point p, length len: a twist's [len w; v(p)] */
static void metric_coords(const double t[6], const double p[3], double len, double out[6])
{
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        const unsigned a = (i + 1u) % 3u, b = (i + 2u) % 3u;
        out[i] = len * t[i];
        out[3u + i] = t[3u + i] + (t[a] * p[b] - t[b] * p[a]);
    }
}

/* least squares coordinates x of t in b (metric about p, length len) and
 * the residual (metric coordinates) in e; normal equations, Gaussian elimination with
 * partial pivoting (n <= 5, a well-conditioned basis) */
static void coordinates(const truth_basis *b, const double t[6], const double p[3], double len, double x[MAX_COLS],
                        double e[6])
{
    double a[MAX_COLS][MAX_COLS + 1u], mc[MAX_COLS][6], mt[6];
    unsigned i, j, r;
    metric_coords(t, p, len, mt);
    for (i = 0; i < b->n; ++i) {
        metric_coords(b->col[i], p, len, mc[i]);
    }
    for (i = 0; i < b->n; ++i) {
        for (j = 0; j < b->n; ++j) {
            a[i][j] = 0.0;
            for (r = 0; r < 6u; ++r) {
                a[i][j] += mc[i][r] * mc[j][r];
            }
        }
        a[i][b->n] = 0.0;
        for (r = 0; r < 6u; ++r) {
            a[i][b->n] += mc[i][r] * mt[r];
        }
    }
    for (i = 0; i < b->n; ++i) {
        unsigned piv = i;
        for (j = i + 1u; j < b->n; ++j) {
            piv = (fabs(a[j][i]) > fabs(a[piv][i])) ? j : piv;
        }
        for (r = 0; r <= b->n; ++r) {
            const double tmp = a[i][r];
            a[i][r] = a[piv][r];
            a[piv][r] = tmp;
        }
        for (j = i + 1u; j < b->n; ++j) {
            const double f = a[j][i] / a[i][i];
            for (r = i; r <= b->n; ++r) {
                a[j][r] -= f * a[i][r];
            }
        }
    }
    for (i = b->n; i-- > 0u;) {
        double s = a[i][b->n];
        for (j = i + 1u; j < b->n; ++j) {
            s -= a[i][j] * x[j];
        }
        x[i] = s / a[i][i];
    }
    for (r = 0; r < 6u; ++r) {
        e[r] = mt[r];
        for (i = 0; i < b->n; ++i) {
            e[r] -= mc[i][r] * x[i];
        }
    }
}

/* the true task frame of `slot` as the controller builds it from its
 * contacts (docs/controller.md 4.2): two contacts, the seam's parallel
 * frames; otherwise the contact frame with the flange's x as the hint */
static void true_task_frame(cl_loop *l, unsigned slot, sc_frame *f)
{
    sc_contact c[3];
    unsigned k;
    for (k = 0; k < l->scene.expect_count; ++k) {
        c[k] = true_contact(l, k);
    }
    if (l->scene.expect_count == 2u) {
        sc_two_point m;
        check(l, sc_two_point_compute(c, &m));
        *f = slot == 0u ? m.seam.frame1 : m.seam.frame2;
    } else {
        const sc_frame *fl = &sim_world_state(l->world)->flange;
        const sc_real hint[3] = {fl->rot[0][0], fl->rot[1][0], fl->rot[2][0]};
        check(l, sc_contact_frame(&c[slot], hint, f));
    }
}

/* the twist t (base frame, v of the base origin) as the local set-point
 * components [wx wy wz vx vy vz] of slot's true task frame: the angular
 * velocity and the velocity of the frame's origin, along its axes */
static void local_components(cl_loop *l, unsigned slot, const double t[6], double out[6])
{
    sc_frame f;
    double vo[3];
    unsigned a, r;
    true_task_frame(l, slot, &f);
    for (r = 0; r < 3u; ++r) { /* v(o) = v(0) + w x o */
        const unsigned i = (r + 1u) % 3u, j = (r + 2u) % 3u;
        vo[r] = t[3u + r] + (t[i] * (double)f.origin[j] - t[j] * (double)f.origin[i]);
    }
    for (a = 0; a < 3u; ++a) {
        out[a] = 0.0;
        out[3u + a] = 0.0;
        for (r = 0; r < 3u; ++r) {
            out[a] += (double)f.rot[r][a] * t[r];
            out[3u + a] += (double)f.rot[r][a] * vo[r];
        }
    }
}

/* the scene engaged at SETPOINT_N per contact and settled */
static void engage(const char *scene, const char *config)
{
    engage_scene(scene, config, NULL, SETPOINT_N, SETTLE_CYCLES);
}

/* the realised motion of SKIP + MEASURE cycles under the present
 * TASK_MOTION: mean coordinates in the true basis (of Slip in slip_col
 * with `slip`), the metric norm of the mean residual (m/s: the mean motion
 * out of the true twist space, a steady drift into or off the surfaces;
 * the force loop's own corrections along the normals average out) and the
 * worst force RMS of any slot */
typedef struct {
    double x[MAX_COLS];
    int angular[MAX_COLS];
    unsigned n, slip_col;
    double residual, force_rms;
    double local[6]; /* mean [w; v] in the true task frame of measure()'s slot, v of its origin */
} realised;

static realised measure(int slip, int local_slot)
{
    const double len = (double)L.params.metric_length_m;
    const unsigned n_slots = L.scene.expect_count;
    double sq[3] = {0.0, 0.0, 0.0}, e_sum[6] = {0, 0, 0, 0, 0, 0};
    realised r;
    unsigned i, k, cnt = 0;
    memset(&r, 0, sizeof r);
    r.slip_col = 4u;
    for (i = 0; i < SKIP + MEASURE; ++i) {
        const sim_state *ws = sim_world_state(L.world);
        const sc_frame f0 = ws->flange;
        const double t0 = ws->time_s;
        check(&L, cl_cycle(&L));
        expect_state(&L, SC_CTRL_STATE_CONTACT);
        if (i >= SKIP) {
            truth_basis b;
            double t[6], x[MAX_COLS], p[3], e[6];
            ws = sim_world_state(L.world);
            body_twist(&f0, &ws->flange, ws->time_s - t0, t);
            true_basis(&L, slip, &b, &r.slip_col);
            for (k = 0; k < 3u; ++k) {
                p[k] = (double)ws->tcp.origin[k];
            }
            coordinates(&b, t, p, len, x, e);
            for (k = 0; k < 6u; ++k) {
                e_sum[k] += e[k];
            }
            for (k = 0; k < b.n; ++k) {
                r.x[k] += x[k];
                r.angular[k] = b.angular[k];
            }
            r.n = b.n;
            if (local_slot >= 0) {
                double lc[6];
                local_components(&L, (unsigned)local_slot, t, lc);
                for (k = 0; k < 6u; ++k) {
                    r.local[k] += lc[k];
                }
            }
            for (k = 0; k < n_slots; ++k) {
                const double ef = true_force_of(&L, k) - SETPOINT_N;
                sq[k] += ef * ef;
            }
            ++cnt;
        }
    }
    for (k = 0; k < r.n; ++k) {
        r.x[k] /= (double)cnt;
    }
    for (k = 0; k < 6u; ++k) {
        r.local[k] /= (double)cnt;
        r.residual += (e_sum[k] / (double)cnt) * (e_sum[k] / (double)cnt);
    }
    r.residual = sqrt(r.residual);
    for (k = 0; k < n_slots; ++k) {
        r.force_rms = fmax(r.force_rms, sqrt(sq[k] / (double)cnt) / SETPOINT_N);
    }
    return r;
}

/* the name of column k of the true basis of n contacts (with Slip in
 * column slip_col < 4 of two) */
static const char *col_name(unsigned n, unsigned k, unsigned slip_col)
{
    static const char *const one[] = {"wx", "wy", "wz", "vx", "vy"};
    static const char *const two[] = {"Roll", "Pitch", "Yaw", "Slide"};
    static const char *const three[] = {"Slide_ij", "Slide_ik", "Rot_i"};
    if (n == 2u) {
        return k == slip_col ? "Slip" : two[k];
    }
    return n == 1u ? one[k] : three[k];
}

/* the criteria of the file's comment for coordinate `want` commanded at
 * `rate` */
static void expect_alone(const char *label, const realised *r, unsigned want, double rate)
{
    const double len = (double)L.params.metric_length_m;
    const double speed = fabs(rate) * (r->angular[want] ? len : 1.0);
    double other = 0.0;
    unsigned k, worst = want;
    for (k = 0; k < r->n; ++k) {
        const double share = fabs(r->x[k]) * (r->angular[k] ? len : 1.0) / speed;
        if (k != want && share > other) {
            other = share;
            worst = k;
        }
    }
    if (table_on()) {
        printf("| %s | %s | %+.4f | %+.4f | %.1f %% | %.1f %% (%s) | %.1f %% | %.1f %% |\n", L.scene.name, label,
               rate, r->x[want], 100.0 * fabs(r->x[want] - rate) / fabs(rate), 100.0 * other,
               col_name(L.scene.expect_count, worst, r->slip_col),
               100.0 * r->residual / speed, 100.0 * r->force_rms);
    }
    if (fabs(r->x[want] - rate) > TOL * fabs(rate) || other > TOL || r->residual > TOL * speed ||
        r->force_rms > TOL) {
        fail_msg("%s %s: coordinate %.5f for %.5f, others up to %.1f %%, residual %.1f %%, force RMS %.1f %%",
                 L.scene.name, label, r->x[want], rate, 100.0 * other, 100.0 * r->residual / speed,
                 100.0 * r->force_rms);
    }
}

/* each motion alone and back, from the engaged scene, from rest: HOLD
 * cycles at zero rates before each (a reversal takes the joints' largest
 * rate change through their acceleration limit: 0.6 rad/s of the wrist on
 * the corner's slides is 0.3 s at 2 rad/s^2) */
static void run_alone(const basis_motion *m, unsigned n)
{
    static const double zero[6] = {0, 0, 0, 0, 0, 0};
    unsigned j, dir;
    sc_status st;
    for (j = 0; j < n; ++j) {
        for (dir = 0; dir < 2u; ++dir) {
            double v[6] = {0, 0, 0, 0, 0, 0};
            const double rate = dir == 0u ? m[j].rate : -m[j].rate;
            const int slip = (L.scene.expect_count == 2u && m[j].col == 4u);
            realised r;
            check(&L, cl_send_rates(&L, 0x3fu, zero));
            (void)cl_run(&L, HOLD, -1, &st);
            check(&L, st);
            expect_state(&L, SC_CTRL_STATE_CONTACT);
            v[m[j].col] = rate;
            check(&L, cl_send_rates(&L, 0x3fu, v));
            r = measure(slip, -1);
            expect_alone(m[j].label, &r, slip ? r.slip_col : m[j].col, rate);
        }
    }
    check(&L, cl_send_rates(&L, 0x3fu, zero));
}

/* a TASK_MOTION refused: a COMMAND fault with the named status, the arm
 * stopped (the controller leaves CONTACT) */
static void expect_refused_mode(uint8_t mode, unsigned slot, unsigned mask, const double v[6], sc_status why)
{
    sc_proto_msg m;
    sc_status st;
    const sc_ctrl_diag *d;
    task_msg_motion(&m, mode, (uint8_t)slot, (uint8_t)mask, v);
    check(&L, cl_task(&L, &m));
    (void)cl_run(&L, 5u, -1, &st);
    check(&L, st);
    d = diag(&L);
    if (d->fault != SC_CTRL_FAULT_COMMAND || d->fault_status != why) {
        fail_msg("%s: fault %s (%s), expected COMMAND (%s)", L.scene.name, sc_ctrl_fault_name(d->fault),
                 sc_status_name(d->fault_status), sc_status_name(why));
    }
    assert_int_not_equal(d->state, SC_CTRL_STATE_CONTACT);
}

static void expect_refused(unsigned slot, unsigned mask, const double v[6], sc_status why)
{
    expect_refused_mode(SC_MOTION_MODE_LOCAL, slot, mask, v, why);
}

static void test_one_point_task_frame(void **state)
{
    static const basis_motion M[] = {
        {"wx", 0, 0.1}, {"wy", 1, 0.1}, {"wz", 2, 0.2}, {"vx", 3, 0.01}, {"vy", 4, 0.01},
    };
    (void)state;
    engage("sim/scenes/plane.scene", "config/plane.conf");
    run_alone(M, 5u);
}

static void test_two_point_basis(void **state)
{
    static const basis_motion M[] = {
        {"roll", SC_ROLL, 0.1}, {"pitch", SC_PITCH, 0.1}, {"yaw", SC_YAW, 0.1},
        {"slide", SC_SLIDE, 0.01}, {"slip", 4u, 0.1},
    };
    (void)state;
    engage("sim/scenes/vgroove.scene", "config/vgroove.conf");
    run_alone(M, 5u);
}

static void test_three_point_basis(void **state)
{
    static const basis_motion M[] = {
        {"slide_ij", SC_SLIDE_IJ, 0.005}, {"slide_ik", SC_SLIDE_IK, 0.005}, {"rot_i", SC_ROT_I, 0.1},
    };
    (void)state;
    engage("sim/scenes/corner.scene", "config/corner.conf");
    run_alone(M, 3u);
    {
        /* a rate for a column the model does not have (the three-point
         * basis has three; zeros beyond are accepted above) */
        const double v[6] = {0, 0, 0, 0.01, 0, 0};
        expect_refused_mode(SC_MOTION_MODE_BASIS_RATES, 0u, 0x3fu, v, SC_ERR_BAD_COUNT);
    }
}

static const char *const COMPONENT[6] = {"wx", "wy", "wz", "vx", "vy", "vz"};

/* LOCAL set-points of `slot` (mask, values) that fix the twist (as many
 * independent ones as the model has degrees of freedom, so no don't-care
 * is filled): the realised twist meets each within TOL of the largest
 * (angular ones as speeds at L), stays in the true twist space, and
 * holds the forces */
static void expect_local(unsigned slot, unsigned mask, const double v[6])
{
    const double len = (double)L.params.metric_length_m;
    double scale = 0.0, worst = 0.0;
    realised r;
    unsigned k;
    sc_proto_msg m;
    sc_status st;
    for (k = 0; k < 6u; ++k) {
        if ((mask >> k) & 1u) {
            scale = fmax(scale, fabs(v[k]) * (k < 3u ? len : 1.0));
        }
    }
    task_msg_motion(&m, SC_MOTION_MODE_LOCAL, (uint8_t)slot, (uint8_t)mask, v);
    check(&L, cl_task(&L, &m));
    r = measure(0, (int)slot);
    for (k = 0; k < 6u; ++k) {
        if ((mask >> k) & 1u) {
            const double e = fabs(r.local[k] - v[k]) * (k < 3u ? len : 1.0) / scale;
            worst = fmax(worst, e);
            if (table_on()) {
                printf("| %s | local slot %u %s | %+.4f | %+.4f | %.1f %% |\n", L.scene.name, slot, COMPONENT[k], v[k],
                       r.local[k], 100.0 * e);
            }
        }
    }
    if (worst > TOL || r.residual > TOL * scale || r.force_rms > TOL) {
        fail_msg("%s local slot %u: a set-point missed by %.1f %%, residual %.1f %%, force RMS %.1f %%", L.scene.name,
                 slot, 100.0 * worst, 100.0 * r.residual / scale, 100.0 * r.force_rms);
    }
    {
        static const double zero[6] = {0, 0, 0, 0, 0, 0};
        task_msg_motion(&m, SC_MOTION_MODE_LOCAL, (uint8_t)slot, 0u, zero);
        check(&L, cl_task(&L, &m));
        (void)cl_run(&L, HOLD, -1, &st);
        check(&L, st);
        expect_state(&L, SC_CTRL_STATE_CONTACT);
    }
}

/* two contacts: the angular velocity and contact 1's speed along the seam
 * (4 = the model's degrees of freedom), at either slot's frame; then five
 * set-points (over-specified) and a velocity along contact 2's normal
 * (contradictory) */
static void test_two_point_local(void **state)
{
    const double a[6] = {0.05, 0.03, -0.05, 0.01, 0, 0}, b[6] = {-0.04, 0.05, 0.03, -0.008, 0, 0};
    const double over[6] = {0.05, 0.0, 0.0, 0.01, 0.002, 0}, contra[6] = {0, 0, 0, 0, 0, 0.01};
    const unsigned w_vx = SC_SP_WX | SC_SP_WY | SC_SP_WZ | SC_SP_VX;
    (void)state;
    engage("sim/scenes/vgroove.scene", "config/vgroove.conf");
    expect_local(0u, w_vx, a);
    expect_local(1u, w_vx, b);
    expect_refused(0u, w_vx | SC_SP_VY, over, SC_ERR_OVERSPECIFIED);
    cl_destroy(&L);
    engage("sim/scenes/vgroove.scene", "config/vgroove.conf");
    expect_refused(1u, SC_SP_VZ, contra, SC_ERR_CONTRADICTORY);
}

/* three contacts: base contact i's velocity in its tangent plane and the
 * rotation about its normal (3 = the degrees of freedom); then four
 * set-points and a velocity along a normal */
static void test_three_point_local(void **state)
{
    const double a[6] = {0, 0, 0.1, 0.004, -0.003, 0}, over[6] = {0.01, 0, 0.1, 0.004, -0.003, 0};
    const double contra[6] = {0, 0, 0, 0, 0, -0.005};
    const unsigned wz_v = SC_SP_WZ | SC_SP_VX | SC_SP_VY;
    (void)state;
    engage("sim/scenes/corner.scene", "config/corner.conf");
    expect_local(0u, wz_v, a);
    expect_refused(0u, wz_v | SC_SP_WX, over, SC_ERR_OVERSPECIFIED);
    cl_destroy(&L);
    engage("sim/scenes/corner.scene", "config/corner.conf");
    expect_refused(2u, SC_SP_VZ, contra, SC_ERR_CONTRADICTORY);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(test_one_point_task_frame, teardown),
        cmocka_unit_test_teardown(test_two_point_basis, teardown),
        cmocka_unit_test_teardown(test_three_point_basis, teardown),
        cmocka_unit_test_teardown(test_two_point_local, teardown),
        cmocka_unit_test_teardown(test_three_point_local, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
