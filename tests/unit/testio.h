/* Helpers shared by the frame I/O unit tests (test_stream, test_h5md,
 * test_lammps): a scratch directory, whole-file I/O, and a frame with every
 * kind of field. */
#ifndef SF_TESTIO_H
#define SF_TESTIO_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "sf_io.h"

#define TESTIO_UNUSED __attribute__((unused))

static char testio_dir[64];

TESTIO_UNUSED static const char *testio_path(const char *name)
{
    static char buf[8][256];
    static int k;
    if (!testio_dir[0]) {
        snprintf(testio_dir, sizeof testio_dir, "/tmp/sf-test-XXXXXX");
        if (!mkdtemp(testio_dir)) { perror("mkdtemp"); exit(1); }
    }
    k = (k + 1) % 8;
    snprintf(buf[k], sizeof buf[k], "%s/%s", testio_dir, name);
    return buf[k];
}

TESTIO_UNUSED static void testio_cleanup(void)
{
    if (!testio_dir[0]) return;
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", testio_dir);
    if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", testio_dir);
}

TESTIO_UNUSED static void testio_write(const char *path, const void *data, size_t n)
{
    FILE *fp = fopen(path, "wb");
    if (!fp || fwrite(data, 1, n, fp) != n || fclose(fp)) { perror(path); exit(1); }
}

/* Reads a file whole (malloc'd, NUL-terminated); *n its length. */
TESTIO_UNUSED static unsigned char *testio_slurp(const char *path, size_t *n)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) { perror(path); exit(1); }
    size_t cap = 4096, len = 0;
    unsigned char *b = malloc(cap + 1);
    for (size_t k; b && (k = fread(b + len, 1, cap - len, fp)) > 0;) {
        len += k;
        if (len == cap) b = realloc(b, (cap *= 2) + 1);
    }
    fclose(fp);
    if (!b) exit(1);
    b[len] = '\0';
    *n = len;
    return b;
}

/* A frame exercising every dtype, 1/3/9 components, odd names, metadata. */
TESTIO_UNUSED static void testio_frame(struct sf_frame *f, size_t n, int variant)
{
    sf_frame_init(f);
    sf_frame_resize(f, n);
    if (sf_frame_add_standard(f)) exit(1);
    f->step = 1000 + 10 * variant;
    f->time = 0.1 * (variant + 1) + 1e-17;
    f->box[0] = 20 + 0.25 * variant;
    f->box[1] = 50.000000000000007;
    f->box[2] = 20;
    f->boundary = variant % 2 ? SF_BOUNDARY_LEES_EDWARDS : SF_BOUNDARY_PERIODIC;
    f->le_offset = variant % 2 ? 3.3333333333333335 : 0;
    f->shear_rate = variant % 2 ? 0.01 : 0;
    if (sf_frame_add_field(f, SF_FIELD_STRESS, SF_DTYPE_F64, 9, "eta*a^3/time", NULL) ||
        sf_frame_add_field(f, SF_FIELD_DELTA_U, SF_DTYPE_F64, 1, "a/time", NULL) ||
        sf_frame_add_field(f, SF_FIELD_WINDOW_N, SF_DTYPE_I32, 1, "", NULL) ||
        sf_frame_add_field(f, "odd/name%2F", SF_DTYPE_I64, 2, "-x", NULL))
        exit(1);
    /* pointers only after the last add: adding may move the field array */
    struct sf_field *st = sf_frame_field(f, SF_FIELD_STRESS), *du = sf_frame_field(f, SF_FIELD_DELTA_U),
                    *wc = sf_frame_field(f, SF_FIELD_WINDOW_N), *odd = sf_frame_field(f, "odd/name%2F");
    int64_t *id = sf_frame_field(f, SF_FIELD_ID)->data;
    int32_t *sp = sf_frame_field(f, SF_FIELD_SPECIES)->data;
    double *r = sf_frame_f64(f, SF_FIELD_RADIUS, 1), *x = sf_frame_f64(f, SF_FIELD_POSITION, 3),
           *v = sf_frame_f64(f, SF_FIELD_VELOCITY, 3);
    for (size_t i = 0; i < n; i++) {
        id[i] = (int64_t)i + 1 + ((int64_t)1 << 40);
        sp[i] = (int32_t)(i % 2);
        r[i] = i % 2 ? 1.4 : 1;
        for (int d = 0; d < 3; d++) {
            x[3 * i + d] = f->box[d] * (double)((i * 7 + (size_t)d * 3 + (size_t)variant) % 11) / 11.0;
            v[3 * i + d] = (d == 0 ? -1 : 1) / (double)(i + 3) + 1e-300 * variant;
        }
        for (int c = 0; c < 9; c++) ((double *)st->data)[9 * i + c] = c % 4 == 0 ? -0.0 : 1.0 / (double)(i + c + 1);
        ((double *)du->data)[i] = (double)i / 3.0 - 1;
        ((int32_t *)wc->data)[i] = -(int32_t)i;
        ((int64_t *)odd->data)[2 * i] = INT64_MIN + (int64_t)i;
        ((int64_t *)odd->data)[2 * i + 1] = INT64_MAX - (int64_t)variant;
    }
    sf_frame_meta_set(f, "seed", "12345");
    sf_frame_meta_set(f, "sf.note", "two\nlines \\ and a backslash");
    if (variant != 2) sf_frame_set_scene(f, variant == 1 ? "" : "flow shear\nrate 0.01\n");
    if (variant != 1) {
        sf_frame_history_append(f, "2000-01-01T00:00:00Z sf-init -N 4");
        sf_frame_history_append(f, "2000-01-01T00:00:01Z sf-run");
    }
}

/* Stream bytes of a frame (malloc'd). */
TESTIO_UNUSED static unsigned char *testio_encode(const struct sf_frame *f, size_t *n)
{
    unsigned char *b;
    if (sf_stream_encode(f, &b, n)) { fprintf(stderr, "encode: %s\n", sf_err_message()); exit(1); }
    return b;
}

TESTIO_UNUSED static int testio_same_bytes(const struct sf_frame *a, const struct sf_frame *b)
{
    size_t na, nb;
    unsigned char *pa = testio_encode(a, &na), *pb = testio_encode(b, &nb);
    int same = na == nb && !memcmp(pa, pb, na);
    if (!same) {
        fprintf(stderr, "frames differ (%zu vs %zu bytes)\n", na, nb);
        fwrite(pa, 1, na < 600 ? na : 600, stderr);
        fprintf(stderr, "\n----\n");
        fwrite(pb, 1, nb < 600 ? nb : 600, stderr);
        fprintf(stderr, "\n");
    }
    free(pa);
    free(pb);
    return same;
}

#endif
