/* Counters of the fuzz targets (fuzz_stats.h). */
#include "fuzz_stats.h"

void fz_table_mask(fz_table *t, unsigned long mask)
{
    unsigned i;
    for (i = 0; i < t->n && i < FZ_TABLE_MAX; ++i) {
        if (mask & (1ul << i)) {
            ++t->counts[i];
        }
    }
}

void fz_table_hit(fz_table *t, unsigned i)
{
    if (i < t->n && i < FZ_TABLE_MAX) {
        ++t->counts[i];
    }
}

void fz_ratio(fz_ratios *r, unsigned k, double ratio)
{
    if (k < FZ_RATIO_MAX && ratio > r->max[k]) {
        r->max[k] = ratio;
    }
}

void fz_table_print(FILE *f, const char *target, const fz_table *t)
{
    unsigned i, reached = 0, named = 0;
    const char *sep = "";
    for (i = 0; i < t->n && i < FZ_TABLE_MAX; ++i) {
        if (t->name(i) != NULL) {
            ++named;
            reached += t->counts[i] > 0u ? 1u : 0u;
        }
    }
    fprintf(f, "%s: %s reached %u of %u:", target, t->title, reached, named);
    for (i = 0; i < t->n && i < FZ_TABLE_MAX; ++i) {
        if (t->name(i) != NULL && t->counts[i] > 0u) {
            fprintf(f, "%s %s %llu", sep, t->name(i), t->counts[i]);
            sep = ",";
        }
    }
    if (reached < named) {
        fprintf(f, "; never:");
        sep = "";
        for (i = 0; i < t->n && i < FZ_TABLE_MAX; ++i) {
            if (t->name(i) != NULL && t->counts[i] == 0u) {
                fprintf(f, "%s %s", sep, t->name(i));
                sep = ",";
            }
        }
    }
    fprintf(f, "\n");
}

void fz_ratios_print(FILE *f, const char *target, const fz_ratios *r)
{
    unsigned k;
    const char *sep = ":";
    for (k = 0; k < FZ_RATIO_MAX; ++k) {
        if (r->name[k] != NULL) {
            if (*sep == ':') {
                fprintf(f, "%s: largest value / cap", target);
            }
            fprintf(f, "%s %s %.6f", sep, r->name[k], r->max[k]);
            sep = ",";
        }
    }
    if (*sep == ',') {
        fprintf(f, "\n");
    }
}
