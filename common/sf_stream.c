/* The sf binary frame stream (man sf-frame.5).
 *
 *   SFFRAME 1\n
 *   key value\n ...            (text header, values escaped: \\ \n \r)
 *   field NAME DTYPE NCOMP UNIT\n ...
 *   end\n
 *   raw little-endian arrays, one per field line, in order
 *   trailer: "SFCK" u32 crc32 u64 length   (of everything before the trailer)
 */
#define _GNU_SOURCE /* memmem */
#include "sf_io.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "sf stream codec assumes a little-endian host"
#endif

#define SF_STREAM_MAX_PARTICLES 1000000000ul
#define SF_STREAM_MAX_HEADER (64u << 20)

/* keys this codec owns; anything else is metadata passed through */
static const char *const own_keys[] = {"n", "step", "time", "box", "boundary", "le_offset",
                                       "shear_rate", "scene", "history", "field", "end"};
/* metadata keys sf tools write: passed through without a warning */
static int known_meta(const char *key)
{
    return !strcmp(key, "seed") || !strncmp(key, "sf.", 3);
}

struct buf { unsigned char *p; size_t len, cap; int failed; };

static void buf_grow(struct buf *b, size_t add)
{
    if (b->failed || b->len + add <= b->cap) return;
    size_t cap = b->cap ? b->cap : 4096;
    while (cap < b->len + add) cap *= 2;
    unsigned char *p = realloc(b->p, cap);
    if (!p) { b->failed = 1; return; }
    b->p = p;
    b->cap = cap;
}

static void buf_add(struct buf *b, const void *data, size_t n)
{
    buf_grow(b, n);
    if (b->failed) return;
    memcpy(b->p + b->len, data, n);
    b->len += n;
}

__attribute__((format(printf, 2, 3))) static void buf_printf(struct buf *b, const char *fmt, ...)
{
    char tmp[512];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    if (n < 0) { b->failed = 1; return; }
    if ((size_t)n < sizeof tmp) { buf_add(b, tmp, (size_t)n); return; }
    buf_grow(b, (size_t)n + 1);
    if (b->failed) return;
    va_start(ap, fmt);
    vsnprintf((char *)b->p + b->len, (size_t)n + 1, fmt, ap);
    va_end(ap);
    b->len += (size_t)n;
}

static void buf_escaped(struct buf *b, const char *s)
{
    for (; *s; s++) {
        if (*s == '\\') buf_add(b, "\\\\", 2);
        else if (*s == '\n') buf_add(b, "\\n", 2);
        else if (*s == '\r') buf_add(b, "\\r", 2);
        else buf_add(b, s, 1);
    }
}

static void unescape(char *s)
{
    char *w = s;
    for (char *r = s; *r; r++) {
        if (*r == '\\' && r[1]) {
            r++;
            *w++ = *r == 'n' ? '\n' : *r == 'r' ? '\r' : *r;
        } else {
            *w++ = *r;
        }
    }
    *w = '\0';
}

static void put_u32(unsigned char *p, uint32_t v) { for (int i = 0; i < 4; i++) p[i] = (unsigned char)(v >> (8 * i)); }
static void put_u64(unsigned char *p, uint64_t v) { for (int i = 0; i < 8; i++) p[i] = (unsigned char)(v >> (8 * i)); }
static uint32_t get_u32(const unsigned char *p) { uint32_t v = 0; for (int i = 3; i >= 0; i--) v = v << 8 | p[i]; return v; }
static uint64_t get_u64(const unsigned char *p) { uint64_t v = 0; for (int i = 7; i >= 0; i--) v = v << 8 | p[i]; return v; }

static uint32_t crc_of(const unsigned char *p, size_t n)
{
    uLong c = crc32(0L, Z_NULL, 0);
    while (n > 0) {
        uInt k = n > (1u << 30) ? (1u << 30) : (uInt)n;
        c = crc32(c, p, k);
        p += k;
        n -= k;
    }
    return (uint32_t)c;
}

