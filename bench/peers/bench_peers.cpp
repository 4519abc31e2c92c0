// The peers benchmark: ours (the seamctl core through its C API), Eigen,
// Orocos KDL and Pinocchio on the two-point pipeline of pipeline.h, fed with
// the inputs of a recorded closed-loop run (bench/controller_step export).
//
//   bench_peers check INPUTS OUT.json   agreement of every result, per quantity
//   bench_peers time  INPUTS OUT.json   median / p99 per call of each variant
//   bench_peers count INPUTS            (under valgrind --tool=callgrind) one dump per call
//
// Variants: ours_pipeline, eigen_pipeline (the whole pipeline), and the
// kinematics part (FK + Jacobian + DLS for the cycle's commanded twist):
// ours_kinematics (sc_kin_fk, sc_kin_jacobian, sc_kin_dls_factor/solve, as the controller
// calls them), eigen_kinematics, kdl_kinematics, pinocchio_kinematics
// (Pinocchio's FK + frame Jacobian, then the Eigen peer's DLS); and FK +
// Jacobian at the tool point alone: ours_fk_jacobian
// (sc_kin_prepared_fk_jacobian and the tool point), pinocchio_fk_jacobian
// (computeFrameJacobian + updateFramePlacement).
//
// time: ROUNDS rounds; in each round every variant makes CALLS calls on
// consecutive inputs (starting at a different input each round), each call
// timed alone with clock_gettime(CLOCK_MONOTONIC); variants interleaved by
// round, so a disturbance of the shared machine hits all of them alike.
// Median and p99 (nearest rank) over all calls. The clock's own cost is
// measured and not subtracted (as for the controller step).
//
// The harness's own functions are named bench_* so that the callgrind
// summary (bench/summarize.py) leaves them out of the counts.
#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#ifdef BENCH_NO_CALLGRIND
#define CALLGRIND_ZERO_STATS ((void)0)
#define CALLGRIND_DUMP_STATS_AT(label) ((void)(label))
#else
#include <valgrind/callgrind.h>
#endif

#include "pipeline.h"

// Not in an anonymous namespace: callgrind must see the harness functions
// under their plain names bench_* (summarize.py leaves those out).
constexpr int ROUNDS = 60;
constexpr int CALLS = 1000;
constexpr int COUNT_INPUTS = 64;
constexpr double TOL = 1e-9;
constexpr unsigned RANDOM_POSES = 2000;

struct bench_ctx {
    bp_config cfg;
    bp_input *in = nullptr;
    unsigned n = 0;
    bp_ours *ours = nullptr;
    bp_eigen *eig = nullptr;
    bp_kdl *kdl = nullptr;
    bp_pin *pin = nullptr;
    std::vector<std::array<double, 6>> twist;  // ours' commanded twist per input
};

static void bench_fail(const char *what)
{
    std::fprintf(stderr, "bench_peers: %s\n", what);
    std::exit(1);
}

static void bench_setup(bench_ctx &c, const char *path)
{
    if (bp_read_inputs(path, &c.cfg, &c.in, &c.n) != 0) {
        bench_fail("cannot read the inputs file (make bench-controller-step writes it)");
    }
    c.ours = bp_ours_create(&c.cfg);
    c.eig = bp_eigen_create(&c.cfg);
    c.kdl = bp_kdl_create(&c.cfg);
    c.pin = bp_pin_create(&c.cfg, c.eig);
    if (c.ours == nullptr || c.eig == nullptr || c.kdl == nullptr || c.pin == nullptr) {
        bench_fail("out of memory");
    }
    c.twist.resize(c.n);
    for (unsigned i = 0; i < c.n; ++i) {
        bp_output o;
        if (bp_ours_pipeline(c.ours, &c.in[i], &o) != 0) {
            bench_fail("ours: a recorded input fails");
        }
        std::copy(o.twist_cmd, o.twist_cmd + 6, c.twist[i].begin());
    }
}

// ---- check ----------------------------------------------------------------

