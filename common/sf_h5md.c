/* H5MD reader and writer (man sf-frame.5, "H5MD LAYOUT").
 *
 *   /h5md                      attr version [1,1]; author/ (name), creator/ (name "sf", version)
 *   /particles/all/box         attrs dimension 3, boundary ["periodic" x3]
 *   /particles/all/box/edges   step [F] i64, time [F] f64, value [F,3,3] f64 (diagonal) sf_unit "a"
 *   /particles/all/FIELD       step, time, value [F,N] (1 component) or [F,N,C], sf_unit attr;
 *                              one chunk per frame; created in field order (tracked)
 *   /observables/sf_boundary   value [F,W] text "periodic" | "lees-edwards"
 *   /observables/sf_le_offset  value [F] f64 [a]
 *   /observables/sf_shear_rate value [F] f64 [1/time]
 *   /observables/sf_meta       value [F,W] text: "key value\n" lines (values escaped as in the stream)
 *   /parameters/sf/scene       value [F,W] text (a null string when the frame has no scene)
 *   /parameters/sf/history     value [F,W] text (likewise)
 * Text is a row of W bytes (u8) per frame, the UTF-8 string and NUL padding
 * (text_create says why not variable-length strings); a null string is the
 * row 00 01 00 ... . Files from older sf hold [F] variable-length strings
 * instead, which the reader still takes.
 * Every time-dependent element has its own step and time datasets. A file
 * holds a fixed particle count and a fixed set of fields. Field names that
 * are not valid link names ('/', '%', a leading '.', "box") are
 * percent-encoded. */
#include "sf_io.h"

#include <errno.h>
#include <fcntl.h>
#include <hdf5.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#ifndef SF_VERSION
#define SF_VERSION "unknown"
#endif

#define PARTICLES "/particles/all"
#define SCALAR_CHUNK 256
/* Reading: a dataset may declare at most this many times the bytes it
 * stores (deflate's largest ratio is 1032:1), plus a little, so that a small
 * file cannot make a reader allocate more than the file can hold. */
#define MAX_COMPRESSION 1032.0
#define DECLARED_SLACK 1048576.0
#define MAX_SCALAR_AXIS_ROWS (1u << 24) /* rows of an element whose step is a scalar interval */
#define TEXT_CHUNK_BYTES 1024    /* a text element's chunk: rows x columns */
#define TEXT_CHUNK_COLUMNS 256   /* at most */
#define TEXT_NULL_MARK 1         /* byte 1 of a null string's row (byte 0 is NUL) */

static void quiet_hdf5(void)
{
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
}

static void reclaim(hid_t type, hid_t space, void *buf)
{
#if H5_VERSION_GE(1, 12, 0)
    H5Treclaim(type, space, H5P_DEFAULT, buf);
#else
    H5Dvlen_reclaim(type, space, H5P_DEFAULT, buf);
#endif
}

static hid_t string_type(void)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8);
    return t;
}

static hid_t file_type_of(enum sf_dtype t)
{
    return t == SF_DTYPE_F64 ? H5T_IEEE_F64LE : t == SF_DTYPE_I32 ? H5T_STD_I32LE : H5T_STD_I64LE;
}

static hid_t mem_type_of(enum sf_dtype t)
{
    return t == SF_DTYPE_F64 ? H5T_NATIVE_DOUBLE : t == SF_DTYPE_I32 ? H5T_NATIVE_INT32 : H5T_NATIVE_INT64;
}

static int set_string_attr(hid_t obj, const char *name, const char *value)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, strlen(value) + 1);
    H5Tset_strpad(t, H5T_STR_NULLTERM);
    H5Tset_cset(t, H5T_CSET_ASCII);
    hid_t s = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(obj, name, t, s, H5P_DEFAULT, H5P_DEFAULT);
    int ok = a >= 0 && H5Awrite(a, t, value) >= 0;
    if (a >= 0) H5Aclose(a);
    H5Sclose(s);
    H5Tclose(t);
    return ok;
}

/* Reads a string attribute (fixed or variable length) into out; 0 if absent. */
static int get_string_attr(hid_t obj, const char *name, char *out, size_t cap)
{
    out[0] = '\0';
    if (H5Aexists(obj, name) <= 0) return 0;
    hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
    if (a < 0) return 0;
    hid_t t = H5Aget_type(a), s = H5Aget_space(a);
    int ok = 0;
    if (H5Tget_class(t) == H5T_STRING && H5Sget_simple_extent_npoints(s) == 1) {
        if (H5Tis_variable_str(t) > 0) {
            char *v = NULL;
            hid_t mt = string_type();
            if (H5Aread(a, mt, &v) >= 0 && v) {
                snprintf(out, cap, "%s", v);
                ok = 1;
            }
            if (v) reclaim(mt, s, &v);
            H5Tclose(mt);
        } else {
            size_t n = H5Tget_size(t);
            char *v = calloc(n + 1, 1);
            hid_t mt = H5Tcopy(t);
            if (v && H5Aread(a, mt, v) >= 0) {
                snprintf(out, cap, "%s", v);
                ok = 1;
            }
            H5Tclose(mt);
            free(v);
        }
    }
    H5Tclose(t);
    H5Sclose(s);
    H5Aclose(a);
    return ok;
}

static int set_int_attr(hid_t obj, const char *name, int rank, const hsize_t *dims, const int *values)
{
    hid_t s = rank ? H5Screate_simple(rank, dims, NULL) : H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(obj, name, H5T_STD_I32LE, s, H5P_DEFAULT, H5P_DEFAULT);
    int ok = a >= 0 && H5Awrite(a, H5T_NATIVE_INT, values) >= 0;
    if (a >= 0) H5Aclose(a);
    H5Sclose(s);
    return ok;
}

/* Link name for a field (percent-encoding what HDF5 or H5MD reserves). */
static void encode_name(const char *name, char *out, size_t cap)
{
    size_t k = 0;
    int reserve = !strcmp(name, "box");
    for (size_t i = 0; name[i] && k + 4 < cap; i++) {
        unsigned char c = (unsigned char)name[i];
        if (c == '/' || c == '%' || (i == 0 && (c == '.' || reserve))) k += (size_t)snprintf(out + k, cap - k, "%%%02X", c);
        else out[k++] = (char)c;
    }
    out[k] = '\0';
}

static int hexval(int c)
{
    return c >= '0' && c <= '9' ? c - '0' : c >= 'A' && c <= 'F' ? c - 'A' + 10 : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
}

static void decode_name(const char *link, char *out, size_t cap)
{
    size_t k = 0;
    for (size_t i = 0; link[i] && k + 1 < cap; i++) {
        int h, l;
        if (link[i] == '%' && (h = hexval(link[i + 1])) >= 0 && (l = hexval(link[i + 2])) >= 0) {
            out[k++] = (char)(h * 16 + l);
            i += 2;
        } else {
            out[k++] = link[i];
        }
    }
    out[k] = '\0';
}

/* ------------------------------------------------------------------ writer */

/* A time-dependent element: group with step, time and value datasets. */
struct elem {
    hid_t group, step, time, value;
    hid_t mem_type;
    int rank;          /* of value, including the frame axis */
    hsize_t dims[3];   /* current extent of value */
    int text;          /* value is [F,W] bytes (text_create) */
    /* what a frame must match (fields only) */
    char name[SF_NAME_MAX];
    enum sf_dtype dtype;
    int n_components;
    char unit[SF_UNIT_MAX];
};

enum { OBS_BOUNDARY, OBS_OFFSET, OBS_RATE, OBS_META, PAR_SCENE, PAR_HISTORY, N_EXTRA };

struct sf_h5md_writer {
    hid_t file;
    char *path;              /* the name messages use */
    char *disk;              /* the file on disk */
    int in_memory;           /* not yet on disk: the file is in memory until its first flush */
    size_t n_frames;
    size_t n_particles;
    struct elem box;
    struct elem extra[N_EXTRA];
    struct elem *fields;
    size_t n_fields;
};

static void elem_close(struct elem *e)
{
    if (e->value > 0) H5Dclose(e->value);
    if (e->time > 0) H5Dclose(e->time);
    if (e->step > 0) H5Dclose(e->step);
    if (e->group > 0) H5Gclose(e->group);
    e->value = e->time = e->step = e->group = 0;
}

/* A dataset of `rank` dims, the first (frames) empty and unlimited; inner =
 * the other dims; chunked by chunk0 frames and all of the inner dims, or by
 * `chunk` when given. */
static hid_t extendible(hid_t loc, const char *name, hid_t type, int rank, const hsize_t *inner, hsize_t chunk0,
                        const hsize_t *chunk_given)
{
    hsize_t dims[3] = {0, 0, 0}, maxdims[3] = {H5S_UNLIMITED, H5S_UNLIMITED, H5S_UNLIMITED}, chunk[3] = {chunk0, 1, 1};
    for (int i = 1; i < rank; i++) {
        dims[i] = inner[i - 1];
        chunk[i] = chunk_given ? chunk_given[i] : inner[i - 1] ? inner[i - 1] : 1;
        if (i == 2) maxdims[i] = inner[i - 1];
    }
    if (chunk_given) chunk[0] = chunk_given[0];
    hid_t space = H5Screate_simple(rank, dims, maxdims);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, rank, chunk);
    /* a checksum per chunk, so that silent corruption is detected on reading */
    H5Pset_fletcher32(dcpl);
    H5Pset_obj_track_times(dcpl, 0);
    hid_t d = H5Dcreate2(loc, name, type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    H5Pclose(dcpl);
    H5Sclose(space);
    return d;
}