enum sf_err sf_stream_encode(const struct sf_frame *f, unsigned char **out, size_t *out_len)
{
    /* no header ever says nan or inf: the reader would refuse it */
    if (!isfinite(f->time) || !isfinite(f->le_offset) || !isfinite(f->shear_rate) || !isfinite(f->box[0]) ||
        !isfinite(f->box[1]) || !isfinite(f->box[2]))
        return sf_err_set(SF_ERR_NUMERIC, "frame at step %lld: time, box, offset or shear rate is not finite: not written",
                          (long long)f->step);
    struct buf b = {0};
    buf_printf(&b, "SFFRAME 1\n");
    buf_printf(&b, "n %zu\n", f->n_particles);
    buf_printf(&b, "step %" PRId64 "\n", f->step);
    buf_printf(&b, "time %.17g\n", f->time);
    buf_printf(&b, "box %.17g %.17g %.17g\n", f->box[0], f->box[1], f->box[2]);
    buf_printf(&b, "boundary %s\n", f->boundary == SF_BOUNDARY_LEES_EDWARDS ? "lees-edwards" : "periodic");
    buf_printf(&b, "le_offset %.17g\n", f->le_offset);
    buf_printf(&b, "shear_rate %.17g\n", f->shear_rate);
    for (size_t i = 0; i < f->n_meta; i++) {
        buf_printf(&b, "%s ", f->meta[i].key);
        buf_escaped(&b, f->meta[i].value);
        buf_add(&b, "\n", 1);
    }
    if (f->scene) { buf_add(&b, "scene ", 6); buf_escaped(&b, f->scene); buf_add(&b, "\n", 1); }
    if (f->history) { buf_add(&b, "history ", 8); buf_escaped(&b, f->history); buf_add(&b, "\n", 1); }
    for (size_t i = 0; i < f->n_fields; i++) {
        const struct sf_field *fl = &f->fields[i];
        buf_printf(&b, "field %s %s %d %s\n", fl->name, sf_dtype_name(fl->dtype), fl->n_components,
                   fl->unit[0] ? fl->unit : "-");
    }
    buf_printf(&b, "end\n");
    for (size_t i = 0; i < f->n_fields; i++) {
        const struct sf_field *fl = &f->fields[i];
        buf_add(&b, fl->data, f->n_particles * (size_t)fl->n_components * sf_dtype_size(fl->dtype));
    }
    unsigned char trailer[16];
    memcpy(trailer, "SFCK", 4);
    put_u32(trailer + 4, b.failed ? 0 : crc_of(b.p, b.len));
    put_u64(trailer + 8, b.len);
    buf_add(&b, trailer, sizeof trailer);
    if (b.failed) { free(b.p); return sf_err_set(SF_ERR_NOMEM, "out of memory encoding a frame"); }
    *out = b.p;
    *out_len = b.len;
    return SF_OK;
}

/* ----------------------------------------------------------------- decode */

static enum sf_err bad(struct sf_reader *r, size_t index, const char *what)
{
    return sf_err_set(SF_ERR_FORMAT, "%s: frame %zu: %s", sf_reader_name(r), index, what);
}

static const char frame_magic[] = "SFFRAME 1\n";

static int holds_magic(const unsigned char *p, size_t n)
{
    return n >= sizeof frame_magic - 1 && memmem(p, n, frame_magic, sizeof frame_magic - 1) != NULL;
}

/* The input ends inside frame `index` (`where` says where). A writer killed
 * inside its last frame leaves exactly that: the frame is skipped with a
 * warning and the input reads as ended. The bytes of a torn frame are a
 * prefix of one frame, so they never hold another frame's magic line; when
 * they do, a corrupt header ran on into the frames after it: an error. */
static enum sf_err torn(struct sf_reader *r, size_t index, const char *where, const struct buf *raw, const void *tail,
                        size_t tail_len)
{
    char msg[160];
    if ((raw->len > 1 && holds_magic(raw->p + 1, raw->len - 1)) || (tail && holds_magic(tail, tail_len))) {
        snprintf(msg, sizeof msg, "%s, and the frame runs on into another one (corrupt header)", where);
        return bad(r, index, msg);
    }
    if (sf_reader_failed(r)) return sf_reader_failed(r);
    sf_log_warn("%s: frame %zu is incomplete (%s: the writer stopped inside it): ignored, %zu complete frame%s read",
                sf_reader_name(r), index, where, index, index == 1 ? "" : "s");
    return SF_EOF;
}


static int is_own_key(const char *key)
{
    for (size_t i = 0; i < sizeof own_keys / sizeof *own_keys; i++)
        if (!strcmp(key, own_keys[i])) return 1;
    return 0;
}

/* Read `bytes` into a buffer grown as the data arrives, so that a corrupt
 * header cannot make us allocate more than the input holds. */
