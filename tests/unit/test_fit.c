/* sf_fit: recovery of the paper's constants from exact points (closed form,
 * SPEC §5.2), coverage and calibration of the reported sigmas on seeded noisy
 * data, refusal of degenerate data, and bootstrap robustness to an outlier. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "check.h"
#include "sf_fit.h"

/* paper constants */
static const double ALPHA = 4.1, PHI_J = 0.6555, BETA = 3.0, VARTHETA = 0.06, A = 1.44, B = 2.5, N1 = 2.0, N2 = 1.33,
                    EPS = -10.98, PHI_M = 0.618, ZETA = 0.0004, LAMBDA = 1.533, P = 0.8, Q = 1.2;

/* SPEC §5.2: J, mu, Theta from phi on a given branch (1: J > 1e-3, 2: J <= 1e-3) */
static void closed_form(double phi, int branch, double *J, double *mu, double *Theta)
{
    double g = ALPHA * (PHI_J - phi) * (PHI_J - phi), F = sf_fit_F2(phi, EPS, PHI_M, ZETA, LAMBDA);
    double c = branch == 1 ? BETA : VARTHETA, n = branch == 1 ? N1 : N2;
    double lJ = (log(c) - (A * Q / P - B) * log(g) + (A / P) * log(F)) / (A * (1 - Q) / P + B - n);
    *J = exp(lJ);
    *mu = *J / g;
    *Theta = pow(pow(*J, 1 - Q) * pow(g, Q) / F, 1 / P);
}

/* a point on relations (1) and (3) at arbitrary (phi, J); Theta from (3) */
static void on_13(double phi, double J, struct sf_fit_block *b)
{
    double g = ALPHA * (PHI_J - phi) * (PHI_J - phi), F = sf_fit_F2(phi, EPS, PHI_M, ZETA, LAMBDA);
    memset(b, 0, sizeof *b);
    b->phi = phi;
    b->J = J;
    b->mu = J / g;
    b->Theta = pow(J / (pow(b->mu, Q) * F), 1 / P);
}

/* a point on relation (2) at arbitrary (J, mu) */
static void on_2(double J, double mu, struct sf_fit_block *b)
{
    memset(b, 0, sizeof *b);
    b->phi = 0.6;
    b->J = J;
    b->mu = mu;
    double c = J > 1e-3 ? BETA : VARTHETA, n = J > 1e-3 ? N1 : N2;
    b->Theta = pow(c * pow(J, n) / pow(mu, B), 1 / A);
}

static void add_noise(gsl_rng *r, struct sf_fit_block *b, double rel)
{
    b->J *= exp(rel * gsl_ran_gaussian(r, 1.0));
    b->mu *= exp(rel * gsl_ran_gaussian(r, 1.0));
    b->Theta *= exp(rel * gsl_ran_gaussian(r, 1.0));
    b->J_err = rel * b->J;
    b->mu_err = rel * b->mu;
    b->Theta_err = rel * b->Theta;
}

static void test_closed_form_table(void)
{
    /* SPEC §5.2 reference rows (printed to 5 digits) */
    double J, mu, Th;
    closed_form(0.55, 1, &J, &mu, &Th);
    CHECK_CLOSE(J, 9.6801e-2, 1e-4, 0);
    CHECK_CLOSE(mu, 2.1213, 1e-4, 0);
    CHECK_CLOSE(Th, 2.2690e-2, 1e-4, 0);
    closed_form(0.64, 2, &J, &mu, &Th);
    CHECK_CLOSE(J, 2.3786e-4, 1e-4, 0);
    CHECK_CLOSE(mu, 0.2415, 2e-4, 0);
    CHECK_CLOSE(Th, 7.5166e-4, 1e-4, 0);
}

/* exact points on the closed-form curve (both branches, outside the gap)
 * recover every constant to 1e-6 */
