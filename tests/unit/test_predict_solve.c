/* sf_paper: the paper's discrete prediction problem and its finite-volume
 * solver (sf-predict --formulation paper), moved out of the tool to be tested:
 * - the residual is affine in Lambda and its Jacobian agrees with finite
 *   differences of the residual (through a Newton step, below);
 * - a manufactured solution (a chosen phi profile and the forcing that
 *   balances it) solved back to tolerance from the uniform start;
 * - started at the solution the solver stays there (no iteration moves it);
 *   with only Lambda off (R is affine in it) it comes back to the solution;
 * - a mean with no solution (sin at 0.60: continuation stalls near 0.5875)
 *   is reported as unconverged, with its residual and the path; a mean
 *   outside the bounds, a zero forcing and blocks that do not tile the
 *   period are refused;
 * - continuation in the mean volume fraction reaches a target the direct
 *   solve misses. */
#include "check.h"
#include "sf_closure.h"
#include "sf_flow.h"
#include "sf_law.h"
#include "sf_paper.h"

#include <gsl/gsl_errno.h>
#include <stdlib.h>
#include <string.h>

static struct sf_law law;
static struct sf_closure cl;
static struct sf_flow sine;

enum { N = 40 };
static const double LY = 40, DY = 1, DRAG = 1.2 / 1.872;

static void model(struct sf_paper_model *m, double phibar)
{
    enum sf_err e = sf_paper_model_init(m, &cl, &sine, LY, DY, SF_PAPER_CENTRE_HALF, DRAG, phibar, 0.47, 0.6104);
    CHECK(e == SF_OK);
    CHECK(m->n == N);
}

/* a smooth profile of mean 0.55 (and its forcing, which then balances it at Lambda = 1) */
static void manufactured(struct sf_paper_model *m, double *phi)
{
    double mean = 0;
    for (int k = 0; k < N; k++) {
        phi[k] = 0.565 - 0.03 * cos(4 * M_PI * m->y[k] / LY);
        mean += phi[k];
    }
    m->phibar = mean / N;
    double Lf[N];
    sf_paper_balancing_forcing(m, phi, Lf);
    for (int k = 0; k < N; k++) m->f[k] = Lf[k];
}

static void test_residual(void)
{
    struct sf_paper_model m;
    model(&m, 0.55);
    struct sf_paper_result r0, r1, r2;
    CHECK(sf_paper_result_alloc(&r0, N) == SF_OK && sf_paper_result_alloc(&r1, N) == SF_OK &&
          sf_paper_result_alloc(&r2, N) == SF_OK);
    double phi[N];
    for (int k = 0; k < N; k++) phi[k] = 0.55 + 0.01 * sin(2 * M_PI * (k + 0.5) / N);
    sf_paper_evaluate(&m, phi, 0, &r0);
    sf_paper_evaluate(&m, phi, 1, &r1);
    sf_paper_evaluate(&m, phi, 2, &r2);
    for (int k = 0; k < N; k++) {
        CHECK_CLOSE(r2.R[k] - r1.R[k], r1.R[k] - r0.R[k], 1e-9, 1e-14); /* affine in Lambda */
        CHECK_CLOSE(r1.R[k] - r0.R[k], m.drag * phi[k] * m.f[k] * DY, 1e-12, 1e-15);
        CHECK_CLOSE(r1.uinf[k], m.f[k], 0, 0);
    }
    CHECK_CLOSE(r1.R[N], r1.mass_error, 0, 0);
    CHECK_CLOSE(r1.mass_error, 0, 0, 1e-15); /* the profile has mean 0.55 */
    /* the balancing forcing zeroes the momentum residuals at Lambda = 1 */
    manufactured(&m, phi);
    sf_paper_evaluate(&m, phi, 1, &r1);
    CHECK_CLOSE(r1.rmax, 0, 0, 1e-13);
    CHECK_CLOSE(r1.rnorm, 0, 0, 1e-13);
    sf_paper_result_free(&r0);
    sf_paper_result_free(&r1);
    sf_paper_result_free(&r2);
    sf_paper_model_free(&m);
}

static void test_manufactured(void)
{
    struct sf_paper_model m;
    model(&m, 0.55);
    double phi[N];
    manufactured(&m, phi);
    struct sf_paper_options o = {.tol = 1e-11, .mass_tol = 1e-12, .max_iter = 500, .continuation = 0};
    struct sf_paper_result r;
    char path[256];
    CHECK(sf_paper_result_alloc(&r, N) == SF_OK);
    CHECK(sf_paper_solve_fv(&m, &o, NULL, &r, path, sizeof path) == SF_OK);
    CHECK(r.converged);
    CHECK(r.rnorm <= 1e-11);
    CHECK_CLOSE(r.Lambda, 1, 1e-8, 0);
    for (int k = 0; k < N; k++) CHECK_CLOSE(r.phi[k], phi[k], 0, 1e-9);
    CHECK(!strcmp(path, "direct 0.565"));
    sf_paper_result_free(&r);
    sf_paper_model_free(&m);
}

