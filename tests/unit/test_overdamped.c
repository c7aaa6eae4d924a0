/* The overdamped integrator (common/integrators/overdamped.c) against exact oracles:
 * the squeeze law of SPEC §6.1 item 3, a lone sphere moving with u_inf in
 * every flow, the solve against a dense Cholesky solve of the probed
 * resistance matrix, symmetry and positive definiteness of R, the effects'
 * diagonal blocks against the probed ones, force balance to the tolerance,
 * Lees–Edwards invariance of a pair, restart and thread-count equality, the
 * adaptive timestep (dt_max from the stability limit, strain_max), and
 * the errors (no convergence, no drag, dt above the stability limit). */
#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "check.h"
#include "engine_util.h"

/* A jittered simple-cubic lattice with every third sphere large. */
static void lattice(size_t side, double spacing, unsigned long long seed, double *r, double *x)
{
    size_t k = 0;
    for (size_t a = 0; a < side; a++)
        for (size_t b = 0; b < side; b++)
            for (size_t c = 0; c < side; c++, k++) {
                r[k] = (k % 3 == 0) ? 1.2 : 1.0;
                x[3 * k] = (a + 0.5) * spacing + 0.06 * (urand(&seed) - 0.5);
                x[3 * k + 1] = (b + 0.5) * spacing + 0.06 * (urand(&seed) - 0.5);
                x[3 * k + 2] = (c + 0.5) * spacing + 0.06 * (urand(&seed) - 0.5);
            }
}

static const double BOX[3] = {20, 20, 20};

static void threads(int k)
{
#ifdef _OPENMP
    omp_set_num_threads(k);
#else
    (void)k;
#endif
}

/* ---- squeeze law (SPEC §6.1 item 3) ---- */
static void test_squeeze(const char *method)
{
    char scene[512];
    snprintf(scene, sizeof scene,
             "flow rest\nintegrator overdamped\n  method %s\n  dt_max 0.01\n  tolerance 1e-12\n"
             "effect contact\n  stiffness 1e4\neffect lubrication\neffect drag\n",
             method);
    /* h0 just inside h_max (10.05 - 8 - 2 rounds above 0.05) */
    double r[2] = {1, 1}, x[6] = {8, 10, 10, 10.05 - 1e-13, 10, 10}, fext[6] = {1, 0, 0, -1, 0, 0};
    struct sys s;
    threads(1); /* two particles: thread start-up would dominate */
    CHECK(sys_create(&s, scene, 2, BOX, r, x, NULL, 0, 0) == 0);
    s.e->external_force = fext;
    CHECK(sf_engine_start(s.e, &s.frame) == SF_OK);
    /* the solved approach speed is the closed form 2F / (6 pi a + 3 pi a^2 / h) */
    CHECK_CLOSE(s.e->v[3] - s.e->v[0], -2.0 / (6 * M_PI + 3 * M_PI / 0.05), 1e-11, 0);
    double t_hc = -1, t_0 = -1, h_prev = 0.05, t_prev = 0, rate = 0, delta_tau = -1;
    const double tau = (6 * M_PI + 3 * M_PI / 1e-3) / 2e4; /* 0.472 */
    while (s.e->time < 40) {
        double t_old = s.e->time, d_old = 2 - (s.e->x[3] - s.e->x[0]);
        CHECK(sf_engine_step(s.e) == SF_OK);
        double h = s.e->x[3] - s.e->x[0] - 2;
        if (t_hc < 0 && h <= 1e-3) t_hc = t_prev + (s.e->time - t_prev) * (h_prev - 1e-3) / (h_prev - h);
        if (h < 0.8e-3 && h > 0.2e-3) rate = s.e->v[3] - s.e->v[0];
        if (t_0 < 0 && h <= 0) t_0 = t_prev + (s.e->time - t_prev) * h_prev / (h_prev - h);
        if (t_0 > 0 && delta_tau < 0 && s.e->time >= t_0 + tau) {
            double d = -h;
            delta_tau = d_old + (d - d_old) * (t_0 + tau - t_old) / (s.e->time - t_old);
        }
        h_prev = h;
        t_prev = s.e->time;
    }
    /* 2Ft = 6 pi a (h0 - h) + 3 pi a^2 ln(h0/h) */
    const int heun = !strcmp(method, "heun"); /* second order; euler first order */
    CHECK_CLOSE(t_hc, 6 * M_PI * 0.049 / 2 + 3 * M_PI * log(50) / 2, heun ? 2e-5 : 2e-3, 0); /* 18.897 */
    CHECK_CLOSE(t_hc, 18.897, heun ? 3e-5 : 2e-3, 0);
    CHECK_CLOSE(rate, -2.1178e-4, 5e-5, 0);
    CHECK_CLOSE(rate, -2.0 / (6 * M_PI + 3 * M_PI / 1e-3), 1e-10, 0);
    CHECK_CLOSE(t_0 - t_hc, 4.722, heun ? 2e-4 : 2e-3, 0);
    /* overlap F/k approached with time constant tau */
    CHECK_CLOSE(delta_tau, 1e-4 * (1 - exp(-1.0)), heun ? 2e-3 : 1e-2, 0);
    CHECK_CLOSE(2 - (s.e->x[3] - s.e->x[0]), 1e-4, 1e-9, 0);
    CHECK(s.e->step > 100);
    sys_close(&s);
    threads(2);
}