/* Create element `name` under loc: value has `rank` dims (frame axis first);
 * inner = the other dims; chunk as for extendible. */
static int elem_create_chunked(struct elem *e, hid_t loc, const char *name, hid_t file_type, hid_t mem_type, int rank,
                               const hsize_t *inner, const char *unit, const hsize_t *chunk)
{
    memset(e, 0, sizeof *e);
    e->group = H5Gcreate2(loc, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (e->group < 0) return 0;
    e->step = extendible(e->group, "step", H5T_STD_I64LE, 1, NULL, SCALAR_CHUNK, NULL);
    e->time = extendible(e->group, "time", H5T_IEEE_F64LE, 1, NULL, SCALAR_CHUNK, NULL);
    e->value = extendible(e->group, "value", file_type, rank, inner, rank == 1 ? SCALAR_CHUNK : 1, chunk);
    if (e->step < 0 || e->time < 0 || e->value < 0) return 0;
    /* sf's units are reduced (a, time = rho a^2/eta): they are not H5MD unit
     * strings (where "a" would mean a year), so they go in "sf_unit" and the
     * H5MD "unit" attribute is left out, as for dimensionless data */
    if (!set_string_attr(e->time, "sf_unit", "time")) return 0;
    if (unit && unit[0] && !set_string_attr(e->value, "sf_unit", unit)) return 0;
    e->mem_type = mem_type;
    e->rank = rank;
    for (int i = 1; i < rank; i++) e->dims[i] = inner[i - 1];
    return 1;
}

static int elem_create(struct elem *e, hid_t loc, const char *name, hid_t file_type, hid_t mem_type, int rank,
                       const hsize_t *inner, const char *unit)
{
    return elem_create_chunked(e, loc, name, file_type, mem_type, rank, inner, unit, NULL);
}

/* Bytes a row needs for s: the string and its NUL, and room for the null mark. */
static hsize_t text_width(const char *s)
{
    size_t n = s ? strlen(s) + 1 : 0;
    return n > TEXT_NULL_MARK + 1 ? (hsize_t)n : TEXT_NULL_MARK + 1;
}

/* A time-dependent text element (boundary, metadata, scene, history), value
 * [F, W] bytes: per frame the UTF-8 string, NUL-padded to W, the longest
 * string so far and its NUL (a longer one widens dim 1 with H5Dset_extent;
 * the rows before read as padded with NULs). Not a variable-length string,
 * as sf wrote before: those live in the file's global heap, whose
 * collections HDF5 writes as metadata at a flush, after the chunks of heap
 * IDs that point into them, so a writer killed inside a flush can leave IDs
 * into a collection that is not on disk as they say, and HDF5 1.10 reading
 * such an ID never returns (H5HG_read spinning on a collection whose free
 * space reads as 0 bytes). Bytes in a chunk point nowhere: a row killed in
 * its flush has no chunk (missing_row) or is the row the writer wrote, and
 * the chunks carry Fletcher32 like the numbers. Chunks are [R, C]: C the
 * first row's width rounded up to a power of two, 16 to 256 bytes, and R*C
 * = TEXT_CHUNK_BYTES, so that a file of a few frames stays small (a
 * 943-byte metadata row spans 4 chunks of 4 rows x 256 bytes: 1 kB a frame
 * on disk, as much as the string and its heap ID took). No compression: a chunk must keep
 * its size (disk_access). The attribute sf_text names the layout. */
static int text_create(struct elem *e, hid_t loc, const char *name, const char *first)
{
    hsize_t width = text_width(first), chunk[2] = {0, 16};
    while (chunk[1] < width && chunk[1] < TEXT_CHUNK_COLUMNS) chunk[1] *= 2;
    chunk[0] = TEXT_CHUNK_BYTES / chunk[1];
    if (!elem_create_chunked(e, loc, name, H5T_STD_U8LE, H5T_NATIVE_UCHAR, 2, &width, NULL, chunk)) return 0;
    e->text = 1;
    return set_string_attr(e->value, "sf_text", "utf-8, NUL-padded; 00 01 00...: null");
}

/* A transfer property list whose conversion buffer is the size of the data,
 * not HDF5's default 1 MB, which it allocates and clears on every read or
 * write through a filter or a conversion (9x the time of a whole run at 200
 * particles). */
static hid_t transfer(size_t bytes)
{
    hid_t dxpl = H5Pcreate(H5P_DATASET_XFER);
    if (dxpl >= 0) H5Pset_buffer(dxpl, bytes > 4096 ? bytes : 4096, NULL, NULL);
    return dxpl;
}

/* Append one frame's slab [1, dims...] of `data` to dataset d at row `row`. */
static int append_row(hid_t d, hid_t mem_type, int rank, hsize_t *dims, const void *data)
{
    hsize_t row = dims[0];
    dims[0] = row + 1;
    if (H5Dset_extent(d, dims) < 0) return 0;
    hsize_t start[3] = {row, 0, 0}, count[3] = {1, 1, 1};
    hsize_t n = 1;
    for (int i = 1; i < rank; i++) n *= (count[i] = dims[i]);
    if (n == 0) return 1;
    hid_t fs = H5Dget_space(d);
    hid_t ms = H5Screate_simple(rank, count, NULL);
    hid_t dxpl = transfer((size_t)n * H5Tget_size(mem_type));
    int ok = fs >= 0 && ms >= 0 && dxpl >= 0 && H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL) >= 0 &&
             H5Dwrite(d, mem_type, ms, fs, dxpl, data) >= 0;
    if (dxpl >= 0) H5Pclose(dxpl);
    if (ms >= 0) H5Sclose(ms);
    if (fs >= 0) H5Sclose(fs);
    return ok;
}

static int elem_append(struct elem *e, int64_t step, double time, const void *data)
{
    hsize_t d1[1] = {e->dims[0]};
    if (!append_row(e->step, H5T_NATIVE_INT64, 1, d1, &step)) return 0;
    d1[0] = e->dims[0];
    if (!append_row(e->time, H5T_NATIVE_DOUBLE, 1, d1, &time)) return 0;
    return append_row(e->value, e->mem_type, e->rank, e->dims, data);
}

/* Row `s` (NULL: the null string) at the end of text element e. */
static int text_append(struct elem *e, int64_t step, double time, const char *s)
{
    hsize_t width = text_width(s);
    if (width > e->dims[1]) e->dims[1] = width;
    unsigned char *row = calloc((size_t)e->dims[1], 1);
    if (!row) return 0;
    if (s) memcpy(row, s, strlen(s));
    else row[TEXT_NULL_MARK] = 1;
    int ok = elem_append(e, step, time, row);
    free(row);
    return ok;
}

static enum sf_err werr(const struct sf_h5md_writer *w, const char *what)
{
    return sf_err_set(SF_ERR_IO, "%s: frame %zu: cannot write %s (HDF5 error%s%s)", w->path, w->n_frames, what,
                      errno ? ": " : "", errno ? strerror(errno) : "");
}

/* (errno, when HDF5 leaves it, is the write's) */
static enum sf_err flush_error(const struct sf_h5md_writer *w)
{
    return sf_err_set(SF_ERR_IO, "%s: write failed%s%s (HDF5 flush)", w->path, errno ? ": " : "", errno ? strerror(errno) : "");
}

/* Room on disk before a flush. HDF5 writes the file's new end of allocation
 * into the superblock and refuses to open a file shorter than that, so a
 * flush that ran out of space half-way would leave a file no one can open.
 * The room reserved first (the end of allocation now, plus the metadata
 * cache: a flush allocates at most for what it writes), a full disk fails
 * here and the file stays as of its last flush. The slack goes at close
 * (trim). */
static enum sf_err reserve(const struct sf_h5md_writer *w)
{
    haddr_t eoa = 0;
    size_t max_size = 0, min_clean = 0, cur_size = 0;
    int n_entries = 0;
    if (H5Fget_eoa(w->file, &eoa) < 0 || eoa == 0) return SF_OK; /* nothing to go by */
    H5Fget_mdc_size(w->file, &max_size, &min_clean, &cur_size, &n_entries);
    int fd = open(w->disk, O_WRONLY | O_CLOEXEC);
    if (fd < 0) return sf_err_set(SF_ERR_IO, "%s: cannot open: %s", w->path, strerror(errno));
    double want = (double)eoa + (double)cur_size;
    int r = posix_fallocate(fd, 0, (off_t)want);
    close(fd);
    if (r == 0 || r == EINVAL || r == EOPNOTSUPP) return SF_OK;
    return sf_err_set(SF_ERR_IO, "%s: write failed: %s (no room for the next %.0f bytes of the HDF5 file)", w->path,
                      strerror(r), want);
}

/* After the close: the file ends where HDF5's allocation does. */
static void trim(const char *path)
{
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    haddr_t eoa = 0;
    int ok = f >= 0 && H5Fget_eoa(f, &eoa) >= 0 && eoa > 0;
    if (f >= 0) H5Fclose(f);
    struct stat st;
    if (ok && stat(path, &st) == 0 && (double)st.st_size > (double)eoa && truncate(path, (off_t)eoa) != 0) { /* slack stays */ }
}

/* File access for the file on disk. A writer killed (or stopped by a full
 * disk) leaves the file as of its last flush: no metadata is written between
 * flushes (no cache evictions), and appending frames frees no file space that
 * a later allocation could reuse (chunks keep their size, Fletcher32 being
 * the only filter), so nothing written after a flush overwrites what that
 * flush's metadata points to. (The default file space strategy keeps the
 * version 0 superblock that every HDF5 reads.) */
