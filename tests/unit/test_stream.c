/* The sf binary stream: encode -> decode -> encode is bit-exact; frames
 * concatenate; every truncation reads as the complete frames (a torn last
 * one skipped), every flipped byte and a wrong magic give an error naming
 * the frame; gzip'd streams read transparently, cut ones as far as they go; unknown
 * header keys pass through; the fuzzers' regression inputs (tests/fuzz/
 * crashes/, every target) are replayed. */
#include "check.h"
#include "testio.h"
#include "../fuzz/frames_pipeline.h"
#include "sf_law.h"
#include "sf_scene.h"
#include "sf_table.h"

#include <dirent.h>
#include <zlib.h>

/* Decode every frame of a file through sf_source; returns the error that
 * ended it (SF_EOF for a clean end) and how many frames came. */
static enum sf_err read_all(const char *path, size_t *n_frames, struct sf_frame *last)
{
    struct sf_source *s;
    enum sf_err e = sf_source_open(&s, path);
    *n_frames = 0;
    if (e) return e;
    struct sf_frame f;
    sf_frame_init(&f);
    while ((e = sf_source_next(s, &f)) == SF_OK) {
        (*n_frames)++;
        sf_frame_free(last);
        if (sf_frame_copy(last, &f)) exit(1);
    }
    sf_frame_free(&f);
    sf_source_close(s);
    return e;
}

static unsigned char *two_frames(size_t *n, size_t *first)
{
    struct sf_frame a, b;
    testio_frame(&a, 3, 0);
    testio_frame(&b, 2, 1);
    size_t na, nb;
    unsigned char *pa = testio_encode(&a, &na), *pb = testio_encode(&b, &nb);
    unsigned char *all = malloc(na + nb);
    memcpy(all, pa, na);
    memcpy(all + na, pb, nb);
    free(pa);
    free(pb);
    sf_frame_free(&a);
    sf_frame_free(&b);
    *n = na + nb;
    *first = na;
    return all;
}

static void test_round_trip(void)
{
    struct sf_frame f[3], g;
    sf_frame_init(&g);
    const char *path = testio_path("rt.sfs");
    struct sf_sink *sink;
    CHECK(sf_sink_open(&sink, path, 0) == SF_OK);
    for (int k = 0; k < 3; k++) {
        testio_frame(&f[k], (size_t)(5 + k), k);
        CHECK(sf_sink_write(sink, &f[k]) == SF_OK);
    }
    CHECK(sf_sink_close(sink) == SF_OK);
    struct sf_source *s;
    CHECK(sf_source_open(&s, path) == SF_OK);
    CHECK(sf_source_format(s) == SF_FORMAT_STREAM);
    for (int k = 0; k < 3; k++) {
        CHECK(sf_source_next(s, &g) == SF_OK);
        CHECK(testio_same_bytes(&f[k], &g));
        CHECK(g.n_particles == f[k].n_particles && g.time == f[k].time && g.le_offset == f[k].le_offset);
        CHECK(!strcmp(sf_frame_meta_get(&g, "sf.note"), "two\nlines \\ and a backslash"));
        CHECK((g.scene == NULL) == (f[k].scene == NULL));
    }
    CHECK(sf_source_next(s, &g) == SF_EOF);
    sf_source_close(s);
    /* the file is exactly the concatenated encodings */
    size_t n, len = 0;
    unsigned char *file = testio_slurp(path, &n);
    for (int k = 0; k < 3; k++) {
        size_t m;
        unsigned char *b = testio_encode(&f[k], &m);
        CHECK(len + m <= n && !memcmp(file + len, b, m));
        len += m;
        free(b);
        sf_frame_free(&f[k]);
    }
    CHECK(len == n);
    free(file);
    sf_frame_free(&g);
}

static void test_gzip_and_unknown_keys(void)
{
    size_t n, first;
    unsigned char *all = two_frames(&n, &first);
    const char *gz = testio_path("two.sfs.gz");
    gzFile g = gzopen(gz, "wb9");
    CHECK(g && gzwrite(g, all, (unsigned)n) == (int)n && gzclose(g) == Z_OK);
    struct sf_frame f;
    sf_frame_init(&f);
    size_t frames;
    CHECK(read_all(gz, &frames, &f) == SF_EOF);
    CHECK(frames == 2);
    /* a sink with SF_SINK_GZIP writes gzip that reads back the same */
    struct sf_frame a;
    testio_frame(&a, 4, 2);
    struct sf_sink *sink;
    CHECK(sf_sink_open(&sink, testio_path("sink.gz"), SF_SINK_GZIP) == SF_OK);
    CHECK(sf_sink_write(sink, &a) == SF_OK && sf_sink_write(sink, &a) == SF_OK);
    CHECK(sf_sink_close(sink) == SF_OK);
    size_t zn;
    unsigned char *z = testio_slurp(testio_path("sink.gz"), &zn);
    CHECK(zn > 2 && z[0] == 0x1f && z[1] == 0x8b);
    free(z);
    CHECK(read_all(testio_path("sink.gz"), &frames, &f) == SF_EOF);
    CHECK(frames == 2 && testio_same_bytes(&a, &f));
    /* an unknown key (with a valid CRC) is passed through */
    sf_frame_meta_set(&a, "mystery", "42 and more");
    size_t m;
    unsigned char *b = testio_encode(&a, &m);
    testio_write(testio_path("meta.sfs"), b, m);
    free(b);
    sf_log_set_level(SF_LOG_QUIET);
    CHECK(read_all(testio_path("meta.sfs"), &frames, &f) == SF_EOF);
    sf_log_set_level(SF_LOG_DEFAULT);
    CHECK(frames == 1 && !strcmp(sf_frame_meta_get(&f, "mystery") ? sf_frame_meta_get(&f, "mystery") : "", "42 and more"));
    CHECK(testio_same_bytes(&a, &f));
    sf_frame_free(&a);
    sf_frame_free(&f);
    free(all);
}

