#include "sf_fit.h"
#include "sf_closure.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <gsl/gsl_vector.h>

/* ---- relation tables ---- */

static const struct relation_info {
    const char *name, *formula, *space;
    int log_space, n_params;
    const char *params[SF_FIT_MAX_PARAMS];
    int law[SF_FIT_MAX_PARAMS];
    int log_param[SF_FIT_MAX_PARAMS]; /* fitted as ln(value) */
} relations[SF_FIT_N_RELATIONS] = {
    {"1", "sqrt(J/mu) = sqrt(alpha) (phi_J - phi)", "sqrt", 0, 2, {"alpha", "phi_J"},
     {SF_LAW_ALPHA, SF_LAW_PHI_J}, {1, 0}},
    {"2", "a ln Theta + b ln mu = ln beta + n1 ln J (J > J_switch), ln vartheta + n2 ln J (J <= J_switch)", "log", 1, 6,
     {"beta", "vartheta", "a", "b", "n1", "n2"},
     {SF_LAW_BETA, SF_LAW_VARTHETA, SF_LAW_A, SF_LAW_B, SF_LAW_N1, SF_LAW_N2}, {1, 1, 0, 0, 0, 0}},
    {"3", "ln J - p ln Theta - q ln mu = ln F2(phi; epsilon, phi_m, zeta, lambda)", "log", 1, 6,
     {"epsilon", "phi_m", "zeta", "lambda", "p", "q"},
     {SF_LAW_EPSILON, SF_LAW_PHI_M, SF_LAW_ZETA, SF_LAW_LAMBDA, SF_LAW_P, SF_LAW_Q}, {0, 0, 0, 0, 0, 0}},
    {"mu_power", "ln mu = ln c + x ln J", "log", 1, 2, {"c", "x"}, {-1, -1}, {1, 0}},
    {"mu_J", "mu = mu_J + c J^x", "linear", 0, 3, {"mu_J", "c", "x"}, {-1, -1, -1}, {0, 0, 0}},
    {"phi_power", "phi = phi_J - c J^x", "linear", 0, 3, {"phi_J", "c", "x"}, {-1, -1, -1}, {0, 0, 0}},
    {"Theta_power", "ln Theta = ln c + x ln J", "log", 1, 2, {"c", "x"}, {-1, -1}, {1, 0}},
};

const char *sf_fit_relation_name(enum sf_fit_relation rel) { return relations[rel].name; }
const char *sf_fit_relation_formula(enum sf_fit_relation rel) { return relations[rel].formula; }
int sf_fit_relation_log_space(enum sf_fit_relation rel) { return relations[rel].log_space; }
const char *sf_fit_relation_space(enum sf_fit_relation rel) { return relations[rel].space; }
int sf_fit_relation_n_params(enum sf_fit_relation rel) { return relations[rel].n_params; }
const char *sf_fit_param_name(enum sf_fit_relation rel, int k) { return relations[rel].params[k]; }
int sf_fit_param_law_index(enum sf_fit_relation rel, int k) { return relations[rel].law[k]; }

void sf_fit_options_default(struct sf_fit_options *o)
{
    memset(o, 0, sizeof *o);
    static const double start[SF_FIT_N_RELATIONS][SF_FIT_MAX_PARAMS] = {
        {4.1, 0.6555}, {3.0, 0.06, 1.44, 2.5, 2.0, 1.33}, {-10.98, 0.618, 0.0004, 1.533, 0.8, 1.2},
        {1.0, 0.4}, {0.1, 1.0, 0.5}, {0.6555, 0.1, 0.5}, {1.0, 0.694}};
    static const int free_p[SF_FIT_N_RELATIONS][SF_FIT_MAX_PARAMS] = {
        {1, 1}, {1, 1, 0, 0, 0, 0}, {1, 1, 1, 1, 0, 0}, {1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1}};
    memcpy(o->start, start, sizeof start);
    memcpy(o->free_param, free_p, sizeof free_p);
    o->J_switch = 1e-3;
    o->max_iterations = 500;
}

double sf_fit_F2(double phi, double epsilon, double phi_m, double zeta, double lambda)
{
    double d = phi - phi_m;
    return epsilon * (d + sqrt(d * d + zeta)) + lambda * phi;
}

/* ---- the model: both sides of a relation for one block ---- */

static double sq(double x) { return x * x; }

/* Fills ln lhs, ln rhs, log-space sigma s; for the linear-space relations
 * also lhs, rhs, sigma in linear space. Returns MODEL_LOG when the log sides
 * are defined (rhs > 0), | MODEL_LINEAR when the linear residual is. */
enum { MODEL_LOG = 1, MODEL_LINEAR = 2 };

static int model(enum sf_fit_relation rel, const double *v, double J_switch, int continuous,
                 const struct sf_fit_block *b, int unit, double *ll, double *lr, double *s,
                 double *lin_lhs, double *lin_rhs, double *lin_sigma)
{
    double lJ = log(b->J), lmu = log(b->mu), lTh = log(b->Theta);
    double sJ = b->J_err / b->J, smu = b->mu_err / b->mu, sTh = b->Theta_err / b->Theta, sphi = b->phi_err;
    double s2 = 1.0;
    *lr = NAN;
    *ll = NAN;
    switch (rel) {
    case SF_FIT_REL1: {
        /* fitted as sqrt(J/mu) = sqrt(alpha) (phi_J - phi): defined for every
         * block, so a block at or above a trial phi_J only adds residual
         * (its rhs is <= 0) and cannot pin phi_J; to first order in the
         * residual the same weights as ln(J/mu) = ln alpha + 2 ln(phi_J - phi) */
        double g = v[1] - b->phi, y = sqrt(b->J / b->mu);
        if (!(v[0] > 0)) return 0;
        double sig = unit ? 0.5 * y : sqrt(sq(0.5 * y) * (sq(sJ) + sq(smu)) + v[0] * sq(sphi));
        if (!(sig > 0)) sig = 1e-15 * y;
        *ll = lJ - lmu;
        *lin_lhs = y;
        *lin_rhs = sqrt(v[0]) * g;
        *lin_sigma = sig;
        *s = unit ? 1.0 : sqrt(sq(sJ) + sq(smu) + (g > 0 ? sq(2.0 * sphi / g) : 0.0));
        if (!(*s > 0)) *s = 1e-15;
        int ok = isfinite(*lin_rhs) && isfinite(y) ? MODEL_LINEAR : 0;
        if (g > 0) {
            *lr = log(v[0]) + 2.0 * log(g);
            if (isfinite(*lr)) ok |= MODEL_LOG;
        }
        return ok;
    }
    case SF_FIT_REL2: {
        double a = v[2], bb = v[3], n1 = v[4], n2 = v[5];
        *ll = a * lTh + bb * lmu;
        if (!(v[0] > 0) || !(v[1] > 0)) return 0;
        double r1 = log(v[0]) + n1 * lJ, r2 = log(v[1]) + n2 * lJ, n;
        if (continuous) { *lr = r1 >= r2 ? r1 : r2; n = r1 >= r2 ? n1 : n2; }
        else if (b->J > J_switch) { *lr = r1; n = n1; }
        else { *lr = r2; n = n2; }
        s2 = sq(a * sTh) + sq(bb * smu) + sq(n * sJ);
        break;
    }
    case SF_FIT_REL3: {
        double p = v[4], q = v[5], d = b->phi - v[1];
        *ll = lJ - p * lTh - q * lmu;
        if (!(v[2] >= 0)) return 0;
        double F = sf_fit_F2(b->phi, v[0], v[1], v[2], v[3]);
        if (!(F > 0)) return 0;
        double root = sqrt(d * d + v[2]);
        double dF = root > 0 ? v[0] * (1.0 + d / root) + v[3] : v[0] + v[3];
        *lr = log(F);
        s2 = sq(sJ) + sq(p * sTh) + sq(q * smu) + sq(dF * sphi / F);
        break;
    }
    case SF_FIT_MU_POWER:
    case SF_FIT_THETA_POWER: {
        int mu = rel == SF_FIT_MU_POWER;
        *ll = mu ? lmu : lTh;
        if (!(v[0] > 0)) return 0;
        *lr = log(v[0]) + v[1] * lJ;
        s2 = sq(mu ? smu : sTh) + sq(v[1] * sJ);
        break;
    }
    case SF_FIT_MU_J:
    case SF_FIT_PHI_POWER: {
        int mu = rel == SF_FIT_MU_J;
        double y = mu ? b->mu : b->phi, cx = v[1] * exp(v[2] * lJ);
        double rhs = mu ? v[0] + cx : v[0] - cx;
        double sig = unit ? 1.0 : sqrt(sq(mu ? b->mu_err : b->phi_err) + sq(v[2] * cx * sJ));
        if (!(sig > 0)) sig = 1e-15 * fabs(y);
        *ll = log(y);
        *lin_lhs = y;
        *lin_rhs = rhs;
        *lin_sigma = sig;
        *s = sig / y;
        if (!(rhs > 0)) return 0;
        *lr = log(rhs);
        return isfinite(*lr) ? MODEL_LOG | MODEL_LINEAR : 0;
    }
    default: return 0;
    }
    *s = unit ? 1.0 : sqrt(s2);
    if (!(*s > 0)) *s = 1e-15;
    return isfinite(*lr) && isfinite(*ll) ? MODEL_LOG : 0;
}

