/* Output files as the tools users trust write them (see sf_io.h):
 *
 *   regular file (or a new name)  written to TARGET.part, which is locked
 *                                 while it is written (a second writer of the
 *                                 same path is refused), fsync'ed, renamed onto
 *                                 TARGET, and the directory fsync'ed;
 *   device, FIFO, socket          written in place (no rename, no lock);
 *   symbolic link                 followed: the target is replaced, the link kept.
 *
 * An output that does not finish (the process is killed, a write fails)
 * leaves TARGET.part and never a half-written TARGET. */
#define _GNU_SOURCE /* F_OFD_SETLK */
#include "sf_io.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define SYMLINK_HOPS 40

/* The path a write to `path` lands on: symbolic links followed (a dangling
 * link gives the path it points to). malloc'd, or NULL with the message set. */
static char *resolve(const char *path)
{
    char *p = strdup(path);
    if (!p) { sf_err_set(SF_ERR_NOMEM, "out of memory"); return NULL; }
    for (int hop = 0; hop < SYMLINK_HOPS; hop++) {
        struct stat st;
        if (lstat(p, &st) != 0 || !S_ISLNK(st.st_mode)) return p;
        char link[PATH_MAX];
        ssize_t n = readlink(p, link, sizeof link - 1);
        if (n < 0) {
            sf_err_set(SF_ERR_IO, "%s: cannot read the symbolic link: %s", path, strerror(errno));
            free(p);
            return NULL;
        }
        link[n] = '\0';
        const char *slash = strrchr(p, '/');
        size_t dirlen = link[0] == '/' || !slash ? 0 : (size_t)(slash - p + 1);
        char *q = malloc(dirlen + (size_t)n + 1);
        if (!q) { free(p); sf_err_set(SF_ERR_NOMEM, "out of memory"); return NULL; }
        memcpy(q, p, dirlen);
        memcpy(q + dirlen, link, (size_t)n + 1);
        free(p);
        p = q;
    }
    sf_err_set(SF_ERR_IO, "%s: too many levels of symbolic links", path);
    free(p);
    return NULL;
}

/* Lock the whole of fd for writing: 0, or -1 when another process holds it. */
static int lock_fd(int fd)
{
    struct flock l;
    memset(&l, 0, sizeof l);
    l.l_type = F_WRLCK;
    l.l_whence = SEEK_SET;
#ifdef F_OFD_SETLK
    /* open-file-description lock: not released when HDF5 closes its own
     * descriptor of the same file, and independent of HDF5's flock() */
    if (fcntl(fd, F_OFD_SETLK, &l) == 0) return 0;
    if (errno != EINVAL) return -1;
#endif
    return fcntl(fd, F_SETLK, &l) == 0 ? 0 : -1;
}

static int fsync_dir_of(const char *path)
{
    const char *slash = strrchr(path, '/');
    char *dir = slash ? strndup(path, slash == path ? 1 : (size_t)(slash - path)) : strdup(".");
    if (!dir) return -1;
    int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    free(dir);
    if (fd < 0) return -1;
    int r = fsync(fd);
    /* some file systems cannot sync a directory: nothing more can be done there */
    if (r != 0 && (errno == EINVAL || errno == EROFS || errno == ENOTSUP)) r = 0;
    close(fd);
    return r;
}

static void output_free(struct sf_output *o)
{
    if (o->fd >= 0) close(o->fd);
    free(o->name);
    free(o->target);
    free(o->part);
    memset(o, 0, sizeof *o);
    o->fd = -1;
}

