/* LAMMPS dump reader: real dumps from Debian's lmp (tests/fixtures/lammps,
 * made by in.granular) parse into exactly the frames an independent Python
 * implementation of the documented rules wrote (make_stream.py -> *.sfs);
 * hand-made dumps check the conversions against values worked by hand; bad
 * input gives one-line errors naming file, frame and line. */
#include "check.h"
#include "testio.h"

#include <zlib.h>

static const char *fixture(const char *name)
{
    static char bufs[2][512];
    static int k;
    char *buf = bufs[k ^= 1];
    const char *top = getenv("SF_TOP");
    snprintf(buf, sizeof bufs[0], "%s/tests/fixtures/lammps/%s", top ? top : ".", name);
    return buf;
}

/* Every frame of a and b (both via sf_source) is the same stream bytes. */
static void same_frames(const char *a, const char *b, size_t expect_frames)
{
    char pa[512], pb[512];
    snprintf(pa, sizeof pa, "%s", a);
    snprintf(pb, sizeof pb, "%s", b);
    struct sf_source *sa, *sb;
    CHECK(sf_source_open(&sa, pa) == SF_OK);
    CHECK(sf_source_open(&sb, pb) == SF_OK);
    CHECK(sf_source_format(sa) == SF_FORMAT_LAMMPS);
    CHECK(sf_source_format(sb) == SF_FORMAT_STREAM);
    struct sf_frame fa, fb;
    sf_frame_init(&fa);
    sf_frame_init(&fb);
    size_t k = 0;
    for (;; k++) {
        enum sf_err ea = sf_source_next(sa, &fa), eb = sf_source_next(sb, &fb);
        if (ea && ea != SF_EOF) fprintf(stderr, "%s\n", sf_err_message());
        CHECK(ea == eb);
        if (ea || eb) break;
        CHECK(testio_same_bytes(&fa, &fb));
    }
    CHECK(k == expect_frames);
    sf_frame_free(&fa);
    sf_frame_free(&fb);
    sf_source_close(sa);
    sf_source_close(sb);
}

static void test_fixtures(void)
{
    sf_lammps_set_timestep(0.0005);
    same_frames(fixture("ortho.dump"), fixture("ortho.sfs"), 4);
    same_frames(fixture("tri.dump"), fixture("tri.sfs"), 4);
    /* gzip'd dump, read transparently */
    size_t n;
    unsigned char *b = testio_slurp(fixture("ortho.dump"), &n);
    const char *gz = testio_path("ortho.dump.gz");
    gzFile g = gzopen(gz, "wb");
    CHECK(g && gzwrite(g, b, (unsigned)n) == (int)n && gzclose(g) == Z_OK);
    free(b);
    same_frames(gz, fixture("ortho.sfs"), 4);
    sf_lammps_set_timestep(1);
}

static enum sf_err read_text(const char *text, struct sf_frame *f, size_t n_frames)
{
    const char *path = testio_path("hand.dump");
    testio_write(path, text, strlen(text));
    struct sf_source *s;
    enum sf_err e = sf_source_open(&s, path);
    if (e) return e;
    for (size_t k = 0; k < n_frames && !e; k++) e = sf_source_next(s, f);
    sf_source_close(s);
    return e;
}