static hid_t disk_access(void)
{
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    H5AC_cache_config_t mdc;
    mdc.version = H5AC__CURR_CACHE_CONFIG_VERSION;
    if (H5Pget_mdc_config(fapl, &mdc) >= 0) {
        mdc.incr_mode = H5C_incr__off;
        mdc.flash_incr_mode = H5C_flash_incr__off;
        mdc.decr_mode = H5C_decr__off;
        mdc.evictions_enabled = 0;
        H5Pset_mdc_config(fapl, &mdc);
    }
    return fapl;
}

static int elem_reopen(struct elem *e, hid_t file, const char *group)
{
    e->group = H5Gopen2(file, group, H5P_DEFAULT);
    if (e->group < 0) return 0;
    e->step = H5Dopen2(e->group, "step", H5P_DEFAULT);
    e->time = H5Dopen2(e->group, "time", H5P_DEFAULT);
    e->value = H5Dopen2(e->group, "value", H5P_DEFAULT);
    return e->step >= 0 && e->time >= 0 && e->value >= 0;
}

/* The in-memory file goes to disk in one write; the writer carries on with
 * the file on disk. */
static enum sf_err go_to_disk(struct sf_h5md_writer *w)
{
    errno = 0;
    if (H5Fflush(w->file, H5F_SCOPE_GLOBAL) < 0) return flush_error(w);
    ssize_t size = H5Fget_file_image(w->file, NULL, 0);
    unsigned char *image = size > 0 ? malloc((size_t)size) : NULL;
    if (!image || H5Fget_file_image(w->file, image, (size_t)size) != size) {
        free(image);
        return sf_err_set(SF_ERR_IO, "%s: cannot take the HDF5 file image", w->path);
    }
    /* the groups each element lives in, to open them again */
    size_t n = 1 + N_EXTRA + w->n_fields;
    char (*where)[512] = calloc(n, sizeof *where);
    struct elem **all = calloc(n, sizeof *all);
    enum sf_err e = SF_OK;
    if (!where || !all) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
    all[0] = &w->box;
    for (int i = 0; i < N_EXTRA; i++) all[1 + i] = &w->extra[i];
    for (size_t k = 0; k < w->n_fields; k++) all[1 + N_EXTRA + k] = &w->fields[k];
    for (size_t i = 0; i < n; i++)
        if (all[i]->group > 0 && H5Iget_name(all[i]->group, where[i], sizeof where[i]) <= 0) where[i][0] = '\0';
    int fd = open(w->disk, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (fd < 0) { e = sf_err_set(SF_ERR_IO, "%s: cannot open: %s", w->path, strerror(errno)); goto done; }
    int r = posix_fallocate(fd, 0, (off_t)size); /* room first */
    if (r && r != EINVAL && r != EOPNOTSUPP) {
        e = sf_err_set(SF_ERR_IO, "%s: write failed: %s", w->path, strerror(r));
        if (ftruncate(fd, 0) != 0) { /* nothing more to do */ }
        close(fd);
        goto done;
    }
    /* the image with SF_H5MD_PLACEHOLDER for the HDF5 signature, synced, and
     * then the signature: a writer stopped in between leaves a file that
     * readers know holds no frame yet (not a damaged HDF5 file) */
    unsigned char signature[8];
    memcpy(signature, image, 8);
    memcpy(image, SF_H5MD_PLACEHOLDER, 8);
    for (size_t done = 0; done < (size_t)size;) {
        ssize_t k = write(fd, image + done, (size_t)size - done);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) { e = sf_err_set(SF_ERR_IO, "%s: write failed: %s", w->path, k < 0 ? strerror(errno) : "no progress"); break; }
        done += (size_t)k;
    }
    if (!e && (fsync(fd) != 0 || pwrite(fd, signature, 8, 0) != 8))
        e = sf_err_set(SF_ERR_IO, "%s: write failed: %s", w->path, strerror(errno));
    if (close(fd) != 0 && !e) e = sf_err_set(SF_ERR_IO, "%s: write failed: %s", w->path, strerror(errno));
    if (e) goto done;
    for (size_t i = 0; i < n; i++) elem_close(all[i]);
    H5Fclose(w->file);
    w->in_memory = 0;
    hid_t fapl = disk_access();
    w->file = H5Fopen(w->disk, H5F_ACC_RDWR, fapl);
    H5Pclose(fapl);
    if (w->file < 0) { e = sf_err_set(SF_ERR_IO, "%s: cannot open the HDF5 file again", w->path); goto done; }
    for (size_t i = 0; i < n; i++)
        if (where[i][0] && !elem_reopen(all[i], w->file, where[i])) {
            e = sf_err_set(SF_ERR_IO, "%s: cannot open %s again", w->path, where[i]);
            break;
        }
done:
    free(image);
    free(where);
    free(all);
    return e;
}

enum sf_err sf_h5md_create(struct sf_h5md_writer **out, const char *path)
{
    return sf_h5md_create_named(out, path, path);
}

enum sf_err sf_h5md_create_named(struct sf_h5md_writer **out, const char *path, const char *name)
{
    quiet_hdf5();
    struct sf_h5md_writer *w = calloc(1, sizeof *w);
    if (!w || !(w->path = strdup(name))) { free(w); return sf_err_set(SF_ERR_NOMEM, "out of memory"); }
    if (!(w->disk = strdup(path))) { free(w->path); free(w); return sf_err_set(SF_ERR_NOMEM, "out of memory"); }
    /* Until its first flush the file is built in memory and then written in
     * one piece (go_to_disk), so that the file on disk is at every moment
     * empty, marked as holding no frame yet, or a valid HDF5 file; see
     * disk_access() for after. */
    hid_t fapl = disk_access();
    H5Pset_fapl_core(fapl, 1 << 20, 0);
    w->file = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
    w->in_memory = 1;
    H5Pclose(fapl);
    if (w->file < 0) {
        enum sf_err e = sf_err_set(SF_ERR_IO, "%s: cannot create HDF5 file", name);
        free(w->disk);
        free(w->path);
        free(w);
        return e;
    }
    int ok = 1;
    hid_t h5md = H5Gcreate2(w->file, "/h5md", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    hsize_t two = 2;
    int version[2] = {1, 1};
    ok = ok && h5md >= 0 && set_int_attr(h5md, "version", 1, &two, version);
    hid_t author = h5md >= 0 ? H5Gcreate2(h5md, "author", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT) : -1;
    const char *user = getenv("USER");
    ok = ok && author >= 0 && set_string_attr(author, "name", user && user[0] ? user : "unknown");
    hid_t creator = h5md >= 0 ? H5Gcreate2(h5md, "creator", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT) : -1;
    ok = ok && creator >= 0 && set_string_attr(creator, "name", "sf") && set_string_attr(creator, "version", SF_VERSION);
    if (creator >= 0) H5Gclose(creator);
    if (author >= 0) H5Gclose(author);
    if (h5md >= 0) H5Gclose(h5md);
    *out = w;
    if (!ok) {
        enum sf_err e = sf_err_set(SF_ERR_IO, "%s: cannot write the /h5md group", name);
        sf_h5md_close(w);
        *out = NULL;
        return e;
    }
    return SF_OK;
}

static int write_boundary_attr(hid_t box)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, 9);
    H5Tset_strpad(t, H5T_STR_NULLTERM);
    hsize_t three = 3;
    hid_t s = H5Screate_simple(1, &three, NULL);
    hid_t a = H5Acreate2(box, "boundary", t, s, H5P_DEFAULT, H5P_DEFAULT);
    char v[3][9] = {"periodic", "periodic", "periodic"};
    int ok = a >= 0 && H5Awrite(a, t, v) >= 0;
    if (a >= 0) H5Aclose(a);
    H5Sclose(s);
    H5Tclose(t);
    return ok;
}

/* Lay out the file from the first frame; texts: its text elements' values
 * (for their chunk size). */
