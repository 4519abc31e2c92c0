/*
 * seamctl benchmark harness (a measurement, never a test).
 *
 *   bench_core time  [--rounds R] [--batches B] [--out FILE]
 *   bench_core count [--inputs N]           (run under valgrind --tool=callgrind)
 *   bench_core list
 *
 * Inputs: N_INPUTS distinct, non-degenerate contact situations per model
 * (two-point V-groove seams, three-point corners, 1..5 random contacts),
 * drawn once from a fixed-seed splitmix64 generator and kept only if every
 * routine that uses them succeeds with a margin (see the make_* functions).
 *
 * `time` calls each routine in batches of back-to-back calls on consecutive
 * inputs (a different start for every batch), times each batch with
 * clock_gettime(CLOCK_MONOTONIC) and writes one line per batch: routine,
 * round, calls, nanoseconds per call. A batch has as many calls as take about
 * BATCH_TARGET_NS (measured once per routine, clamped to BATCH_MIN_CALLS ..
 * BATCH_MAX_CALLS), so the clock's own cost is small and a batch is short
 * enough that few batches are hit by a preemption. Nothing is pinned.
 * bench/summarize.py takes medians and 99th percentiles over the batches.
 *
 * `count` calls each routine once per counted input between
 * CALLGRIND_ZERO_STATS and CALLGRIND_DUMP_STATS_AT("SCB <routine> <input>"),
 * so every callgrind dump holds exactly one call; summarize.py takes the
 * dump's total less the cost of this harness's own functions (names starting
 * with "bench_", and main), i.e. the instructions executed from the routine's
 * entry to its return, callees (libm, memset) included. Every routine is
 * first run on every counted input (binding the PLT), and the first dump of
 * each routine is a warm-up call that is not used.
 *
 * Every output is consumed (summed into a volatile sink) and every status is
 * checked, so the compiler cannot drop a call. The harness is built with the
 * library's own flags (bench/run.sh reads them from the Makefile).
 *
 * -DBENCH_PAD=N appends N bytes of padding to this file's code, which moves
 * the library's code (linked after it) by N bytes. bench/run.sh times several
 * such layouts because the core's speed depends measurably on where its code
 * lands (see docs/performance.md).
 * docs/performance.md describes the method and the results.
 */
#define _POSIX_C_SOURCE 199309L

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_util.h"

#include "seamctl/seamctl.h"

/* ---- configuration ------------------------------------------------------- */


/** Distinct contact situations per model (a power of two). */
#define N_INPUTS 512u
#define INPUT_MASK (N_INPUTS - 1u)
/** Wanted duration of one timed batch (ns) and the limits on its calls. */
#define BATCH_TARGET_NS 10000.0
#define BATCH_MIN_CALLS 16u
#define BATCH_MAX_CALLS 1024u
/** Default rounds (every routine once per round) and batches per round and
 *  routine; bench/run.sh runs one round per process and code layout. */
#define DEFAULT_ROUNDS 1u
#define DEFAULT_BATCHES 1000u
/** Default number of inputs counted under callgrind, and how many of them
 *  are counted a second time to show the count is repeatable. */
#define DEFAULT_COUNT_INPUTS 64u
#define REPEAT_INPUTS 4u
/** Seed of the input generator. */
#define SEED UINT64_C(0x5EA3C7100B3EC4A1)

#define PI_D 3.14159265358979323846

/** Relative agreement of the local specification's twist with J qdot that
 *  shows the four set-points are independent. */
#if SC_REAL_IS_FLOAT
#define LOCAL_SPEC_TOL 1e-3
#else
#define LOCAL_SPEC_TOL 1e-6
#endif

/* ---- fixed-seed random numbers (splitmix64) ---------------------------- */

typedef struct {
    uint64_t state;
} bench_rng;

static uint64_t rng_next(bench_rng *r)
{
    uint64_t z = (r->state += UINT64_C(0x9E3779B97F4A7C15));
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return z ^ (z >> 31);
}

/* Uniform in [lo, hi). */
static double rng_uniform(bench_rng *r, double lo, double hi)
{
    const double u = (double)(rng_next(r) >> 11) * 0x1.0p-53;
    return lo + (hi - lo) * u;
}

static sc_real rng_real(bench_rng *r, double lo, double hi)
{
    return (sc_real)rng_uniform(r, lo, hi);
}

/* ---- small vector helpers (harness only) ------------------------------- */

static void v_set(sc_real out[3], double x, double y, double z)
{
    out[0] = (sc_real)x;
    out[1] = (sc_real)y;
    out[2] = (sc_real)z;
}

static double v_dot(const sc_real a[3], const sc_real b[3])
{
    return (double)a[0] * (double)b[0] + (double)a[1] * (double)b[1] + (double)a[2] * (double)b[2];
}

static double v_norm(const sc_real a[3])
{
    return sqrt(v_dot(a, a));
}

