/**
 * @file kvconf.h
 * @brief A small key/value configuration parser for scene, tool and
 *        controller files.
 *
 * Format (one statement per line, a line at most ::SC_KV_MAX_LINE - 1
 * characters without its newline, a file at most ::SC_KV_MAX_FILE bytes, no
 * NUL byte anywhere):
 *
 *     # a comment: '#' starts a comment anywhere on a line
 *     top_level_key = 1
 *     [groove]                   # a section; keys below are "groove.<key>"
 *     angle_deg = 90             # a number
 *     start_m   = 0.4, 0, 0.2    # a list: numbers separated by spaces or commas
 *     tool      = ../tools/fork2.tool   # a word or a path
 *
 * Keys and section names consist of letters, digits and `_ . -`; a key is
 * addressed as "section.key" (or "key" before the first section). A key may
 * appear once; values are everything after '=' up to a comment, trimmed.
 * Numbers are read by seamctl/number.h: reals in C decimal or exponent
 * notation (strtod, "C" locale), integers in decimal; NaN, infinities and
 * underflows (`1e-400`) are refused, and a value too large for its type
 * (`1e999`, a 23-digit integer) is reported as outside the key's range.
 * A file that breaks a limit (`/dev/zero`: a NUL byte at line 1) is refused
 * at the first offending byte, so reading stops after at most
 * ::SC_KV_MAX_FILE bytes whatever the file is; no line is ever dropped.
 *
 * All storage is caller-owned and fixed-size (::sc_kv, about 71 KiB; keep it
 * static or on the heap of the caller, not on a small stack). Nothing here
 * allocates. Only sc_kv_load() touches the OS (stdio, to read the file); the
 * rest is pure C99 and usable on the firmware.
 *
 * Failure model: every fallible routine returns ::SC_OK or
 * ::SC_ERR_BAD_CONFIG (::SC_ERR_IO when a file cannot be read,
 * ::SC_ERR_NULL_ARG for NULL arguments) and leaves a message in the kv that
 * names the file, the line and the key, e.g.
 * `vgroove.scene:14: groove.angle_deg = 200 is outside [60, 150]`.
 * Getters mark the key as used; sc_kv_unused() then reports every key that
 * no getter asked for (typos, keys of another version), by name and line.
 */
#ifndef SEAMCTL_KVCONF_H
#define SEAMCTL_KVCONF_H

#include <stddef.h>
#include "seamctl/core.h"

/** Maximum number of keys in one file. */
#define SC_KV_MAX_ENTRIES 256u
/** Maximum number of sections in one file. */
#define SC_KV_MAX_SECTIONS 64u
/** Maximum length of "section.key" including the terminating NUL. */
#define SC_KV_MAX_KEY 64u
/** Maximum length of a value including the terminating NUL. */
#define SC_KV_MAX_VALUE 192u
/** Maximum length of an input line including the newline. */
#define SC_KV_MAX_LINE 512u
/** Maximum size of a file (or a text) in bytes; sc_kv_load() reads no further. */
#define SC_KV_MAX_FILE 1048576ul
/** Maximum length of the file name kept for messages, including NUL. */
#define SC_KV_MAX_NAME 256u
/** Size of the message buffer, including NUL. */
#define SC_KV_MAX_MSG 512u

/** One key/value pair as read from the file. */
typedef struct {
    char key[SC_KV_MAX_KEY];     /**< "section.key" */
    char value[SC_KV_MAX_VALUE]; /**< the trimmed value text */
    unsigned line;               /**< 1-based line number in the file */
    int used;                    /**< non-zero once a getter asked for the key */
} sc_kv_entry;

/** One section header as read from the file. */
typedef struct {
    char name[SC_KV_MAX_KEY]; /**< section name (without brackets) */
    unsigned line;            /**< 1-based line of the header */
} sc_kv_section;

/** A parsed configuration file. Caller-owned; initialise with sc_kv_init(). */
typedef struct {
    char name[SC_KV_MAX_NAME];                 /**< file name used in messages (and to resolve relative paths) */
    unsigned count;                            /**< number of entries */
    sc_kv_entry entry[SC_KV_MAX_ENTRIES];      /**< entries in file order */
    unsigned section_count;                    /**< number of sections */
    sc_kv_section section[SC_KV_MAX_SECTIONS]; /**< sections in file order */
    char current[SC_KV_MAX_KEY];               /**< section being parsed */
    char message[SC_KV_MAX_MSG];               /**< last error message ("" if none) */
} sc_kv;