static enum sf_err layout(struct sf_h5md_writer *w, const struct sf_frame *f, const char *const *texts)
{
    hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
    H5Pset_link_creation_order(gcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    hid_t all = H5Gcreate2(w->file, PARTICLES, lcpl, gcpl, H5P_DEFAULT);
    hid_t obs = H5Gcreate2(w->file, "/observables", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    hid_t par = H5Gcreate2(w->file, "/parameters/sf", lcpl, H5P_DEFAULT, H5P_DEFAULT);
    H5Pclose(lcpl);
    H5Pclose(gcpl);
    enum sf_err e = SF_OK;
    if (all < 0 || obs < 0 || par < 0) { e = werr(w, "the group layout"); goto done; }
    hid_t box = H5Gcreate2(all, "box", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    int dim = 3, ok = box >= 0 && set_int_attr(box, "dimension", 0, NULL, &dim) && write_boundary_attr(box);
    hsize_t m33[2] = {3, 3}, none[1] = {0};
    ok = ok && elem_create(&w->box, box, "edges", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 3, m33, "a");
    if (box >= 0) H5Gclose(box);
    if (!ok) { e = werr(w, "the box"); goto done; }
    static const char *const names[N_EXTRA] = {"sf_boundary", "sf_le_offset", "sf_shear_rate", "sf_meta", "scene", "history"};
    for (int i = 0; i < N_EXTRA; i++) {
        hid_t loc = i >= PAR_SCENE ? par : obs;
        int ok_i = i == OBS_OFFSET || i == OBS_RATE
                       ? elem_create(&w->extra[i], loc, names[i], H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, none,
                                     i == OBS_OFFSET ? "a" : "1/time")
                       : text_create(&w->extra[i], loc, names[i], texts[i]);
        if (!ok_i) {
            e = werr(w, names[i]);
            goto done;
        }
    }
    w->fields = calloc(f->n_fields ? f->n_fields : 1, sizeof *w->fields);
    if (!w->fields) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
    for (size_t k = 0; k < f->n_fields; k++) {
        const struct sf_field *fl = &f->fields[k];
        struct elem *el = &w->fields[k];
        char link[3 * SF_NAME_MAX + 1];
        encode_name(fl->name, link, sizeof link);
        hsize_t inner[2] = {f->n_particles, (hsize_t)fl->n_components};
        if (!elem_create(el, all, link, file_type_of(fl->dtype), mem_type_of(fl->dtype), fl->n_components == 1 ? 2 : 3,
                         inner, fl->unit)) {
            char msg[SF_NAME_MAX + 16];
            snprintf(msg, sizeof msg, "field '%s'", fl->name);
            e = werr(w, msg);
            elem_close(el);
            goto done;
        }
        w->n_fields++;
        snprintf(el->name, sizeof el->name, "%s", fl->name);
        snprintf(el->unit, sizeof el->unit, "%s", fl->unit);
        el->dtype = fl->dtype;
        el->n_components = fl->n_components;
    }
    w->n_particles = f->n_particles;
done:
    if (par >= 0) H5Gclose(par);
    if (obs >= 0) H5Gclose(obs);
    if (all >= 0) H5Gclose(all);
    return e;
}

/* "key value\n" lines, values escaped as in the stream. */
static char *meta_text(const struct sf_frame *f)
{
    size_t n = 1;
    for (size_t i = 0; i < f->n_meta; i++) n += strlen(f->meta[i].key) + 2 * strlen(f->meta[i].value) + 2;
    char *s = malloc(n), *p = s;
    if (!s) return NULL;
    for (size_t i = 0; i < f->n_meta; i++) {
        p += sprintf(p, "%s ", f->meta[i].key);
        for (const char *v = f->meta[i].value; *v; v++) {
            if (*v == '\\') { *p++ = '\\'; *p++ = '\\'; }
            else if (*v == '\n') { *p++ = '\\'; *p++ = 'n'; }
            else if (*v == '\r') { *p++ = '\\'; *p++ = 'r'; }
            else *p++ = *v;
        }
        *p++ = '\n';
    }
    *p = '\0';
    return s;
}

/* Whether frame f fits the file laid out from the first frame. */
static enum sf_err check_same(const struct sf_h5md_writer *w, const struct sf_frame *f)
{
    if (f->n_particles != w->n_particles)
        return sf_err_set(SF_ERR_FORMAT, "%s: frame %zu has %zu particles, but the file holds %zu "
                          "(an H5MD file holds a fixed particle count)", w->path, w->n_frames, f->n_particles, w->n_particles);
    int same = f->n_fields == w->n_fields;
    for (size_t k = 0; same && k < f->n_fields; k++) {
        const struct sf_field *fl = &f->fields[k];
        const struct elem *el = &w->fields[k];
        same = !strcmp(fl->name, el->name) && fl->dtype == el->dtype && fl->n_components == el->n_components &&
               !strcmp(fl->unit, el->unit);
    }
    if (!same)
        return sf_err_set(SF_ERR_FORMAT, "%s: frame %zu: its fields differ from the first frame's "
                          "(an H5MD file holds a fixed set of fields)", w->path, w->n_frames);
    return SF_OK;
}

/* Frame f's row of every element; texts: its text elements' values. */
static enum sf_err write_rows(struct sf_h5md_writer *w, const struct sf_frame *f, const char *const *texts)
{
    double m[9] = {f->box[0], 0, 0, 0, f->box[1], 0, 0, 0, f->box[2]};
    if (!elem_append(&w->box, f->step, f->time, m)) return werr(w, "the box");
    for (int i = 0; i < N_EXTRA; i++) {
        struct elem *x = &w->extra[i];
        int ok = x->text ? text_append(x, f->step, f->time, texts[i])
                         : elem_append(x, f->step, f->time, i == OBS_OFFSET ? &f->le_offset : &f->shear_rate);
        if (!ok) return werr(w, "the frame metadata");
    }
    for (size_t k = 0; k < f->n_fields; k++)
        if (!elem_append(&w->fields[k], f->step, f->time, f->fields[k].data)) {
            char msg[SF_NAME_MAX + 16];
            snprintf(msg, sizeof msg, "field '%s'", f->fields[k].name);
            return werr(w, msg);
        }
    return SF_OK;
}

enum sf_err sf_h5md_write(struct sf_h5md_writer *w, const struct sf_frame *f)
{
    enum sf_err e;
    if (!isfinite(f->time) || !isfinite(f->le_offset) || !isfinite(f->shear_rate) || !isfinite(f->box[0]) ||
        !isfinite(f->box[1]) || !isfinite(f->box[2]))
        return sf_err_set(SF_ERR_NUMERIC, "%s: frame %zu: time, box, offset or shear rate is not finite: not written", w->path,
                          w->n_frames);
    errno = 0; /* a write error's errno is then the message's */
    const char *boundary = f->boundary == SF_BOUNDARY_LEES_EDWARDS ? "lees-edwards" : "periodic";
    char *meta = meta_text(f);
    if (!meta) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    const char *texts[N_EXTRA] = {boundary, NULL, NULL, meta, f->scene, f->history};
    e = w->n_frames == 0 ? layout(w, f, texts) : check_same(w, f);
    if (!e) e = write_rows(w, f, texts);
    free(meta);
    if (!e) w->n_frames++;
    return e;
}

enum sf_err sf_h5md_flush(struct sf_h5md_writer *w)
{
    if (w->in_memory) return go_to_disk(w);
    enum sf_err e = reserve(w);
    if (e) return e;
    errno = 0;
    if (H5Fflush(w->file, H5F_SCOPE_GLOBAL) < 0) return flush_error(w);
    return SF_OK;
}

void sf_h5md_abandon(struct sf_h5md_writer *w)
{
    /* no close: that would flush, and a flush that fails half-way can spoil
     * the file's last good state; the handles go with the process (sf tools
     * tell HDF5 not to close files at exit: sf_tool_init) */
    if (!w) return;
    free(w->fields);
    free(w->disk);
    free(w->path);
    free(w);
}

enum sf_err sf_h5md_close(struct sf_h5md_writer *w)
{
    if (!w) return SF_OK;
    enum sf_err e = SF_OK;
    /* flushed first: when that fails the file is left as it is, not closed */
    if (w->file >= 0 && w->in_memory) e = go_to_disk(w);
    else if (w->file >= 0 && !(e = reserve(w)) && (errno = 0, H5Fflush(w->file, H5F_SCOPE_GLOBAL) < 0))
        e = flush_error(w);
    if (e) { sf_h5md_abandon(w); return e; }
    elem_close(&w->box);
    for (int i = 0; i < N_EXTRA; i++) elem_close(&w->extra[i]);
    for (size_t k = 0; k < w->n_fields; k++) elem_close(&w->fields[k]);
    free(w->fields);
    if (w->file >= 0 && H5Fclose(w->file) < 0) e = sf_err_set(SF_ERR_IO, "%s: cannot close HDF5 file (write failed)", w->path);
    if (!e) trim(w->disk);
    free(w->disk);
    free(w->path);
    free(w);
    return e;
}

/* ------------------------------------------------------------------ reader */

/* A data element being read: time-dependent (steps known) or fixed. */
struct relem {
    hid_t value;
    int fixed;           /* no step/time: the same value every frame */
    int rank;            /* of value */
    hsize_t dims[3];
    int64_t *steps;      /* time-dependent: step of each row */
    double *times;
    size_t n_rows;
    size_t cursor;       /* last row matched, to search from */
    double declared, stored; /* [bytes] the dataset's extent and what the file holds of it */
    hsize_t chunk0, chunk1;  /* rows per chunk (0: not chunked); columns per chunk */
    int text;                /* 1-byte integers with one dim besides the frames': text rows (text_create) */
    int unchecked;           /* its step or time chunk failed its checksum and was read without it (sf's own file) */
    /* fields */
    char name[SF_NAME_MAX];
    enum sf_dtype dtype;
    int n_components;
    char unit[SF_UNIT_MAX];
};

struct sf_h5md_reader {
    hid_t file;
    char *path;
    size_t frame, n_frames, n_particles;
    const struct relem *ref;      /* gives the frames: box edges or the first time-dependent field, or NULL */
    struct relem edges;           /* box edges: [F,3], [F,3,3], [3] or [3,3] */
    struct relem extra[N_EXTRA];  /* value < 0 when absent */
    struct relem *fields;
    size_t n_fields;
    int own;                      /* written by sf: every element has a row per frame */
    haddr_t eoa;                  /* the file's end of allocation (0: unknown) */
    int fd;                       /* the file, to check older sf's heap IDs with (heap_row_readable), or -1 */
    uint64_t fd_size;             /* [bytes] its size */
    size_t sizeof_addr, sizeof_size; /* [bytes] the file's addresses and lengths */
};

static void relem_close(struct relem *e)
{
    if (e->value > 0) H5Dclose(e->value);
    free(e->steps);
    free(e->times);
    memset(e, 0, sizeof *e);
    e->value = -1;
}

static enum sf_err rerr(const struct sf_h5md_reader *r, const char *fmt, const char *what)
{
    char msg[256];
    snprintf(msg, sizeof msg, fmt, what);
    return sf_err_set(SF_ERR_FORMAT, "%s: %s", r->path, msg);
}

static int declared_fits(hid_t d, int rank, const hsize_t *dims, double *declared_out, double *stored_out);

/* Read a 1-d step or time dataset (or a scalar with an "offset" attribute,
 * which H5MD allows for fixed intervals) into n values as double or int64.
 * own (a file sf wrote): a chunk that fails its Fletcher32 checksum is read
 * again without the check, and *unchecked set. sf rewrites the last step and
 * time chunk in place at each flush, with the new rows past the extent the
 * file's metadata still gives; a kill can stop that write between two pages
 * (seen once in 550 kills: the page with the new row written, the one with the
 * checksum not), which leaves the rows within the extent as they were and
 * only the checksum stale. */
static int read_axis(hid_t group, const char *name, size_t n_rows, int as_int, int own, int *unchecked, void **out)
{
    *out = NULL;
    if (H5Lexists(group, name, H5P_DEFAULT) <= 0) return 0;
    hid_t d = H5Dopen2(group, name, H5P_DEFAULT);
    if (d < 0) return 0;
    hid_t s = H5Dget_space(d);
    int rank = H5Sget_simple_extent_ndims(s);
    hsize_t dims[1] = {0};
    int ok = 0;
    size_t width = as_int ? sizeof(int64_t) : sizeof(double);
    hid_t mt = as_int ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE;
    /* rows a scalar interval spans are bounded by nothing in the file; a
     * 1-d axis by what it stores */
    int sized = rank == 0 ? n_rows <= MAX_SCALAR_AXIS_ROWS
                          : rank == 1 && H5Sget_simple_extent_dims(s, dims, NULL) == 1 && dims[0] >= n_rows &&
                                declared_fits(d, 1, dims, NULL, NULL);
    void *v = sized ? calloc(n_rows ? n_rows : 1, width) : NULL;
    if (v && rank == 0) {
        double interval = 0, offset = 0;
        int64_t iinterval = 0, ioffset = 0;
        ok = H5Dread(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, as_int ? (void *)&iinterval : (void *)&interval) >= 0;
        if (ok && H5Aexists(d, "offset") > 0) {
            hid_t a = H5Aopen(d, "offset", H5P_DEFAULT);
            ok = a >= 0 && H5Aread(a, mt, as_int ? (void *)&ioffset : (void *)&offset) >= 0;
            if (a >= 0) H5Aclose(a);
        }
        for (size_t k = 0; ok && k < n_rows; k++) {
            int64_t step;
            if (as_int && (__builtin_mul_overflow((int64_t)k, iinterval, &step) || __builtin_add_overflow(step, ioffset, &step)))
                ok = 0;
            else if (as_int) ((int64_t *)v)[k] = step;
            else ((double *)v)[k] = offset + (double)k * interval;
        }
    } else if (v && rank == 1) {
        hsize_t start = 0, count = n_rows;
        hid_t ms = H5Screate_simple(1, &count, NULL);
        ok = n_rows == 0 || (H5Sselect_hyperslab(s, H5S_SELECT_SET, &start, NULL, &count, NULL) >= 0 &&
                             H5Dread(d, mt, ms, s, H5P_DEFAULT, v) >= 0);
        if (!ok && own && n_rows > 0) {
            hid_t dxpl = H5Pcreate(H5P_DATASET_XFER);
            ok = dxpl >= 0 && H5Pset_edc_check(dxpl, H5Z_DISABLE_EDC) >= 0 && H5Dread(d, mt, ms, s, dxpl, v) >= 0;
            if (dxpl >= 0) H5Pclose(dxpl);
            if (ok) *unchecked = 1;
        }
        H5Sclose(ms);
    }
    H5Sclose(s);
    H5Dclose(d);
    if (!ok) { free(v); return 0; }
    *out = v;
    return 1;
}

/* Whether the extent dataset d declares (rank, dims) can come from the bytes
 * it stores; *declared and *stored say how many. */
static int declared_fits(hid_t d, int rank, const hsize_t *dims, double *declared_out, double *stored_out)
{
    hid_t t = H5Dget_type(d);
    size_t size = t >= 0 ? H5Tget_size(t) : 0;
    if (t >= 0) H5Tclose(t);
    double declared = (double)size, stored = (double)H5Dget_storage_size(d);
    for (int i = 0; i < rank; i++) declared *= (double)dims[i];
    if (declared_out) *declared_out = declared;
    if (stored_out) *stored_out = stored;
    double ratio = 1;
    hid_t dcpl = H5Dget_create_plist(d);
    int nf = dcpl >= 0 ? H5Pget_nfilters(dcpl) : 0;
    for (int i = 0; i < nf; i++) {
        unsigned flags, conf;
        size_t nv = 0;
        H5Z_filter_t id = H5Pget_filter2(dcpl, (unsigned)i, &flags, &nv, NULL, 0, NULL, &conf);
        if (id != H5Z_FILTER_FLETCHER32 && id != H5Z_FILTER_SHUFFLE) ratio = MAX_COMPRESSION;
    }
    if (dcpl >= 0) H5Pclose(dcpl);
    return declared <= ratio * stored + DECLARED_SLACK;
}

/* Open element `name` under loc: a group with value (+ step, time) or a
 * plain dataset (fixed). Returns 1 if opened, 0 if absent, -1 if malformed,
 * -2 if it declares more data than the file holds (e->declared, e->stored). */
static int relem_open(struct relem *e, hid_t loc, const char *name, int own)
{
    memset(e, 0, sizeof *e);
    e->value = -1;
    if (H5Lexists(loc, name, H5P_DEFAULT) <= 0) return 0;
    H5O_info_t info;
#if H5_VERSION_GE(1, 12, 0)
    if (H5Oget_info_by_name3(loc, name, &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) return -1;
#else
    if (H5Oget_info_by_name2(loc, name, &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) return -1;
#endif
    hid_t group = -1;
    if (info.type == H5O_TYPE_DATASET) {
        e->value = H5Dopen2(loc, name, H5P_DEFAULT);
        e->fixed = 1;
    } else if (info.type == H5O_TYPE_GROUP) {
        group = H5Gopen2(loc, name, H5P_DEFAULT);
        if (group < 0 || H5Lexists(group, "value", H5P_DEFAULT) <= 0) {
            if (group >= 0) H5Gclose(group);
            return 0;
        }
        e->value = H5Dopen2(group, "value", H5P_DEFAULT);
    } else {
        return 0;
    }
    if (e->value < 0) { if (group >= 0) H5Gclose(group); return -1; }
    hid_t s = H5Dget_space(e->value);
    e->rank = H5Sget_simple_extent_ndims(s);
    int ok = e->rank >= 0 && e->rank <= 3;
    if (ok) H5Sget_simple_extent_dims(s, e->dims, NULL);
    H5Sclose(s);
    if (ok && !declared_fits(e->value, e->rank, e->dims, &e->declared, &e->stored)) {
        double declared = e->declared, stored = e->stored;
        if (group >= 0) H5Gclose(group);
        relem_close(e);
        e->declared = declared;
        e->stored = stored;
        return -2;
    }
    if (ok && e->rank >= 1) {
        hid_t dcpl = H5Dget_create_plist(e->value);
        hsize_t cd[3] = {0, 0, 0};
        if (dcpl >= 0 && H5Pget_layout(dcpl) == H5D_CHUNKED && H5Pget_chunk(dcpl, 3, cd) == e->rank) {
            e->chunk0 = cd[0];
            e->chunk1 = cd[1];
        }
        if (dcpl >= 0) H5Pclose(dcpl);
    }
    if (ok) {
        hid_t t = H5Dget_type(e->value);
        e->text = H5Tget_class(t) == H5T_INTEGER && H5Tget_size(t) == 1 && e->rank == (e->fixed ? 1 : 2);
        H5Tclose(t);
    }
    if (ok && !e->fixed) {
        ok = e->rank >= 1;
        e->n_rows = ok ? (size_t)e->dims[0] : 0;
        void *steps = NULL, *times = NULL;
        if (ok && !read_axis(group, "step", e->n_rows, 1, own, &e->unchecked, &steps)) ok = 0;
        if (ok && !read_axis(group, "time", e->n_rows, 0, own, &e->unchecked, &times)) times = NULL; /* time is optional */
        e->steps = steps;
        e->times = times;
    }
    if (group >= 0) H5Gclose(group);
    if (!ok) { relem_close(e); return -1; }
    return 1;
}

/* Row of e holding `step`, or -1. */
static long relem_row(struct relem *e, size_t frame, int64_t step)
{
    if (e->fixed) return 0;
    if (frame < e->n_rows && e->steps[frame] == step) return (long)frame;
    for (size_t k = 0; k < e->n_rows; k++) {
        size_t i = (e->cursor + k) % e->n_rows;
        if (e->steps[i] == step) { e->cursor = i; return (long)i; }
    }
    return -1;
}

/* Read row `row` (all of it when fixed) as mem_type into buf. */
static int relem_read(const struct relem *e, long row, hid_t mem_type, void *buf)
{
    hid_t fs = H5Dget_space(e->value);
    int rank = e->rank;
    hsize_t start[3] = {0, 0, 0}, count[3];
    for (int i = 0; i < rank; i++) count[i] = e->dims[i];
    if (!e->fixed) { start[0] = (hsize_t)row; count[0] = 1; }
    hsize_t n = 1;
    for (int i = 0; i < rank; i++) n *= count[i];
    int ok;
    if (n == 0) {
        ok = 1;
    } else {
        hid_t ms = rank ? H5Screate_simple(rank, count, NULL) : H5Screate(H5S_SCALAR);
        hid_t dxpl = transfer((size_t)n * H5Tget_size(mem_type));
        ok = (rank == 0 || H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL) >= 0) &&
             H5Dread(e->value, mem_type, ms, fs, dxpl, buf) >= 0;
        H5Pclose(dxpl);
        H5Sclose(ms);
    }
    H5Sclose(fs);
    return ok;
}

/* A text element's row `row` (all of it when fixed), NUL-terminated in *out
 * (freed by the caller); *width its bytes. */
static int text_row(const struct relem *e, long row, unsigned char **out, size_t *width)
{
    size_t n = (size_t)e->dims[e->rank - 1];
    *width = n;
    *out = calloc(n + 1, 1);
    if (!*out) return 0;
    if (relem_read(e, row, H5T_NATIVE_UCHAR, *out)) return 1;
    free(*out);
    *out = NULL;
    return 0;
}

/* A string at `row` (variable or fixed length, or a text row); *out NULL
 * for a null string. */
static int relem_read_string(const struct relem *e, long row, char **out)
{
    *out = NULL;
    if (e->text) {
        unsigned char *v;
        size_t n;
        if (!text_row(e, row, &v, &n)) return 0;
        if (n > TEXT_NULL_MARK && v[0] == 0 && v[TEXT_NULL_MARK] == 1) free(v);
        else *out = (char *)v;
        return 1;
    }
    hid_t t = H5Dget_type(e->value);
    int ok = 0;
    if (H5Tget_class(t) == H5T_STRING && e->rank <= 1) {
        hsize_t one = 1, start = (hsize_t)row;
        hid_t fs = H5Dget_space(e->value), ms = H5Screate_simple(1, &one, NULL);
        if (e->rank == 1) H5Sselect_hyperslab(fs, H5S_SELECT_SET, &start, NULL, &one, NULL);
        if (H5Tis_variable_str(t) > 0) {
            hid_t mt = string_type();
            char *v = NULL;
            hid_t dxpl = transfer(sizeof v);
            int read_ok = H5Dread(e->value, mt, ms, fs, dxpl, &v) >= 0;
            H5Pclose(dxpl);
            if (read_ok) {
                ok = 1;
                if (v && !(*out = strdup(v))) ok = 0;
                if (v) reclaim(mt, ms, &v);
            }
            H5Tclose(mt);
        } else {
            size_t n = H5Tget_size(t);
            char *v = calloc(n + 1, 1);
            hid_t mt = H5Tcopy(t);
            if (v && H5Dread(e->value, mt, ms, fs, H5P_DEFAULT, v) >= 0) { *out = v; v = NULL; ok = 1; }
            H5Tclose(mt);
            free(v);
        }
        H5Sclose(ms);
        H5Sclose(fs);
    }
    H5Tclose(t);
    return ok;
}

struct collect { struct sf_h5md_reader *r; enum sf_err err; };

/* relem_open's -2: refused before allocating anything. */
static enum sf_err too_big(const struct sf_h5md_reader *r, const char *where, const struct relem *e)
{
    return sf_err_set(SF_ERR_FORMAT, "%s: '%s' declares %.4g bytes of data but the file holds %.4g bytes of it: refused", r->path,
                      where, e->declared, e->stored);
}

#if H5_VERSION_GE(1, 12, 0)
typedef H5L_info2_t link_info;
#define ITERATE H5Literate2
#else
typedef H5L_info_t link_info;
#define ITERATE H5Literate
#endif

static herr_t collect_field(hid_t loc, const char *link, const link_info *info, void *data)
{
    (void)info;
    struct collect *c = data;
    struct sf_h5md_reader *r = c->r;
    if (!strcmp(link, "box")) return 0;
    struct relem e;
    int k = relem_open(&e, loc, link, r->own);
    if (k == 0) return 0;
    if (k == -2) {
        char where[600];
        snprintf(where, sizeof where, "/particles/all/%.500s", link);
        c->err = too_big(r, where, &e);
        return -1;
    }
    if (k < 0) { c->err = rerr(r, "element '/particles/all/%s' is malformed (value, step or time unreadable)", link); return -1; }
    /* per-particle data: [F,N], [F,N,C] or fixed [N], [N,C] */
    int first = e.fixed ? 0 : 1;
    hid_t t = H5Dget_type(e.value);
    H5T_class_t cls = H5Tget_class(t);
    size_t size = H5Tget_size(t);
    H5Tclose(t);
    if (e.rank - first < 1 || e.rank - first > 2 || (cls != H5T_FLOAT && cls != H5T_INTEGER)) {
        sf_log_verbose("%s: skipping '/particles/all/%s' (not numeric per-particle data)", r->path, link);
        relem_close(&e);
        return 0;
    }
    decode_name(link, e.name, sizeof e.name);
    e.dtype = cls == H5T_FLOAT ? SF_DTYPE_F64 : size <= 4 ? SF_DTYPE_I32 : SF_DTYPE_I64;
    hsize_t comps = e.rank - first == 2 ? e.dims[first + 1] : 1;
    if (comps < 1) { relem_close(&e); return 0; }
    /* what the stream can carry, so that what this reader accepts every tool can pass on */
    if (comps > SF_MAX_COMPONENTS || !sf_frame_is_word(e.name, SF_NAME_MAX) || strlen(link) >= 3 * SF_NAME_MAX) {
        relem_close(&e);
        c->err = rerr(r, "element '/particles/all/%.100s' has a name that is not one word of at most 63 characters, or more "
                         "than 64 components",
                      link);
        return -1;
    }
    e.n_components = (int)comps;
    size_t n = (size_t)e.dims[first];
    if (r->n_fields > 0 && n != r->n_particles) {
        relem_close(&e);
        c->err = rerr(r, "element '/particles/all/%s' has a different particle count from the others", link);
        return -1;
    }
    r->n_particles = n;
    if (!get_string_attr(e.value, "sf_unit", e.unit, sizeof e.unit)) get_string_attr(e.value, "unit", e.unit, sizeof e.unit);
    for (char *p = e.unit; *p; p++)
        if (*p == ' ' || *p == '\t' || *p == '\n') *p = '.'; /* stream units are one word */
    struct relem *grown = realloc(r->fields, (r->n_fields + 1) * sizeof *grown);
    if (!grown) { relem_close(&e); c->err = sf_err_set(SF_ERR_NOMEM, "out of memory"); return -1; }
    r->fields = grown;
    r->fields[r->n_fields++] = e;
    return 0;
}

void sf_h5md_close_read(struct sf_h5md_reader *r)
{
    if (!r) return;
    for (size_t k = 0; k < r->n_fields; k++) relem_close(&r->fields[k]);
    free(r->fields);
    relem_close(&r->edges);
    for (int i = 0; i < N_EXTRA; i++) relem_close(&r->extra[i]);
    if (r->file >= 0) H5Fclose(r->file);
    if (r->fd >= 0) close(r->fd);
    free(r->path);
    free(r);
}

static void torn_tail(const struct sf_h5md_reader *r, size_t first, const char *why)
{
    char which[64];
    if (first + 1 < r->n_frames) snprintf(which, sizeof which, "frames %zu to %zu are", first, r->n_frames - 1);
    else snprintf(which, sizeof which, "frame %zu is", first);
    sf_log_warn("%s: %s incomplete (%s: the writer stopped while writing): ignored, %zu complete frame%s read", r->path,
                which, why, first, first == 1 ? "" : "s");
}

/* Whether the file holds the chunk at `off` of d: allocated, and within the
 * file's end of allocation `eoa` (a writer killed inside a flush can leave
 * the chunk index on disk but not the superblock's new end, and HDF5 then
 * refuses to read the chunk: "addr overflow"). */
static int chunk_stored(hid_t d, const hsize_t *off, haddr_t eoa)
{
#if H5_VERSION_GE(1, 10, 5)
    unsigned mask = 0;
    haddr_t addr = HADDR_UNDEF;
    hsize_t size = 0;
    if (H5Dget_chunk_info_by_coord(d, off, &mask, &addr, &size) < 0 || size == 0 || addr == HADDR_UNDEF) return 0;
    return !eoa || (addr <= eoa && size <= eoa - addr);
#else
    (void)eoa;
    hsize_t size = 0;
    return H5Dget_chunk_storage_size(d, off, &size) >= 0 && size > 0;
#endif
}

/* Whether the file holds the chunk with row `row` of e (chunked, time-dependent, non-empty elements only). */
static int row_stored(const struct relem *e, long row, haddr_t eoa)
{
    if (e->fixed || !e->chunk0 || row < 0) return 1;
    hsize_t inner = 1;
    for (int i = 1; i < e->rank; i++) inner *= e->dims[i];
    if (inner == 0) return 1;
    hsize_t off[3] = {(hsize_t)row - (hsize_t)row % e->chunk0, 0, 0};
    return chunk_stored(e->value, off, eoa);
}

/* sf's own text row `row`: whether the file holds all of it. Its writer
 * writes every row at the full width, one NUL at least, so the chunk
 * holding the first NUL is there unless the row was torn; a chunk that is
 * not there reads as NULs, so the first NUL is where the row's data stops. */
static int text_row_stored(const struct relem *e, long row, haddr_t eoa)
{
    if (e->fixed || !e->chunk0 || !e->chunk1 || row < 0 || (size_t)row >= e->n_rows) return 1;
    if (!row_stored(e, row, eoa)) return 0; /* else the read below fails */
    unsigned char *v;
    size_t n;
    if (!text_row(e, row, &v, &n)) return 1; /* the read fails again when the frame is read */
    size_t end = strlen((char *)v);
    free(v);
    if (end >= n) return 1; /* no NUL: not sf's; nothing to go by */
    hsize_t off[2] = {(hsize_t)row - (hsize_t)row % e->chunk0, (hsize_t)end - (hsize_t)end % e->chunk1};
    return chunk_stored(e->value, off, eoa);
}

static uint64_t get_le(const unsigned char *p, int n)
{
    uint64_t v = 0;
    for (int i = n - 1; i >= 0; i--) v = v << 8 | p[i];
    return v;
}

/* Whether the global-heap collection at `addr` holds object `index` of at
 * least `len` bytes, walked as HDF5's parser walks it (H5HG__cache_heap_
 * deserialize): 16 bytes of header ("GCOL", version 1, size), then objects
 * of a 16-byte header (index, references, size) and the data padded to 8
 * bytes, the free space (index 0) counting its header, to the end. */
static int heap_object_ok(const struct sf_h5md_reader *r, uint64_t addr, uint64_t index, uint64_t len)
{
    unsigned char head[16];
    if (!r->eoa || addr > r->eoa || r->eoa - addr < sizeof head) return 0;
    if (pread(r->fd, head, sizeof head, (off_t)addr) != (ssize_t)sizeof head || memcmp(head, "GCOL", 4) || head[4] != 1) return 0;
    uint64_t size = get_le(head + 8, 8);
    if (size < sizeof head || size > r->eoa - addr || addr > r->fd_size || size > r->fd_size - addr) return 0;
    unsigned char *c = malloc((size_t)size);
    if (!c) return 1; /* nothing to go by */
    int ok = pread(r->fd, c, (size_t)size, (off_t)addr) == (ssize_t)size, found = 0;
    for (uint64_t p = 16; ok && p + 16 <= size;) { /* a tail shorter than an object header is free space */
        uint64_t idx = get_le(c + p, 2), osize = get_le(c + p + 8, 8);
        uint64_t need = idx ? (osize > size ? size : 16 + (osize + 7) / 8 * 8) : osize;
        if (need == 0 || need > size - p) ok = 0; /* 0: HDF5 1.10's parser never gets past it */
        if (ok && idx && idx == index) found = osize >= len;
        p += need;
    }
    free(c);
    return ok && found;
}

/* Older sf's text, variable-length strings: whether row `row` of e points
 * into the global heap at an object HDF5 can read. A writer killed inside a
 * flush can leave the chunk of heap IDs on disk but not the collection one
 * points into as it says, and HDF5 1.10 reading such an ID never returns
 * (its collection parser loops on a free-space object of 0 bytes); this
 * reads the ID from the raw chunk and the collection from the file first.
 * Only for the layout older sf wrote (chunked, unfiltered, 8-byte addresses
 * and lengths: 16-byte IDs of length, address, index); anything else is
 * passed as it is. */
static int heap_row_readable(const struct sf_h5md_reader *r, const struct relem *e, long row)
{
#if H5_VERSION_GE(1, 10, 2)
    if (e->fixed || e->text || e->rank != 1 || !e->chunk0 || r->fd < 0 || !r->fd_size || r->sizeof_addr != 8 || r->sizeof_size != 8 || row < 0)
        return 1;
    hid_t t = H5Dget_type(e->value);
    int vlen = t >= 0 && H5Tis_variable_str(t) > 0;
    if (t >= 0) H5Tclose(t);
    hid_t dcpl = vlen ? H5Dget_create_plist(e->value) : -1;
    int nf = dcpl >= 0 ? H5Pget_nfilters(dcpl) : -1;
    if (dcpl >= 0) H5Pclose(dcpl);
    hsize_t off[1] = {(hsize_t)row - (hsize_t)row % e->chunk0}, size = 0;
    if (nf != 0 || H5Dget_chunk_storage_size(e->value, off, &size) < 0 || size != 16 * e->chunk0) return 1;
    unsigned char *chunk = malloc((size_t)size);
    uint32_t filters = 0;
    if (!chunk || H5Dread_chunk(e->value, H5P_DEFAULT, off, &filters, chunk) < 0) {
        free(chunk);
        return 1;
    }
    const unsigned char *id = chunk + 16 * ((hsize_t)row % e->chunk0);
    uint64_t len = get_le(id, 4), addr = get_le(id + 4, 8), index = get_le(id + 12, 4);
    free(chunk);
    if (addr == 0) return 1; /* a null string: no heap object (HDF5 reads none) */
    return heap_object_ok(r, addr, index, len);
#else
    (void)r, (void)e, (void)row;
    return 1;
#endif
}

/* sf's own files: whether every element has its data for frame k. */
static const struct relem *missing_row(const struct sf_h5md_reader *r, size_t k)
{
    if (!r->own) return NULL;
    if (!row_stored(&r->edges, (long)k, r->eoa)) return &r->edges;
    for (size_t j = 0; j < r->n_fields; j++)
        if (!row_stored(&r->fields[j], (long)k, r->eoa)) return &r->fields[j];
    for (int i = 0; i < N_EXTRA; i++) {
        const struct relem *x = &r->extra[i];
        if (x->value < 0) continue;
        if (x->text ? !text_row_stored(x, (long)k, r->eoa) : !row_stored(x, (long)k, r->eoa) || !heap_row_readable(r, x, (long)k))
            return x;
    }
    return NULL;
}

enum sf_err sf_h5md_open_read(struct sf_h5md_reader **out, const char *path)
{
    quiet_hdf5();
    struct sf_h5md_reader *r = calloc(1, sizeof *r);
    if (!r || !(r->path = strdup(path))) { free(r); return sf_err_set(SF_ERR_NOMEM, "out of memory"); }
    r->edges.value = -1;
    r->fd = -1;
    for (int i = 0; i < N_EXTRA; i++) r->extra[i].value = -1;
    enum sf_err e = SF_OK;
    hid_t all = -1, box = -1;
    r->file = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (r->file < 0) { e = sf_err_set(SF_ERR_FORMAT, "%s: cannot open as an HDF5 file", path); goto fail; }
    if (H5Fget_eoa(r->file, &r->eoa) < 0) r->eoa = 0;
    hid_t fcpl = H5Fget_create_plist(r->file);
    if (fcpl < 0 || H5Pget_sizes(fcpl, &r->sizeof_addr, &r->sizeof_size) < 0) r->sizeof_addr = r->sizeof_size = 0;
    if (fcpl >= 0) H5Pclose(fcpl);
    r->fd = open(path, O_RDONLY | O_CLOEXEC);
    struct stat st;
    if (r->fd >= 0 && fstat(r->fd, &st) == 0 && st.st_size > 0) r->fd_size = (uint64_t)st.st_size;
    char creator[64];
    r->own = H5Lexists(r->file, "/h5md", H5P_DEFAULT) > 0 && H5Lexists(r->file, "/h5md/creator", H5P_DEFAULT) > 0;
    if (r->own) {
        hid_t cg = H5Gopen2(r->file, "/h5md/creator", H5P_DEFAULT);
        r->own = cg >= 0 && get_string_attr(cg, "name", creator, sizeof creator) && !strcmp(creator, "sf");
        if (cg >= 0) H5Gclose(cg);
    }
    if (H5Lexists(r->file, "/particles", H5P_DEFAULT) <= 0) {
        if (r->own) { /* sf lays the file out with its first frame */
            sf_log_warn("%s: no frames (the writer stopped before its first one)", path);
            *out = r;
            return SF_OK;
        }
        e = rerr(r, "%s", "not H5MD (no /particles group)");
        goto fail;
    }
    if (H5Lexists(r->file, PARTICLES, H5P_DEFAULT) > 0) {
        all = H5Gopen2(r->file, PARTICLES, H5P_DEFAULT);
    } else { /* the first particle group, as other H5MD readers do */
        char name[256] = "";
        hid_t p = H5Gopen2(r->file, "/particles", H5P_DEFAULT);
        if (p >= 0 && H5Lget_name_by_idx(p, ".", H5_INDEX_NAME, H5_ITER_INC, 0, name, sizeof name, H5P_DEFAULT) > 0)
            all = H5Gopen2(p, name, H5P_DEFAULT);
        if (p >= 0) H5Gclose(p);
    }
    if (all < 0) { e = rerr(r, "%s", "not H5MD (no particle group under /particles)"); goto fail; }
    if (H5Lexists(all, "box", H5P_DEFAULT) <= 0 || (box = H5Gopen2(all, "box", H5P_DEFAULT)) < 0) {
        e = rerr(r, "%s", "not H5MD (the particle group has no box)");
        goto fail;
    }
    int k = relem_open(&r->edges, box, "edges", r->own);
    if (k == -2) { e = too_big(r, PARTICLES "/box/edges", &r->edges); goto fail; }
    if (k <= 0) { e = rerr(r, "%s", k < 0 ? "box edges are malformed" : "the box has no edges (sf needs a periodic box)"); goto fail; }
    {
        int inner = r->edges.rank - (r->edges.fixed ? 0 : 1);
        hsize_t d0 = r->edges.dims[r->edges.fixed ? 0 : 1];
        int shape_ok = d0 == 3 && (inner == 1 || (inner == 2 && r->edges.dims[r->edges.fixed ? 1 : 2] == 3));
        if (!shape_ok) { e = rerr(r, "%s", "box edges must be a 3-vector or a 3x3 matrix"); goto fail; }
    }
    struct collect c = {r, SF_OK};
    hsize_t idx = 0;
    if (ITERATE(all, H5_INDEX_CRT_ORDER, H5_ITER_INC, &idx, collect_field, &c) < 0) {
        if (c.err) { e = c.err; goto fail; }
        /* creation order not tracked: by name */
        for (size_t j = 0; j < r->n_fields; j++) relem_close(&r->fields[j]);
        r->n_fields = 0;
        idx = 0;
        if (ITERATE(all, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_field, &c) < 0) {
            e = c.err ? c.err : rerr(r, "%s", "cannot list the particle group");
            goto fail;
        }
    }
    /* the frames: box edges when time-dependent, else position, else the first time-dependent field */
    if (!r->edges.fixed) {
        r->ref = &r->edges;
    } else {
        for (size_t j = 0; j < r->n_fields && !r->ref; j++)
            if (!r->fields[j].fixed && !strcmp(r->fields[j].name, SF_FIELD_POSITION)) r->ref = &r->fields[j];
        for (size_t j = 0; j < r->n_fields && !r->ref; j++)
            if (!r->fields[j].fixed) r->ref = &r->fields[j];
    }
    r->n_frames = r->ref ? r->ref->n_rows : 1; /* all fixed: one frame */

    static const char *const names[N_EXTRA] = {"/observables/sf_boundary", "/observables/sf_le_offset", "/observables/sf_shear_rate",
                                               "/observables/sf_meta", "/parameters/sf/scene", "/parameters/sf/history"};
    for (int i = 0; i < N_EXTRA; i++) {
        char parent[64];
        snprintf(parent, sizeof parent, "%s", names[i]);
        char *slash = strrchr(parent, '/');
        *slash = '\0';
        if (H5Lexists(r->file, i >= PAR_SCENE ? "/parameters" : "/observables", H5P_DEFAULT) <= 0) continue;
        if (i >= PAR_SCENE && H5Lexists(r->file, parent, H5P_DEFAULT) <= 0) continue;
        hid_t g = H5Gopen2(r->file, parent, H5P_DEFAULT);
        if (g < 0) continue;
        int ke = relem_open(&r->extra[i], g, slash + 1, r->own);
        if (ke > 0) snprintf(r->extra[i].name, sizeof r->extra[i].name, "%s", names[i]);
        if (ke == -2) {
            e = too_big(r, names[i], &r->extra[i]);
            H5Gclose(g);
            goto fail;
        }
        if (ke < 0) sf_log_warn("%s: ignoring malformed %s", path, names[i]);
        H5Gclose(g);
    }
    {
        const char *unchecked = r->edges.unchecked ? "box/edges" : NULL;
        for (int i = 0; i < N_EXTRA && !unchecked; i++)
            if (r->extra[i].unchecked) unchecked = names[i];
        for (size_t j = 0; j < r->n_fields && !unchecked; j++)
            if (r->fields[j].unchecked) unchecked = r->fields[j].name;
        if (unchecked)
            sf_log_warn("%s: a step or time chunk of %s fails its checksum (a write torn by a kill): read without the check",
                        path, unchecked);
    }
    if (r->own && r->ref) {
        /* sf writes a row of every element per frame: rows beyond the
         * shortest element are a frame the writer was killed inside */
        size_t n = r->n_frames;
        for (int i = 0; i < N_EXTRA; i++)
            if (r->extra[i].value >= 0 && !r->extra[i].fixed && r->extra[i].n_rows < n) n = r->extra[i].n_rows;
        for (size_t j = 0; j < r->n_fields; j++)
            if (!r->fields[j].fixed && r->fields[j].n_rows < n) n = r->fields[j].n_rows;
        if (n < r->n_frames) torn_tail(r, n, "not every element has it");
        r->n_frames = n;
    }
    H5Gclose(box);
    H5Gclose(all);
    *out = r;
    return SF_OK;
fail:
    if (box >= 0) H5Gclose(box);
    if (all >= 0) H5Gclose(all);
    sf_h5md_close_read(r);
    return e;
}

static enum sf_err ferr(const struct sf_h5md_reader *r, const char *what)
{
    return sf_err_set(SF_ERR_FORMAT, "%s: frame %zu: %s", r->path, r->frame, what);
}

static enum sf_err parse_meta(struct sf_frame *f, char *text)
{
    for (char *line = text; line && *line;) {
        char *nl = strchr(line, '\n');
        if (nl) *nl = '\0';
        char *sp = strchr(line, ' ');
        if (sp) {
            *sp = '\0';
            char *w = sp + 1;
            for (char *p = sp + 1; *p; p++) {
                if (*p == '\\' && p[1]) { p++; *w++ = *p == 'n' ? '\n' : *p == 'r' ? '\r' : *p; }
                else *w++ = *p;
            }
            *w = '\0';
            enum sf_err e = sf_frame_meta_set(f, line, sp + 1);
            if (e) return e;
        }
        line = nl ? nl + 1 : NULL;
    }
    return SF_OK;
}

enum sf_err sf_h5md_read_next(struct sf_h5md_reader *r, struct sf_frame *f)
{
    if (r->frame >= r->n_frames) return SF_EOF;
    sf_frame_free(f);
    enum sf_err e = SF_OK;
    size_t k = r->frame;
    const struct relem *gap = missing_row(r, k);
    if (gap) {
        /* the rows exist but not their data: a writer killed while flushing;
         * unless the last frame has its data, which is corruption */
        if (k + 1 < r->n_frames && !missing_row(r, r->n_frames - 1)) {
            char msg[SF_NAME_MAX + 64];
            snprintf(msg, sizeof msg, "'%s' has no data for this frame (corrupt file)", gap == &r->edges ? "box/edges" : gap->name);
            return ferr(r, msg);
        }
        torn_tail(r, k, "their data is missing");
        r->frame = r->n_frames;
        return SF_EOF;
    }
    int64_t step = r->ref ? r->ref->steps[k] : 0;
    f->step = step;
    f->time = r->ref && r->ref->times ? r->ref->times[k] : 0;
    f->n_particles = r->n_particles;
    /* box */
    double m[9] = {0};
    long row = relem_row(&r->edges, k, step);
    if (row < 0 || !relem_read(&r->edges, row, H5T_NATIVE_DOUBLE, m)) { e = ferr(r, "cannot read the box edges"); goto fail; }
    int inner = r->edges.rank - (r->edges.fixed ? 0 : 1);
    if (inner == 1) {
        for (int d = 0; d < 3; d++) f->box[d] = m[d];
    } else {
        for (int d = 0; d < 3; d++) f->box[d] = m[4 * d];
        /* rows are the box vectors; an xy tilt (x part of the second vector) is a Lees–Edwards offset */
        if (m[1] != 0 || m[2] != 0 || m[5] != 0 || m[6] != 0 || m[7] != 0) { e = ferr(r, "non-orthogonal box (only an xy tilt is supported)"); goto fail; }
        if (m[3] != 0) {
            f->boundary = SF_BOUNDARY_LEES_EDWARDS;
            f->le_offset = fmod(m[3], m[0]);
            if (f->le_offset < 0) f->le_offset += m[0];
        }
    }
    for (int d = 0; d < 3; d++)
        if (!(f->box[d] > 0) || !isfinite(f->box[d])) { e = ferr(r, "box edges must be positive"); goto fail; }
    /* sf's own per-frame values */
    for (int i = 0; i < N_EXTRA; i++) {
        struct relem *x = &r->extra[i];
        if (x->value < 0) continue;
        long xr = relem_row(x, k, step);
        if (xr < 0) continue;
        if (i == OBS_OFFSET || i == OBS_RATE) {
            double v;
            if (x->rank > 1 || !relem_read(x, xr, H5T_NATIVE_DOUBLE, &v)) { e = ferr(r, "cannot read the Lees–Edwards offset or shear rate"); goto fail; }
            *(i == OBS_OFFSET ? &f->le_offset : &f->shear_rate) = v;
            continue;
        }
        char *s;
        if (!relem_read_string(x, xr, &s)) { e = ferr(r, "cannot read the frame's boundary, metadata, scene or history"); goto fail; }
        if (i == OBS_BOUNDARY) {
            int bad = !s || (strcmp(s, "periodic") && strcmp(s, "lees-edwards"));
            if (!bad) f->boundary = !strcmp(s, "periodic") ? SF_BOUNDARY_PERIODIC : SF_BOUNDARY_LEES_EDWARDS;
            free(s);
            if (bad) { e = ferr(r, "bad sf_boundary (expected periodic or lees-edwards)"); goto fail; }
        } else if (i == OBS_META) {
            e = parse_meta(f, s);
            free(s);
            if (e) goto fail;
        } else if (i == PAR_SCENE) {
            f->scene = s;
        } else {
            f->history = s;
        }
    }
    for (size_t j = 0; j < r->n_fields; j++) {
        struct relem *x = &r->fields[j];
        long xr = relem_row(x, k, step);
        if (xr < 0) continue; /* this element was not sampled at this step */
        struct sf_field *fl;
        if ((e = sf_frame_add_field(f, x->name, x->dtype, x->n_components, x->unit, &fl))) {
            e = sf_err_wrap(e, "%s: frame %zu", r->path, k);
            goto fail;
        }
        if (!relem_read(x, xr, mem_type_of(x->dtype), fl->data)) {
            char msg[SF_NAME_MAX + 32];
            snprintf(msg, sizeof msg, "cannot read field '%s'", x->name);
            e = ferr(r, msg);
            goto fail;
        }
    }
    r->frame++;
    return SF_OK;
fail:
    sf_frame_free(f);
    return e;
}
