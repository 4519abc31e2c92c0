/* seamctl-sim: the simulated manipulator on a CAN FD bus (docs/scenes.md). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "seamctl/keyfile.h"
#include "seamctl/number.h"
#include "seamctl/port_socketcan.h"
#include "seamctl/proc.h"
#include "bus.h"
#include "scene.h"
#include "truth.h"
#include "world.h"

static int should_stop(void *ctx)
{
    (void)ctx;
    return sc_proc_stop_requested();
}

static void usage(FILE *f)
{
    fputs("usage: seamctl-sim --can IFACE --scene FILE [options]\n"
          "       seamctl-sim --scene FILE --check\n"
          "\n"
          "Plays the arm's drives (JOINT_STATE, JOINT_CMD) and the wrist F/T sensor\n"
          "(FT_SENSOR) of src/protocol/seamctl.dbc on a CAN FD interface.\n"
          "\n"
          "  --can IFACE            SocketCAN interface (e.g. vcan0)\n"
          "  --scene FILE           scene file (sim/scenes/*.scene, see docs/scenes.md)\n"
          "  --check                load the scene, solve the start pose, print it as JSON, exit\n"
          "  --keys DIR             SecOC key directory: the drives accept only JOINT_CMD frames\n"
          "                         authenticated with DIR/drive.key (seamctl keygen DIR; default\n"
          "                         $SEAMCTL_KEYS; docs/security.md)\n"
          "  --sensor-auth          send JOINT_STATE_SEC and FT_SENSOR_SEC, authenticated with\n"
          "                         DIR/sensor.key for the epoch CTRL_STATUS announces, instead of\n"
          "                         JOINT_STATE and FT_SENSOR (for a controller with sensor_auth = yes)\n"
          "  --truth FILE.jsonl     ground-truth log, one JSON line per step (never on the bus)\n"
          "  --lockstep             (default) publish step n, wait for JOINT_CMD with step n, then step\n"
          "  --realtime             step on the wall clock at the scene's period with the latest command\n"
          "  --steps N              stop after N steps (default 0: until SIGTERM/SIGINT)\n"
          "  --cmd-timeout-ms T     lockstep: longest wait for a step's command (default 100)\n"
          "  --start-timeout-ms T   lockstep: longest wait for the first command (default 30000,\n"
          "                         0 = forever, at most 86400000 = a day)\n"
          "  --watchdog-steps N     drives stop after N consecutive steps without a fresh command\n"
          "                         (default 10; 0 = never); a fresh STOP command re-enables them\n"
          "  --sensor-seed S        override the scene's sensor noise seed\n"
          "  --stiffness K          every surface's contact stiffness (N/m, 1..1e9), overriding the\n"
          "                         scene's (its damping stays the scene's): a stiffer or softer part\n"
          "fault injection (deterministic, PRNG seeded by --fault-seed, default 1):\n"
          "  --drop RATE            drop frames with probability RATE (0..1)\n"
          "  --delay K              delay frames by K steps ...\n"
          "  --delay-rate RATE      ... with probability RATE (default 1 when --delay is given)\n"
          "  --duplicate RATE       send frames twice\n"
          "  --corrupt RATE         flip one payload bit (the CRC then fails)\n"
          "  --fault-dir DIR        tx (default: the frames the simulator sends), rx (the commands it\n"
          "                         receives), or both\n"
          "  --fault-seed S         fault PRNG seed\n"
          "  --fault-from-step S    the faults above start at step S (default 0) ...\n"
          "  --fault-until-step S   ... and end before step S (default: never)\n"
          "  --fault-ids LIST       ... and hit only these CAN IDs (e.g. 0x110 for FT_SENSOR:\n"
          "                         --drop 1 --fault-ids 0x110 --fault-from-step S = a dead sensor)\n"
          "  --spike-steps LIST     add a spike to the published F/T reading at these steps (a,b,c)\n"
          "  --spike-size X         spike size (N or N m; default 50)\n"
          "  --spike-axis AXIS      fx fy fz mx my mz (sensor frame; default fz)\n"
          "  --stuck-joint J:S      joint J (1..6) stops following commands from step S on\n"
          "  --quiet                no summary on stderr\n"
          "  --help                 this text\n"
          "\n"
          "Exit status (docs/tools.md): 0 done or stopped by SIGTERM/SIGINT, 1 the interface or the\n"
          "truth log failed, 2 bad usage or a bad scene, 4 no JOINT_CMD within --start-timeout-ms.\n",
          f);
}

#define PROG "seamctl-sim"
/* the longest --start-timeout-ms (a day): its value in ns must fit uint64_t */
#define START_TIMEOUT_MS_MAX 86400000u