/**
 * Empty `kv` and set the name used in messages (NULL: "<config>"; longer
 * names are truncated). Cannot fail (NULL kv is ignored). Cost: O(1).
 */
void sc_kv_init(sc_kv *kv, const char *name);

/**
 * Parse one line (without or with its trailing newline) as line `line_no`
 * of the file: a comment, a blank line, a `[section]` or a `key = value`.
 * @retval SC_OK
 * @retval SC_ERR_BAD_CONFIG syntax error, bad name, over-long key/value/line,
 *         duplicate key or section, too many entries or sections (message set)
 * @retval SC_ERR_NULL_ARG
 * Cost: O(length of the line + number of entries) for the duplicate check.
 */
sc_status sc_kv_parse_line(sc_kv *kv, const char *text, unsigned line_no);

/**
 * Parse `len` bytes (lines separated by '\n'; the last may lack it) into
 * `kv` after sc_kv_init(). Stops at the first error.
 * @retval SC_OK
 * @retval SC_ERR_BAD_CONFIG as sc_kv_parse_line(), or a NUL byte (message
 *         names its line and column and the text before it), or more than
 *         ::SC_KV_MAX_FILE bytes
 * @retval SC_ERR_NULL_ARG `kv` NULL, or `buf` NULL with `len` > 0
 * Cost: O(len x entries); at most ::SC_KV_MAX_FILE bytes are looked at.
 */
sc_status sc_kv_parse_bytes(sc_kv *kv, const char *buf, size_t len);

/** sc_kv_parse_bytes() of a NUL-terminated text. */
sc_status sc_kv_parse(sc_kv *kv, const char *text);

/**
 * Initialise `kv` with `path` as its name and parse the file at `path`.
 * @retval SC_OK
 * @retval SC_ERR_IO the file cannot be opened or read (a directory): the
 *         message names it and errno's text
 * @retval SC_ERR_BAD_CONFIG as sc_kv_parse_bytes() (message names file and line)
 * @retval SC_ERR_NULL_ARG
 * Reads at most ::SC_KV_MAX_FILE + 1 bytes (so `/dev/zero` ends at its first
 * byte and an endless stream at the limit), in 1 KiB blocks. The only routine
 * that uses the OS (fopen/fread/fclose).
 */
sc_status sc_kv_load(sc_kv *kv, const char *path);

/** The last message (never NULL; "" when none). Cost: O(1). */
const char *sc_kv_message(const sc_kv *kv);

/**
 * Non-zero when `key` ("section.key") is present. Does not mark it used.
 * Cost: O(entries).
 */
int sc_kv_has(const sc_kv *kv, const char *key);

/**
 * Line number of `key`, or 0 when absent. Does not mark it used. Cost: O(entries).
 */
unsigned sc_kv_line(const sc_kv *kv, const char *key);

/**
 * Required real number in [min, max].
 * @retval SC_OK `*out` set
 * @retval SC_ERR_BAD_CONFIG missing, not a single finite number, or out of
 *         range; the message names the key, its line and the range; `*out` is 0
 * @retval SC_ERR_NULL_ARG
 * Cost: O(entries).
 */
sc_status sc_kv_real(sc_kv *kv, const char *key, double *out, double min, double max);

/** Optional real number: as sc_kv_real(), but `*out = def` (unchecked) when absent. */
sc_status sc_kv_real_opt(sc_kv *kv, const char *key, double *out, double def, double min, double max);

/**
 * Required integer in [min, max] (decimal, optional sign; no fraction).
 * @retval as sc_kv_real(). Cost: O(entries).
 */
sc_status sc_kv_int(sc_kv *kv, const char *key, long *out, long min, long max);

/** Optional integer: as sc_kv_int(), but `*out = def` when absent. */
sc_status sc_kv_int_opt(sc_kv *kv, const char *key, long *out, long def, long min, long max);

/**
 * Required list of exactly `n` real numbers, each in [min, max]
 * (separated by spaces and/or commas).
 * @retval SC_OK, SC_ERR_BAD_CONFIG (missing, wrong count, a bad or
 *         out-of-range element: the message names the element's index),
 *         SC_ERR_NULL_ARG. On failure out[0..n-1] are 0.
 * Cost: O(entries + value length).
 */