struct bench_dev {
    std::string name, unit, what;
    double max_abs = 0.0, max_rel = 0.0, scale = 0.0;
    void add(const double *a, const double *b, int n)
    {
        for (int i = 0; i < n; ++i) {
            const double d = std::fabs(a[i] - b[i]);
            max_abs = std::max(max_abs, d);
            scale = std::max(scale, std::fabs(a[i]));
        }
        max_rel = max_abs / std::max(1.0, scale);
    }
};

// sine of the largest principal angle between the spans of two 6 x k bases,
// in the metric about o
static double bench_span_sine(const double a[][6], const double b[][6], int k, const double o[3], double length)
{
    using Mat6X = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, 6>;
    Mat6X ma(6, k), mb(6, k);
    const Eigen::Vector3d oo(o);
    for (int c = 0; c < k; ++c) {
        const Eigen::Vector3d wa(a[c]), va(a[c] + 3), wb(b[c]), vb(b[c] + 3);
        ma.col(c) << length * wa, va + wa.cross(oo);
        mb.col(c) << length * wb, vb + wb.cross(oo);
    }
    const Mat6X qa = Eigen::HouseholderQR<Mat6X>(ma).householderQ() * Mat6X::Identity(6, k);
    const Mat6X qb = Eigen::HouseholderQR<Mat6X>(mb).householderQ() * Mat6X::Identity(6, k);
    const Mat6X r = qb - qa * (qa.transpose() * qb);
    return Eigen::JacobiSVD<Mat6X>(r).singularValues()(0);
}

// KDL's Jacobian [v at the tool point; w] -> ours [w; v at the base origin]
static void bench_kdl_jac_to_ours(const bp_kin_output &k, double out[6][6])
{
    for (int c = 0; c < 6; ++c) {
        const Eigen::Vector3d v(k.jac[c]), w(k.jac[c] + 3), tp(k.tool_point);
        const Eigen::Vector3d v0 = v - w.cross(tp);
        for (int r = 0; r < 3; ++r) {
            out[c][r] = w[r];
            out[c][3 + r] = v0[r];
        }
    }
}

// Pinocchio against ours: ko/kp the kinematics (FK + Jacobian + DLS) of ours
// and of Pinocchio + the Eigen DLS, fo/fp FK + Jacobian alone; fo must also
// be exactly the first half of ko (the same core calls)
template <class Dev>
static void bench_pin_devs(Dev &d, const std::string &prefix, const std::string &what, const bp_kin_output &ko,
                           const bp_kin_output &kp, const bp_kin_output &fo, const bp_kin_output &fp)
{
    auto q = [&](const char *name, const char *unit, const char *text) -> bench_dev & {
        return d((prefix + name).c_str(), unit, (what + text).c_str());
    };
    q("tool_rot", "1", "flange rotation, Pinocchio").add(&fo.tool_rot[0][0], &fp.tool_rot[0][0], 9);
    q("tool_point", "m", "tool point, Pinocchio (its frame's placement)").add(fo.tool_point, fp.tool_point, 3);
    q("jacobian", "1, m", "frame Jacobian, Pinocchio WORLD (halves swapped to [w; v])").add(&fo.jac[0][0], &fp.jac[0][0], 36);
    q("qd", "rad/s", "DLS joint velocities, Pinocchio + the Eigen DLS").add(ko.qd, kp.qd, 6);
    q("scale", "1", "limit factor, Pinocchio + the Eigen DLS").add(&ko.scale, &kp.scale, 1);
    q("ours_fk_jacobian", "1, m", "ours: FK + Jacobian alone = the kinematics' own").add(&ko.jac[0][0], &fo.jac[0][0], 36);
}

