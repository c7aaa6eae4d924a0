/* sf_bin profiles: exact oracles on hand-built frames. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

#include "check.h"
#include "sf_bin.h"

static unsigned long rng_state = 987;
static double urand(void)
{
    rng_state = rng_state * 6364136223846793005ul + 1442695040888963407ul;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}

static void make_frame(struct sf_frame *f, size_t n, const double L[3], int le, double rate)
{
    sf_frame_init(f);
    memcpy(f->box, L, 3 * sizeof *L);
    f->boundary = le ? SF_BOUNDARY_LEES_EDWARDS : SF_BOUNDARY_PERIODIC;
    f->shear_rate = rate;
    sf_frame_add_standard(f);
    struct sf_field *s;
    sf_frame_add_field(f, SF_FIELD_STRESS, SF_DTYPE_F64, 9, "eta*a^3/time", &s);
    sf_frame_resize(f, n);
    double *r = sf_frame_f64(f, SF_FIELD_RADIUS, 1);
    for (size_t i = 0; i < n; i++) r[i] = 1;
}

static double col(const struct sf_table *t, size_t row, const char *name)
{
    int c = sf_table_column(t, name);
    CHECK(c >= 0);
    return sf_table_get(t, row, c);
}

/* entries of two tables of one shape that differ by more than 1e-12 (relative), or in definedness */
static int mismatches(const struct sf_table *t1, const struct sf_table *t2)
{
    int bad = t1->n_rows * t1->n_columns != t2->n_rows * t2->n_columns;
    for (size_t m = 0; !bad && m < t1->n_rows * t1->n_columns; m++) {
        double x = t1->data[m], y = t2->data[m];
        if (isnan(x) != isnan(y) || (!isnan(x) && !(fabs(x - y) <= 1e-12 * (1 + fabs(x))))) bad++;
    }
    return bad;
}

static struct sf_bin *new_bin_errors(const char *scene, int batches, enum sf_bin_errors errors)
{
    struct sf_bin_config c;
    sf_bin_config_defaults(&c);
    c.scene = scene;
    if (batches) c.max_batches = batches;
    c.errors = errors;
    struct sf_bin *b;
    CHECK(sf_bin_create(&b, &c) == SF_OK);
    return b;
}

static struct sf_bin *new_bin(const char *scene, int batches)
{
    return new_bin_errors(scene, batches, SF_BIN_ERRORS_AUTO);
}

static const char *shear_scene = "flow shear\n shear_rate 0.5\neffect drag\n";
static const char *kol_scene = "viscosity 2\nflow kolmogorov\n amplitude 0.2\neffect drag\n";

static struct sf_bin *bin_with(const char *scene, enum sf_bin_assign as, enum sf_bin_kernel k, double W,
                               enum sf_bin_weight vw, double block_width)
{
    struct sf_bin_config c;
    sf_bin_config_defaults(&c);
    c.scene = scene;
    c.assign = as;
    c.kernel = k;
    c.kernel_width = W;
    c.velocity_weight = vw;
    c.block_width = block_width;
    struct sf_bin *b;
    CHECK(sf_bin_create(&b, &c) == SF_OK);
    return b;
}

/* the assignments the tests run through: centre, volume, and kernels of several widths */
struct assign_case { enum sf_bin_assign as; enum sf_bin_kernel k; double W; const char *name; };
static const struct assign_case cases[] = {
    {SF_BIN_ASSIGN_CENTRE, SF_BIN_KERNEL_LUCY, NAN, "centre"},
    {SF_BIN_ASSIGN_VOLUME, SF_BIN_KERNEL_LUCY, NAN, "volume"},
    {SF_BIN_ASSIGN_KERNEL, SF_BIN_KERNEL_LUCY, NAN, "lucy W = w"},
    {SF_BIN_ASSIGN_KERNEL, SF_BIN_KERNEL_LUCY, 3.0, "lucy W = 3"},
    {SF_BIN_ASSIGN_KERNEL, SF_BIN_KERNEL_GAUSS, 2.0, "gauss W = 2"},
};
#define N_CASES (sizeof cases / sizeof cases[0])

/* a standard normal deviate (Box–Muller on urand) */
static double nrand(void)
{
    double u = urand(), v = urand();
    return sqrt(-2 * log(1 - u)) * cos(2 * M_PI * v);
}

/* volume of a spherical cap of height h (0 <= h <= 2a) */
static double cap(double a, double h) { return M_PI * h * h * (3 * a - h) / 3; }

/* the fraction of a sphere of radius a between heights lo and hi (relative to its centre), from caps */
static double slab_by_caps(double a, double lo, double hi)
{
    lo = fmax(lo, -a);
    hi = fmin(hi, a);
    if (!(hi > lo)) return 0;
    return (cap(a, a - lo) - cap(a, a - hi)) / (4.0 / 3.0 * M_PI * a * a * a);
}

/* the kernels written out again, and their convolution with the sphere's volume
 * profile by composite Simpson quadrature: the oracle of sf_bin_kernel_profile */
static double kern(enum sf_bin_kernel k, double W, double t)
{
    if (k == SF_BIN_KERNEL_LUCY) {
        double c = W * sqrt(7.0 / 8.0), u = fabs(t) / c;
        return u < 1 ? 5 / (4 * c) * (1 + 3 * u) * pow(1 - u, 3) : 0;
    }
    double kappa = 1 - 6 * exp(-4.5) / sqrt(2 * M_PI) / erf(3 / sqrt(2.0));
    double sg = W / sqrt(12 * kappa);
    /* the truncation at 3 sg is in the integration limits: a test here would drop an end point */
    return exp(-t * t / (2 * sg * sg)) / (sg * sqrt(2 * M_PI)) / erf(3 / sqrt(2.0));
}

static double simpson_profile(enum sf_bin_kernel k, double W, double a, double d, double lo, double hi)
{
    if (!(hi > lo)) return 0;
    int n = 4000;
    double h = (hi - lo) / n, s = 0;
    for (int i = 0; i <= n; i++) {
        double x = lo + h * i, f = 3 / (4 * a * a * a) * (a * a - x * x) * kern(k, W, d - x);
        s += f * (i == 0 || i == n ? 1 : i % 2 ? 4 : 2);
    }
    return s * h / 3;
}

static double profile_by_quadrature(enum sf_bin_kernel k, double W, double a, double d)
{
    double c = sf_bin_kernel_support(k, W);
    double lo = fmax(-a, d - c), hi = fmin(a, d + c), mid = fmin(fmax(d, lo), hi);
    return simpson_profile(k, W, a, d, lo, mid) + simpson_profile(k, W, a, d, mid, hi);
}

/* a frame of n particles, radius 1, at positions y[i], x and z random; u = 0, no stress */
static void spheres_at(struct sf_frame *f, size_t n, const double L[3], const double *y, const double *r)
{
    make_frame(f, n, L, 0, 0);
    double *p = sf_frame_f64(f, SF_FIELD_POSITION, 3), *rad = sf_frame_f64(f, SF_FIELD_RADIUS, 1);
    for (size_t i = 0; i < n; i++) {
        p[3 * i] = urand() * L[0];
        p[3 * i + 1] = y[i];
        p[3 * i + 2] = urand() * L[2];
        rad[i] = r ? r[i] : 1.0;
    }
}

/* bin one frame; returns the table (caller frees) */
static void bin_one(const struct assign_case *ac, double w, const char *scene, const struct sf_frame *f, struct sf_table *t)
{
    struct sf_bin *b = bin_with(scene, ac->as, ac->k, ac->W, SF_BIN_WEIGHT_NUMBER, w);
    CHECK(sf_bin_add(b, f, 0, ac->name) == SF_OK);
    CHECK(sf_bin_finish(b, t) == SF_OK);
    sf_bin_free(b);
}