static void v_cross(const sc_real a[3], const sc_real b[3], sc_real out[3])
{
    const sc_real x = a[1] * b[2] - a[2] * b[1];
    const sc_real y = a[2] * b[0] - a[0] * b[2];
    const sc_real z = a[0] * b[1] - a[1] * b[0];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

/* out = a + s b */
static void v_axpy(const sc_real a[3], double s, const sc_real b[3], sc_real out[3])
{
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        out[i] = (sc_real)((double)a[i] + s * (double)b[i]);
    }
}

static void v_normalize(sc_real a[3])
{
    const double n = v_norm(a);
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        a[i] = (sc_real)((double)a[i] / n);
    }
}

/* A rigid placement: out = R a (+ t when `point`). */
typedef struct {
    sc_real rot[3][3];
    sc_real t[3];
} bench_pose;

static void pose_random(bench_rng *r, bench_pose *p, double reach_m)
{
    /* uniform random rotation from a unit quaternion (Shoemake) */
    const double u1 = rng_uniform(r, 0.0, 1.0);
    const double u2 = rng_uniform(r, 0.0, 2.0 * PI_D);
    const double u3 = rng_uniform(r, 0.0, 2.0 * PI_D);
    const double a = sqrt(1.0 - u1), b = sqrt(u1);
    const double x = a * sin(u2), y = a * cos(u2), z = b * sin(u3), w = b * cos(u3);
    p->rot[0][0] = (sc_real)(1.0 - 2.0 * (y * y + z * z));
    p->rot[0][1] = (sc_real)(2.0 * (x * y - z * w));
    p->rot[0][2] = (sc_real)(2.0 * (x * z + y * w));
    p->rot[1][0] = (sc_real)(2.0 * (x * y + z * w));
    p->rot[1][1] = (sc_real)(1.0 - 2.0 * (x * x + z * z));
    p->rot[1][2] = (sc_real)(2.0 * (y * z - x * w));
    p->rot[2][0] = (sc_real)(2.0 * (x * z - y * w));
    p->rot[2][1] = (sc_real)(2.0 * (y * z + x * w));
    p->rot[2][2] = (sc_real)(1.0 - 2.0 * (x * x + y * y));
    v_set(p->t, rng_uniform(r, -reach_m, reach_m), rng_uniform(r, -reach_m, reach_m),
          rng_uniform(r, -reach_m, reach_m));
}

static void pose_apply(const bench_pose *p, const sc_real a[3], int point, sc_real out[3])
{
    sc_real o[3];
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        o[i] = p->rot[i][0] * a[0] + p->rot[i][1] * a[1] + p->rot[i][2] * a[2];
        if (point) {
            o[i] += p->t[i];
        }
    }
    out[0] = o[0];
    out[1] = o[1];
    out[2] = o[2];
}

static void pose_contact(const bench_pose *p, const sc_real point[3], const sc_real normal[3], sc_contact *c)
{
    pose_apply(p, point, 1, c->point);
    pose_apply(p, normal, 0, c->normal);
    v_normalize(c->normal);
}

static void random_twist(bench_rng *r, double w_max, double v_max, sc_real t[6])
{
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        t[i] = rng_real(r, -w_max, w_max);
        t[i + 3u] = rng_real(r, -v_max, v_max);
    }
}

/* Set-point value of component `bit` of twist t in task frame f. */
static sc_real setpoint_value(const sc_frame *f, const sc_real t[6], unsigned bit)
{
    sc_real axis[3], vo[3];
    const unsigned a = bit % 3u;
    axis[0] = f->rot[0][a];
    axis[1] = f->rot[1][a];
    axis[2] = f->rot[2][a];
    if (bit < 3u) {
        return (sc_real)v_dot(axis, t);
    }
    v_cross(t, f->origin, vo); /* w x o */
    vo[0] += t[3];
    vo[1] += t[4];
    vo[2] += t[5];
    return (sc_real)v_dot(axis, vo);
}

/* ---- the inputs -------------------------------------------------------- */

/* two-point situations and everything derived from them */
static sc_contact g_c2[N_INPUTS][2];
static sc_real g_tool[N_INPUTS][3];
static sc_real g_seam_ref[N_INPUTS][3];
static sc_two_point g_tp[N_INPUTS];
static sc_distances g_dist[N_INPUTS];
static sc_metric g_metric[N_INPUTS];
static sc_real g_qdot[N_INPUTS][4];
static sc_real g_ddot[N_INPUTS][4];
static sc_real g_desired[N_INPUTS][6];
static sc_real g_wrench[N_INPUTS][6];
static sc_real g_twist6[N_INPUTS][6];
static sc_local_spec g_spec[N_INPUTS];
static sc_basis g_gen2_twist[N_INPUTS];
static sc_real g_qr_a[N_INPUTS][4][6];
/* three-point situations */
static sc_contact g_c3[N_INPUTS][3];
static unsigned g_base[N_INPUTS];
static sc_three_point g_thp[N_INPUTS];
/* general model, k = 1..5 contacts */
static sc_contact g_cg[SC_MAX_CONTACTS][N_INPUTS][SC_MAX_CONTACTS];