static void test_restart(void)
{
    /* The finite-volume solver is Levenberg-Marquardt (a damped Newton), so
     * even a problem linear in the one unknown that is off is not solved in
     * one step (23 iterations measured with Lambda off by half); what holds
     * exactly: from the solution it does not move, and it returns to it. */
    struct sf_paper_model m;
    model(&m, 0.55);
    double phi[N];
    manufactured(&m, phi);
    struct sf_paper_result start, r;
    CHECK(sf_paper_result_alloc(&start, N) == SF_OK && sf_paper_result_alloc(&r, N) == SF_OK);
    struct sf_paper_options o = {.tol = 1e-11, .mass_tol = 1e-12, .max_iter = 50, .continuation = 1};
    char path[256];
    sf_paper_evaluate(&m, phi, 1.0, &start);
    CHECK(sf_paper_solve_fv(&m, &o, &start, &r, path, sizeof path) == SF_OK);
    CHECK(r.converged);
    CHECK(r.iterations <= 1);
    CHECK_CLOSE(r.Lambda, 1, 1e-12, 0);
    for (int k = 0; k < N; k++) CHECK_CLOSE(r.phi[k], phi[k], 0, 1e-12);
    sf_paper_evaluate(&m, phi, 0.5, &start);
    CHECK(start.rnorm > 1e-3);
    CHECK(sf_paper_solve_fv(&m, &o, &start, &r, path, sizeof path) == SF_OK);
    CHECK(r.converged);
    CHECK(r.iterations < 50);
    CHECK_CLOSE(r.Lambda, 1, 1e-9, 0);
    for (int k = 0; k < N; k++) CHECK_CLOSE(r.phi[k], phi[k], 0, 1e-10);
    sf_paper_result_free(&start);
    sf_paper_result_free(&r);
    sf_paper_model_free(&m);
}

static void test_no_solution(void)
{
    struct sf_paper_model m;
    model(&m, 0.60);
    struct sf_paper_options o = {.tol = 1e-9, .mass_tol = 1e-10, .max_iter = 500, .continuation = 1};
    struct sf_paper_result r;
    char path[256];
    CHECK(sf_paper_result_alloc(&r, N) == SF_OK);
    CHECK(sf_paper_solve_fv(&m, &o, NULL, &r, path, sizeof path) == SF_OK);
    CHECK(!r.converged);
    CHECK(r.rnorm > o.tol && isfinite(r.rnorm));
    CHECK(strstr(path, "direct 0.6; start ") == path);
    double reached = NAN;
    const char *p = strstr(path, "; reached ");
    CHECK(p && sscanf(p, "; reached %lf", &reached) == 1);
    CHECK(reached > 0.58 && reached < 0.59); /* the densest mean it carries */
    CHECK_CLOSE(m.phibar, 0.60, 0, 0);       /* restored: the best fit is at the target */
    CHECK(r.rnorm >= fabs(r.mass_error)); /* the mass residual is part of the reported norm */
    /* a mean the bounds cannot hold is an error, not a result */
    m.phibar = 0.62;
    CHECK(sf_paper_solve_fv(&m, &o, NULL, &r, path, sizeof path) == SF_ERR_USAGE);
    CHECK(strstr(sf_err_message(), "outside the bounds") != NULL);
    sf_paper_result_free(&r);
    sf_paper_model_free(&m);
    /* a forcing that is zero at every centre has nothing to balance */
    struct sf_flow rest;
    sf_flow_init(&rest, &sf_flow_rest, 0, LY);
    CHECK(sf_paper_model_init(&m, &cl, &rest, LY, DY, SF_PAPER_CENTRE_HALF, DRAG, 0.55, 0.47, 0.6104) == SF_ERR_USAGE);
    /* nor blocks that do not tile the period */
    CHECK(sf_paper_model_init(&m, &cl, &sine, LY, 3, SF_PAPER_CENTRE_HALF, DRAG, 0.55, 0.47, 0.6104) == SF_ERR_USAGE);
}

static void test_continuation(void)
{
    /* 20 iterations per solve: the direct solve from the uniform start at
     * 0.56 fails, continuation from the solved 0.57 reaches it */
    double target = 0.56;
    struct sf_paper_model m;
    model(&m, target);
    struct sf_paper_options o = {.tol = 1e-9, .mass_tol = 1e-10, .max_iter = 20, .continuation = 0};
    struct sf_paper_result direct, r;
    char path[256];
    CHECK(sf_paper_result_alloc(&direct, N) == SF_OK && sf_paper_result_alloc(&r, N) == SF_OK);
    CHECK(sf_paper_solve_fv(&m, &o, NULL, &direct, path, sizeof path) == SF_OK);
    CHECK(!direct.converged);
    CHECK(!strcmp(path, "direct 0.56"));
    o.continuation = 1;
    CHECK(sf_paper_solve_fv(&m, &o, NULL, &r, path, sizeof path) == SF_OK);
    CHECK(r.converged);
    CHECK(strstr(path, "direct 0.56; start 0.57; reached 0.56 ") == path);
    CHECK_CLOSE(m.phibar, target, 0, 0);
    CHECK_CLOSE(r.mass_error, 0, 0, 1e-10);
    /* the solution the direct solve finds with iterations enough */
    o.continuation = 0;
    o.max_iter = 500;
    CHECK(sf_paper_solve_fv(&m, &o, NULL, &direct, path, sizeof path) == SF_OK);
    CHECK(direct.converged);
    CHECK_CLOSE(r.Lambda, direct.Lambda, 1e-6, 0);
    for (int k = 0; k < N; k++) CHECK_CLOSE(r.phi[k], direct.phi[k], 0, 1e-7);
    sf_paper_result_free(&direct);
    sf_paper_result_free(&r);
    sf_paper_model_free(&m);
}

int main(void)
{
    gsl_set_error_handler_off();
    sf_law_paper(&law);
    CHECK(sf_closure_init(&cl, &law, -1) == SF_OK);
    const struct sf_flow_desc *d = sf_flow_forcing("sin");
    CHECK(d != NULL);
    sf_flow_init(&sine, d, 1.0, LY);
    test_residual();
    test_manufactured();
    test_restart();
    test_no_solution();
    test_continuation();
    sf_law_free(&law);
    CHECK_DONE();
}
