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

static struct sf_bin *new_bin(const char *scene, int batches)
{
    struct sf_bin_config c;
    sf_bin_config_defaults(&c);
    c.scene = scene;
    if (batches) c.max_batches = batches;
    struct sf_bin *b;
    CHECK(sf_bin_create(&b, &c) == SF_OK);
    return b;
}

static const char *shear_scene = "flow shear\n shear_rate 0.5\neffect drag\n";
static const char *kol_scene = "viscosity 2\nflow kolmogorov\n amplitude 0.2\neffect drag\n";

static long max_rss_kb(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_maxrss;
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
        int bad = 0;
        for (size_t m = 0; m < t1.n_rows * t1.n_columns; m++) {
            double x = t1.data[m], y = t2.data[m];
            if (isnan(x) != isnan(y) || (!isnan(x) && !(fabs(x - y) <= 1e-12 * (1 + fabs(x))))) bad++;
        }
        CHECK(bad == 0);
        sf_table_free(&t1);
        sf_table_free(&t2);
        sf_frame_free(&g);
        sf_frame_free(&f);
    }

    /* 3. errors from batch means and from realizations, exact: u_x alternates between
     *    two fields; 32 frames in 32 batches (one frame each), 64 frames in 32 batches of
     *    2 (each batch mean equal: error 0); two realizations, each constant */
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
            for (size_t c = 1; c < tm.n_columns; c += 2) { /* value columns */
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
        struct sf_bin *b = new_bin(shear_scene, 0);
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
    CHECK_DONE();
}