static int bench_check(bench_ctx &c, const char *out_path)
{
    std::vector<bench_dev> dev;
    auto d = [&dev](const std::string &name, const char *unit, const char *what) -> bench_dev & {
        for (auto &x : dev) {
            if (x.name == name) {
                return x;
            }
        }
        dev.push_back(bench_dev{name, unit, what});
        return dev.back();
    };
    double span_max = 0.0;
    unsigned bad_status = 0, recorded_limited = 0;
    for (unsigned i = 0; i < c.n; ++i) {
        bp_output o, e;
        bp_kin_output ko, ke, kk, kp, fo, fp;
        const int so = bp_ours_pipeline(c.ours, &c.in[i], &o);
        const int se = bp_eigen_pipeline(c.eig, &c.in[i], &e);
        const int sko = bp_ours_kinematics(c.ours, c.in[i].q, c.twist[i].data(), &ko);
        const int ske = bp_eigen_kinematics(c.eig, c.in[i].q, c.twist[i].data(), &ke);
        const int skk = bp_kdl_kinematics(c.kdl, c.in[i].q, c.twist[i].data(), &kk);
        const int skp = bp_pin_kinematics(c.pin, c.in[i].q, c.twist[i].data(), &kp);
        const int sfo = bp_ours_fk_jacobian(c.ours, c.in[i].q, &fo);
        const int sfp = bp_pin_fk_jacobian(c.pin, c.in[i].q, &fp);
        bad_status += (so != 0) + (se != 0) + (sko != 0) + (ske != 0) + (skk != 0) + (skp != 0) + (sfo != 0) + (sfp != 0);
        recorded_limited += o.scale < 1.0;
        // ours (core API) against the controller's own numbers of that cycle
        d("ctrl.twist_meas", "rad/s, m/s", "J qd: ours vs the controller's diagnostics").add(o.twist_meas, c.in[i].ctrl_twist_meas, 6);
        d("ctrl.wrench_env", "N, N m", "compensated wrench, base: ours vs the controller").add(o.wrench_env, c.in[i].ctrl_wrench_env, 6);
        d("ctrl.tool_point", "m", "tool point: ours vs the controller").add(o.tool_point, c.in[i].ctrl_tool_point, 3);
        d("ctrl.contact", "m", "contact points: ours vs the controller").add(&o.contact[0][0], &c.in[i].ctrl_contact[0][0], 6);
        // Eigen against ours, stage by stage
        d("eigen.flange_rot", "1", "flange rotation").add(&o.flange_rot[0][0], &e.flange_rot[0][0], 9);
        d("eigen.flange_origin", "m", "flange origin").add(o.flange_origin, e.flange_origin, 3);
        d("eigen.jacobian", "1, m", "geometric Jacobian").add(&o.jac[0][0], &e.jac[0][0], 36);
        d("eigen.twist_meas", "rad/s, m/s", "measured twist").add(o.twist_meas, e.twist_meas, 6);
        d("eigen.wrench_env", "N, N m", "compensated wrench, base frame").add(o.wrench_env, e.wrench_env, 6);
        d("eigen.contact", "m", "contact points").add(&o.contact[0][0], &e.contact[0][0], 6);
        d("eigen.forces", "N", "contact forces lambda").add(o.lambda, e.lambda, 2);
        d("eigen.residual", "N", "identification residual").add(&o.residual, &e.residual, 1);
        d("eigen.basis", "1, m", "J2 columns (Roll Pitch Yaw Slide)").add(&o.basis[0][0], &e.basis[0][0], 24);
        span_max = std::max(span_max, bench_span_sine(o.basis, e.basis, 4, o.tool_point, c.cfg.metric_length));
        d("eigen.normal_twist", "rad/s, m/s", "force-controlled twists").add(&o.normal_twist[0][0], &e.normal_twist[0][0], 12);
        d("eigen.twist_motion", "rad/s, m/s", "motion twist J2 * rates").add(o.twist_motion, e.twist_motion, 6);
        d("eigen.rate", "rad/s, m/s", "its coordinates in J2").add(o.rate, e.rate, 4);
        d("eigen.twist_cmd", "rad/s, m/s", "commanded twist").add(o.twist_cmd, e.twist_cmd, 6);
        d("eigen.qd_cmd", "rad/s", "joint velocities of the whole pipeline").add(o.qd_cmd, e.qd_cmd, 6);
        d("eigen.scale", "1", "limit factor").add(&o.scale, &e.scale, 1);
        // kinematics: Eigen and KDL against ours
        d("kin_eigen.qd", "rad/s", "DLS joint velocities, Eigen").add(ko.qd, ke.qd, 6);
        double jk[6][6];
        bench_kdl_jac_to_ours(kk, jk);
        d("kdl.tool_rot", "1", "flange rotation, KDL").add(&ko.tool_rot[0][0], &kk.tool_rot[0][0], 9);
        d("kdl.tool_point", "m", "tool point, KDL").add(ko.tool_point, kk.tool_point, 3);
        d("kdl.jacobian", "1, m", "geometric Jacobian, KDL (moved to [w; v at the base origin])").add(&ko.jac[0][0], &jk[0][0], 36);
        d("kdl.qd", "rad/s", "DLS joint velocities, KDL wdls").add(ko.qd, kk.qd, 6);
        d("kdl.scale", "1", "limit factor, KDL").add(&ko.scale, &kk.scale, 1);
        bench_pin_devs(d, "pin.", "", ko, kp, fo, fp);
    }
    // the kinematics away from the recorded pose: random joint angles over
    // the whole range, random twists up to 20 times the limits (so the
    // Cartesian and joint speed limits act), a fixed-seed splitmix64
    uint64_t seed = 0x5EA3C7100B3EC4A1ull;
    auto uniform = [&seed](double lo, double hi) {
        uint64_t z = (seed += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        z ^= z >> 31;
        return lo + (hi - lo) * (double)(z >> 11) * (1.0 / 9007199254740992.0);
    };
    unsigned limited = 0;
    for (unsigned i = 0; i < RANDOM_POSES; ++i) {
        double q[6], t[6];
        bp_kin_output ko, ke, kk, kp, fo, fp;
        for (int j = 0; j < 6; ++j) {
            q[j] = uniform(-3.1, 3.1);
        }
        for (int j = 0; j < 3; ++j) {
            t[j] = uniform(-10.0, 10.0) * c.cfg.rate_max;
            t[3 + j] = uniform(-10.0, 10.0) * c.cfg.speed_max;
        }
        bad_status += (bp_ours_kinematics(c.ours, q, t, &ko) != 0) + (bp_eigen_kinematics(c.eig, q, t, &ke) != 0) +
                      (bp_kdl_kinematics(c.kdl, q, t, &kk) != 0) + (bp_pin_kinematics(c.pin, q, t, &kp) != 0) +
                      (bp_ours_fk_jacobian(c.ours, q, &fo) != 0) + (bp_pin_fk_jacobian(c.pin, q, &fp) != 0);
        limited += ko.scale < 1.0;
        double jk[6][6];
        bench_kdl_jac_to_ours(kk, jk);
        d("random.eigen_jacobian", "1, m", "random poses: Jacobian, Eigen").add(&ko.jac[0][0], &ke.jac[0][0], 36);
        d("random.eigen_qd", "rad/s", "random poses and twists: limited DLS, Eigen").add(ko.qd, ke.qd, 6);
        d("random.kdl_tool_rot", "1", "random poses: flange rotation, KDL").add(&ko.tool_rot[0][0], &kk.tool_rot[0][0], 9);
        d("random.kdl_tool_point", "m", "random poses: tool point, KDL").add(ko.tool_point, kk.tool_point, 3);
        d("random.kdl_jacobian", "1, m", "random poses: Jacobian, KDL").add(&ko.jac[0][0], &jk[0][0], 36);
        d("random.kdl_qd", "rad/s", "random poses and twists: limited DLS, KDL").add(ko.qd, kk.qd, 6);
        d("random.kdl_scale", "1", "random poses: limit factor, KDL").add(&ko.scale, &kk.scale, 1);
        bench_pin_devs(d, "random.pin_", "random poses: ", ko, kp, fo, fp);
    }
    // the same arm with non-zero joint offsets (sc_arm_ur5e()'s are all zero,
    // so the recorded arm cannot tell whether a peer applies them): ours,
    // KDL and Pinocchio built again from it, FK + Jacobian at random poses
    {
        bp_config cfg = c.cfg;
        const double offsets[6] = {0.3, -1.2, 0.7, 2.5, -0.4, 1.9};
        std::copy(offsets, offsets + 6, cfg.offset);
        bp_ours *ours = bp_ours_create(&cfg);
        bp_kdl *kdl = bp_kdl_create(&cfg);
        bp_pin *pin = bp_pin_create(&cfg, c.eig);
        if (ours == nullptr || kdl == nullptr || pin == nullptr) {
            bench_fail("out of memory");
        }
        const double zero[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        for (unsigned i = 0; i < RANDOM_POSES / 10; ++i) {
            double q[6];
            for (int j = 0; j < 6; ++j) {
                q[j] = uniform(-3.1, 3.1);
            }
            bp_kin_output fo, fp, kk;
            bad_status += (bp_ours_fk_jacobian(ours, q, &fo) != 0) + (bp_pin_fk_jacobian(pin, q, &fp) != 0) +
                          (bp_kdl_kinematics(kdl, q, zero, &kk) != 0);
            double jk[6][6];
            bench_kdl_jac_to_ours(kk, jk);
            d("offsets.kdl_tool_point", "m", "joint offsets: tool point, KDL").add(fo.tool_point, kk.tool_point, 3);
            d("offsets.kdl_jacobian", "1, m", "joint offsets: Jacobian, KDL").add(&fo.jac[0][0], &jk[0][0], 36);
            d("offsets.pin_tool_rot", "1", "joint offsets: flange rotation, Pinocchio").add(&fo.tool_rot[0][0], &fp.tool_rot[0][0], 9);
            d("offsets.pin_tool_point", "m", "joint offsets: tool point, Pinocchio").add(fo.tool_point, fp.tool_point, 3);
            d("offsets.pin_jacobian", "1, m", "joint offsets: Jacobian, Pinocchio").add(&fo.jac[0][0], &fp.jac[0][0], 36);
        }
        bp_pin_destroy(pin);
        bp_kdl_destroy(kdl);
        bp_ours_destroy(ours);
    }
    bool all = bad_status == 0 && span_max <= TOL && limited > RANDOM_POSES / 2;
    FILE *f = std::fopen(out_path, "w");
    if (f == nullptr) {
        bench_fail("cannot write the check result");
    }
    std::fprintf(f, "{\n  \"inputs\": %u,\n  \"tolerance\": %g,\n  \"tolerance_means\": \"max |ours - peer| / max(1, max |ours|) per quantity over all inputs\",\n", c.n, TOL);
    std::fprintf(f, "  \"recorded_limited\": %u,\n", recorded_limited);
    std::fprintf(f, "  \"random_poses\": %u,\n  \"random_poses_limited\": %u,\n", RANDOM_POSES, limited);
    std::fprintf(f, "  \"bad_status\": %u,\n  \"span_sine_max\": %.3e,\n  \"quantities\": {\n", bad_status, span_max);
    for (size_t k = 0; k < dev.size(); ++k) {
        const bool ok = dev[k].max_rel <= TOL;
        all = all && ok;
        std::fprintf(f, "    \"%s\": {\"what\": \"%s\", \"unit\": \"%s\", \"max_abs\": %.3e, \"max_rel\": %.3e, \"pass\": %s}%s\n",
                     dev[k].name.c_str(), dev[k].what.c_str(), dev[k].unit.c_str(), dev[k].max_abs, dev[k].max_rel,
                     ok ? "true" : "false", k + 1 < dev.size() ? "," : "");
    }
    std::fprintf(f, "  },\n  \"pass\": %s\n}\n", all ? "true" : "false");
    std::fclose(f);
    std::printf("bench_peers check: %u recorded inputs, %u random poses (%u limited), %s (span sine max %.1e)\n", c.n,
                RANDOM_POSES, limited, all ? "all agree" : "DISAGREE", span_max);
    for (const auto &x : dev) {
        std::printf("  %-22s max abs %.2e  rel %.2e  %s\n", x.name.c_str(), x.max_abs, x.max_rel, x.max_rel <= TOL ? "ok" : "FAIL");
    }
    return all ? 0 : 1;
}

// ---- time -----------------------------------------------------------------

static uint64_t bench_now_ns()
{
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static volatile double g_sink;

enum { V_OURS, V_EIGEN, V_OURS_KIN, V_EIGEN_KIN, V_KDL_KIN, V_PIN_KIN, V_OURS_FKJ, V_PIN_FKJ, V_COUNT };
static const char *const variant_name[V_COUNT] = {"ours_pipeline",        "eigen_pipeline",   "ours_kinematics",
                                                  "eigen_kinematics",     "kdl_kinematics",   "pinocchio_kinematics",
                                                  "ours_fk_jacobian",     "pinocchio_fk_jacobian"};

static void bench_call(bench_ctx &c, int v, unsigned i)
{
    static bp_output o;
    static bp_kin_output k;
    int st = 0;
    switch (v) {
    case V_OURS:
        st = bp_ours_pipeline(c.ours, &c.in[i], &o);
        g_sink = o.qd_cmd[0];
        break;
    case V_EIGEN:
        st = bp_eigen_pipeline(c.eig, &c.in[i], &o);
        g_sink = o.qd_cmd[0];
        break;
    case V_OURS_KIN:
        st = bp_ours_kinematics(c.ours, c.in[i].q, c.twist[i].data(), &k);
        g_sink = k.qd[0];
        break;
    case V_EIGEN_KIN:
        st = bp_eigen_kinematics(c.eig, c.in[i].q, c.twist[i].data(), &k);
        g_sink = k.qd[0];
        break;
    case V_KDL_KIN:
        st = bp_kdl_kinematics(c.kdl, c.in[i].q, c.twist[i].data(), &k);
        g_sink = k.qd[0];
        break;
    case V_PIN_KIN:
        st = bp_pin_kinematics(c.pin, c.in[i].q, c.twist[i].data(), &k);
        g_sink = k.qd[0];
        break;
    case V_OURS_FKJ:
        st = bp_ours_fk_jacobian(c.ours, c.in[i].q, &k);
        g_sink = k.jac[5][5];
        break;
    default:
        st = bp_pin_fk_jacobian(c.pin, c.in[i].q, &k);
        g_sink = k.jac[5][5];
        break;
    }
    if (st != 0) {
        bench_fail("a call failed while timing");
    }
}

static double bench_percentile(const std::vector<uint32_t> &s, double q)
{
    const size_t rank = std::max<size_t>(1, (size_t)std::ceil(q / 100.0 * (double)s.size()));
    return s[rank - 1];
}

static int bench_time(bench_ctx &c, const char *out_path)
{
    std::vector<uint32_t> ns[V_COUNT];
    std::vector<double> round_median[V_COUNT];
    std::vector<uint32_t> clk(1001);
    for (auto &x : clk) {
        const uint64_t t0 = bench_now_ns();
        x = (uint32_t)(bench_now_ns() - t0);
    }
    std::sort(clk.begin(), clk.end());
    for (int v = 0; v < V_COUNT; ++v) {  // warm-up
        for (unsigned i = 0; i < c.n; ++i) {
            bench_call(c, v, i);
        }
    }
    for (int r = 0; r < ROUNDS; ++r) {
        for (int v = 0; v < V_COUNT; ++v) {
            std::vector<uint32_t> one(CALLS);
            for (int j = 0; j < CALLS; ++j) {
                const unsigned i = (unsigned)(r * 37 + j) % c.n;
                const uint64_t t0 = bench_now_ns();
                bench_call(c, v, i);
                one[j] = (uint32_t)(bench_now_ns() - t0);
            }
            ns[v].insert(ns[v].end(), one.begin(), one.end());
            std::nth_element(one.begin(), one.begin() + CALLS / 2, one.end());
            round_median[v].push_back(one[CALLS / 2]);
        }
    }
    FILE *f = std::fopen(out_path, "w");
    if (f == nullptr) {
        bench_fail("cannot write the timing result");
    }
    std::fprintf(f, "{\n  \"rounds\": %d,\n  \"calls_per_round\": %d,\n  \"inputs\": %u,\n  \"clock_overhead_ns\": %u,\n",
                 ROUNDS, CALLS, c.n, clk[500]);
    std::fprintf(f, "  \"variants\": {\n");
    for (int v = 0; v < V_COUNT; ++v) {
        std::sort(ns[v].begin(), ns[v].end());
        std::sort(round_median[v].begin(), round_median[v].end());
        const double med = bench_percentile(ns[v], 50.0), p99 = bench_percentile(ns[v], 99.0);
        std::fprintf(f, "    \"%s\": {\"median_ns\": %.1f, \"p99_ns\": %.1f, \"min_ns\": %u, \"max_ns\": %u, \"calls\": %zu, "
                        "\"round_median_range_ns\": [%.1f, %.1f]}%s\n",
                     variant_name[v], med, p99, ns[v].front(), ns[v].back(), ns[v].size(), round_median[v].front(),
                     round_median[v].back(), v + 1 < V_COUNT ? "," : "");
        std::printf("bench_peers time: %-18s median %8.1f ns  p99 %8.1f ns  (%zu calls)\n", variant_name[v], med, p99,
                    ns[v].size());
    }
    std::fprintf(f, "  }\n}\n");
    std::fclose(f);
    return 0;
}

// ---- count ----------------------------------------------------------------

static int bench_count(bench_ctx &c)
{
    char label[96];
    const unsigned stride = std::max(1u, c.n / COUNT_INPUTS);
    std::printf("# count_inputs %d\n", COUNT_INPUTS);
    for (int v = 0; v < V_COUNT; ++v) {
        for (int w = 0; w < 2; ++w) {  // warm-up dumps of this call site (not used)
            std::snprintf(label, sizeof label, "SCB %s %d warm", variant_name[v], w);
            CALLGRIND_ZERO_STATS;
            bench_call(c, v, (unsigned)w);
            CALLGRIND_DUMP_STATS_AT(label);
        }
        for (int j = 0; j < COUNT_INPUTS; ++j) {
            const unsigned i = ((unsigned)j * stride) % c.n;
            std::snprintf(label, sizeof label, "SCB %s %u", variant_name[v], i);
            CALLGRIND_ZERO_STATS;
            bench_call(c, v, i);
            CALLGRIND_DUMP_STATS_AT(label);
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 3 || (std::strcmp(argv[1], "count") != 0 && argc != 4)) {
        std::fprintf(stderr, "usage: bench_peers check|time INPUTS OUT.json | bench_peers count INPUTS\n");
        return 2;
    }
    if (!bp_ours_real_is_double()) {
        bench_fail("the core is not the double build");
    }
    bench_ctx c;
    bench_setup(c, argv[2]);
    int rc;
    if (std::strcmp(argv[1], "check") == 0) {
        rc = bench_check(c, argv[3]);
    } else if (std::strcmp(argv[1], "time") == 0) {
        rc = bench_time(c, argv[3]);
    } else if (std::strcmp(argv[1], "count") == 0) {
        rc = bench_count(c);
    } else {
        bench_fail("unknown mode");
        rc = 2;
    }
    bp_pin_destroy(c.pin);
    bp_kdl_destroy(c.kdl);
    bp_eigen_destroy(c.eig);
    bp_ours_destroy(c.ours);
    std::free(c.in);
    return rc;
}
