/* F/T sensor model (see sensor.h). */
#include "sensor.h"

#include <math.h>

#include "simmath.h"

void sim_sensor_init(sim_sensor *s, const sim_sensor_config *cfg, double step_s)
{
    int i;
    s->cfg = *cfg;
    sim_prng_seed(&s->prng, cfg->seed);
    s->alpha = cfg->filter_hz > 0.0 ? 1.0 - exp(-2.0 * SC_PI * cfg->filter_hz * step_s) : 1.0;
    for (i = 0; i < 6; ++i) {
        s->y[i] = 0.0;
    }
    s->primed = 0;
    s->step_s = step_s;
    s->samples = 0;
}

uint8_t sim_sensor_sample(sim_sensor *s, const double truth[6], double out[6])
{
    uint8_t status = 0;
    const double t = (double)s->samples * s->step_s;
    int i;
    for (i = 0; i < 6; ++i) {
        const double sd = i < 3 ? s->cfg.noise_force_n : s->cfg.noise_torque_nm;
        const double range = i < 3 ? s->cfg.range_force_n : s->cfg.range_torque_nm;
        double x = truth[i];
        if (sd > 0.0) {
            x += sd * sim_prng_gauss(&s->prng);
        }
        if (!s->primed) {
            s->y[i] = x;
        } else {
            s->y[i] += s->alpha * (x - s->y[i]);
        }
        x = s->y[i] + s->cfg.bias[i] + s->cfg.bias_ramp[i] * t;
        if (x > range) {
            x = range;
            status |= 1u;
        } else if (x < -range) {
            x = -range;
            status |= 1u;
        }
        out[i] = x;
    }
    s->primed = 1;
    ++s->samples;
    return status;
}
