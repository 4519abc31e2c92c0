/*
 * Writes the seed corpus of the controller's fuzz target (format:
 * fuzz_ctrl.h) into the directory given: a plate-free approach into the
 * V-groove with a slide, the same with sensor faults, a three-slot task,
 * local and distance motion specifications, raw/sealed frame noise, and one
 * seed per plant fault (FZ_DISTURB). Each starts with FZ_PARAMS: short
 * timings and a 5 ms period, so that a task fits in FZ_MAX_STEPS steps.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_ctrl.h"

static unsigned char buf[65536];
static size_t len;

static void put(unsigned char b)
{
    if (len < sizeof buf) {
        buf[len++] = b;
    }
}

static void task(unsigned char t, unsigned char a, unsigned char b, unsigned char c, unsigned char d)
{
    put(FZ_TASK);
    put(t);
    put(a);
    put(b);
    put(c);
    put(d);
}

static void plant_n(unsigned n, unsigned char faults)
{
    while (n > 0u) {
        const unsigned k = n > 64u ? 64u : n;
        unsigned i;
        put(FZ_REPEAT);
        put((unsigned char)(k - 1u));
        put(FZ_PLANT);
        put(faults);
        for (i = 0; i < 6u; ++i) {
            put((unsigned char)(i * 7u));
        }
        n -= k;
    }
}

/* FZ_PARAMS: tare 4, contact on 2 and lost 4 cycles, tracking 10, stale 2,
 * lockstep, one CRC and one counter error tolerated, 20 rad/s^2, the
 * default caps, re-approach 2 mm, period 5 ms, the default task timeout
 * (fuzz_ctrl.c, setup_params()); with bit 5 of the last operand set
 * (PARAMS_TASK_TIMEOUT) the short task timeout, FZ_TASK_TIMEOUT_CYCLES */
#define PARAMS_DEFAULT 0x90u
#define PARAMS_TASK_TIMEOUT 0xB0u
static void params_d(unsigned char d)
{
    put(FZ_PARAMS);
    put(0x6Bu);
    put(0x6Au);
    put(0x25u);
    put(d);
}

static void params(void)
{
    params_d(PARAMS_DEFAULT);
}

/* FZ_PARAMS, a two-slot TASK_CONFIG (operands a, c, d), slot 0 on plane 1
 * and slot 1 on plane `plane1`, all from the parameter byte `d` */
static void two_slot_task(unsigned char d, unsigned char a, unsigned char c, unsigned char cd, unsigned char plane1)
{
    params_d(d);
    task(FZ_T_CONFIG, a, 0x00u, c, cd);
    task(FZ_T_NORMAL, 0u, 0u, 1u, 0u);
    task(FZ_T_NORMAL, 1u, 1u, plane1, 0u);
}

static void disturb(unsigned char f, unsigned char d)
{
    put(FZ_DISTURB);
    put(f);
    put(d);
}

/* ARM, the tare (the plate rises 4 mm: the approach is short), START */
static void arm_start(void)
{
    task(FZ_T_CMD, 1u, 0u, 0u, 0u);
    plant_n(4u, FZ_PF_PLANE_UP);
    plant_n(2u, 0u);
    task(FZ_T_CMD, 2u, 0u, 0u, 0u);
}

/* approach speed 0.002 + 0.0015 x 6 m/s, travel_max 41 mm, force_max 50 N */
static void groove_task(unsigned char motion_mode)
{
    two_slot_task(PARAMS_DEFAULT, 2u | (40u << 2), (unsigned char)(motion_mode | (6u << 2)), 40u << 2, 2u);
    task(FZ_T_FORCE, 25u, 25u, 0u, 0u);
    arm_start();
}