sc_status sc_kv_vec(sc_kv *kv, const char *key, double *out, unsigned n, double min, double max);

/** Optional list of exactly `n` reals: out = def[0..n-1] (unchecked) when absent. */
sc_status sc_kv_vec_opt(sc_kv *kv, const char *key, double *out, unsigned n, const double *def,
                        double min, double max);

/**
 * Required list of between `n_min` and `n_max` reals, each in [min, max];
 * `*n_out` receives the count.
 * @retval as sc_kv_vec(). On failure `*n_out` is 0.
 */
sc_status sc_kv_list(sc_kv *kv, const char *key, double *out, unsigned n_min, unsigned n_max,
                     unsigned *n_out, double min, double max);

/**
 * Required word (any non-empty value text, e.g. a name or a path) copied to
 * `out` (capacity `size`, NUL-terminated).
 * @retval SC_OK, SC_ERR_BAD_CONFIG (missing, empty or longer than size-1),
 *         SC_ERR_NULL_ARG. On failure out is "". Cost: O(entries + length).
 */
sc_status sc_kv_word(sc_kv *kv, const char *key, char *out, size_t size);

/** Optional word: `def` (NULL: "") copied when absent. */
sc_status sc_kv_word_opt(sc_kv *kv, const char *key, char *out, size_t size, const char *def);

/**
 * Required choice: the value must equal one of `choices[0..n-1]`; `*index`
 * receives its index. The message lists the choices.
 * @retval SC_OK, SC_ERR_BAD_CONFIG, SC_ERR_NULL_ARG. Cost: O(entries + n).
 */
sc_status sc_kv_choice(sc_kv *kv, const char *key, const char *const *choices, unsigned n,
                       unsigned *index);

/** Optional choice: `*index = def` when absent. */
sc_status sc_kv_choice_opt(sc_kv *kv, const char *key, const char *const *choices, unsigned n,
                           unsigned *index, unsigned def);

/**
 * Optional boolean: true/yes/on/1 or false/no/off/0; `*out = def` when absent.
 * @retval SC_OK, SC_ERR_BAD_CONFIG, SC_ERR_NULL_ARG.
 */
sc_status sc_kv_bool_opt(sc_kv *kv, const char *key, int *out, int def);

/**
 * Required path: like sc_kv_word(), but a relative path is resolved against
 * the directory of the file kv was loaded from (its name), so
 * `tool = ../tools/fork2.tool` in `sim/scenes/x.scene` gives
 * `sim/scenes/../tools/fork2.tool`. Absolute paths are copied.
 * @retval SC_OK, SC_ERR_BAD_CONFIG (missing, or the result does not fit), SC_ERR_NULL_ARG.
 */
sc_status sc_kv_path(sc_kv *kv, const char *key, char *out, size_t size);

/**
 * The `index`-th section (file order) whose name starts with `prefix`
 * (e.g. "surface."), or NULL when there is none. Cost: O(sections).
 */
const char *sc_kv_section_at(const sc_kv *kv, const char *prefix, unsigned index);

/**
 * Mark every key of section `section` as used (for sections a caller
 * deliberately ignores). Cost: O(entries).
 */
void sc_kv_use_section(sc_kv *kv, const char *section);

/**
 * Report keys no getter asked for: returns SC_OK when there are none,
 * otherwise SC_ERR_BAD_CONFIG with a message naming them with their lines
 * (as many as fit), e.g. `x.scene:12: unknown key 'groove.angel_deg'; x.scene:15: ...`.
 * Also reports sections that contain no key at all.
 * `count` (may be NULL) receives the number of unknown keys.
 * Cost: O(entries + sections).
 */
sc_status sc_kv_unused(sc_kv *kv, unsigned *count);

/**
 * For readers that fetch key after key: `st = expr`, and return st from
 * the calling function unless it is SC_OK (the message is already in kv).
 */
#define SC_KV_TRY(st, expr)  \
    do {                     \
        (st) = (expr);       \
        if ((st) != SC_OK) { \
            return (st);     \
        }                    \
    } while (0)

#endif /* SEAMCTL_KVCONF_H */