/* amplitude of the DFT component j of v[0..n) relative to its mean */
static double dft_amplitude(const double *v, size_t n, size_t j)
{
    double re = 0, im = 0, mean = 0;
    for (size_t k = 0; k < n; k++) {
        re += v[k] * cos(2 * M_PI * (double)(j * k) / (double)n);
        im -= v[k] * sin(2 * M_PI * (double)(j * k) / (double)n);
        mean += v[k];
    }
    return 2 * hypot(re, im) / mean;
}


static long max_rss_kb(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_maxrss;
}

/* 8. sphere–slab volumes: the closed form against caps, and two exact rationals */
static void test_slab(void)
{
    CHECK_CLOSE(sf_bin_slab_fraction(1, -0.5, 0.5), 11.0 / 16.0, 1e-15, 0);
    CHECK_CLOSE(sf_bin_slab_fraction(1, 0.5, 1.5), 5.0 / 32.0, 1e-15, 0);
    CHECK_CLOSE(sf_bin_slab_fraction(1, -1.5, -0.5), 5.0 / 32.0, 1e-15, 0);
    CHECK(sf_bin_slab_fraction(1, 1.0, 2.0) == 0 && sf_bin_slab_fraction(1, 0.3, 0.3) == 0);
    CHECK(sf_bin_slab_fraction(1.4, -5, 5) == 1);
    for (int i = 0; i < 200; i++) {
        double a = i % 2 ? 1.4 : 1.0, lo = (urand() * 2 - 1) * 1.6, hi = lo + urand() * 1.5;
        CHECK_CLOSE(sf_bin_slab_fraction(a, lo, hi), slab_by_caps(a, lo, hi), 0, 1e-14);
    }
}

/* 9. the kernel profiles: closed form (Lucy: exact Gauss–Legendre; Gaussian: erf)
 *    against Simpson quadrature; each integrates to 1 and has the variance
 *    a^2/5 + W^2/12 (the sphere's plus that of a block of width W) */
static void test_kernel_profile(void)
{
    enum sf_bin_kernel ks[2] = {SF_BIN_KERNEL_LUCY, SF_BIN_KERNEL_GAUSS};
    double Ws[3] = {0.7, 1.0, 4.0}, as[2] = {1.0, 1.4};
    for (int ki = 0; ki < 2; ki++)
        for (int wi = 0; wi < 3; wi++)
            for (int ai = 0; ai < 2; ai++) {
                enum sf_bin_kernel k = ks[ki];
                double W = Ws[wi], a = as[ai], reach = a + sf_bin_kernel_support(k, W);
                for (int i = 0; i < 40; i++) {
                    double d = (urand() * 2 - 1) * (reach + 0.2);
                    CHECK_CLOSE(sf_bin_kernel_profile(k, W, a, d), profile_by_quadrature(k, W, a, d), 0, 1e-11);
                }
                CHECK(sf_bin_kernel_profile(k, W, a, reach + 1e-9) == 0);
                int n = 20000;
                double h = 2 * reach / n, m0 = 0, m2 = 0;
                for (int i = 0; i <= n; i++) {
                    double d = -reach + h * i, v = sf_bin_kernel_profile(k, W, a, d);
                    double wgt = (i == 0 || i == n ? 1 : i % 2 ? 4 : 2) * h / 3;
                    m0 += wgt * v;
                    m2 += wgt * v * d * d;
                }
                CHECK_CLOSE(m0, 1, 1e-9, 0);
                CHECK_CLOSE(m2, a * a / 5 + W * W / 12, 1e-8, 0);
            }
    CHECK_CLOSE(sf_bin_kernel_support(SF_BIN_KERNEL_LUCY, 2), 2 * sqrt(7.0 / 8.0), 1e-15, 0);
}

/* 10. one sphere through sf_bin: a = 1 at y = 0.5 in width-1 blocks puts 11/16 of
 *     itself in block 0 and 5/32 in blocks 1 and 5 (across the periodic boundary);
 *     a = 1.4 at y = 3.2 the cap fractions; the kernel spreads it further, and the
 *     weights of every assignment sum to one particle */
static void test_single_sphere(void)
{
    double L[3] = {3, 6, 3}, y[2] = {0.5, 3.2}, r[2] = {1.0, 1.4};
    struct sf_frame f;
    struct sf_table t;
    for (int s = 0; s < 2; s++) {
        spheres_at(&f, 1, L, &y[s], &r[s]);
        bin_one(&cases[1], 1.0, NULL, &f, &t);
        double V = 4.0 / 3.0 * M_PI * r[s] * r[s] * r[s];
        for (size_t k = 0; k < 6; k++) {
            double want = s == 0 ? (k == 0 ? 11.0 / 16 : k == 1 || k == 5 ? 5.0 / 32 : 0)
                                 : slab_by_caps(r[s], (double)k - y[s], (double)k + 1 - y[s]);
            CHECK_CLOSE(col(&t, k, "N"), want, 1e-14, 1e-16);
            CHECK_CLOSE(col(&t, k, "phi"), want * V / 9, 1e-14, 1e-16);
        }
        sf_table_free(&t);
        for (size_t c = 2; c < N_CASES; c++) {
            bin_one(&cases[c], 1.0, NULL, &f, &t);
            double n = 0;
            for (size_t k = 0; k < 6; k++) n += col(&t, k, "N");
            CHECK_CLOSE(n, 1, 1e-14, 0);
            sf_table_free(&t);
        }
        sf_frame_free(&f);
    }
}

/* 11. conservation to rounding, every assignment and two block widths: sum_k N_k = n,
 *     mean_k phi_k = phi_mean, and the block sums of stress and drag equal the
 *     particle sums (Kolmogorov drag, radii 1 and 1.4) */
static void test_conservation(void)
{
    const char *scene = "viscosity 2\nflow kolmogorov\n amplitude 0.2\neffect drag\n";
    double L[3] = {6, 12, 6}, A = 0.2, eta = 2;
    size_t n = 300;
    struct sf_frame f;
    make_frame(&f, n, L, 0, 0);
    double *p = sf_frame_f64(&f, SF_FIELD_POSITION, 3), *v = sf_frame_f64(&f, SF_FIELD_VELOCITY, 3);
    double *r = sf_frame_f64(&f, SF_FIELD_RADIUS, 1), *s = sf_frame_f64(&f, SF_FIELD_STRESS, 9);
    double vol = 0, pxx = 0, pxy = 0, drag = 0;
    for (size_t i = 0; i < n; i++) {
        for (int d = 0; d < 3; d++) { p[3 * i + d] = urand() * L[d]; v[3 * i + d] = urand() - 0.5; }
        r[i] = i % 2 ? 1.4 : 1.0;
        for (int c = 0; c < 9; c++) s[9 * i + c] = urand() - 0.3;
        vol += 4.0 / 3.0 * M_PI * r[i] * r[i] * r[i];
        pxx += s[9 * i];
        pxy += 0.5 * (s[9 * i + 1] + s[9 * i + 3]);
        drag += -6 * M_PI * eta * r[i] * (v[3 * i] - A * sin(2 * M_PI * p[3 * i + 1] / L[1]));
    }
    double ws[2] = {1.0, 1.5};
    for (size_t c = 0; c < N_CASES; c++)
        for (int wi = 0; wi < 2; wi++) {
            struct sf_table t;
            bin_one(&cases[c], ws[wi], scene, &f, &t);
            double Vb = L[0] * L[2] * ws[wi], sn = 0, sphi = 0, sp = 0, sq = 0, sd = 0;
            for (size_t k = 0; k < t.n_rows; k++) {
                sn += col(&t, k, "N");
                sphi += col(&t, k, "phi");
                sp += col(&t, k, "Pxx") * Vb;
                sq += col(&t, k, "Pxy") * Vb;
                sd += col(&t, k, "drag") * Vb;
            }
            CHECK_CLOSE(sn, (double)n, 1e-13, 0);
            CHECK_CLOSE(sphi / (double)t.n_rows, vol / (L[0] * L[1] * L[2]), 1e-13, 0);
            CHECK_CLOSE(atof(sf_table_meta(&t, "phi_mean")), vol / (L[0] * L[1] * L[2]), 1e-14, 0);
            CHECK_CLOSE(sp, pxx, 1e-12, 1e-12);
            CHECK_CLOSE(sq, pxy, 1e-12, 1e-12);
            CHECK_CLOSE(sd, drag, 1e-12, 1e-12);
            sf_table_free(&t);
        }
    sf_frame_free(&f);
}

