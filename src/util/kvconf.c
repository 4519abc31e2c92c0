/* Key/value configuration parser (see include/seamctl/kvconf.h).
 * Uses snprintf for messages and seamctl/number.h for numbers (no I/O, no
 * heap); only sc_kv_load() opens a file. */
#include "seamctl/kvconf.h"
#include "seamctl/number.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static void kv_msg(sc_kv *kv, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

static void kv_msg(sc_kv *kv, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    (void)vsnprintf(kv->message, sizeof kv->message, fmt, ap);
    va_end(ap);
}

static void copy_str(char *dst, size_t size, const char *src)
{
    size_t n = strlen(src);
    if (size == 0u) {
        return;
    }
    if (n >= size) {
        n = size - 1u;
    }
    memcpy(dst, src, n);
    dst[n] = '\0';
}

static int is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

static int is_name_char(char c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '.' || c == '-';
}

void sc_kv_init(sc_kv *kv, const char *name)
{
    if (kv == NULL) {
        return;
    }
    memset(kv, 0, sizeof *kv);
    copy_str(kv->name, sizeof kv->name, name != NULL ? name : "<config>");
}

/* Trim [*b, *e) of white space. */
static void trim(const char **b, const char **e)
{
    while (*b < *e && is_space(**b)) {
        ++*b;
    }
    while (*e > *b && is_space(*(*e - 1))) {
        --*e;
    }
}

static int valid_name(const char *b, const char *e)
{
    const char *p;
    if (b == e) {
        return 0;
    }
    for (p = b; p < e; ++p) {
        if (!is_name_char(*p)) {
            return 0;
        }
    }
    return 1;
}

/* Index of `key`, or kv->count when absent. */
static unsigned find_index(const sc_kv *kv, const char *key)
{
    unsigned i;
    for (i = 0; i < kv->count; ++i) {
        if (strcmp(kv->entry[i].key, key) == 0) {
            return i;
        }
    }
    return kv->count;
}

static sc_kv_entry *find(sc_kv *kv, const char *key)
{
    unsigned i = find_index(kv, key);
    return i < kv->count ? &kv->entry[i] : NULL;
}