/* Rejected candidates per generator (reported, for the record). */
static unsigned g_rejected_two, g_rejected_three, g_rejected_general[SC_MAX_CONTACTS];

/*
 * A two-point situation: a V-groove whose walls meet at the seam with an
 * opening (seam) angle sigma in [0.6, 2.6] rad, the two contacts on the walls
 * 5..60 mm from the seam and up to 30 mm apart along it, a tool point 20..150
 * mm above the groove, all placed with a random rotation and an offset of up
 * to 0.5 m. Returns 1 if every routine that uses it succeeds (and the local
 * specification's four set-points are independent), 0 to reject it.
 */
static int make_two(bench_rng *r, unsigned i)
{
    bench_pose pose;
    sc_real w1[3], w2[3], e1[3], e2[3], p1[3], p2[3], bis[3], tool[3], ref[3];
    sc_real tstar[6], tw[6], q[4];
    const double sigma = rng_uniform(r, 0.6, 2.6);
    const double phi1 = rng_uniform(r, 0.0, 2.0 * PI_D);
    const double phi2 = phi1 + sigma;
    const double d1 = rng_uniform(r, 0.005, 0.06), d2 = rng_uniform(r, 0.005, 0.06);
    const double x1 = rng_uniform(r, -0.05, 0.05), x2 = x1 + rng_uniform(r, -0.03, 0.03);
    const double h = rng_uniform(r, 0.02, 0.15);
    sc_tool_plane tp;
    sc_general gen;
    sc_two_point *m = &g_tp[i];
    unsigned c, b;
    int same = 0;
    double err = 0.0, scale = 0.0;

    v_set(w1, 0.0, cos(phi1), sin(phi1));
    v_set(w2, 0.0, cos(phi2), sin(phi2));
    v_set(e1, 0.0, -sin(phi1), cos(phi1)); /* into the groove, towards wall 2 */
    v_set(e2, 0.0, sin(phi2), -cos(phi2)); /* into the groove, towards wall 1 */
    v_set(p1, x1, d1 * cos(phi1), d1 * sin(phi1));
    v_set(p2, x2, d2 * cos(phi2), d2 * sin(phi2));
    v_axpy(w1, 1.0, w2, bis);
    v_normalize(bis);
    v_axpy(p1, 1.0, p2, tool);
    v_set(tool, 0.5 * (double)tool[0] + rng_uniform(r, -0.005, 0.005),
          0.5 * (double)tool[1] + h * (double)bis[1] + rng_uniform(r, -0.005, 0.005),
          0.5 * (double)tool[2] + h * (double)bis[2] + rng_uniform(r, -0.005, 0.005));
    v_set(ref, rng_uniform(r, -0.1, 0.1), 0.0, 0.0);
    pose_random(r, &pose, 0.5);
    pose_contact(&pose, p1, e1, &g_c2[i][0]);
    pose_contact(&pose, p2, e2, &g_c2[i][1]);
    pose_apply(&pose, tool, 1, g_tool[i]);
    pose_apply(&pose, ref, 1, g_seam_ref[i]);

    if (sc_two_point_compute(g_c2[i], m) != SC_OK ||
        sc_tool_plane_compute(&g_c2[i][0], &g_c2[i][1], &m->seam, g_tool[i], &tp) != SC_OK ||
        sc_two_point_distances(m, g_tool[i], g_seam_ref[i], &g_dist[i]) != SC_OK ||
        sc_metric_default(g_c2[i], 2u, &g_metric[i]) != SC_OK ||
        sc_general_compute(g_c2[i], 2u, &g_metric[i], &gen) != SC_OK) {
        return 0;
    }
    g_gen2_twist[i] = gen.twist;
    if (sc_basis_same_span(&m->twist, &gen.twist, &g_metric[i], (sc_real)0, &same) != SC_OK) {
        return 0;
    }
    /* same == 0 would be a core finding; it is counted in main(), not rejected */

    g_qdot[i][SC_ROLL] = rng_real(r, -0.2, 0.2);
    g_qdot[i][SC_PITCH] = rng_real(r, -0.2, 0.2);
    g_qdot[i][SC_YAW] = rng_real(r, -0.2, 0.2);
    g_qdot[i][SC_SLIDE] = rng_real(r, -0.05, 0.05);
    for (b = 0; b < 4u; ++b) {
        g_ddot[i][b] = rng_real(r, -0.01, 0.01);
    }
    random_twist(r, 0.2, 0.05, g_desired[i]);
    random_twist(r, 0.2, 0.05, g_twist6[i]);
    for (c = 0; c < 4u; ++c) {
        memcpy(g_qr_a[i][c], m->twist.col[c], sizeof g_qr_a[i][c]);
    }
    /* measured wrench: 5..50 N on each contact plus sensor noise */
    {
        const double l1 = rng_uniform(r, 5.0, 50.0), l2 = rng_uniform(r, 5.0, 50.0);
        for (b = 0; b < 6u; ++b) {
            const double noise = (b < 3u) ? rng_uniform(r, -1.0, 1.0) : rng_uniform(r, -0.05, 0.05);
            g_wrench[i][b] = (sc_real)(l1 * (double)m->wrench.col[0][b] + l2 * (double)m->wrench.col[1][b] + noise);
        }
    }
    /* local spec of seam following: feed along the seam (VX), the two
     * contacts' in-plane speeds across the seam (VY at both) and the yaw
     * rate about normal 1 (WZ), taken from the compatible twist J qdot */
    if (sc_motion_global(&m->twist, g_qdot[i], tstar) != SC_OK) {
        return 0;
    }
    {
        sc_local_spec *s = &g_spec[i];
        memset(s, 0, sizeof *s);
        s->n_contacts = 2u;
        s->task_frame[0] = m->seam.frame1;
        s->task_frame[1] = m->seam.frame2;
        s->mask[0] = SC_SP_VX | SC_SP_VY | SC_SP_WZ;
        s->mask[1] = SC_SP_VY;
        for (c = 0; c < 2u; ++c) {
            for (b = 0; b < 6u; ++b) {
                if ((s->mask[c] & (1u << b)) != 0u) {
                    s->value[c][b] = setpoint_value(&s->task_frame[c], tstar, b);
                }
            }
        }
    }
    if (sc_motion_local(&m->twist, &g_spec[i], &g_metric[i], tw, q) != SC_OK) {
        return 0;
    }
    /* the four set-points must pin the twist down: the result is J qdot */
    for (b = 0; b < 6u; ++b) {
        err += fabs((double)tw[b] - (double)tstar[b]);
        scale += fabs((double)tstar[b]);
    }
    if (!(err <= LOCAL_SPEC_TOL * scale) || sc_motion_project(&m->twist, &g_metric[i], g_desired[i], tw, q) != SC_OK ||
        sc_motion_from_distance_rates(&g_dist[i], g_ddot[i], q) != SC_OK) {
        return 0;
    }
    {
        sc_real f[2], res;
        if (sc_force_identify(&m->wrench, &g_metric[i], g_wrench[i], f, &res) != SC_OK) {
            return 0;
        }
    }
    return 1;
}