/* ---- a lone sphere moves with u_inf exactly ---- */
static void test_single_sphere(void)
{
    static const char *flows[] = {"flow shear\n  shear_rate 0.3\n", "flow kolmogorov\n  amplitude 0.2\n",
                                  "flow sin3\n  amplitude 0.2\n"};
    for (int k = 0; k < 3; k++)
        for (int heun = 0; heun < 2; heun++) {
            char scene[512];
            snprintf(scene, sizeof scene,
                     "%sintegrator overdamped\n  method %s\neffect contact\neffect lubrication\n"
                     "effect lubrication_tangential\neffect drag\n",
                     flows[k], heun ? "heun" : "euler");
            double r[1] = {1.4}, x[3] = {3, 3.7, 7};
            struct sys s;
            CHECK(sys_open(&s, scene, 1, BOX, r, x, NULL, 0, 0) == 0);
            for (int q = 0; q < 20; q++) {
                double u = sf_engine_u_inf(s.e, 0), x0 = s.e->x[0];
                CHECK(s.e->v[0] == u && s.e->v[1] == 0 && s.e->v[2] == 0);
                CHECK(s.e->omega[0] == 0 && s.e->omega[1] == 0 && s.e->omega[2] == sf_engine_omega_inf_z(s.e, 0));
                CHECK(sf_engine_step(s.e) == SF_OK);
                CHECK(s.e->x[1] == 3.7 && s.e->x[2] == 7);
                double want = fmod(x0 + s.e->dt * u + 20, 20);
                CHECK_CLOSE(s.e->x[0], want, 0, 1e-13);
            }
            CHECK_CLOSE(s.e->omega[2], -0.5 * sf_flow_gradient(&s.e->flow, 3.7), 1e-15, 0);
            sys_close(&s);
        }
}

/* ---- the adaptive timestep: dt_max from the stability limit, strain_max ---- */
static double dt_of(const char *scene, const char **by)
{
    double r[1] = {1.0}, x[3] = {3, 3.7, 7};
    struct sys s;
    CHECK(sys_open(&s, scene, 1, BOX, r, x, NULL, 0, 0) == 0);
    CHECK(sf_engine_step(s.e) == SF_OK);
    double dt = s.e->dt;
    struct sf_frame f;
    sf_frame_init(&f);
    CHECK(sf_frame_copy(&f, &s.frame) == SF_OK && sf_engine_to_frame(s.e, &f) == SF_OK);
    static char buf[32];
    snprintf(buf, sizeof buf, "%s", sf_frame_meta_get(&f, "sf.run.dt_by"));
    *by = buf;
    CHECK(sf_frame_meta_get(&f, "sf.run.dt_max") && sf_frame_meta_get(&f, "sf.run.strain_max"));
    sf_frame_free(&f);
    sys_close(&s);
    return dt;
}

static void test_timestep(void)
{
    /* limit 0.5 (c_d + 2 c(h_c))/k, c_d = 6 pi eta a, c(h_c) = 6 pi eta a^2/(4 h_c) (a = 1, eta = 1) */
    const double lim4 = 0.5 * (6 * M_PI + 2 * 6 * M_PI * 0.25 / 0.001) / 1e4;
    const char *by;
    char scene[512];
    /* a lone sphere, slow shear: nothing but dt_max binds; unset = 0.85 of the limit */
    for (int k = 0; k < 3; k++) {
        static const char *stiff[] = {"1e4", "1e5", "1e3"};
        static const double scale[] = {1, 0.1, 10};
        snprintf(scene, sizeof scene,
                 "flow shear\n  shear_rate 1e-4\nintegrator overdamped\neffect contact\n  stiffness %s\n"
                 "effect lubrication\neffect lubrication_tangential\neffect drag\n",
                 stiff[k]);
        CHECK_CLOSE(dt_of(scene, &by), 0.85 * lim4 * scale[k], 0, 1e-14);
        CHECK(!strcmp(by, "dt_max"));
    }
    /* dt_max_over_limit scales it; an explicit dt_max is kept */
    CHECK_CLOSE(dt_of("flow shear\n  shear_rate 1e-4\nintegrator overdamped\n  dt_max_over_limit 0.5\n"
                      "effect contact\neffect lubrication\neffect drag\n", &by),
                0.5 * lim4, 0, 1e-14);
    CHECK(dt_of("flow shear\n  shear_rate 1e-4\nintegrator overdamped\n  dt_max 0.2\neffect contact\n"
                "effect lubrication\neffect drag\n", &by) == 0.2);
    /* without contacts there is no limit: one time unit */
    CHECK(dt_of("flow shear\n  shear_rate 1e-4\nintegrator overdamped\neffect lubrication\neffect drag\n", &by) == 1.0);
    /* a fast shear: strain_max / shear rate */
    CHECK_CLOSE(dt_of("flow shear\n  shear_rate 0.3\nintegrator overdamped\neffect contact\neffect lubrication\n"
                      "effect drag\n", &by), 0.005 / 0.3, 0, 1e-15);
    CHECK(!strcmp(by, "strain_max"));
    CHECK_CLOSE(dt_of("flow shear\n  shear_rate 0.3\nintegrator overdamped\n  strain_max 0.001\neffect contact\n"
                      "effect lubrication\neffect drag\n", &by), 0.001 / 0.3, 0, 1e-15);
}

