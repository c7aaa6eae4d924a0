/* The closure fit and the closure's error (sf_fit, SPEC §5.2, §5.5): exact
 * blocks generated through the closure of a known law are recovered to 1e-6
 * from the paper's constants; seeded noisy blocks give coverage within the
 * quoted sigmas; a block above phi_J neither pins phi_J nor makes the fit
 * fail; the closure-error report matches a hand computation; bad input gets
 * clear errors; relation (1) in its sqrt form survives a block above phi_J. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "check.h"
#include "sf_closure.h"
#include "sf_err.h"
#include "sf_fit.h"

/* a known law, not the paper's (so a fit from the paper's start must move) */
static void truth_law(struct sf_law *law)
{
    sf_law_paper(law);
    law->value[SF_LAW_ALPHA] = 3.3;
    law->value[SF_LAW_PHI_J] = 0.664;
    law->value[SF_LAW_BETA] = 2.6;
    law->value[SF_LAW_VARTHETA] = 0.045;
    law->value[SF_LAW_EPSILON] = -9.0;
    law->value[SF_LAW_PHI_M] = 0.625;
    law->value[SF_LAW_LAMBDA] = 1.6;
}

/* n blocks on the closure of law at phi from lo to hi, relative errors rel */
static size_t closure_blocks(const struct sf_law *law, double lo, double hi, size_t n, double rel,
                             struct sf_fit_block *b)
{
    struct sf_closure c;
    CHECK(sf_closure_init(&c, law, -1) == SF_OK);
    for (size_t i = 0; i < n; i++) {
        struct sf_closure_point pt;
        double phi = lo + (hi - lo) * (double)i / (double)(n - 1);
        sf_closure_eval(&c, phi, &pt);
        memset(&b[i], 0, sizeof b[i]);
        b[i].phi = phi;
        b[i].J = pt.J;
        b[i].mu = pt.mu;
        b[i].Theta = pt.Theta;
        b[i].J_err = rel * pt.J;
        b[i].mu_err = rel * pt.mu;
        b[i].Theta_err = rel * pt.Theta;
        b[i].group = (int)(i % 3);
        b[i].cluster = (long)i;
    }
    return n;
}

static const int FREE[] = {SF_LAW_ALPHA, SF_LAW_PHI_J, SF_LAW_BETA, SF_LAW_VARTHETA,
                           SF_LAW_EPSILON, SF_LAW_PHI_M, SF_LAW_LAMBDA};
enum { N_FREE = sizeof FREE / sizeof *FREE };

static void test_defaults(void)
{
    struct sf_fit_closure_options o;
    sf_fit_closure_options_default(&o);
    int n = 0;
    for (int k = 0; k < SF_LAW_N_PARAMS; k++) n += o.free_param[k];
    CHECK(n == N_FREE);
    for (int i = 0; i < N_FREE; i++) CHECK(o.free_param[FREE[i]]);
    CHECK(!o.free_param[SF_LAW_ZETA] && !o.free_param[SF_LAW_N1] && !o.free_param[SF_LAW_J_SWITCH]);
    CHECK(o.start[SF_LAW_ALPHA] == 4.1 && o.start[SF_LAW_PHI_J] == 0.6555 && o.rel_floor == 0);
}

