/* sf_fit: weighted nonlinear least squares of the Bhowmik–Ness scaling
 * relations (SPEC §5.1) and of the homogeneous laws, on coarse-grained blocks.
 *
 * Every relation is written as lhs(block) = rhs(block; parameters). The
 * power-law relations (2), (3), mu(J) and Theta(J) are fitted in log
 * space, r = ln(lhs/rhs)/s, with the effective variance
 *   s^2 = sum_k (d ln(lhs/rhs)/d ln x_k)^2 (sigma_k/x_k)^2
 * over the block's measured quantities x_k (phi enters with its absolute
 * error). The two forms with an additive constant, mu = mu_J + c J^x and
 * phi = phi_J - c J^x, are fitted in linear space, r = (lhs - rhs)/sigma;
 * relation (1) as sqrt(J/mu) = sqrt(alpha) (phi_J - phi), also linear, so
 * that a block at or above a trial phi_J stays defined (it only adds
 * residual) instead of making ln(phi_J - phi) undefined.
 * Uses gsl_multifit_nlinear (trust region, central-difference Jacobian);
 * covariance (J^T J)^-1 from the Jacobian at the solution. */
#ifndef SF_FIT_H
#define SF_FIT_H

#include <stddef.h>
#include <stdint.h>
#include "sf_err.h"
#include "sf_law.h"

/* One coarse-grained block: phi, J, mu, Theta > 0 and their standard errors. */
struct sf_fit_block {
    double phi, J, mu, Theta;
    double phi_err, J_err, mu_err, Theta_err; /* absolute standard errors; phi_err may be 0 */
    int group;                                /* input group (file) index */
    long cluster;                             /* bootstrap unit within the group (realization or block) */
};

enum sf_fit_relation {
    SF_FIT_REL1 = 0,    /* J/mu = alpha (phi_J - phi)^2 */
    SF_FIT_REL2,        /* Theta^a mu^b = beta J^n1 (J > J_s), vartheta J^n2 (J <= J_s) */
    SF_FIT_REL3,        /* J/(Theta^p mu^q) = F2(phi) */
    SF_FIT_MU_POWER,    /* mu = c J^x (homogeneous) */
    SF_FIT_MU_J,        /* mu = mu_J + c J^x (homogeneous, linear space) */
    SF_FIT_PHI_POWER,   /* phi = phi_J - c J^x (homogeneous, linear space) */
    SF_FIT_THETA_POWER, /* Theta = c J^x (homogeneous) */
    SF_FIT_N_RELATIONS
};

#define SF_FIT_MAX_PARAMS 6

/* Short name of a relation ("1", "2", "3", "mu_power", "mu_J", "phi_power",
 * "Theta_power"), and a one-line description of the fitted form. */
const char *sf_fit_relation_name(enum sf_fit_relation rel);
const char *sf_fit_relation_formula(enum sf_fit_relation rel);
/* 1 when fitted in log space, 0 in linear space (relation (1): its sqrt
 * form). sf_fit_relation_space: "log", "linear" or "sqrt". */
int sf_fit_relation_log_space(enum sf_fit_relation rel);
const char *sf_fit_relation_space(enum sf_fit_relation rel);
/* Number of parameters of a relation and the name of each (relations 1-3:
 * the sf_law names; homogeneous laws: "c", "x", "mu_J", "phi_J"). */
int sf_fit_relation_n_params(enum sf_fit_relation rel);
const char *sf_fit_param_name(enum sf_fit_relation rel, int k);
/* The sf_law parameter of parameter k, or -1 (homogeneous laws). */
int sf_fit_param_law_index(enum sf_fit_relation rel, int k);

struct sf_fit_options {
    /* Starting (or fixed) values, per relation, indexed like sf_fit_param_name. */
    double start[SF_FIT_N_RELATIONS][SF_FIT_MAX_PARAMS];
    int free_param[SF_FIT_N_RELATIONS][SF_FIT_MAX_PARAMS]; /* 1 = fitted */
    double J_switch;         /* relation (2) switch [-] */
    int free_J_switch;       /* profile the switch over the data's J (not with continuous) */
    int continuous;          /* relation (2): rhs = max(beta J^n1, vartheta J^n2) */
    int unit_weights;        /* ignore the errors: s = 1, covariance scaled by chi2/dof */
    int scale_covariance;    /* multiply the covariance by chi2/dof */
    int max_iterations;
    double hom_floor;        /* homogeneous laws mu(J), Theta(J): relative error floor, in quadrature; 0 none */
    double phi_floor;        /* phi(J): absolute error floor of phi, in quadrature; 0 none */
};