/* ---- the resistance matrix, probed column by column ---- */
static double *probe(struct sf_engine *e, size_t m)
{
    double *R = calloc(m * m, sizeof *R), *u = calloc(m, sizeof *u), *f = calloc(m, sizeof *f);
    const size_t n3 = 3 * e->n;
    for (size_t c = 0; c < m; c++) {
        u[c] = 1;
        sf_engine_eval(e, SF_EFFECT_RESISTIVE, u, e->rotation ? u + n3 : NULL, 0, f, e->rotation ? f + n3 : NULL, NULL);
        for (size_t k = 0; k < m; k++) R[k * m + c] = -f[k];
        u[c] = 0;
    }
    free(u);
    free(f);
    return R;
}

/* the dense reference solve of R x = b (R symmetric positive definite, m x m
 * row-major): GSL's Cholesky, not the solver's own code; 1 if R is not
 * positive definite */
static int dense_solve(double *R, size_t m, double *b)
{
    gsl_matrix_view A = gsl_matrix_view_array(R, m, m);
    gsl_vector_view x = gsl_vector_view_array(b, m);
    gsl_error_handler_t *old = gsl_set_error_handler_off();
    int bad = gsl_linalg_cholesky_decomp1(&A.matrix) != GSL_SUCCESS;
    if (!bad) bad = gsl_linalg_cholesky_svx(&A.matrix, &x.vector) != GSL_SUCCESS;
    gsl_set_error_handler(old);
    return bad;
}

static const char *DENSE = "flow shear\n  shear_rate 0.05\nintegrator overdamped\n  tolerance 1e-10\n"
                           "  preconditioner %s\neffect contact\n  stiffness 1e4\neffect lubrication\n"
                           "effect lubrication_tangential\n  pump %s\neffect drag\n";