/* exact blocks on both branches and in the gap: every free constant back to 1e-6 */
static void test_exact(int continuous)
{
    struct sf_law truth;
    truth_law(&truth);
    truth.continuous = continuous;
    struct sf_fit_block b[30];
    size_t n = closure_blocks(&truth, 0.48, 0.655, 30, 0.01, b);
    struct sf_fit_closure_options o;
    sf_fit_closure_options_default(&o);
    o.continuous = continuous;
    struct sf_fit_closure_result r;
    enum sf_err e = sf_fit_closure_fit(b, n, &o, 0, NULL, &r);
    if (e) fprintf(stderr, "%s\n", sf_err_message());
    CHECK(e == SF_OK);
    for (int i = 0; i < N_FREE; i++) {
        int k = FREE[i];
        CHECK_CLOSE(r.value[k], truth.value[k], 1e-6, 0);
        CHECK(r.is_free[k] && r.sigma[k] > 0);
    }
    CHECK(r.value[SF_LAW_ZETA] == truth.value[SF_LAW_ZETA] && r.sigma[SF_LAW_ZETA] == 0);
    CHECK(r.chi2 < 1e-12);
    CHECK(r.dof == 3 * 30 - N_FREE && r.n_blocks == 30);
    CHECK(r.phi_min == 0.48 && r.phi_max == b[29].phi);
    /* the covariance is symmetric and its diagonal is sigma^2 */
    CHECK_CLOSE(r.covariance[SF_LAW_ALPHA][SF_LAW_PHI_J], r.covariance[SF_LAW_PHI_J][SF_LAW_ALPHA], 1e-12, 0);
    CHECK_CLOSE(r.covariance[SF_LAW_BETA][SF_LAW_BETA], r.sigma[SF_LAW_BETA] * r.sigma[SF_LAW_BETA], 1e-12, 0);
    /* its closure error is zero to rounding */
    struct sf_law fitted = truth;
    memcpy(fitted.value, r.value, sizeof fitted.value);
    struct sf_fit_closure_error ce;
    CHECK(sf_fit_closure_error_eval(&fitted, b, n, -1, &ce) == SF_OK);
    CHECK(ce.n == 30 && ce.rms[0] < 1e-9 && ce.rms[1] < 1e-9 && ce.rms[2] < 1e-9);
    /* an extra start at the truth gives the same answer and is chosen or tied */
    double start[1][SF_LAW_N_PARAMS];
    memcpy(start[0], truth.value, sizeof start[0]);
    struct sf_fit_closure_result r2;
    CHECK(sf_fit_closure_fit(b, n, &o, 1, (const double(*)[SF_LAW_N_PARAMS])start, &r2) == SF_OK);
    CHECK_CLOSE(r2.value[SF_LAW_PHI_J], truth.value[SF_LAW_PHI_J], 1e-9, 0);
}

/* seeded noise of 3% on J, mu, Theta with 3% errors: the quoted sigmas cover
 * the truth at the normal rate and match the spread of the estimates */
static void test_coverage(void)
{
    struct sf_law truth;
    truth_law(&truth);
    truth.continuous = 1; /* no gap: a smooth problem, as the linear theory assumes */
    enum { N = 24, REPS = 40 };
    struct sf_fit_block exact[N], b[N];
    closure_blocks(&truth, 0.48, 0.65, N, 0.03, exact);
    struct sf_fit_closure_options o;
    sf_fit_closure_options_default(&o);
    o.continuous = 1;
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 7);
    int inside1[N_FREE] = {0}, inside2[N_FREE] = {0}, ok = 0;
    double sum[N_FREE] = {0}, sum2[N_FREE] = {0}, sig[N_FREE] = {0};
    for (int rep = 0; rep < REPS; rep++) {
        memcpy(b, exact, sizeof b);
        for (int i = 0; i < N; i++) {
            b[i].J *= exp(0.03 * gsl_ran_gaussian(rng, 1.0));
            b[i].mu *= exp(0.03 * gsl_ran_gaussian(rng, 1.0));
            b[i].Theta *= exp(0.03 * gsl_ran_gaussian(rng, 1.0));
            b[i].J_err = 0.03 * b[i].J;
            b[i].mu_err = 0.03 * b[i].mu;
            b[i].Theta_err = 0.03 * b[i].Theta;
        }
        struct sf_fit_closure_result r;
        if (sf_fit_closure_fit(b, N, &o, 0, NULL, &r) != SF_OK) continue;
        ok++;
        for (int i = 0; i < N_FREE; i++) {
            int k = FREE[i];
            double d = fabs(r.value[k] - truth.value[k]);
            inside1[i] += d < r.sigma[k];
            inside2[i] += d < 2 * r.sigma[k];
            sum[i] += r.value[k];
            sum2[i] += r.value[k] * r.value[k];
            sig[i] += r.sigma[k];
        }
    }
    gsl_rng_free(rng);
    CHECK(ok == REPS);
    for (int i = 0; i < N_FREE; i++) {
        double mean = sum[i] / ok, sd = sqrt(fmax(sum2[i] / ok - mean * mean, 0) * ok / (ok - 1)), ms = sig[i] / ok;
        fprintf(stderr, "closure %s: 1-sigma %d/%d, 2-sigma %d/%d, spread %.4g, mean sigma %.4g\n",
                sf_law_param_name(FREE[i]), inside1[i], ok, inside2[i], ok, sd, ms);
        CHECK(inside1[i] >= 0.5 * ok);   /* 68% expected; 40 replicates */
        CHECK(inside2[i] >= 0.85 * ok);  /* 95% expected */
        CHECK(ms < 1.6 * sd && sd < 1.6 * ms);
    }
}

/* a block above phi_J: the fit succeeds, phi_J is not pinned to it, the
 * block only adds residual, and its closure error is finite and counted */
