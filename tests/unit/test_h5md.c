/* H5MD writer and reader: stream -> H5MD -> stream is bit-exact for every
 * field kind and frame value; several frames append; a fixed N and field
 * set per file is enforced with a clear message; format detection. */
#include "check.h"
#include "testio.h"

#include <hdf5.h>

static void write_frames(const char *path, struct sf_frame *frames, size_t n_frames)
{
    struct sf_h5md_writer *w;
    CHECK(sf_h5md_create(&w, path) == SF_OK);
    for (size_t k = 0; k < n_frames; k++) CHECK(sf_h5md_write(w, &frames[k]) == SF_OK);
    CHECK(sf_h5md_flush(w) == SF_OK);
    CHECK(sf_h5md_close(w) == SF_OK);
}

static void test_round_trip(void)
{
    enum { NF = 3 };
    struct sf_frame frames[NF], g;
    for (int k = 0; k < NF; k++) testio_frame(&frames[k], 7, k);
    /* a field named like the reserved group, and one starting with a dot */
    for (int k = 0; k < NF; k++) {
        CHECK(sf_frame_add_field(&frames[k], "box", SF_DTYPE_F64, 3, "a", NULL) == SF_OK);
        CHECK(sf_frame_add_field(&frames[k], ".dot", SF_DTYPE_I32, 4, "", NULL) == SF_OK);
        sf_frame_f64(&frames[k], "box", 3)[4] = 42.5;
        ((int32_t *)sf_frame_field(&frames[k], ".dot")->data)[27] = -7;
    }
    const char *path = testio_path("rt.h5");
    write_frames(path, frames, NF);
    /* through the generic source: detected from the first bytes, name says nothing */
    const char *odd = testio_path("rt.stream");
    CHECK(rename(path, odd) == 0);
    struct sf_source *s;
    CHECK(sf_source_open(&s, odd) == SF_OK);
    CHECK(sf_source_format(s) == SF_FORMAT_H5MD);
    sf_frame_init(&g);
    for (int k = 0; k < NF; k++) {
        CHECK(sf_source_next(s, &g) == SF_OK);
        CHECK(testio_same_bytes(&frames[k], &g));
    }
    CHECK(sf_source_next(s, &g) == SF_EOF);
    CHECK(sf_source_frames_read(s) == NF);
    sf_source_close(s);
    /* the scene/history null-vs-empty distinction survives */
    CHECK(frames[1].scene && !frames[1].scene[0] && !frames[2].scene && !frames[1].history);
    sf_frame_free(&g);
    for (int k = 0; k < NF; k++) sf_frame_free(&frames[k]);
}

static void test_layout(void)
{
    struct sf_frame f;
    testio_frame(&f, 5, 1);
    const char *path = testio_path("layout.h5");
    write_frames(path, &f, 1);
    hid_t file = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    CHECK(file >= 0);
    static const char *const must[] = {"/h5md", "/h5md/author", "/h5md/creator", "/particles/all/box/edges/value",
                                       "/particles/all/position/value", "/particles/all/position/step",
                                       "/particles/all/position/time", "/particles/all/stress/value",
                                       "/particles/all/odd%2Fname%252F/value", "/observables/sf_le_offset/value",
                                       "/parameters/sf/scene/value"};
    for (size_t i = 0; i < sizeof must / sizeof *must; i++) {
        htri_t ok = H5Lexists(file, must[i], H5P_DEFAULT) > 0;
        /* H5Lexists needs each intermediate to exist: check them in order */
        if (!ok) fprintf(stderr, "missing %s\n", must[i]);
        CHECK(ok);
    }
    hid_t d = H5Dopen2(file, "/particles/all/stress/value", H5P_DEFAULT);
    hid_t sp = H5Dget_space(d);
    hsize_t dims[3];
    CHECK(H5Sget_simple_extent_ndims(sp) == 3);
    H5Sget_simple_extent_dims(sp, dims, NULL);
    CHECK(dims[0] == 1 && dims[1] == 5 && dims[2] == 9);
    hid_t pl = H5Dget_create_plist(d);
    hsize_t chunk[3];
    CHECK(H5Pget_chunk(pl, 3, chunk) == 3);
    CHECK(chunk[0] == 1 && chunk[1] == 5 && chunk[2] == 9); /* one frame per chunk */
    H5Pclose(pl);
    H5Sclose(sp);
    H5Dclose(d);
    hid_t a = H5Aopen_by_name(file, "/h5md", "version", H5P_DEFAULT, H5P_DEFAULT);
    int version[2] = {0, 0};
    CHECK(a >= 0 && H5Aread(a, H5T_NATIVE_INT, version) >= 0);
    CHECK(version[0] == 1 && version[1] == 1);
    H5Aclose(a);
    a = H5Aopen_by_name(file, "/particles/all/box", "dimension", H5P_DEFAULT, H5P_DEFAULT);
    int dim = 0;
    CHECK(a >= 0 && H5Aread(a, H5T_NATIVE_INT, &dim) >= 0 && dim == 3);
    H5Aclose(a);
    H5Fclose(file);
    sf_frame_free(&f);
}