static void test_triclinic_by_hand(void)
{
    /* box x [1, 11) y [-2, 3) z [0, 4), xy tilt 3: bounding x is [1, 14).
     * atom 7: scaled (0.5, 0.2, 0.25) -> x = 0.5*10 + 0.2*3 = 5.6, y = 1, z = 1.
     * atom 3: unscaled would be simpler; here scaled (0.1, 1.1, 0.5): y = 5.5
     * is one image above: y -> 0.5, x = 1 + 1.1*3 - 3 = 1.3, z = 2. */
    const char *text =
        "ITEM: TIMESTEP\n40\nITEM: NUMBER OF ATOMS\n2\n"
        "ITEM: BOX BOUNDS xy xz yz pp pp pp\n1 14 3\n-2 3 0\n0 4 0\n"
        "ITEM: ATOMS zs ys xs id type diameter c_x[4] c_x[1] c_x[2] c_x[3] c_x[5] c_x[6] q\n"
        "0.25 0.2 0.5 7 2 2.8 4 1 2 3 5 6 -1.5\n"
        "0.5 1.1 0.1 3 1 2 -0 0 0 0 0 0 2\n";
    struct sf_frame f;
    sf_frame_init(&f);
    CHECK(read_text(text, &f, 1) == SF_OK);
    CHECK(f.n_particles == 2 && f.step == 40);
    CHECK_CLOSE(f.time, 40, 0, 0);
    CHECK(f.boundary == SF_BOUNDARY_LEES_EDWARDS);
    CHECK_CLOSE(f.le_offset, 3, 0, 0);
    CHECK_CLOSE(f.box[0], 10, 0, 0);
    CHECK_CLOSE(f.box[1], 5, 0, 0);
    CHECK_CLOSE(f.box[2], 4, 0, 0);
    const int64_t *id = sf_frame_field(&f, SF_FIELD_ID)->data;
    const int32_t *sp = sf_frame_field(&f, SF_FIELD_SPECIES)->data;
    const double *r = sf_frame_f64(&f, SF_FIELD_RADIUS, 1), *x = sf_frame_f64(&f, SF_FIELD_POSITION, 3),
                 *st = sf_frame_f64(&f, SF_FIELD_STRESS, 9), *q = sf_frame_f64(&f, "q", 1);
    CHECK(r && x && st && q);
    CHECK(sf_frame_f64(&f, SF_FIELD_VELOCITY, 3) == NULL); /* no vx vy vz: no velocity field */
    if (!r || !x || !st || !q) return;
    CHECK(id[0] == 3 && id[1] == 7); /* sorted by id */
    CHECK(sp[0] == 0 && sp[1] == 1);
    CHECK_CLOSE(r[1], 1.4, 0, 0);
    CHECK_CLOSE(x[0], 1.3, 1e-14, 0);
    CHECK_CLOSE(x[1], 0.5, 1e-14, 0);
    CHECK_CLOSE(x[2], 2, 1e-14, 0);
    CHECK_CLOSE(x[3], 5.6, 1e-14, 0);
    CHECK_CLOSE(x[4], 1, 1e-14, 0);
    CHECK_CLOSE(x[5], 1, 1e-14, 0);
    /* S = (xx yy zz xy xz yz) = (1 2 3 4 5 6) -> Pi = -S, symmetric, row-major */
    static const double pi[9] = {-1, -4, -5, -4, -2, -6, -5, -6, -3};
    for (int c = 0; c < 9; c++) CHECK_CLOSE(st[9 + c], pi[c], 0, 0);
    CHECK_CLOSE(q[0], 2, 0, 0);
    CHECK_CLOSE(q[1], -1.5, 0, 0);
    sf_frame_free(&f);
}

static void test_orthogonal_by_hand(void)
{
    /* unwrapped coordinates far outside, ITEM: TIME, radius, omega, force */
    const char *text =
        "ITEM: TIME\n2.5\nITEM: TIMESTEP\n7\nITEM: NUMBER OF ATOMS\n1\n"
        "ITEM: BOX BOUNDS pp pp pp\n-5 5\n0 10\n10 30\n"
        "ITEM: ATOMS id type radius xu yu zu vx vy vz omegax omegay omegaz fx fy fz\n"
        "1 1 1 -27 35 9 1 2 3 4 5 6 7 8 9\n"
        "ITEM: TIMESTEP\n8\nITEM: NUMBER OF ATOMS\n0\n"
        "ITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ATOMS id type x y z\n\n\n";
    struct sf_frame f;
    sf_frame_init(&f);
    CHECK(read_text(text, &f, 1) == SF_OK);
    CHECK_CLOSE(f.time, 2.5, 0, 0);
    CHECK(sf_frame_meta_get(&f, "sf.lammps_dt") == NULL);
    CHECK(f.boundary == SF_BOUNDARY_PERIODIC && f.le_offset == 0);
    const double *x = sf_frame_f64(&f, SF_FIELD_POSITION, 3), *w = sf_frame_f64(&f, SF_FIELD_OMEGA, 3),
                 *fo = sf_frame_f64(&f, "force", 3), *v = sf_frame_f64(&f, SF_FIELD_VELOCITY, 3);
    CHECK(x && w && fo && v);
    if (x && w && fo && v) {
        /* -27 - (-5) = -22 -> 8 in [0, 10); 35 -> 5; 9 - 10 = -1 -> 19 in [0, 20) */
        CHECK_CLOSE(x[0], 8, 0, 0);
        CHECK_CLOSE(x[1], 5, 0, 0);
        CHECK_CLOSE(x[2], 19, 0, 0);
        CHECK(v[2] == 3 && w[0] == 4 && fo[2] == 9);
    }
    /* the second frame has no atoms; trailing blank lines are the end */
    CHECK(read_text(text, &f, 2) == SF_OK);
    CHECK(f.n_particles == 0 && f.step == 8);
    CHECK(read_text(text, &f, 3) == SF_EOF);
    sf_frame_free(&f);
}