static void test_matrix(int pump)
{
    enum { S = 4, N = S * S * S, M = 6 * N };
    double spacing = 2.23, L = S * spacing, box[3] = {L, L, L};
    static double r[N], x[3 * N];
    lattice(S, spacing, 11 + (unsigned)pump, r, x);
    char scene[512];
    snprintf(scene, sizeof scene, DENSE, "block", pump ? "on" : "off");
    struct sys s;
    CHECK(sys_open(&s, scene, N, box, r, x, NULL, 0, 0) == 0);
    struct sf_engine *e = s.e;
    CHECK(e->rotation == 1);
    double *R = probe(e, M);
    /* symmetric to rounding, and lubricated pairs exist (off-diagonal terms) */
    double big = 0, asym = 0;
    size_t offdiag = 0;
    for (size_t i = 0; i < M; i++)
        for (size_t j = 0; j < M; j++) {
            if (fabs(R[i * M + j]) > big) big = fabs(R[i * M + j]);
            if (fabs(R[i * M + j] - R[j * M + i]) > asym) asym = fabs(R[i * M + j] - R[j * M + i]);
            if (i / 3 % N != j / 3 % N && R[i * M + j] != 0) offdiag++;
        }
    CHECK(asym <= 1e-13 * big);
    CHECK(offdiag > 100);
    /* random vectors: u.(R v) = v.(R u), u.(R u) > 0 through the engine's mat-vec */
    unsigned long long seed = 5;
    static double u[M], v[M], Ru[M], Rv[M];
    for (int trial = 0; trial < 3; trial++) {
        for (size_t k = 0; k < M; k++) {
            u[k] = urand(&seed) - 0.5;
            v[k] = urand(&seed) - 0.5;
        }
        sf_engine_eval(e, SF_EFFECT_RESISTIVE, u, u + 3 * N, 0, Ru, Ru + 3 * N, NULL);
        sf_engine_eval(e, SF_EFFECT_RESISTIVE, v, v + 3 * N, 0, Rv, Rv + 3 * N, NULL);
        double uRv = 0, vRu = 0, uRu = 0, scale = 0;
        for (size_t k = 0; k < M; k++) {
            uRv -= u[k] * Rv[k];
            vRu -= v[k] * Ru[k];
            uRu -= u[k] * Ru[k];
            scale += fabs(u[k] * Rv[k]);
        }
        CHECK_CLOSE(uRv, vRu, 0, 1e-13 * scale);
        CHECK(uRu > 0);
    }
    /* the effects' diagonal blocks equal the probed ones */
    static double B[36 * N];
    memset(B, 0, sizeof B);
    for (size_t k = 0; k < e->n_effects; k++)
        if (e->effects[k].desc->diagonal) e->effects[k].desc->diagonal(e->effects[k].state, e, B);
    double bdiff = 0;
    for (size_t i = 0; i < N; i++)
        for (int a = 0; a < 6; a++)
            for (int b = 0; b < 6; b++) {
                size_t ra = a < 3 ? 3 * i + a : 3 * N + 3 * i + a - 3, cb = b < 3 ? 3 * i + b : 3 * N + 3 * i + b - 3;
                double d = fabs(B[36 * i + 6 * a + b] - R[ra * M + cb]);
                if (d > bdiff) bdiff = d;
            }
    CHECK(bdiff <= 1e-12 * big);
    /* the matrix assembled from the effects' diagonal and offdiagonal hooks (what
     * the overdamped solver's block-sparse R is built from) equals the probed
     * one, and its product with random vectors equals the matrix-free product */
    {
        size_t np = e->pair_start[N];
        double *P = calloc(36 * (np ? np : 1), sizeof *P), *A = calloc((size_t)M * M, sizeof *A);
        for (size_t k = 0; k < e->n_effects; k++)
            if (e->effects[k].desc->offdiagonal) e->effects[k].desc->offdiagonal(e->effects[k].state, e, P);
        size_t nonzero = 0;
        for (size_t i = 0; i < N; i++) {
            for (int a = 0; a < 6; a++)
                for (int b = 0; b < 6; b++) {
                    size_t ra = a < 3 ? 3 * i + a : 3 * N + 3 * i + a - 3, cb = b < 3 ? 3 * i + b : 3 * N + 3 * i + b - 3;
                    A[ra * M + cb] += B[36 * i + 6 * a + b];
                }
            for (int32_t q = 0; q < e->pair_count[i]; q++) {
                size_t j = (size_t)e->pairs[e->pair_start[i] + q].j;
                const double *Q = P + 36 * (e->pair_start[i] + (size_t)q);
                for (int a = 0; a < 6; a++)
                    for (int b = 0; b < 6; b++) {
                        size_t ra = a < 3 ? 3 * i + a : 3 * N + 3 * i + a - 3;
                        size_t cb = b < 3 ? 3 * j + b : 3 * N + 3 * j + b - 3;
                        A[ra * M + cb] += Q[6 * a + b];
                        nonzero += Q[6 * a + b] != 0;
                    }
            }
        }
        CHECK(nonzero > 100);
        double adiff = 0;
        for (size_t k = 0; k < (size_t)M * M; k++) adiff = fmax(adiff, fabs(A[k] - R[k]));
        CHECK(adiff <= 1e-12 * big);
        for (int trial = 0; trial < 3; trial++) {
            for (size_t k = 0; k < M; k++) u[k] = urand(&seed) - 0.5;
            sf_engine_eval(e, SF_EFFECT_RESISTIVE, u, u + 3 * N, 0, Ru, Ru + 3 * N, NULL);
            double dmax = 0, scale = 0;
            for (size_t a = 0; a < M; a++) {
                double t = 0, ts = 0;
                for (size_t b = 0; b < M; b++) {
                    t += A[a * M + b] * u[b];
                    ts += fabs(A[a * M + b] * u[b]);
                }
                dmax = fmax(dmax, fabs(t + Ru[a]));
                scale = fmax(scale, ts);
            }
            CHECK(dmax <= 1e-13 * scale);
        }
        free(P);
        free(A);
    }
    /* positive definite, and the CG solution equals the dense solve */
    static double rhs[M], uinf[M], F[M];
    memset(uinf, 0, sizeof uinf);
    for (size_t i = 0; i < N; i++) {
        uinf[3 * i] = sf_engine_u_inf(e, i);
        uinf[3 * N + 3 * i + 2] = sf_engine_omega_inf_z(e, i);
    }
    sf_engine_eval(e, SF_EFFECT_ALL, uinf, uinf + 3 * N, 1, rhs, rhs + 3 * N, NULL);
    double bn = 0;
    for (size_t k = 0; k < M; k++) bn += rhs[k] * rhs[k];
    CHECK(bn > 0);
    CHECK(dense_solve(R, M, rhs) == 0);
    double err = 0, un = 0;
    for (size_t i = 0; i < 3 * N; i++) {
        double d1 = e->v[i] - (uinf[i] + rhs[i]), d2 = e->omega[i] - (uinf[3 * N + i] + rhs[3 * N + i]);
        err += d1 * d1 + d2 * d2;
        un += rhs[i] * rhs[i] + rhs[3 * N + i] * rhs[3 * N + i];
    }
    CHECK(sqrt(err) <= 1e-6 * sqrt(un)); /* cond(R) ~ 1e3-1e4 times tolerance 1e-10 */
    /* force balance computed independently: |F_total| <= tolerance |b'| */
    sf_engine_eval(e, SF_EFFECT_ALL, e->v, e->omega, 1, F, F + 3 * N, NULL);
    double fn = 0;
    for (size_t k = 0; k < M; k++) fn += F[k] * F[k];
    CHECK(sqrt(fn) <= 1.0001e-10 * sqrt(bn));
    const char *it = NULL;
    struct sf_frame fr;
    sf_frame_init(&fr);
    sf_frame_copy(&fr, &s.frame);
    CHECK(sf_engine_to_frame(e, &fr) == SF_OK);
    CHECK((it = sf_frame_meta_get(&fr, "sf.run.solver_iterations")) && atol(it) > 3);
    CHECK((it = sf_frame_meta_get(&fr, "sf.run.solver_residual")) && strtod(it, NULL) <= 1e-10);
    sf_frame_free(&fr);
    free(R);
    sys_close(&s);
}