/* 12. a uniform packing gives a flat phi: centres evenly spaced in y (spacing
 *     dividing the block width) give exactly equal blocks with centre and volume
 *     assignment, and with the kernels to the sampling error of a smooth kernel;
 *     random centres scatter as Poisson counts (centre) and less (volume) */
static void test_uniform(void)
{
    double L[3] = {10, 12, 10};
    size_t n = 240;
    double *y = malloc(n * sizeof *y);
    for (size_t i = 0; i < n; i++) y[i] = ((double)i + 0.5) * L[1] / (double)n;
    struct sf_frame f;
    spheres_at(&f, n, L, y, NULL);
    double phi = (double)n * 4.0 / 3.0 * M_PI / (L[0] * L[1] * L[2]);
    for (size_t c = 0; c < N_CASES; c++) {
        struct sf_table t;
        bin_one(&cases[c], 1.0, NULL, &f, &t);
        double dev = 0;
        for (size_t k = 0; k < t.n_rows; k++) dev = fmax(dev, fabs(col(&t, k, "phi") / phi - 1));
        CHECK(dev < (c < 2 ? 1e-13 : 1e-6));
        sf_table_free(&t);
    }
    sf_frame_free(&f);
    /* random centres, 2400 spheres in 12 blocks: 200 per block, Poisson sd 7% */
    n = 2400;
    y = realloc(y, n * sizeof *y);
    for (size_t i = 0; i < n; i++) y[i] = urand() * L[1];
    spheres_at(&f, n, L, y, NULL);
    phi = (double)n * 4.0 / 3.0 * M_PI / (L[0] * L[1] * L[2]);
    double rms[2];
    for (size_t c = 0; c < 2; c++) {
        struct sf_table t;
        bin_one(&cases[c], 1.0, NULL, &f, &t);
        double s2 = 0;
        for (size_t k = 0; k < t.n_rows; k++) s2 += pow(col(&t, k, "phi") / phi - 1, 2);
        rms[c] = sqrt(s2 / (double)t.n_rows);
        sf_table_free(&t);
    }
    CHECK(rms[0] < 3 / sqrt(200.0) && rms[1] < rms[0]);
    sf_frame_free(&f);
    free(y);
}

/* 13. layering: planes of spheres (a = 1, 4 x 4 per plane) spaced 2.25a, Ly = 18,
 *     blocks of width a. Centre assignment aliases the layering (harmonics of
 *     1/2.25 fold onto wavelengths 9a and 4.5a of the block grid): a spurious
 *     long-wavelength modulation S = max over wavelengths >= 4.5a of the DFT
 *     amplitude / mean, 0.33 here. The volume assignment follows the exact
 *     Fourier series of the planes' volume density (form factor g(q), block
 *     average sinc(q w/2)) and cuts S 15x; kernels of width a likewise; a kernel
 *     of width 2a removes it, and of width 4a the layering itself */
static void test_layered(void)
{
    double L[3] = {8, 18, 8}, d = 2.25, y0 = 0.5625;
    size_t n = 8 * 16;
    struct sf_frame f;
    make_frame(&f, n, L, 0, 0);
    double *p = sf_frame_f64(&f, SF_FIELD_POSITION, 3);
    for (size_t i = 0; i < n; i++) {
        size_t plane = i / 16, m = i % 16;
        p[3 * i] = 1 + 2 * (double)(m % 4);
        p[3 * i + 1] = y0 + d * (double)plane;
        p[3 * i + 2] = 1 + 2 * (double)(m / 4);
    }
    double V = 4.0 / 3.0 * M_PI, Vb = 64, phibar = (double)n * V / (L[0] * L[1] * L[2]);
    double phi[18], want[18];
    struct sf_table t;
    /* centre: 16 spheres in each block holding a plane's centre */
    bin_one(&cases[0], 1.0, NULL, &f, &t);
    for (size_t k = 0; k < 18; k++) {
        want[k] = 0;
        for (int q = 0; q < 8; q++) want[k] += floor(y0 + d * q) == (double)k ? 16 * V / Vb : 0;
        phi[k] = col(&t, k, "phi");
        CHECK_CLOSE(phi[k], want[k], 1e-14, 0);
    }
    sf_table_free(&t);
    double S_centre = 0, S_want = 0;
    for (size_t j = 1; j <= 4; j++) {
        S_centre = fmax(S_centre, dft_amplitude(phi, 18, j));
        S_want = fmax(S_want, dft_amplitude(want, 18, j));
    }
    CHECK_CLOSE(S_centre, S_want, 1e-12, 0);
    CHECK(S_centre > 0.3);
    /* volume: the Fourier series of the planes' density averaged over the blocks */
    bin_one(&cases[1], 1.0, NULL, &f, &t);
    double rms = 0;
    for (size_t k = 0; k < 18; k++) {
        double sum = 1, yk = (double)k + 0.5;
        for (int m = 1; m <= 20000; m++) {
            double qv = 2 * M_PI * m / d, g = 3 * (sin(qv) - qv * cos(qv)) / (qv * qv * qv);
            sum += 2 * g * sin(qv / 2) / (qv / 2) * cos(qv * (yk - y0));
        }
        want[k] = phibar * sum;
        phi[k] = col(&t, k, "phi");
        CHECK_CLOSE(phi[k], want[k], 0, 1e-8);
        rms += pow(phi[k] / phibar - 1, 2);
    }
    sf_table_free(&t);
    double S_volume = 0;
    for (size_t j = 1; j <= 4; j++) S_volume = fmax(S_volume, dft_amplitude(phi, 18, j));
    CHECK(S_volume < S_centre / 10);
    CHECK_CLOSE(S_volume, 0.0208, 0.01, 0);
    /* the layering itself is real density: at width a the volume assignment keeps it */
    CHECK_CLOSE(sqrt(rms / 18), 0.408, 0.01, 0);
    /* kernels: width a as the volume assignment; 2a removes the alias; 4a the layering */
    double Wk[3] = {1, 2, 4}, S_max[3] = {S_centre / 10, 1e-3, 1e-4}, rms_max[3] = {0.45, 0.15, 0.01};
    for (int i = 0; i < 3; i++) {
        struct assign_case kc = {SF_BIN_ASSIGN_KERNEL, SF_BIN_KERNEL_LUCY, Wk[i], "lucy"};
        bin_one(&kc, 1.0, NULL, &f, &t);
        double S = 0, r2 = 0;
        for (size_t k = 0; k < 18; k++) {
            phi[k] = col(&t, k, "phi");
            r2 += pow(phi[k] / phibar - 1, 2);
        }
        for (size_t j = 1; j <= 4; j++) S = fmax(S, dft_amplitude(phi, 18, j));
        CHECK(S < S_max[i]);
        CHECK(sqrt(r2 / 18) < rms_max[i]);
        sf_table_free(&t);
    }
    sf_frame_free(&f);
}

/* 14. linear velocity fields: the lattice of test 1 (layers at the block centres,
 *     radii 1 and 1.4 alternating) under Lees–Edwards with u_x = G (y - Ly/2): every
 *     assignment and both velocity weights give u_x(y_k) and gamma_dot = G exactly
 *     (the weights are symmetric about each block, images carry the LE jump);
 *     random positions: the block mean of gamma_dot is G exactly (telescoping) */
