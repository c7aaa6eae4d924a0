#include "sf_fit.h"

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
    const char *name, *formula;
    int log_space, n_params;
    const char *params[SF_FIT_MAX_PARAMS];
    int law[SF_FIT_MAX_PARAMS];
    int log_param[SF_FIT_MAX_PARAMS]; /* fitted as ln(value) */
} relations[SF_FIT_N_RELATIONS] = {
    {"1", "ln(J/mu) = ln alpha + 2 ln(phi_J - phi)", 1, 2, {"alpha", "phi_J"},
     {SF_LAW_ALPHA, SF_LAW_PHI_J}, {1, 0}},
    {"2", "a ln Theta + b ln mu = ln beta + n1 ln J (J > J_switch), ln vartheta + n2 ln J (J <= J_switch)", 1, 6,
     {"beta", "vartheta", "a", "b", "n1", "n2"},
     {SF_LAW_BETA, SF_LAW_VARTHETA, SF_LAW_A, SF_LAW_B, SF_LAW_N1, SF_LAW_N2}, {1, 1, 0, 0, 0, 0}},
    {"3", "ln J - p ln Theta - q ln mu = ln F2(phi; epsilon, phi_m, zeta, lambda)", 1, 6,
     {"epsilon", "phi_m", "zeta", "lambda", "p", "q"},
     {SF_LAW_EPSILON, SF_LAW_PHI_M, SF_LAW_ZETA, SF_LAW_LAMBDA, SF_LAW_P, SF_LAW_Q}, {0, 0, 0, 0, 0, 0}},
    {"mu_power", "ln mu = ln c + x ln J", 1, 2, {"c", "x"}, {-1, -1}, {1, 0}},
    {"mu_J", "mu = mu_J + c J^x", 0, 3, {"mu_J", "c", "x"}, {-1, -1, -1}, {0, 0, 0}},
    {"phi_power", "phi = phi_J - c J^x", 0, 3, {"phi_J", "c", "x"}, {-1, -1, -1}, {0, 0, 0}},
    {"Theta_power", "ln Theta = ln c + x ln J", 1, 2, {"c", "x"}, {-1, -1}, {1, 0}},
};

const char *sf_fit_relation_name(enum sf_fit_relation rel) { return relations[rel].name; }
const char *sf_fit_relation_formula(enum sf_fit_relation rel) { return relations[rel].formula; }
int sf_fit_relation_log_space(enum sf_fit_relation rel) { return relations[rel].log_space; }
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
 * also lhs, rhs, sigma in linear space. Returns 0 if rhs is not positive. */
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
        double g = v[1] - b->phi;
        *ll = lJ - lmu;
        if (!(v[0] > 0) || !(g > 0)) return 0;
        *lr = log(v[0]) + 2.0 * log(g);
        s2 = sq(sJ) + sq(smu) + sq(2.0 * sphi / g);
        break;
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
        return isfinite(*lr);
    }
    default: return 0;
    }
    *s = unit ? 1.0 : sqrt(s2);
    if (!(*s > 0)) *s = 1e-15;
    return isfinite(*lr) && isfinite(*ll);
}

int sf_fit_sides(enum sf_fit_relation rel, const double *value, double J_switch, int continuous,
                 const struct sf_fit_block *b, int unit_weights, double *ln_lhs, double *ln_rhs, double *s)
{
    double a, c, d;
    int ok = model(rel, value, J_switch, continuous, b, unit_weights, ln_lhs, ln_rhs, s, &a, &c, &d);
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
    int ok = model(pb->rel, v, pb->J_switch, pb->o->continuous, b, pb->o->unit_weights, &ll, &lr, &s, &lhs, &rhs, &sig);
    if (!ok) return PENALTY;
    double r = relations[pb->rel].log_space ? (ll - lr) / s : (lhs - rhs) / sig;
    return isfinite(r) ? r : PENALTY;
}