static void test_fixed_shape(void)
{
    struct sf_frame a, b;
    testio_frame(&a, 4, 0);
    testio_frame(&b, 5, 0);
    struct sf_h5md_writer *w;
    CHECK(sf_h5md_create(&w, testio_path("n.h5")) == SF_OK);
    CHECK(sf_h5md_write(w, &a) == SF_OK);
    CHECK(sf_h5md_write(w, &b) == SF_ERR_FORMAT);
    CHECK(strstr(sf_err_message(), "frame 1 has 5 particles") != NULL);
    sf_frame_free(&b);
    testio_frame(&b, 4, 0);
    sf_frame_remove_field(&b, SF_FIELD_STRESS);
    CHECK(sf_h5md_write(w, &b) == SF_ERR_FORMAT);
    CHECK(strstr(sf_err_message(), "fields differ") != NULL);
    CHECK(sf_h5md_close(w) == SF_OK);
    sf_frame_free(&a);
    sf_frame_free(&b);
}

static void test_empty_and_bad(void)
{
    /* zero particles, no fields */
    struct sf_frame f, g;
    sf_frame_init(&f);
    sf_frame_init(&g);
    f.box[0] = f.box[1] = f.box[2] = 3;
    f.step = -5;
    const char *path = testio_path("empty.h5");
    write_frames(path, &f, 1);
    struct sf_h5md_reader *r;
    CHECK(sf_h5md_open_read(&r, path) == SF_OK);
    CHECK(sf_h5md_read_next(r, &g) == SF_OK);
    CHECK(testio_same_bytes(&f, &g));
    CHECK(sf_h5md_read_next(r, &g) == SF_EOF);
    sf_h5md_close_read(r);
    /* an HDF5 file that is not H5MD */
    hid_t file = H5Fcreate(testio_path("plain.h5"), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    H5Fclose(file);
    CHECK(sf_h5md_open_read(&r, testio_path("plain.h5")) == SF_ERR_FORMAT);
    CHECK(strstr(sf_err_message(), "no /particles") != NULL);
    /* a file cut short */
    size_t n;
    unsigned char *b = testio_slurp(path, &n);
    testio_write(testio_path("cut.h5"), b, n / 2);
    free(b);
    struct sf_source *s;
    enum sf_err e = sf_source_open(&s, testio_path("cut.h5"));
    CHECK(e == SF_ERR_FORMAT);
    if (!e) sf_source_close(s);
    sf_frame_free(&f);
    sf_frame_free(&g);
}

/* Text rows: a string longer than any before widens the rows (the earlier
 * ones read back as they were, over several column chunks), and a null
 * string stays null beside empty ones; the dataset is [F][W] bytes. */
static void test_text_rows(void)
{
    enum { NF = 5 };
    struct sf_frame frames[NF], g;
    size_t long_n = 700;
    char *long_scene = malloc(long_n + 1);
    CHECK(long_scene != NULL);
    for (size_t i = 0; i < long_n; i++) long_scene[i] = (char)('a' + i % 26);
    long_scene[long_n] = '\0';
    const char *scenes[NF] = {NULL, "x", long_scene, "", NULL};
    for (int k = 0; k < NF; k++) {
        testio_frame(&frames[k], 3, 0);
        frames[k].step = k;
        CHECK(sf_frame_set_scene(&frames[k], scenes[k]) == SF_OK);
        if (k == 3) CHECK(sf_frame_meta_set(&frames[k], "sf.long", long_scene) == SF_OK);
    }
    const char *path = testio_path("text.h5");
    write_frames(path, frames, NF);
    struct sf_h5md_reader *r;
    CHECK(sf_h5md_open_read(&r, path) == SF_OK);
    sf_frame_init(&g);
    for (int k = 0; k < NF; k++) {
        CHECK(sf_h5md_read_next(r, &g) == SF_OK);
        CHECK(testio_same_bytes(&frames[k], &g));
        CHECK(scenes[k] ? g.scene && !strcmp(g.scene, scenes[k]) : !g.scene);
    }
    CHECK(sf_h5md_read_next(r, &g) == SF_EOF);
    sf_h5md_close_read(r);
    hid_t file = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t d = H5Dopen2(file, "/parameters/sf/scene/value", H5P_DEFAULT);
    hid_t t = H5Dget_type(d), sp = H5Dget_space(d);
    hsize_t dims[2] = {0, 0};
    CHECK(H5Tget_class(t) == H5T_INTEGER && H5Tget_size(t) == 1 && H5Tget_sign(t) == H5T_SGN_NONE);
    CHECK(H5Sget_simple_extent_ndims(sp) == 2);
    H5Sget_simple_extent_dims(sp, dims, NULL);
    CHECK(dims[0] == NF && dims[1] == long_n + 1);
    unsigned char row[2] = {9, 9};
    hsize_t start[2] = {0, 0}, count[2] = {1, 2};
    hid_t ms = H5Screate_simple(2, count, NULL);
    H5Sselect_hyperslab(sp, H5S_SELECT_SET, start, NULL, count, NULL);
    CHECK(H5Dread(d, H5T_NATIVE_UCHAR, ms, sp, H5P_DEFAULT, row) >= 0);
    CHECK(row[0] == 0 && row[1] == 1); /* the null mark */
    CHECK(H5Aexists(d, "sf_text") > 0);
    H5Sclose(ms);
    H5Sclose(sp);
    H5Tclose(t);
    H5Dclose(d);
    H5Fclose(file);
    sf_frame_free(&g);
    for (int k = 0; k < NF; k++) sf_frame_free(&frames[k]);
    free(long_scene);
}

int main(void)
{
    sf_log_init("test_h5md");
    test_round_trip();
    test_layout();
    test_fixed_shape();
    test_empty_and_bad();
    test_text_rows();
    testio_cleanup();
    CHECK_DONE();
}