/* Defaults: the paper's constants as starting values; alpha, phi_J, beta,
 * vartheta, epsilon, phi_m, zeta, lambda and all homogeneous-law
 * parameters free; a, b, n1, n2, J_s, p, q fixed at 1.44, 2.5, 2, 1.33,
 * 1e-3, 0.8, 1.2. */
void sf_fit_options_default(struct sf_fit_options *o);

struct sf_fit_result {
    enum sf_fit_relation relation;
    int n_params;
    double value[SF_FIT_MAX_PARAMS];
    double sigma[SF_FIT_MAX_PARAMS];   /* 0 for fixed parameters */
    double covariance[SF_FIT_MAX_PARAMS][SF_FIT_MAX_PARAMS];
    int is_free[SF_FIT_MAX_PARAMS];
    double J_switch;                   /* relation (2) */
    int J_switch_fitted;
    double chi2;                       /* sum of squared weighted residuals */
    size_t n_blocks;
    int dof;
    double score;                      /* weighted RMS of ln(lhs/rhs) over the blocks where it is defined */
    size_t n_undefined;                /* blocks where ln rhs is undefined (relation (1): phi >= phi_J) */
    double phi_min, phi_max;           /* the phi window of the blocks */
    size_t iterations;
};

/* Fit one relation to n blocks. SF_ERR_USAGE (with a message naming the
 * parameter) when the data cannot constrain a free parameter; SF_ERR_NUMERIC
 * when the solver fails. */
enum sf_err sf_fit_relation_fit(enum sf_fit_relation rel, const struct sf_fit_block *blocks, size_t n,
                                const struct sf_fit_options *o, struct sf_fit_result *res);

/* ln lhs, ln rhs and the log-space sigma s of one block under parameters
 * `value` (reported values, as in sf_fit_result). Returns 0 when rhs <= 0
 * or undefined (then *ln_rhs is NAN). */
int sf_fit_sides(enum sf_fit_relation rel, const double *value, double J_switch, int continuous,
                 const struct sf_fit_block *b, int unit_weights, double *ln_lhs, double *ln_rhs, double *s);

/* Collapse score: sqrt(sum w (ln lhs - ln rhs)^2 / sum w), w = 1/s^2, over the
 * blocks of `group` (or all when group < 0). *count gets the number used.
 * NAN when none. */
double sf_fit_score(enum sf_fit_relation rel, const double *value, double J_switch, int continuous,
                    const struct sf_fit_block *blocks, size_t n, int group, int unit_weights, size_t *count);

/* chi2 of a relation under parameters `value` with the fit's own residuals
 * (its space and weights); *count gets the blocks where it is defined. */
double sf_fit_relation_chi2(enum sf_fit_relation rel, const double *value, double J_switch, int continuous,
                            const struct sf_fit_block *blocks, size_t n, int unit_weights, size_t *count);

/* Bootstrap: resample clusters with replacement within each group, refit
 * from the full-data solution `base`, n_boot times (gsl mt19937, seed).
 * Outputs per parameter (and the switch as index n_params when fitted):
 * median, standard deviation, 16th and 84th percentiles. *n_failed counts
 * replicates whose fit failed (excluded from the statistics). */
struct sf_fit_bootstrap {
    int n_stats;
    double median[SF_FIT_MAX_PARAMS + 1], sd[SF_FIT_MAX_PARAMS + 1];
    double p16[SF_FIT_MAX_PARAMS + 1], p84[SF_FIT_MAX_PARAMS + 1];
    size_t n_ok, n_failed, n_clusters;
};
enum sf_err sf_fit_bootstrap_run(enum sf_fit_relation rel, const struct sf_fit_block *blocks, size_t n,
                                 const struct sf_fit_options *o, const struct sf_fit_result *base,
                                 size_t n_boot, uint64_t seed, struct sf_fit_bootstrap *out);