int sf_fit_sides(enum sf_fit_relation rel, const double *value, double J_switch, int continuous,
                 const struct sf_fit_block *b, int unit_weights, double *ln_lhs, double *ln_rhs, double *s)
{
    double a, c, d;
    int ok = model(rel, value, J_switch, continuous, b, unit_weights, ln_lhs, ln_rhs, s, &a, &c, &d) & MODEL_LOG;
    if (!ok) *ln_rhs = NAN;
    return ok;
}

double sf_fit_score(enum sf_fit_relation rel, const double *value, double J_switch, int continuous,
                    const struct sf_fit_block *blocks, size_t n, int group, int unit_weights, size_t *count)
{
    double sw = 0, swr = 0;
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        if (group >= 0 && blocks[i].group != group) continue;
        double ll, lr, s;
        if (!sf_fit_sides(rel, value, J_switch, continuous, &blocks[i], unit_weights, &ll, &lr, &s)) continue;
        double w = 1.0 / (s * s);
        sw += w;
        swr += w * sq(ll - lr);
        k++;
    }
    if (count) *count = k;
    return k ? sqrt(swr / sw) : NAN;
}

/* ---- the least-squares problem ---- */

#define PENALTY 1e8

struct problem {
    enum sf_fit_relation rel;
    const struct sf_fit_block *blocks;
    const size_t *index; /* data rows (bootstrap: with repeats) */
    size_t n;
    const struct sf_fit_options *o;
    double full[SF_FIT_MAX_PARAMS]; /* reported values of all parameters */
    int free_k[SF_FIT_MAX_PARAMS];  /* free parameter j is full index free_k[j] */
    int n_free;
    double J_switch;
};

static void unpack(struct problem *pb, const double *x, double *v)
{
    const struct relation_info *ri = &relations[pb->rel];
    memcpy(v, pb->full, sizeof pb->full);
    for (int j = 0; j < pb->n_free; j++) {
        int k = pb->free_k[j];
        v[k] = ri->log_param[k] ? exp(x[j]) : x[j];
    }
}

static double residual_one(struct problem *pb, const double *v, const struct sf_fit_block *b)
{
    double ll, lr, s, lhs = 0, rhs = 0, sig = 1;
    int log_space = relations[pb->rel].log_space;
    int ok = model(pb->rel, v, pb->J_switch, pb->o->continuous, b, pb->o->unit_weights, &ll, &lr, &s, &lhs, &rhs, &sig);
    if (!(ok & (log_space ? MODEL_LOG : MODEL_LINEAR))) return PENALTY;
    double fl = pb->o->hom_floor;
    if (!pb->o->unit_weights) {
        /* floors on the homogeneous laws' errors, so that a few ultra-precise
         * blocks do not decide a law that cannot fit them all: the phi of a
         * homogeneous box is exact and its J known to ~1%, so without a floor
         * phi(J) is decided by the densest boxes (phi_J 0.678 on sf's runs,
         * where a uniform phi error gives 0.6566 and a 2.6x better prediction) */
        switch (pb->rel) {
        case SF_FIT_MU_POWER:
        case SF_FIT_THETA_POWER: s = sqrt(s * s + fl * fl); break;
        case SF_FIT_MU_J: sig = sqrt(sig * sig + sq(fl * lhs)); break;
        case SF_FIT_PHI_POWER: sig = sqrt(sig * sig + sq(pb->o->phi_floor)); break;
        default: break;
        }
    }
    double r = log_space ? (ll - lr) / s : (lhs - rhs) / sig;
    return isfinite(r) ? r : PENALTY;
}

static void problem_residuals(const double *x, double *f, void *ctx)
{
    struct problem *pb = ctx;
    double v[SF_FIT_MAX_PARAMS];
    unpack(pb, x, v);
    for (size_t i = 0; i < pb->n; i++) f[i] = residual_one(pb, v, &pb->blocks[pb->index[i]]);
}

static double chi2_at(struct problem *pb, const double *v)
{
    double c = 0;
    for (size_t i = 0; i < pb->n; i++) c += sq(residual_one(pb, v, &pb->blocks[pb->index[i]]));
    return c;
}

/* Is the (column-scaled) Jacobian of full rank? If not, *worst = free index
 * with the largest share of the null direction. */
static int full_rank(const gsl_matrix *J, int *worst)
{
    size_t n = J->size1, p = J->size2;
    gsl_matrix *A = gsl_matrix_alloc(n, p), *V = gsl_matrix_alloc(p, p);
    gsl_vector *S = gsl_vector_alloc(p), *work = gsl_vector_alloc(p);
    gsl_matrix_memcpy(A, J);
    int ok = 1;
    *worst = -1;
    for (size_t j = 0; j < p; j++) {
        gsl_vector_view c = gsl_matrix_column(A, j);
        double norm = gsl_blas_dnrm2(&c.vector);
        if (!(norm > 0) || !isfinite(norm)) { ok = 0; *worst = (int)j; }
        else gsl_vector_scale(&c.vector, 1.0 / norm);
    }
    if (ok) {
        gsl_linalg_SV_decomp(A, V, S, work);
        double smax = gsl_vector_get(S, 0), smin = gsl_vector_get(S, p - 1);
        if (!(smin > 1e-8 * smax)) {
            ok = 0;
            double best = -1;
            for (size_t j = 0; j < p; j++) {
                double c = fabs(gsl_matrix_get(V, j, p - 1));
                if (c > best) { best = c; *worst = (int)j; }
            }
        }
    }
    gsl_matrix_free(A);
    gsl_matrix_free(V);
    gsl_vector_free(S);
    gsl_vector_free(work);
    return ok;
}

/* ---- the least-squares driver shared by the relation and closure fits ---- */

enum lm_status { LM_OK = 0, LM_NOMEM, LM_FAILED, LM_MAXITER, LM_RANK };

struct lm {
    size_t n, p;                                        /* residuals, free parameters */
    void (*residuals)(const double *x, double *f, void *ctx);
    void *ctx;
    int max_iterations;
    double *buffer; /* n residuals */
    /* out */
    size_t iterations;
    int gsl_status, info, worst; /* worst: the free parameter of a rank-deficient Jacobian */
};

static int lm_gsl_f(const gsl_vector *x, void *params, gsl_vector *f)
{
    struct lm *lm = params;
    double xs[SF_LAW_N_PARAMS];
    for (size_t j = 0; j < lm->p; j++) xs[j] = gsl_vector_get(x, j);
    /* the finite-difference Jacobian evaluates into a matrix column (stride p) */
    if (f->stride == 1) {
        lm->residuals(xs, f->data, lm->ctx);
        return GSL_SUCCESS;
    }
    lm->residuals(xs, lm->buffer, lm->ctx);
    for (size_t i = 0; i < lm->n; i++) gsl_vector_set(f, i, lm->buffer[i]);
    return GSL_SUCCESS;
}