static void test_linear(void)
{
    double L[3] = {4, 6, 4}, rate = 0.5;
    struct sf_frame f;
    make_frame(&f, 96, L, 1, rate);
    double *p = sf_frame_f64(&f, SF_FIELD_POSITION, 3), *v = sf_frame_f64(&f, SF_FIELD_VELOCITY, 3);
    double *r = sf_frame_f64(&f, SF_FIELD_RADIUS, 1);
    for (size_t i = 0; i < 96; i++) {
        size_t j = i / 16, m = i % 16;
        p[3 * i] = (double)(m % 4) + 0.5; p[3 * i + 1] = (double)j + 0.5; p[3 * i + 2] = (double)(m / 4) + 0.5;
        r[i] = j % 2 ? 1.4 : 1.0;
        v[3 * i] = rate * (p[3 * i + 1] - 3);
    }
    for (size_t c = 0; c < N_CASES; c++)
        for (int vw = 0; vw < 2; vw++) {
            struct sf_bin *b = bin_with(shear_scene, cases[c].as, cases[c].k, cases[c].W, (enum sf_bin_weight)vw, 1.0);
            struct sf_table t;
            CHECK(sf_bin_add(b, &f, 0, "lattice") == SF_OK);
            CHECK(sf_bin_finish(b, &t) == SF_OK);
            for (size_t k = 0; k < 6; k++) {
                CHECK_CLOSE(col(&t, k, "ux"), rate * ((double)k + 0.5 - 3), 0, 1e-14);
                CHECK_CLOSE(col(&t, k, "gamma_dot"), rate, 1e-13, 0);
            }
            CHECK(!strcmp(sf_table_meta(&t, "velocity_weight"), vw ? "volume" : "number"));
            sf_table_free(&t);
            sf_bin_free(b);
        }
    sf_frame_free(&f);
    make_frame(&f, 200, L, 1, rate);
    p = sf_frame_f64(&f, SF_FIELD_POSITION, 3);
    v = sf_frame_f64(&f, SF_FIELD_VELOCITY, 3);
    r = sf_frame_f64(&f, SF_FIELD_RADIUS, 1);
    for (size_t i = 0; i < 200; i++) {
        for (int d = 0; d < 3; d++) p[3 * i + d] = urand() * L[d];
        r[i] = i % 2 ? 1.4 : 1.0;
        v[3 * i] = rate * (p[3 * i + 1] - 3);
    }
    for (size_t c = 0; c < N_CASES; c++) {
        struct sf_table t;
        bin_one(&cases[c], 1.0, shear_scene, &f, &t);
        double g = 0;
        for (size_t k = 0; k < 6; k++) g += col(&t, k, "gamma_dot");
        CHECK_CLOSE(g / 6, rate, 1e-12, 0);
        sf_table_free(&t);
    }
    sf_frame_free(&f);
}

/* 15. Lees–Edwards wrapping unchanged for every assignment: particles unwrapped
 *     across the boundary (y +- Ly, u_x +- rate Ly) bin identically */
static void test_le_wrap(void)
{
    double L[3] = {4, 6, 4}, rate = 0.5;
    struct sf_frame f, g;
    make_frame(&f, 120, L, 1, rate);
    double *p = sf_frame_f64(&f, SF_FIELD_POSITION, 3), *v = sf_frame_f64(&f, SF_FIELD_VELOCITY, 3);
    double *r = sf_frame_f64(&f, SF_FIELD_RADIUS, 1), *s = sf_frame_f64(&f, SF_FIELD_STRESS, 9);
    for (size_t i = 0; i < 120; i++) {
        for (int d = 0; d < 3; d++) { p[3 * i + d] = urand() * L[d]; v[3 * i + d] = 0.1 * (urand() - 0.5); }
        v[3 * i] += rate * (p[3 * i + 1] - 3);
        r[i] = i % 2 ? 1.4 : 1.0;
        for (int c = 0; c < 9; c++) s[9 * i + c] = urand();
    }
    sf_frame_init(&g);
    sf_frame_copy(&g, &f);
    double *gp = sf_frame_f64(&g, SF_FIELD_POSITION, 3), *gv = sf_frame_f64(&g, SF_FIELD_VELOCITY, 3);
    for (size_t i = 0; i < 120; i += 3) {
        double m = i % 2 ? 1 : -1;
        gp[3 * i + 1] += m * L[1];
        gv[3 * i] += m * rate * L[1];
    }
    for (size_t c = 0; c < N_CASES; c++) {
        struct sf_table t1, t2;
        bin_one(&cases[c], 1.0, shear_scene, &f, &t1);
        bin_one(&cases[c], 1.0, shear_scene, &g, &t2);
        CHECK(mismatches(&t1, &t2) == 0);
        sf_table_free(&t1);
        sf_table_free(&t2);
    }
    sf_frame_free(&f);
    sf_frame_free(&g);
}

/* An AR(1) series x_t = rho x_{t-1} + e_t (unit innovations, stationary start) as u_x
 * of one particle in one block; returns the blocking analysis of ux and the exact
 * standard error of the mean of n values. */
static void ar1(double rho, size_t n, struct sf_bin_error_info *ei, double *se_true, double *se_plain,
                struct sf_bin_summary *sum)
{
    double L[3] = {1, 1, 1};
    struct sf_frame f;
    make_frame(&f, 1, L, 0, 0);
    double *p = sf_frame_f64(&f, SF_FIELD_POSITION, 3), *v = sf_frame_f64(&f, SF_FIELD_VELOCITY, 3);
    double *r = sf_frame_f64(&f, SF_FIELD_RADIUS, 1);
    p[0] = p[1] = p[2] = 0.5;
    r[0] = 0.3;
    struct sf_bin_config c;
    sf_bin_config_defaults(&c);
    c.n_blocks = 1;
    struct sf_bin *b;
    CHECK(sf_bin_create(&b, &c) == SF_OK);
    double var = 1 / (1 - rho * rho), x = sqrt(var) * nrand(), m = 0, m2 = 0;
    for (size_t t = 0; t < n; t++) {
        if (t) x = rho * x + nrand();
        v[0] = x;
        f.time = (double)t;
        CHECK(sf_bin_add(b, &f, 0, "ar1") == SF_OK);
        double dd = x - m;
        m += dd / (double)(t + 1);
        m2 += dd * (x - m);
    }
    struct sf_table tab;
    CHECK(sf_bin_finish(b, &tab) == SF_OK);
    CHECK(sf_bin_error_info(b, "ux", 0, ei) == SF_OK);
    CHECK(col(&tab, 0, "ux_err") == ei->error);
    /* ux is the only column that varies: the others have n_eff = frames and no tau_int */
    CHECK(col(&tab, 0, "n_eff") == fmin(ei->n_eff, (double)n));
    CHECK(col(&tab, 0, "tau_int") == ei->tau_int);
    CHECK(col(&tab, 0, "plateau") == ei->plateau);
    CHECK_CLOSE(atof(sf_table_meta(&tab, "frame_interval")), 1, 1e-14, 0);
    sf_bin_summary(b, sum);
    double s = 1;
    for (size_t t = 1; t < n; t++) s += 2 * (1 - (double)t / (double)n) * pow(rho, (double)t);
    *se_true = sqrt(var * s / (double)n);
    *se_plain = sqrt(m2 / (double)(n - 1) / (double)n);
    sf_table_free(&tab);
    sf_bin_free(b);
    sf_frame_free(&f);
}

/* 16. the blocking analysis against AR(1) series of known correlation: the error at
 *     the plateau is the exact standard error of the mean within its own statistical
 *     uncertainty 1/sqrt(2 (blocks - 1)), and n_eff = n / g with g = (1 + rho)/(1 - rho);
 *     an uncorrelated series gives the naive error (tau_int = 1/2); a series shorter
 *     than ~10 correlation times reaches no plateau and says so */