/*
 * A three-point situation: a tool in a corner of three walls whose normals
 * are the coordinate axes tilted by up to ~0.35 rad each (pairwise
 * |e_i x e_j| >= 0.3 and |det(e1, e2, e3)| >= 0.3, so every seam axis is well
 * out of the third plane), a contact on each wall 5..60 mm from the corner
 * lines, a non-collinear contact triangle, base contact i = input index mod 3,
 * random rotation and offset as above.
 */
static int make_three(bench_rng *r, unsigned i)
{
    bench_pose pose;
    sc_real e[3][3], p[3][3], cr[3], pij[3], pik[3];
    unsigned k, a;
    for (k = 0; k < 3u; ++k) {
        v_set(e[k], rng_uniform(r, -0.35, 0.35), rng_uniform(r, -0.35, 0.35), rng_uniform(r, -0.35, 0.35));
        e[k][k] += (sc_real)1;
        v_normalize(e[k]);
    }
    for (k = 0; k < 3u; ++k) {
        v_cross(e[k], e[(k + 1u) % 3u], cr);
        if (v_norm(cr) < 0.3) {
            return 0;
        }
    }
    v_cross(e[0], e[1], cr);
    if (fabs(v_dot(cr, e[2])) < 0.3) {
        return 0;
    }
    /* contact k on plane k through the corner (the origin): the other two
     * axes projected on the plane, with positive coordinates */
    for (k = 0; k < 3u; ++k) {
        sc_real pt[3] = {(sc_real)0, (sc_real)0, (sc_real)0};
        for (a = 0; a < 3u; ++a) {
            sc_real ax[3] = {(sc_real)0, (sc_real)0, (sc_real)0};
            if (a == k) {
                continue;
            }
            ax[a] = (sc_real)1;
            v_axpy(ax, -v_dot(ax, e[k]), e[k], ax);
            v_normalize(ax);
            v_axpy(pt, rng_uniform(r, 0.005, 0.06), ax, pt);
        }
        memcpy(p[k], pt, sizeof pt);
    }
    v_axpy(p[1], -1.0, p[0], pij);
    v_axpy(p[2], -1.0, p[0], pik);
    v_cross(pij, pik, cr);
    if (v_norm(cr) < 0.1 * v_norm(pij) * v_norm(pik)) {
        return 0;
    }
    pose_random(r, &pose, 0.5);
    for (k = 0; k < 3u; ++k) {
        pose_contact(&pose, p[k], e[k], &g_c3[i][k]);
    }
    g_base[i] = i % 3u;
    if (sc_three_point_compute(g_c3[i], g_base[i], &g_thp[i]) != SC_OK) {
        return 0;
    }
    {
        sc_distances d;
        if (sc_three_point_distances(&g_thp[i], &d) != SC_OK) {
            return 0;
        }
    }
    return 1;
}