/* Trust-region Levenberg-Marquardt from x (p values), central-difference
 * Jacobian. On return x holds the last position (whatever the status) and,
 * for LM_OK, cov (p x p) holds (J^T J)^-1 at the solution. */
static enum lm_status lm_solve(struct lm *lm, double *x, double *cov)
{
    size_t n = lm->n, p = lm->p;
    gsl_multifit_nlinear_parameters params = gsl_multifit_nlinear_default_parameters();
    params.fdtype = GSL_MULTIFIT_NLINEAR_CTRDIFF;
    params.trs = gsl_multifit_nlinear_trs_lm;
    gsl_multifit_nlinear_fdf fdf;
    memset(&fdf, 0, sizeof fdf);
    fdf.f = lm_gsl_f;
    fdf.n = n;
    fdf.p = p;
    fdf.params = lm;
    gsl_multifit_nlinear_workspace *w = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, n, p);
    gsl_vector *xv = gsl_vector_alloc(p);
    gsl_matrix *cv = gsl_matrix_alloc(p, p);
    enum lm_status st = LM_OK;
    lm->buffer = malloc(n * sizeof *lm->buffer);
    if (!w || !xv || !cv || !lm->buffer) { st = LM_NOMEM; goto done; }
    for (size_t j = 0; j < p; j++) gsl_vector_set(xv, j, x[j]);
    gsl_multifit_nlinear_init(xv, &fdf, w);
    lm->info = 0;
    int status = gsl_multifit_nlinear_driver((size_t)(lm->max_iterations > 0 ? lm->max_iterations : 500), 1e-12, 1e-12,
                                             0.0, NULL, NULL, &lm->info, w);
    const gsl_vector *xf = gsl_multifit_nlinear_position(w);
    for (size_t j = 0; j < p; j++) x[j] = gsl_vector_get(xf, j);
    lm->iterations = gsl_multifit_nlinear_niter(w);
    /* the driver reports "no progress on the first iteration" as EMAXITER
     * with info ENOPROG: the start is already a minimum (e.g. exact data) */
    if (status == GSL_EMAXITER && lm->info == GSL_ENOPROG) status = GSL_ENOPROG;
    lm->gsl_status = status;
    if (status != GSL_SUCCESS && status != GSL_ENOPROG && status != GSL_EMAXITER) { st = LM_FAILED; goto done; }
    if (status == GSL_EMAXITER) { st = LM_MAXITER; goto done; }
    gsl_matrix *Jm = gsl_multifit_nlinear_jac(w);
    if (!full_rank(Jm, &lm->worst)) { st = LM_RANK; goto done; }
    gsl_multifit_nlinear_covar(Jm, 0.0, cv);
    for (size_t i = 0; i < p; i++)
        for (size_t j = 0; j < p; j++) cov[i * p + j] = gsl_matrix_get(cv, i, j);
done:
    free(lm->buffer);
    lm->buffer = NULL;
    if (w) gsl_multifit_nlinear_free(w);
    if (xv) gsl_vector_free(xv);
    if (cv) gsl_matrix_free(cv);
    return st;
}

/* Run the trust-region solver from the reported values v0 (full vector). */
static enum sf_err solve(struct problem *pb, const double *v0, struct sf_fit_result *res)
{
    const struct relation_info *ri = &relations[pb->rel];
    size_t p = (size_t)pb->n_free, n = pb->n;
    memcpy(pb->full, v0, sizeof pb->full);
    res->relation = pb->rel;
    res->n_params = ri->n_params;
    memcpy(res->value, v0, sizeof res->value);
    memset(res->sigma, 0, sizeof res->sigma);
    memset(res->covariance, 0, sizeof res->covariance);
    for (int k = 0; k < ri->n_params; k++) res->is_free[k] = 0;
    res->J_switch = pb->J_switch;
    res->n_blocks = n;
    res->dof = (int)n - (int)p;
    if (p == 0) {
        res->chi2 = chi2_at(pb, v0);
        return SF_OK;
    }
    if (n < p)
        return sf_err_set(SF_ERR_USAGE, "relation (%s): %zu blocks cannot constrain %zu free parameters: fix some "
                          "(--fix) or add blocks", ri->name, n, p);
    double x[SF_FIT_MAX_PARAMS], cov[SF_FIT_MAX_PARAMS * SF_FIT_MAX_PARAMS];
    for (size_t j = 0; j < p; j++) {
        int k = pb->free_k[j];
        x[j] = ri->log_param[k] ? log(v0[k]) : v0[k];
    }
    struct lm lm = {n, p, problem_residuals, pb, pb->o->max_iterations, NULL, 0, 0, 0, -1};
    enum lm_status st = lm_solve(&lm, x, cov);
    double v[SF_FIT_MAX_PARAMS];
    unpack(pb, x, v);
    double chi2 = chi2_at(pb, v);
    res->iterations = lm.iterations;
    if (st == LM_NOMEM) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    if (st == LM_FAILED)
        return sf_err_set(SF_ERR_NUMERIC, "relation (%s): the solver failed: %s", ri->name, gsl_strerror(lm.gsl_status));
    if (!isfinite(chi2) || chi2 >= PENALTY * PENALTY * 0.5)
        return sf_err_set(SF_ERR_NUMERIC, "relation (%s): no parameters make the right-hand side positive on all blocks",
                          ri->name);
    if (st == LM_MAXITER)
        return sf_err_set(SF_ERR_NUMERIC, "relation (%s): no convergence after %zu iterations (%s, info %d): try other "
                          "starting values (--set) or fix a parameter (--fix)", ri->name, res->iterations,
                          gsl_strerror(lm.gsl_status), lm.info);
    if (st == LM_RANK) {
        const char *pn = ri->params[pb->free_k[lm.worst < 0 ? 0 : lm.worst]];
        return sf_err_set(SF_ERR_USAGE,
                          "relation (%s): the data cannot constrain '%s' (it trades off exactly against the other free "
                          "parameters): give --fix %s (with --set %s=VALUE), or add blocks that vary it",
                          ri->name, pn, pn, pn);
    }
    double scale = 1.0;
    if (pb->o->unit_weights || pb->o->scale_covariance) {
        if (res->dof <= 0)
            return sf_err_set(SF_ERR_USAGE, "relation (%s): %zu blocks for %zu free parameters leave no degree of freedom "
                              "to estimate the scatter: fix one (--fix) or add blocks", ri->name, n, p);
        scale = chi2 / res->dof;
    }
    memcpy(res->value, v, sizeof v);
    for (size_t i = 0; i < p; i++) {
        int ki = pb->free_k[i];
        res->is_free[ki] = 1;
        double di = ri->log_param[ki] ? v[ki] : 1.0;
        for (size_t j = 0; j < p; j++) {
            int kj = pb->free_k[j];
            double dj = ri->log_param[kj] ? v[kj] : 1.0;
            res->covariance[ki][kj] = scale * di * dj * cov[i * p + j];
        }
        res->sigma[ki] = sqrt(res->covariance[ki][ki]);
    }
    res->chi2 = chi2;
    return SF_OK;
}

double sf_fit_relation_chi2(enum sf_fit_relation rel, const double *value, double J_switch, int continuous,
                            const struct sf_fit_block *blocks, size_t n, int unit_weights, size_t *count)
{
    struct sf_fit_options o;
    memset(&o, 0, sizeof o);
    o.continuous = continuous;
    o.unit_weights = unit_weights;
    struct problem pb;
    memset(&pb, 0, sizeof pb);
    pb.rel = rel;
    pb.o = &o;
    pb.J_switch = J_switch;
    double c = 0;
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        double r = residual_one(&pb, value, &blocks[i]);
        if (r == PENALTY) continue;
        c += r * r;
        k++;
    }
    if (count) *count = k;
    return c;
}

/* ---- starting values from the data ---- */