/* A comma-separated list of at most `cap` unsigned numbers in [0, max]
 * (sc_num_u64 with `flags`), into out[0..*n). Empty items, a trailing comma
 * and too many items are refused with a one-line message naming the
 * option. Returns SC_EXIT_OK or SC_EXIT_USAGE. */
static int parse_u64_list(const char *opt, const char *s, unsigned flags, uint64_t max, uint64_t *out,
                          unsigned cap, unsigned *n)
{
    const char *p = s;
    *n = 0;
    while (*p != '\0') {
        char item[32];
        const char *comma = strchr(p, ',');
        const size_t len = comma != NULL ? (size_t)(comma - p) : strlen(p);
        int rc;
        if (*n >= cap || len == 0u || len >= sizeof item || (comma != NULL && comma[1] == '\0')) {
            fprintf(stderr, PROG ": bad value for %s: '%.64s' is not a list of 1 to %u numbers a,b,c (see --help)\n",
                    opt, s, cap);
            return SC_EXIT_USAGE;
        }
        memcpy(item, p, len);
        item[len] = '\0';
        rc = sc_proc_opt_u64(PROG, opt, item, flags, 0u, max, &out[*n]);
        if (rc != SC_EXIT_OK) {
            return rc;
        }
        ++*n;
        p += len;
        if (*p == ',') {
            ++p;
        }
    }
    return SC_EXIT_OK;
}

typedef struct {
    const char *can, *scene, *truth, *keys;
    int check, realtime, quiet, sensor_auth;
    uint64_t steps, cmd_timeout_ms, start_timeout_ms, watchdog, fault_seed, sensor_seed;
    int have_sensor_seed;
    double stiffness_n_m; /* --stiffness, 0: the scene's */
    double drop, delay_rate, duplicate, corrupt;
    int have_delay_rate;
    uint64_t delay, fault_from, fault_until;
    uint32_t fault_ids[SIM_FAULT_MAX_IDS];
    unsigned fault_id_count;
    unsigned fault_dir; /* bit 0 tx, bit 1 rx */
    sim_bus_config bus;
} options;

static int bad_arg(const char *opt, const char *val)
{
    fprintf(stderr, PROG ": bad value for %s: '%.64s' (see --help)\n", opt, val != NULL ? val : "");
    return SC_EXIT_USAGE;
}

