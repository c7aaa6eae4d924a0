/* sf_bin_fluct: delta_u against brute force with explicit periodic/LE images. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "sf_bin.h"

static unsigned long rng_state = 12345;
static double urand(void) /* deterministic, in [0, 1) */
{
    rng_state = rng_state * 6364136223846793005ul + 1442695040888963407ul;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}

static void make_frame(struct sf_frame *f, size_t n, double L[3], int le, double rate)
{
    sf_frame_init(f);
    memcpy(f->box, L, 3 * sizeof *L);
    f->boundary = le ? SF_BOUNDARY_LEES_EDWARDS : SF_BOUNDARY_PERIODIC;
    f->shear_rate = rate;
    sf_frame_add_standard(f);
    sf_frame_resize(f, n);
    double *r = sf_frame_f64(f, SF_FIELD_RADIUS, 1);
    for (size_t i = 0; i < n; i++) r[i] = 1;
}

/* brute force: wrapped y, wrapped u_x (LE), images m = -1, 0, 1 */
static void brute(const struct sf_frame *f, double eps, int self, int comp, double *du, int *cnt)
{
    const double *p = sf_frame_f64(f, SF_FIELD_POSITION, 3), *v = sf_frame_f64(f, SF_FIELD_VELOCITY, 3);
    size_t n = f->n_particles;
    double Ly = f->box[1], jump = f->boundary == SF_BOUNDARY_LEES_EDWARDS ? f->shear_rate * Ly : 0;
    for (size_t i = 0; i < n; i++) {
        double yi = p[3 * i + 1] - floor(p[3 * i + 1] / Ly) * Ly;
        double ui = v[3 * i + comp] - (comp == 0 ? floor(p[3 * i + 1] / Ly) * jump : 0);
        double s = 0;
        int c = 0;
        for (size_t j = 0; j < n; j++) {
            if (j == i && !self) continue;
            double yj = p[3 * j + 1] - floor(p[3 * j + 1] / Ly) * Ly;
            double uj = v[3 * j + comp] - (comp == 0 ? floor(p[3 * j + 1] / Ly) * jump : 0);
            for (int m = -1; m <= 1; m++) {
                double y = yj + m * Ly;
                if (y >= yi - eps && y <= yi + eps) { s += uj + (comp == 0 ? m * jump : 0); c++; }
            }
        }
        cnt[i] = c;
        du[i] = c ? fabs(ui - s / c) : 0;
    }
}