/* weighted linear least squares y = c0 + c1 x; returns 0 if degenerate */
static int line_fit(size_t n, const double *x, const double *y, const double *w, double *c0, double *c1)
{
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (size_t i = 0; i < n; i++) {
        sw += w[i]; sx += w[i] * x[i]; sy += w[i] * y[i];
        sxx += w[i] * x[i] * x[i]; sxy += w[i] * x[i] * y[i];
    }
    double det = sw * sxx - sx * sx;
    if (!(fabs(det) > 1e-300 * (sw * sxx + 1e-300))) return 0;
    *c1 = (sw * sxy - sx * sy) / det;
    *c0 = (sy - *c1 * sx) / sw;
    return isfinite(*c0) && isfinite(*c1);
}

static void start_values(struct problem *pb, double *v)
{
    enum sf_fit_relation rel = pb->rel;
    size_t n = pb->n;
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *w = malloc(n * sizeof *w);
    if (!x || !y || !w) goto out;
    const struct sf_fit_block *B = pb->blocks;
    const int *fr = pb->o->free_param[rel];
    double c0, c1;
    switch (rel) {
    case SF_FIT_REL1:
        if (!fr[0] || !fr[1]) break;
        for (size_t i = 0; i < n; i++) {
            const struct sf_fit_block *b = &B[pb->index[i]];
            x[i] = b->phi; y[i] = sqrt(b->J / b->mu); w[i] = 1;
        }
        if (line_fit(n, x, y, w, &c0, &c1) && c1 < 0) { v[0] = c1 * c1; v[1] = -c0 / c1; }
        break;
    case SF_FIT_REL2:
        /* prefactors: mean offset per branch with the (starting) exponents */
        for (int br = 0; br < 2; br++) {
            if (!fr[br]) continue;
            double s = 0;
            size_t k = 0;
            for (size_t i = 0; i < n; i++) {
                const struct sf_fit_block *b = &B[pb->index[i]];
                int upper = b->J > pb->J_switch;
                if (!pb->o->continuous && upper != (br == 0)) continue;
                s += v[2] * log(b->Theta) + v[3] * log(b->mu) - v[4 + br] * log(b->J);
                k++;
            }
            if (k && isfinite(s)) v[br] = exp(s / (double)k);
        }
        break;
    case SF_FIT_REL3: {
        /* F2 is linear in (epsilon, lambda) for fixed (phi_m, zeta): grid those */
        if (!fr[0] || !fr[1] || !fr[2] || !fr[3]) break;
        double lo = INFINITY, hi = -INFINITY, best = chi2_at(pb, v), trial[SF_FIT_MAX_PARAMS];
        for (size_t i = 0; i < n; i++) { lo = fmin(lo, B[pb->index[i]].phi); hi = fmax(hi, B[pb->index[i]].phi); }
        static const double zetas[] = {1e-6, 1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2};
        for (int gi = 0; gi <= 24; gi++) {
            double pm = lo - 0.05 + (hi - lo + 0.1) * gi / 24.0;
            for (size_t zi = 0; zi < sizeof zetas / sizeof *zetas; zi++) {
                /* weighted LS of Y = exp(lhs) on basis u = d + sqrt(d^2+zeta), phi */
                double a11 = 0, a12 = 0, a22 = 0, b1 = 0, b2 = 0;
                memcpy(trial, v, sizeof trial);
                trial[1] = pm; trial[2] = zetas[zi];
                for (size_t i = 0; i < n; i++) {
                    const struct sf_fit_block *b = &B[pb->index[i]];
                    double ll = log(b->J) - v[4] * log(b->Theta) - v[5] * log(b->mu), Y = exp(ll);
                    double d = b->phi - pm, u = d + sqrt(d * d + zetas[zi]), ww = 1.0 / (Y * Y);
                    a11 += ww * u * u; a12 += ww * u * b->phi; a22 += ww * b->phi * b->phi;
                    b1 += ww * u * Y; b2 += ww * b->phi * Y;
                }
                double det = a11 * a22 - a12 * a12;
                if (!(fabs(det) > 0)) continue;
                trial[0] = (b1 * a22 - b2 * a12) / det;
                trial[3] = (a11 * b2 - a12 * b1) / det;
                double c = chi2_at(pb, trial);
                if (c < best) { best = c; memcpy(v, trial, sizeof trial); }
            }
        }
        break;
    }
    case SF_FIT_MU_POWER:
    case SF_FIT_THETA_POWER:
        if (!fr[0] || !fr[1]) break;
        for (size_t i = 0; i < n; i++) {
            const struct sf_fit_block *b = &B[pb->index[i]];
            x[i] = log(b->J); y[i] = log(rel == SF_FIT_MU_POWER ? b->mu : b->Theta); w[i] = 1;
        }
        if (line_fit(n, x, y, w, &c0, &c1)) { v[0] = exp(c0); v[1] = c1; }
        break;
    case SF_FIT_MU_J:
    case SF_FIT_PHI_POWER: {
        if (!fr[0] || !fr[1] || !fr[2]) break;
        double best = chi2_at(pb, v), trial[SF_FIT_MAX_PARAMS];
        for (int xi = 1; xi <= 30; xi++) {
            double ex = 0.05 * xi;
            for (size_t i = 0; i < n; i++) {
                const struct sf_fit_block *b = &B[pb->index[i]];
                x[i] = pow(b->J, ex); y[i] = rel == SF_FIT_MU_J ? b->mu : b->phi; w[i] = 1;
            }
            if (!line_fit(n, x, y, w, &c0, &c1)) continue;
            memcpy(trial, v, sizeof trial);
            trial[0] = c0; trial[1] = rel == SF_FIT_MU_J ? c1 : -c1; trial[2] = ex;
            double c = chi2_at(pb, trial);
            if (c < best) { best = c; memcpy(v, trial, sizeof trial); }
        }
        break;
    }
    default: break;
    }
out:
    free(x); free(y); free(w);
}

/* ---- checks that the data can constrain the free parameters ---- */

static size_t distinct(size_t n, const size_t *index, const struct sf_fit_block *B, int use_J)
{
    double *t = malloc(n * sizeof *t);
    if (!t) return n;
    for (size_t i = 0; i < n; i++) t[i] = use_J ? B[index[i]].J : B[index[i]].phi;
    gsl_sort(t, 1, n);
    size_t k = n ? 1 : 0;
    for (size_t i = 1; i < n; i++)
        if (t[i] != t[i - 1]) k++;
    free(t);
    return k;
}

