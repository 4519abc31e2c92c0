/* The sensor model, the PRNG and the fault injector, from first principles. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>

#include <cmocka.h>

#include "fault.h"
#include "prng.h"
#include "sensor.h"
#include "simmath.h"

static void test_prng_deterministic_and_gaussian(void **state)
{
    sim_prng a, b;
    double sum = 0.0, sum2 = 0.0;
    unsigned i, n = 200000u;
    (void)state;
    sim_prng_seed(&a, 123u);
    sim_prng_seed(&b, 123u);
    for (i = 0; i < 1000u; ++i) {
        assert_true(sim_prng_u64(&a) == sim_prng_u64(&b));
    }
    sim_prng_seed(&b, 124u);
    assert_true(sim_prng_u64(&a) != sim_prng_u64(&b));
    for (i = 0; i < n; ++i) {
        const double x = sim_prng_gauss(&a);
        sum += x;
        sum2 += x * x;
    }
    /* mean 0 and variance 1 within 5 standard errors */
    assert_true(fabs(sum / n) < 5.0 / sqrt((double)n));
    assert_true(fabs(sum2 / n - 1.0) < 5.0 * sqrt(2.0 / n));
    for (i = 0; i < 1000u; ++i) {
        const double u = sim_prng_uniform(&a);
        assert_true(u >= 0.0 && u < 1.0);
    }
}

/* Noise-free: a step input gives y_n = 1 - (1 - alpha)^n after priming at
 * 0, with alpha = 1 - exp(-2 pi f_c h); the bias is added after the filter;
 * saturation clamps and flags. */
static void test_filter_bias_saturation(void **state)
{
    sim_sensor_config cfg;
    sim_sensor s;
    const double zero[6] = {0, 0, 0, 0, 0, 0}, one[6] = {1, 1, 1, 0.1, 0.1, 0.1};
    double out[6];
    const double h = 0.001, fc = 50.0, alpha = 1.0 - exp(-2.0 * SC_PI * fc * h);
    unsigned n;
    (void)state;
    memset(&cfg, 0, sizeof cfg);
    cfg.filter_hz = fc;
    cfg.bias[2] = 0.5;
    cfg.range_force_n = 10.0;
    cfg.range_torque_nm = 1.0;
    sim_sensor_init(&s, &cfg, h);
    assert_int_equal(sim_sensor_sample(&s, zero, out), 0);
    assert_true(out[2] == 0.5 && out[0] == 0.0);
    for (n = 1; n <= 20u; ++n) {
        assert_int_equal(sim_sensor_sample(&s, one, out), 0);
        assert_true(fabs(out[0] - (1.0 - pow(1.0 - alpha, (double)n))) < 1e-12);
        assert_true(fabs(out[2] - 0.5 - (1.0 - pow(1.0 - alpha, (double)n))) < 1e-12);
        assert_true(fabs(out[3] - 0.1 * (1.0 - pow(1.0 - alpha, (double)n))) < 1e-12);
    }
    {
        const double big[6] = {100, -100, 0, 0, 0, 5};
        sim_sensor_init(&s, &cfg, h);
        assert_int_equal(sim_sensor_sample(&s, big, out), 1);
        assert_true(out[0] == 10.0 && out[1] == -10.0 && out[5] == 1.0);
    }
}

/* A bias ramp: sample n (from 0) carries bias + ramp n h on top of the
 * filtered truth, on every channel it is set for. */
