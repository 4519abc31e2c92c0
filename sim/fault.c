/* Deterministic CAN frame fault injection (see fault.h). */
#include "fault.h"

#include <string.h>

void sim_fault_init(sim_fault *f, const sim_fault_config *cfg)
{
    memset(f, 0, sizeof *f);
    f->cfg = *cfg;
    sim_prng_seed(&f->prng, cfg->seed);
}

int sim_fault_active(const sim_fault *f)
{
    return f->cfg.drop_rate > 0.0 || f->cfg.delay_rate > 0.0 || f->cfg.duplicate_rate > 0.0 ||
           f->cfg.corrupt_rate > 0.0;
}

/* Non-zero when the faults apply to frame `fr` offered at `step`. */
static int targeted(const sim_fault_config *c, const sc_can_frame *fr, uint64_t step)
{
    unsigned k;
    if (step < c->from_step || (c->until_step > 0u && step >= c->until_step)) {
        return 0;
    }
    if (c->id_count == 0u) {
        return 1;
    }
    for (k = 0; k < c->id_count && k < SIM_FAULT_MAX_IDS; ++k) {
        if (c->ids[k] == fr->id) {
            return 1;
        }
    }
    return 0;
}

unsigned sim_fault_apply(sim_fault *f, const sc_can_frame *in, uint64_t step, sc_can_frame out[2])
{
    sc_can_frame fr = *in;
    f->count.seen++;
    if (!targeted(&f->cfg, &fr, step)) {
        out[0] = fr;
        return 1;
    }
    if (sim_prng_chance(&f->prng, f->cfg.drop_rate)) {
        f->count.dropped++;
        return 0;
    }
    if (fr.len > 0u && sim_prng_chance(&f->prng, f->cfg.corrupt_rate)) {
        const uint64_t bit = sim_prng_u64(&f->prng) % (uint64_t)(8u * fr.len);
        fr.data[bit / 8u] ^= (uint8_t)(1u << (unsigned)(bit % 8u));
        f->count.corrupted++;
    }
    if (f->cfg.delay_steps > 0u && sim_prng_chance(&f->prng, f->cfg.delay_rate)) {
        if (f->queued < SIM_FAULT_QUEUE) {
            f->queue[f->queued] = fr;
            f->due[f->queued] = step + f->cfg.delay_steps;
            f->queued++;
            f->count.delayed++;
            return 0;
        }
        f->count.queue_full++;
    }
    out[0] = fr;
    if (sim_prng_chance(&f->prng, f->cfg.duplicate_rate)) {
        out[1] = fr;
        f->count.duplicated++;
        return 2;
    }
    return 1;
}

int sim_fault_release(sim_fault *f, uint64_t step, sc_can_frame *out)
{
    unsigned i;
    for (i = 0; i < f->queued; ++i) {
        if (f->due[i] <= step) {
            *out = f->queue[i];
            memmove(&f->queue[i], &f->queue[i + 1u], (f->queued - i - 1u) * sizeof f->queue[0]);
            memmove(&f->due[i], &f->due[i + 1u], (f->queued - i - 1u) * sizeof f->due[0]);
            f->queued--;
            return 1;
        }
    }
    return 0;
}