static enum sf_err precheck(struct problem *pb)
{
    const struct relation_info *ri = &relations[pb->rel];
    const int *fr = pb->o->free_param[pb->rel];
    size_t n = pb->n;
    if (n == 0) return sf_err_set(SF_ERR_USAGE, "relation (%s): no usable blocks", ri->name);
    switch (pb->rel) {
    case SF_FIT_REL1: {
        size_t d = distinct(n, pb->index, pb->blocks, 0);
        if (fr[0] && fr[1] && d < 2)
            return sf_err_set(SF_ERR_USAGE, "relation (1): all %zu blocks have the same phi = %g: one phi cannot constrain "
                              "both alpha and phi_J (add runs at other phi, or fix one with --set)", n,
                              pb->blocks[pb->index[0]].phi);
        break;
    }
    case SF_FIT_REL2:
        if (!pb->o->continuous) {
            size_t up = 0, down = 0;
            for (size_t i = 0; i < n; i++) {
                if (pb->blocks[pb->index[i]].J > pb->J_switch) up++;
                else down++;
            }
            size_t need_up = (size_t)(fr[0] + fr[4]), need_down = (size_t)(fr[1] + fr[5]);
            /* the extreme blocks, to say which data would help */
            const struct sf_fit_block *lo = &pb->blocks[pb->index[0]], *hi = lo;
            for (size_t i = 1; i < n; i++) {
                const struct sf_fit_block *b = &pb->blocks[pb->index[i]];
                if (b->J < lo->J) lo = b;
                if (b->J > hi->J) hi = b;
            }
            if (up < need_up)
                return sf_err_set(SF_ERR_USAGE, "relation (2) has %zu block%s with J > J_switch = %g (the largest J is %g, "
                                  "at phi = %g), too few to fit %s: give --fix %s (held at the paper's value or at --set %s=VALUE), lower the switch "
                                  "(--set J_switch=VALUE) or add less dense homogeneous data (phi below %g)", up,
                                  up == 1 ? "" : "s", pb->J_switch, hi->J, hi->phi, fr[4] ? "beta and n1" : "beta",
                                  fr[4] ? "beta (and drop n1 from --free)" : "beta", "beta", hi->phi);
            if (down < need_down)
                return sf_err_set(SF_ERR_USAGE, "relation (2) has %zu block%s with J <= J_switch = %g (the smallest J is %g, "
                                  "at phi = %g), too few to fit %s: give --fix %s (held at the paper's value or at --set %s=VALUE), raise the switch "
                                  "(--set J_switch=VALUE) or add denser homogeneous data (phi above %g)", down,
                                  down == 1 ? "" : "s", pb->J_switch, lo->J, lo->phi, fr[5] ? "vartheta and n2" : "vartheta",
                                  fr[5] ? "vartheta (and drop n2 from --free)" : "vartheta", "vartheta", lo->phi);
        }
        break;
    case SF_FIT_REL3: {
        size_t d = distinct(n, pb->index, pb->blocks, 0), nf = (size_t)(fr[0] + fr[1] + fr[2] + fr[3]);
        if (d < nf)
            return sf_err_set(SF_ERR_USAGE, "relation (3): %zu distinct phi values cannot constrain the %zu free parameters "
                              "of F2 (epsilon, phi_m, zeta, lambda): fix %zu of them (e.g. --fix zeta,phi_m) or add runs "
                              "at other phi", d, nf, nf - d);
        break;
    }
    default: {
        size_t d = distinct(n, pb->index, pb->blocks, 1), nf = 0;
        for (int k = 0; k < ri->n_params; k++) nf += (size_t)fr[k];
        if (d < nf)
            return sf_err_set(SF_ERR_USAGE, "%s law: %zu distinct J values cannot constrain its %zu free parameters: leave it "
                              "out of --fit or add homogeneous runs at other phi", ri->name, d, nf);
    }
    }
    return SF_OK;
}