/* Every cut of a two-frame stream reads as its complete frames: a cut at 0
 * or at the frame boundary is a clean end, anything else a torn final frame
 * (what a killed writer leaves), skipped with a warning. A torn frame with
 * more data after it is corruption, an error naming the frame; so is a cut
 * gzip'd stream's inside, while its cut end reads as the frames before. */
static void test_truncation(void)
{
    size_t n, first;
    unsigned char *all = two_frames(&n, &first);
    const char *path = testio_path("cut.sfs");
    struct sf_frame f;
    sf_frame_init(&f);
    int bad = 0;
    sf_log_set_level(SF_LOG_QUIET); /* torn frames warn */
    for (size_t cut = 0; cut < n; cut++) {
        testio_write(path, all, cut);
        size_t frames;
        enum sf_err e = read_all(path, &frames, &f);
        if (e != SF_EOF || frames != (cut < first ? 0u : 1u)) {
            if (bad++ < 5) fprintf(stderr, "cut %zu: %d, %zu frames '%s'\n", cut, (int)e, frames, sf_err_message());
        }
    }
    CHECK(bad == 0);
    /* frame 0 torn inside its data, then the start of frame 1: frame 0 runs
     * into frame 1; torn, then all of frame 1: its trailer is not there */
    unsigned char *two = malloc(n);
    size_t keep = first - 40, frames;
    memcpy(two, all, keep);
    memcpy(two + keep, all + first, n - first);
    testio_write(path, two, keep + 30);
    CHECK(read_all(path, &frames, &f) == SF_ERR_FORMAT && frames == 0);
    CHECK(strstr(sf_err_message(), "cut.sfs: frame 0: ") && strstr(sf_err_message(), "runs on into another one"));
    testio_write(path, two, keep + n - first);
    CHECK(read_all(path, &frames, &f) == SF_ERR_FORMAT && frames == 0);
    CHECK(strstr(sf_err_message(), "cut.sfs: frame 0: bad trailer") != NULL);
    /* torn in the header, then frame 1 */
    memcpy(two + 20, all + first, n - first);
    testio_write(path, two, 20 + n - first);
    CHECK(read_all(path, &frames, &f) == SF_ERR_FORMAT && frames == 0);
    CHECK(strstr(sf_err_message(), "cut.sfs: frame 0: ") != NULL);
    free(two);
    /* gzip: cut anywhere, the complete frames read (each frame is followed by a
     * sync point, so a cut after the first one's gives that frame) */
    const char *gz = testio_path("cut.sfs.gz");
    struct sf_sink *sink;
    struct sf_frame a, b;
    testio_frame(&a, 3, 0);
    testio_frame(&b, 2, 1);
    CHECK(sf_sink_open(&sink, gz, SF_SINK_GZIP) == SF_OK);
    CHECK(sf_sink_write(sink, &a) == SF_OK && sf_sink_write(sink, &b) == SF_OK);
    CHECK(sf_sink_close(sink) == SF_OK);
    size_t zn;
    unsigned char *z = testio_slurp(gz, &zn);
    int bad_gz = 0, one = 0;
    for (size_t cut = 11; cut + 8 < zn; cut += 7) { /* not into the gzip trailer */
        testio_write(gz, z, cut);
        enum sf_err e = read_all(gz, &frames, &f);
        if (e != SF_EOF) bad_gz++;
        one += frames == 1;
    }
    CHECK(bad_gz == 0);
    CHECK(one > 0);
    testio_write(gz, z, zn);
    CHECK(read_all(gz, &frames, &f) == SF_EOF && frames == 2);
    /* and gzip followed by data that is not gzip, or by garbage: errors */
    unsigned char *zz = malloc(zn + n);
    memcpy(zz, z, zn);
    memcpy(zz + zn, all, n);
    testio_write(gz, zz, zn + n);
    CHECK(read_all(gz, &frames, &f) == SF_ERR_FORMAT);
    CHECK(strstr(sf_err_message(), "data after the end of the gzip stream is not gzip") != NULL);
    memcpy(zz + zn, "garbage\n", 8);
    testio_write(gz, zz, zn + 8);
    CHECK(read_all(gz, &frames, &f) == SF_ERR_FORMAT && frames == 2);
    memset(zz + zn, 0, 5);
    testio_write(gz, zz, zn + 5);
    CHECK(read_all(gz, &frames, &f) != SF_EOF);
    free(zz);
    free(z);
    sf_log_set_level(SF_LOG_DEFAULT);
    sf_frame_free(&a);
    sf_frame_free(&b);
    free(all);
    sf_frame_free(&f);
}