static void test_above_phi_J(void)
{
    struct sf_law truth;
    truth_law(&truth);
    struct sf_fit_block b[21];
    size_t n = closure_blocks(&truth, 0.48, 0.655, 20, 0.01, b);
    b[n] = b[n - 1];
    b[n].phi = 0.67; /* above phi_J = 0.664: a layered block */
    b[n].J *= 0.5;
    b[n].J_err = 0.01 * b[n].J;
    b[n].phi_err = 0.005; /* a block near a layer: its phi is uncertain */
    struct sf_fit_closure_options o;
    sf_fit_closure_options_default(&o);
    o.rel_floor = 0.05;
    struct sf_fit_closure_result clean, r;
    CHECK(sf_fit_closure_fit(b, n, &o, 0, NULL, &clean) == SF_OK);
    enum sf_err e = sf_fit_closure_fit(b, n + 1, &o, 0, NULL, &r);
    if (e) fprintf(stderr, "%s\n", sf_err_message());
    CHECK(e == SF_OK);
    fprintf(stderr, "above phi_J: closure phi_J %.6g (clean %.6g +- %.2g)\n", r.value[SF_LAW_PHI_J],
            clean.value[SF_LAW_PHI_J], clean.sigma[SF_LAW_PHI_J]);
    CHECK(isfinite(r.chi2) && r.chi2 > clean.chi2);
    CHECK(r.value[SF_LAW_PHI_J] < 0.67 - 1e-3);                      /* not pinned above the block */
    CHECK(fabs(r.value[SF_LAW_PHI_J] - truth.value[SF_LAW_PHI_J]) < 0.005);
    CHECK(r.phi_max == 0.67);
    struct sf_law fitted = truth;
    memcpy(fitted.value, r.value, sizeof fitted.value);
    struct sf_fit_closure_error ce;
    CHECK(sf_fit_closure_error_eval(&fitted, b, n + 1, -1, &ce) == SF_OK);
    CHECK(ce.n_clamped == 1 && ce.n == n + 1);
    for (int k = 0; k < 3; k++) CHECK(isfinite(ce.rms[k]) && isfinite(ce.max[k]));
    CHECK(ce.phi_max == 0.67);

    /* relation (1) in its sqrt form: the same block only adds residual */
    struct sf_fit_options fo;
    sf_fit_options_default(&fo);
    struct sf_fit_result r1, r1c;
    CHECK(sf_fit_relation_fit(SF_FIT_REL1, b, n, &fo, &r1c) == SF_OK);
    CHECK(sf_fit_relation_fit(SF_FIT_REL1, b, n + 1, &fo, &r1) == SF_OK);
    fprintf(stderr, "above phi_J: relation (1) phi_J %.6g (clean %.6g +- %.2g)\n", r1.value[1], r1c.value[1], r1c.sigma[1]);
    CHECK(r1.n_undefined == 1 && r1c.n_undefined == 0);
    CHECK(r1.chi2 > r1c.chi2 && r1.value[1] < 0.67 - 1e-3);
    CHECK_CLOSE(r1c.value[0], truth.value[SF_LAW_ALPHA], 1e-6, 0);
    CHECK_CLOSE(r1c.value[1], truth.value[SF_LAW_PHI_J], 1e-6, 0);
    CHECK(!strcmp(sf_fit_relation_space(SF_FIT_REL1), "sqrt"));

    /* with phi exact (no phi error) the block is a gross outlier: it pulls
     * phi_J up, but the fits still succeed, with an interior optimum rather
     * than phi_J pinned at the block's phi */
    b[n].phi_err = 0;
    CHECK(sf_fit_closure_fit(b, n + 1, &o, 0, NULL, &r) == SF_OK);
    CHECK(isfinite(r.chi2) && fabs(r.value[SF_LAW_PHI_J] - 0.67) > 1e-4 && r.sigma[SF_LAW_PHI_J] > 1e-6);
    CHECK(sf_fit_relation_fit(SF_FIT_REL1, b, n + 1, &fo, &r1) == SF_OK);
    CHECK(isfinite(r1.chi2) && fabs(r1.value[1] - 0.67) > 1e-4 && r1.sigma[1] > 1e-6);
}