static void save(const char *dir, const char *name)
{
    char path[1024];
    FILE *f;
    (void)snprintf(path, sizeof path, "%s/%s", dir, name);
    f = fopen(path, "wb");
    if (f == NULL || fwrite(buf, 1u, len, f) != len) {
        perror(path);
        exit(1);
    }
    fclose(f);
    len = 0;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: fuzz_seed_gen DIR\n");
        return 1;
    }
    /* V-groove: approach, press, slide (mode 0), stop and retract */
    groove_task(0u);
    plant_n(50u, 0u);
    task(FZ_T_MOTION, 0u, 0u, 0x0Fu, 100u);
    plant_n(30u, 0u);
    task(FZ_T_CMD, 3u, 0u, 0u, 0u); /* STOP */
    plant_n(30u, 0u);
    save(argv[1], "groove_slide");

    /* the same with sensor-stream faults on the way, then RESET and again */
    groove_task(0u);
    plant_n(40u, 0u);
    plant_n(3u, FZ_PF_DROP_FT);
    plant_n(1u, FZ_PF_SKIP);
    plant_n(10u, 0u);
    task(FZ_T_CMD, 5u, 0u, 0u, 0u); /* RESET */
    plant_n(10u, FZ_PF_CORRUPT);
    task(FZ_T_CMD, 5u, 0u, 0u, 0u);
    plant_n(10u, FZ_PF_PLANE_UP);
    plant_n(10u, FZ_PF_STEP_MISMATCH);
    save(argv[1], "groove_faults");

    /* a one-segment program: 5 N / 1.2 N held on both slots; its first
     * condition (CYCLES 20 -> FAULT) latches CONDITION after contact */
    two_slot_task(PARAMS_DEFAULT, 2u | (40u << 2), (unsigned char)(0u | (6u << 2)), 40u << 2, 2u);
    task(FZ_T_SEGMENT, 0u, 3u, 25u, 132u);
    task(FZ_T_CMD, 0x80u, 1u, 0u, 0u); /* PROGRAM 1 */
    arm_start();
    plant_n(80u, 0u);
    save(argv[1], "groove_program");

    /* local set-points and distance targets */
    groove_task(1u);
    plant_n(50u, 0u);
    task(FZ_T_MOTION, 1u, 0u, 0x08u, 20u); /* slot 0: vx */
    plant_n(20u, 0u);
    task(FZ_T_MOTION, 2u, 0u, 0x08u, 60u);
    plant_n(20u, 0u);
    plant_n(10u, FZ_PF_PLANE_DOWN);
    plant_n(20u, 0u);
    save(argv[1], "groove_local_distances");

    /* one contact, then three slots (the third tip never touches: travel limit) */
    params();
    task(FZ_T_CONFIG, 1u, 0u, 20u << 2, 10u << 2);
    task(FZ_T_NORMAL, 0u, 0u, 1u, 0u);
    arm_start();
    plant_n(40u, 0u);
    task(FZ_T_CMD, 4u, 0u, 0u, 0u); /* ABORT */
    plant_n(3u, 0u);
    task(FZ_T_CMD, 5u, 0u, 0u, 0u);
    task(FZ_T_CONFIG, 3u, 1u, 20u << 2, 10u << 2);
    task(FZ_T_NORMAL, 0u, 0u, 1u, 0u);
    task(FZ_T_NORMAL, 1u, 1u, 2u, 0u);
    task(FZ_T_NORMAL, 2u, 2u, 0u, 0u);
    arm_start();
    plant_n(60u, 0u);
    save(argv[1], "one_and_three");

    /* the plant's faults, one seed each: in contact (or approaching), then
     * the disturbance (fuzz_ctrl.h, FZ_DISTURB) */
    {
        static const struct {
            const char *name;
            unsigned char f, d;
            unsigned before, after;
        } cases[] = {
            {"plant_at_limit", FZ_D_AT_LIMIT, 0u, 25u, 30u},
            {"plant_watchdog", FZ_D_WATCHDOG, 0u, 25u, 30u},
            {"plant_sensor_fault", FZ_D_SENSOR_FAULT, 0u, 25u, 30u},
            {"plant_saturated", FZ_D_SATURATED, 0u, 25u, 30u},
            {"plant_stuck", FZ_D_STUCK, 0u, 5u, 60u},
            {"plant_drift", FZ_D_DRIFT, (unsigned char)(31u << 3), 25u, 30u},
            {"plant_plane_drop", FZ_D_PLANE_DROP, 0u, 25u, 90u},
            {"plant_joint_jump", FZ_D_JOINT_JUMP, (unsigned char)(2u | (15u << 3)), 25u, 30u},
        };
        unsigned k;
        for (k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
            groove_task(0u);
            plant_n(cases[k].before, 0u);
            disturb(cases[k].f, cases[k].d);
            plant_n(cases[k].after, 0u);
            save(argv[1], cases[k].name);
        }
        /* degenerate geometry: both slots given the same plane */
        two_slot_task(PARAMS_DEFAULT, 2u | (40u << 2), 6u << 2, 40u << 2, 1u);
        arm_start();
        plant_n(80u, 0u);
        save(argv[1], "same_plane");
        /* travel limit: approaching away from the plate (+z) */
        two_slot_task(PARAMS_DEFAULT, 2u, 20u << 2, (unsigned char)(1u | (2u << 2)), 2u);
        arm_start();
        plant_n(60u, 0u);
        save(argv[1], "travel_limit");
        /* task timeout: the approach goes on with no TASK_* frame for longer
         * than the short timeout */
        two_slot_task(PARAMS_TASK_TIMEOUT, 2u | (40u << 2), 6u << 2, 40u << 2, 2u);
        arm_start();
        plant_n(80u, 0u);
        save(argv[1], "task_timeout");
    }

    /* noise: raw, sealed and error frames between steps */
    {
        unsigned i;
        for (i = 0; i < 64u; ++i) {
            put(FZ_RAW);
            put((unsigned char)(i * 16u));
            put((unsigned char)(i % 8u));
            put((unsigned char)(i % 16u));
            put(1u);
            {
                static const unsigned char lens[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
                unsigned j;
                for (j = 0; j < lens[i % 16u]; ++j) {
                    put((unsigned char)(i + j));
                }
            }
            put(FZ_SEALED);
            put((unsigned char)i);
            {
                unsigned j;
                for (j = 0; j < 64u; ++j) {
                    put((unsigned char)(j * i));
                }
            }
            put(FZ_STEP);
            put((unsigned char)i);
        }
        put(FZ_ERRFRM);
        put(0x40u);
        put(FZ_STEP);
        put(0u);
        put(FZ_BUS);
        put(28u);
        save(argv[1], "noise");
    }
    return 0;
}
