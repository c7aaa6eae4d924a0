/* sf_paper: the discrete momentum balance of SPEC §5.4 and its solvers (sf_paper.h). */
#include "sf_paper.h"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- model ---------------------------------------------------------------- */

enum sf_err sf_paper_model_init(struct sf_paper_model *m, const struct sf_closure *cl, const struct sf_flow *flow,
                          double Ly, double dy, enum sf_paper_centring centring, double drag_factor,
                          double phibar, double phi_lo, double phi_hi)
{
    memset(m, 0, sizeof *m);
    double nb = Ly / dy;
    if (!(fabs(nb - floor(nb + 0.5)) < 1e-9 * nb) || nb < 4)
        return sf_err_set(SF_ERR_USAGE, "--block-width: Ly/width must be an integer >= 4, got %g", nb);
    m->n = (int)floor(nb + 0.5);
    m->closure = cl;
    m->dy = dy;
    m->Ly = Ly;
    m->drag = 4.5 * drag_factor;
    m->phibar = phibar;
    m->phi_lo = phi_lo;
    m->phi_hi = phi_hi;
    m->flow = flow;
    int n = m->n;
    m->y = malloc(n * sizeof *m->y);
    m->f = malloc(n * sizeof *m->f);
    m->s = malloc(n * sizeof *m->s);
    m->cut = malloc(n * sizeof *m->cut);
    m->w = calloc((size_t)n * n, sizeof *m->w);
    if (!m->y || !m->f || !m->s || !m->cut || !m->w) {
        sf_paper_model_free(m);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    double fmax = 0;
    for (int k = 0; k < n; k++) {
        m->y[k] = (k + (centring == SF_PAPER_CENTRE_HALF ? 0.5 : 0.0)) * dy;
        m->f[k] = sf_flow_velocity(flow, m->y[k]);
        fmax = fmax > fabs(m->f[k]) ? fmax : fabs(m->f[k]);
    }
    if (!(fmax > 0)) {
        sf_paper_model_free(m);
        return sf_err_set(SF_ERR_USAGE, "--forcing: the forcing is zero at every block centre");
    }
    /* the sign of the shear rate: central difference over the block; a block
     * centred on a simple zero gets 0, a double zero its neighbourhood's sign */
    for (int k = 0; k < n; k++) {
        double h = 0.5 * dy;
        double d = sf_flow_velocity(flow, m->y[k] + h) - sf_flow_velocity(flow, m->y[k] - h);
        m->s[k] = fabs(d) <= 1e-12 * fmax ? 0 : (d > 0 ? 1 : -1);
    }
    for (int k = 0; k < n; k++)
        m->cut[k] = m->s[k] * m->s[(k + 1) % n] < 0;
    for (int k = 0; k < n; k++)
        for (int j = 0; j < n; j++) {
            double a = m->y[j] - 0.5 * dy, b = m->y[j] + 0.5 * dy;
            double lo = a > 0 ? a : 0, hi = b < m->y[k] ? b : m->y[k];
            m->w[(size_t)k * n + j] = hi > lo ? hi - lo : 0;
        }
    return SF_OK;
}

void sf_paper_model_free(struct sf_paper_model *m)
{
    free(m->y);
    free(m->f);
    free(m->s);
    free(m->cut);
    free(m->w);
    memset(m, 0, sizeof *m);
}

enum sf_err sf_paper_result_alloc(struct sf_paper_result *r, int n)
{
    memset(r, 0, sizeof *r);
    double *blk = calloc((size_t)8 * n + 1, sizeof *blk);
    int *ib = calloc((size_t)2 * n, sizeof *ib);
    if (!blk || !ib) {
        free(blk);
        free(ib);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    r->phi = blk;
    r->J = blk + n;
    r->mu = blk + 2 * n;
    r->Theta = blk + 3 * n;
    r->u = blk + 4 * n;
    r->uinf = blk + 5 * n;
    r->R = blk + 6 * n; /* n + 1 */
    r->branch = ib;
    r->flags = ib + n;
    return SF_OK;
}

void sf_paper_result_free(struct sf_paper_result *r)
{
    free(r->phi);
    free(r->branch);
    memset(r, 0, sizeof *r);
}

static void copy_result(struct sf_paper_result *dst, const struct sf_paper_result *src, int n)
{
    memcpy(dst->phi, src->phi, ((size_t)8 * n + 1) * sizeof *dst->phi);
    memcpy(dst->branch, src->branch, (size_t)2 * n * sizeof *dst->branch);
    dst->Lambda = src->Lambda;
    dst->rnorm = src->rnorm;
    dst->rmax = src->rmax;
    dst->mass_error = src->mass_error;
    dst->iterations = src->iterations;
    dst->converged = src->converged;
}

/* ---- residuals ------------------------------------------------------------ */

/* Residuals and (optionally) the Jacobian d R / d phi (n+1 x n) and d R / d Lambda. */
static void residuals(const struct sf_paper_model *m, const double *phi, double Lambda, struct sf_paper_result *r,
                      double *dRdphi, double *dRdL, double *tau, double *dtau, double *dJs)
{
    int n = m->n;
    for (int k = 0; k < n; k++) {
        struct sf_closure_point pt;
        sf_closure_eval(m->closure, phi[k], &pt);
        r->phi[k] = phi[k];
        r->J[k] = pt.J;
        r->mu[k] = pt.mu;
        r->Theta[k] = pt.Theta;
        r->branch[k] = pt.branch;
        r->flags[k] = pt.flags;
        tau[k] = m->s[k] * pt.mu;
        dtau[k] = m->s[k] * pt.mu * pt.dlnmu;
        dJs[k] = m->s[k] * pt.J * pt.dlnJ;
    }
    double mass = 0;
    for (int k = 0; k < n; k++) {
        double u = 0;
        const double *wk = m->w + (size_t)k * n;
        for (int j = 0; j < n; j++)
            u += wk[j] * m->s[j] * r->J[j];
        r->u[k] = u;
        r->uinf[k] = Lambda * m->f[k];
        int kp = (k + 1) % n, km = (k + n - 1) % n;
        double tp = m->cut[k] ? 0 : 0.5 * (tau[k] + tau[kp]);
        double tm = m->cut[km] ? 0 : 0.5 * (tau[km] + tau[k]);
        r->R[k] = m->drag * phi[k] * (Lambda * m->f[k] - u) * m->dy + (tp - tm);
        mass += phi[k];
        if (dRdphi) {
            double *row = dRdphi + (size_t)k * n;
            for (int j = 0; j < n; j++)
                row[j] = -m->drag * phi[k] * m->dy * wk[j] * dJs[j];
            row[k] += m->drag * (Lambda * m->f[k] - u) * m->dy;
            if (!m->cut[k]) {
                row[k] += 0.5 * dtau[k];
                row[kp] += 0.5 * dtau[kp];
            }
            if (!m->cut[km]) {
                row[km] -= 0.5 * dtau[km];
                row[k] -= 0.5 * dtau[k];
            }
            dRdL[k] = m->drag * phi[k] * m->f[k] * m->dy;
        }
    }
    r->mass_error = mass / n - m->phibar;
    r->R[n] = r->mass_error;
    if (dRdphi) {
        double *row = dRdphi + (size_t)n * n;
        for (int j = 0; j < n; j++)
            row[j] = 1.0 / n;
        dRdL[n] = 0;
    }
    double s2 = 0, mx = 0;
    for (int k = 0; k <= n; k++) {
        s2 += r->R[k] * r->R[k];
        if (k < n && fabs(r->R[k]) > mx)
            mx = fabs(r->R[k]);
    }
    r->rnorm = sqrt(s2);
    r->rmax = mx;
    r->Lambda = Lambda;
}

void sf_paper_evaluate(const struct sf_paper_model *m, const double *phi, double Lambda, struct sf_paper_result *r)
{
    int n = m->n;
    double *tmp = malloc(3 * (size_t)n * sizeof *tmp);
    if (!tmp)
        return;
    residuals(m, phi, Lambda, r, NULL, NULL, tmp, tmp + n, tmp + 2 * n);
    free(tmp);
}

void sf_paper_balancing_forcing(const struct sf_paper_model *m, const double *phi, double *Lf)
{
    int n = m->n;
    struct sf_paper_result r;
    if (sf_paper_result_alloc(&r, n))
        return;
    sf_paper_evaluate(m, phi, 0.0, &r); /* R_k = -drag phi u dy + flux difference */
    for (int k = 0; k < n; k++)
        Lf[k] = -r.R[k] / (m->drag * phi[k] * m->dy);
    sf_paper_result_free(&r);
}

/* ---- finite-volume solve -------------------------------------------------- */

struct fv_ctx {
    const struct sf_paper_model *m;
    struct sf_paper_result *r;
    double *phi, *dphidz, *J, *dRdL, *tau, *dtau, *dJs;
};

static void z_to_phi(const struct sf_paper_model *m, const gsl_vector *x, double *phi, double *dphidz)
{
    double span = m->phi_hi - m->phi_lo;
    for (int k = 0; k < m->n; k++) {
        double z = gsl_vector_get(x, k);
        double e = 1.0 / (1.0 + exp(-z));
        phi[k] = m->phi_lo + span * e;
        if (dphidz)
            dphidz[k] = span * e * (1.0 - e);
    }
}

static double phi_to_z(const struct sf_paper_model *m, double phi)
{
    double t = (phi - m->phi_lo) / (m->phi_hi - m->phi_lo);
    if (t < 1e-12)
        t = 1e-12;
    if (t > 1 - 1e-12)
        t = 1 - 1e-12;
    return log(t / (1 - t));
}

static int fv_f(const gsl_vector *x, void *params, gsl_vector *fvec)
{
    struct fv_ctx *c = params;
    const struct sf_paper_model *m = c->m;
    z_to_phi(m, x, c->phi, NULL);
    residuals(m, c->phi, gsl_vector_get(x, m->n), c->r, NULL, NULL, c->tau, c->dtau, c->dJs);
    for (int k = 0; k <= m->n; k++)
        gsl_vector_set(fvec, k, c->r->R[k]);
    return GSL_SUCCESS;
}

static int fv_df(const gsl_vector *x, void *params, gsl_matrix *Jm)
{
    struct fv_ctx *c = params;
    const struct sf_paper_model *m = c->m;
    int n = m->n;
    z_to_phi(m, x, c->phi, c->dphidz);
    residuals(m, c->phi, gsl_vector_get(x, n), c->r, c->J, c->dRdL, c->tau, c->dtau, c->dJs);
    for (int k = 0; k <= n; k++) {
        for (int j = 0; j < n; j++)
            gsl_matrix_set(Jm, k, j, c->J[(size_t)k * n + j] * c->dphidz[j]);
        gsl_matrix_set(Jm, k, n, c->dRdL[k]);
    }
    return GSL_SUCCESS;
}

/* One Levenberg–Marquardt run from (phi0, Lambda0). */
static int fv_run(const struct sf_paper_model *m, const struct sf_paper_options *o, const double *phi0, double Lambda0,
                  struct sf_paper_result *r)
{
    int n = m->n;
    struct fv_ctx c = {.m = m, .r = r};
    double *buf = malloc(((size_t)(n + 1) * n + 7 * (size_t)n + 2) * sizeof *buf);
    if (!buf)
        return -1;
    c.J = buf;
    c.phi = c.J + (size_t)(n + 1) * n;
    c.dphidz = c.phi + n;
    c.dRdL = c.dphidz + n;
    c.tau = c.dRdL + n + 1;
    c.dtau = c.tau + n;
    c.dJs = c.dtau + n;
    gsl_multifit_nlinear_parameters params = gsl_multifit_nlinear_default_parameters();
    params.trs = gsl_multifit_nlinear_trs_lm;
    params.scale = gsl_multifit_nlinear_scale_more;
    gsl_multifit_nlinear_fdf fdf = {.f = fv_f, .df = fv_df, .fvv = NULL, .n = (size_t)n + 1,
                                    .p = (size_t)n + 1, .params = &c};
    gsl_multifit_nlinear_workspace *ws =
        gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, (size_t)n + 1, (size_t)n + 1);
    gsl_vector *x = gsl_vector_alloc((size_t)n + 1);
    if (!ws || !x) {
        free(buf);
        if (ws)
            gsl_multifit_nlinear_free(ws);
        if (x)
            gsl_vector_free(x);
        return -1;
    }
    for (int k = 0; k < n; k++)
        gsl_vector_set(x, k, phi_to_z(m, phi0[k]));
    gsl_vector_set(x, n, Lambda0);
    int info = 0;
    gsl_multifit_nlinear_init(x, &fdf, ws);
    gsl_multifit_nlinear_driver((size_t)o->max_iter, 1e-15, 1e-30, 0.0, NULL, NULL, &info, ws);
    gsl_vector *best = gsl_multifit_nlinear_position(ws);
    z_to_phi(m, best, c.phi, NULL);
    residuals(m, c.phi, gsl_vector_get(best, n), r, NULL, NULL, c.tau, c.dtau, c.dJs);
    r->iterations = (int)gsl_multifit_nlinear_niter(ws);
    r->converged = r->rnorm <= o->tol && fabs(r->mass_error) <= o->mass_tol;
    gsl_multifit_nlinear_free(ws);
    gsl_vector_free(x);
    free(buf);
    return 0;
}

static double lambda_guess(const struct sf_paper_model *m, double phibar)
{
    struct sf_closure_point pt;
    sf_closure_eval(m->closure, phibar, &pt);
    double fmax = 0;
    for (int k = 0; k < m->n; k++)
        fmax = fmax > fabs(m->f[k]) ? fmax : fabs(m->f[k]);
    return pt.J * m->Ly / 4 / fmax;
}

static void appendf(char *path, size_t cap, const char *fmt, double a, double b)
{
    size_t len = strlen(path);
    if (len + 40 < cap)
        snprintf(path + len, cap - len, fmt, a, b);
}

enum sf_err sf_paper_solve_fv(struct sf_paper_model *m, const struct sf_paper_options *o, const struct sf_paper_result *start,
                        struct sf_paper_result *r, char *path, size_t cap)
{
    int n = m->n;
    double target = m->phibar;
    if (!(target > m->phi_lo && target < m->phi_hi))
        return sf_err_set(SF_ERR_USAGE, "--phi: mean %g is outside the bounds (%g, %g)", target, m->phi_lo,
                          m->phi_hi);
    double *phi0 = malloc(n * sizeof *phi0);
    struct sf_paper_result trial, best;
    if (!phi0 || sf_paper_result_alloc(&trial, n) || sf_paper_result_alloc(&best, n)) {
        free(phi0);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    double L0;
    if (start) {
        memcpy(phi0, start->phi, n * sizeof *phi0);
        L0 = start->Lambda;
    } else {
        for (int k = 0; k < n; k++)
            phi0[k] = target;
        L0 = lambda_guess(m, target);
    }
    path[0] = '\0';
    appendf(path, cap, "direct %.6g%.0s", target, 0);
    fv_run(m, o, phi0, L0, &best);
    if (!best.converged && o->continuation && !start) {
        /* find a solved starting point, nearest the target first (below, then
         * above), then continue in the mean volume fraction towards it */
        double base = -1;
        for (int i = 1; base < 0 && i <= 12; i++)
            for (int side = -1; side <= 1 && base < 0; side += 2) {
                double pb = target + side * 0.01 * i;
                if (!(pb > m->phi_lo + 0.005 && pb < m->phi_hi - 0.005))
                    continue;
                m->phibar = pb;
                for (int k = 0; k < n; k++)
                    phi0[k] = pb;
                fv_run(m, o, phi0, lambda_guess(m, pb), &trial);
                if (trial.converged)
                    base = pb;
            }
        if (base > 0) {
            appendf(path, cap, "; start %.6g%.0s", base, 0);
            double cur = base, step = 0.005, dir = target > base ? 1 : -1;
            while ((target - cur) * dir > 0 && step >= 1e-4) {
                double next = cur + dir * step;
                if ((next - target) * dir > 0)
                    next = target;
                m->phibar = next;
                for (int k = 0; k < n; k++) /* shift the solved profile by the change of mean */
                    phi0[k] = trial.phi[k] + (next - cur);
                struct sf_paper_result save;
                if (sf_paper_result_alloc(&save, n))
                    break;
                copy_result(&save, &trial, n);
                fv_run(m, o, phi0, trial.Lambda, &trial);
                if (trial.converged) {
                    cur = next;
                    step = fmin(step * 1.5, 0.01);
                } else {
                    copy_result(&trial, &save, n);
                    step *= 0.5;
                }
                sf_paper_result_free(&save);
            }
            appendf(path, cap, "; reached %.6g (last step %.2g)", cur, step);
            if (cur == target && trial.converged) {
                copy_result(&best, &trial, n);
            } else {
                /* least squares from the last solved profile, at the target */
                m->phibar = target;
                for (int k = 0; k < n; k++)
                    phi0[k] = trial.phi[k] + (target - cur);
                fv_run(m, o, phi0, trial.Lambda, &trial);
                if (trial.rnorm < best.rnorm)
                    copy_result(&best, &trial, n);
            }
        } else {
            appendf(path, cap, "; no solved start within 0.12 of %.6g%.0s", target, 0);
        }
        m->phibar = target;
    }
    copy_result(r, &best, n);
    sf_paper_evaluate(m, r->phi, r->Lambda, r); /* final state at the target mean */
    r->converged = r->rnorm <= o->tol && fabs(r->mass_error) <= o->mass_tol;
    free(phi0);
    sf_paper_result_free(&trial);
    sf_paper_result_free(&best);
    return SF_OK;
}

/* ---- Lorentzian ansatz ------------------------------------------------------ */

struct lz_ctx {
    const struct sf_paper_model *m;
    int np;
    double *y0;
    double *phi;
    struct sf_paper_result *r;
};

static double poisson(double y, double y0, double b, double L)
{
    double k = 2 * M_PI / L;
    return (M_PI / L) * sinh(k * b) / (cosh(k * b) - cos(k * (y - y0)));
}

static void lz_profile(const struct lz_ctx *c, const gsl_vector *x)
{
    const struct sf_paper_model *m = c->m;
    double mean = 0;
    for (int k = 0; k < m->n; k++) {
        double v = 0;
        for (int j = 0; j < c->np; j++) {
            double a = gsl_vector_get(x, 2 * j), b = exp(gsl_vector_get(x, 2 * j + 1));
            v += a / b * poisson(m->y[k], c->y0[j], b, m->Ly);
        }
        c->phi[k] = v;
        mean += v;
    }
    mean /= m->n;
    for (int k = 0; k < m->n; k++)
        c->phi[k] += m->phibar - mean; /* phi_0: mass conserved by construction */
}

static int lz_f(const gsl_vector *x, void *params, gsl_vector *fvec)
{
    struct lz_ctx *c = params;
    lz_profile(c, x);
    sf_paper_evaluate(c->m, c->phi, gsl_vector_get(x, 2 * c->np), c->r);
    for (int k = 0; k < c->m->n; k++)
        gsl_vector_set(fvec, k, c->r->R[k]);
    return GSL_SUCCESS;
}

enum sf_err sf_paper_solve_lorentzian(struct sf_paper_model *m, const struct sf_paper_options *o, struct sf_paper_result *r,
                                int *n_peaks)
{
    int n = m->n;
    /* peaks where the forcing's derivative vanishes: a zero of the central
     * difference between neighbouring centres, sampled finely */
    int fine = 16 * n, np = 0;
    double *y0 = malloc((size_t)fine * sizeof *y0), *phi = malloc(n * sizeof *phi);
    if (!y0 || !phi) {
        free(y0);
        free(phi);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    double h = m->Ly / fine, gmax = 0;
    double *g = malloc((size_t)fine * sizeof *g);
    if (!g) {
        free(y0);
        free(phi);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    for (int i = 0; i < fine; i++) {
        double y = i * h;
        g[i] = sf_flow_velocity(m->flow, y + 0.5 * h) - sf_flow_velocity(m->flow, y - 0.5 * h);
        gmax = fmax(gmax, fabs(g[i]));
    }
    for (int i = 0; i < fine; i++) {
        double a = g[i], b = g[(i + 1) % fine];
        double y = i * h;
        if (fabs(a) <= 1e-9 * gmax) {
            /* a zero at a sample (simple or double) */
            if (np == 0 || y - y0[np - 1] > 2 * h)
                y0[np++] = y;
        } else if (a * b < 0 && fabs(b) > 1e-9 * gmax) {
            y0[np++] = y + h * a / (a - b);
        }
    }
    free(g);
    if (np >= 2 && y0[np - 1] - y0[0] > m->Ly - 2 * h)
        np--; /* the same zero seen at both ends of the period */
    if (np == 0) {
        free(y0);
        free(phi);
        return sf_err_set(SF_ERR_USAGE, "--solver lorentzian: the forcing's derivative never vanishes");
    }
    *n_peaks = np;
    int p = 2 * np + 1;
    if (p > n) {
        free(y0);
        free(phi);
        return sf_err_set(SF_ERR_USAGE, "--solver lorentzian: %d parameters for %d blocks", p, n);
    }
    struct lz_ctx c = {.m = m, .np = np, .y0 = y0, .phi = phi, .r = r};
    gsl_multifit_nlinear_parameters params = gsl_multifit_nlinear_default_parameters();
    params.trs = gsl_multifit_nlinear_trs_lm;
    gsl_multifit_nlinear_fdf fdf = {.f = lz_f, .df = NULL, .fvv = NULL, .n = (size_t)n, .p = (size_t)p,
                                    .params = &c};
    gsl_multifit_nlinear_workspace *ws =
        gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, (size_t)n, (size_t)p);
    gsl_vector *x = gsl_vector_alloc((size_t)p);
    if (!ws || !x) {
        free(y0);
        free(phi);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    double b0 = m->Ly / (4.0 * np);
    for (int j = 0; j < np; j++) {
        gsl_vector_set(x, 2 * j, 0.02 * b0 * b0 / 10); /* peak ~ a/b^2 = 0.002 */
        gsl_vector_set(x, 2 * j + 1, log(b0));
    }
    gsl_vector_set(x, 2 * np, lambda_guess(m, m->phibar));
    int info = 0;
    gsl_multifit_nlinear_init(x, &fdf, ws);
    gsl_multifit_nlinear_driver((size_t)o->max_iter, 1e-14, 1e-20, 0.0, NULL, NULL, &info, ws);
    gsl_vector *best = gsl_multifit_nlinear_position(ws);
    lz_profile(&c, best);
    sf_paper_evaluate(m, phi, gsl_vector_get(best, 2 * np), r);
    r->iterations = (int)gsl_multifit_nlinear_niter(ws);
    r->converged = r->rnorm <= o->tol && fabs(r->mass_error) <= o->mass_tol;
    gsl_multifit_nlinear_free(ws);
    gsl_vector_free(x);
    free(y0);
    free(phi);
    return SF_OK;
}