static int gsl_residuals(const gsl_vector *x, void *params, gsl_vector *f)
{
    struct problem *pb = params;
    double v[SF_FIT_MAX_PARAMS];
    unpack(pb, x->data, v);
    for (size_t i = 0; i < pb->n; i++)
        gsl_vector_set(f, i, residual_one(pb, v, &pb->blocks[pb->index[i]]));
    return GSL_SUCCESS;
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

/* Run the trust-region solver from the reported values v0 (full vector).
 * quiet: bootstrap replicates (no precise message needed). */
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
        return sf_err_set(SF_ERR_USAGE, "relation (%s): %zu blocks cannot constrain %zu free parameters", ri->name, n, p);
    gsl_multifit_nlinear_parameters params = gsl_multifit_nlinear_default_parameters();
    params.fdtype = GSL_MULTIFIT_NLINEAR_CTRDIFF;
    params.trs = gsl_multifit_nlinear_trs_lm;
    gsl_multifit_nlinear_fdf fdf;
    memset(&fdf, 0, sizeof fdf);
    fdf.f = gsl_residuals;
    fdf.df = NULL;
    fdf.fvv = NULL;
    fdf.n = n;
    fdf.p = p;
    fdf.params = pb;
    gsl_multifit_nlinear_workspace *w = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, n, p);
    gsl_vector *x = gsl_vector_alloc(p);
    gsl_matrix *cov = gsl_matrix_alloc(p, p);
    if (!w || !x || !cov) {
        if (w) gsl_multifit_nlinear_free(w);
        if (x) gsl_vector_free(x);
        if (cov) gsl_matrix_free(cov);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    for (size_t j = 0; j < p; j++) {
        int k = pb->free_k[j];
        gsl_vector_set(x, j, ri->log_param[k] ? log(v0[k]) : v0[k]);
    }
    enum sf_err e = SF_OK;
    gsl_multifit_nlinear_init(x, &fdf, w);
    int info = 0;
    int status = gsl_multifit_nlinear_driver((size_t)(pb->o->max_iterations > 0 ? pb->o->max_iterations : 500),
                                             1e-12, 1e-12, 0.0, NULL, NULL, &info, w);
    const gsl_vector *xf = gsl_multifit_nlinear_position(w);
    double v[SF_FIT_MAX_PARAMS];
    unpack(pb, xf->data, v);
    double chi2 = chi2_at(pb, v);
    res->iterations = gsl_multifit_nlinear_niter(w);
    /* the driver reports "no progress on the first iteration" as EMAXITER
     * with info ENOPROG: the start is already a minimum (e.g. exact data) */
    if (status == GSL_EMAXITER && info == GSL_ENOPROG) status = GSL_ENOPROG;
    if (status != GSL_SUCCESS && status != GSL_ENOPROG && status != GSL_EMAXITER) {
        e = sf_err_set(SF_ERR_NUMERIC, "relation (%s): the solver failed: %s", ri->name, gsl_strerror(status));
        goto done;
    }
    if (!isfinite(chi2) || chi2 >= PENALTY * PENALTY * 0.5) {
        e = sf_err_set(SF_ERR_NUMERIC, "relation (%s): no parameters make the right-hand side positive on all blocks", ri->name);
        goto done;
    }
    if (status == GSL_EMAXITER) {
        e = sf_err_set(SF_ERR_NUMERIC, "relation (%s): no convergence after %zu iterations (%s, info %d)", ri->name, res->iterations, gsl_strerror(status), info);
        goto done;
    }
    gsl_matrix *Jm = gsl_multifit_nlinear_jac(w);
    int worst;
    if (!full_rank(Jm, &worst)) {
        e = sf_err_set(SF_ERR_USAGE,
                       "relation (%s): the data cannot constrain '%s' (it trades off exactly against the other free "
                       "parameters); fix it or add blocks that vary it",
                       ri->name, ri->params[pb->free_k[worst < 0 ? 0 : worst]]);
        goto done;
    }
    gsl_multifit_nlinear_covar(Jm, 0.0, cov);
    double scale = 1.0;
    if (pb->o->unit_weights || pb->o->scale_covariance) {
        if (res->dof <= 0) {
            e = sf_err_set(SF_ERR_USAGE, "relation (%s): %zu blocks for %zu free parameters leave no degree of freedom to "
                           "estimate the scatter", ri->name, n, p);
            goto done;
        }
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
            res->covariance[ki][kj] = scale * di * dj * gsl_matrix_get(cov, i, j);
        }
        res->sigma[ki] = sqrt(res->covariance[ki][ki]);
    }
    res->chi2 = chi2;