int main(void)
{
    double L[3] = {4, 10, 3};
    struct sf_frame f;

    /* 1. linear field on an LE lattice: symmetric windows, u† = u_i: delta_u = 0 everywhere,
     *    also for the particles whose windows cross the y boundary */
    {
        double rate = 0.7;
        size_t ny = 100, n = ny * 2;
        make_frame(&f, n, L, 1, rate);
        double *p = sf_frame_f64(&f, SF_FIELD_POSITION, 3), *v = sf_frame_f64(&f, SF_FIELD_VELOCITY, 3);
        for (size_t i = 0; i < n; i++) {
            double y = ((double)(i / 2) + 0.5) * L[1] / (double)ny;
            p[3 * i] = (i % 2) * 2.0; p[3 * i + 1] = y; p[3 * i + 2] = 1;
            v[3 * i] = rate * (y - L[1] / 2); v[3 * i + 1] = 0; v[3 * i + 2] = 0;
        }
        struct sf_fluct_options o = {0.25, 1, 1};
        double mean_n;
        CHECK(sf_bin_fluct(&f, &o, &mean_n) == SF_OK);
        const double *du = sf_frame_f64(&f, SF_FIELD_DELTA_U, 1);
        const struct sf_field *wc = sf_frame_field(&f, SF_FIELD_WINDOW_N);
        CHECK(du && wc && wc->dtype == SF_DTYPE_I32);
        double worst = 0;
        for (size_t i = 0; i < n; i++) worst = fmax(worst, du[i]);
        CHECK_CLOSE(worst, 0, 0, 1e-12);
        CHECK_CLOSE(mean_n, 10, 0, 0); /* +-0.25 with spacing 0.1: 5 layers x 2 (y = yi +-0.2, 0.1, 0) */
        CHECK(!strcmp(sf_frame_meta_get(&f, "sf.fluct.self"), "included"));
        CHECK_CLOSE(atof(sf_frame_meta_get(&f, "sf.fluct.epsilon")), 0.25, 0, 0);
        /* the same without LE: the boundary windows see the jump; interior ones do not */
        f.boundary = SF_BOUNDARY_PERIODIC;
        CHECK(sf_bin_fluct(&f, &o, NULL) == SF_OK);
        du = sf_frame_f64(&f, SF_FIELD_DELTA_U, 1);
        CHECK_CLOSE(du[100], 0, 0, 1e-12);
        CHECK(du[0] > 0.1);
        sf_frame_free(&f);
    }

    /* 2. random positions, linear field + known random perturbation, LE, all options:
     *    per-particle equality with brute force (self included and excluded, 3 components) */
    for (int le = 0; le <= 1; le++)
        for (int self = 0; self <= 1; self++) {
            size_t n = 400;
            double rate = 0.3;
            make_frame(&f, n, L, le, rate);
            double *p = sf_frame_f64(&f, SF_FIELD_POSITION, 3), *v = sf_frame_f64(&f, SF_FIELD_VELOCITY, 3);
            for (size_t i = 0; i < n; i++) {
                for (int d = 0; d < 3; d++) p[3 * i + d] = urand() * L[d];
                v[3 * i] = rate * (p[3 * i + 1] - L[1] / 2) + 0.05 * (urand() - 0.5);
                v[3 * i + 1] = urand() - 0.5;
                v[3 * i + 2] = 2 * urand();
            }
            if (n > 3) p[3 * 3 + 1] = 0; /* exactly on the boundary */
            struct sf_fluct_options o = {0.1, self, 3};
            double mean_n;
            CHECK(sf_bin_fluct(&f, &o, &mean_n) == SF_OK);
            const double *du = sf_frame_f64(&f, SF_FIELD_DELTA_U, 3);
            const int32_t *wc = sf_frame_field(&f, SF_FIELD_WINDOW_N)->data;
            CHECK(du != NULL);
            double *bd = malloc(n * sizeof *bd);
            int *bc = malloc(n * sizeof *bc);
            double sum_c = 0;
            for (int comp = 0; comp < 3; comp++) {
                brute(&f, 0.1, self, comp, bd, bc);
                int bad_n = 0, bad_u = 0;
                for (size_t i = 0; i < n; i++) {
                    if (wc[i] != bc[i]) bad_n++;
                    if (!(fabs(du[3 * i + comp] - bd[i]) <= 1e-13)) bad_u++;
                    if (comp == 0) sum_c += bc[i];
                }
                CHECK(bad_n == 0);
                CHECK(bad_u == 0);
            }
            CHECK_CLOSE(mean_n, sum_c / (double)n, 1e-15, 0);
            /* 3. the same particles unwrapped by whole periods in y (continuous LE velocities)
             *    give the same delta_u */
            struct sf_frame g;
            sf_frame_init(&g);
            CHECK(sf_frame_copy(&g, &f) == SF_OK);
            double *gp = sf_frame_f64(&g, SF_FIELD_POSITION, 3), *gv = sf_frame_f64(&g, SF_FIELD_VELOCITY, 3);
            for (size_t i = 0; i < n; i += 3) {
                double m = (i % 2) ? 1 : -2;
                gp[3 * i + 1] += m * L[1];
                if (le) gv[3 * i] += m * rate * L[1];
            }
            CHECK(sf_bin_fluct(&g, &o, NULL) == SF_OK);
            const double *gdu = sf_frame_f64(&g, SF_FIELD_DELTA_U, 3);
            int bad = 0;
            for (size_t i = 0; i < 3 * n; i++) bad += !(fabs(gdu[i] - du[i]) <= 1e-12);
            CHECK(bad == 0);
            sf_frame_free(&g);
            free(bd);
            free(bc);
            sf_frame_free(&f);
        }

    /* 4. self-inclusion, exact: two particles at the same y, u = +-d: included gives d
     *    (u† = 0); excluded gives 2d (u† = the other one); a lone particle excluded: count 0 */
    {
        make_frame(&f, 3, L, 0, 0);
        double *p = sf_frame_f64(&f, SF_FIELD_POSITION, 3), *v = sf_frame_f64(&f, SF_FIELD_VELOCITY, 3);
        p[1] = 2; p[4] = 2; p[7] = 7;
        v[0] = 0.5; v[3] = -0.5; v[6] = 3;
        struct sf_fluct_options o = {0.1, 1, 1};
        CHECK(sf_bin_fluct(&f, &o, NULL) == SF_OK);
        double *du = sf_frame_f64(&f, SF_FIELD_DELTA_U, 1);
        const int32_t *wc = sf_frame_field(&f, SF_FIELD_WINDOW_N)->data;
        CHECK_CLOSE(du[0], 0.5, 1e-15, 0);
        CHECK_CLOSE(du[2], 0, 0, 0);
        CHECK(wc[0] == 2 && wc[2] == 1);
        o.include_self = 0;
        CHECK(sf_bin_fluct(&f, &o, NULL) == SF_OK);
        du = sf_frame_f64(&f, SF_FIELD_DELTA_U, 1);
        wc = sf_frame_field(&f, SF_FIELD_WINDOW_N)->data;
        CHECK_CLOSE(du[0], 1.0, 1e-15, 0);
        CHECK(wc[0] == 1 && wc[2] == 0 && du[2] == 0);
        CHECK(!strcmp(sf_frame_meta_get(&f, "sf.fluct.self"), "excluded"));
        /* switching the component count replaces the field */
        o.n_components = 3;
        CHECK(sf_bin_fluct(&f, &o, NULL) == SF_OK);
        CHECK(sf_frame_f64(&f, SF_FIELD_DELTA_U, 3) != NULL);
        /* errors: epsilon too large, bad components, no velocity */
        o.epsilon = 5;
        CHECK(sf_bin_fluct(&f, &o, NULL) == SF_ERR_USAGE);
        o.epsilon = 0.1;
        o.n_components = 2;
        CHECK(sf_bin_fluct(&f, &o, NULL) == SF_ERR_USAGE);
        o.n_components = 1;
        sf_frame_remove_field(&f, SF_FIELD_VELOCITY);
        CHECK(sf_bin_fluct(&f, &o, NULL) == SF_ERR_FORMAT);
        CHECK(strstr(sf_err_message(), "velocity") != NULL);
        sf_frame_free(&f);
    }
    /* 5. an empty frame is fine */
    {
        make_frame(&f, 0, L, 0, 0);
        struct sf_fluct_options o = {0.1, 1, 1};
        double mean_n = -1;
        CHECK(sf_bin_fluct(&f, &o, &mean_n) == SF_OK);
        CHECK(mean_n == 0);
        sf_frame_free(&f);
    }
    CHECK_DONE();
}