/* The error for `text` at frame `frame` mentions `want`. */
static void check_error(const char *text, size_t frames, const char *want)
{
    struct sf_frame f;
    sf_frame_init(&f);
    enum sf_err e = read_text(text, &f, frames);
    CHECK(e == SF_ERR_FORMAT);
    const char *m = sf_err_message();
    int ok = strstr(m, want) != NULL && strstr(m, "hand.dump: ") != NULL && !strchr(m, '\n');
    if (!ok) fprintf(stderr, "message '%s' lacks '%s'\n", m, want);
    CHECK(ok);
    sf_frame_free(&f);
}

#define HEAD "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"

static void test_errors(void)
{
    check_error(HEAD "ITEM: ATOMS id type x y z\n1 1 0 0 0\n2 1 0 0.5 zero\n", 1,
                "frame 0: line 11: column 'z': expected a finite number, got 'zero'");
    check_error(HEAD "ITEM: ATOMS id type x y z\n1 1 0 0 0\n2 1 0 0 0\n" HEAD "ITEM: ATOMS id type x y z\n1 1 0 0\n", 2,
                "frame 1: line 21: expected 5 columns, got 4");
    /* a frame the input ends inside (a killed writer) is skipped: the input ends */
    struct sf_frame t;
    sf_frame_init(&t);
    CHECK(read_text(HEAD "ITEM: ATOMS id type x y z\n1 1 0 0 0\n", &t, 1) == SF_EOF);
    CHECK(read_text(HEAD "ITEM: ATOMS id type x y z\n1 1 0 0 0\n2 1 0 0 0\n" HEAD "ITEM: ATOMS id type x y z\n1 1 0 0 0\n2 1 0 0.12", &t,
                    2) == SF_EOF);
    CHECK(read_text(HEAD "ITEM: ATOMS id type x y z\n1 1 0 0 0\n2 1 0 0 0\nITEM: TIMEST", &t, 2) == SF_EOF);
    CHECK(read_text(HEAD "ITEM: ATOMS id type x y z\n1 1 0 0 0\n2 1 0 0 0\n", &t, 1) == SF_OK && t.n_particles == 2);
    sf_frame_free(&t);
    check_error(HEAD "ITEM: ATOMS id type x y z\n1 1 0 0 0\n1 1 0 0.5 0\n", 1, "hand.dump: frame 0: particles 0 and 1 have the same id 1");
    check_error("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n0 10\n"
                "ITEM: ATOMS id type xs ys zs\n1 1 1e308 0 0\n2 1 0 0 0\n",
                1, "frame 0: atom id 1: its coordinates give a non-finite position");
    check_error(HEAD "ITEM: ATOMS id type radius x y z\n1 1 -1 0 0 0\n2 1 1 0 0 0\n", 1, "frame 0: particle 0 has radius -1");
    check_error(HEAD "ITEM: ATOMS id type x y\n", 1, "lacks coordinates");
    check_error(HEAD "ITEM: ATOMS id type x y z\n1 1 nan 0 0\n2 1 0 0 0\n", 1, "line 10: column 'x'");
    check_error("ITEM: TIMESTEP\nten\n", 1, "frame 0: line 2: expected an integer timestep");
    check_error("ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMS\n-3\n", 1, "line 4: expected a number of atoms");
    check_error("ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS xy xz yz pp pp pp\n0 2 0\n0 1 0.5\n0 1 0\n", 1,
                "xz or yz tilt is not supported");
    check_error("ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n1 1\n0 1\n0 1\n", 1, "box edge 0");
    check_error(HEAD "ITEM: ATOMS id type x y z\n1 1 0 0 0\n2 1 0 0 0\nhello\n", 2, "frame 1: line 12: expected 'ITEM: TIMESTEP'");
    check_error(HEAD "ITEM: ATOMS id type x y z x\n", 1, "appears twice");
    check_error(HEAD "ITEM: ATOMS id type x y z\n1 0 0 0 0\n2 1 0 0 0\n", 1, "expected a type >= 1");
}

int main(void)
{
    sf_log_init("test_lammps");
    sf_log_set_level(SF_LOG_QUIET);
    test_fixtures();
    test_triclinic_by_hand();
    test_orthogonal_by_hand();
    test_errors();
    testio_cleanup();
    CHECK_DONE();
}