static enum sf_err read_growing(struct sf_reader *r, void **data, size_t bytes, size_t *got)
{
    unsigned char *p = NULL;
    size_t cap = 0, done = 0;
    free(*data);
    *data = NULL;
    while (done < bytes) {
        size_t grow = cap ? 2 * cap : ((size_t)1 << 20);
        if (grow > bytes) grow = bytes;
        unsigned char *q = realloc(p, grow);
        if (!q) { free(p); return sf_err_set(SF_ERR_NOMEM, "%s: out of memory", sf_reader_name(r)); }
        p = q;
        cap = grow;
        size_t k;
        enum sf_err e = sf_reader_read(r, p + done, cap - done, &k);
        done += k;
        if (e) { free(p); *got = done; return e; }
        if (done < cap) break; /* end of input */
    }
    *data = p ? p : malloc(1);
    *got = done;
    return *data ? SF_OK : sf_err_set(SF_ERR_NOMEM, "out of memory");
}

enum sf_err sf_stream_read(struct sf_reader *r, struct sf_frame *f, size_t index)
{
    const unsigned char *p;
    size_t have = sf_reader_peek(r, &p, 8);
    if (have < 8 && sf_reader_failed(r)) return sf_reader_failed(r);
    if (have == 0) return SF_EOF;
    struct buf raw = {0}; /* everything the CRC covers */
    if (have < 8 && !memcmp(p, "SFFRAME ", have)) return torn(r, index, "truncated before the frame header", &raw, NULL, 0);
    if (have < 8 || memcmp(p, "SFFRAME ", 8)) return bad(r, index, "wrong magic (expected 'SFFRAME')");