static void test_blocking_ar1(void)
{
    struct sf_bin_error_info ei;
    struct sf_bin_summary sum;
    double se_true, se_plain;
    /* correlated: rho 0.9, g = 19 (tau_int 9.5 frames), 2^16 frames */
    ar1(0.9, 65536, &ei, &se_true, &se_plain, &sum);
    double delta = 1 / sqrt(2.0 * ((double)ei.n_blocks - 1)), g = 65536 * se_true * se_true / (1 / (1 - 0.81));
    CHECK(ei.plateau && ei.n_blocks >= 16);
    CHECK_CLOSE(ei.error, se_true, 3 * delta, 0);
    CHECK_CLOSE(ei.n_eff, 65536 / g, 6 * delta, 0);
    CHECK_CLOSE(ei.tau_int, g / 2, 6 * delta, 0);
    CHECK_CLOSE(g, 19, 0.01, 0);
    CHECK_CLOSE(ei.se_naive, se_plain, 1e-9, 0);
    CHECK(ei.error > 3 * ei.se_naive); /* the naive error would be sqrt(19) too small */
    CHECK(sum.n_no_plateau == 0 && sum.n_few == 0 && sum.errors == SF_BIN_ERRORS_BLOCKING);
    /* uncorrelated: the naive error */
    ar1(0.0, 65536, &ei, &se_true, &se_plain, &sum);
    delta = 1 / sqrt(2.0 * ((double)ei.n_blocks - 1));
    CHECK(ei.plateau);
    CHECK_CLOSE(ei.error, se_plain, 3 * delta, 0);
    CHECK_CLOSE(ei.error, se_true, 3 * delta, 0);
    CHECK_CLOSE(ei.tau_int, 0.5, 6 * delta, 0);
    CHECK_CLOSE(ei.n_eff, 65536, 6 * delta, 0);
    /* too short: rho 0.99 (g = 199) over 1024 frames */
    ar1(0.99, 1024, &ei, &se_true, &se_plain, &sum);
    CHECK(!ei.plateau && ei.n_eff < 11);
    CHECK(sum.n_no_plateau >= 1 && !strcmp(sum.first_no_plateau, "ux in block 0"));
}

/* 17. realizations and blocks: no block spans two input files. Two realizations of
 *     5 and 9 frames alternating u_x 1, 2 in block 1 (so every pair inside a file has
 *     mean 1.5; a pair across the files would be 1, 1): the blocking error is 0 */
static void test_blocking_realizations(void)
{
    double L2[3] = {2, 4, 2};
    struct sf_frame fr[2];
    for (int q = 0; q < 2; q++) {
        make_frame(&fr[q], 4, L2, 0, 0);
        double *p = sf_frame_f64(&fr[q], SF_FIELD_POSITION, 3), *v = sf_frame_f64(&fr[q], SF_FIELD_VELOCITY, 3);
        for (size_t i = 0; i < 4; i++) {
            p[3 * i] = 1; p[3 * i + 1] = (double)i + 0.5; p[3 * i + 2] = 1;
            v[3 * i] = (q ? 2.0 : 1.0) * (double)i;
        }
    }
    struct sf_bin *b = new_bin_errors(NULL, 0, SF_BIN_ERRORS_BLOCKING);
    for (int i = 0; i < 5; i++) { fr[i % 2].time = i; CHECK(sf_bin_add(b, &fr[i % 2], 0, "r0") == SF_OK); }
    for (int i = 0; i < 9; i++) { fr[i % 2].time = 100 + 2 * i; CHECK(sf_bin_add(b, &fr[i % 2], 1, "r1") == SF_OK); }
    struct sf_table t;
    CHECK(sf_bin_finish(b, &t) == SF_OK);
    CHECK(!strcmp(sf_table_meta(&t, "error_method"), "blocking"));
    CHECK(col(&t, 1, "ux_err") == 0);
    CHECK_CLOSE(atof(sf_table_meta(&t, "frame_interval")), (4.0 + 16.0) / (4 + 8), 1e-14, 0);
    sf_table_free(&t);
    sf_bin_free(b);
    /* the same frames, errors between the two realizations: few samples, said so */
    b = new_bin(NULL, 0);
    for (int i = 0; i < 5; i++) sf_bin_add(b, &fr[i % 2], 0, "r0");
    for (int i = 0; i < 9; i++) sf_bin_add(b, &fr[(i + 1) % 2], 1, "r1");
    CHECK(sf_bin_finish(b, &t) == SF_OK);
    CHECK(!strcmp(sf_table_meta(&t, "error_method"), "realizations"));
    CHECK(col(&t, 1, "n_eff") == 2 && !strcmp(sf_table_meta(&t, "n_eff_min"), "2"));
    CHECK(!strcmp(sf_table_meta(&t, "error_dof_min"), "1"));
    CHECK_CLOSE(atof(sf_table_meta(&t, "t_factor_68")), 1.8373, 1e-4, 0);
    struct sf_bin_summary sum;
    sf_bin_summary(b, &sum);
    CHECK(sum.n_few == sum.n_series && sum.n_series > 0 && sum.errors == SF_BIN_ERRORS_REALIZATIONS);
    sf_table_free(&t);
    sf_bin_free(b);
    sf_frame_free(&fr[0]);
    sf_frame_free(&fr[1]);
}

/* 18. bad assignments and error methods */
static void test_bad_config(void)
{
    struct sf_bin_config c;
    struct sf_bin *b;
    sf_bin_config_defaults(&c);
    c.assign = SF_BIN_ASSIGN_KERNEL;
    c.kernel_width = 0;
    CHECK(sf_bin_create(&b, &c) == SF_ERR_USAGE);
    c.kernel_width = -1;
    CHECK(sf_bin_create(&b, &c) == SF_ERR_USAGE);
    c.assign = (enum sf_bin_assign)7;
    c.kernel_width = NAN;
    CHECK(sf_bin_create(&b, &c) == SF_ERR_USAGE);
    double L[3] = {2, 4, 2};
    struct sf_frame f;
    make_frame(&f, 2, L, 0, 0);
    /* a kernel that does not reach the nearest block centre */
    c.assign = SF_BIN_ASSIGN_KERNEL;
    c.kernel_width = 0.3;
    CHECK(sf_bin_create(&b, &c) == SF_OK);
    CHECK(sf_bin_add(b, &f, 0, "x") == SF_ERR_USAGE);
    CHECK(strstr(sf_err_message(), "half-support") != NULL);
    sf_bin_free(b);
    /* volume assignment needs positive radii */
    c.assign = SF_BIN_ASSIGN_VOLUME;
    CHECK(sf_bin_create(&b, &c) == SF_OK);
    sf_frame_f64(&f, SF_FIELD_RADIUS, 1)[1] = 0;
    CHECK(sf_bin_add(b, &f, 0, "x") == SF_ERR_FORMAT);
    CHECK(strstr(sf_err_message(), "radius") != NULL);
    sf_bin_free(b);
    /* errors from realizations with one */
    sf_frame_f64(&f, SF_FIELD_RADIUS, 1)[1] = 1;
    sf_bin_config_defaults(&c);
    c.errors = SF_BIN_ERRORS_REALIZATIONS;
    CHECK(sf_bin_create(&b, &c) == SF_OK);
    CHECK(sf_bin_add(b, &f, 0, "x") == SF_OK);
    struct sf_table t;
    CHECK(sf_bin_finish(b, &t) == SF_ERR_USAGE);
    sf_bin_free(b);
    sf_frame_free(&f);
}

/* 19. positions many periods away (finite, so the frame is valid): y = +-1e20
 *     and 1.82e78 with Ly = 6 land in the block of fmod(y, Ly), 4, 2 and 2,
 *     with every assignment (y - n Ly kept none of the digits: block 0 here,
 *     and 2e62 cast to a block index for Ly = 7.3, which the frames fuzzer
 *     found); a sphere larger than Ly is refused by the assignments that
 *     spread it */