static void test_exact_recovery(void)
{
    struct sf_fit_block b[40];
    size_t n = 0;
    for (int i = 0; i < 24; i++) {
        double phi = 0.48 + i * (0.608 - 0.48) / 23;
        closed_form(phi, 1, &b[n].J, &b[n].mu, &b[n].Theta);
        b[n].phi = phi;
        n++;
    }
    for (int i = 0; i < 12; i++) {
        double phi = 0.628 + i * (0.654 - 0.628) / 11;
        closed_form(phi, 2, &b[n].J, &b[n].mu, &b[n].Theta);
        b[n].phi = phi;
        n++;
    }
    for (size_t i = 0; i < n; i++) {
        b[i].J_err = 0.01 * b[i].J; b[i].mu_err = 0.01 * b[i].mu; b[i].Theta_err = 0.01 * b[i].Theta;
        b[i].phi_err = 0; b[i].group = 0; b[i].cluster = (long)i;
    }
    struct sf_fit_options o;
    sf_fit_options_default(&o);
    /* start away from the answer */
    o.start[SF_FIT_REL1][0] = 2.0; o.start[SF_FIT_REL1][1] = 0.7;
    o.start[SF_FIT_REL2][0] = 1.0; o.start[SF_FIT_REL2][1] = 1.0;
    o.start[SF_FIT_REL3][0] = -5; o.start[SF_FIT_REL3][1] = 0.6; o.start[SF_FIT_REL3][2] = 1e-3; o.start[SF_FIT_REL3][3] = 1;
    struct sf_fit_result r;
    CHECK(sf_fit_relation_fit(SF_FIT_REL1, b, n, &o, &r) == SF_OK);
    CHECK_CLOSE(r.value[0], ALPHA, 1e-6, 0);
    CHECK_CLOSE(r.value[1], PHI_J, 1e-6, 0);
    CHECK(r.score < 1e-9);
    CHECK(sf_fit_relation_fit(SF_FIT_REL2, b, n, &o, &r) == SF_OK);
    CHECK_CLOSE(r.value[0], BETA, 1e-6, 0);
    CHECK_CLOSE(r.value[1], VARTHETA, 1e-6, 0);
    CHECK(sf_fit_relation_fit(SF_FIT_REL3, b, n, &o, &r) == SF_OK);
    if (sf_fit_relation_fit(SF_FIT_REL3, b, n, &o, &r) != SF_OK) fprintf(stderr, "rel3: %s\n", sf_err_message());
    CHECK_CLOSE(r.value[0], EPS, 1e-6, 0);
    CHECK_CLOSE(r.value[1], PHI_M, 1e-6, 0);
    CHECK_CLOSE(r.value[2], ZETA, 1e-6, 0);
    CHECK_CLOSE(r.value[3], LAMBDA, 1e-6, 0);

    /* free exponents: off the one-parameter curve (2-d grid of points) */
    struct sf_fit_block g[64];
    size_t m = 0;
    for (int i = 0; i < 8; i++)
        for (int j = 0; j < 8; j++) {
            double J = pow(10, -4.5 + 4.0 * i / 7), mu = 0.1 * pow(20.0, j / 7.0);
            on_2(J, mu, &g[m]);
            g[m].J_err = g[m].J * 0.01; g[m].mu_err = g[m].mu * 0.01; g[m].Theta_err = g[m].Theta * 0.01;
            m++;
        }
    o.free_param[SF_FIT_REL2][2] = 1; /* a */
    o.free_param[SF_FIT_REL2][4] = 1; /* n1 */
    o.free_param[SF_FIT_REL2][5] = 1; /* n2 */
    o.start[SF_FIT_REL2][2] = 1.2; o.start[SF_FIT_REL2][4] = 1.7; o.start[SF_FIT_REL2][5] = 1.5;
    CHECK(sf_fit_relation_fit(SF_FIT_REL2, g, m, &o, &r) == SF_OK);
    CHECK_CLOSE(r.value[0], BETA, 1e-6, 0);
    CHECK_CLOSE(r.value[1], VARTHETA, 1e-6, 0);
    CHECK_CLOSE(r.value[2], A, 1e-6, 0);
    CHECK_CLOSE(r.value[4], N1, 1e-6, 0);
    CHECK_CLOSE(r.value[5], N2, 1e-6, 0);
    /* a, b, n1, n2 all free: a common scale is undetermined -> refused */
    o.free_param[SF_FIT_REL2][3] = 1;
    CHECK(sf_fit_relation_fit(SF_FIT_REL2, g, m, &o, &r) == SF_ERR_USAGE);
    CHECK(strstr(sf_err_message(), "cannot constrain") != NULL);
    o.free_param[SF_FIT_REL2][3] = 0;
    /* free switch: profiled to lie between the J values either side of 1e-3 */
    o.free_J_switch = 1;
    o.J_switch = 1e-2;
    CHECK(sf_fit_relation_fit(SF_FIT_REL2, g, m, &o, &r) == SF_OK);
    CHECK(r.J_switch_fitted);
    CHECK(r.J_switch > pow(10, -4.5 + 4.0 * 2 / 7) && r.J_switch < pow(10, -4.5 + 4.0 * 3 / 7));
    CHECK_CLOSE(r.value[0], BETA, 1e-6, 0);
    o.free_J_switch = 0;
    o.J_switch = 1e-3;

    /* free p, q on a 2-d (phi, J) grid on (1) and (3) */
    m = 0;
    for (int i = 0; i < 8; i++)
        for (int j = 0; j < 8; j++) {
            on_13(0.50 + 0.15 * i / 7, pow(10, -4.0 + 3.0 * j / 7), &g[m]);
            g[m].J_err = g[m].J * 0.01; g[m].mu_err = g[m].mu * 0.01; g[m].Theta_err = g[m].Theta * 0.01;
            m++;
        }
    o.free_param[SF_FIT_REL3][4] = o.free_param[SF_FIT_REL3][5] = 1;
    CHECK(sf_fit_relation_fit(SF_FIT_REL3, g, m, &o, &r) == SF_OK);
    CHECK_CLOSE(r.value[4], P, 1e-6, 0);
    CHECK_CLOSE(r.value[5], Q, 1e-6, 0);
    CHECK_CLOSE(r.value[2], ZETA, 1e-6, 0);

    /* homogeneous laws: exact power laws and forms with an offset */
    for (size_t i = 0; i < 30; i++) {
        double J = pow(10, -5 + 4.0 * (double)i / 29);
        memset(&g[i], 0, sizeof g[i]);
        g[i].J = J; g[i].mu = 0.11 + 2.0 * pow(J, 0.45); g[i].Theta = 0.7 * pow(J, 0.694);
        g[i].phi = 0.655 - 0.3 * pow(J, 0.42);
        g[i].J_err = 0.01 * J; g[i].mu_err = 0.01 * g[i].mu; g[i].Theta_err = 0.01 * g[i].Theta; g[i].phi_err = 1e-3;
    }
    CHECK(sf_fit_relation_fit(SF_FIT_THETA_POWER, g, 30, &o, &r) == SF_OK);
    CHECK_CLOSE(r.value[0], 0.7, 1e-6, 0);
    CHECK_CLOSE(r.value[1], 0.694, 1e-6, 0);
    CHECK(sf_fit_relation_fit(SF_FIT_MU_J, g, 30, &o, &r) == SF_OK);
    CHECK_CLOSE(r.value[0], 0.11, 1e-6, 0);
    CHECK_CLOSE(r.value[1], 2.0, 1e-6, 0);
    CHECK_CLOSE(r.value[2], 0.45, 1e-6, 0);
    CHECK(sf_fit_relation_fit(SF_FIT_PHI_POWER, g, 30, &o, &r) == SF_OK);
    CHECK_CLOSE(r.value[0], 0.655, 1e-6, 0);
    CHECK_CLOSE(r.value[1], 0.3, 1e-6, 0);
    CHECK_CLOSE(r.value[2], 0.42, 1e-6, 0);
    for (size_t i = 0; i < 30; i++) g[i].mu = 1.3 * pow(g[i].J, 0.4);
    CHECK(sf_fit_relation_fit(SF_FIT_MU_POWER, g, 30, &o, &r) == SF_OK);
    CHECK_CLOSE(r.value[0], 1.3, 1e-6, 0);
    CHECK_CLOSE(r.value[1], 0.4, 1e-6, 0);
}