/* Every single flipped byte is caught (CRC-32 over header and data; the
 * trailer checks itself by its magic, CRC and length). */
static void test_flips(void)
{
    size_t n, first;
    unsigned char *all = two_frames(&n, &first);
    const char *path = testio_path("flip.sfs");
    struct sf_frame f;
    sf_frame_init(&f);
    int bad = 0, crc = 0;
    sf_log_set_level(SF_LOG_QUIET); /* flips into header keys warn */
    for (size_t i = 0; i < n; i++) {
        all[i] ^= 0x20;
        testio_write(path, all, n);
        all[i] ^= 0x20;
        size_t frames;
        enum sf_err e = read_all(path, &frames, &f);
        const char *want = i < first ? "frame 0: " : "frame 1: ";
        if (e != SF_ERR_FORMAT || !strstr(sf_err_message(), want)) {
            if (bad++ < 5) fprintf(stderr, "flip %zu: %d '%s'\n", i, (int)e, sf_err_message());
        }
        crc += strstr(sf_err_message(), "CRC-32 mismatch") != NULL;
    }
    sf_log_set_level(SF_LOG_DEFAULT);
    CHECK(bad == 0);
    CHECK(crc > (int)(n / 2)); /* most flips land in data the CRC covers */
    /* a flip in a raw float of frame 1 says CRC and names frame 1 */
    all[n - 20] ^= 1;
    testio_write(path, all, n);
    size_t frames;
    CHECK(read_all(path, &frames, &f) == SF_ERR_FORMAT && frames == 1);
    CHECK(strstr(sf_err_message(), "flip.sfs: frame 1: CRC-32 mismatch") != NULL);
    all[n - 20] ^= 1;
    /* wrong magic in the second frame */
    all[first] = 'X';
    testio_write(path, all, n);
    CHECK(read_all(path, &frames, &f) == SF_ERR_FORMAT && frames == 1);
    CHECK(strstr(sf_err_message(), "frame 1: wrong magic") != NULL);
    /* wrong magic at the start: not any format sf knows */
    all[0] = 'X';
    testio_write(path, all, n);
    CHECK(read_all(path, &frames, &f) == SF_ERR_FORMAT && frames == 0);
    CHECK(strstr(sf_err_message(), "flip.sfs: frame 0: not an sf stream") != NULL);
    free(all);
    sf_frame_free(&f);
}

/* Inputs a fuzzer once crashed on (tests/fuzz/crashes/<target>/) must be
 * handled: any result but a crash or leak is fine. */
static void test_fuzz_regressions(void)
{
    static const char *const targets[] = {"stream", "lammps", "h5md", "frames", "scene", "law", "table"};
    const char *top = getenv("SF_TOP");
    sf_log_set_level(SF_LOG_QUIET);
    int replayed = 0;
    for (size_t t = 0; t < sizeof targets / sizeof *targets; t++) {
        char dir[512];
        snprintf(dir, sizeof dir, "%s/tests/fuzz/crashes/%s", top ? top : ".", targets[t]);
        DIR *d = opendir(dir);
        if (!d) continue;
        for (struct dirent *de; (de = readdir(d));) {
            if (de->d_name[0] == '.') continue;
            char path[1024];
            snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
            struct sf_frame f;
            sf_frame_init(&f);
            size_t frames;
            if (t < 3) {
                read_all(path, &frames, &f);
            } else if (t == 3) {
                frames_pipeline(path);
            } else if (t == 4) {
                size_t n;
                unsigned char *text = testio_slurp(path, &n);
                struct sf_scene sc;
                sf_scene_parse((const char *)text, path, &sc);
                sf_scene_free(&sc);
                free(text);
            } else if (t == 5) {
                struct sf_law law;
                sf_law_init(&law);
                sf_law_read(path, &law);
                sf_law_free(&law);
            } else {
                struct sf_table tab;
                if (sf_table_read(path, &tab) == SF_OK) sf_table_free(&tab);
            }
            sf_frame_free(&f);
            replayed++;
        }
        closedir(d);
    }
    CHECK(replayed > 0);
    sf_log_set_level(SF_LOG_DEFAULT);
}

int main(void)
{
    sf_log_init("test_stream");
    test_round_trip();
    test_gzip_and_unknown_keys();
    test_truncation();
    test_flips();
    test_fuzz_regressions();
    testio_cleanup();
    CHECK_DONE();
}
