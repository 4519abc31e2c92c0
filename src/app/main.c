/*
 * seamctl-controller: the compliant-motion controller as a Linux process
 * on a SocketCAN interface.
 *
 *     seamctl-controller --can vcan0 --config config/vgroove.conf
 *
 * Loads the configuration and the tool file it names (kvconf; a bad value
 * is refused with file, line and key), opens the interface for CAN FD with
 * receive filters for the frames the controller reads, then runs the loop
 * of app.c until SIGTERM or SIGINT, when it sends one JOINT_CMD STOP and
 * exits 0. Bad usage or a configuration error exits 2, an interface that
 * cannot be opened or a port that fails during the run 1 (SC_EXIT_*,
 * seamctl/proc.h), each with a one-line reason on stderr.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app.h"
#include "seamctl/controller.h"
#include "seamctl/kvconf.h"
#include "seamctl/keyfile.h"
#include "seamctl/proc.h"
#include "seamctl/port_socketcan.h"

#define PROG "seamctl-controller"

static void usage(FILE *out)
{
    fprintf(out,
            "usage: " PROG " --can IFACE --config FILE [--keys DIR] [--log FILE] [--log-max-bytes N]\n"
            "       [--timeout-us N] [--quiet]\n"
            "\n"
            "The seamctl compliant-motion controller on a CAN FD interface (SocketCAN).\n"
            "\n"
            "  --can IFACE       CAN FD interface, e.g. vcan0 or can0\n"
            "  --config FILE     controller configuration (key = value; see docs/controller.md\n"
            "                    and config/*.conf); names the tool file\n"
            "  --keys DIR        SecOC key directory (operator.key, drive.key, and sensor.key with\n"
            "                    sensor_auth = yes; made by `seamctl keygen DIR`; default:\n"
            "                    $SEAMCTL_KEYS; docs/security.md)\n"
            "  --log FILE        write every frame received and sent in candump -L format, flushed\n"
            "                    every report period (10 ms); a failed write is reported once on\n"
            "                    stderr, its frames dropped and counted, the loop goes on\n"
            "  --log-max-bytes N at N bytes FILE is renamed FILE.1 (replacing an older one) and a\n"
            "                    new FILE begun: at most 2 N bytes on disk (default 268435456;\n"
            "                    0: no cap; else at least 4096)\n"
            "  --timeout-us N    step without a fresh JOINT_STATE/FT_SENSOR pair after N us\n"
            "                    (default: 1.5 control periods); those cycles count as stale\n"
            "  --quiet           no state-change messages on stderr\n"
            "  -h, --help        this text\n"
            "\n"
            "Exit status: 0 after SIGTERM/SIGINT (one STOP command sent), 1 the interface cannot\n"
            "be opened or the port failed, 2 bad usage or configuration (docs/tools.md).\n");
}

int main(int argc, char **argv)
{
    static sc_kv kv, tool_kv;        /* about 71 KiB each: not on the stack */
    static sc_ctrl ctrl;
    static sc_socketcan sock;
    static char tool_path[SC_CTRL_PATH_MAX];
    const char *ifname = NULL, *config = NULL, *log_path = NULL, *key_dir = getenv("SEAMCTL_KEYS");
    uint8_t operator_key[SC_KEY_LEN], drive_key[SC_KEY_LEN], sensor_key[SC_KEY_LEN];
    uint32_t epoch = 0u;
    char key_err[512];
    uint32_t timeout_us = 0, ids[16];
    uint64_t log_max_bytes = SC_APP_LOG_MAX_BYTES_DEFAULT;
    static sc_app_log log;
    int quiet = 0, i, code = SC_EXIT_OK;
    sc_ctrl_params params;
    sc_ctrl_tool tool;
    sc_arm arm;
    sc_can_port port;
    sc_socketcan_config scfg;
    sc_app app;
    int logging = 0;
    sc_status st;

    for (i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(argv[i], "--can") == 0 && i + 1 < argc) {
            ifname = argv[++i];
        } else if (strcmp(argv[i], "--config") == 0 && i + 1 < argc) {
            config = argv[++i];
        } else if (strcmp(argv[i], "--keys") == 0 && i + 1 < argc) {
            key_dir = argv[++i];
        } else if (strcmp(argv[i], "--log") == 0 && i + 1 < argc) {
            log_path = argv[++i];
        } else if (strcmp(argv[i], "--log-max-bytes") == 0 && i + 1 < argc) {
            if (sc_proc_opt_u64(PROG, argv[i], argv[i + 1], 0u, 0u, UINT64_MAX, &log_max_bytes) != SC_EXIT_OK) {
                return SC_EXIT_USAGE;
            }
            ++i;
            if (log_max_bytes != 0u && log_max_bytes < SC_APP_LOG_MAX_BYTES_MIN) {
                fprintf(stderr, PROG ": bad value for --log-max-bytes: '%s' is not 0 or at least %llu (see --help)\n",
                        argv[i], (unsigned long long)SC_APP_LOG_MAX_BYTES_MIN);
                return SC_EXIT_USAGE;
            }
        } else if (strcmp(argv[i], "--timeout-us") == 0 && i + 1 < argc) {
            uint64_t us = 0;
            if (sc_proc_opt_u64(PROG, argv[i], argv[i + 1], 0u, 1u, 10000000u, &us) != SC_EXIT_OK) {
                return SC_EXIT_USAGE;
            }
            timeout_us = (uint32_t)us;
            ++i;
        } else if (strcmp(argv[i], "--quiet") == 0) {
            quiet = 1;
        } else {
            fprintf(stderr, PROG ": unknown or incomplete argument '%s' (see --help)\n", argv[i]);
            return SC_EXIT_USAGE;
        }
    }
    if (ifname == NULL || config == NULL) {
        fprintf(stderr, PROG ": --can IFACE and --config FILE are required (see --help)\n");
        return SC_EXIT_USAGE;
    }

    /* configuration and tool */
    st = sc_kv_load(&kv, config);
    if (st == SC_OK) {
        st = sc_ctrl_config_from_kv(&kv, &params, tool_path);
    }
    if (st != SC_OK) {
        fprintf(stderr, PROG ": %s\n", sc_kv_message(&kv));
        return SC_EXIT_USAGE;
    }
    st = sc_kv_load(&tool_kv, tool_path);
    if (st == SC_OK) {
        st = sc_ctrl_tool_from_kv(&tool_kv, &tool);
    }
    if (st != SC_OK) {
        fprintf(stderr, PROG ": %s\n", sc_kv_message(&tool_kv));
        return SC_EXIT_USAGE;
    }
    sc_arm_ur5e(&arm);
    st = sc_ctrl_init(&ctrl, &arm, &tool, &params);
    if (st != SC_OK) {
        fprintf(stderr, PROG ": %s: invalid %s (%s)\n", config,
                sc_ctrl_init_error(&ctrl) != NULL ? sc_ctrl_init_error(&ctrl) : "configuration", sc_status_name(st));
        return SC_EXIT_USAGE;
    }
    if (timeout_us == 0u) {
        timeout_us = params.period_us + params.period_us / 2u;
    }
    if (key_dir == NULL || key_dir[0] == '\0') {
        fprintf(stderr, PROG ": no key directory: give --keys DIR or set SEAMCTL_KEYS (make one with: seamctl keygen DIR)\n");
        return SC_EXIT_USAGE;
    }
    st = sc_key_read(key_dir, SC_KEY_OPERATOR, operator_key, key_err, sizeof key_err);
    if (st == SC_OK) {
        st = sc_key_read(key_dir, SC_KEY_DRIVE, drive_key, key_err, sizeof key_err);
    }
    if (st == SC_OK && params.sensor_auth) {
        st = sc_key_read(key_dir, SC_KEY_SENSOR, sensor_key, key_err, sizeof key_err);
    }
    if (st != SC_OK) {
        fprintf(stderr, PROG ": %s\n", key_err);
        return SC_EXIT_USAGE;
    }
    if (sc_key_epoch(&epoch) != SC_OK) {
        fprintf(stderr, PROG ": no random epoch: getrandom failed (%s)\n", strerror(errno));
        return SC_EXIT_ENV;
    }
    (void)sc_ctrl_set_keys(&ctrl, operator_key, drive_key, epoch);
    if (params.sensor_auth) {
        (void)sc_ctrl_set_sensor_key(&ctrl, sensor_key);
        memset(sensor_key, 0, sizeof sensor_key);
    }
    memset(operator_key, 0, sizeof operator_key);
    memset(drive_key, 0, sizeof drive_key);

    /* the bus: only the frames the controller reads, plus error frames */
    memset(&scfg, 0, sizeof scfg);
    scfg.ifname = ifname;
    scfg.rx_ids = ids;
    scfg.n_rx_ids = sc_ctrl_rx_ids(ids, (unsigned)(sizeof ids / sizeof ids[0]));
    if (scfg.n_rx_ids > (unsigned)(sizeof ids / sizeof ids[0])) {
        fprintf(stderr, PROG ": internal: %u receive IDs, room for %u\n", (unsigned)scfg.n_rx_ids,
                (unsigned)(sizeof ids / sizeof ids[0]));
        return SC_EXIT_ENV;
    }
    st = sc_socketcan_open(&sock, &port, &scfg);
    if (st != SC_OK) {
        if (sock.message[0] != '\0') {
            fprintf(stderr, PROG ": %s (%s)\n", sock.message, sc_status_name(st));
        } else {
            fprintf(stderr, PROG ": %s: cannot open (%s)\n", ifname, sc_status_name(st));
        }
        return SC_EXIT_ENV;
    }
    if (log_path != NULL) {
        if (sc_app_log_open(&log, log_path, ifname, log_max_bytes, stderr) != 0) {
            fprintf(stderr, PROG ": --log %s: %s\n", log_path, strerror(errno));
            port.close(&port);
            return SC_EXIT_USAGE;
        }
        logging = 1;
    }

    sc_proc_catch_stop(); /* a signal ends the receive wait at once */

    sc_app_init(&app, &ctrl, &port, sc_proc_mono_ns, NULL, timeout_us);
    app.log_now_ns = sc_proc_real_ns;
    app.log = logging ? &log : NULL;
    app.log_flush_ns = (uint64_t)params.period_us * SC_CTRL_REPORT_CYCLES * 1000u;
    app.rx_dropped = &sock.rx_dropped;
    app.ifname = ifname;
    app.err = quiet ? NULL : stderr;
    if (!quiet) {
        fprintf(stderr, PROG ": %s, %s (tool %s), period %u us, IDLE\n", ifname, config, tool_path,
                (unsigned)params.period_us);
    }
    while (!sc_proc_stop_requested()) {
        st = sc_app_iterate(&app);
        if (st != SC_OK) {
            fprintf(stderr, PROG ": %s: receive failed: %s (%s)\n", ifname,
                    sock.message[0] != '\0' ? sock.message : "port error", sc_status_name(app.last_port_status));
            code = SC_EXIT_ENV;
            break;
        }
    }
    st = sc_app_send_stop(&app);
    if (st != SC_OK && code == 0) {
        fprintf(stderr, PROG ": %s: the final STOP could not be sent (%s)\n", ifname, sc_status_name(st));
        code = SC_EXIT_ENV;
    }
    if (logging) {
        (void)sc_app_log_close(&log);
    }
    if (!quiet) {
        fprintf(stderr, PROG ": stopped after %llu cycles (%llu on timeout), %llu frames received, %llu refused, "
                "%lu dropped by the kernel\n",
                (unsigned long long)app.steps, (unsigned long long)app.timeout_steps,
                (unsigned long long)app.rx_frames, (unsigned long long)app.rx_rejected,
                (unsigned long)sock.rx_dropped);
    }
    if (logging && (!quiet || log.dropped != 0u)) {
        fprintf(stderr, PROG ": --log %s: %llu frames written, %llu dropped (%llu failed writes), %llu rotations\n",
                log_path, (unsigned long long)log.frames, (unsigned long long)log.dropped,
                (unsigned long long)log.write_errors, (unsigned long long)log.rotations);
    }
    port.close(&port);
    return code;
}