static void setup(struct problem *pb, enum sf_fit_relation rel, const struct sf_fit_block *blocks, const size_t *index,
                  size_t n, const struct sf_fit_options *o)
{
    memset(pb, 0, sizeof *pb);
    pb->rel = rel;
    pb->blocks = blocks;
    pb->index = index;
    pb->n = n;
    pb->o = o;
    pb->J_switch = o->J_switch;
    for (int k = 0; k < relations[rel].n_params; k++) {
        pb->full[k] = o->start[rel][k];
        if (o->free_param[rel][k]) pb->free_k[pb->n_free++] = k;
    }
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* fit at the given switch, or profile the switch when it is free */
static enum sf_err fit_problem(struct problem *pb, const double *v0, struct sf_fit_result *res, int check)
{
    if (check) {
        enum sf_err e = precheck(pb);
        if (e) return e;
    }
    if (!(pb->rel == SF_FIT_REL2 && pb->o->free_J_switch && !pb->o->continuous)) {
        double v[SF_FIT_MAX_PARAMS];
        memcpy(v, v0, sizeof v);
        if (check) start_values(pb, v);
        return solve(pb, v, res);
    }
    /* profile the switch: geometric midpoints between consecutive distinct J */
    size_t n = pb->n, nc = 0;
    double *J = malloc(n * sizeof *J);
    if (!J) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    for (size_t i = 0; i < n; i++) J[i] = pb->blocks[pb->index[i]].J;
    qsort(J, n, sizeof *J, cmp_double);
    const int *fr = pb->o->free_param[SF_FIT_REL2];
    size_t need_down = (size_t)(fr[1] + fr[5]), need_up = (size_t)(fr[0] + fr[4]);
    double best_chi2 = INFINITY;
    struct sf_fit_result trial;
    enum sf_err best_e = sf_err_set(SF_ERR_USAGE, "relation (2): too few distinct J to place a free switch");
    size_t step = n > 400 ? n / 200 : 1;
    for (size_t i = need_down ? need_down - 1 : 0; i + 1 < n && n - (i + 1) >= need_up; i += step) {
        if (J[i] == J[i + 1]) continue;
        pb->J_switch = sqrt(J[i] * J[i + 1]);
        double v[SF_FIT_MAX_PARAMS];
        memcpy(v, v0, sizeof v);
        if (check) start_values(pb, v);
        if (solve(pb, v, &trial) == SF_OK && trial.chi2 < best_chi2) {
            best_chi2 = trial.chi2;
            *res = trial;
            best_e = SF_OK;
        }
        nc++;
    }
    free(J);
    if (best_e == SF_OK) {
        res->J_switch_fitted = 1;
        pb->J_switch = res->J_switch;
    }
    return best_e;
}

enum sf_err sf_fit_relation_fit(enum sf_fit_relation rel, const struct sf_fit_block *blocks, size_t n,
                                const struct sf_fit_options *o, struct sf_fit_result *res)
{
    memset(res, 0, sizeof *res);
    gsl_set_error_handler_off();
    size_t *index = malloc((n ? n : 1) * sizeof *index);
    if (!index) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    for (size_t i = 0; i < n; i++) index[i] = i;
    struct problem pb;
    setup(&pb, rel, blocks, index, n, o);
    enum sf_err e = fit_problem(&pb, pb.full, res, 1);
    if (!e) {
        size_t used;
        res->score = sf_fit_score(rel, res->value, res->J_switch, o->continuous, blocks, n, -1, o->unit_weights, &used);
        /* blocks whose ln rhs is undefined at the solution (relation (1):
         * phi >= phi_J; they entered the fit in its sqrt form) */
        res->n_undefined = n - used;
        res->phi_min = INFINITY;
        res->phi_max = -INFINITY;
        for (size_t i = 0; i < n; i++) {
            res->phi_min = fmin(res->phi_min, blocks[i].phi);
            res->phi_max = fmax(res->phi_max, blocks[i].phi);
        }
    }
    free(index);
    return e;
}

/* ---- bootstrap ---- */

struct cluster { int group; long id; size_t first, count; };

static const struct sf_fit_block *sort_blocks; /* qsort has no context argument */
static int cmp_idx(const void *a, const void *b)
{
    size_t i = *(const size_t *)a, j = *(const size_t *)b;
    const struct sf_fit_block *x = &sort_blocks[i], *y = &sort_blocks[j];
    if (x->group != y->group) return (x->group > y->group) - (x->group < y->group);
    if (x->cluster != y->cluster) return (x->cluster > y->cluster) - (x->cluster < y->cluster);
    return (i > j) - (i < j);
}

/* refit on the rows index[0..m); fill row[0..nstat); 1 on success */
typedef int (*boot_fit_fn)(void *ctx, const size_t *index, size_t m, double *row);

struct boot_run {
    size_t n_ok, n_failed, n_clusters;
    int pooled;
    double *samples; /* n_ok rows of nstat, caller frees */
};

/* Resample clusters (runs of equal group and cluster id) with replacement,
 * stratified by group (each group keeps its number of clusters), or across
 * all groups when pool_single is set and every group has a single cluster. */
static enum sf_err bootstrap_core(const struct sf_fit_block *blocks, size_t n, size_t n_boot, uint64_t seed, int nstat,
                                  int pool_single, boot_fit_fn fit, void *ctx, struct boot_run *out)
{
    memset(out, 0, sizeof *out);
    size_t *order = malloc(n * sizeof *order), *index = NULL;
    struct cluster *cl = malloc(n * sizeof *cl);
    double *samples = malloc(n_boot * (size_t)nstat * sizeof *samples);
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    enum sf_err e = SF_OK;
    if (!order || !cl || !samples || !rng) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
    gsl_rng_set(rng, (unsigned long)seed);
    for (size_t i = 0; i < n; i++) order[i] = i;
    sort_blocks = blocks;
    qsort(order, n, sizeof *order, cmp_idx);
    size_t ncl = 0;
    for (size_t i = 0; i < n; i++) {
        const struct sf_fit_block *b = &blocks[order[i]];
        if (ncl && cl[ncl - 1].group == b->group && cl[ncl - 1].id == b->cluster) { cl[ncl - 1].count++; continue; }
        cl[ncl].group = b->group; cl[ncl].id = b->cluster; cl[ncl].first = i; cl[ncl].count = 1;
        ncl++;
    }
    out->n_clusters = ncl;
    if (pool_single) {
        int single = 1;
        for (size_t c = 1; c < ncl; c++)
            if (cl[c].group == cl[c - 1].group) single = 0;
        out->pooled = single && ncl > 1;
    }
    size_t biggest = 1;
    for (size_t c = 0; c < ncl; c++) biggest = cl[c].count > biggest ? cl[c].count : biggest;
    size_t cap = ncl * biggest; /* a replicate draws as many clusters as there are */
    index = malloc(cap * sizeof *index);
    if (!index) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
    for (size_t r = 0; r < n_boot; r++) {
        size_t m = 0;
        for (size_t g0 = 0; g0 < ncl;) {
            size_t g1 = g0;
            while (g1 < ncl && (out->pooled || cl[g1].group == cl[g0].group)) g1++;
            size_t k = g1 - g0;
            for (size_t t = 0; t < k; t++) {
                const struct cluster *c = &cl[g0 + gsl_rng_uniform_int(rng, k)];
                for (size_t q = 0; q < c->count && m < cap; q++) index[m++] = order[c->first + q];
            }
            g0 = g1;
        }
        if (fit(ctx, index, m, samples + out->n_ok * (size_t)nstat)) out->n_ok++;
        else out->n_failed++;
    }
done:
    free(order);
    free(index);
    free(cl);
    if (rng) gsl_rng_free(rng);
    if (e) free(samples);
    else out->samples = samples;
    return e;
}

/* median, sd and the 16th/84th percentiles of column k of the samples */
static enum sf_err boot_column_stats(const double *samples, size_t n_ok, int nstat, int k, double *median, double *sd,
                                     double *p16, double *p84)
{
    double *col = malloc((n_ok ? n_ok : 1) * sizeof *col);
    if (!col) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    for (size_t r = 0; r < n_ok; r++) col[r] = samples[r * (size_t)nstat + (size_t)k];
    gsl_sort(col, 1, n_ok);
    *median = gsl_stats_median_from_sorted_data(col, 1, n_ok);
    *p16 = gsl_stats_quantile_from_sorted_data(col, 1, n_ok, 0.15865525393145707);
    *p84 = gsl_stats_quantile_from_sorted_data(col, 1, n_ok, 0.84134474606854293);
    *sd = n_ok > 1 ? gsl_stats_sd(col, 1, n_ok) : 0.0;
    free(col);
    return SF_OK;
}

/* the sample covariance of the first np columns of n_ok replicate rows
 * (stride apart), between free parameters only, into cov (leading dimension ld) */
static void boot_covariance(const double *samples, size_t n_ok, size_t stride, size_t np, const int *is_free, double *cov,
                            size_t ld)
{
    double mean[SF_LAW_N_PARAMS + SF_FIT_MAX_PARAMS] = {0};
    for (size_t r = 0; r < n_ok; r++)
        for (size_t k = 0; k < np; k++) mean[k] += samples[r * stride + k] / (double)n_ok;
    for (size_t i = 0; i < np; i++)
        for (size_t j = 0; j < np; j++) {
            if (!is_free[i] || !is_free[j]) continue;
            double c = 0;
            for (size_t r = 0; r < n_ok; r++) c += (samples[r * stride + i] - mean[i]) * (samples[r * stride + j] - mean[j]);
            cov[i * ld + j] = c / (double)(n_ok - 1);
        }
}

struct relation_boot {
    enum sf_fit_relation rel;
    const struct sf_fit_block *blocks;
    const struct sf_fit_options *o;
    const struct sf_fit_result *base;
    int np, nstat;
};

static int relation_boot_fit(void *ctx, const size_t *index, size_t m, double *row)
{
    struct relation_boot *rb = ctx;
    struct problem pb;
    setup(&pb, rb->rel, rb->blocks, index, m, rb->o);
    pb.J_switch = rb->base->J_switch;
    struct sf_fit_result rr;
    memset(&rr, 0, sizeof rr);
    if (fit_problem(&pb, rb->base->value, &rr, 0) != SF_OK) return 0;
    for (int k = 0; k < rb->np; k++) row[k] = rr.value[k];
    if (rb->nstat > rb->np) row[rb->np] = rr.J_switch;
    return 1;
}

enum sf_err sf_fit_bootstrap_run(enum sf_fit_relation rel, const struct sf_fit_block *blocks, size_t n,
                                 const struct sf_fit_options *o, const struct sf_fit_result *base,
                                 size_t n_boot, uint64_t seed, struct sf_fit_bootstrap *out)
{
    memset(out, 0, sizeof *out);
    int np = relations[rel].n_params;
    int nstat = np + (base->J_switch_fitted ? 1 : 0);
    out->n_stats = nstat;
    gsl_set_error_handler_off();
    if (n == 0 || n_boot == 0) return SF_OK;
    struct relation_boot rb = {rel, blocks, o, base, np, nstat};
    struct boot_run run;
    enum sf_err e = bootstrap_core(blocks, n, n_boot, seed, nstat, 1, relation_boot_fit, &rb, &run);
    if (e) return e;
    out->n_ok = run.n_ok;
    out->n_failed = run.n_failed;
    out->n_clusters = run.n_clusters;
    out->pooled = run.pooled;
    for (int k = 0; k < nstat && out->n_ok && !e; k++)
        e = boot_column_stats(run.samples, run.n_ok, nstat, k, &out->median[k], &out->sd[k], &out->p16[k], &out->p84[k]);
    if (!e && out->n_ok > 1)
        boot_covariance(run.samples, out->n_ok, (size_t)nstat, (size_t)np, base->is_free, &out->covariance[0][0],
                        SF_FIT_MAX_PARAMS);
    free(run.samples);
    return e;
}

/* ---- the closure fit ---- */

/* fitted as logarithms: the positive prefactors and the switch */
static int closure_log_param(int k)
{
    return k == SF_LAW_ALPHA || k == SF_LAW_BETA || k == SF_LAW_VARTHETA || k == SF_LAW_J_SWITCH;
}

void sf_fit_closure_options_default(struct sf_fit_closure_options *o)
{
    memset(o, 0, sizeof *o);
    struct sf_law paper;
    sf_law_paper(&paper);
    memcpy(o->start, paper.value, sizeof o->start);
    static const int free_default[] = {SF_LAW_ALPHA, SF_LAW_PHI_J, SF_LAW_BETA, SF_LAW_VARTHETA,
                                       SF_LAW_EPSILON, SF_LAW_PHI_M, SF_LAW_LAMBDA};
    for (size_t i = 0; i < sizeof free_default / sizeof *free_default; i++) o->free_param[free_default[i]] = 1;
    o->max_iterations = 500;
}

struct cproblem {
    const struct sf_fit_block *blocks;
    const size_t *index; /* data rows (bootstrap: with repeats) */
    size_t n;
    const struct sf_fit_closure_options *o;
    double full[SF_LAW_N_PARAMS];
    int free_k[SF_LAW_N_PARAMS];
    int n_free;
};

static void cunpack(const struct cproblem *pb, const double *x, double *v)
{
    memcpy(v, pb->full, sizeof pb->full);
    for (int j = 0; j < pb->n_free; j++) {
        int k = pb->free_k[j];
        v[k] = closure_log_param(k) ? exp(x[j]) : x[j];
    }
}

/* the three residuals of every block under the law values v; PENALTY where
 * the law has no closure */
static void closure_residuals_at(const struct cproblem *pb, const double *v, double *f)
{
    struct sf_law law;
    sf_law_init(&law);
    memcpy(law.value, v, sizeof law.value);
    struct sf_closure c;
    if (sf_closure_init_point(&c, &law, pb->o->continuous) != SF_OK) {
        for (size_t i = 0; i < 3 * pb->n; i++) f[i] = PENALTY;
        return;
    }
    double fl2 = sq(pb->o->rel_floor);
    for (size_t i = 0; i < pb->n; i++) {
        const struct sf_fit_block *b = &pb->blocks[pb->index[i]];
        struct sf_closure_point pt, edge;
        sf_closure_eval(&c, b->phi, &pt);
        /* beyond the clamp the closure is flat in phi; its phi error then
         * enters with the slope at the clamp, where the state changes fast */
        if (pt.flags & SF_CLOSURE_FLAG_CLAMPED) sf_closure_eval(&c, c.phi_clamp, &edge);
        else edge = pt;
        const double data[3] = {log(b->J), log(b->mu), log(b->Theta)};
        const double model_ln[3] = {pt.lnJ, pt.lnmu, pt.lnTheta};
        const double slope[3] = {edge.dlnJ, edge.dlnmu, edge.dlnTheta};
        const double rel[3] = {b->J_err / b->J, b->mu_err / b->mu, b->Theta_err / b->Theta};
        for (int k = 0; k < 3; k++) {
            double s = pb->o->unit_weights ? 1.0 : sqrt(sq(rel[k]) + sq(slope[k] * b->phi_err) + fl2);
            if (!(s > 0)) s = 1e-15;
            double r = (data[k] - model_ln[k]) / s;
            f[3 * i + (size_t)k] = isfinite(r) ? r : PENALTY;
        }
    }
}

static void closure_residuals(const double *x, double *f, void *ctx)
{
    const struct cproblem *pb = ctx;
    double v[SF_LAW_N_PARAMS];
    cunpack(pb, x, v);
    closure_residuals_at(pb, v, f);
}

static void csetup(struct cproblem *pb, const struct sf_fit_block *blocks, const size_t *index, size_t n,
                   const struct sf_fit_closure_options *o)
{
    memset(pb, 0, sizeof *pb);
    pb->blocks = blocks;
    pb->index = index;
    pb->n = n;
    pb->o = o;
    memcpy(pb->full, o->start, sizeof pb->full);
    for (int k = 0; k < SF_LAW_N_PARAMS; k++)
        if (o->free_param[k]) pb->free_k[pb->n_free++] = k;
}

/* What the data lack when the closure cannot constrain parameter k. */
static const char *closure_remedy(const struct cproblem *pb, int k, const double *v, char *buf, size_t cap)
{
    struct sf_law law;
    sf_law_init(&law);
    memcpy(law.value, v, sizeof law.value);
    struct sf_closure c;
    size_t count[4] = {0};
    double phi_max = -INFINITY;
    if (sf_closure_init_point(&c, &law, pb->o->continuous) == SF_OK)
        for (size_t i = 0; i < pb->n; i++) {
            struct sf_closure_point pt;
            sf_closure_eval(&c, pb->blocks[pb->index[i]].phi, &pt);
            count[pt.branch & 3]++;
            phi_max = fmax(phi_max, pb->blocks[pb->index[i]].phi);
        }
    if (k == SF_LAW_VARTHETA && count[SF_BRANCH_2] == 0)
        snprintf(buf, cap, "no block falls on branch 2 of the closure (J <= J_switch = %g; %zu in the gap, densest block "
                 "phi = %g): give --fix vartheta or add denser homogeneous data (phi above %g)", v[SF_LAW_J_SWITCH],
                 count[SF_BRANCH_GAP], phi_max, phi_max);
    else if (k == SF_LAW_BETA && count[SF_BRANCH_1] == 0)
        snprintf(buf, cap, "no block falls on branch 1 of the closure (J > J_switch = %g): give --fix beta or add less "
                 "dense data", v[SF_LAW_J_SWITCH]);
    else
        snprintf(buf, cap, "it trades off exactly against the other free parameters: give --fix %s (held at the paper's "
                 "value or at --set %s=VALUE), or add blocks at other phi", sf_law_param_name(k), sf_law_param_name(k));
    return buf;
}

static double closure_chi2(const struct cproblem *pb, const double *v, double *f)
{
    closure_residuals_at(pb, v, f);
    double c = 0;
    for (size_t i = 0; i < 3 * pb->n; i++) c += sq(f[i]);
    return c;
}

/* One solve from the full vector v0. quiet: no message on failure (bootstrap). */
static enum sf_err closure_solve(struct cproblem *pb, const double *v0, struct sf_fit_closure_result *res, double *f)
{
    size_t p = (size_t)pb->n_free, n3 = 3 * pb->n;
    memset(res, 0, sizeof *res);
    memcpy(pb->full, v0, sizeof pb->full);
    memcpy(res->value, v0, sizeof res->value);
    res->n_free = pb->n_free;
    res->n_blocks = pb->n;
    res->dof = (int)n3 - (int)p;
    if (p == 0) {
        res->chi2 = closure_chi2(pb, v0, f);
        return SF_OK;
    }
    double x[SF_LAW_N_PARAMS], cov[SF_LAW_N_PARAMS * SF_LAW_N_PARAMS];
    for (size_t j = 0; j < p; j++) {
        int k = pb->free_k[j];
        if (closure_log_param(k) && !(v0[k] > 0))
            return sf_err_set(SF_ERR_USAGE, "closure fit: the start of %s must be positive (got %g)", sf_law_param_name(k), v0[k]);
        x[j] = closure_log_param(k) ? log(v0[k]) : v0[k];
    }
    struct lm lm = {n3, p, closure_residuals, pb, pb->o->max_iterations, NULL, 0, 0, 0, -1};
    enum lm_status st = lm_solve(&lm, x, cov);
    double v[SF_LAW_N_PARAMS];
    cunpack(pb, x, v);
    double chi2 = closure_chi2(pb, v, f);
    res->iterations = lm.iterations;
    if (st == LM_NOMEM) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    if (st == LM_FAILED)
        return sf_err_set(SF_ERR_NUMERIC, "closure fit: the solver failed: %s", gsl_strerror(lm.gsl_status));
    if (!isfinite(chi2) || chi2 >= PENALTY * PENALTY * 0.5)
        return sf_err_set(SF_ERR_NUMERIC, "closure fit: the law has no closure near the start (e.g. F2 <= 0 on the "
                          "blocks): give other starting values with --set");
    if (st == LM_MAXITER)
        return sf_err_set(SF_ERR_NUMERIC, "closure fit: no convergence after %zu iterations: give other starting values "
                          "(--set) or fix a parameter (--fix)", res->iterations);
    if (st == LM_RANK) {
        int k = pb->free_k[lm.worst < 0 ? 0 : lm.worst];
        char buf[512];
        return sf_err_set(SF_ERR_USAGE, "closure fit: the data cannot constrain '%s': %s", sf_law_param_name(k),
                          closure_remedy(pb, k, v, buf, sizeof buf));
    }
    double scale = 1.0;
    if (pb->o->unit_weights || pb->o->scale_covariance) {
        if (res->dof <= 0)
            return sf_err_set(SF_ERR_USAGE, "closure fit: %zu blocks (3 residuals each) for %zu free parameters leave no "
                              "degree of freedom to estimate the scatter: fix some (--fix) or add blocks", pb->n, p);
        scale = chi2 / res->dof;
    }
    memcpy(res->value, v, sizeof v);
    for (size_t i = 0; i < p; i++) {
        int ki = pb->free_k[i];
        res->is_free[ki] = 1;
        double di = closure_log_param(ki) ? v[ki] : 1.0;
        for (size_t j = 0; j < p; j++) {
            int kj = pb->free_k[j];
            double dj = closure_log_param(kj) ? v[kj] : 1.0;
            res->covariance[ki][kj] = scale * di * dj * cov[i * p + j];
        }
        res->sigma[ki] = sqrt(res->covariance[ki][ki]);
    }
    res->chi2 = chi2;
    return SF_OK;
}

static void closure_window(const struct sf_fit_block *blocks, const size_t *index, size_t n, double *lo, double *hi)
{
    *lo = INFINITY;
    *hi = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        *lo = fmin(*lo, blocks[index ? index[i] : i].phi);
        *hi = fmax(*hi, blocks[index ? index[i] : i].phi);
    }
}

