/* sf_io: byte readers (with transparent gzip), frame sources with format
 * detection, frame sinks, and atomic output files.
 *
 * Input format is decided from the first bytes, never from the name:
 *   "SFFRAME"            sf binary stream (man sf-frame.5), possibly gzip'd
 *   "\x89HDF\r\n\x1a\n"  HDF5 file in H5MD layout (a named file only)
 *   "ITEM:"              LAMMPS text dump, possibly gzip'd
 *   "N atoms" in the header after a title line: LAMMPS data file (atom_style sphere)
 * Output: a path ending in .h5/.hdf5/.h5md is written as H5MD; anything else
 * (including stdout) as the stream. File outputs go to PATH.part and are
 * renamed into place by sf_sink_close / sf_outfile_commit (sf_output).
 *
 * Objects (an arrow points to what is used; no cycle): sf_io (sources,
 * sinks) -> sf_stream, sf_lammps, sf_lammps_data, sf_h5md, sf_dump, sf_reader,
 * sf_output; the format readers -> sf_reader (the byte reader) -> sf_output
 * (the open-input registry), sf_tool (interruption); sf_tool -> sf_output. */
#ifndef SF_IO_H
#define SF_IO_H

#include <stdio.h>
#include <stddef.h>
#include <sys/types.h>
#include "sf_frame.h"

/* ---- buffered byte reader over a file descriptor, gzip-aware (sf_reader.c) ---- */
/* A whole (small) file into *text, NUL-terminated (*len bytes before the
 * NUL, when len is not NULL; the caller frees *text). SF_ERR_USAGE "PATH:
 * cannot open WHAT: why" when it cannot be opened (WHAT names the kind of
 * file: "scene"), SF_ERR_IO "PATH: read failed", SF_ERR_NOMEM. */
enum sf_err sf_read_file(const char *path, const char *what, char **text, size_t *len);
struct sf_reader;
/* path NULL or "-" means stdin. Does not detect gzip by itself. */
enum sf_err sf_reader_open(struct sf_reader **r, const char *path);
/* Switch to inflating a gzip stream from the current position. */
enum sf_err sf_reader_enable_gzip(struct sf_reader *r);
/* Make up to `want` bytes available without consuming them; returns how many
 * are (fewer at end of input, or after an error: see sf_reader_failed). */
size_t sf_reader_peek(struct sf_reader *r, const unsigned char **p, size_t want);
/* Read exactly n bytes; *got tells how many arrived before EOF (error if a
 * read fails). Returns SF_OK even when *got < n: the caller names the problem. */
enum sf_err sf_reader_read(struct sf_reader *r, void *buf, size_t n, size_t *got);
/* Read one line (without '\n') into *line (malloc'd, grown). Returns length,
 * -1 at end of input, -2 on read error (message set). */
long sf_reader_getline(struct sf_reader *r, char **line, size_t *cap);
/* How many lines sf_reader_getline has returned so far (the current line's
 * 1-based number right after a call), for messages naming a line. */
size_t sf_reader_lines(const struct sf_reader *r);
const char *sf_reader_name(const struct sf_reader *r); /* the path, or "<stdin>" */
/* SF_OK, or the error (message set) that stopped reading. */
enum sf_err sf_reader_failed(const struct sf_reader *r);
/* Whether the gzip data ended inside a member (cut: a killed writer). */
int sf_reader_truncated(const struct sf_reader *r);
/* Whether the last line sf_reader_getline returned ended without '\n'. */
int sf_reader_unterminated(const struct sf_reader *r);
int sf_reader_is_stdin(const struct sf_reader *r);
void sf_reader_close(struct sf_reader *r);

/* ---- frame sources ---- */
enum sf_format { SF_FORMAT_STREAM = 0, SF_FORMAT_H5MD, SF_FORMAT_LAMMPS, SF_FORMAT_LAMMPS_DATA };
const char *sf_format_name(enum sf_format f);

struct sf_source;
enum sf_err sf_source_open(struct sf_source **s, const char *path);
/* Read the next frame into f (freed first) and validate it (sf_frame_validate:
 * errors name the file, the frame and the particle). SF_EOF when there is
 * none; a torn final frame (a writer killed inside it) is skipped with a
 * warning and reads as SF_EOF. */
enum sf_err sf_source_next(struct sf_source *s, struct sf_frame *f);
enum sf_format sf_source_format(const struct sf_source *s);
const char *sf_source_name(const struct sf_source *s);
size_t sf_source_frames_read(const struct sf_source *s);
void sf_source_close(struct sf_source *s);

/* ---- output files (sf_output.c) ----
 * A regular file (or a new name) is written to TARGET.part, locked while it
 * is written so that a second writer of the same path is refused, fsync'ed
 * and renamed onto TARGET when complete; a device, FIFO or socket is written
 * in place; a symbolic link is followed (its target is replaced, the link
 * kept). An output that does not finish leaves TARGET.part, never a
 * half-written TARGET. */
enum { SF_OUTPUT_SEEKABLE = 1 }; /* refuse devices and FIFOs (HDF5 needs a file) */
struct sf_output {
    int fd;
    char *name;   /* as given, for messages */
    char *target; /* where the complete file goes (symbolic links followed) */
    char *part;   /* TARGET.part while writing; NULL when written in place */
};
enum sf_err sf_output_open(struct sf_output *o, const char *path, int flags);
const char *sf_output_name(const struct sf_output *o);
/* The file the bytes go to now: TARGET.part, or the device. */
const char *sf_output_file(const struct sf_output *o);
enum sf_err sf_output_write(struct sf_output *o, const void *buf, size_t n);
enum sf_err sf_output_sync(struct sf_output *o); /* fsync (a no-op for pipes) */
/* fsync, rename into place, fsync the directory, close (on failure the part is removed). */
enum sf_err sf_output_commit(struct sf_output *o);
void sf_output_keep(struct sf_output *o);  /* close, leaving TARGET.part for the user */
void sf_output_abort(struct sf_output *o); /* close and remove TARGET.part */
/* Whether a regular file is open as an input (an output must not replace it). */
int sf_io_is_input(dev_t dev, ino_t ino);
/* Register a descriptor being read (a regular file: its slot, else -1) and
 * remove it again (sf_reader_open / sf_reader_close). */
