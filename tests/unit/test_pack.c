/* test_pack: sf_pack counting, the cell-list overlap against brute force,
 * packings up to phi = 0.64 checked pair by pair, determinism, errors. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include <gsl/gsl_rng.h>

#include "check.h"
#include "sf_frame.h"
#include "sf_pack.h"

/* Largest overlap over all pairs, periodic minimum image: the oracle. */
static double brute_max_overlap(size_t n, const double *r, const double *x, const double box[3])
{
    double worst = 0;
    for (size_t i = 0; i < n; i++)
        for (size_t j = i + 1; j < n; j++) {
            double r2 = 0;
            for (int d = 0; d < 3; d++) {
                double dx = x[3 * i + d] - x[3 * j + d];
                dx -= box[d] * round(dx / box[d]);
                r2 += dx * dx;
            }
            double delta = r[i] + r[j] - sqrt(r2);
            if (delta > worst) worst = delta;
        }
    return worst;
}

static int wrapped(size_t n, const double *x, const double box[3])
{
    for (size_t i = 0; i < n; i++)
        for (int d = 0; d < 3; d++)
            if (!(x[3 * i + d] >= 0 && x[3 * i + d] < box[d])) return 0;
    return 1;
}

static int stop_at_once(void *ctx, const struct sf_pack_status *s)
{
    (void)s;
    ++*(int *)ctx;
    return 1;
}

static void test_counting(void)
{
    /* SPEC E5: mean volume 7.841 a^3; N = 1530, 3061, 6121 at phi 0.60 in
     * 20 x {50, 100, 200} x 20 */
    CHECK_CLOSE(sf_pack_mean_volume(1.4, 0.5), 4.0 / 3.0 * M_PI * 1.872, 1e-15, 0);
    CHECK_CLOSE(sf_pack_mean_volume(1.4, 0.5), 7.841, 1e-4, 0);
    double Ly[3] = {50, 100, 200};
    long expect[3] = {1530, 3061, 6121};
    for (int k = 0; k < 3; k++) {
        double box[3] = {20, Ly[k], 20};
        size_t n_large = 0;
        size_t n = sf_pack_count_for_phi(0.60, box, 1.4, 0.5, &n_large);
        CHECK(labs((long)n - expect[k]) <= 1);
        CHECK(n_large == n / 2 || n_large == (n + 1) / 2);
        double phi = sf_pack_phi(n, n_large, 1.4, box[0] * box[1] * box[2]);
        CHECK_CLOSE(phi, 0.60, 1e-3, 0);
    }
    CHECK(sf_pack_n_large(10, 0.5) == 5);
    CHECK(sf_pack_n_large(10, 0.0) == 0);
    CHECK(sf_pack_n_large(10, 1.0) == 10);
    CHECK(sf_pack_n_large(7, 0.3) == 2);
    /* 2 small + 1 large (r = 2) in V = 100: (4/3) pi (2 + 8) / 100 */
    CHECK_CLOSE(sf_pack_phi(3, 1, 2.0, 100), 4.0 / 3.0 * M_PI * 10 / 100, 1e-15, 0);
}

/* The cell-list overlap equals brute force, also in boxes of 1 or 2 cells. */
static void test_overlap_vs_brute(void)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    double boxes[3][3] = {{6, 7, 9}, {9, 12, 30}, {20, 20, 20}};
    size_t counts[3] = {20, 120, 400};
    for (int b = 0; b < 3; b++) {
        size_t n = counts[b];
        double r[400], x[1200];
        for (size_t i = 0; i < n; i++) {
            r[i] = (i % 2) ? 1.4 : 1.0;
            for (int d = 0; d < 3; d++) x[3 * i + d] = boxes[b][d] * gsl_rng_uniform(rng);
        }
        CHECK_CLOSE(sf_pack_max_overlap(n, r, x, boxes[b]), brute_max_overlap(n, r, x, boxes[b]), 0, 1e-12);
    }
    /* two spheres touching across the periodic boundary, overlap 0.35 */
    double box[3] = {10, 10, 10}, r2[2] = {1, 1.4}, x2[6] = {0.1, 5, 5, 10 - 2.05 + 0.1, 5, 5};
    CHECK_CLOSE(sf_pack_max_overlap(2, r2, x2, box), 0.35, 0, 1e-12);
    gsl_rng_free(rng);
}