/*
 * k contacts (1..5): points uniform in a 0.1 m cube placed up to 0.5 m from
 * the origin, normals uniform on the sphere; kept when the metric-scaled
 * constraint matrix is well conditioned (|R_kk| >= 0.05 |R_00| in its QR).
 */
static int make_general(bench_rng *r, unsigned k, unsigned i)
{
    sc_contact *c = g_cg[k - 1u][i];
    sc_real centre[3], a[SC_MAX_CONTACTS][6];
    sc_metric metric;
    sc_general gen;
    sc_qr qr;
    unsigned n;
    v_set(centre, rng_uniform(r, -0.5, 0.5), rng_uniform(r, -0.5, 0.5), rng_uniform(r, -0.5, 0.5));
    for (n = 0; n < k; ++n) {
        double z, phi, s;
        v_set(c[n].point, (double)centre[0] + rng_uniform(r, -0.05, 0.05),
              (double)centre[1] + rng_uniform(r, -0.05, 0.05), (double)centre[2] + rng_uniform(r, -0.05, 0.05));
        z = rng_uniform(r, -1.0, 1.0);
        phi = rng_uniform(r, 0.0, 2.0 * PI_D);
        s = sqrt(1.0 - z * z);
        v_set(c[n].normal, s * cos(phi), s * sin(phi), z);
        v_normalize(c[n].normal);
    }
    for (; n < SC_MAX_CONTACTS; ++n) {
        memset(&c[n], 0, sizeof c[n]);
    }
    if (sc_metric_default(c, k, &metric) != SC_OK || sc_general_compute(c, k, 0, &gen) != SC_OK) {
        return 0;
    }
    for (n = 0; n < k; ++n) {
        sc_real d[3];
        v_axpy(c[n].point, -1.0, metric.origin, d);
        v_cross(d, c[n].normal, a[n]);
        a[n][0] /= metric.length_m;
        a[n][1] /= metric.length_m;
        a[n][2] /= metric.length_m;
        memcpy(a[n] + 3, c[n].normal, 3u * sizeof(sc_real));
    }
    if (sc_qr_factor(6u, k, a, &qr) != SC_OK || qr.rank < k ||
        !(fabs((double)qr.r[k - 1u][k - 1u]) >= 0.05 * fabs((double)qr.r[0][0]))) {
        return 0;
    }
    return 1;
}

/* ---- the measured calls ------------------------------------------------- */

/* Statuses other than SC_OK seen while measuring (must stay 0). */
static unsigned long g_bad_status;
/* Everything the calls return ends up here. */
static volatile double g_sink;

static double bench_consume(sc_status st, sc_real x)
{
    if (st != SC_OK) {
        ++g_bad_status;
    }
    return (double)x;
}

static double bench_seam_compute(unsigned i)
{
    sc_seam out;
    const sc_status st = sc_seam_compute(&g_c2[i][0], &g_c2[i][1], &out);
    return bench_consume(st, out.d1_m + out.axis[2]);
}

static double bench_tool_plane_compute(unsigned i)
{
    sc_tool_plane out;
    const sc_status st = sc_tool_plane_compute(&g_c2[i][0], &g_c2[i][1], &g_tp[i].seam, g_tool[i], &out);
    return bench_consume(st, out.tilt_rad);
}

static double bench_two_point_compute(unsigned i)
{
    sc_two_point out;
    const sc_status st = sc_two_point_compute(g_c2[i], &out);
    return bench_consume(st, out.slip_coords[3] + out.twist.col[3][5]);
}

static double bench_two_point_distances(unsigned i)
{
    sc_distances out;
    const sc_status st = sc_two_point_distances(&g_tp[i], g_tool[i], g_seam_ref[i], &out);
    return bench_consume(st, out.rate[3][3] + out.value[0]);
}

static double bench_three_point_compute(unsigned i)
{
    sc_three_point out;
    const sc_status st = sc_three_point_compute(g_c3[i], g_base[i], &out);
    return bench_consume(st, out.twist.col[2][5] + out.seam[2].d2_m);
}

static double bench_three_point_distances(unsigned i)
{
    sc_distances out;
    const sc_status st = sc_three_point_distances(&g_thp[i], &out);
    return bench_consume(st, out.rate[2][2] + out.value[0]);
}