/* SPEC §5.2 closed form, written out independently of sf_closure */
static void paper_state(double phi, int branch, double *J, double *mu, double *Theta)
{
    double g = 4.1 * (0.6555 - phi) * (0.6555 - phi), d = phi - 0.618;
    double F = -10.98 * (d + sqrt(d * d + 0.0004)) + 1.533 * phi;
    double Q = pow(g, 2.5 - 1.2 * 1.44 / 0.8) * pow(F, 1.44 / 0.8);
    double e = 1.44 * (1 - 1.2) / 0.8 + 2.5;
    *J = branch == 1 ? pow(3.0 * Q, 1 / (e - 2.0)) : pow(0.06 * Q, 1 / (e - 1.33));
    *mu = *J / g;
    *Theta = pow(pow(*J, 1 - 1.2) * pow(g, 1.2) / F, 1 / 0.8);
}

static void test_error_hand(void)
{
    struct sf_law law;
    sf_law_paper(&law);
    struct sf_fit_block b[3];
    memset(b, 0, sizeof b);
    double J, mu, Th;
    /* phi 0.55 (branch 1): J x 10^0.1, mu x 10^-0.2 */
    paper_state(0.55, 1, &J, &mu, &Th);
    b[0].phi = 0.55, b[0].J = J * pow(10, 0.1), b[0].mu = mu * pow(10, -0.2), b[0].Theta = Th, b[0].group = 0;
    /* phi 0.60 (branch 1): J x 10^-0.3, Theta x 10^0.05 */
    paper_state(0.60, 1, &J, &mu, &Th);
    b[1].phi = 0.60, b[1].J = J * pow(10, -0.3), b[1].mu = mu, b[1].Theta = Th * pow(10, 0.05), b[1].group = 1;
    /* phi 0.64 (branch 2): exact, group 1 */
    paper_state(0.64, 2, &J, &mu, &Th);
    b[2].phi = 0.64, b[2].J = J, b[2].mu = mu, b[2].Theta = Th, b[2].group = 1;
    struct sf_fit_closure_error ce;
    CHECK(sf_fit_closure_error_eval(&law, b, 3, -1, &ce) == SF_OK);
    CHECK(ce.n == 3 && ce.n_clamped == 0 && ce.n_gap == 0);
    CHECK_CLOSE(ce.rms[0], sqrt((0.01 + 0.09) / 3), 1e-9, 0);
    CHECK_CLOSE(ce.rms[1], sqrt(0.04 / 3), 1e-9, 0);
    CHECK_CLOSE(ce.rms[2], sqrt(0.0025 / 3), 1e-9, 0);
    CHECK_CLOSE(ce.mean[0], (0.1 - 0.3) / 3, 1e-9, 0);
    CHECK_CLOSE(ce.max[0], 0.3, 1e-9, 0);
    CHECK(ce.phi_at_max[0] == 0.60 && ce.phi_at_max[1] == 0.55 && ce.phi_at_max[2] == 0.60);
    CHECK_CLOSE(ce.max[1], 0.2, 1e-9, 0);
    CHECK(ce.phi_min == 0.55 && ce.phi_max == 0.64);
    /* per group */
    CHECK(sf_fit_closure_error_eval(&law, b, 3, 1, &ce) == SF_OK);
    CHECK(ce.n == 2);
    CHECK_CLOSE(ce.rms[0], sqrt(0.09 / 2), 1e-9, 0);
    CHECK_CLOSE(ce.rms[2], sqrt(0.0025 / 2), 1e-9, 0);
    CHECK(ce.rms[1] < 1e-12);
    CHECK(sf_fit_closure_error_eval(&law, b, 3, 5, &ce) == SF_OK);
    CHECK(ce.n == 0 && isnan(ce.rms[0]));
    /* a gap block (phi 0.62, J pinned at 1e-3) is counted as such */
    b[0].phi = 0.62;
    CHECK(sf_fit_closure_error_eval(&law, b, 1, -1, &ce) == SF_OK);
    CHECK(ce.n_gap == 1);
    /* a law without a closure is refused */
    law.value[SF_LAW_ALPHA] = -1;
    CHECK(sf_fit_closure_error_eval(&law, b, 3, -1, &ce) == SF_ERR_USAGE);
}