static void test_far_positions(void)
{
    double L[3] = {3, 6, 3}, ys[3] = {1e20, -1e20, 1.82071804e78};
    struct sf_frame f;
    struct sf_table t;
    for (int s = 0; s < 3; s++) {
        double y = ys[s], r = 0.4, w = fmod(y, L[1]);
        if (w < 0) w += L[1];
        spheres_at(&f, 1, L, &y, &r);
        for (size_t c = 0; c < N_CASES; c++) {
            bin_one(&cases[c], 1.0, NULL, &f, &t);
            double n = 0;
            for (size_t k = 0; k < 6; k++) n += col(&t, k, "N");
            CHECK_CLOSE(n, 1, 1e-14, 0);
            if (c == 0) CHECK(col(&t, (size_t)floor(w), "N") == 1);
            sf_table_free(&t);
        }
        sf_frame_free(&f);
    }
    double y = 3, r = 6.5;
    spheres_at(&f, 1, L, &y, &r);
    for (size_t c = 1; c < N_CASES; c++) {
        struct sf_bin *b = bin_with(NULL, cases[c].as, cases[c].k, cases[c].W, SF_BIN_WEIGHT_NUMBER, 1.0);
        CHECK(sf_bin_add(b, &f, 0, "big") == SF_ERR_FORMAT);
        CHECK(strstr(sf_err_message(), "big: a particle has radius 6.5, more than Ly = 6") != NULL);
        sf_bin_free(b);
    }
    sf_frame_free(&f);
}