static int parse_args(int argc, char **argv, options *o)
{
    int i, rc;
    memset(o, 0, sizeof *o);
    sim_bus_config_default(&o->bus);
    o->cmd_timeout_ms = 100;
    o->start_timeout_ms = 30000;
    o->watchdog = 10;
    o->fault_seed = 1;
    o->fault_dir = 1u;
    o->bus.spike_size = 50.0;
    for (i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
#define NEEDS_VALUE()                                                          \
    do {                                                                       \
        if (v == NULL) {                                                       \
            fprintf(stderr, "seamctl-sim: %s needs a value (see --help)\n", a); \
            return 2;                                                          \
        }                                                                      \
        ++i;                                                                   \
    } while (0)
/* a number option into `field`, in [lo, hi] */
#define U64_OPT(field, lo, hi)                                       \
    do {                                                             \
        NEEDS_VALUE();                                               \
        rc = sc_proc_opt_u64(PROG, a, v, 0u, (lo), (hi), &(field)); \
        if (rc != SC_EXIT_OK) {                                      \
            return rc;                                               \
        }                                                            \
    } while (0)
#define REAL_OPT(field, lo, hi)                                   \
    do {                                                          \
        NEEDS_VALUE();                                            \
        rc = sc_proc_opt_real(PROG, a, v, (lo), (hi), &(field)); \
        if (rc != SC_EXIT_OK) {                                   \
            return rc;                                            \
        }                                                         \
    } while (0)
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            exit(0);
        } else if (strcmp(a, "--can") == 0) {
            NEEDS_VALUE();
            o->can = v;
        } else if (strcmp(a, "--scene") == 0) {
            NEEDS_VALUE();
            o->scene = v;
        } else if (strcmp(a, "--keys") == 0) {
            NEEDS_VALUE();
            o->keys = v;
        } else if (strcmp(a, "--truth") == 0) {
            NEEDS_VALUE();
            o->truth = v;
        } else if (strcmp(a, "--check") == 0) {
            o->check = 1;
        } else if (strcmp(a, "--lockstep") == 0) {
            o->realtime = 0;
        } else if (strcmp(a, "--realtime") == 0) {
            o->realtime = 1;
        } else if (strcmp(a, "--quiet") == 0) {
            o->quiet = 1;
        } else if (strcmp(a, "--sensor-auth") == 0) {
            o->sensor_auth = 1;
        } else if (strcmp(a, "--steps") == 0) {
            U64_OPT(o->steps, 0u, UINT64_MAX);
        } else if (strcmp(a, "--cmd-timeout-ms") == 0) {
            U64_OPT(o->cmd_timeout_ms, 0u, 60000u);
        } else if (strcmp(a, "--start-timeout-ms") == 0) {
            U64_OPT(o->start_timeout_ms, 0u, START_TIMEOUT_MS_MAX);
        } else if (strcmp(a, "--watchdog-steps") == 0) {
            U64_OPT(o->watchdog, 0u, 1000000u);
        } else if (strcmp(a, "--sensor-seed") == 0) {
            U64_OPT(o->sensor_seed, 0u, UINT64_MAX);
            o->have_sensor_seed = 1;
        } else if (strcmp(a, "--stiffness") == 0) {
            REAL_OPT(o->stiffness_n_m, SIM_STIFFNESS_MIN, SIM_STIFFNESS_MAX);
        } else if (strcmp(a, "--fault-seed") == 0) {
            U64_OPT(o->fault_seed, 0u, UINT64_MAX);
        } else if (strcmp(a, "--fault-from-step") == 0) {
            U64_OPT(o->fault_from, 0u, UINT64_MAX);
        } else if (strcmp(a, "--fault-until-step") == 0) {
            U64_OPT(o->fault_until, 1u, UINT64_MAX);
        } else if (strcmp(a, "--fault-ids") == 0) {
            uint64_t ids[SIM_FAULT_MAX_IDS];
            unsigned k;
            NEEDS_VALUE();
            rc = parse_u64_list(a, v, SC_NUM_HEX, 0x7FFu, ids, SIM_FAULT_MAX_IDS, &o->fault_id_count);
            if (rc != SC_EXIT_OK) {
                return rc;
            }
            for (k = 0; k < o->fault_id_count; ++k) {
                o->fault_ids[k] = (uint32_t)ids[k];
            }
        } else if (strcmp(a, "--drop") == 0) {
            REAL_OPT(o->drop, 0.0, 1.0);
        } else if (strcmp(a, "--duplicate") == 0) {
            REAL_OPT(o->duplicate, 0.0, 1.0);
        } else if (strcmp(a, "--corrupt") == 0) {
            REAL_OPT(o->corrupt, 0.0, 1.0);
        } else if (strcmp(a, "--delay") == 0) {
            U64_OPT(o->delay, 1u, 100000u);
        } else if (strcmp(a, "--delay-rate") == 0) {
            REAL_OPT(o->delay_rate, 0.0, 1.0);
            o->have_delay_rate = 1;
        } else if (strcmp(a, "--fault-dir") == 0) {
            NEEDS_VALUE();
            if (strcmp(v, "tx") == 0) {
                o->fault_dir = 1u;
            } else if (strcmp(v, "rx") == 0) {
                o->fault_dir = 2u;
            } else if (strcmp(v, "both") == 0) {
                o->fault_dir = 3u;
            } else {
                return bad_arg(a, v);
            }
        } else if (strcmp(a, "--spike-steps") == 0) {
            NEEDS_VALUE();
            rc = parse_u64_list(a, v, 0u, UINT64_MAX, o->bus.spike_step, SIM_BUS_MAX_SPIKES, &o->bus.spike_count);
            if (rc != SC_EXIT_OK) {
                return rc;
            }
        } else if (strcmp(a, "--spike-size") == 0) {
            REAL_OPT(o->bus.spike_size, -1e4, 1e4);
        } else if (strcmp(a, "--spike-axis") == 0) {
            static const char *const axes[] = {"fx", "fy", "fz", "mx", "my", "mz"};
            unsigned k;
            NEEDS_VALUE();
            for (k = 0; k < 6u && strcmp(v, axes[k]) != 0; ++k) {
            }
            if (k == 6u) {
                return bad_arg(a, v);
            }
            o->bus.spike_axis = k;
        } else if (strcmp(a, "--stuck-joint") == 0) {
            char joint[8];
            const char *colon;
            uint64_t j = 0, s = 0;
            NEEDS_VALUE();
            colon = strchr(v, ':');
            if (colon == NULL || (size_t)(colon - v) >= sizeof joint) {
                return bad_arg(a, v);
            }
            memcpy(joint, v, (size_t)(colon - v));
            joint[colon - v] = '\0';
            rc = sc_proc_opt_u64(PROG, "--stuck-joint J", joint, 0u, 1u, 6u, &j);
            if (rc == SC_EXIT_OK) {
                rc = sc_proc_opt_u64(PROG, "--stuck-joint :S", colon + 1, 0u, 0u, UINT64_MAX, &s);
            }
            if (rc != SC_EXIT_OK) {
                return rc;
            }
            o->bus.stuck_joint = (int)j - 1;
            o->bus.stuck_step = s;
        } else {
            fprintf(stderr, "seamctl-sim: unknown option '%s' (see --help)\n", a);
            return 2;
        }
#undef REAL_OPT
#undef U64_OPT
#undef NEEDS_VALUE
    }
    if (o->scene == NULL) {
        fprintf(stderr, "seamctl-sim: --scene FILE is required (see --help)\n");
        return 2;
    }
    if (!o->check && o->can == NULL) {
        fprintf(stderr, "seamctl-sim: --can IFACE is required (see --help)\n");
        return 2;
    }
    {
        sim_fault_config fc;
        memset(&fc, 0, sizeof fc);
        fc.drop_rate = o->drop;
        fc.duplicate_rate = o->duplicate;
        fc.corrupt_rate = o->corrupt;
        fc.delay_steps = (unsigned)o->delay;
        fc.delay_rate = o->delay > 0u ? (o->have_delay_rate ? o->delay_rate : 1.0) : 0.0;
        fc.seed = o->fault_seed;
        fc.from_step = o->fault_from;
        fc.until_step = o->fault_until;
        memcpy(fc.ids, o->fault_ids, sizeof fc.ids);
        fc.id_count = o->fault_id_count;
        if (o->fault_until > 0u && o->fault_until <= o->fault_from) {
            fprintf(stderr, "seamctl-sim: --fault-until-step must be after --fault-from-step\n");
            return 2;
        }
        if (o->fault_dir & 1u) {
            o->bus.tx_fault = fc;
        }
        fc.seed = o->fault_seed ^ 0x5DEECE66Du; /* an independent stream for the receive side */
        if (o->fault_dir & 2u) {
            o->bus.rx_fault = fc;
        }
    }
    o->bus.cmd_timeout_us = (uint32_t)(o->cmd_timeout_ms * 1000u);
    o->bus.watchdog_steps = (unsigned)o->watchdog;
    return 0;
}