sc_status sc_kv_parse_line(sc_kv *kv, const char *text, unsigned line_no)
{
    const char *b, *e, *hash, *eq;
    size_t len;
    if (kv == NULL || text == NULL) {
        return SC_ERR_NULL_ARG;
    }
    len = strlen(text);
    if (len >= SC_KV_MAX_LINE) {
        kv_msg(kv, "%s:%u: line longer than %u characters", kv->name, line_no, SC_KV_MAX_LINE - 1u);
        return SC_ERR_BAD_CONFIG;
    }
    b = text;
    e = text + len;
    hash = memchr(b, '#', len);
    if (hash != NULL) {
        e = hash;
    }
    trim(&b, &e);
    if (b == e) {
        return SC_OK;
    }
    if (*b == '[') {
        unsigned i;
        if (*(e - 1) != ']') {
            kv_msg(kv, "%s:%u: section header must end with ']'", kv->name, line_no);
            return SC_ERR_BAD_CONFIG;
        }
        ++b;
        --e;
        trim(&b, &e);
        if (!valid_name(b, e)) {
            kv_msg(kv, "%s:%u: bad section name (letters, digits, '_', '.', '-')", kv->name, line_no);
            return SC_ERR_BAD_CONFIG;
        }
        if ((size_t)(e - b) + 2u > SC_KV_MAX_KEY) {
            kv_msg(kv, "%s:%u: section name longer than %u characters", kv->name, line_no, SC_KV_MAX_KEY - 2u);
            return SC_ERR_BAD_CONFIG;
        }
        memcpy(kv->current, b, (size_t)(e - b));
        kv->current[e - b] = '\0';
        for (i = 0; i < kv->section_count; ++i) {
            if (strcmp(kv->section[i].name, kv->current) == 0) {
                kv_msg(kv, "%s:%u: section [%s] repeated (first at line %u)", kv->name, line_no, kv->current,
                       kv->section[i].line);
                return SC_ERR_BAD_CONFIG;
            }
        }
        if (kv->section_count >= SC_KV_MAX_SECTIONS) {
            kv_msg(kv, "%s:%u: more than %u sections", kv->name, line_no, SC_KV_MAX_SECTIONS);
            return SC_ERR_BAD_CONFIG;
        }
        copy_str(kv->section[kv->section_count].name, SC_KV_MAX_KEY, kv->current);
        kv->section[kv->section_count].line = line_no;
        kv->section_count++;
        return SC_OK;
    }
    eq = memchr(b, '=', (size_t)(e - b));
    if (eq == NULL) {
        kv_msg(kv, "%s:%u: expected 'key = value' or '[section]'", kv->name, line_no);
        return SC_ERR_BAD_CONFIG;
    }
    {
        const char *kb = b, *ke = eq, *vb = eq + 1, *ve = e;
        size_t sec_len = strlen(kv->current), klen;
        sc_kv_entry *ent, *dup;
        char key[SC_KV_MAX_KEY];
        trim(&kb, &ke);
        trim(&vb, &ve);
        if (!valid_name(kb, ke)) {
            kv_msg(kv, "%s:%u: bad key name (letters, digits, '_', '.', '-')", kv->name, line_no);
            return SC_ERR_BAD_CONFIG;
        }
        klen = (size_t)(ke - kb) + (sec_len > 0u ? sec_len + 1u : 0u);
        if (klen + 1u > SC_KV_MAX_KEY) {
            kv_msg(kv, "%s:%u: key longer than %u characters", kv->name, line_no, SC_KV_MAX_KEY - 1u);
            return SC_ERR_BAD_CONFIG;
        }
        if (sec_len > 0u) {
            memcpy(key, kv->current, sec_len);
            key[sec_len] = '.';
            memcpy(key + sec_len + 1u, kb, (size_t)(ke - kb));
        } else {
            memcpy(key, kb, (size_t)(ke - kb));
        }
        key[klen] = '\0';
        if ((size_t)(ve - vb) + 1u > SC_KV_MAX_VALUE) {
            kv_msg(kv, "%s:%u: value of '%s' longer than %u characters", kv->name, line_no, key,
                   SC_KV_MAX_VALUE - 1u);
            return SC_ERR_BAD_CONFIG;
        }
        dup = find(kv, key);
        if (dup != NULL) {
            kv_msg(kv, "%s:%u: key '%s' repeated (first at line %u)", kv->name, line_no, key, dup->line);
            return SC_ERR_BAD_CONFIG;
        }
        if (kv->count >= SC_KV_MAX_ENTRIES) {
            kv_msg(kv, "%s:%u: more than %u keys", kv->name, line_no, SC_KV_MAX_ENTRIES);
            return SC_ERR_BAD_CONFIG;
        }
        ent = &kv->entry[kv->count++];
        copy_str(ent->key, sizeof ent->key, key);
        memcpy(ent->value, vb, (size_t)(ve - vb));
        ent->value[ve - vb] = '\0';
        ent->line = line_no;
        ent->used = 0;
    }
    return SC_OK;
}

/* Bytes to lines: the one splitter of sc_kv_parse(), sc_kv_parse_bytes()
 * and sc_kv_load(), which bounds the file size and the line length and
 * refuses NUL bytes (a line is never cut short or dropped). */
typedef struct {
    char line[SC_KV_MAX_LINE]; /* the line being assembled, NUL-terminated when parsed */
    size_t len;                /* its length so far */
    unsigned line_no;          /* its 1-based number */
    unsigned long total;       /* bytes consumed so far */
} kv_reader;

static void reader_init(kv_reader *r)
{
    r->len = 0u;
    r->line_no = 1u;
    r->total = 0u;
}

static sc_status feed(sc_kv *kv, kv_reader *r, const char *buf, size_t n)
{
    size_t i;
    for (i = 0; i < n; ++i) {
        const char c = buf[i];
        if (r->total >= SC_KV_MAX_FILE) {
            kv_msg(kv, "%s:%u: file larger than %lu bytes (not a configuration file?)", kv->name, r->line_no,
                   (unsigned long)SC_KV_MAX_FILE);
            return SC_ERR_BAD_CONFIG;
        }
        r->total++;
        if (c == '\0') {
            r->line[r->len] = '\0';
            if (r->len == 0u) {
                kv_msg(kv, "%s:%u: NUL byte in column 1 (not a text file?)", kv->name, r->line_no);
            } else {
                kv_msg(kv, "%s:%u: NUL byte in column %u, after '%s' (not a text file?)", kv->name, r->line_no,
                       (unsigned)r->len + 1u, r->line);
            }
            return SC_ERR_BAD_CONFIG;
        }
        if (c == '\n') {
            sc_status st;
            r->line[r->len] = '\0';
            st = sc_kv_parse_line(kv, r->line, r->line_no);
            if (st != SC_OK) {
                return st;
            }
            r->len = 0u;
            r->line_no++;
            continue;
        }
        if (r->len + 1u >= SC_KV_MAX_LINE) {
            kv_msg(kv, "%s:%u: line longer than %u characters", kv->name, r->line_no, SC_KV_MAX_LINE - 1u);
            return SC_ERR_BAD_CONFIG;
        }
        r->line[r->len++] = c;
    }
    return SC_OK;
}