/* ---- the closure fit (SPEC §5.2, §5.5) ----
 *
 * The three relations make the local state a function of phi alone, the
 * closure phi -> (J_c, mu_c, Theta_c) of sf_closure. The closure fit chooses
 * the law's constants to minimise the closure's own error: for every block
 * the three residuals
 *   (ln x - ln x_c(phi)) / s_x,   s_x^2 = (x_err/x)^2 + (d ln x_c/dphi phi_err)^2 + floor^2,
 * x = J, mu, Theta (unit weights: s_x = 1). The relative floor keeps a few
 * ultra-precise blocks from dominating. Blocks at or above phi_J are
 * evaluated at the closure's clamp (sf_closure): finite residuals. */
struct sf_fit_closure_options {
    double start[SF_LAW_N_PARAMS];   /* starting (or fixed) values */
    int free_param[SF_LAW_N_PARAMS]; /* 1 = fitted */
    int continuous;                  /* relation (2) as max of both branches */
    double rel_floor;                /* relative error floor, >= 0 [-] */
    int unit_weights;
    int scale_covariance;            /* multiply the covariance by chi2/dof */
    int max_iterations;
};

/* Paper's constants as start; alpha, phi_J, beta, vartheta, epsilon, phi_m
 * and lambda free; zeta, the exponents and J_switch fixed; floor 0. */
void sf_fit_closure_options_default(struct sf_fit_closure_options *o);

struct sf_fit_closure_result {
    double value[SF_LAW_N_PARAMS];
    double sigma[SF_LAW_N_PARAMS];                        /* 0 for fixed parameters */
    double covariance[SF_LAW_N_PARAMS][SF_LAW_N_PARAMS];
    int is_free[SF_LAW_N_PARAMS];
    int n_free;
    double chi2;
    int dof;                       /* 3 n_blocks - n_free */
    size_t n_blocks, iterations;
    int start;                     /* which start gave the solution (0 = options' start) */
    double phi_min, phi_max;       /* phi window of the blocks */
};

/* Fit from o->start and from each of the n_extra extra starts (full law
 * vectors; only their free entries are used); the smallest chi2 wins.
 * SF_ERR_USAGE with a message naming the parameter (and what to do) when the
 * data cannot constrain a free one; SF_ERR_NUMERIC when no start converges. */
enum sf_err sf_fit_closure_fit(const struct sf_fit_block *blocks, size_t n, const struct sf_fit_closure_options *o,
                               size_t n_extra, const double (*extra)[SF_LAW_N_PARAMS],
                               struct sf_fit_closure_result *res);

/* Closure bootstrap (as sf_fit_bootstrap_run): statistics for every law
 * parameter, index as enum sf_law_param. When every group holds a single
 * unit (e.g. one row per homogeneous table) the units are resampled across
 * groups instead (*pooled = 1). */
struct sf_fit_closure_bootstrap {
    double median[SF_LAW_N_PARAMS], sd[SF_LAW_N_PARAMS], p16[SF_LAW_N_PARAMS], p84[SF_LAW_N_PARAMS];
    double covariance[SF_LAW_N_PARAMS][SF_LAW_N_PARAMS];
    size_t n_ok, n_failed, n_clusters;
    int pooled;
};
enum sf_err sf_fit_closure_bootstrap_run(const struct sf_fit_block *blocks, size_t n,
                                         const struct sf_fit_closure_options *o, const struct sf_fit_closure_result *base,
                                         size_t n_boot, uint64_t seed, struct sf_fit_closure_bootstrap *out);

/* The closure's error on blocks (of `group`, or all when group < 0):
 * d = log10 x - log10 x_c(phi) for x = J, mu, Theta (index 0, 1, 2),
 * unweighted rms, mean and max |d| (with the phi of the max), the phi
 * window, and how many blocks the closure evaluated at its clamp (phi at or
 * above phi_J - 1e-4, or F2 <= 0) or in the gap. Every block counts: the
 * clamp keeps the error finite. SF_ERR_USAGE when the law has no closure. */
struct sf_fit_closure_error {
    size_t n, n_clamped, n_gap;
    double rms[3], mean[3], max[3], phi_at_max[3];
    double phi_min, phi_max;
};
enum sf_err sf_fit_closure_error_eval(const struct sf_law *law, const struct sf_fit_block *blocks, size_t n, int group,
                                      struct sf_fit_closure_error *out);

/* F2(phi) = eps[(phi - phi_m) + sqrt((phi - phi_m)^2 + zeta)] + lambda phi */
double sf_fit_F2(double phi, double epsilon, double phi_m, double zeta, double lambda);

#endif