/* jacobi, block and ic reach the same balance; block needs fewer iterations
 * than jacobi, ic (on the assembled matrix) fewer than block */
static void test_preconditioners(void)
{
    static const char *names[3] = {"jacobi", "block", "ic"};
    enum { S = 5, N = S * S * S };
    double spacing = 2.22, L = S * spacing, box[3] = {L, L, L};
    static double r[N], x[3 * N];
    lattice(S, spacing, 3, r, x);
    long its[3];
    static double v[3][3 * N], w[3][3 * N];
    for (int k = 0; k < 3; k++) {
        char scene[512];
        snprintf(scene, sizeof scene, DENSE, names[k], "off");
        struct sys s;
        CHECK(sys_open(&s, scene, N, box, r, x, NULL, 0, 0) == 0);
        struct sf_frame fr;
        sf_frame_init(&fr);
        sf_frame_copy(&fr, &s.frame);
        CHECK(sf_engine_to_frame(s.e, &fr) == SF_OK);
        its[k] = atol(sf_frame_meta_get(&fr, "sf.run.solver_iterations"));
        CHECK(!strcmp(sf_frame_meta_get(&fr, "sf.run.matrix"), "assembled"));
        CHECK(!strcmp(sf_frame_meta_get(&fr, "sf.run.preconditioner"), names[k]));
        if (k == 2) CHECK(!strcmp(sf_frame_meta_get(&fr, "sf.run.ic_failures"), "0"));
        memcpy(v[k], s.e->v, sizeof v[k]);
        memcpy(w[k], s.e->omega, sizeof w[k]);
        sf_frame_free(&fr);
        sys_close(&s);
    }
    for (int k = 0; k < 3; k += 2) {
        double d = 0, m = 0, dw = 0, mw = 0;
        for (size_t q = 0; q < 3 * N; q++) {
            d = fmax(d, fabs(v[k][q] - v[1][q]));
            m = fmax(m, fabs(v[1][q]));
            dw = fmax(dw, fabs(w[k][q] - w[1][q]));
            mw = fmax(mw, fabs(w[1][q]));
        }
        CHECK(d <= 1e-6 * m);
        CHECK(dw <= 1e-6 * mw);
    }
    CHECK(its[1] < its[0]);
    CHECK(its[2] < its[1]);
    fprintf(stderr, "iterations: jacobi %ld, block %ld, ic %ld\n", its[0], its[1], its[2]);
}

/* A squeezed pair in shear, in the bulk and straddling the Lees–Edwards boundary. */
static void test_lees_edwards_pair(void)
{
    const char *scene = "flow shear\n  shear_rate 0.2\nintegrator overdamped\n  tolerance 1e-12\neffect contact\n"
                        "effect lubrication\neffect lubrication_tangential\neffect drag\n";
    double r[2] = {1, 1.4}, fext[6] = {0.3, 0.6, 0, -0.3, -0.6, 0};
    double xb[6] = {9, 9, 10, 9.5, 11.41, 10}, xs[6] = {9, 19.2, 10, 9.5, 21.61 - 20, 10};
    double rel[2][3];
    threads(1);
    for (int k = 0; k < 2; k++) {
        struct sys s;
        CHECK(sys_create(&s, scene, 2, BOX, r, k ? xs : xb, NULL, 0, 0) == 0);
        s.e->external_force = fext;
        CHECK(sf_engine_start(s.e, &s.frame) == SF_OK);
        for (int q = 0; q < 60; q++) CHECK(sf_engine_step(s.e) == SF_OK);
        CHECK(s.e->n_builds >= 1);
        const double *x0 = s.e->x + 3 * sys_index(&s, 0), *x1 = s.e->x + 3 * sys_index(&s, 1);
        double d[3] = {x1[0] - x0[0], x1[1] - x0[1], x1[2] - x0[2]};
        if (d[1] < -10) { d[1] += 20; d[0] += s.e->le_offset; }
        if (d[1] > 10) { d[1] -= 20; d[0] -= s.e->le_offset; }
        d[0] -= 20 * round(d[0] / 20);
        memcpy(rel[k], d, sizeof d);
        /* relative slip velocity u_j - u_i - gamma dy: frame independent */
        sys_close(&s);
    }
    threads(2);
    for (int d = 0; d < 3; d++) CHECK_CLOSE(rel[1][d], rel[0][d], 0, 1e-9);
    CHECK(fabs(rel[0][1] - 2.41) > 1e-3); /* the pair did move */
}

