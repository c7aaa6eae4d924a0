/* sf_reader: the buffered byte reader over a file descriptor, gzip-aware,
 * that every frame and table reader uses (sf_io.h). Kept apart from the
 * sources and sinks (sf_io.c), which use the readers of every format that use
 * it: apart, they link without a cycle. */
#include "sf_io.h"
#include "sf_tool.h"

#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

/* ------------------------------------------------------------------ reader */

#define RAW_CHUNK 65536

struct sf_reader {
    int fd;
    int owns_fd;
    char *name;
    /* decoded bytes available to the caller: buf[pos, len) */
    unsigned char *buf;
    size_t pos, len, cap;
    int eof;          /* no more decoded bytes will come */
    int gzip;
    z_stream z;
    unsigned char *raw; /* compressed input for inflate */
    int raw_eof;
    int in_member;      /* inflate has started a gzip member */
    size_t members;     /* gzip members decoded to their end */
    int truncated;      /* the gzip data ended before its end marker */
    enum sf_err failed; /* a read or decode error (sticky; the message was set) */
    int unterminated;   /* the last line returned had no '\n' */
    size_t lines;       /* lines returned by sf_reader_getline */
    int input_slot;     /* index in `inputs`, or -1 */
};

enum sf_err sf_reader_open(struct sf_reader **out, const char *path)
{
    struct sf_reader *r = calloc(1, sizeof *r);
    if (!r) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    if (!path || !strcmp(path, "-")) {
        r->fd = 0;
        r->name = strdup("<stdin>");
    } else {
        r->fd = open(path, O_RDONLY | O_CLOEXEC);
        if (r->fd < 0) {
            free(r);
            return sf_err_set(SF_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
        }
        r->owns_fd = 1;
        r->name = strdup(path);
    }
    if (!r->name) {
        if (r->owns_fd) close(r->fd);
        free(r);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    r->input_slot = sf_io_input_add(r->fd);
    *out = r;
    return SF_OK;
}

int sf_reader_truncated(const struct sf_reader *r) { return r->truncated; }
enum sf_err sf_reader_failed(const struct sf_reader *r) { return r->failed; }
int sf_reader_unterminated(const struct sf_reader *r) { return r->unterminated; }

const char *sf_reader_name(const struct sf_reader *r) { return r->name; }
int sf_reader_is_stdin(const struct sf_reader *r) { return !r->owns_fd; }

/* A read; one a caught SIGINT/SIGTERM breaks off (sf_tool_interrupted)
 * fails with errno EINTR, others are retried. */
static ssize_t read_raw(int fd, unsigned char *p, size_t n)
{
    for (;;) {
        ssize_t k = read(fd, p, n);
        if (k < 0 && errno == EINTR && !sf_tool_interrupted()) continue;
        return k;
    }
}

enum sf_err sf_reader_enable_gzip(struct sf_reader *r)
{
    if (r->gzip) return SF_OK;
    r->raw = malloc(RAW_CHUNK);
    if (!r->raw) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    memset(&r->z, 0, sizeof r->z);
    if (inflateInit2(&r->z, 16 + MAX_WBITS) != Z_OK)
        return sf_err_set(SF_ERR_IO, "%s: cannot start gzip decoder", r->name);
    /* the undecoded bytes already buffered become inflate's first input */
    size_t pending = r->len - r->pos;
    if (pending > RAW_CHUNK) return sf_err_set(SF_ERR_IO, "%s: internal: gzip switch too late", r->name);
    memcpy(r->raw, r->buf + r->pos, pending);
    r->z.next_in = r->raw;
    r->z.avail_in = (uInt)pending;
    r->pos = r->len = 0;
    r->gzip = 1;
    r->eof = 0;
    return SF_OK;
}

static enum sf_err read_error(const struct sf_reader *r)
{
    if (errno == EINTR) return sf_err_set(SF_ERR_INTERRUPTED, "%s: interrupted while reading", r->name);
    return sf_err_set(SF_ERR_IO, "%s: read failed: %s", r->name, strerror(errno));
}

/* Append more decoded bytes to buf. Returns number added, 0 at EOF, -1 error. */
static long fill(struct sf_reader *r, size_t want)
{
    if (r->failed) return -1;
    if (r->eof) return 0;
    if (r->pos > 0 && r->pos == r->len) r->pos = r->len = 0;
    if (r->pos > 0 && r->len + want > r->cap) {
        memmove(r->buf, r->buf + r->pos, r->len - r->pos);
        r->len -= r->pos;
        r->pos = 0;
    }
    if (r->len + want > r->cap) {
        size_t cap = r->cap ? r->cap : RAW_CHUNK;
        while (cap < r->len + want) cap *= 2;
        unsigned char *b = realloc(r->buf, cap);
        if (!b) { r->failed = sf_err_set(SF_ERR_NOMEM, "out of memory reading %s", r->name); return -1; }
        r->buf = b;
        r->cap = cap;
    }
    if (!r->gzip) {
        ssize_t k = read_raw(r->fd, r->buf + r->len, r->cap - r->len);
        if (k < 0) { r->failed = read_error(r); return -1; }
        if (k == 0) r->eof = 1;
        r->len += (size_t)k;
        return k;
    }
    size_t before = r->len;
    while (r->len == before) {
        if (r->z.avail_in == 0 && !r->raw_eof) {
            ssize_t k = read_raw(r->fd, r->raw, RAW_CHUNK);
            if (k < 0) { r->failed = read_error(r); return -1; }
            if (k == 0) r->raw_eof = 1;
            r->z.next_in = r->raw;
            r->z.avail_in = (uInt)k;
        }
        uInt in0 = r->z.avail_in;
        int was_in_member = r->in_member;
        /* inflate also when the input is used up: it may hold output back */
        r->z.next_out = r->buf + r->len;
        r->z.avail_out = (uInt)(r->cap - r->len);
        int zr = inflate(&r->z, Z_NO_FLUSH);
        r->len = r->cap - r->z.avail_out;
        if (r->z.avail_in != in0) r->in_member = 1;
        if (zr == Z_STREAM_END) {
            inflateReset(&r->z); /* concatenated gzip members */
            r->in_member = 0;
            r->members++;
        } else if (zr != Z_OK && zr != Z_BUF_ERROR) {
            r->failed = sf_err_set(SF_ERR_FORMAT, "%s: %s", r->name,
                                   r->members > 0 && !was_in_member ? "data after the end of the gzip stream is not gzip"
                                                                    : "corrupt gzip data");
            return -1;
        }
        if (r->len == before && r->z.avail_in == 0 && r->raw_eof) {
            if (r->in_member) r->truncated = 1; /* cut inside a member: a killed writer */
            r->eof = 1;
            break;
        }
    }
    return (long)(r->len - before);
}

size_t sf_reader_peek(struct sf_reader *r, const unsigned char **p, size_t want)
{
    while (r->len - r->pos < want) {
        long k = fill(r, want - (r->len - r->pos));
        if (k <= 0) break;
    }
    *p = r->buf + r->pos;
    size_t have = r->len - r->pos;
    return have < want ? have : want;
}

enum sf_err sf_reader_read(struct sf_reader *r, void *buf, size_t n, size_t *got)
{
    unsigned char *dst = buf;
    size_t done = 0;
    while (done < n) {
        if (r->pos == r->len) {
            long k = fill(r, RAW_CHUNK); /* the buffer need not hold all of n */
            if (k < 0) { *got = done; return r->failed; }
            if (k == 0) break;
        }
        size_t take = r->len - r->pos;
        if (take > n - done) take = n - done;
        memcpy(dst + done, r->buf + r->pos, take);
        r->pos += take;
        done += take;
    }
    *got = done;
    return SF_OK;
}

long sf_reader_getline(struct sf_reader *r, char **line, size_t *cap)
{
    size_t n = 0;
    for (;;) {
        if (r->pos == r->len) {
            long k = fill(r, RAW_CHUNK);
            if (k < 0) return -2;
            if (k == 0) break;
        }
        unsigned char *start = r->buf + r->pos;
        unsigned char *nl = memchr(start, '\n', r->len - r->pos);
        size_t take = nl ? (size_t)(nl - start) : r->len - r->pos;
        if (n + take + 1 > *cap) {
            size_t c = *cap ? *cap : 256;
            while (c < n + take + 1) c *= 2;
            char *l = realloc(*line, c);
            if (!l) { sf_err_set(SF_ERR_NOMEM, "out of memory"); return -2; }
            *line = l;
            *cap = c;
        }
        memcpy(*line + n, start, take);
        n += take;
        r->pos += take + (nl ? 1 : 0);
        if (nl) {
            (*line)[n] = '\0';
            if (n && (*line)[n - 1] == '\r') (*line)[--n] = '\0';
            r->lines++;
            r->unterminated = 0;
            return (long)n;
        }
    }
    if (n == 0) return -1;
    (*line)[n] = '\0';
    r->lines++;
    r->unterminated = 1;
    return (long)n;
}

size_t sf_reader_lines(const struct sf_reader *r) { return r->lines; }

void sf_reader_close(struct sf_reader *r)
{
    if (!r) return;
    if (r->gzip) inflateEnd(&r->z);
    sf_io_input_remove(r->input_slot);
    if (r->owns_fd) close(r->fd);
    free(r->raw);
    free(r->buf);
    free(r->name);
    free(r);
}

enum sf_err sf_read_file(const char *path, const char *what, char **text, size_t *len)
{
    *text = NULL;
    if (len) *len = 0;
    FILE *fp = fopen(path, "rb");
    if (!fp) return sf_err_set(SF_ERR_USAGE, "%s: cannot open %s: %s", path, what, strerror(errno));
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    for (;;) {
        if (!buf) { fclose(fp); return sf_err_set(SF_ERR_NOMEM, "out of memory"); }
        size_t k = fread(buf + n, 1, cap - n - 1, fp);
        n += k;
        if (k == 0) break;
        if (n + 1 == cap) {
            cap *= 2;
            char *b = realloc(buf, cap);
            if (!b) free(buf);
            buf = b;
        }
    }
    int bad = ferror(fp);
    fclose(fp);
    if (bad) {
        free(buf);
        return sf_err_set(SF_ERR_IO, "%s: read failed", path);
    }
    buf[n] = '\0';
    *text = buf;
    if (len) *len = n;
    return SF_OK;
}