static void test_bias_ramp(void **state)
{
    sim_sensor_config cfg;
    sim_sensor s;
    const double truth[6] = {1, 2, 3, 0.1, 0.2, 0.3};
    double out[6];
    const double h = 0.002;
    unsigned n, i;
    (void)state;
    memset(&cfg, 0, sizeof cfg);
    cfg.bias[0] = 0.5;
    cfg.bias_ramp[0] = 0.05;
    cfg.bias_ramp[2] = -0.2;
    cfg.bias_ramp[4] = 0.01;
    cfg.range_force_n = 1000.0;
    cfg.range_torque_nm = 100.0;
    sim_sensor_init(&s, &cfg, h);
    for (n = 0; n < 5000u; ++n) {
        (void)sim_sensor_sample(&s, truth, out);
        for (i = 0; i < 6u; ++i) {
            const double want = truth[i] + cfg.bias[i] + cfg.bias_ramp[i] * (double)n * h;
            assert_true(fabs(out[i] - want) < 1e-12);
        }
    }
    /* after 10 s: 0.5 N drift on fx, -2 N on fz; a new init restarts the clock */
    assert_true(fabs(out[2] - (3.0 - 0.2 * 4999.0 * h)) < 1e-12);
    sim_sensor_init(&s, &cfg, h);
    (void)sim_sensor_sample(&s, truth, out);
    assert_true(fabs(out[2] - 3.0) < 1e-12);
}

/* Noise has the configured standard deviation and the same seed repeats it. */
static void test_noise(void **state)
{
    sim_sensor_config cfg;
    sim_sensor s, t;
    const double truth[6] = {1, 2, 3, 0.1, 0.2, 0.3};
    double out[6], out2[6], sum2f = 0.0, sum2m = 0.0;
    unsigned n, i, N = 50000u;
    (void)state;
    memset(&cfg, 0, sizeof cfg);
    cfg.noise_force_n = 0.2;
    cfg.noise_torque_nm = 0.01;
    cfg.range_force_n = 1000.0;
    cfg.range_torque_nm = 100.0;
    cfg.seed = 9u;
    sim_sensor_init(&s, &cfg, 0.001);
    sim_sensor_init(&t, &cfg, 0.001);
    for (n = 0; n < N; ++n) {
        (void)sim_sensor_sample(&s, truth, out);
        (void)sim_sensor_sample(&t, truth, out2);
        assert_memory_equal(out, out2, sizeof out);
        for (i = 0; i < 3u; ++i) {
            sum2f += (out[i] - truth[i]) * (out[i] - truth[i]);
            sum2m += (out[i + 3u] - truth[i + 3u]) * (out[i + 3u] - truth[i + 3u]);
        }
    }
    assert_true(fabs(sqrt(sum2f / (3.0 * N)) / 0.2 - 1.0) < 0.02);
    assert_true(fabs(sqrt(sum2m / (3.0 * N)) / 0.01 - 1.0) < 0.02);
}

/* Fault injector: rates are honoured, a corrupted frame differs in exactly
 * one bit, delayed frames come back after k steps in order. */
static void test_fault_injector(void **state)
{
    sim_fault_config cfg;
    sim_fault f;
    sc_can_frame in, out[2], rel;
    unsigned n, got = 0, dup = 0, N = 20000u;
    (void)state;
    memset(&in, 0, sizeof in);
    in.id = 0x100;
    in.len = 48;
    in.flags = SC_CAN_FLAG_FD | SC_CAN_FLAG_BRS;
    memset(&cfg, 0, sizeof cfg);
    cfg.drop_rate = 0.1;
    cfg.duplicate_rate = 0.2;
    cfg.seed = 3u;
    sim_fault_init(&f, &cfg);
    for (n = 0; n < N; ++n) {
        const unsigned k = sim_fault_apply(&f, &in, n, out);
        got += k;
        dup += k == 2u;
    }
    assert_true(fabs((double)f.count.dropped / N - 0.1) < 0.01);
    assert_true(fabs((double)dup / (N - f.count.dropped) - 0.2) < 0.015);
    assert_int_equal(got, N - f.count.dropped + f.count.duplicated);

    memset(&cfg, 0, sizeof cfg);
    cfg.corrupt_rate = 1.0;
    sim_fault_init(&f, &cfg);
    for (n = 0; n < 100u; ++n) {
        unsigned bits = 0, b;
        assert_int_equal(sim_fault_apply(&f, &in, n, out), 1);
        for (b = 0; b < in.len; ++b) {
            unsigned x = (unsigned)(out[0].data[b] ^ in.data[b]);
            while (x != 0u) {
                bits += x & 1u;
                x >>= 1;
            }
        }
        assert_int_equal(bits, 1);
    }

    memset(&cfg, 0, sizeof cfg);
    cfg.delay_rate = 1.0;
    cfg.delay_steps = 3u;
    sim_fault_init(&f, &cfg);
    for (n = 0; n < 10u; ++n) {
        in.data[0] = (uint8_t)n;
        assert_int_equal(sim_fault_apply(&f, &in, n, out), 0);
        if (n >= 3u) {
            assert_int_equal(sim_fault_release(&f, n, &rel), 1);
            assert_int_equal(rel.data[0], n - 3u);
        }
        assert_int_equal(sim_fault_release(&f, n, &rel), 0);
    }
}