/* fit from each start; the smallest chi2 wins; the first start's error if none succeeds */
static enum sf_err closure_fit_index(const struct sf_fit_block *blocks, const size_t *index, size_t n,
                                     const struct sf_fit_closure_options *o, size_t n_starts,
                                     const double (*starts)[SF_LAW_N_PARAMS], struct sf_fit_closure_result *res)
{
    struct cproblem pb;
    csetup(&pb, blocks, index, n, o);
    if (n == 0) return sf_err_set(SF_ERR_USAGE, "closure fit: no usable blocks");
    if (3 * n < (size_t)pb.n_free)
        return sf_err_set(SF_ERR_USAGE, "closure fit: %zu blocks (3 residuals each) cannot constrain %d free parameters: "
                          "fix some (--fix) or add blocks", n, pb.n_free);
    double *f = malloc(3 * n * sizeof *f);
    if (!f) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    enum sf_err first = SF_OK;
    char first_msg[1024] = "";
    int have = 0;
    struct sf_fit_closure_result trial;
    for (size_t s = 0; s < n_starts; s++) {
        double v0[SF_LAW_N_PARAMS];
        memcpy(v0, o->start, sizeof v0);
        for (int k = 0; k < SF_LAW_N_PARAMS; k++)
            if (o->free_param[k] && isfinite(starts[s][k])) v0[k] = starts[s][k];
        enum sf_err e = closure_solve(&pb, v0, &trial, f);
        if (e) {
            if (s == 0) { first = e; snprintf(first_msg, sizeof first_msg, "%s", sf_err_message()); }
            continue;
        }
        trial.start = (int)s;
        if (!have || trial.chi2 < res->chi2) { *res = trial; have = 1; }
    }
    free(f);
    if (!have) {
        if (first == SF_OK) first = SF_ERR_NUMERIC, snprintf(first_msg, sizeof first_msg, "closure fit: no start converged");
        return sf_err_set(first, "%s", first_msg);
    }
    closure_window(blocks, index, n, &res->phi_min, &res->phi_max);
    return SF_OK;
}