static double bench_general(unsigned k, unsigned i)
{
    sc_general out;
    const sc_status st = sc_general_compute(g_cg[k - 1u][i], k, 0, &out);
    return bench_consume(st, out.twist.col[0][5] + out.normal_twist.col[k - 1u][5]);
}

static double bench_general_k1(unsigned i)
{
    return bench_general(1u, i);
}

static double bench_general_k2(unsigned i)
{
    return bench_general(2u, i);
}

static double bench_general_k3(unsigned i)
{
    return bench_general(3u, i);
}

static double bench_general_k4(unsigned i)
{
    return bench_general(4u, i);
}

static double bench_general_k5(unsigned i)
{
    return bench_general(5u, i);
}

static double bench_motion_global(unsigned i)
{
    sc_real tw[6];
    const sc_status st = sc_motion_global(&g_tp[i].twist, g_qdot[i], tw);
    return bench_consume(st, tw[5]);
}

static double bench_motion_local(unsigned i)
{
    sc_real tw[6], q[4];
    const sc_status st = sc_motion_local(&g_tp[i].twist, &g_spec[i], &g_metric[i], tw, q);
    return bench_consume(st, tw[5] + q[3]);
}

static double bench_motion_project(unsigned i)
{
    sc_real tw[6], q[4];
    const sc_status st = sc_motion_project(&g_tp[i].twist, &g_metric[i], g_desired[i], tw, q);
    return bench_consume(st, tw[5] + q[3]);
}

static double bench_motion_from_distance_rates(unsigned i)
{
    sc_real q[4];
    const sc_status st = sc_motion_from_distance_rates(&g_dist[i], g_ddot[i], q);
    return bench_consume(st, q[3]);
}

static double bench_force_identify(unsigned i)
{
    sc_real f[2], res;
    const sc_status st = sc_force_identify(&g_tp[i].wrench, &g_metric[i], g_wrench[i], f, &res);
    return bench_consume(st, f[1] + res);
}

static double bench_basis_same_span(unsigned i)
{
    int same = 0;
    const sc_status st = sc_basis_same_span(&g_tp[i].twist, &g_gen2_twist[i], &g_metric[i], (sc_real)0, &same);
    return bench_consume(st, (sc_real)same);
}

static double bench_twist_to_parent(unsigned i)
{
    sc_real out[6];
    sc_twist_to_parent(&g_tp[i].seam.frame1, g_twist6[i], out);
    return bench_consume(SC_OK, out[5] + out[0]);
}

static double bench_qr_factor_6x4(unsigned i)
{
    sc_qr qr;
    const sc_status st = sc_qr_factor(6u, 4u, g_qr_a[i], &qr);
    return bench_consume(st, qr.r[3][3] + qr.beta[0]);
}

typedef double (*bench_one_fn)(unsigned i);
typedef double (*bench_batch_fn)(unsigned start, unsigned count);

/* One batch: `count` back-to-back calls on consecutive inputs from `start`. */
#define BENCH_BATCH(NAME)                                                   \
    static double bench_batch_##NAME(unsigned start, unsigned count)        \
    {                                                                       \
        double acc = 0.0;                                                   \
        unsigned n;                                                         \
        for (n = 0; n < count; ++n) {                                       \
            acc += bench_##NAME((start + n) & INPUT_MASK);                  \
        }                                                                   \
        return acc;                                                         \
    }

BENCH_BATCH(seam_compute)
BENCH_BATCH(tool_plane_compute)
BENCH_BATCH(two_point_compute)
BENCH_BATCH(two_point_distances)
BENCH_BATCH(three_point_compute)
BENCH_BATCH(three_point_distances)
BENCH_BATCH(general_k1)
BENCH_BATCH(general_k2)
BENCH_BATCH(general_k3)
BENCH_BATCH(general_k4)
BENCH_BATCH(general_k5)
BENCH_BATCH(motion_global)
BENCH_BATCH(motion_local)
BENCH_BATCH(motion_project)
BENCH_BATCH(motion_from_distance_rates)
BENCH_BATCH(force_identify)
BENCH_BATCH(basis_same_span)
BENCH_BATCH(twist_to_parent)
BENCH_BATCH(qr_factor_6x4)

typedef struct {
    const char *name;      /* key in results.json */
    bench_one_fn one;
    bench_batch_fn batch;
} bench_routine;

#define ROUTINE(KEY, NAME) {KEY, bench_##NAME, bench_batch_##NAME}