/* The last line, when the text does not end with a newline. */
static sc_status finish(sc_kv *kv, kv_reader *r)
{
    if (r->len == 0u) {
        return SC_OK;
    }
    r->line[r->len] = '\0';
    return sc_kv_parse_line(kv, r->line, r->line_no);
}

sc_status sc_kv_parse_bytes(sc_kv *kv, const char *buf, size_t len)
{
    kv_reader r;
    sc_status st;
    if (kv == NULL || (buf == NULL && len > 0u)) {
        return SC_ERR_NULL_ARG;
    }
    reader_init(&r);
    st = feed(kv, &r, buf, len);
    return st == SC_OK ? finish(kv, &r) : st;
}

sc_status sc_kv_parse(sc_kv *kv, const char *text)
{
    if (kv == NULL || text == NULL) {
        return SC_ERR_NULL_ARG;
    }
    return sc_kv_parse_bytes(kv, text, strlen(text));
}

sc_status sc_kv_load(sc_kv *kv, const char *path)
{
    kv_reader r;
    char buf[1024];
    FILE *f;
    sc_status st = SC_OK;
    if (kv == NULL || path == NULL) {
        return SC_ERR_NULL_ARG;
    }
    sc_kv_init(kv, path);
    f = fopen(path, "rb");
    if (f == NULL) {
        kv_msg(kv, "%s: cannot open: %s", path, strerror(errno));
        return SC_ERR_IO;
    }
    reader_init(&r);
    for (;;) {
        const size_t n = fread(buf, 1u, sizeof buf, f);
        st = feed(kv, &r, buf, n);
        if (st != SC_OK || n < sizeof buf) {
            break;
        }
    }
    if (st == SC_OK && ferror(f)) {
        kv_msg(kv, "%s:%u: read error: %s", path, r.line_no, strerror(errno));
        st = SC_ERR_IO;
    }
    if (st == SC_OK) {
        st = finish(kv, &r);
    }
    (void)fclose(f);
    return st;
}

const char *sc_kv_message(const sc_kv *kv)
{
    return kv != NULL ? kv->message : "";
}

int sc_kv_has(const sc_kv *kv, const char *key)
{
    return kv != NULL && key != NULL && find_index(kv, key) < kv->count;
}

unsigned sc_kv_line(const sc_kv *kv, const char *key)
{
    unsigned i;
    if (kv == NULL || key == NULL) {
        return 0;
    }
    i = find_index(kv, key);
    return i < kv->count ? kv->entry[i].line : 0u;
}

/* Look up and mark used; message when missing and required. */
static sc_kv_entry *lookup(sc_kv *kv, const char *key, int required)
{
    sc_kv_entry *e = find(kv, key);
    if (e != NULL) {
        e->used = 1;
    } else if (required) {
        kv_msg(kv, "%s: missing required key '%s'", kv->name, key);
    }
    return e;
}

/* The next number token at *p (skipping leading separators) into tok
 * (capacity SC_KV_MAX_VALUE: a token is never longer than the value);
 * advance *p. Returns 0 at the end of the value, 1 otherwise. */
static int next_token(const char **p, char tok[SC_KV_MAX_VALUE])
{
    const char *s = *p;
    size_t n = 0;
    while (*s != '\0' && (is_space(*s) || *s == ',')) {
        ++s;
    }
    while (s[n] != '\0' && !is_space(s[n]) && s[n] != ',') {
        ++n;
    }
    memcpy(tok, s, n);
    tok[n] = '\0';
    *p = s + n;
    return n > 0u;
}

/* The message of a value sc_num_*() refused: a range reason after the bare
 * value, a syntax reason after the quoted value. */