enum sf_err sf_output_open(struct sf_output *o, const char *path, int flags)
{
    memset(o, 0, sizeof *o);
    o->fd = -1;
    enum sf_err e = SF_OK;
    if (!(o->name = strdup(path))) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto fail; }
    if (!(o->target = resolve(path))) { e = SF_ERR_IO; goto fail; }
    struct stat st;
    int exists = stat(o->target, &st) == 0;
    if (exists && S_ISDIR(st.st_mode)) { e = sf_err_set(SF_ERR_IO, "%s: is a directory", path); goto fail; }
    if (exists && !S_ISREG(st.st_mode)) {
        if (flags & SF_OUTPUT_SEEKABLE) {
            e = sf_err_set(SF_ERR_USAGE, "%s: not a regular file (HDF5 output needs one)", path);
            goto fail;
        }
        o->fd = open(o->target, O_WRONLY | O_CLOEXEC);
        if (o->fd < 0) { e = sf_err_set(SF_ERR_IO, "%s: cannot open: %s", path, strerror(errno)); goto fail; }
        return SF_OK;
    }
    size_t len = strlen(o->target);
    if (!(o->part = malloc(len + 6))) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto fail; }
    memcpy(o->part, o->target, len);
    memcpy(o->part + len, ".part", 6);
    /* not O_TRUNC: a part another writer holds must be left alone */
    o->fd = open(o->part, O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0666);
    if (o->fd < 0) { e = sf_err_set(SF_ERR_IO, "%s: cannot create: %s", o->part, strerror(errno)); goto fail; }
    if (lock_fd(o->fd) != 0) {
        int busy = errno == EAGAIN || errno == EACCES;
        e = sf_err_set(SF_ERR_IO, busy ? "%s: another process is writing it (%s is locked)" : "%s: cannot lock %s: %s",
                       path, o->part, strerror(errno));
        close(o->fd);
        o->fd = -1;
        free(o->part); /* not ours: never remove it */
        o->part = NULL;
        goto fail;
    }
    struct stat ps;
    if (fstat(o->fd, &ps) != 0) { e = sf_err_set(SF_ERR_IO, "%s: cannot stat: %s", o->part, strerror(errno)); goto fail; }
    if (sf_io_is_input(ps.st_dev, ps.st_ino)) {
        e = sf_err_set(SF_ERR_USAGE, "%s: %s is also an input of this command: write to another name", path, o->part);
        close(o->fd);
        o->fd = -1;
        free(o->part);
        o->part = NULL;
        goto fail;
    }
    if (ps.st_size > 0)
        sf_log_warn("%s: replacing the unfinished output of an earlier run (%lld bytes)", o->part, (long long)ps.st_size);
    if (ftruncate(o->fd, 0) != 0) { e = sf_err_set(SF_ERR_IO, "%s: cannot truncate: %s", o->part, strerror(errno)); goto fail; }
    /* a file replaced keeps its permissions, as with sed -i */
    if (exists && fchmod(o->fd, st.st_mode & 07777) != 0) { /* the default mode stays */ }
    return SF_OK;
fail:
    if (o->part && o->fd >= 0) unlink(o->part);
    output_free(o);
    return e;
}

const char *sf_output_name(const struct sf_output *o) { return o->name ? o->name : "<stdout>"; }
const char *sf_output_file(const struct sf_output *o) { return o->part ? o->part : o->target; }

enum sf_err sf_output_write(struct sf_output *o, const void *buf, size_t n)
{
    const char *p = buf;
    while (n > 0) {
        ssize_t k = write(o->fd, p, n);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) return sf_err_set(SF_ERR_IO, "%s: write failed: %s", sf_output_name(o), k < 0 ? strerror(errno) : "no progress");
        p += k;
        n -= (size_t)k;
    }
    return SF_OK;
}

enum sf_err sf_output_sync(struct sf_output *o)
{
    if (fsync(o->fd) == 0) return SF_OK;
    if (!o->part && (errno == EINVAL || errno == EROFS || errno == ENOTSUP)) return SF_OK; /* a pipe or a device */
    return sf_err_set(SF_ERR_IO, "%s: cannot sync to disk: %s", sf_output_name(o), strerror(errno));
}

enum sf_err sf_output_commit(struct sf_output *o)
{
    enum sf_err e = sf_output_sync(o);
    if (!e && o->part) {
        if (rename(o->part, o->target) != 0)
            e = sf_err_set(SF_ERR_IO, "%s: cannot rename %s into place: %s", o->name, o->part, strerror(errno));
        else if (fsync_dir_of(o->target) != 0)
            e = sf_err_set(SF_ERR_IO, "%s: cannot sync its directory: %s", o->name, strerror(errno));
    }
    if (close(o->fd) != 0 && !e) e = sf_err_set(SF_ERR_IO, "%s: write failed: %s", o->name, strerror(errno));
    o->fd = -1;
    if (e && o->part) unlink(o->part);
    output_free(o);
    return e;
}

void sf_output_keep(struct sf_output *o)
{
    if (o->fd >= 0) fsync(o->fd); /* best effort: what is there is what survives */
    output_free(o);
}

void sf_output_abort(struct sf_output *o)
{
    if (o->part && o->fd >= 0) unlink(o->part);
    output_free(o);
}

/* Regular files open for reading, so that an output never replaces one
 * while it is read (sf_io_is_input). */
#define MAX_INPUTS 256
static struct { dev_t dev; ino_t ino; int used; } inputs[MAX_INPUTS];

int sf_io_is_input(dev_t dev, ino_t ino)
{
    for (int i = 0; i < MAX_INPUTS; i++)
        if (inputs[i].used && inputs[i].dev == dev && inputs[i].ino == ino) return 1;
    return 0;
}

int sf_io_input_add(int fd)
{
    struct stat st;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) return -1;
    for (int i = 0; i < MAX_INPUTS; i++)
        if (!inputs[i].used) {
            inputs[i].dev = st.st_dev;
            inputs[i].ino = st.st_ino;
            inputs[i].used = 1;
            return i;
        }
    return -1;
}

void sf_io_input_remove(int slot)
{
    if (slot >= 0 && slot < MAX_INPUTS) inputs[slot].used = 0;
}

enum sf_err sf_io_close_stdout(void)
{
    if (fflush(stdout) != 0 || ferror(stdout) || fclose(stdout) != 0)
        return sf_err_set(SF_ERR_IO, "<stdout>: write failed: %s", strerror(errno));
    return SF_OK;
}