enum sf_err sf_fit_closure_fit(const struct sf_fit_block *blocks, size_t n, const struct sf_fit_closure_options *o,
                               size_t n_extra, const double (*extra)[SF_LAW_N_PARAMS],
                               struct sf_fit_closure_result *res)
{
    memset(res, 0, sizeof *res);
    gsl_set_error_handler_off();
    if (!(o->rel_floor >= 0) || !isfinite(o->rel_floor))
        return sf_err_set(SF_ERR_USAGE, "closure fit: the relative error floor must be >= 0 (got %g)", o->rel_floor);
    size_t *index = malloc((n ? n : 1) * sizeof *index);
    double (*starts)[SF_LAW_N_PARAMS] = malloc((n_extra + 1) * sizeof *starts);
    enum sf_err e = SF_OK;
    if (!index || !starts) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
    for (size_t i = 0; i < n; i++) index[i] = i;
    memcpy(starts[0], o->start, sizeof starts[0]);
    for (size_t s = 0; s < n_extra; s++) memcpy(starts[s + 1], extra[s], sizeof starts[0]);
    e = closure_fit_index(blocks, index, n, o, n_extra + 1, (const double(*)[SF_LAW_N_PARAMS])starts, res);
done:
    free(index);
    free(starts);
    return e;
}

struct closure_boot {
    const struct sf_fit_block *blocks;
    const struct sf_fit_closure_options *o;
    const struct sf_fit_closure_result *base;
};

static int closure_boot_fit(void *ctx, const size_t *index, size_t m, double *row)
{
    struct closure_boot *cb = ctx;
    struct sf_fit_closure_result rr;
    const double(*start)[SF_LAW_N_PARAMS] = (const double(*)[SF_LAW_N_PARAMS])cb->base->value;
    if (closure_fit_index(cb->blocks, index, m, cb->o, 1, start, &rr) != SF_OK) return 0;
    memcpy(row, rr.value, sizeof rr.value);
    return 1;
}

enum sf_err sf_fit_closure_bootstrap_run(const struct sf_fit_block *blocks, size_t n,
                                         const struct sf_fit_closure_options *o, const struct sf_fit_closure_result *base,
                                         size_t n_boot, uint64_t seed, struct sf_fit_closure_bootstrap *out)
{
    memset(out, 0, sizeof *out);
    gsl_set_error_handler_off();
    if (n == 0 || n_boot == 0) return SF_OK;
    struct closure_boot cb = {blocks, o, base};
    struct boot_run run;
    enum sf_err e = bootstrap_core(blocks, n, n_boot, seed, SF_LAW_N_PARAMS, 1, closure_boot_fit, &cb, &run);
    if (e) return e;
    out->n_ok = run.n_ok;
    out->n_failed = run.n_failed;
    out->n_clusters = run.n_clusters;
    out->pooled = run.pooled;
    const size_t N = SF_LAW_N_PARAMS;
    for (size_t k = 0; k < N && out->n_ok && !e; k++) {
        if (!base->is_free[k]) {
            out->median[k] = out->p16[k] = out->p84[k] = base->value[k];
            continue;
        }
        e = boot_column_stats(run.samples, run.n_ok, (int)N, (int)k, &out->median[k], &out->sd[k], &out->p16[k],
                              &out->p84[k]);
    }
    /* sample covariance of the free parameters */
    if (!e && out->n_ok > 1) boot_covariance(run.samples, out->n_ok, N, N, base->is_free, &out->covariance[0][0], N);
    free(run.samples);
    return e;
}

/* ---- the closure's error ---- */

enum sf_err sf_fit_closure_error_eval(const struct sf_law *law, const struct sf_fit_block *blocks, size_t n, int group,
                                      struct sf_fit_closure_error *out)
{
    memset(out, 0, sizeof *out);
    out->phi_min = out->phi_max = NAN;
    for (int k = 0; k < 3; k++) out->rms[k] = out->mean[k] = out->max[k] = out->phi_at_max[k] = NAN;
    struct sf_closure c;
    enum sf_err e = sf_closure_init_point(&c, law, law->continuous);
    if (e) return e;
    double ss[3] = {0}, sm[3] = {0}, mx[3] = {-1, -1, -1}, lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        const struct sf_fit_block *b = &blocks[i];
        if (group >= 0 && b->group != group) continue;
        struct sf_closure_point pt;
        sf_closure_eval(&c, b->phi, &pt);
        const double d[3] = {log10(b->J) - pt.lnJ / M_LN10, log10(b->mu) - pt.lnmu / M_LN10,
                             log10(b->Theta) - pt.lnTheta / M_LN10};
        for (int k = 0; k < 3; k++) {
            ss[k] += d[k] * d[k];
            sm[k] += d[k];
            if (fabs(d[k]) > mx[k]) { mx[k] = fabs(d[k]); out->phi_at_max[k] = b->phi; }
        }
        if (pt.flags & SF_CLOSURE_FLAG_CLAMPED) out->n_clamped++;
        if (pt.flags & SF_CLOSURE_FLAG_GAP) out->n_gap++;
        lo = fmin(lo, b->phi);
        hi = fmax(hi, b->phi);
        out->n++;
    }
    if (!out->n) return SF_OK;
    for (int k = 0; k < 3; k++) {
        out->rms[k] = sqrt(ss[k] / (double)out->n);
        out->mean[k] = sm[k] / (double)out->n;
        out->max[k] = mx[k];
    }
    out->phi_min = lo;
    out->phi_max = hi;
    return SF_OK;
}