/* Pack at several phi up to 0.64: phi exact, all pairs below the bound. */
static void test_packings(void)
{
    double phis[4] = {0.30, 0.50, 0.60, 0.64};
    for (int k = 0; k < 4; k++) {
        struct sf_pack_params p;
        sf_pack_defaults(&p);
        p.box[0] = p.box[1] = p.box[2] = 24;
        p.phi = phis[k];
        struct sf_frame f;
        sf_frame_init(&f);
        struct sf_pack_result res;
        enum sf_err e = sf_pack_frame(&p, 0, &f, NULL, NULL, &res);
        CHECK(e == SF_OK);
        if (e) continue;
        size_t n = f.n_particles;
        const double *r = sf_frame_f64(&f, SF_FIELD_RADIUS, 1), *x = sf_frame_f64(&f, SF_FIELD_POSITION, 3);
        const double *u = sf_frame_f64(&f, SF_FIELD_VELOCITY, 3);
        const int32_t *sp = sf_frame_field(&f, SF_FIELD_SPECIES)->data;
        const int64_t *id = sf_frame_field(&f, SF_FIELD_ID)->data;
        double worst = brute_max_overlap(n, r, x, f.box);
        CHECK(worst < 0.01);
        CHECK_CLOSE(res.max_overlap, worst, 0, 1e-12);
        CHECK(wrapped(n, x, f.box));
        /* achieved phi: exact from the radii, within 0.1% of the target */
        double vol = 0;
        size_t n_large = 0;
        int consistent = 1;
        for (size_t i = 0; i < n; i++) {
            vol += 4.0 / 3.0 * M_PI * r[i] * r[i] * r[i];
            n_large += sp[i] == 1;
            if (r[i] != (sp[i] ? 1.4 : 1.0) || id[i] != (int64_t)i || u[3 * i] != 0 || u[3 * i + 1] != 0 ||
                u[3 * i + 2] != 0)
                consistent = 0;
        }
        CHECK(consistent);
        CHECK(n_large == res.n_large);
        CHECK(n_large == n / 2 || n_large == (n + 1) / 2);
        CHECK_CLOSE(res.phi, vol / (24.0 * 24 * 24), 1e-12, 0);
        CHECK_CLOSE(res.phi, phis[k], 1e-3, 0);
        CHECK(f.boundary == SF_BOUNDARY_PERIODIC);
        sf_frame_free(&f);
    }
}

static void test_determinism(void)
{
    struct sf_pack_params p;
    sf_pack_defaults(&p);
    p.box[0] = p.box[1] = p.box[2] = 12;
    p.phi = 0.58;
    struct sf_frame a, b, c;
    sf_frame_init(&a);
    sf_frame_init(&b);
    sf_frame_init(&c);
    CHECK(sf_pack_frame(&p, 0, &a, NULL, NULL, NULL) == SF_OK);
    CHECK(sf_pack_frame(&p, 0, &b, NULL, NULL, NULL) == SF_OK);
    p.seed = 2;
    CHECK(sf_pack_frame(&p, 0, &c, NULL, NULL, NULL) == SF_OK);
    size_t bytes = 3 * a.n_particles * sizeof(double);
    CHECK(a.n_particles == b.n_particles && a.n_particles == c.n_particles);
    const void *xa = sf_frame_f64(&a, SF_FIELD_POSITION, 3), *xb = sf_frame_f64(&b, SF_FIELD_POSITION, 3);
    const void *xc = sf_frame_f64(&c, SF_FIELD_POSITION, 3);
    CHECK(xa && xb && xc && memcmp(xa, xb, bytes) == 0);
    CHECK(xa && xc && memcmp(xa, xc, bytes) != 0);
    sf_frame_free(&a);
    sf_frame_free(&b);
    sf_frame_free(&c);
}

static void test_errors(void)
{
    struct sf_pack_params p;
    sf_pack_defaults(&p);
    p.box[0] = p.box[1] = p.box[2] = 10;
    struct sf_frame f;
    sf_frame_init(&f);
    /* 0.74 and above: refused before any work */
    p.phi = 0.75;
    CHECK(sf_pack_frame(&p, 0, &f, NULL, NULL, NULL) == SF_ERR_USAGE);
    /* a box edge below twice the largest diameter (5.6 a) */
    p.phi = 0.3;
    p.box[1] = 5.5;
    CHECK(sf_pack_frame(&p, 0, &f, NULL, NULL, NULL) == SF_ERR_USAGE);
    p.box[1] = 10;
    /* jammed: far above random close packing, few steps allowed */
    p.phi = 0.71;
    p.phi_start = 0.70;
    p.max_steps = 300;
    CHECK(sf_pack_frame(&p, 0, &f, NULL, NULL, NULL) == SF_ERR_NUMERIC);
    /* a progress callback that asks to stop */
    p.phi = 0.5;
    p.max_steps = 1000;
    int calls = 0;
    CHECK(sf_pack_frame(&p, 0, &f, stop_at_once, &calls, NULL) == SF_ERR_INTERRUPTED);
    CHECK(calls == 1);
    sf_frame_free(&f);
}

int main(void)
{
    test_counting();
    test_overlap_vs_brute();
    test_packings();
    test_determinism();
    test_errors();
    CHECK_DONE();
}