/* 2N steps == N + checkpoint + N, bit for bit; and thread count independence */
static void run_dense(const char *method, const char *warm, int steps, int nthreads, int restart_at, struct sys *out)
{
    enum { S = 4, N = S * S * S };
    double spacing = 2.25, L = S * spacing, box[3] = {L, L, L};
    static double r[N], x[3 * N];
    lattice(S, spacing, 9, r, x);
    char scene[512];
    snprintf(scene, sizeof scene,
             "flow shear\n  shear_rate 0.05\nintegrator overdamped\n  method %s\n  warm_start %s\n  disp_max 0.002\n"
             "effect contact\n  stiffness 1e4\neffect lubrication\neffect lubrication_tangential\neffect drag\n",
             method, warm);
    threads(nthreads);
    CHECK(sys_open(out, scene, N, box, r, x, NULL, 0, 0) == 0);
    for (int k = 0; k < steps; k++) {
        if (k == restart_at) {
            struct sf_frame fr;
            out->e->want_stress = 1;
            CHECK(sys_checkpoint(out, &fr) == 0);
            /* the linear warm start's history travels in the checkpoint */
            CHECK((sf_frame_f64(&fr, "overdamped_previous_velocity", 3) != NULL) == !strcmp(warm, "linear"));
            CHECK(sys_restart(out, &fr) == 0);
        }
        CHECK(sf_engine_step(out->e) == SF_OK);
    }
}

static void test_restart(const char *method, const char *warm)
{
    struct sys a, b, c;
    run_dense(method, warm, 30, 2, -1, &a);
    run_dense(method, warm, 30, 2, 15, &b);
    run_dense(method, warm, 30, 1, -1, &c);
    size_t n3 = 3 * a.e->n;
    CHECK(a.e->step == 30 && b.e->step == 30);
    CHECK(a.e->time == b.e->time && a.e->time == c.e->time);
    CHECK(a.e->le_offset == b.e->le_offset && a.e->le_offset == c.e->le_offset);
    CHECK(memcmp(a.e->x, b.e->x, n3 * sizeof(double)) == 0);
    CHECK(memcmp(a.e->v, b.e->v, n3 * sizeof(double)) == 0);
    CHECK(memcmp(a.e->omega, b.e->omega, n3 * sizeof(double)) == 0);
    CHECK(memcmp(a.e->x, c.e->x, n3 * sizeof(double)) == 0);
    CHECK(memcmp(a.e->v, c.e->v, n3 * sizeof(double)) == 0);
    CHECK(a.e->max_overlap > 0);
    CHECK(a.e->dt < 0.1); /* adaptive, set by disp_max */
    sys_close(&a);
    sys_close(&b);
    sys_close(&c);
    threads(2);
}

/* The cells ordering with slabs (ic_domains): the slabs' IC(0) rows run in
 * parallel, so check that 1 and 2 threads give bitwise the same trajectory,
 * that a restart continues bit for bit, and that the solve agrees with the
 * particles' own order (ordering index, sequential IC(0)) to the tolerance. */
static void run_slabs(const char *ordering, int w6, int steps, int nthreads, int restart_at, double tol, struct sys *out)
{
    enum { S = 8, N = S * S * S };
    double spacing = 2.25, L = S * spacing, box[3] = {L, L, L};
    static double r[N], x[3 * N];
    lattice(S, spacing, 5, r, x);
    char scene[512];
    snprintf(scene, sizeof scene,
             "flow shear\n  shear_rate 0.05\nintegrator overdamped\n  ordering %s\n  ic_domains 4\n  tolerance %g\n"
             "  disp_max 0.002\neffect contact\n  stiffness 1e4\neffect lubrication\n%seffect drag\n",
             ordering, tol, w6 ? "effect lubrication_tangential\n" : "");
    threads(nthreads);
    CHECK(sys_open(out, scene, N, box, r, x, NULL, 0, 0) == 0);
    for (int k = 0; k < steps; k++) {
        if (k == restart_at) {
            struct sf_frame fr;
            out->e->want_stress = 1;
            CHECK(sys_checkpoint(out, &fr) == 0);
            CHECK(sys_restart(out, &fr) == 0);
        }
        CHECK(sf_engine_step(out->e) == SF_OK);
    }
}

static void test_slabs(int w6)
{
    struct sys a, b, c, d;
    run_slabs("cells", w6, 12, 2, -1, 1e-3, &a);
    run_slabs("cells", w6, 12, 1, -1, 1e-3, &b);
    run_slabs("cells", w6, 12, 2, 6, 1e-3, &c);
    const size_t n3 = 3 * a.e->n;
    CHECK(a.e->time == b.e->time && a.e->time == c.e->time);
    CHECK(memcmp(a.e->x, b.e->x, n3 * sizeof(double)) == 0);
    CHECK(memcmp(a.e->v, b.e->v, n3 * sizeof(double)) == 0);
    CHECK(memcmp(a.e->x, c.e->x, n3 * sizeof(double)) == 0);
    CHECK(memcmp(a.e->v, c.e->v, n3 * sizeof(double)) == 0);
    if (w6) {
        CHECK(memcmp(a.e->omega, b.e->omega, n3 * sizeof(double)) == 0);
        CHECK(memcmp(a.e->omega, c.e->omega, n3 * sizeof(double)) == 0);
    }
    /* the metadata say how it was solved: 4 slabs and a separator */
    struct sf_frame fr;
    sf_frame_init(&fr);
    sf_frame_copy(&fr, &a.frame);
    CHECK(sf_engine_to_frame(a.e, &fr) == SF_OK);
    CHECK(!strcmp(sf_frame_meta_get(&fr, "sf.run.ordering"), "cells"));
    CHECK(!strcmp(sf_frame_meta_get(&fr, "sf.run.ic_domains"), "4"));
    long sep = atol(sf_frame_meta_get(&fr, "sf.run.ic_separator"));
    CHECK(sep > 0 && sep < (long)a.e->n);
    sf_frame_free(&fr);
    sys_close(&a);
    sys_close(&b);
    sys_close(&c);
    /* the same system solved tightly in both orders: the same velocities */
    run_slabs("cells", w6, 1, 2, -1, 1e-11, &a);
    run_slabs("index", w6, 1, 2, -1, 1e-11, &d);
    double dv = 0, mv = 0;
    for (size_t k = 0; k < n3; k++) {
        dv = fmax(dv, fabs(a.e->v[k] - d.e->v[k]));
        mv = fmax(mv, fabs(a.e->v[k]));
    }
    CHECK(dv <= 1e-8 * mv);
    CHECK(mv > 0);
    sys_close(&a);
    sys_close(&d);
    threads(2);
}