/* noisy data: coverage of 2 sigma >= 90% and sigma within 1.5 of the spread */
static void test_coverage(enum sf_fit_relation rel, int reps, size_t n, double noise, int grid2)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 12345 + (unsigned long)rel);
    struct sf_fit_block *b = calloc(n, sizeof *b);
    struct sf_fit_options o;
    sf_fit_options_default(&o);
    int np = sf_fit_relation_n_params(rel);
    double truth[SF_FIT_MAX_PARAMS];
    memcpy(truth, o.start[rel], sizeof truth);
    int inside[SF_FIT_MAX_PARAMS] = {0}, ok = 0;
    double sum[SF_FIT_MAX_PARAMS] = {0}, sum2[SF_FIT_MAX_PARAMS] = {0}, sumsig[SF_FIT_MAX_PARAMS] = {0};
    for (int rep = 0; rep < reps; rep++) {
        for (size_t i = 0; i < n; i++) {
            if (grid2) { /* (J, mu) plane, for relation (2) */
                double J = pow(10, -4.5 + 4.0 * gsl_rng_uniform(rng)), mu = 0.1 * pow(20.0, gsl_rng_uniform(rng));
                on_2(J, mu, &b[i]);
            } else {
                double phi = 0.50 + 0.15 * gsl_rng_uniform(rng), J = pow(10, -4.0 + 3.0 * gsl_rng_uniform(rng));
                on_13(phi, J, &b[i]);
            }
            add_noise(rng, &b[i], noise);
            b[i].cluster = (long)i;
        }
        struct sf_fit_result r;
        if (sf_fit_relation_fit(rel, b, n, &o, &r) != SF_OK) {
            fprintf(stderr, "rep %d: %s\n", rep, sf_err_message());
            continue;
        }
        ok++;
        for (int k = 0; k < np; k++) {
            if (!r.is_free[k]) continue;
            inside[k] += fabs(r.value[k] - truth[k]) <= 2 * r.sigma[k];
            sum[k] += r.value[k];
            sum2[k] += r.value[k] * r.value[k];
            sumsig[k] += r.sigma[k];
        }
    }
    CHECK(ok == reps);
    for (int k = 0; k < np; k++) {
        if (!o.free_param[rel][k]) continue;
        double mean = sum[k] / ok, sd = sqrt((sum2[k] - ok * mean * mean) / (ok - 1)), sig = sumsig[k] / ok;
        fprintf(stderr, "relation %s %s: coverage %d/%d, spread %.4g, mean sigma %.4g, mean %.6g (truth %.6g)\n",
                sf_fit_relation_name(rel), sf_fit_param_name(rel, k), inside[k], ok, sd, sig, mean, truth[k]);
        CHECK(inside[k] >= 0.9 * ok);
        CHECK(sig < 1.5 * sd && sd < 1.5 * sig);
    }
    free(b);
    gsl_rng_free(rng);
}