static void test_bad_input(void)
{
    struct sf_law truth;
    truth_law(&truth);
    struct sf_fit_block b[12];
    struct sf_fit_closure_options o;
    struct sf_fit_closure_result r;
    sf_fit_closure_options_default(&o);
    CHECK(sf_fit_closure_fit(b, 0, &o, 0, NULL, &r) == SF_ERR_USAGE);
    CHECK(strstr(sf_err_message(), "no usable blocks") != NULL);
    closure_blocks(&truth, 0.5, 0.6, 2, 0.01, b);
    CHECK(sf_fit_closure_fit(b, 2, &o, 0, NULL, &r) == SF_ERR_USAGE);
    CHECK(strstr(sf_err_message(), "cannot constrain 7 free parameters") != NULL);
    CHECK(strstr(sf_err_message(), "--fix") != NULL);
    o.rel_floor = -0.1;
    closure_blocks(&truth, 0.48, 0.6, 12, 0.01, b);
    CHECK(sf_fit_closure_fit(b, 12, &o, 0, NULL, &r) == SF_ERR_USAGE);
    CHECK(strstr(sf_err_message(), "floor") != NULL);
    /* no block on branch 2: vartheta cannot be fitted, and the message says what to do */
    o.rel_floor = 0;
    enum sf_err e = sf_fit_closure_fit(b, 12, &o, 0, NULL, &r);
    CHECK(e == SF_ERR_USAGE);
    CHECK(strstr(sf_err_message(), "'vartheta'") != NULL);
    CHECK(strstr(sf_err_message(), "--fix vartheta") != NULL);
    CHECK(strstr(sf_err_message(), "denser") != NULL);
    /* ... and with it fixed the fit goes through */
    o.free_param[SF_LAW_VARTHETA] = 0;
    e = sf_fit_closure_fit(b, 12, &o, 0, NULL, &r);
    if (e) fprintf(stderr, "%s\n", sf_err_message());
    CHECK(e == SF_OK);
    CHECK_CLOSE(r.value[SF_LAW_PHI_J], truth.value[SF_LAW_PHI_J], 1e-6, 0);
    /* a positive parameter started at a non-positive value */
    sf_fit_closure_options_default(&o);
    o.start[SF_LAW_BETA] = 0;
    CHECK(sf_fit_closure_fit(b, 12, &o, 0, NULL, &r) == SF_ERR_USAGE);
    CHECK(strstr(sf_err_message(), "beta") != NULL);
}

static void test_bootstrap(void)
{
    struct sf_law truth;
    truth_law(&truth);
    truth.continuous = 1;
    enum { N = 18 };
    struct sf_fit_block b[N];
    closure_blocks(&truth, 0.48, 0.65, N, 0.02, b);
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 3);
    for (int i = 0; i < N; i++) {
        b[i].J *= exp(0.02 * gsl_ran_gaussian(rng, 1.0));
        b[i].mu *= exp(0.02 * gsl_ran_gaussian(rng, 1.0));
        b[i].group = i; /* one block per group, as one row per homogeneous table */
        b[i].cluster = 0;
    }
    gsl_rng_free(rng);
    struct sf_fit_closure_options o;
    sf_fit_closure_options_default(&o);
    o.continuous = 1;
    struct sf_fit_closure_result r;
    CHECK(sf_fit_closure_fit(b, N, &o, 0, NULL, &r) == SF_OK);
    struct sf_fit_closure_bootstrap bs, bs2;
    CHECK(sf_fit_closure_bootstrap_run(b, N, &o, &r, 30, 5, &bs) == SF_OK);
    CHECK(bs.pooled == 1 && bs.n_clusters == N);
    CHECK(bs.n_ok + bs.n_failed == 30 && bs.n_ok >= 25);
    CHECK(bs.sd[SF_LAW_PHI_J] > 0 && bs.sd[SF_LAW_ZETA] == 0);
    CHECK_CLOSE(bs.covariance[SF_LAW_PHI_J][SF_LAW_PHI_J], bs.sd[SF_LAW_PHI_J] * bs.sd[SF_LAW_PHI_J], 1e-9, 0);
    CHECK(bs.p16[SF_LAW_PHI_J] <= bs.median[SF_LAW_PHI_J] && bs.median[SF_LAW_PHI_J] <= bs.p84[SF_LAW_PHI_J]);
    /* the bootstrap spread is of the size of the Jacobian sigma */
    CHECK(bs.sd[SF_LAW_PHI_J] < 4 * r.sigma[SF_LAW_PHI_J] && r.sigma[SF_LAW_PHI_J] < 4 * bs.sd[SF_LAW_PHI_J]);
    /* seeded: the same seed gives the same statistics */
    CHECK(sf_fit_closure_bootstrap_run(b, N, &o, &r, 30, 5, &bs2) == SF_OK);
    CHECK(bs2.median[SF_LAW_ALPHA] == bs.median[SF_LAW_ALPHA] && bs2.sd[SF_LAW_BETA] == bs.sd[SF_LAW_BETA]);
}

int main(void)
{
    test_defaults();
    test_exact(0);
    test_exact(1);
    test_above_phi_J();
    test_error_hand();
    test_bad_input();
    test_bootstrap();
    test_coverage();
    CHECK_DONE();
}
