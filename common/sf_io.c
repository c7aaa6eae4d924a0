#include "sf_io.h"
#include "sf_tool.h"
#include "sf_dump.h"

#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>
#include <zlib.h>

/* ------------------------------------------------------------------ source */

struct sf_source {
    enum sf_format format;
    struct sf_reader *reader;       /* stream and LAMMPS */
    struct sf_h5md_reader *h5;      /* H5MD */
    char *name;
    size_t frames;
    int warned_cut;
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
    if (n < 8 && (e = sf_reader_failed(s->reader))) goto fail;
    if ((n >= 7 && !memcmp(p, "SFFRAME", 7)) || (n > 0 && n < 7 && !memcmp(p, "SFFRAME", n))) {
        s->format = SF_FORMAT_STREAM; /* (a start of the magic only: a torn first frame) */
    } else if (n >= 5 && !memcmp(p, "ITEM:", 5)) {
        s->format = SF_FORMAT_LAMMPS;
    } else if (n == 8 && !memcmp(p, hdf5_magic, 8)) {
        s->format = SF_FORMAT_H5MD;
        if (sf_reader_is_stdin(s->reader)) {
            e = sf_err_set(SF_ERR_USAGE, "<stdin>: HDF5 input must be a named file, not a pipe");
            goto fail;
        }
        /* the reader stays open (unused) so that the file counts as an input */
        if ((e = sf_h5md_open_read(&s->h5, path))) goto fail;
    } else if (n == 8 && !memcmp(p, SF_H5MD_PLACEHOLDER, 8)) {
        s->format = SF_FORMAT_H5MD; /* s->h5 NULL: no frames */
        sf_log_warn("%s: an H5MD output whose writer stopped before its first frame was on disk: no frames", s->name);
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
    case SF_FORMAT_H5MD: e = s->h5 ? sf_h5md_read_next(s->h5, f) : SF_EOF; break;
    default: e = sf_err_set(SF_ERR_FORMAT, "unknown format");
    }
    if (e == SF_EOF && s->reader && sf_reader_truncated(s->reader) && !s->warned_cut) {
        sf_log_warn("%s: the gzip data ends early (the writer stopped): %zu complete frame%s read", s->name, s->frames,
                    s->frames == 1 ? "" : "s");
        s->warned_cut = 1;
    }
    if (e == SF_OK) {
        char what[300];
        snprintf(what, sizeof what, "%s: frame %zu", s->name, s->frames);
        if ((e = sf_frame_validate(f, what))) {
            sf_frame_free(f);
            return e;
        }
        s->frames++;
    }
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

#define SINK_CHECKPOINT_SECONDS 5.0

struct sf_sink {
    int h5md;
    enum sf_dump_kind text; /* LAMMPS dump or extended XYZ (sf_dump.c) */
    struct sf_h5md_writer *h5;
    struct sf_output out; /* a named output (fd -1 for stdout) */
    FILE *fp;             /* stdout */
    gzFile gz;            /* gzip: on a dup of out.fd, or of stdout */
    double checkpoint;    /* [s] wall time between checkpoints */
    double last_sync;     /* [s] sf_io_now() of the last one */
    size_t frames;
    int64_t last_step;    /* step of the last frame written */
    int64_t kept_step;    /* step of the last frame a killed writer leaves (H5MD: the last flushed) */
    int any_kept;
};

static double sf_io_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int has_suffix(const char *s, const char *suf)
{
    size_t a = strlen(s), b = strlen(suf);
    return a >= b && !strcmp(s + a - b, suf);
}

const char *sf_sink_file(const struct sf_sink *s)
{
    return s->out.fd >= 0 ? sf_output_file(&s->out) : "<stdout>";
}

static const char *sink_name(const struct sf_sink *s) { return s->out.fd >= 0 ? sf_output_name(&s->out) : "<stdout>"; }

enum sf_err sf_sink_open(struct sf_sink **out, const char *path, int flags)
{
    struct sf_sink *s = calloc(1, sizeof *s);
    if (!s) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    s->out.fd = -1;
    s->checkpoint = SINK_CHECKPOINT_SECONDS;
    s->last_sync = sf_io_now();
    enum sf_err e = SF_OK;
    int to_stdout = !path || !strcmp(path, "-");
    if (!to_stdout) {
        s->h5md = has_suffix(path, ".h5") || has_suffix(path, ".hdf5") || has_suffix(path, ".h5md");
        int gz;
        if ((s->text = sf_dump_kind_of(path, &gz)) && gz) flags |= SF_SINK_GZIP;
    }
    if (to_stdout && isatty(1)) {
        e = sf_err_set(SF_ERR_USAGE, "refusing to write binary frames to a terminal (redirect stdout or use -o FILE)");
        goto fail;
    }
    if (!to_stdout && (e = sf_output_open(&s->out, path, s->h5md ? SF_OUTPUT_SEEKABLE : 0))) goto fail;
    if (s->h5md) {
        if ((e = sf_h5md_create_named(&s->h5, s->out.part, path))) { sf_output_abort(&s->out); goto fail; }
    } else if (flags & SF_SINK_GZIP) {
        int fd = dup(to_stdout ? 1 : s->out.fd);
        s->gz = fd >= 0 ? gzdopen(fd, "wb6") : NULL;
        if (!s->gz) {
            if (fd >= 0) close(fd);
            e = sf_err_set(SF_ERR_IO, "%s: cannot start gzip", to_stdout ? "<stdout>" : path);
            if (!to_stdout) sf_output_abort(&s->out);
            goto fail;
        }
    } else if (to_stdout) {
        s->fp = stdout;
    }
    *out = s;
    return SF_OK;
fail:
    free(s);
    return e;
}

void sf_sink_set_checkpoint(struct sf_sink *s, double seconds)
{
    s->checkpoint = seconds >= 0 ? seconds : SINK_CHECKPOINT_SECONDS;
}

/* Push what was written to the operating system: after this a killed
 * process leaves every frame written so far. */
static enum sf_err sink_push(struct sf_sink *s)
{
    if (s->h5md) return sf_h5md_flush(s->h5);
    if (s->gz) {
        if (gzflush(s->gz, Z_SYNC_FLUSH) != Z_OK) {
            int zerr;
            const char *m = gzerror(s->gz, &zerr);
            return sf_err_set(SF_ERR_IO, "%s: write failed: %s", sink_name(s), zerr == Z_ERRNO ? strerror(errno) : m);
        }
    } else if (s->fp && fflush(s->fp) != 0) {
        return sf_err_set(SF_ERR_IO, "%s: write failed: %s", sink_name(s), strerror(errno));
    }
    return SF_OK;
}

enum sf_err sf_sink_flush(struct sf_sink *s)
{
    enum sf_err e = sink_push(s);
    if (!e && s->out.fd >= 0) e = sf_output_sync(&s->out);
    s->last_sync = sf_io_now();
    if (!e && s->frames) s->kept_step = s->last_step, s->any_kept = 1;
    return e;
}

int sf_sink_kept(const struct sf_sink *s, int64_t *step)
{
    *step = s->kept_step;
    return s->any_kept;
}

enum sf_err sf_sink_write(struct sf_sink *s, const struct sf_frame *f)
{
    enum sf_err e;
    if (s->h5md) {
        if ((e = sf_h5md_write(s->h5, f))) return e;
    } else {
        unsigned char *buf;
        size_t len;
        if ((e = s->text ? sf_dump_encode(s->text, f, &buf, &len) : sf_stream_encode(f, &buf, &len))) return e;
        if (s->gz) {
            int zerr;
            if (gzwrite(s->gz, buf, (unsigned)len) != (int)len) {
                const char *m = gzerror(s->gz, &zerr);
                e = sf_err_set(SF_ERR_IO, "%s: write failed: %s", sink_name(s), zerr == Z_ERRNO ? strerror(errno) : m);
            }
        } else if (s->fp) {
            if (fwrite(buf, 1, len, s->fp) != len) e = sf_err_set(SF_ERR_IO, "%s: write failed: %s", sink_name(s), strerror(errno));
        } else {
            e = sf_output_write(&s->out, buf, len);
        }
        free(buf);
        if (e) return e;
    }
    s->frames++;
    s->last_step = f->step;
    if (!s->h5md) s->kept_step = f->step, s->any_kept = 1; /* each frame went out in one piece */
    if (s->frames == 1 || sf_io_now() - s->last_sync >= s->checkpoint) return sf_sink_flush(s);
    if (!s->h5md) return sink_push(s);
    return SF_OK;
}

enum sf_err sf_sink_close(struct sf_sink *s)
{
    enum sf_err e = SF_OK;
    if (s->h5md) {
        e = sf_h5md_close(s->h5); /* (abandons the file when its close fails) */
    } else if (s->gz) {
        int r = gzclose(s->gz);
        if (r != Z_OK) e = sf_err_set(SF_ERR_IO, "%s: write failed%s%s", sink_name(s), r == Z_ERRNO ? ": " : "",
                                     r == Z_ERRNO ? strerror(errno) : "");
    } else if (s->fp) {
        if (fflush(s->fp) != 0 || ferror(s->fp)) e = sf_err_set(SF_ERR_IO, "<stdout>: write failed: %s", strerror(errno));
    }
    if (s->out.fd >= 0) {
        if (!e) {
            e = sf_output_commit(&s->out);
        } else {
            if (s->out.part) {
                char msg[1024];
                snprintf(msg, sizeof msg, "%s (what was written stays in %s)", sf_err_message(), s->out.part);
                sf_err_set(e, "%s", msg);
            }
            sf_output_keep(&s->out);
        }
    }
    free(s);
    return e;
}

/* Stop without committing: keep the part as it is, or remove it. */
static void sink_stop(struct sf_sink *s, int keep)
{
    if (!s) return;
    if (s->h5md && keep) sf_h5md_abandon(s->h5);
    else if (s->h5md) sf_h5md_close(s->h5);
    else if (s->gz) gzclose(s->gz);
    else if (s->fp) fflush(s->fp);
    if (s->out.fd >= 0 && keep) sf_output_keep(&s->out);
    else if (s->out.fd >= 0) sf_output_abort(&s->out);
    free(s);
}

void sf_sink_keep(struct sf_sink *s) { sink_stop(s, 1); }
void sf_sink_abort(struct sf_sink *s) { sink_stop(s, 0); }

/* ----------------------------------------------------------------- outfile */

enum sf_err sf_outfile_open(struct sf_outfile *o, const char *path)
{
    memset(o, 0, sizeof *o);
    o->out.fd = -1;
    if (!path || !strcmp(path, "-")) { o->fp = stdout; return SF_OK; }
    enum sf_err e = sf_output_open(&o->out, path, 0);
    if (e) return e;
    int fd = dup(o->out.fd);
    o->fp = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (!o->fp) {
        e = sf_err_set(SF_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
        if (fd >= 0) close(fd);
        sf_output_abort(&o->out);
    }
    return e;
}

enum sf_err sf_outfile_commit(struct sf_outfile *o)
{
    enum sf_err e = SF_OK;
    if (!o->fp) return SF_OK;
    if (o->fp == stdout) {
        if (fflush(stdout) != 0 || ferror(stdout)) e = sf_err_set(SF_ERR_IO, "<stdout>: write failed: %s", strerror(errno));
    } else {
        if (ferror(o->fp) | fclose(o->fp)) {
            e = sf_err_set(SF_ERR_IO, "%s: write failed: %s", sf_output_name(&o->out), strerror(errno));
            sf_output_abort(&o->out);
        } else {
            e = sf_output_commit(&o->out);
        }
    }
    memset(o, 0, sizeof *o);
    o->out.fd = -1;
    return e;
}

void sf_outfile_abort(struct sf_outfile *o)
{
    if (!o->fp) return;
    if (o->fp != stdout) {
        fclose(o->fp);
        sf_output_abort(&o->out);
    }
    memset(o, 0, sizeof *o);
    o->out.fd = -1;
}
