#include "sf_io.h"
#include "sf_dump.h"

#include <errno.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <stdlib.h>
#include <string.h>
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
    size_t lines;       /* lines returned by sf_reader_getline */
};

enum sf_err sf_reader_open(struct sf_reader **out, const char *path)
{
    struct sf_reader *r = calloc(1, sizeof *r);
    if (!r) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    if (!path || !strcmp(path, "-")) {
        r->fd = 0;
        r->name = strdup("<stdin>");
    } else {
        r->fd = open(path, O_RDONLY);
        if (r->fd < 0) {
            free(r);
            return sf_err_set(SF_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
        }
        r->owns_fd = 1;
        r->name = strdup(path);
    }
    *out = r;
    return SF_OK;
}

const char *sf_reader_name(const struct sf_reader *r) { return r->name; }
int sf_reader_is_stdin(const struct sf_reader *r) { return !r->owns_fd; }

static ssize_t read_raw(int fd, unsigned char *p, size_t n)
{
    for (;;) {
        ssize_t k = read(fd, p, n);
        if (k < 0 && errno == EINTR) continue;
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

/* Append more decoded bytes to buf. Returns number added, 0 at EOF, -1 error. */
static long fill(struct sf_reader *r, size_t want)
{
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
        if (!b) { sf_err_set(SF_ERR_NOMEM, "out of memory reading %s", r->name); return -1; }
        r->buf = b;
        r->cap = cap;
    }
    if (!r->gzip) {
        ssize_t k = read_raw(r->fd, r->buf + r->len, r->cap - r->len);
        if (k < 0) { sf_err_set(SF_ERR_IO, "%s: read failed: %s", r->name, strerror(errno)); return -1; }
        if (k == 0) r->eof = 1;
        r->len += (size_t)k;
        return k;
    }
    size_t before = r->len;
    while (r->len == before) {
        if (r->z.avail_in == 0 && !r->raw_eof) {
            ssize_t k = read_raw(r->fd, r->raw, RAW_CHUNK);
            if (k < 0) { sf_err_set(SF_ERR_IO, "%s: read failed: %s", r->name, strerror(errno)); return -1; }
            if (k == 0) r->raw_eof = 1;
            r->z.next_in = r->raw;
            r->z.avail_in = (uInt)k;
        }
        if (r->z.avail_in == 0 && r->raw_eof) { r->eof = 1; break; }
        r->z.next_out = r->buf + r->len;
        r->z.avail_out = (uInt)(r->cap - r->len);
        int zr = inflate(&r->z, Z_NO_FLUSH);
        r->len = r->cap - r->z.avail_out;
        if (zr == Z_STREAM_END) {
            inflateReset(&r->z); /* concatenated gzip members */
        } else if (zr == Z_BUF_ERROR && r->z.avail_in == 0 && r->raw_eof) {
            sf_err_set(SF_ERR_FORMAT, "%s: gzip data ends early", r->name);
            return -1;
        } else if (zr != Z_OK && zr != Z_BUF_ERROR) {
            sf_err_set(SF_ERR_FORMAT, "%s: corrupt gzip data", r->name);
            return -1;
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
            if (k < 0) { *got = done; return SF_ERR_IO; }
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
        if (nl) { (*line)[n] = '\0'; if (n && (*line)[n - 1] == '\r') (*line)[--n] = '\0'; r->lines++; return (long)n; }
    }
    if (n == 0) return -1;
    (*line)[n] = '\0';
    r->lines++;
    return (long)n;
}

size_t sf_reader_lines(const struct sf_reader *r) { return r->lines; }

void sf_reader_close(struct sf_reader *r)
{
    if (!r) return;
    if (r->gzip) inflateEnd(&r->z);
    if (r->owns_fd) close(r->fd);
    free(r->raw);
    free(r->buf);
    free(r->name);
    free(r);
}

/* ------------------------------------------------------------------ source */

struct sf_source {
    enum sf_format format;
    struct sf_reader *reader;       /* stream and LAMMPS */
    struct sf_h5md_reader *h5;      /* H5MD */
    char *name;
    size_t frames;
};

const char *sf_format_name(enum sf_format f)
{
    switch (f) {
    case SF_FORMAT_STREAM: return "sf stream";
    case SF_FORMAT_H5MD: return "H5MD";
    case SF_FORMAT_LAMMPS: return "LAMMPS dump";
    case SF_FORMAT_LAMMPS_DATA: return "LAMMPS data file";
    }
    return "?";
}

enum sf_err sf_source_open(struct sf_source **out, const char *path)
{
    static const unsigned char hdf5_magic[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
    struct sf_source *s = calloc(1, sizeof *s);
    if (!s) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    enum sf_err e = sf_reader_open(&s->reader, path);
    if (e) { free(s); return e; }
    s->name = strdup(sf_reader_name(s->reader));
    const unsigned char *p;
    size_t n = sf_reader_peek(s->reader, &p, 8);
    if (n >= 2 && p[0] == 0x1f && p[1] == 0x8b) {
        if ((e = sf_reader_enable_gzip(s->reader))) goto fail;
        n = sf_reader_peek(s->reader, &p, 8);
    }
    if (n >= 7 && !memcmp(p, "SFFRAME", 7)) {
        s->format = SF_FORMAT_STREAM;
    } else if (n >= 5 && !memcmp(p, "ITEM:", 5)) {
        s->format = SF_FORMAT_LAMMPS;
    } else if (n == 8 && !memcmp(p, hdf5_magic, 8)) {
        s->format = SF_FORMAT_H5MD;
        if (sf_reader_is_stdin(s->reader)) {
            e = sf_err_set(SF_ERR_USAGE, "<stdin>: HDF5 input must be a named file, not a pipe");
            goto fail;
        }
        sf_reader_close(s->reader);
        s->reader = NULL;
        if ((e = sf_h5md_open_read(&s->h5, path))) goto fail;
    } else if (n == 0) {
        s->format = SF_FORMAT_STREAM; /* empty input: zero frames */
    } else if ((n = sf_reader_peek(s->reader, &p, 8192)) > 0 && sf_lammps_data_detect(p, n)) {
        s->format = SF_FORMAT_LAMMPS_DATA;
    } else {
        e = sf_err_set(SF_ERR_FORMAT, "%s: frame 0: not an sf stream, H5MD file, LAMMPS dump or data file (unrecognised first bytes)",
                       s->name);
        goto fail;
    }
    *out = s;
    return SF_OK;
fail:
    sf_source_close(s);
    return e;
}

enum sf_err sf_source_next(struct sf_source *s, struct sf_frame *f)
{
    sf_frame_free(f);
    enum sf_err e;
    switch (s->format) {
    case SF_FORMAT_STREAM: e = sf_stream_read(s->reader, f, s->frames); break;
    case SF_FORMAT_LAMMPS: e = sf_lammps_read(s->reader, f, s->frames); break;
    case SF_FORMAT_LAMMPS_DATA: e = sf_lammps_data_read(s->reader, f, s->frames); break;
    case SF_FORMAT_H5MD: e = sf_h5md_read_next(s->h5, f); break;
    default: e = sf_err_set(SF_ERR_FORMAT, "unknown format");
    }
    if (e == SF_OK) s->frames++;
    return e;
}

enum sf_format sf_source_format(const struct sf_source *s) { return s->format; }
const char *sf_source_name(const struct sf_source *s) { return s->name; }
size_t sf_source_frames_read(const struct sf_source *s) { return s->frames; }

void sf_source_close(struct sf_source *s)
{
    if (!s) return;
    sf_reader_close(s->reader);
    if (s->h5) sf_h5md_close_read(s->h5);
    free(s->name);
    free(s);
}

/* -------------------------------------------------------------------- sink */

struct sf_sink {
    int h5md;
    enum sf_dump_kind text; /* LAMMPS dump or extended XYZ (sf_dump.c) */
    struct sf_h5md_writer *h5;
    FILE *fp;       /* stream output (plain) */
    gzFile gz;      /* stream output (gzip) */
    char *path, *tmp;
};

char *sf_io_temp_name(const char *path)
{
    const char *slash = strrchr(path, '/');
    size_t dirlen = slash ? (size_t)(slash - path + 1) : 0;
    size_t len = strlen(path) + 32;
    char *t = malloc(len);
    if (!t) return NULL;
    snprintf(t, len, "%.*s.%s.tmp.%ld", (int)dirlen, path, path + dirlen, (long)getpid());
    return t;
}

int sf_io_is_special(const char *path)
{
    struct stat st;
    return path && stat(path, &st) == 0 && !S_ISREG(st.st_mode);
}

static int has_suffix(const char *s, const char *suf)
{
    size_t a = strlen(s), b = strlen(suf);
    return a >= b && !strcmp(s + a - b, suf);
}

enum sf_err sf_sink_open(struct sf_sink **out, const char *path, int flags)
{
    struct sf_sink *s = calloc(1, sizeof *s);
    if (!s) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    enum sf_err e = SF_OK;
    int to_stdout = !path || !strcmp(path, "-");
    if (!to_stdout) {
        s->path = strdup(path);
        s->tmp = sf_io_is_special(path) ? strdup(path) : sf_io_temp_name(path); /* /dev/null: no rename */
        if (!s->path || !s->tmp) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto fail; }
        s->h5md = has_suffix(path, ".h5") || has_suffix(path, ".hdf5") || has_suffix(path, ".h5md");
        int gz;
        if ((s->text = sf_dump_kind_of(path, &gz)) && gz) flags |= SF_SINK_GZIP;
    }
    if (s->h5md) {
        if ((e = sf_h5md_create(&s->h5, s->tmp))) goto fail;
    } else if (to_stdout) {
        if (isatty(1)) {
            e = sf_err_set(SF_ERR_USAGE, "refusing to write binary frames to a terminal (redirect stdout or use -o FILE)");
            goto fail;
        }
        if (flags & SF_SINK_GZIP) {
            int fd = dup(1);
            s->gz = fd >= 0 ? gzdopen(fd, "wb6") : NULL;
            if (!s->gz) { e = sf_err_set(SF_ERR_IO, "<stdout>: cannot start gzip"); goto fail; }
        } else {
            s->fp = stdout;
        }
    } else {
        if (flags & SF_SINK_GZIP) {
            s->gz = gzopen(s->tmp, "wb6");
            if (!s->gz) { e = sf_err_set(SF_ERR_IO, "%s: cannot create: %s", s->tmp, strerror(errno)); goto fail; }
        } else {
            s->fp = fopen(s->tmp, "wb");
            if (!s->fp) { e = sf_err_set(SF_ERR_IO, "%s: cannot create: %s", s->tmp, strerror(errno)); goto fail; }
        }
    }
    *out = s;
    return SF_OK;
fail:
    free(s->path);
    free(s->tmp);
    free(s);
    return e;
}

static const char *sink_name(const struct sf_sink *s) { return s->path ? s->path : "<stdout>"; }

enum sf_err sf_sink_write(struct sf_sink *s, const struct sf_frame *f)
{
    if (s->h5md) return sf_h5md_write(s->h5, f);
    unsigned char *buf;
    size_t len;
    enum sf_err e = s->text ? sf_dump_encode(s->text, f, &buf, &len) : sf_stream_encode(f, &buf, &len);
    if (e) return e;
    int ok;
    if (s->gz) ok = gzwrite(s->gz, buf, (unsigned)len) == (int)len;
    else ok = fwrite(buf, 1, len, s->fp) == len;
    free(buf);
    if (!ok) return sf_err_set(SF_ERR_IO, "%s: write failed: %s", sink_name(s), strerror(errno));
    return SF_OK;
}

enum sf_err sf_sink_flush(struct sf_sink *s)
{
    if (s->h5md) return sf_h5md_flush(s->h5);
    if (s->gz ? gzflush(s->gz, Z_SYNC_FLUSH) != Z_OK : fflush(s->fp) != 0)
        return sf_err_set(SF_ERR_IO, "%s: write failed: %s", sink_name(s), strerror(errno));
    return SF_OK;
}

enum sf_err sf_sink_close(struct sf_sink *s)
{
    enum sf_err e = SF_OK;
    if (s->h5md) {
        e = sf_h5md_close(s->h5);
    } else if (s->gz) {
        if (gzclose(s->gz) != Z_OK) e = sf_err_set(SF_ERR_IO, "%s: write failed", sink_name(s));
    } else if (s->fp == stdout) {
        if (fflush(stdout) != 0 || ferror(stdout))
            e = sf_err_set(SF_ERR_IO, "<stdout>: write failed: %s", strerror(errno));
    } else {
        if (ferror(s->fp) | fclose(s->fp)) e = sf_err_set(SF_ERR_IO, "%s: write failed: %s", s->tmp, strerror(errno));
    }
    if (s->path && strcmp(s->tmp, s->path)) {
        if (!e && rename(s->tmp, s->path) != 0)
            e = sf_err_set(SF_ERR_IO, "%s: cannot rename into place: %s", s->path, strerror(errno));
        if (e) unlink(s->tmp);
    }
    free(s->path);
    free(s->tmp);
    free(s);
    return e;
}

void sf_sink_abort(struct sf_sink *s)
{
    if (!s) return;
    if (s->h5md) sf_h5md_close(s->h5);
    else if (s->gz) gzclose(s->gz);
    else if (s->fp == stdout) fflush(stdout);
    else fclose(s->fp);
    if (s->tmp && s->path && strcmp(s->tmp, s->path)) unlink(s->tmp);
    free(s->path);
    free(s->tmp);
    free(s);
}

/* ----------------------------------------------------------------- outfile */

enum sf_err sf_outfile_open(struct sf_outfile *o, const char *path)
{
    memset(o, 0, sizeof *o);
    if (!path || !strcmp(path, "-")) { o->fp = stdout; return SF_OK; }
    if (sf_io_is_special(path)) { /* a device or FIFO (/dev/null): written in place, never renamed over */
        o->fp = fopen(path, "w");
        return o->fp ? SF_OK : sf_err_set(SF_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    }
    o->path = strdup(path);
    o->tmp = sf_io_temp_name(path);
    if (!o->path || !o->tmp) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    o->fp = fopen(o->tmp, "w");
    if (!o->fp) {
        enum sf_err e = sf_err_set(SF_ERR_IO, "%s: cannot create: %s", o->tmp, strerror(errno));
        free(o->path); free(o->tmp);
        o->path = o->tmp = NULL;
        return e;
    }
    return SF_OK;
}

enum sf_err sf_outfile_commit(struct sf_outfile *o)
{
    enum sf_err e = SF_OK;
    if (!o->fp) return SF_OK;
    if (o->fp == stdout) {
        if (fflush(stdout) != 0 || ferror(stdout)) e = sf_err_set(SF_ERR_IO, "<stdout>: write failed: %s", strerror(errno));
    } else if (!o->path) {
        if (ferror(o->fp) | fclose(o->fp)) e = sf_err_set(SF_ERR_IO, "write failed: %s", strerror(errno));
    } else {
        if (ferror(o->fp) | fclose(o->fp)) e = sf_err_set(SF_ERR_IO, "%s: write failed: %s", o->path, strerror(errno));
        else if (rename(o->tmp, o->path) != 0) e = sf_err_set(SF_ERR_IO, "%s: cannot rename into place: %s", o->path, strerror(errno));
        if (e) unlink(o->tmp);
    }
    free(o->path);
    free(o->tmp);
    memset(o, 0, sizeof *o);
    return e;
}

void sf_outfile_abort(struct sf_outfile *o)
{
    if (!o->fp) return;
    if (o->fp != stdout) { fclose(o->fp); if (o->tmp) unlink(o->tmp); }
    free(o->path);
    free(o->tmp);
    memset(o, 0, sizeof *o);
}

enum sf_err sf_io_close_stdout(void)
{
    if (fflush(stdout) != 0 || ferror(stdout) || fclose(stdout) != 0)
        return sf_err_set(SF_ERR_IO, "<stdout>: write failed: %s", strerror(errno));
    return SF_OK;
}