/* Window and ID filter: a dead F/T sensor (drop 1, ID 0x110, from step 50
 * until 80) loses exactly its frames in the window, other IDs pass, and the
 * decisions on targeted frames are the same PRNG stream as without a filter. */
static void test_fault_window_and_ids(void **state)
{
    sim_fault_config cfg;
    sim_fault f, g;
    sc_can_frame ft, js, out[2];
    unsigned n, ft_got = 0, js_got = 0;
    (void)state;
    memset(&ft, 0, sizeof ft);
    memset(&js, 0, sizeof js);
    ft.id = 0x110;
    js.id = 0x100;
    ft.len = js.len = 8u;
    memset(&cfg, 0, sizeof cfg);
    cfg.drop_rate = 1.0;
    cfg.from_step = 50u;
    cfg.until_step = 80u;
    cfg.ids[0] = 0x7FF;
    cfg.ids[1] = 0x110;
    cfg.id_count = 2u;
    sim_fault_init(&f, &cfg);
    for (n = 0; n < 100u; ++n) {
        const unsigned k = sim_fault_apply(&f, &ft, n, out);
        assert_int_equal(k, (n >= 50u && n < 80u) ? 0u : 1u);
        ft_got += k;
        js_got += sim_fault_apply(&f, &js, n, out);
        assert_int_equal(out[0].id, 0x100);
    }
    assert_int_equal(ft_got, 70u);
    assert_int_equal(js_got, 100u);
    assert_int_equal(f.count.dropped, 30u);

    /* a filtered stream draws only for targeted frames: same decisions */
    memset(&cfg, 0, sizeof cfg);
    cfg.drop_rate = 0.5;
    cfg.seed = 7u;
    sim_fault_init(&g, &cfg);
    cfg.ids[0] = 0x110;
    cfg.id_count = 1u;
    sim_fault_init(&f, &cfg);
    for (n = 0; n < 200u; ++n) {
        const unsigned a = sim_fault_apply(&f, &ft, n, out);
        assert_int_equal(sim_fault_apply(&f, &js, n, out), 1u);
        assert_int_equal(a, sim_fault_apply(&g, &ft, n, out));
    }
    /* an empty window (until 0 = no end) from step 0 targets every frame */
    memset(&cfg, 0, sizeof cfg);
    cfg.drop_rate = 1.0;
    sim_fault_init(&f, &cfg);
    assert_int_equal(sim_fault_apply(&f, &js, 0u, out), 0u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_prng_deterministic_and_gaussian),
        cmocka_unit_test(test_filter_bias_saturation),
        cmocka_unit_test(test_bias_ramp),
        cmocka_unit_test(test_noise),
        cmocka_unit_test(test_fault_injector),
        cmocka_unit_test(test_fault_window_and_ids),
    };
    return cmocka_run_group_tests_name("sim_sensor", tests, NULL, NULL);
}