/* homogeneous laws on noisy synthetic data: coverage and calibration as above;
 * truth holds the law's parameters; errors 3% on J, mu, Theta and 2e-3 on phi */
static void test_coverage_hom(enum sf_fit_relation rel, const double *truth, int reps, size_t n)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 999 + (unsigned long)rel);
    struct sf_fit_block *b = calloc(n, sizeof *b);
    struct sf_fit_options o;
    sf_fit_options_default(&o);
    int np = sf_fit_relation_n_params(rel), inside[SF_FIT_MAX_PARAMS] = {0}, ok = 0;
    double sum[SF_FIT_MAX_PARAMS] = {0}, sum2[SF_FIT_MAX_PARAMS] = {0}, sumsig[SF_FIT_MAX_PARAMS] = {0};
    const double rel_err = 0.03, phi_err = 2e-3;
    for (int rep = 0; rep < reps; rep++) {
        for (size_t i = 0; i < n; i++) {
            double J = pow(10, -5 + 4 * gsl_rng_uniform(rng));
            memset(&b[i], 0, sizeof b[i]);
            b[i].mu = rel == SF_FIT_MU_J ? truth[0] + truth[1] * pow(J, truth[2]) : truth[0] * pow(J, truth[1]);
            b[i].Theta = truth[0] * pow(J, truth[1]);
            b[i].phi = rel == SF_FIT_PHI_POWER ? truth[0] - truth[1] * pow(J, truth[2]) : 0.6;
            b[i].J = J * exp(rel_err * gsl_ran_gaussian(rng, 1.0));
            b[i].mu *= exp(rel_err * gsl_ran_gaussian(rng, 1.0));
            b[i].Theta *= exp(rel_err * gsl_ran_gaussian(rng, 1.0));
            b[i].phi += phi_err * gsl_ran_gaussian(rng, 1.0);
            b[i].J_err = rel_err * b[i].J;
            b[i].mu_err = rel_err * b[i].mu;
            b[i].Theta_err = rel_err * b[i].Theta;
            b[i].phi_err = phi_err;
        }
        struct sf_fit_result r;
        if (sf_fit_relation_fit(rel, b, n, &o, &r) != SF_OK) { fprintf(stderr, "rep %d: %s\n", rep, sf_err_message()); continue; }
        ok++;
        for (int k = 0; k < np; k++) {
            inside[k] += fabs(r.value[k] - truth[k]) <= 2 * r.sigma[k];
            sum[k] += r.value[k];
            sum2[k] += r.value[k] * r.value[k];
            sumsig[k] += r.sigma[k];
        }
    }
    CHECK(ok == reps);
    for (int k = 0; k < np; k++) {
        double mean = sum[k] / ok, sd = sqrt((sum2[k] - ok * mean * mean) / (ok - 1)), sig = sumsig[k] / ok;
        fprintf(stderr, "law %s %s: coverage %d/%d, spread %.4g, mean sigma %.4g, mean %.6g (truth %.6g)\n",
                sf_fit_relation_name(rel), sf_fit_param_name(rel, k), inside[k], ok, sd, sig, mean, truth[k]);
        CHECK(inside[k] >= 0.9 * ok);
        CHECK(sig < 1.5 * sd && sd < 1.5 * sig);
    }
    free(b);
    gsl_rng_free(rng);
}