static const bench_routine g_routines[] = {
    ROUTINE("sc_seam_compute", seam_compute),
    ROUTINE("sc_tool_plane_compute", tool_plane_compute),
    ROUTINE("sc_two_point_compute", two_point_compute),
    ROUTINE("sc_two_point_distances", two_point_distances),
    ROUTINE("sc_three_point_compute", three_point_compute),
    ROUTINE("sc_three_point_distances", three_point_distances),
    ROUTINE("general_k1", general_k1),
    ROUTINE("general_k2", general_k2),
    ROUTINE("general_k3", general_k3),
    ROUTINE("general_k4", general_k4),
    ROUTINE("general_k5", general_k5),
    ROUTINE("sc_motion_global", motion_global),
    ROUTINE("sc_motion_local", motion_local),
    ROUTINE("sc_motion_project", motion_project),
    ROUTINE("sc_motion_from_distance_rates", motion_from_distance_rates),
    ROUTINE("sc_force_identify", force_identify),
    ROUTINE("sc_basis_same_span", basis_same_span),
    ROUTINE("sc_twist_to_parent", twist_to_parent),
    ROUTINE("sc_qr_factor_6x4", qr_factor_6x4),
};
#define N_ROUTINES ((unsigned)(sizeof g_routines / sizeof g_routines[0]))

/* ---- set-up ------------------------------------------------------------- */

static void bench_generate(void)
{
    bench_rng r = {SEED};
    unsigned i, k;
    for (i = 0; i < N_INPUTS; ++i) {
        while (!make_two(&r, i)) {
            ++g_rejected_two;
        }
        while (!make_three(&r, i)) {
            ++g_rejected_three;
        }
        for (k = 1u; k <= SC_MAX_CONTACTS; ++k) {
            while (!make_general(&r, k, i)) {
                ++g_rejected_general[k - 1u];
            }
        }
    }
}

/* How many two-point inputs the core says have J and the general k = 2
 * basis spanning the same space (they should all). */
static unsigned bench_same_span_count(void)
{
    unsigned i, n = 0u;
    for (i = 0; i < N_INPUTS; ++i) {
        int same = 0;
        (void)sc_basis_same_span(&g_tp[i].twist, &g_gen2_twist[i], &g_metric[i], (sc_real)0, &same);
        n += (same != 0) ? 1u : 0u;
    }
    return n;
}

static unsigned parse_count(const char *s, const char *what)
{
    char *end = 0;
    const unsigned long v = strtoul(s, &end, 10);
    if (end == s || *end != '\0' || v == 0ul || v > 1000000ul) {
        fprintf(stderr, "bench_core: bad %s '%s'\n", what, s);
        exit(2);
    }
    return (unsigned)v;
}

static void print_setup(FILE *f)
{
    unsigned k;
    fprintf(f, "# inputs %u\n# seed 0x%016llx\n# layout_pad_bytes %u\n", N_INPUTS, (unsigned long long)SEED,
            (unsigned)BENCH_PAD);
    fprintf(f, "# rejected_two_point %u\n# rejected_three_point %u\n", g_rejected_two, g_rejected_three);
    for (k = 0; k < SC_MAX_CONTACTS; ++k) {
        fprintf(f, "# rejected_general_k%u %u\n", k + 1u, g_rejected_general[k]);
    }
    fprintf(f, "# same_span_true %u\n", bench_same_span_count());
    fprintf(f, "# sizeof_double %u\n", (unsigned)sizeof(sc_real));
}

/* ---- modes -------------------------------------------------------------- */

/* Calls per batch of a routine: about BATCH_TARGET_NS worth, from the
 * fastest of three timed passes over all inputs. */
static unsigned bench_batch_calls(const bench_routine *rt)
{
    double best = 1e300, calls;
    unsigned p;
    for (p = 0; p < 3u; ++p) {
        const uint64_t t0 = bench_now_ns();
        const double acc = rt->batch(0u, N_INPUTS);
        const uint64_t t1 = bench_now_ns();
        g_sink = g_sink + acc;
        if ((double)(t1 - t0) < best) {
            best = (double)(t1 - t0);
        }
    }
    calls = BATCH_TARGET_NS / (best / (double)N_INPUTS);
    if (!(calls >= (double)BATCH_MIN_CALLS)) {
        return BATCH_MIN_CALLS;
    }
    if (calls > (double)BATCH_MAX_CALLS) {
        return BATCH_MAX_CALLS;
    }
    return (unsigned)calls;
}