done:
    gsl_multifit_nlinear_free(w);
    gsl_vector_free(x);
    gsl_matrix_free(cov);
    return e;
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
        if (line_fit(n, x, y, w, &c0, &c1) && c1 < 0) {
            double phiJ = -c0 / c1, phimax = -INFINITY;
            for (size_t i = 0; i < n; i++) phimax = fmax(phimax, x[i]);
            if (phiJ > phimax) { v[0] = c1 * c1; v[1] = phiJ; }
        }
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
            if (up < need_up)
                return sf_err_set(SF_ERR_USAGE, "relation (2): %zu blocks with J > J_switch = %g cannot constrain %s", up,
                                  pb->J_switch, fr[4] ? "beta and n1" : "beta");
            if (down < need_down)
                return sf_err_set(SF_ERR_USAGE, "relation (2): %zu blocks with J <= J_switch = %g cannot constrain %s", down,
                                  pb->J_switch, fr[5] ? "vartheta and n2" : "vartheta");
        }
        break;
    case SF_FIT_REL3: {
        size_t d = distinct(n, pb->index, pb->blocks, 0), nf = (size_t)(fr[0] + fr[1] + fr[2] + fr[3]);
        if (d < nf)
            return sf_err_set(SF_ERR_USAGE, "relation (3): %zu distinct phi values cannot constrain the %zu free parameters "
                              "of F2 (epsilon, phi_m, zeta, lambda)", d, nf);
        break;
    }
    default: {
        size_t d = distinct(n, pb->index, pb->blocks, 1), nf = 0;
        for (int k = 0; k < ri->n_params; k++) nf += (size_t)fr[k];
        if (d < nf)
            return sf_err_set(SF_ERR_USAGE, "%s law: %zu distinct J values cannot constrain its %zu free parameters", ri->name,
                              d, nf);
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
    if (!e && rel == SF_FIT_REL1 && res->is_free[1]) {
        /* relation (1) needs phi < phi_J in every block: a fit that ends on
         * that edge is pinned by the densest block, not determined by the
         * data, and its covariance (sigma ~ 1e-16) means nothing */
        double phimax = -INFINITY;
        for (size_t i = 0; i < n; i++) phimax = fmax(phimax, blocks[i].phi);
        if (res->value[1] - phimax <= 1e-6 * fabs(phimax))
            e = sf_err_set(SF_ERR_USAGE, "relation (1): phi_J = %.9g is pinned just above the densest block "
                           "(phi = %.9g), not fitted: the blocks include states the law cannot describe; "
                           "restrict the input (e.g. --use) or fix phi_J with --set", res->value[1], phimax);
    }
    if (!e)
        res->score = sf_fit_score(rel, res->value, res->J_switch, o->continuous, blocks, n, -1, o->unit_weights, NULL);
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
    size_t *order = malloc(n * sizeof *order), *index = NULL;
    struct cluster *cl = malloc(n * sizeof *cl);
    double *samples = malloc(n_boot * (size_t)nstat * sizeof *samples);
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    enum sf_err e = SF_OK;
    if (!order || !cl || !samples || !rng) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
    gsl_rng_set(rng, (unsigned long)seed);
    /* clusters: runs of equal (group, cluster) in sorted order */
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
    size_t biggest = 1;
    for (size_t c = 0; c < ncl; c++) biggest = cl[c].count > biggest ? cl[c].count : biggest;
    size_t cap = ncl * biggest; /* a replicate draws as many clusters as there are */
    index = malloc(cap * sizeof *index);
    if (!index) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
    struct sf_fit_options ob = *o;
    for (size_t r = 0; r < n_boot; r++) {
        /* stratified by group: each group keeps its number of clusters */
        size_t m = 0;
        for (size_t g0 = 0; g0 < ncl;) {
            size_t g1 = g0;
            while (g1 < ncl && cl[g1].group == cl[g0].group) g1++;
            size_t k = g1 - g0;
            for (size_t t = 0; t < k; t++) {
                const struct cluster *c = &cl[g0 + gsl_rng_uniform_int(rng, k)];
                for (size_t q = 0; q < c->count && m < cap; q++) index[m++] = order[c->first + q];
            }
            g0 = g1;
        }
        struct problem pb;
        setup(&pb, rel, blocks, index, m, &ob);
        pb.J_switch = base->J_switch;
        struct sf_fit_result rr;
        memset(&rr, 0, sizeof rr);
        if (fit_problem(&pb, base->value, &rr, 0) != SF_OK) { out->n_failed++; continue; }
        double *row = samples + out->n_ok * (size_t)nstat;
        for (int k = 0; k < np; k++) row[k] = rr.value[k];
        if (nstat > np) row[np] = rr.J_switch;
        out->n_ok++;
    }
    if (out->n_ok) {
        double *col = malloc(out->n_ok * sizeof *col);
        if (!col) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
        for (int k = 0; k < nstat; k++) {
            for (size_t r = 0; r < out->n_ok; r++) col[r] = samples[r * (size_t)nstat + (size_t)k];
            gsl_sort(col, 1, out->n_ok);
            out->median[k] = gsl_stats_median_from_sorted_data(col, 1, out->n_ok);
            out->p16[k] = gsl_stats_quantile_from_sorted_data(col, 1, out->n_ok, 0.15865525393145707);
            out->p84[k] = gsl_stats_quantile_from_sorted_data(col, 1, out->n_ok, 0.84134474606854293);
            out->sd[k] = out->n_ok > 1 ? gsl_stats_sd(col, 1, out->n_ok) : 0.0;
        }
        free(col);
    }
done:
    free(order);
    free(index);
    free(cl);
    free(samples);
    if (rng) gsl_rng_free(rng);
    return e;
}
