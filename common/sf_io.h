/* sf_io: byte readers (with transparent gzip), frame sources with format
 * detection, frame sinks, and atomic output files.
 *
 * Input format is decided from the first bytes, never from the name:
 *   "SFFRAME"            sf binary stream (man sf-frame.5), possibly gzip'd
 *   "\x89HDF\r\n\x1a\n"  HDF5 file in H5MD layout (a named file only)
 *   "ITEM:"              LAMMPS text dump, possibly gzip'd
 *   "N atoms" in the header after a title line: LAMMPS data file (atom_style sphere)
 * Output: a path ending in .h5/.hdf5/.h5md is written as H5MD; anything else
 * (including stdout) as the stream. File outputs go to a temporary name and
 * are renamed into place by sf_sink_close / sf_outfile_commit. */
#ifndef SF_IO_H
#define SF_IO_H

#include <stdio.h>
#include <stddef.h>
#include "sf_frame.h"

/* ---- buffered byte reader over a file descriptor, gzip-aware ---- */
struct sf_reader;
/* path NULL or "-" means stdin. Does not detect gzip by itself. */
enum sf_err sf_reader_open(struct sf_reader **r, const char *path);
/* Switch to inflating a gzip stream from the current position. */
enum sf_err sf_reader_enable_gzip(struct sf_reader *r);
/* Make up to `want` bytes available without consuming them; returns how many
 * are (fewer only at end of input). */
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
int sf_reader_is_stdin(const struct sf_reader *r);
void sf_reader_close(struct sf_reader *r);

/* ---- frame sources ---- */
enum sf_format { SF_FORMAT_STREAM = 0, SF_FORMAT_H5MD, SF_FORMAT_LAMMPS, SF_FORMAT_LAMMPS_DATA };
const char *sf_format_name(enum sf_format f);

struct sf_source;
enum sf_err sf_source_open(struct sf_source **s, const char *path);
/* Read the next frame into f (freed first). SF_EOF when there is none. */
enum sf_err sf_source_next(struct sf_source *s, struct sf_frame *f);
enum sf_format sf_source_format(const struct sf_source *s);
const char *sf_source_name(const struct sf_source *s);
size_t sf_source_frames_read(const struct sf_source *s);
void sf_source_close(struct sf_source *s);

/* ---- frame sinks ---- */
enum { SF_SINK_GZIP = 1 };
struct sf_sink;
/* path NULL or "-" = stdout (refused when stdout is a terminal). */
enum sf_err sf_sink_open(struct sf_sink **s, const char *path, int flags);
enum sf_err sf_sink_write(struct sf_sink *s, const struct sf_frame *f);
enum sf_err sf_sink_flush(struct sf_sink *s);
/* Finish: flush, check errors, rename the temporary into place. Frees s. */
enum sf_err sf_sink_close(struct sf_sink *s);
/* Abandon: remove the temporary (stdout is just flushed). Frees s. */
void sf_sink_abort(struct sf_sink *s);
/* Finish but keep what was written so far (interrupted runs): same as close. */

/* ---- atomic text outputs (tables, law files) ---- */
struct sf_outfile { FILE *fp; char *path; char *tmp; };
/* path NULL or "-" = stdout. */
enum sf_err sf_outfile_open(struct sf_outfile *o, const char *path);
enum sf_err sf_outfile_commit(struct sf_outfile *o);
void sf_outfile_abort(struct sf_outfile *o);

/* 1 when path exists and is not a regular file (a device such as /dev/null,
 * a FIFO): outputs are then written in place, never renamed over it. */
int sf_io_is_special(const char *path);
/* Make a temporary sibling name "dir/.name.tmp.PID" (malloc'd). */
char *sf_io_temp_name(const char *path);
/* Checked close of stdout before exit 0 (sbase style). */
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
struct sf_h5md_reader;
enum sf_err sf_h5md_open_read(struct sf_h5md_reader **r, const char *path);
enum sf_err sf_h5md_read_next(struct sf_h5md_reader *r, struct sf_frame *f); /* SF_EOF at end */
void sf_h5md_close_read(struct sf_h5md_reader *r);
struct sf_h5md_writer;
/* Create (or truncate) an H5MD file and append frames to it. */
enum sf_err sf_h5md_create(struct sf_h5md_writer **w, const char *path);
enum sf_err sf_h5md_write(struct sf_h5md_writer *w, const struct sf_frame *f);
enum sf_err sf_h5md_flush(struct sf_h5md_writer *w);
enum sf_err sf_h5md_close(struct sf_h5md_writer *w);

#endif
