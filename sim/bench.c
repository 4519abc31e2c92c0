/* seamctl-sim-bench: lockstep speed of every scene (simulated seconds per
 * wall-clock second), through the in-process loopback port with a scripted
 * controller that approaches along the scene's approach direction and then
 * holds the contact force (about 10 N). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "seamctl/kinematics.h"
#include "seamctl/port_loopback.h"
#include "seamctl/keyfile.h"
#include "seamctl/proc.h"
#include "bus.h"
#include "ik.h"
#include "scene.h"
#include "script.h"
#include "world.h"

typedef struct {
    const sc_arm *arm;
    const sim_scene *scene;
    const sim_world *world;
    double speed_mps;
} approach_ctx;

static int policy(void *vctx, const sc_proto_joint_state *js, const sc_proto_ft_sensor *ft, double qd[6],
                  uint8_t *mode)
{
    approach_ctx *c = vctx;
    const sim_state *s = sim_world_state(c->world);
    double q[6], v[3], force = 0.0;
    unsigned i;
    (void)ft;
    for (i = 0; i < 6u; ++i) {
        q[i] = js->q_rad[i];
    }
    for (i = 0; i < s->vertex_count; ++i) {
        force += s->vertex[i].force_n;
    }
    /* a crude force loop on the true contact force: ~10 N per expected contact */
    {
        const double target = 10.0 * (double)(c->scene->expect_count > 0u ? c->scene->expect_count : 1u);
        double speed = c->speed_mps * (1.0 - force / target);
        if (speed < -c->speed_mps) {
            speed = -c->speed_mps;
        }
        for (i = 0; i < 3u; ++i) {
            v[i] = speed * c->scene->approach[i];
        }
    }
    {
        const double w0[3] = {0.0, 0.0, 0.0};
        (void)sim_ik_rates(c->arm, q, c->scene->tool.tcp.origin, w0, v, qd);
    }
    *mode = SC_JOINT_MODE_VELOCITY;
    return 0;
}

static double wall_s(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    static sim_scene scene;
    static sc_loopback lb;
    const char *json = NULL;
    FILE *jf = NULL;
    int i, first = 1, rc = 0;
    unsigned steps = 5000u;
    for (i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--json") == 0 && i + 1 < argc) {
            json = argv[++i];
        } else if (strcmp(argv[i], "--steps") == 0 && i + 1 < argc) {
            uint64_t n = 0;
            if (sc_proc_opt_u64("seamctl-sim-bench", argv[i], argv[i + 1], 0u, 1u, 100000000u, &n) != SC_EXIT_OK) {
                return SC_EXIT_USAGE;
            }
            steps = (unsigned)n;
            ++i;
        } else if (argv[i][0] == '-') {
            fprintf(stderr, "usage: seamctl-sim-bench [--steps N] [--json FILE] SCENE...\n");
            return 2;
        }
    }
    if (json != NULL) {
        jf = fopen(json, "w");
        if (jf == NULL) {
            perror(json);
            return 1;
        }
        fprintf(jf, "{\"benchmark\": \"seamctl-sim lockstep\", \"steps\": %u, \"scenes\": [", steps);
    }
    printf("%-14s %8s %10s %12s %10s %9s\n", "scene", "steps", "wall_s", "sim_s/wall_s", "us/step", "contacts");
    for (i = 1; i < argc; ++i) {
        char msg[1024];
        sim_world *world;
        sc_can_port ctrl, arm;
        sim_bus bus;
        sim_bus_config cfg;
        sim_script script;
        approach_ctx ctx;
        double t0, t1, ratio;
        unsigned n, made;
        if (argv[i][0] == '-') {
            if (strcmp(argv[i], "--json") == 0 || strcmp(argv[i], "--steps") == 0) {
                ++i;
            }
            continue;
        }
        if (sim_scene_load(&scene, argv[i], msg, sizeof msg) != SC_OK ||
            sim_world_create(&scene, &world, msg, sizeof msg) != SC_OK) {
            fprintf(stderr, "seamctl-sim-bench: %s\n", msg);
            rc = 1;
            continue;
        }
        (void)sc_loopback_init(&lb, &ctrl, &arm);
        sim_bus_config_default(&cfg);
        /* a fresh drive key for this run: the drives check every command as on the bus */
        if (sc_key_random(cfg.drive_key, sizeof cfg.drive_key) != SC_OK || sc_key_epoch(&cfg.epoch) != SC_OK) {
            fprintf(stderr, "seamctl-sim-bench: no random key: getrandom failed\n");
            sim_world_destroy(world);
            return 1;
        }
        cfg.has_key = 1;
        sim_bus_init(&bus, world, &arm, &cfg, NULL);
        ctx.arm = sim_world_arm(world);
        ctx.scene = &scene;
        ctx.world = world;
        ctx.speed_mps = 0.01;
        sim_script_init(&script, &ctrl, policy, &ctx);
        sim_script_set_key(&script, cfg.drive_key);
        t0 = wall_s();
        for (n = 0; n < steps; ++n) {
            (void)sim_bus_publish(&bus);
            (void)sim_script_respond(&script);
            (void)sim_bus_wait_command(&bus, 0u);
            sim_bus_advance(&bus);
        }
        t1 = wall_s();
        ratio = (double)steps * scene.step_s / (t1 - t0);
        {
            const sim_state *s = sim_world_state(world);
            unsigned v;
            made = 0;
            for (v = 0; v < s->vertex_count; ++v) {
                made += s->vertex[v].contact ? 1u : 0u;
            }
        }
        printf("%-14s %8u %10.3f %12.1f %10.2f %5u of %u\n", scene.name, steps, t1 - t0, ratio, 1e6 * (t1 - t0) / steps,
               made, scene.expect_count);
        if (jf != NULL) {
            fprintf(jf, "%s\n  {\"scene\": \"%s\", \"steps\": %u, \"wall_s\": %.6f, \"realtime_factor\": %.2f, "
                        "\"us_per_step\": %.3f, \"late\": %u, \"contacts\": %u}",
                    first ? "" : ",", scene.name, steps, t1 - t0, ratio, 1e6 * (t1 - t0) / steps, bus.count.late, made);
        }
        first = 0;
        sim_world_destroy(world);
    }
    if (jf != NULL) {
        fprintf(jf, "\n]}\n");
        fclose(jf);
    }
    return rc;
}