static sc_status refused(sc_kv *kv, const sc_kv_entry *e, sc_status st, const char *why)
{
    if (st == SC_ERR_RANGE) {
        kv_msg(kv, "%s:%u: %s = %s is %s", kv->name, e->line, e->key, e->value, why);
    } else {
        kv_msg(kv, "%s:%u: %s = '%s' is %s", kv->name, e->line, e->key, e->value, why);
    }
    return SC_ERR_BAD_CONFIG;
}

static sc_status bad_value(sc_kv *kv, const sc_kv_entry *e, const char *what)
{
    return refused(kv, e, SC_ERR_BAD_PARAM, what);
}

static sc_status parse_reals(sc_kv *kv, sc_kv_entry *e, double *out, unsigned n_min, unsigned n_max,
                             unsigned *n_out, double min, double max)
{
    const char *p = e->value;
    unsigned n = 0;
    char what[96], why[SC_NUM_WHY_MAX], tok[SC_KV_MAX_VALUE];
    while (next_token(&p, tok)) {
        double v = 0.0;
        sc_status st;
        if (n >= n_max) {
            n = n_max + 1u;
            break;
        }
        st = sc_num_real(tok, min, max, &v, why, sizeof why);
        if (st != SC_OK && n_max == 1u) {
            return refused(kv, e, st, why);
        }
        if (st == SC_ERR_RANGE) {
            kv_msg(kv, "%s:%u: %s: element %u (%s) is %s", kv->name, e->line, e->key, n + 1u, tok, why);
            return SC_ERR_BAD_CONFIG;
        }
        if (st != SC_OK) {
            (void)snprintf(what, sizeof what, "not a list of finite numbers (element %u)", n + 1u);
            return bad_value(kv, e, what);
        }
        out[n++] = v;
    }
    if (n < n_min || n > n_max) {
        if (n_min == n_max) {
            (void)snprintf(what, sizeof what, "not %u number%s", n_min, n_min == 1u ? "" : "s");
        } else {
            (void)snprintf(what, sizeof what, "not %u to %u numbers", n_min, n_max);
        }
        return bad_value(kv, e, what);
    }
    *n_out = n;
    return SC_OK;
}

/* parse_reals(), with out[0..n_max) zeroed on failure. */
static sc_status parse_reals_or_zero(sc_kv *kv, sc_kv_entry *e, double *out, unsigned n_min, unsigned n_max,
                                     unsigned *n_out, double min, double max)
{
    const sc_status st = parse_reals(kv, e, out, n_min, n_max, n_out, min, max);
    unsigned i;
    if (st != SC_OK) {
        for (i = 0; i < n_max; ++i) {
            out[i] = 0.0;
        }
        *n_out = 0u;
    }
    return st;
}

sc_status sc_kv_real(sc_kv *kv, const char *key, double *out, double min, double max)
{
    sc_kv_entry *e;
    unsigned n;
    sc_status st;
    if (kv == NULL || key == NULL || out == NULL) {
        return SC_ERR_NULL_ARG;
    }
    *out = 0.0;
    e = lookup(kv, key, 1);
    if (e == NULL) {
        return SC_ERR_BAD_CONFIG;
    }
    st = parse_reals_or_zero(kv, e, out, 1u, 1u, &n, min, max);
    if (st != SC_OK) {
        *out = 0.0;
    }
    return st;
}

sc_status sc_kv_real_opt(sc_kv *kv, const char *key, double *out, double def, double min, double max)
{
    if (kv == NULL || key == NULL || out == NULL) {
        return SC_ERR_NULL_ARG;
    }
    if (find(kv, key) == NULL) {
        *out = def;
        return SC_OK;
    }
    return sc_kv_real(kv, key, out, min, max);
}

sc_status sc_kv_int(sc_kv *kv, const char *key, long *out, long min, long max)
{
    sc_kv_entry *e;
    char why[SC_NUM_WHY_MAX];
    sc_status st;
    if (kv == NULL || key == NULL || out == NULL) {
        return SC_ERR_NULL_ARG;
    }
    *out = 0;
    e = lookup(kv, key, 1);
    if (e == NULL) {
        return SC_ERR_BAD_CONFIG;
    }
    st = sc_num_long(e->value, min, max, out, why, sizeof why);
    return st == SC_OK ? SC_OK : refused(kv, e, st, why);
}

sc_status sc_kv_int_opt(sc_kv *kv, const char *key, long *out, long def, long min, long max)
{
    if (kv == NULL || key == NULL || out == NULL) {
        return SC_ERR_NULL_ARG;
    }
    if (find(kv, key) == NULL) {
        *out = def;
        return SC_OK;
    }
    return sc_kv_int(kv, key, out, min, max);
}