static int bench_time(unsigned rounds, unsigned batches, const char *path)
{
    FILE *f = (path != 0) ? fopen(path, "w") : stdout;
    double *ns = (double *)malloc(batches * sizeof(double));
    unsigned calls[sizeof g_routines / sizeof g_routines[0]];
    unsigned r, k, b;
    if (f == 0 || ns == 0) {
        fprintf(stderr, "bench_core: cannot open %s\n", (path != 0) ? path : "stdout");
        return 1;
    }
    print_setup(f);
    fprintf(f, "# rounds %u\n# batches_per_round %u\n# batch_target_ns %.0f\n# clock_overhead_ns %.1f\n", rounds,
            batches, BATCH_TARGET_NS, bench_clock_overhead_ns());
    for (k = 0; k < N_ROUTINES; ++k) {
        calls[k] = bench_batch_calls(&g_routines[k]);
    }
    fprintf(f, "routine\tround\tcalls\tns_per_call\n");
    for (r = 0; r < rounds; ++r) {
        for (k = 0; k < N_ROUTINES; ++k) {
            const bench_routine *rt = &g_routines[k];
            g_sink = g_sink + rt->batch(0u, N_INPUTS) + rt->batch(0u, N_INPUTS); /* warm-up */
            for (b = 0; b < batches; ++b) {
                const unsigned start = ((r * batches + b) * 131u) & INPUT_MASK;
                uint64_t t0, t1;
                double acc;
                t0 = bench_now_ns();
                acc = rt->batch(start, calls[k]);
                t1 = bench_now_ns();
                g_sink = g_sink + acc;
                ns[b] = (double)(t1 - t0) / (double)calls[k];
            }
            for (b = 0; b < batches; ++b) {
                fprintf(f, "%s\t%u\t%u\t%.3f\n", rt->name, r, calls[k], ns[b]);
            }
            fprintf(stderr, "bench: round %u/%u %-30s %4u calls/batch %8.1f ns (first batch)\n", r + 1u, rounds,
                    rt->name, calls[k], ns[0]);
        }
    }
    fprintf(f, "# bad_status %lu\n", g_bad_status);
    free(ns);
    if (path != 0) {
        fclose(f);
    }
    if (g_bad_status != 0ul) {
        fprintf(stderr, "bench_core: %lu calls did not return SC_OK\n", g_bad_status);
    }
    return 0;
}

static int bench_count(unsigned n_count)
{
    const unsigned step = N_INPUTS / n_count;
    unsigned k, j;
    char label[96];
    print_setup(stdout);
    printf("# count_inputs %u\n# repeat_inputs %u\n", n_count, REPEAT_INPUTS);
    /* warm-up: every routine on every counted input (binds the PLT) */
    for (k = 0; k < N_ROUTINES; ++k) {
        for (j = 0; j < n_count; ++j) {
            g_sink = g_sink + g_routines[k].one(j * step);
        }
    }
    for (k = 0; k < N_ROUTINES; ++k) {
        const bench_routine *rt = &g_routines[k];
        /* j = 0 is a warm-up call at this very call site: callgrind's first
         * dump of a new call context can carry stray costs (seen with
         * valgrind 3.19), so it is labelled "warm" and not used */
        for (j = 0; j <= n_count + REPEAT_INPUTS; ++j) {
            const unsigned i = ((j + n_count - 1u) % n_count) * step;
            double v;
            snprintf(label, sizeof label, "SCB %s %u%s", rt->name, i,
                     (j == 0u) ? " warm" : (j > n_count) ? " repeat" : "");
            CALLGRIND_ZERO_STATS;
            v = rt->one(i);
            CALLGRIND_DUMP_STATS_AT(label);
            g_sink = g_sink + v;
        }
    }
    printf("# bad_status %lu\n", g_bad_status);
    return (g_bad_status != 0ul) ? 1 : 0;
}

int main(int argc, char **argv)
{
    unsigned rounds = DEFAULT_ROUNDS, batches = DEFAULT_BATCHES, n_count = DEFAULT_COUNT_INPUTS, k;
    const char *out = 0;
    int a;
    if (argc < 2) {
        fprintf(stderr, "usage: bench_core time [--rounds R] [--batches B] [--out FILE] | count [--inputs N] | list\n");
        return 2;
    }
    for (a = 2; a + 1 < argc; a += 2) {
        if (strcmp(argv[a], "--rounds") == 0) {
            rounds = parse_count(argv[a + 1], "rounds");
        } else if (strcmp(argv[a], "--batches") == 0) {
            batches = parse_count(argv[a + 1], "batches");
        } else if (strcmp(argv[a], "--out") == 0) {
            out = argv[a + 1];
        } else if (strcmp(argv[a], "--inputs") == 0) {
            n_count = parse_count(argv[a + 1], "inputs");
        } else {
            fprintf(stderr, "bench_core: unknown option %s\n", argv[a]);
            return 2;
        }
    }
    if (strcmp(argv[1], "list") == 0) {
        for (k = 0; k < N_ROUTINES; ++k) {
            puts(g_routines[k].name);
        }
        return 0;
    }
    if (n_count > N_INPUTS || (N_INPUTS % n_count) != 0u) {
        fprintf(stderr, "bench_core: --inputs must divide %u\n", N_INPUTS);
        return 2;
    }
    bench_generate();
    if (strcmp(argv[1], "time") == 0) {
        return bench_time(rounds, batches, out);
    }
    if (strcmp(argv[1], "count") == 0) {
        return bench_count(n_count);
    }
    fprintf(stderr, "bench_core: unknown mode %s\n", argv[1]);
    return 2;
}
