/**
 * @file sensor.h
 * @brief The wrist force/torque sensor model: Gaussian noise, bias,
 *        first-order low-pass and saturation applied to the true wrench.
 *
 * measured = clamp(lowpass(true + noise) + bias + bias_ramp t), t the time of
 * the sample since sim_sensor_init() (a slowly drifting offset, as of a
 * warming gauge). The low-pass is
 * `y += alpha (x - y)` with `alpha = 1 - exp(-2 pi f_c h)` (the exact
 * discretisation of a first-order lag of corner f_c sampled every h); its
 * state starts at the first sample (no start-up transient). Noise is drawn
 * from the sensor's own PRNG (six draws per sample when a standard deviation
 * is non-zero), so a run repeats bit for bit for a given seed.
 * Wrenches are [F; M] in the sensor frame, moments about its origin.
 */
#ifndef SEAMCTL_SIM_SENSOR_H
#define SEAMCTL_SIM_SENSOR_H

#include <stdint.h>
#include "prng.h"

/** Sensor parameters (from the scene's [sensor] section). */
typedef struct {
    double noise_force_n;     /**< standard deviation of each force channel (N), >= 0 */
    double noise_torque_nm;   /**< standard deviation of each moment channel (N m), >= 0 */
    double bias[6];           /**< constant offset [F; M] added after the filter (N, N m) */
    double bias_ramp[6];      /**< its drift per second [F; M] (N/s, N m/s); 0: constant */
    double filter_hz;         /**< low-pass corner frequency (Hz); 0 = no filter */
    uint64_t seed;            /**< noise PRNG seed */
    double range_force_n;     /**< saturation of each force channel (N), > 0 */
    double range_torque_nm;   /**< saturation of each moment channel (N m), > 0 */
} sim_sensor_config;

/** Sensor state. */
typedef struct {
    sim_sensor_config cfg; /**< parameters */
    sim_prng prng;         /**< noise generator */
    double alpha;          /**< filter coefficient in (0, 1]; 1 = no filter */
    double y[6];           /**< filter state */
    int primed;            /**< 0 until the first sample */
    double step_s;         /**< sampling period (s) */
    uint64_t samples;      /**< samples taken: the drift's clock */
} sim_sensor;

/** Set up `s` for sampling period `step_s`. Cannot fail. */
void sim_sensor_init(sim_sensor *s, const sim_sensor_config *cfg, double step_s);

/**
 * One sample: `out` = the measured wrench for the true wrench `truth`.
 * Returns the FT_SENSOR status bits (bit 0: a channel saturated).
 * Cost: six Gaussian draws, ~50 flops. Cannot fail.
 */
uint8_t sim_sensor_sample(sim_sensor *s, const double truth[6], double out[6]);

#endif /* SEAMCTL_SIM_SENSOR_H */