int sf_io_input_add(int fd);
void sf_io_input_remove(int slot);

/* ---- frame sinks ----
 * Every frame reaches the operating system as it is written (one write per
 * frame; gzip is flushed per frame), so a killed writer leaves its complete
 * frames and at most one torn frame, which the readers skip with a warning.
 * H5MD is flushed after the first frame and at every checkpoint. A
 * checkpoint (every 5 s of wall time by default, or sf_sink_set_checkpoint)
 * also syncs the file to disk. */
enum { SF_SINK_GZIP = 1 };
struct sf_sink;
/* path NULL or "-" = stdout (refused when stdout is a terminal). */
enum sf_err sf_sink_open(struct sf_sink **s, const char *path, int flags);
/* Seconds of wall time between checkpoints (0: after every frame). */
void sf_sink_set_checkpoint(struct sf_sink *s, double seconds);
enum sf_err sf_sink_write(struct sf_sink *s, const struct sf_frame *f);
enum sf_err sf_sink_flush(struct sf_sink *s); /* a checkpoint now */
/* The name the output has while it is written (PATH.part; the path itself
 * when written in place; "<stdout>"). */
const char *sf_sink_file(const struct sf_sink *s);
/* Whether a killed writer would leave at least one frame, and the step of
 * the last one (the stream: the last frame written; H5MD: the last flushed). */
int sf_sink_kept(const struct sf_sink *s, int64_t *step);
/* Finish: flush, sync, check errors, rename the part into place. Frees s. */
enum sf_err sf_sink_close(struct sf_sink *s);
/* Stop but keep what was written under sf_sink_file()'s name, for the user to
 * read or resume from (a failed write). Frees s. */
void sf_sink_keep(struct sf_sink *s);
/* Abandon: remove the part (stdout is just flushed). Frees s. */
void sf_sink_abort(struct sf_sink *s);

/* ---- atomic text outputs (tables, law files) ---- */
struct sf_outfile { FILE *fp; struct sf_output out; };
/* path NULL or "-" = stdout. */
enum sf_err sf_outfile_open(struct sf_outfile *o, const char *path);
enum sf_err sf_outfile_commit(struct sf_outfile *o);
void sf_outfile_abort(struct sf_outfile *o);

/* Checked close of stdout before exit 0 (sbase style; sf_output.c). */
enum sf_err sf_io_close_stdout(void);

/* ---- the stream codec (sf_stream.c) ---- */
/* Read one frame; `index` (0-based) names the frame in messages. SF_EOF
 * when the input ends cleanly before the frame starts. */
enum sf_err sf_stream_read(struct sf_reader *r, struct sf_frame *f, size_t index);
/* Serialize a frame into a malloc'd buffer. */
enum sf_err sf_stream_encode(const struct sf_frame *f, unsigned char **buf, size_t *len);

/* ---- LAMMPS text dump (sf_lammps.c) ---- */
enum sf_err sf_lammps_read(struct sf_reader *r, struct sf_frame *f, size_t index);
/* Timestep used for time = step x dt when a dump has no "ITEM: TIME"
 * (default 1; recorded in the frame as meta key sf.lammps_dt). */
void sf_lammps_set_timestep(double dt);

/* ---- LAMMPS data file, atom_style sphere (sf_lammps_data.c) ---- */
int sf_lammps_data_detect(const unsigned char *p, size_t n); /* the first bytes look like one */
enum sf_err sf_lammps_data_read(struct sf_reader *r, struct sf_frame *f, size_t index); /* one frame, then SF_EOF */

/* ---- H5MD (sf_h5md.c) ---- */
/* The first 8 bytes of an H5MD output until its first frame is on disk
 * whole (readers: a file with no frame yet). */
#define SF_H5MD_PLACEHOLDER "SFH5PART"
struct sf_h5md_reader;
enum sf_err sf_h5md_open_read(struct sf_h5md_reader **r, const char *path);
enum sf_err sf_h5md_read_next(struct sf_h5md_reader *r, struct sf_frame *f); /* SF_EOF at end */
void sf_h5md_close_read(struct sf_h5md_reader *r);
struct sf_h5md_writer;
/* Create (or truncate) an H5MD file and append frames to it. The file is
 * built in memory until the first sf_h5md_flush (or close) writes it in one
 * piece; after that frames go to the file on disk, which stays as of its last
 * flush whatever stops the writer. */
enum sf_err sf_h5md_create(struct sf_h5md_writer **w, const char *path);
/* The same, naming the file `name` in messages (the path a part file is for). */
enum sf_err sf_h5md_create_named(struct sf_h5md_writer **w, const char *path, const char *name);
enum sf_err sf_h5md_write(struct sf_h5md_writer *w, const struct sf_frame *f);
enum sf_err sf_h5md_flush(struct sf_h5md_writer *w);
enum sf_err sf_h5md_close(struct sf_h5md_writer *w);
/* Stop without closing (a close flushes, and after a write error a flush
 * can spoil the file's last good state): the file stays as of its last flush. */
void sf_h5md_abandon(struct sf_h5md_writer *w);

#endif