    char *line = NULL;
    size_t cap = 0;
    enum sf_err e = SF_OK;
    char msg[256];
    int have_n = 0, have_box = 0, ended = 0;
    size_t n_particles = 0;
    sf_frame_free(f);
    while (!ended) {
        long len = sf_reader_getline(r, &line, &cap);
        if (len == -2) { e = sf_reader_failed(r) ? sf_reader_failed(r) : SF_ERR_IO; goto done; }
        /* a writer never puts a NUL in a header (values are C strings): one
         * there is binary data where a header line should be */
        if (len > 0 && memchr(line, '\0', (size_t)len)) { e = bad(r, index, "binary data inside the header (corrupt header)"); goto done; }
        if (len == -1 || sf_reader_unterminated(r)) {
            if (len >= 0) buf_add(&raw, line, (size_t)len);
            e = torn(r, index, "truncated inside the header", &raw, NULL, 0);
            goto done;
        }
        buf_add(&raw, line, (size_t)len);
        buf_add(&raw, "\n", 1);
        if (raw.len > SF_STREAM_MAX_HEADER) { e = bad(r, index, "header too long"); goto done; }
        if (raw.len == (size_t)len + 1) { /* the magic line */
            if (strcmp(line, "SFFRAME 1")) { e = bad(r, index, "unsupported stream version (expected 'SFFRAME 1')"); goto done; }
            continue;
        }
        if (!strcmp(line, "SFFRAME 1")) { e = bad(r, index, "a second magic line inside the header (corrupt header)"); goto done; }
        char *sp = strchr(line, ' ');
        char *key = line, *val = sp ? sp + 1 : line + len;
        if (sp) *sp = '\0';
        if (!strcmp(key, "end")) { ended = 1; break; }
        if (!sf_frame_is_key(key)) { e = bad(r, index, "malformed header line (a key is a word of letters, digits, _ . -)"); goto done; }
        if (!strcmp(key, "n")) {
            char *end;
            unsigned long long n = strtoull(val, &end, 10);
            if (have_n) { e = bad(r, index, "'n' appears twice"); goto done; }
            if (end == val || *end || n > SF_STREAM_MAX_PARTICLES || val[0] == '-') { e = bad(r, index, "bad particle count 'n'"); goto done; }
            n_particles = (size_t)n; /* fields are sized as their data arrives */
            have_n = 1;
        } else if (!strcmp(key, "step")) {
            char *end;
            errno = 0;
            f->step = strtoll(val, &end, 10);
            if (end == val || *end || errno == ERANGE) { e = bad(r, index, "bad 'step' (expected an integer within +-9.2e18)"); goto done; }
        } else if (!strcmp(key, "time") || !strcmp(key, "le_offset") || !strcmp(key, "shear_rate")) {
            char *end;
            double v = strtod(val, &end);
            if (end == val || *end || !isfinite(v)) { snprintf(msg, sizeof msg, "bad '%s'", key); e = bad(r, index, msg); goto done; }
            if (key[0] == 't') f->time = v;
            else if (key[0] == 'l') f->le_offset = v;
            else f->shear_rate = v;
        } else if (!strcmp(key, "box")) {
            char *end = val;
            for (int d = 0; d < 3; d++) {
                char *start = end;
                f->box[d] = strtod(start, &end);
                if (end == start || !(f->box[d] > 0) || !isfinite(f->box[d])) { e = bad(r, index, "bad 'box' (expected three positive edges)"); goto done; }
            }
            if (*end) { e = bad(r, index, "bad 'box' (expected three positive edges)"); goto done; }
            have_box = 1;
        } else if (!strcmp(key, "boundary")) {
            if (!strcmp(val, "periodic")) f->boundary = SF_BOUNDARY_PERIODIC;
            else if (!strcmp(val, "lees-edwards")) f->boundary = SF_BOUNDARY_LEES_EDWARDS;
            else { e = bad(r, index, "bad 'boundary' (expected periodic or lees-edwards)"); goto done; }
        } else if (!strcmp(key, "scene") || !strcmp(key, "history")) {
            unescape(val);
            char *copy = strdup(val);
            if (!copy) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
            if (key[0] == 's') { free(f->scene); f->scene = copy; }
            else { free(f->history); f->history = copy; }
        } else if (!strcmp(key, "field")) {
            char name[SF_NAME_MAX], dtype[16], count[16], unit[SF_UNIT_MAX];
            int used = 0;
            long ncomp = 0;
            char *end = NULL;
            if (sscanf(val, "%63s %15s %15s %63s%n", name, dtype, count, unit, &used) == 4 && !val[used]) {
                errno = 0;
                ncomp = strtol(count, &end, 10);
                if (*end || errno) ncomp = 0;
            }
            if (ncomp < 1 || ncomp > SF_MAX_COMPONENTS) {
                e = bad(r, index, "bad 'field' line (expected: field NAME DTYPE NCOMP UNIT, NCOMP 1 to 64)");
                goto done;
            }
            enum sf_dtype t;
            if (sf_dtype_parse(dtype, &t)) { e = bad(r, index, "bad field type (expected f64, i32 or i64)"); goto done; }
            if (sf_frame_field(f, name)) { snprintf(msg, sizeof msg, "field '%s' appears twice", name); e = bad(r, index, msg); goto done; }
            if (!have_n) { e = bad(r, index, "'field' before 'n'"); goto done; }
            if ((e = sf_frame_add_field(f, name, t, (int)ncomp, strcmp(unit, "-") ? unit : "", NULL))) {
                e = sf_err_wrap(e, "%s: frame %zu", sf_reader_name(r), index);
                goto done;
            }
        } else {
            if (is_own_key(key)) { e = bad(r, index, "malformed header line"); goto done; }
            if (!known_meta(key)) {
                sf_log_warn("%s: frame %zu: unknown header key '%s' (passed through)", sf_reader_name(r), index, key);
            }
            unescape(val);
            if ((e = sf_frame_meta_set(f, key, val))) goto done;
        }
    }
    if (!have_n || !have_box) { e = bad(r, index, "header lacks 'n' or 'box'"); goto done; }
    for (size_t i = 0; i < f->n_fields; i++) {
        struct sf_field *fl = &f->fields[i];
        size_t bytes = n_particles * (size_t)fl->n_components * sf_dtype_size(fl->dtype), got;
        if ((e = read_growing(r, &fl->data, bytes, &got))) goto done;
        if (got < bytes) {
            snprintf(msg, sizeof msg, "truncated inside field '%s'", fl->name);
            e = torn(r, index, msg, &raw, fl->data, got);
            goto done;
        }
        buf_add(&raw, fl->data, bytes);
    }
    f->n_particles = n_particles;
    unsigned char trailer[16];
    size_t got;
    if ((e = sf_reader_read(r, trailer, sizeof trailer, &got))) goto done;
    if (got < sizeof trailer) { e = torn(r, index, "truncated before the trailer", &raw, NULL, 0); goto done; }
    if (raw.failed) { e = sf_err_set(SF_ERR_NOMEM, "out of memory reading a frame"); goto done; }
    if (memcmp(trailer, "SFCK", 4)) { e = bad(r, index, "bad trailer (expected 'SFCK')"); goto done; }
#ifndef SF_FUZZ_NO_CRC /* fuzz builds of what reads decoded frames: mutations get past the trailer */
    if (get_u64(trailer + 8) != raw.len) { e = bad(r, index, "length in trailer does not match the frame"); goto done; }
    if (get_u32(trailer + 4) != crc_of(raw.p, raw.len)) { e = bad(r, index, "CRC-32 mismatch (corrupt data)"); goto done; }
#endif
done:
    free(line);
    free(raw.p);
    if (e) sf_frame_free(f);
    return e;
}