static int write_record(FILE *f, const char *buf, size_t len)
{
    return f == NULL || (len > 0u && fwrite(buf, 1, len, f) == len) ? 0 : -1;
}

/* --check: the scene as the simulator sees it, with the start state. */
static void print_check(sim_world *w)
{
    static char buf[SIM_TRUTH_MAX];
    sim_bus bus;
    sim_bus_config cfg;
    size_t n;
    sim_bus_config_default(&cfg);
    sim_bus_init(&bus, w, NULL, &cfg, NULL);
    n = sim_truth_header(buf, sizeof buf, &bus);
    fwrite(buf, 1, n, stdout);
    n = sim_truth_record(buf, sizeof buf, &bus);
    fwrite(buf, 1, n, stdout);
}

int main(int argc, char **argv)
{
    static sim_scene scene;
    static char buf[SIM_TRUTH_MAX];
    char msg[1024];
    options o;
    sim_world *world = NULL;
    sc_socketcan can;
    sc_can_port port;
    sim_bus bus;
    sim_bus_hooks hooks = {sc_proc_mono_ns, should_stop, NULL};
    FILE *truth = NULL;
    int rc, exit_code = 0;
    uint64_t done = 0, overruns = 0;
    sc_status st;

    rc = parse_args(argc, argv, &o);
    if (rc != 0) {
        return rc;
    }
    st = sim_scene_load(&scene, o.scene, msg, sizeof msg);
    if (st != SC_OK) {
        fprintf(stderr, "seamctl-sim: %s\n", msg);
        return SC_EXIT_USAGE;
    }
    if (o.have_sensor_seed) {
        scene.sensor.seed = o.sensor_seed;
    }
    if (o.stiffness_n_m > 0.0) {
        sim_scene_set_stiffness(&scene, o.stiffness_n_m);
    }
    st = sim_world_create(&scene, &world, msg, sizeof msg);
    if (st != SC_OK) {
        fprintf(stderr, "seamctl-sim: %s\n", msg);
        return SC_EXIT_USAGE;
    }
    if (o.check) {
        print_check(world);
        sim_world_destroy(world);
        return 0;
    }

    {
        char kerr[512];
        const char *dir = o.keys != NULL ? o.keys : getenv("SEAMCTL_KEYS");
        if (dir == NULL || dir[0] == '\0') {
            fprintf(stderr, "seamctl-sim: no key directory: give --keys DIR or set SEAMCTL_KEYS (make one with: seamctl keygen DIR)\n");
            sim_world_destroy(world);
            return SC_EXIT_USAGE;
        }
        if (sc_key_read(dir, SC_KEY_DRIVE, o.bus.drive_key, kerr, sizeof kerr) != SC_OK ||
            (o.sensor_auth && sc_key_read(dir, SC_KEY_SENSOR, o.bus.sensor_key, kerr, sizeof kerr) != SC_OK)) {
            fprintf(stderr, "seamctl-sim: %s\n", kerr);
            sim_world_destroy(world);
            return SC_EXIT_USAGE;
        }
        o.bus.sensor_auth = o.sensor_auth;
        if (sc_key_epoch(&o.bus.epoch) != SC_OK) {
            fprintf(stderr, "seamctl-sim: no random epoch: getrandom failed (%s)\n", strerror(errno));
            sim_world_destroy(world);
            return SC_EXIT_ENV;
        }
        o.bus.has_key = 1;
    }

    sc_proc_catch_stop();

    {
        /* the commands, and the controller's epoch for the sensor link */
        const uint32_t ids[2] = {SC_PROTO_JOINT_CMD_ID, SC_PROTO_CTRL_STATUS_ID};
        sc_socketcan_config cc;
        memset(&cc, 0, sizeof cc);
        cc.ifname = o.can;
        cc.rx_ids = ids;
        cc.n_rx_ids = o.sensor_auth ? 2u : 1u;
        st = sc_socketcan_open(&can, &port, &cc);
        if (st != SC_OK) {
            fprintf(stderr, "seamctl-sim: --can %s: %s (%s)\n", o.can, can.message, sc_status_name(st));
            sim_world_destroy(world);
            return SC_EXIT_ENV;
        }
    }
    if (o.truth != NULL) {
        truth = fopen(o.truth, "w");
        if (truth == NULL) {
            fprintf(stderr, "seamctl-sim: %s: %s\n", o.truth, strerror(errno));
            port.close(&port);
            sim_world_destroy(world);
            return SC_EXIT_USAGE;
        }
    }
    sim_bus_init(&bus, world, &port, &o.bus, &hooks);
    if (truth != NULL && write_record(truth, buf, sim_truth_header(buf, sizeof buf, &bus)) != 0) {
        fprintf(stderr, "seamctl-sim: %s: write failed\n", o.truth);
        exit_code = SC_EXIT_ENV;
    }

    if (!o.realtime) {
        const uint64_t start = sc_proc_mono_ns(NULL);
        int recorded = 0;
        while (!sc_proc_stop_requested() && exit_code == 0 && (o.steps == 0u || done < o.steps)) {
            int got;
            (void)sim_bus_publish(&bus);
            if (!recorded) {
                if (write_record(truth, buf, sim_truth_record(buf, sizeof buf, &bus)) != 0) {
                    fprintf(stderr, "seamctl-sim: %s: write failed\n", o.truth);
                    exit_code = SC_EXIT_ENV;
                    break;
                }
                recorded = 1;
            }
            got = sim_bus_wait_command(&bus, o.bus.cmd_timeout_us);
            if (!bus.have_cmd && !got) {
                /* no controller yet: keep offering step 0 */
                if (o.start_timeout_ms > 0u && sc_proc_mono_ns(NULL) - start > o.start_timeout_ms * 1000000u) {
                    fprintf(stderr, "seamctl-sim: no JOINT_CMD on %s within %llu ms of the start\n", o.can,
                            (unsigned long long)o.start_timeout_ms);
                    exit_code = SC_EXIT_TIMEOUT;
                }
                continue;
            }
            sim_bus_advance(&bus);
            recorded = 0;
            ++done;
        }
    } else {
        const uint64_t period = (uint64_t)(scene.step_s * 1e9 + 0.5);
        uint64_t deadline = sc_proc_mono_ns(NULL);
        while (!sc_proc_stop_requested() && exit_code == 0 && (o.steps == 0u || done < o.steps)) {
            (void)sim_bus_publish(&bus);
            if (write_record(truth, buf, sim_truth_record(buf, sizeof buf, &bus)) != 0) {
                fprintf(stderr, "seamctl-sim: %s: write failed\n", o.truth);
                exit_code = SC_EXIT_ENV;
                break;
            }
            deadline += period;
            sc_proc_sleep_until_ns(deadline);
            (void)sim_bus_drain(&bus);
            sim_bus_advance(&bus);
            ++done;
            if (sc_proc_mono_ns(NULL) > deadline + period) {
                ++overruns;
            }
        }
    }
    /* the final state, so the log ends with the last step taken */
    if (exit_code == 0 && done > 0u) {
        (void)sim_bus_publish(&bus);
        if (write_record(truth, buf, sim_truth_record(buf, sizeof buf, &bus)) != 0) {
            exit_code = SC_EXIT_ENV;
        }
    }
    if (truth != NULL && fclose(truth) != 0) {
        fprintf(stderr, "seamctl-sim: %s: %s\n", o.truth, strerror(errno));
        exit_code = SC_EXIT_ENV;
    }
    if (!o.quiet) {
        fprintf(stderr,
                "seamctl-sim: %s: %llu steps (%.3f s simulated)%s; tx %u (errors %u), rx %u: crc %u, repeated %u, "
                "skipped %u, bad %u, stale %u, other %u; late steps %u, watchdog trips %u%s\n",
                scene.name, (unsigned long long)done, (double)done * scene.step_s, sc_proc_stop_requested() ? ", stopped" : "",
                bus.count.tx_frames, bus.count.tx_errors, bus.count.rx_frames, bus.count.rx_crc,
                bus.count.rx_repeated, bus.count.rx_skipped, bus.count.rx_bad, bus.count.stale, bus.count.rx_other,
                bus.count.late, bus.count.watchdog_trips, o.realtime ? "" : " (lockstep)");
        if (o.realtime) {
            fprintf(stderr, "seamctl-sim: %llu deadline overruns\n", (unsigned long long)overruns);
        }
        if (o.sensor_auth) {
            fprintf(stderr, "seamctl-sim: sensor link: %u secured frames not sent (no controller epoch known yet)\n",
                    bus.count.tx_unsigned);
        }
    }
    port.close(&port);
    sim_world_destroy(world);
    return exit_code;
}