/* Implicit contact on a pair that only contact and drag act on, along x: the
 * linearised solve is exact for it (n stays fixed), so the overlap follows
 * the closed forms delta_n = delta_0 g^n, g = 1 - z/t (euler) and
 * 1 - z/t + z^2/(2 t^2) (heun), t = 1 + theta z, z = dt k (1/c_1 + 1/c_2),
 * c_i = 6 pi a_i, also at dt 2-10x above the explicit stability limit; and a
 * frame's velocities are the explicit ones, k delta / c_i. */
static void test_implicit_pair(const char *method, double theta)
{
    char scene[512];
    snprintf(scene, sizeof scene,
             "flow rest\nintegrator overdamped\n  method %s\n  contact_implicit on\n  implicit_theta %g\n  tolerance 1e-13\n"
             "effect contact\n  stiffness 1e4\neffect drag\n", method, theta);
    const double k = 1e4, d0 = 0.1, c1 = 6 * M_PI * 1.0, c2 = 6 * M_PI * 1.2;
    double r[2] = {1, 1.2}, x[6] = {8, 10, 10, 8 + 2.2 - d0, 10, 10};
    const double limit = 0.5 * c1 / k; /* the explicit bound (drag only) */
    /* 10x the limit; 2x for theta 1/2, whose g < 0 beyond z = 2 would part the pair */
    const double dt = (theta < 1 ? 2 : 10) * limit, z = dt * k * (1 / c1 + 1 / c2);
    const double tz = 1 + theta * z; /* U = -lambda x / (1 + theta z) */
    const double g = !strcmp(method, "euler") ? 1 - z / tz : 1 - z / tz + 0.5 * z * z / (tz * tz);
    threads(1);
    struct sys s;
    CHECK(sys_open(&s, scene, 2, BOX, r, x, NULL, 0, dt) == 0);
    double expect = d0;
    for (int q = 0; q < 6; q++) {
        s.e->want_stress = q == 3;
        CHECK(sf_engine_step(s.e) == SF_OK);
        expect *= g;
        const double delta = 2.2 - (s.e->x[3] - s.e->x[0]);
        CHECK_CLOSE(delta, expect, 1e-9, 1e-12); /* positions ~10: rounding 1e-15 x 10 */
        CHECK_CLOSE(s.e->x[1], 10, 0, 1e-12);
        if (q == 3) { /* the explicit solve of the frame */
            CHECK_CLOSE(s.e->v[0], -k * delta / c1, 1e-9, 1e-15);
            CHECK_CLOSE(s.e->v[3], k * delta / c2, 1e-9, 1e-15);
        }
    }
    CHECK(fabs(expect) < 0.5 * d0);
    sys_close(&s);
    /* explicit, the same dt is refused (above the stability limit) */
    char ex[512];
    snprintf(ex, sizeof ex, "flow rest\nintegrator overdamped\n  method %s\neffect contact\n  stiffness 1e4\neffect drag\n",
             method);
    memset(&s, 0, sizeof s);
    sys_frame(&s.frame, 2, BOX, r, x, NULL);
    CHECK(sf_scene_parse(ex, "t", &s.scene) == SF_OK);
    CHECK(sf_engine_create(&s.e, &s.scene, &s.frame, 0, dt) == SF_ERR_USAGE);
    sys_close(&s);
    threads(2);
}

/* Implicit contact in a dense sheared system with slabs: 1 and 2 threads and a
 * restart from a frame (explicit velocities, implicit ones in the checkpoint)
 * give bitwise the same trajectory, whichever steps compute frames. */
static void run_implicit(int nthreads, int restart_at, int frames_every, struct sys *out)
{
    enum { S = 8, N = S * S * S };
    double spacing = 2.2, L = S * spacing, box[3] = {L, L, L};
    static double r[N], x[3 * N];
    lattice(S, spacing, 7, r, x);
    const char *scene = "flow shear\n  shear_rate 0.05\nintegrator overdamped\n  contact_implicit on\n  ic_domains 4\n"
                        "  disp_max 0.02\neffect contact\n  stiffness 1e4\neffect lubrication\neffect lubrication_tangential\n"
                        "effect drag\n";
    threads(nthreads);
    CHECK(sys_open(out, scene, N, box, r, x, NULL, 0, 0) == 0);
    for (int k = 0; k < 12; k++) {
        if (k == restart_at) {
            struct sf_frame fr;
            CHECK(sys_checkpoint(out, &fr) == 0);
            CHECK(sf_frame_f64(&fr, "overdamped_implicit_velocity", 3) != NULL);
            CHECK(!strcmp(sf_frame_meta_get(&fr, "sf.run.contact_implicit"), "on"));
            CHECK(sys_restart(out, &fr) == 0);
        }
        out->e->want_stress = k + 1 == restart_at || (frames_every && k % frames_every == 0 && k < 11);
        CHECK(sf_engine_step(out->e) == SF_OK);
    }
}