int main(void)
{
    const double L[3] = {4, 6, 4};
    struct sf_frame f;
    struct sf_table t;

    /* 1. lattice: 4x4 per layer, layer j in block j; radius 1 in even layers, 1.4 in odd;
     *    linear LE field: exact phi_k, phi_mono, gamma_dot (also in the boundary blocks),
     *    uniform stress: P, sigma_xy, mu, mu_inv, J exact; stress sums equal the total */
    {
        double rate = 0.5;
        make_frame(&f, 96, L, 1, rate);
        double *p = sf_frame_f64(&f, SF_FIELD_POSITION, 3), *v = sf_frame_f64(&f, SF_FIELD_VELOCITY, 3);
        double *r = sf_frame_f64(&f, SF_FIELD_RADIUS, 1), *s = sf_frame_f64(&f, SF_FIELD_STRESS, 9);
        double total[9] = {0};
        for (size_t i = 0; i < 96; i++) {
            size_t j = i / 16, m = i % 16;
            p[3 * i] = (double)(m % 4) + 0.5; p[3 * i + 1] = (double)j + 0.5; p[3 * i + 2] = (double)(m / 4) + 0.5;
            r[i] = j % 2 ? 1.4 : 1.0;
            v[3 * i] = rate * (p[3 * i + 1] - 3);
            for (int c = 0; c < 9; c++) { s[9 * i + c] = 0.1 * (urand() - 0.5); }
            s[9 * i + 0] += 2; s[9 * i + 4] += 3; s[9 * i + 8] += 4;
            for (int c = 0; c < 9; c++) total[c] += s[9 * i + c];
        }
        struct sf_bin *b = new_bin(shear_scene, 0);
        CHECK(sf_bin_add(b, &f, 0, "lattice") == SF_OK);
        CHECK(sf_bin_finish(b, &t) == SF_OK);
        CHECK(t.n_rows == 6);
        double Vb = 16, sum[6] = {0};
        for (size_t k = 0; k < 6; k++) {
            double a = k % 2 ? 1.4 : 1.0;
            CHECK_CLOSE(col(&t, k, "y"), k + 0.5, 0, 0);
            CHECK_CLOSE(col(&t, k, "N"), 16, 0, 0);
            CHECK_CLOSE(col(&t, k, "phi"), 16 * 4.0 / 3.0 * M_PI * a * a * a / Vb, 1e-14, 0);
            CHECK_CLOSE(col(&t, k, "phi_mono"), 4.0 / 3.0 * M_PI, 1e-14, 0);
            CHECK_CLOSE(col(&t, k, "gamma_dot"), rate, 1e-13, 0);
            CHECK_CLOSE(col(&t, k, "ux"), rate * (k + 0.5 - 3), 1e-13, 1e-15);
            CHECK(col(&t, k, "sign") == 1);
            const char *names[6] = {"Pxx", "Pyy", "Pzz", "Pxy", "Pxz", "Pyz"};
            for (int c = 0; c < 6; c++) sum[c] += col(&t, k, names[c]) * Vb;
            double P = col(&t, k, "P"), pxy = col(&t, k, "Pxy");
            CHECK_CLOSE(P, (col(&t, k, "Pxx") + col(&t, k, "Pyy") + col(&t, k, "Pzz")) / 3, 1e-14, 0);
            CHECK_CLOSE(col(&t, k, "sigma_xy"), -pxy, 0, 0);
            CHECK_CLOSE(col(&t, k, "mu"), fabs(pxy) / P, 1e-14, 0);
            CHECK_CLOSE(col(&t, k, "J"), rate / P, 1e-13, 0);
            double dxx = col(&t, k, "Pxx") - P, dyy = col(&t, k, "Pyy") - P, dzz = col(&t, k, "Pzz") - P;
            double pxz = col(&t, k, "Pxz"), pyz = col(&t, k, "Pyz");
            double tau = sqrt(0.5 * (dxx * dxx + dyy * dyy + dzz * dzz + 2 * (pxy * pxy + pxz * pxz + pyz * pyz)));
            CHECK_CLOSE(col(&t, k, "mu_inv"), tau / P, 1e-13, 0);
            CHECK(isnan(col(&t, k, "delta_u")) && isnan(col(&t, k, "Theta")));
            CHECK(isnan(col(&t, k, "N_err"))); /* one frame: no error estimate */
        }
        CHECK_CLOSE(sum[0], total[0], 1e-13, 1e-13);
        CHECK_CLOSE(sum[1], total[4], 1e-13, 1e-13);
        CHECK_CLOSE(sum[2], total[8], 1e-13, 1e-13);
        CHECK_CLOSE(sum[3], 0.5 * (total[1] + total[3]), 1e-12, 1e-13);
        CHECK_CLOSE(sum[4], 0.5 * (total[2] + total[6]), 1e-12, 1e-13);
        CHECK_CLOSE(sum[5], 0.5 * (total[5] + total[7]), 1e-12, 1e-13);
        CHECK(!strcmp(sf_table_meta(&t, "kind"), "homogeneous"));
        CHECK(!strcmp(sf_table_meta(&t, "flow"), "shear"));
        CHECK_CLOSE(atof(sf_table_meta(&t, "shear_rate")), 0.5, 0, 0);
        CHECK_CLOSE(atof(sf_table_meta(&t, "phi_mean")), 16 * 4.0 / 3.0 * M_PI * (3 + 3 * 1.4 * 1.4 * 1.4) / 96, 1e-14, 0);
        CHECK(!strcmp(sf_table_meta(&t, "realizations"), "1") && !strcmp(sf_table_meta(&t, "frames"), "1"));
        CHECK(!strcmp(sf_table_meta(&t, "centreline"), "nan")); /* shear: no centreline */
        /* the particles move with the fluid: zero drag everywhere */
        for (size_t k = 0; k < 6; k++) CHECK_CLOSE(col(&t, k, "drag"), 0, 0, 1e-14);
        sf_table_free(&t);
        sf_bin_free(b);

        /* 2. the same frame with particles unwrapped across the LE boundary (y +- Ly,
         *    u_x +- rate Ly) bins identically */
        struct sf_frame g;
        sf_frame_init(&g);
        sf_frame_copy(&g, &f);
        double *gp = sf_frame_f64(&g, SF_FIELD_POSITION, 3), *gv = sf_frame_f64(&g, SF_FIELD_VELOCITY, 3);
        for (size_t i = 0; i < 96; i += 5) {
            double m = i % 2 ? 1 : -1;
            gp[3 * i + 1] += m * L[1];
            gv[3 * i] += m * rate * L[1];
        }
        struct sf_table t1, t2;
        b = new_bin(shear_scene, 0);
        sf_bin_add(b, &f, 0, "a");
        sf_bin_finish(b, &t1);
        sf_bin_free(b);
        b = new_bin(shear_scene, 0);
        CHECK(sf_bin_add(b, &g, 0, "b") == SF_OK);
        sf_bin_finish(b, &t2);
        sf_bin_free(b);
        CHECK(mismatches(&t1, &t2) == 0);
        sf_table_free(&t1);
        sf_table_free(&t2);
        sf_frame_free(&g);
        sf_frame_free(&f);
    }

    /* 3. errors from batch means and from realizations, exact: u_x alternates between
     *    two fields; 32 frames in 32 batches (one frame each), 64 frames in 32 batches of
     *    2 (each batch mean equal: error 0); two realizations, each constant. The
     *    default for one input, the blocking analysis, sees the anticorrelation: pairs
     *    of frames have equal means, so the mean of an even number of frames is exact */
    {
        double L2[3] = {2, 4, 2};
        struct sf_frame fa, fb;
        make_frame(&fa, 4, L2, 0, 0);
        make_frame(&fb, 4, L2, 0, 0);
        for (int q = 0; q < 2; q++) {
            struct sf_frame *x = q ? &fb : &fa;
            double *p = sf_frame_f64(x, SF_FIELD_POSITION, 3), *v = sf_frame_f64(x, SF_FIELD_VELOCITY, 3);
            double *s = sf_frame_f64(x, SF_FIELD_STRESS, 9);
            for (size_t i = 0; i < 4; i++) {
                p[3 * i] = 1; p[3 * i + 1] = (double)i + 0.5; p[3 * i + 2] = 1;
                v[3 * i] = (q ? 2.0 : 1.0) * (double)i;
                s[9 * i] = s[9 * i + 4] = s[9 * i + 8] = 1;
            }
        }
        struct sf_bin *b = new_bin(NULL, 0);
        for (int i = 0; i < 32; i++) CHECK(sf_bin_add(b, i % 2 ? &fb : &fa, 0, "alt") == SF_OK);
        CHECK(sf_bin_finish(b, &t) == SF_OK);
        CHECK(!strcmp(sf_table_meta(&t, "error_method"), "blocking"));
        CHECK_CLOSE(col(&t, 1, "ux"), 1.5, 1e-15, 0);
        CHECK(col(&t, 1, "ux_err") == 0);
        CHECK(!strcmp(sf_table_meta(&t, "blocking_plateau"), "yes"));
        struct sf_bin_error_info ei;
        CHECK(sf_bin_error_info(b, "ux", 1, &ei) == SF_OK);
        CHECK(ei.plateau && ei.level == 1 && ei.n_blocks == 16);
        CHECK_CLOSE(ei.se_naive, 0.5 * sqrt(32.0 / 31.0) / sqrt(32.0), 1e-13, 0);
        CHECK(sf_bin_error_info(b, "nonesuch", 1, &ei) == SF_ERR_USAGE);
        CHECK(sf_bin_error_info(b, "ux", 4, &ei) == SF_ERR_USAGE);
        sf_table_free(&t);
        sf_bin_free(b);
        b = new_bin_errors(NULL, 0, SF_BIN_ERRORS_BATCH);
        for (int i = 0; i < 32; i++) CHECK(sf_bin_add(b, i % 2 ? &fb : &fa, 0, "alt") == SF_OK);
        CHECK(sf_bin_finish(b, &t) == SF_OK);
        /* block 1: u_x = 1 or 2, mean 1.5, sd sqrt(32/31)/2 -> se = sd/sqrt(32) */
        CHECK_CLOSE(col(&t, 1, "ux"), 1.5, 1e-15, 0);
        CHECK_CLOSE(col(&t, 1, "ux_err"), 0.5 * sqrt(32.0 / 31.0) / sqrt(32.0), 1e-13, 0);
        CHECK_CLOSE(col(&t, 1, "N_err"), 0, 0, 0);
        CHECK(!strcmp(sf_table_meta(&t, "error_method"), "batch_means"));
        CHECK(!strcmp(sf_table_meta(&t, "error_samples"), "32"));
        CHECK(!strcmp(sf_table_meta(&t, "kind"), "unknown"));
        sf_table_free(&t);
        for (int i = 0; i < 32; i++) sf_bin_add(b, i % 2 ? &fb : &fa, 0, "alt");
        CHECK(sf_bin_finish(b, &t) == SF_OK);
        CHECK_CLOSE(col(&t, 1, "ux_err"), 0, 0, 1e-15);
        CHECK(!strcmp(sf_table_meta(&t, "error_samples"), "32"));
        CHECK(!strcmp(sf_table_meta(&t, "batch_frames"), "2"));
        sf_table_free(&t);
        sf_bin_free(b);

        /* realizations merged = one file holding both, for the means */
        struct sf_table tm, ts;
        b = new_bin(NULL, 0);
        for (int i = 0; i < 6; i++) sf_bin_add(b, &fa, 0, "r0");
        for (int i = 0; i < 4; i++) sf_bin_add(b, &fb, 1, "r1");
        CHECK(sf_bin_finish(b, &tm) == SF_OK);
        sf_bin_free(b);
        b = new_bin(NULL, 0);
        for (int i = 0; i < 6; i++) sf_bin_add(b, &fa, 0, "one");
        for (int i = 0; i < 4; i++) sf_bin_add(b, &fb, 0, "one");
        CHECK(sf_bin_finish(b, &ts) == SF_OK);
        sf_bin_free(b);
        int bad = 0;
        for (size_t row = 0; row < tm.n_rows; row++)
            for (size_t c = 1; c < (size_t)sf_table_column(&tm, "n_eff"); c += 2) { /* value columns */
                double x = tm.data[row * tm.n_columns + c], y = ts.data[row * ts.n_columns + c];
                if (isnan(x) != isnan(y) || (!isnan(x) && x != y)) bad++;
            }
        CHECK(bad == 0);
        /* error between the two realizations: u_x of block 1 is 1 and 2 -> se = 0.5 */
        CHECK(!strcmp(sf_table_meta(&tm, "error_method"), "realizations"));
        CHECK_CLOSE(col(&tm, 1, "ux_err"), 0.5, 1e-15, 0);
        CHECK_CLOSE(col(&tm, 1, "ux"), (6 * 1.0 + 4 * 2.0) / 10, 1e-15, 0);
        sf_table_free(&tm);
        sf_table_free(&ts);
        sf_frame_free(&fa);
        sf_frame_free(&fb);
    }

    /* 4. empty blocks and P <= 0 give undefined values, written as '-', never NaN;
     *    gamma_dot = 0 gives J, mu, Theta undefined */
    {
        double L2[3] = {2, 5, 2};
        make_frame(&f, 3, L2, 0, 0);
        double *p = sf_frame_f64(&f, SF_FIELD_POSITION, 3), *s = sf_frame_f64(&f, SF_FIELD_STRESS, 9);
        double *v = sf_frame_f64(&f, SF_FIELD_VELOCITY, 3);
        for (size_t i = 0; i < 3; i++) { p[3 * i] = 1; p[3 * i + 2] = 1; }
        p[1] = 0.5; p[4] = 1.5; p[7] = 3.5; /* blocks 0, 1, 3; 2 and 4 empty */
        v[0] = 0; v[3] = 1; v[6] = 5;
        s[0] = s[4] = s[8] = 1;          /* block 0: P > 0 */
        s[9] = s[13] = s[17] = -1;       /* block 1: P < 0 (tension) */
        s[18] = s[22] = s[26] = 2;       /* block 3 */
        struct sf_bin *b = new_bin(NULL, 0);
        sf_bin_add(&*b, &f, 0, "holes");
        CHECK(sf_bin_finish(b, &t) == SF_OK);
        CHECK(col(&t, 2, "N") == 0 && col(&t, 2, "phi") == 0);
        CHECK(isnan(col(&t, 2, "ux")) && isnan(col(&t, 2, "P")) && isnan(col(&t, 2, "J")));
        CHECK(isnan(col(&t, 1, "J")) && isnan(col(&t, 1, "mu")) && isnan(col(&t, 1, "mu_inv")));
        CHECK_CLOSE(col(&t, 1, "P"), -1.0 / 4, 1e-15, 0);
        CHECK(isnan(col(&t, 0, "gamma_dot")) && isnan(col(&t, 0, "J"))); /* neighbour block 4 is empty */
        CHECK(isnan(col(&t, 0, "mu")) && isfinite(col(&t, 0, "mu_inv")));
        FILE *fp = tmpfile();
        for (size_t r = 0; r < t.n_rows; r++) sf_table_write_row(fp, t.n_columns, t.data + r * t.n_columns);
        rewind(fp);
        char line[8192];
        int has_other = 0, has_nan = 0; /* undefined is written "nan", never "-", "NaN" or "inf" */
        while (fgets(line, sizeof line, fp)) {
            if (strstr(line, "NaN") || strstr(line, "inf") || strstr(line, "\t-\t")) has_other = 1;
            if (strstr(line, "\tnan\t")) has_nan = 1;
        }
        fclose(fp);
        CHECK(!has_other && has_nan);
        sf_table_free(&t);
        sf_bin_free(b);
        sf_frame_free(&f);
    }

    /* 4b. uniform velocity: gamma_dot = 0 exactly, J, mu, Theta undefined, sign 0 */
    {
        double L2[3] = {2, 3, 2};
        make_frame(&f, 3, L2, 0, 0);
        double *p = sf_frame_f64(&f, SF_FIELD_POSITION, 3), *s = sf_frame_f64(&f, SF_FIELD_STRESS, 9);
        double *v = sf_frame_f64(&f, SF_FIELD_VELOCITY, 3);
        for (size_t i = 0; i < 3; i++) {
            p[3 * i + 1] = (double)i + 0.5; v[3 * i] = 0.25;
            s[9 * i] = s[9 * i + 4] = s[9 * i + 8] = 1; s[9 * i + 1] = s[9 * i + 3] = -0.1;
        }
        struct sf_bin *b = new_bin(NULL, 0);
        sf_bin_add(b, &f, 0, "flat");
        sf_bin_add(b, &f, 0, "flat");
        CHECK(sf_bin_finish(b, &t) == SF_OK);
        for (size_t k = 0; k < 3; k++) {
            CHECK(col(&t, k, "gamma_dot") == 0 && col(&t, k, "sign") == 0);
            CHECK(isnan(col(&t, k, "J")) && isnan(col(&t, k, "mu")) && isnan(col(&t, k, "J_err")));
            CHECK_CLOSE(col(&t, k, "sigma_xy"), 0.1 / 4, 1e-14, 0);
            CHECK(isfinite(col(&t, k, "mu_inv")));
        }
        sf_table_free(&t);
        sf_bin_free(b);
        sf_frame_free(&f);
    }

    /* 5. Kolmogorov: particles at rest in u_inf = A sin(2 pi y/Ly): drag per block exact,
     *    centreline at Ly/4, sigma_xy_drag = -(integral of the drag from Ly/4) */
    {
        double L2[3] = {2, 8, 2}, A = 0.2, eta = 2;
        make_frame(&f, 64, L2, 0, 0);
        double *p = sf_frame_f64(&f, SF_FIELD_POSITION, 3), *r = sf_frame_f64(&f, SF_FIELD_RADIUS, 1);
        double drag[8] = {0};
        for (size_t i = 0; i < 64; i++) {
            p[3 * i] = 1; p[3 * i + 2] = 1; p[3 * i + 1] = urand() * L2[1];
            r[i] = i % 3 ? 1 : 1.4;
            drag[(size_t)(p[3 * i + 1])] += 6 * M_PI * eta * r[i] * A * sin(2 * M_PI * p[3 * i + 1] / L2[1]) / 4;
        }
        struct sf_bin *b = new_bin(kol_scene, 0);
        CHECK(sf_bin_add(b, &f, 0, "kol") == SF_OK);
        CHECK(sf_bin_finish(b, &t) == SF_OK);
        CHECK(!strcmp(sf_table_meta(&t, "kind"), "inhomogeneous"));
        CHECK_CLOSE(atof(sf_table_meta(&t, "amplitude")), 0.2, 0, 0);
        CHECK_CLOSE(atof(sf_table_meta(&t, "centreline")), 2, 1e-12, 0);
        CHECK_CLOSE(atof(sf_table_meta(&t, "viscosity")), 2, 0, 0);
        /* sigma(y_k) = -int_2^{y_k} drag: block 2 centre 2.5 -> -0.5 d2; block 3 -> -(d2 + 0.5 d3);
         * block 1 centre 1.5 -> +0.5 d1; block 0 wraps: -(d2+...+d7 + 0.5 d0) */
        for (size_t k = 0; k < 8; k++) CHECK_CLOSE(col(&t, k, "drag"), drag[k], 1e-12, 1e-15);
        CHECK_CLOSE(col(&t, 2, "sigma_xy_drag"), -0.5 * drag[2], 1e-12, 1e-15);
        CHECK_CLOSE(col(&t, 3, "sigma_xy_drag"), -(drag[2] + 0.5 * drag[3]), 1e-12, 1e-15);
        CHECK_CLOSE(col(&t, 1, "sigma_xy_drag"), -(drag[2] + drag[3] + drag[4] + drag[5] + drag[6] + drag[7] + drag[0] + 0.5 * drag[1]), 1e-12, 1e-14);
        sf_table_free(&t);
        sf_bin_free(b);
        sf_frame_free(&f);
    }

    /* 6. error cases: no velocity; box changes; block width not dividing Ly; no frames */
    {
        make_frame(&f, 2, L, 0, 0);
        struct sf_bin *b = new_bin(NULL, 0);
        CHECK(sf_bin_finish(b, &t) == SF_ERR_FORMAT);
        sf_frame_remove_field(&f, SF_FIELD_VELOCITY);
        CHECK(sf_bin_add(b, &f, 0, "x") == SF_ERR_FORMAT);
        CHECK(strstr(sf_err_message(), "velocity") != NULL);
        sf_bin_free(b);
        sf_frame_free(&f);
        make_frame(&f, 2, L, 0, 0);
        struct sf_bin_config c;
        sf_bin_config_defaults(&c);
        c.block_width = 0.7;
        CHECK(sf_bin_create(&b, &c) == SF_OK);
        CHECK(sf_bin_add(b, &f, 0, "x") == SF_ERR_USAGE);
        sf_bin_free(b);
        b = new_bin(NULL, 0);
        CHECK(sf_bin_add(b, &f, 0, "x") == SF_OK);
        f.box[1] = 7;
        CHECK(sf_bin_add(b, &f, 0, "x") == SF_ERR_FORMAT);
        sf_bin_free(b);
        c.block_width = 1;
        c.max_batches = 5;
        CHECK(sf_bin_create(&b, &c) == SF_ERR_USAGE);
        sf_frame_free(&f);
    }

    /* 7. memory flat over 10^4 frames: the peak RSS does not grow between 10^3 and 10^4 frames */
    {
        double L2[3] = {5, 20, 5};
        make_frame(&f, 200, L2, 1, 0.1);
        double *p = sf_frame_f64(&f, SF_FIELD_POSITION, 3);
        for (size_t i = 0; i < 200; i++) for (int d = 0; d < 3; d++) p[3 * i + d] = urand() * L2[d];
        struct sf_bin *b = new_bin_errors(shear_scene, 0, SF_BIN_ERRORS_BATCH);
        long rss1 = 0;
        for (int i = 0; i < 10000; i++) {
            f.time = i;
            CHECK(sf_bin_add(b, &f, 0, "m") == SF_OK);
            if (i == 999) rss1 = max_rss_kb();
        }
        long rss2 = max_rss_kb();
        CHECK(rss2 - rss1 < 1024);
        CHECK(sf_bin_frames(b) == 10000);
        CHECK(sf_bin_finish(b, &t) == SF_OK);
        CHECK(atoi(sf_table_meta(&t, "error_samples")) >= 16 && atoi(sf_table_meta(&t, "error_samples")) <= 32);
        sf_table_free(&t);
        sf_bin_free(b);
        sf_frame_free(&f);
    }
    test_slab();
    test_kernel_profile();
    test_single_sphere();
    test_conservation();
    test_uniform();
    test_layered();
    test_linear();
    test_le_wrap();
    test_blocking_ar1();
    test_blocking_realizations();
    test_bad_config();
    test_far_positions();
    CHECK_DONE();
}