static void test_degenerate(void)
{
    struct sf_fit_block b[20];
    struct sf_fit_options o;
    sf_fit_options_default(&o);
    for (int i = 0; i < 20; i++) {
        on_13(0.58, pow(10, -3 + 0.1 * i), &b[i]);
        b[i].J_err = 0.01 * b[i].J; b[i].mu_err = 0.01 * b[i].mu; b[i].Theta_err = 0.01 * b[i].Theta;
    }
    struct sf_fit_result r;
    CHECK(sf_fit_relation_fit(SF_FIT_REL1, b, 20, &o, &r) == SF_ERR_USAGE);
    CHECK(strstr(sf_err_message(), "same phi") != NULL);
    CHECK(sf_fit_relation_fit(SF_FIT_REL3, b, 20, &o, &r) == SF_ERR_USAGE);
    /* phi_J fixed: alpha alone is fine from one phi */
    o.free_param[SF_FIT_REL1][1] = 0;
    o.start[SF_FIT_REL1][0] = 3.0;
    CHECK(sf_fit_relation_fit(SF_FIT_REL1, b, 20, &o, &r) == SF_OK);
    if (r.value[0] != r.value[0] || fabs(r.value[0] - ALPHA) > 1e-6) fprintf(stderr, "alpha alone: %s\n", sf_err_message());
    CHECK_CLOSE(r.value[0], ALPHA, 1e-9, 0);
    /* relation (2) with every block above the switch cannot give vartheta */
    for (int i = 0; i < 20; i++) b[i].J = 0.01 + 0.001 * i;
    CHECK(sf_fit_relation_fit(SF_FIT_REL2, b, 20, &o, &r) == SF_ERR_USAGE);
    CHECK(strstr(sf_err_message(), "vartheta") != NULL);
    /* homogeneous law from one J */
    for (int i = 0; i < 20; i++) b[i].J = 0.01;
    CHECK(sf_fit_relation_fit(SF_FIT_MU_POWER, b, 20, &o, &r) == SF_ERR_USAGE);
    CHECK(sf_fit_relation_fit(SF_FIT_REL1, b, 0, &o, &r) == SF_ERR_USAGE);
}

/* bootstrap sigma matches the Jacobian sigma; one outlier moves the
 * bootstrap median by less than the bootstrap sigma */
static void test_bootstrap(void)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 777);
    enum { N = 120 };
    struct sf_fit_block b[N];
    for (int i = 0; i < N; i++) {
        on_13(0.50 + 0.15 * gsl_rng_uniform(rng), pow(10, -4.0 + 3.0 * gsl_rng_uniform(rng)), &b[i]);
        add_noise(rng, &b[i], 0.05);
        b[i].group = i % 3;
        b[i].cluster = i / 3;
    }
    struct sf_fit_options o;
    sf_fit_options_default(&o);
    struct sf_fit_result r;
    struct sf_fit_bootstrap bs, bs2, bs3;
    CHECK(sf_fit_relation_fit(SF_FIT_REL1, b, N, &o, &r) == SF_OK);
    CHECK(sf_fit_bootstrap_run(SF_FIT_REL1, b, N, &o, &r, 300, 42, &bs) == SF_OK);
    CHECK(bs.n_ok == 300 && bs.n_failed == 0 && bs.n_clusters == N);
    for (int k = 0; k < 2; k++) {
        fprintf(stderr, "bootstrap %s: median %.6g sd %.4g (jacobian %.6g +- %.4g)\n", sf_fit_param_name(SF_FIT_REL1, k),
                bs.median[k], bs.sd[k], r.value[k], r.sigma[k]);
        CHECK(bs.sd[k] < 1.5 * r.sigma[k] && r.sigma[k] < 1.5 * bs.sd[k]);
        CHECK(fabs(bs.median[k] - r.value[k]) < r.sigma[k]);
    }
    /* same seed, same answer */
    CHECK(sf_fit_bootstrap_run(SF_FIT_REL1, b, N, &o, &r, 300, 42, &bs3) == SF_OK);
    CHECK(bs3.median[0] == bs.median[0] && bs3.sd[1] == bs.sd[1]);
    /* an outlier: one block's mu off by a factor 1.3 (about 5 sigma) */
    b[17].mu *= 1.3;
    CHECK(sf_fit_relation_fit(SF_FIT_REL1, b, N, &o, &r) == SF_OK);
    CHECK(sf_fit_bootstrap_run(SF_FIT_REL1, b, N, &o, &r, 300, 42, &bs2) == SF_OK);
    for (int k = 0; k < 2; k++) {
        fprintf(stderr, "outlier %s: median %.6g -> %.6g (sd %.4g)\n", sf_fit_param_name(SF_FIT_REL1, k), bs.median[k],
                bs2.median[k], bs.sd[k]);
        CHECK(fabs(bs2.median[k] - bs.median[k]) < bs.sd[k]);
    }
    gsl_rng_free(rng);
}