static void test_implicit_restart(void)
{
    struct sys a, b, c;
    run_implicit(2, -1, 0, &a);
    run_implicit(1, -1, 3, &b);
    run_implicit(2, 6, 4, &c);
    const size_t n3 = 3 * a.e->n;
    CHECK(a.e->max_overlap > 0);
    CHECK(a.e->time == b.e->time && a.e->time == c.e->time);
    CHECK(memcmp(a.e->x, b.e->x, n3 * sizeof(double)) == 0);
    CHECK(memcmp(a.e->v, b.e->v, n3 * sizeof(double)) == 0);
    CHECK(memcmp(a.e->omega, b.e->omega, n3 * sizeof(double)) == 0);
    CHECK(memcmp(a.e->x, c.e->x, n3 * sizeof(double)) == 0);
    CHECK(memcmp(a.e->v, c.e->v, n3 * sizeof(double)) == 0);
    sys_close(&a);
    sys_close(&b);
    sys_close(&c);
    threads(2);
}

static void test_errors(void)
{
    enum { S = 4, N = S * S * S };
    double spacing = 2.23, L = S * spacing, box[3] = {L, L, L};
    static double r[N], x[3 * N];
    lattice(S, spacing, 11, r, x);
    struct sys s;
    memset(&s, 0, sizeof s);
    sys_frame(&s.frame, N, box, r, x, NULL);
    CHECK(sf_scene_parse("flow shear\n  shear_rate 0.05\nintegrator overdamped\n  max_iterations 1\n  tolerance "
                         "1e-10\neffect contact\neffect lubrication\neffect drag\n",
                         "t", &s.scene) == SF_OK);
    CHECK(sf_engine_create(&s.e, &s.scene, &s.frame, 0, 0) == SF_OK);
    CHECK(sf_engine_start(s.e, &s.frame) == SF_ERR_NUMERIC);
    CHECK(strstr(sf_err_message(), "did not converge") != NULL);
    CHECK(strstr(sf_err_message(), "after 1 iterations") != NULL);
    sys_close(&s);
    /* no drag: singular */
    memset(&s, 0, sizeof s);
    sys_frame(&s.frame, N, box, r, x, NULL);
    CHECK(sf_scene_parse("flow rest\nintegrator overdamped\neffect contact\neffect lubrication\n", "t", &s.scene) == SF_OK);
    CHECK(sf_engine_create(&s.e, &s.scene, &s.frame, 0, 0) == SF_ERR_USAGE);
    CHECK(strstr(sf_err_message(), "needs effect drag") != NULL);
    sys_close(&s);
    /* dt_max above 0.5 (c_d + 2 c(h_c)) / k = 0.472 */
    memset(&s, 0, sizeof s);
    sys_frame(&s.frame, N, box, r, x, NULL);
    CHECK(sf_scene_parse("flow rest\nintegrator overdamped\n  dt_max 1\neffect contact\neffect lubrication\neffect drag\n",
                         "t", &s.scene) == SF_OK);
    CHECK(sf_engine_create(&s.e, &s.scene, &s.frame, 0, 0) == SF_ERR_USAGE);
    CHECK(strstr(sf_err_message(), "stability limit 0.472") != NULL);
    sys_close(&s);
}

/* argument: run only the tests whose name contains it */
int main(int argc, char **argv)
{
    const char *only = argc > 1 ? argv[1] : "";
#define RUN(name, call) if (strstr(name, only)) { call; }
    RUN("squeeze heun", test_squeeze("heun"));
    RUN("squeeze euler", test_squeeze("euler"));
    RUN("single", test_single_sphere());
    RUN("timestep", test_timestep());
    RUN("matrix", test_matrix(0));
    RUN("matrix pump", test_matrix(1));
    RUN("preconditioners", test_preconditioners());
    RUN("lees-edwards", test_lees_edwards_pair());
    RUN("restart heun", test_restart("heun", "previous"));
    RUN("restart euler", test_restart("euler", "previous"));
    RUN("restart heun linear", test_restart("heun", "linear"));
    RUN("restart euler linear", test_restart("euler", "linear"));
    RUN("slabs", test_slabs(1));
    RUN("slabs squeeze", test_slabs(0));
    RUN("implicit pair euler", test_implicit_pair("euler", 1));
    RUN("implicit pair heun", test_implicit_pair("heun", 1));
    RUN("implicit pair euler trapezoidal", test_implicit_pair("euler", 0.5));
    RUN("implicit pair heun trapezoidal", test_implicit_pair("heun", 0.5));
    RUN("implicit restart", test_implicit_restart());
    RUN("errors", test_errors());
    CHECK_DONE();
}
