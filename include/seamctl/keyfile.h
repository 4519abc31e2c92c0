/**
 * @file keyfile.h
 * @brief The SecOC link keys on a Linux host: key files made by
 *        `seamctl keygen` and a random epoch (docs/security.md). POSIX
 *        (open, fstat, read, getrandom); part of libseamctl_util, never of
 *        the core or the firmware.
 *
 * A key directory holds one file per link, each 32 hexadecimal digits (one
 * AES-128 key) and a newline:
 *
 *     DIR/operator.key   operator -> controller: the TASK_* frames
 *     DIR/drive.key      controller -> drives: the JOINT_CMD frames
 *     DIR/sensor.key     drives and F/T sensor -> controller: JOINT_STATE_SEC and
 *                        FT_SENSOR_SEC (read only where sensor_auth is on)
 *
 * A key file must be a regular file owned by the user (any owner when the
 * reader is root, as in the microVM of tools/vbus), with no permission for
 * group or others (mode 0600 or 0400): anything else is refused, so a key
 * another user could read is never used.
 */
#ifndef SEAMCTL_KEYFILE_H
#define SEAMCTL_KEYFILE_H

#include <stddef.h>
#include <stdint.h>
#include "seamctl/core.h"

/** Key length (bytes). */
#define SC_KEY_LEN 16u
/** File name of the operator -> controller key in a key directory. */
#define SC_KEY_OPERATOR "operator.key"
/** File name of the controller -> drives key in a key directory. */
#define SC_KEY_DRIVE "drive.key"
/** File name of the sensor link's key (drives and F/T sensor -> controller). */
#define SC_KEY_SENSOR "sensor.key"

/**
 * Read the key `name` (SC_KEY_OPERATOR, SC_KEY_DRIVE or SC_KEY_SENSOR) of directory `dir`.
 * @retval SC_OK key holds the 16 bytes
 * @retval SC_ERR_NULL_ARG
 * @retval SC_ERR_IO the file cannot be opened or read (errno's text in err)
 * @retval SC_ERR_BAD_CONFIG not a regular file, not the user's, readable by group or
 *         others, or not exactly 32 hex digits and a newline
 * On failure the key is zeroed and `err` (if not NULL, `errlen` bytes) holds one line
 * naming the file and what is wrong, e.g. "keys/drive.key: mode 0644, must be 0600
 * (chmod 600 keys/drive.key)". Reads at most 64 bytes.
 */
sc_status sc_key_read(const char *dir, const char *name, uint8_t key[SC_KEY_LEN], char *err, size_t errlen);

/**
 * `n` random bytes from the kernel (getrandom): fresh keys for a run that
 * makes its own (benchmarks, the firmware trace recorder).
 * @retval SC_OK, SC_ERR_NULL_ARG, SC_ERR_IO
 */
sc_status sc_key_random(uint8_t *buf, size_t n);

/**
 * A random 32-bit SecOC epoch from the kernel (getrandom), never 0.
 * @retval SC_OK, SC_ERR_NULL_ARG, SC_ERR_IO (no entropy source)
 */
sc_status sc_key_epoch(uint32_t *epoch);

#endif /* SEAMCTL_KEYFILE_H */