/* the homogeneous laws are fitted to one row per table (group): the
 * bootstrap then resamples the rows across tables (pooled), so its sigma is
 * not 0 and within 3x of the Jacobian sigma (unit weights on relative noise
 * make the Jacobian one optimistic for mu_J: 2x here), and its covariance
 * carries the sigmas on its diagonal */
static void test_bootstrap_pooled(void)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 4242);
    enum { N = 40 };
    struct sf_fit_block b[N];
    memset(b, 0, sizeof b);
    for (int i = 0; i < N; i++) {
        double J = pow(10, -4.0 + 3.0 * (double)i / (N - 1));
        b[i].J = J;
        b[i].mu = (0.12 + 2.7 * pow(J, 0.41)) * (1 + 0.02 * gsl_ran_gaussian(rng, 1.0));
        b[i].phi = 0.657 - 0.37 * pow(J, 0.37) + 0.002 * gsl_ran_gaussian(rng, 1.0);
        b[i].Theta = 0.28 * pow(J, 0.745);
        b[i].J_err = 0.01 * J; b[i].mu_err = 0.02 * b[i].mu; b[i].phi_err = 0.002; b[i].Theta_err = 0.01 * b[i].Theta;
        b[i].group = i;
        b[i].cluster = 0;
    }
    struct sf_fit_options o;
    sf_fit_options_default(&o);
    o.unit_weights = 1;
    struct sf_fit_result r;
    struct sf_fit_bootstrap bs;
    static const enum sf_fit_relation rels[] = {SF_FIT_MU_J, SF_FIT_PHI_POWER};
    for (int q = 0; q < 2; q++) {
        CHECK(sf_fit_relation_fit(rels[q], b, N, &o, &r) == SF_OK);
        CHECK(sf_fit_bootstrap_run(rels[q], b, N, &o, &r, 400, 7, &bs) == SF_OK);
        CHECK(bs.pooled == 1 && bs.n_clusters == N && bs.n_ok > 350);
        for (int k = 0; k < sf_fit_relation_n_params(rels[q]); k++) {
            fprintf(stderr, "pooled %s %s: sd %.4g (jacobian %.4g)\n", sf_fit_relation_name(rels[q]),
                    sf_fit_param_name(rels[q], k), bs.sd[k], r.sigma[k]);
            CHECK(bs.sd[k] > r.sigma[k] / 3 && bs.sd[k] < 3 * r.sigma[k]);
            CHECK_CLOSE(bs.covariance[k][k], bs.sd[k] * bs.sd[k], 1e-9, 0);
        }
    }
    gsl_rng_free(rng);
}

int main(void)
{
    test_closed_form_table();
    test_exact_recovery();
    test_degenerate();
    test_coverage(SF_FIT_REL1, 60, 80, 0.05, 0);
    test_coverage(SF_FIT_REL2, 60, 80, 0.05, 1);
    test_coverage(SF_FIT_REL3, 60, 150, 0.02, 0);
    static const double mu_power[] = {1.3, 0.4}, theta_power[] = {0.7, 0.694}, mu_j[] = {0.11, 2.0, 0.45},
                        phi_power[] = {0.655, 0.3, 0.42};
    test_coverage_hom(SF_FIT_MU_POWER, mu_power, 60, 60);
    test_coverage_hom(SF_FIT_THETA_POWER, theta_power, 60, 60);
    test_coverage_hom(SF_FIT_MU_J, mu_j, 60, 80);
    test_coverage_hom(SF_FIT_PHI_POWER, phi_power, 60, 80);
    test_bootstrap();
    test_bootstrap_pooled();
    CHECK_DONE();
}