sc_status sc_kv_vec(sc_kv *kv, const char *key, double *out, unsigned n, double min, double max)
{
    unsigned got;
    return sc_kv_list(kv, key, out, n, n, &got, min, max);
}

sc_status sc_kv_vec_opt(sc_kv *kv, const char *key, double *out, unsigned n, const double *def,
                        double min, double max)
{
    unsigned i;
    if (kv == NULL || key == NULL || out == NULL || def == NULL) {
        return SC_ERR_NULL_ARG;
    }
    if (find(kv, key) == NULL) {
        for (i = 0; i < n; ++i) {
            out[i] = def[i];
        }
        return SC_OK;
    }
    return sc_kv_vec(kv, key, out, n, min, max);
}

sc_status sc_kv_list(sc_kv *kv, const char *key, double *out, unsigned n_min, unsigned n_max,
                     unsigned *n_out, double min, double max)
{
    sc_kv_entry *e;
    unsigned i;
    if (kv == NULL || key == NULL || out == NULL || n_out == NULL) {
        return SC_ERR_NULL_ARG;
    }
    *n_out = 0;
    for (i = 0; i < n_max; ++i) {
        out[i] = 0.0;
    }
    e = lookup(kv, key, 1);
    if (e == NULL) {
        return SC_ERR_BAD_CONFIG;
    }
    return parse_reals_or_zero(kv, e, out, n_min, n_max, n_out, min, max);
}

sc_status sc_kv_word(sc_kv *kv, const char *key, char *out, size_t size)
{
    sc_kv_entry *e;
    size_t n;
    if (kv == NULL || key == NULL || out == NULL || size == 0u) {
        return SC_ERR_NULL_ARG;
    }
    out[0] = '\0';
    e = lookup(kv, key, 1);
    if (e == NULL) {
        return SC_ERR_BAD_CONFIG;
    }
    n = strlen(e->value);
    if (n == 0u) {
        return bad_value(kv, e, "empty");
    }
    if (n >= size) {
        kv_msg(kv, "%s:%u: %s is longer than %u characters", kv->name, e->line, e->key, (unsigned)(size - 1u));
        return SC_ERR_BAD_CONFIG;
    }
    memcpy(out, e->value, n + 1u);
    return SC_OK;
}

sc_status sc_kv_word_opt(sc_kv *kv, const char *key, char *out, size_t size, const char *def)
{
    if (kv == NULL || key == NULL || out == NULL || size == 0u) {
        return SC_ERR_NULL_ARG;
    }
    if (find(kv, key) == NULL) {
        copy_str(out, size, def != NULL ? def : "");
        return SC_OK;
    }
    return sc_kv_word(kv, key, out, size);
}

sc_status sc_kv_choice(sc_kv *kv, const char *key, const char *const *choices, unsigned n, unsigned *index)
{
    sc_kv_entry *e;
    unsigned i;
    size_t used;
    if (kv == NULL || key == NULL || choices == NULL || index == NULL) {
        return SC_ERR_NULL_ARG;
    }
    *index = 0;
    e = lookup(kv, key, 1);
    if (e == NULL) {
        return SC_ERR_BAD_CONFIG;
    }
    for (i = 0; i < n; ++i) {
        if (strcmp(e->value, choices[i]) == 0) {
            *index = i;
            return SC_OK;
        }
    }
    kv_msg(kv, "%s:%u: %s = '%s' is not one of:", kv->name, e->line, e->key, e->value);
    used = strlen(kv->message);
    for (i = 0; i < n && used + 1u < sizeof kv->message; ++i) {
        int w = snprintf(kv->message + used, sizeof kv->message - used, " %s", choices[i]);
        if (w < 0) {
            break;
        }
        used += (size_t)w;
    }
    return SC_ERR_BAD_CONFIG;
}

sc_status sc_kv_choice_opt(sc_kv *kv, const char *key, const char *const *choices, unsigned n, unsigned *index,
                           unsigned def)
{
    if (kv == NULL || key == NULL || choices == NULL || index == NULL) {
        return SC_ERR_NULL_ARG;
    }
    if (find(kv, key) == NULL) {
        *index = def;
        return SC_OK;
    }
    return sc_kv_choice(kv, key, choices, n, index);
}

sc_status sc_kv_bool_opt(sc_kv *kv, const char *key, int *out, int def)
{
    static const char *const words[] = {"false", "no", "off", "0", "true", "yes", "on", "1"};
    unsigned idx = 0;
    sc_status st;
    if (kv == NULL || key == NULL || out == NULL) {
        return SC_ERR_NULL_ARG;
    }
    if (find(kv, key) == NULL) {
        *out = def;
        return SC_OK;
    }
    st = sc_kv_choice(kv, key, words, 8u, &idx);
    *out = st == SC_OK ? (idx >= 4u) : 0;
    return st;
}

sc_status sc_kv_path(sc_kv *kv, const char *key, char *out, size_t size)
{
    char word[SC_KV_MAX_VALUE];
    const char *slash;
    size_t dir_len, n;
    sc_status st;
    if (kv == NULL || key == NULL || out == NULL || size == 0u) {
        return SC_ERR_NULL_ARG;
    }
    out[0] = '\0';
    st = sc_kv_word(kv, key, word, sizeof word);
    if (st != SC_OK) {
        return st;
    }
    slash = strrchr(kv->name, '/');
    dir_len = (word[0] == '/' || slash == NULL) ? 0u : (size_t)(slash - kv->name) + 1u;
    n = strlen(word);
    if (dir_len + n + 1u > size) {
        kv_msg(kv, "%s:%u: %s: the resolved path is longer than %u characters", kv->name, sc_kv_line(kv, key), key,
               (unsigned)(size - 1u));
        return SC_ERR_BAD_CONFIG;
    }
    memcpy(out, kv->name, dir_len);
    memcpy(out + dir_len, word, n + 1u);
    return SC_OK;
}

const char *sc_kv_section_at(const sc_kv *kv, const char *prefix, unsigned index)
{
    unsigned i, k = 0;
    size_t plen;
    if (kv == NULL || prefix == NULL) {
        return NULL;
    }
    plen = strlen(prefix);
    for (i = 0; i < kv->section_count; ++i) {
        if (strncmp(kv->section[i].name, prefix, plen) == 0) {
            if (k == index) {
                return kv->section[i].name;
            }
            ++k;
        }
    }
    return NULL;
}

void sc_kv_use_section(sc_kv *kv, const char *section)
{
    unsigned i;
    size_t n;
    if (kv == NULL || section == NULL) {
        return;
    }
    n = strlen(section);
    for (i = 0; i < kv->count; ++i) {
        if (strncmp(kv->entry[i].key, section, n) == 0 && kv->entry[i].key[n] == '.') {
            kv->entry[i].used = 1;
        }
    }
}

static void append(sc_kv *kv, size_t *used, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

static void append(sc_kv *kv, size_t *used, const char *fmt, ...)
{
    va_list ap;
    int w;
    if (*used + 1u >= sizeof kv->message) {
        return;
    }
    va_start(ap, fmt);
    w = vsnprintf(kv->message + *used, sizeof kv->message - *used, fmt, ap);
    va_end(ap);
    if (w > 0) {
        *used += (size_t)w;
        if (*used >= sizeof kv->message) {
            *used = sizeof kv->message - 1u;
        }
    }
}

sc_status sc_kv_unused(sc_kv *kv, unsigned *count)
{
    unsigned i, j, n = 0;
    size_t used = 0;
    if (count != NULL) {
        *count = 0;
    }
    if (kv == NULL) {
        return SC_ERR_NULL_ARG;
    }
    kv->message[0] = '\0';
    for (i = 0; i < kv->count; ++i) {
        if (!kv->entry[i].used) {
            append(kv, &used, "%s%s:%u: unknown key '%s'", n > 0u ? "; " : "", kv->name, kv->entry[i].line,
                   kv->entry[i].key);
            ++n;
        }
    }
    for (j = 0; j < kv->section_count; ++j) {
        size_t sl = strlen(kv->section[j].name);
        int has = 0;
        for (i = 0; i < kv->count && !has; ++i) {
            has = strncmp(kv->entry[i].key, kv->section[j].name, sl) == 0 && kv->entry[i].key[sl] == '.';
        }
        if (!has) {
            append(kv, &used, "%s%s:%u: empty or unknown section [%s]", n > 0u ? "; " : "", kv->name,
                   kv->section[j].line, kv->section[j].name);
            ++n;
        }
    }
    if (count != NULL) {
        *count = n;
    }
    return n == 0u ? SC_OK : SC_ERR_BAD_CONFIG;
}
