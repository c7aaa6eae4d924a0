/* sf-predict --formulation flow (the default): the well-posed problem of
 * common/sf_predict.h, in which the momentum balance sets the stress and the
 * flow decides where it vanishes. */
#include "predict.h"

#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include "sf_err.h"
#include "sf_predict.h"
#include "sf_tool.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MAX_SOLUTIONS 8

/* the solution over the full period (a quarter solve expanded by symmetry) */
static void expand(const struct sf_predict_problem *p, const struct sf_predict_solution *s, int n_full,
                   double *phi, double *J, double *mu, double *Theta, double *u, double *tau, int *branch, int *flags)
{
    for (int k = 0; k < n_full; k++) {
        double y = (k + 0.5) * p->dy;
        if (!p->quarter) {
            phi[k] = s->phi[k], J[k] = s->J[k], mu[k] = s->mu[k], Theta[k] = s->Theta[k], u[k] = s->u[k];
            tau[k] = s->tau[k];
            if (branch) branch[k] = s->branch[k], flags[k] = s->flags[k];
            continue;
        }
        phi[k] = sf_predict_quarter_value(p, s->phi, y, 1);
        J[k] = sf_predict_quarter_value(p, s->J, y, 1);
        mu[k] = sf_predict_quarter_value(p, s->mu, y, 1);
        Theta[k] = sf_predict_quarter_value(p, s->Theta, y, 1);
        u[k] = sf_predict_quarter_value(p, s->u, y, 0);
        tau[k] = sf_predict_quarter_value(p, s->tau, y, -1);
        if (branch) {
            /* the quarter block that maps to y (the mirrors of sf_predict_quarter_value) */
            double yy = y;
            if (yy > 0.5 * p->Ly) yy = p->Ly - yy;
            if (yy > 0.25 * p->Ly) yy = 0.5 * p->Ly - yy;
            int q = (int)floor(yy / p->dy);
            if (q >= p->n) q = p->n - 1;
            branch[k] = s->branch[q];
            flags[k] = s->flags[q];
        }
    }
}

/* hom != NULL: the homogeneous laws, else the relations' closure cl */
static enum sf_err flow_problem(const struct opts *o, const struct sf_closure *cl, const struct sf_hom_law *hom,
                                const struct sf_flow *shape, struct sf_predict_law *pl, struct sf_predict_problem *p)
{
    double lo = o->have_phi_lo ? o->phi_lo : 0, hi = o->have_phi_hi ? o->phi_hi : 0;
    enum sf_err e = hom ? sf_predict_law_init_hom(pl, hom, lo, hi) : sf_predict_law_init(pl, cl, lo, hi);
    if (e) return e;
    return sf_predict_problem_init(p, pl, shape, o->Ly, o->dy, o->drag, o->phibar, o->quarter);
}

/* --bands: every sample solved from the nominal solution */
/* samples of the homogeneous laws from their covariance */
struct hom_sampler {
    struct sf_hom_law h;
    gsl_matrix *L;
    int idx[8], np;
    gsl_rng *rng;
};

static enum sf_err hom_sampler_init(struct hom_sampler *hs, const struct sf_hom_law *h, double cov[8][8],
                                    unsigned long seed)
{
    memset(hs, 0, sizeof *hs);
    hs->h = *h;
    for (int i = 0; i < 8; i++)
        if (cov[i][i] > 0) hs->idx[hs->np++] = i;
    if (!hs->np) return sf_err_set(SF_ERR_USAGE, "--bands: the homogeneous laws have no uncertainties");
    hs->L = gsl_matrix_alloc(hs->np, hs->np);
    hs->rng = gsl_rng_alloc(gsl_rng_mt19937);
    if (!hs->L || !hs->rng) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    for (int a = 0; a < hs->np; a++)
        for (int b = 0; b < hs->np; b++) gsl_matrix_set(hs->L, a, b, cov[hs->idx[a]][hs->idx[b]]);
    if (gsl_linalg_cholesky_decomp1(hs->L)) {
        /* not positive definite: the diagonal alone */
        for (int a = 0; a < hs->np; a++)
            for (int b = 0; b < hs->np; b++)
                gsl_matrix_set(hs->L, a, b, a == b ? sqrt(cov[hs->idx[a]][hs->idx[a]]) : 0);
        sf_log_warn("--bands: the homogeneous laws' covariance is not positive definite; sampling their sigmas alone");
    }
    gsl_rng_set(hs->rng, seed);
    return SF_OK;
}

static void hom_sampler_next(struct hom_sampler *hs, struct sf_hom_law *out)
{
    double xi[8], v[8] = {hs->h.phi_J, hs->h.c_phi, hs->h.x_phi, hs->h.mu_J, hs->h.c_mu, hs->h.x_mu, hs->h.c_Theta,
                          hs->h.x_Theta};
    for (int a = 0; a < hs->np; a++) xi[a] = gsl_ran_gaussian(hs->rng, 1.0);
    for (int a = 0; a < hs->np; a++) {
        double d = 0;
        for (int c = 0; c <= a; c++) d += gsl_matrix_get(hs->L, a, c) * xi[c];
        v[hs->idx[a]] += d;
    }
    *out = (struct sf_hom_law){v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]};
}

static void hom_sampler_free(struct hom_sampler *hs)
{
    if (hs->L) gsl_matrix_free(hs->L);
    if (hs->rng) gsl_rng_free(hs->rng);
}

static enum sf_err flow_bands(const struct opts *o, const struct sf_law *law, const struct sf_flow *shape,
                              const struct sf_predict_options *po, const struct sf_predict_solution *nominal,
                              const struct sf_hom_law *hom, double hcov[8][8], struct pr_out *out,
                              struct sf_table *meta)
{
    const int n = out->n, nq = 5;
    struct law_sampler *ls = NULL;
    struct hom_sampler hs;
    memset(&hs, 0, sizeof hs);
    enum sf_err e = hom ? hom_sampler_init(&hs, hom, hcov, o->seed) : law_sampler_create(&ls, law, o->seed);
    if (e) {
        hom_sampler_free(&hs);
        return e;
    }
    double *samples = malloc(sizeof(double) * ((size_t)o->bands * (nq * n + 1)));
    double *lo = malloc(sizeof(double) * (2 * ((size_t)nq * n + 1)));
    double *tmp = malloc(sizeof(double) * 6 * (size_t)n);
    if (!samples || !lo || !tmp) {
        free(samples), free(lo), free(tmp), law_sampler_free(ls), hom_sampler_free(&hs);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    int n_ok = 0, n_fail = 0;
    struct sf_predict_options bo = *po;
    bo.starts = 1;
    double t_bands = sf_tool_now();
    for (int s = 0; s < o->bands && !sf_tool_interrupted(); s++) {
        struct sf_law sl;
        struct sf_hom_law hl;
        struct sf_closure cl;
        if (hom) hom_sampler_next(&hs, &hl);
        else law_sampler_next(ls, &sl);
        struct sf_predict_law pl;
        struct sf_predict_problem p;
        struct sf_predict_solution r;
        int ok = 0;
        if ((hom || sf_closure_init(&cl, &sl, o->closure) == SF_OK) &&
            flow_problem(o, &cl, hom ? &hl : NULL, shape, &pl, &p) == SF_OK) {
            if (p.n == nominal->n && sf_predict_solution_alloc(&r, p.n) == SF_OK) {
                if (sf_predict_solve_from(&p, &bo, nominal->x, &r) == SF_OK && !r.converged && bo.continuation) {
                    struct sf_predict_solution all[1];
                    int n_all = 0;
                    char path[256];
                    if (sf_predict_solution_alloc(&all[0], p.n) == SF_OK) {
                        sf_predict_solve(&p, &bo, &r, all, 1, &n_all, path, sizeof path);
                        sf_predict_solution_free(&all[0]);
                    }
                }
                if (r.converged || (o->least_squares && isfinite(r.rnorm))) {
                    ok = 1;
                    double *row = samples + (size_t)n_ok * (nq * n + 1);
                    expand(&p, &r, n, row, row + n, row + 2 * n, row + 3 * n, row + 4 * n, tmp, NULL, NULL);
                    row[nq * n] = r.Lambda;
                }
                sf_predict_solution_free(&r);
            }
            sf_predict_problem_free(&p);
        }
        if (ok) n_ok++;
        else n_fail++;
        if (sf_tool_progress_due()) {
            char eta[32];
            double el = sf_tool_now() - t_bands;
            sf_tool_progress("bands: %d/%d samples (%d failed), %s", s + 1, o->bands, n_fail,
                             sf_tool_eta(el / (s + 1) * (o->bands - s - 1), eta));
        }
    }
    bands_store(o, samples, n_ok, n_fail, nq, n, lo, out, meta);
    /* each sample's velocity, so that a comparison can band J the way it
     * measures it (from block velocities), not by the local J's quantiles */
    if (n_ok >= 2 && (out->band_u = malloc(sizeof(double) * (size_t)n_ok * n))) {
        for (int s = 0; s < n_ok; s++)
            memcpy(out->band_u + (size_t)s * n, samples + (size_t)s * (nq * n + 1) + 4 * n, sizeof(double) * n);
        out->n_band = n_ok;
    }
    free(samples);
    free(lo);
    free(tmp);
    law_sampler_free(ls);
    hom_sampler_free(&hs);
    return SF_OK;
}

static void write_all(const struct opts *o, const struct sf_predict_problem *p, struct sf_predict_solution *all,
                      int n_all, int n_full);

int run_flow(const struct opts *o, const struct sf_law *law, const struct sf_closure *cl, const struct sf_flow *shape,
             struct pr_out *out, struct sf_table *meta)
{
    struct sf_predict_law pl;
    struct sf_predict_problem p;
    struct sf_hom_law hom;
    double hcov[8][8];
    enum sf_err e;
    if (o->hom_form && (e = sf_hom_law_from_law(law, &hom, hcov))) return sf_log_fail(sf_err_wrap(e, "--closure-form homogeneous"));
    if ((e = flow_problem(o, cl, o->hom_form ? &hom : NULL, shape, &pl, &p))) return sf_log_fail(e);
    struct sf_predict_options po;
    sf_predict_options_defaults(&po);
    po.tol = o->tol;
    po.max_iter = o->max_iter;
    po.starts = o->starts;
    po.continuation = o->continuation;
    po.lm_fallback = o->least_squares;
    struct sf_predict_solution s, all[MAX_SOLUTIONS];
    int n_alloc = 0;
    if ((e = sf_predict_solution_alloc(&s, p.n))) return sf_log_fail(e);
    for (; n_alloc < MAX_SOLUTIONS; n_alloc++)
        if ((e = sf_predict_solution_alloc(&all[n_alloc], p.n))) return sf_log_fail(e);
    char path[1024];
    int n_all = 0;
    if ((e = sf_predict_solve(&p, &po, &s, all, MAX_SOLUTIONS, &n_all, path, sizeof path))) return sf_log_fail(e);
    int n_full = p.quarter ? 4 * p.n : p.n;
    int admissible = sf_predict_admissible(&p, &s);
    sf_log_verbose("solve: %s; Lambda %.10g, ||R|| %.3g, %d core blocks, %d beyond mu_max", path, s.Lambda, s.rnorm,
                   s.n_core, s.n_beyond);
    if (!s.converged) {
        char why[256];
        if (s.n_beyond)
            snprintf(why, sizeof why, "the forcing needs |sigma_xy|/P above the law's largest mu = %.4g (at phi_lo = "
                                      "%.6g) in %d blocks", pl.mu_max, pl.phi_lo, s.n_beyond);
        else
            snprintf(why, sizeof why, "||R|| = %.3g (tolerance %g)", s.rnorm, o->tol);
        if (!o->least_squares) {
            sf_log_error("no admissible solution for %s at phi = %g, Ly = %g: %s; --least-squares writes the best "
                         "fit, labelled", o->forcing, o->phibar, o->Ly, why);
            return 1;
        }
        sf_log_warn("best fit only (no admissible solution): %s", why);
    } else if (!admissible) {
        sf_log_warn("the solution is not admissible: odd-even ratio %.3g, symmetry defect %.3g", s.odd_even,
                    s.symmetry_defect);
    }
    if (n_all > 1)
        sf_log_warn("%d distinct solutions (max |dphi| > 1e-6); the table holds the first (from the Newtonian "
                    "start)%s", n_all, o->all_solutions ? "" : "; --all-solutions FILE writes every one");
    if (o->all_solutions) write_all(o, &p, all, n_all < MAX_SOLUTIONS ? n_all : MAX_SOLUTIONS, n_full);
    if (s.n_core) sf_log_info("%d blocks in the core (|sigma_xy|/P < mu_min = %.4g: relation (1) at phi_hi)", s.n_core,
                              pl.mu_min);

    if ((e = pr_out_alloc(out, n_full, o->bands > 0))) return sf_log_fail(e);
    out->dy = p.dy;
    out->Lambda = s.Lambda;
    out->converged = s.converged;
    out->status = s.converged ? (admissible ? "converged" : "converged (NOT admissible)")
                              : "best-fit (least squares; NOT a solution)";
    expand(&p, &s, n_full, out->phi, out->J, out->mu, out->Theta, out->u, out->tau, out->branch, out->flags);
    struct sf_flow f = *shape;
    for (int k = 0; k < n_full; k++) {
        out->y[k] = (k + 0.5) * p.dy;
        out->uinf[k] = s.Lambda * sf_flow_velocity(&f, out->y[k]);
        out->sign[k] = out->tau[k] > 0 ? 1 : (out->tau[k] < 0 ? -1 : 0);
    }
    double smin = NAN, smax = NAN;
    if (o->conditioning > 0 || (o->conditioning < 0 && sf_predict_unknowns(&p) <= 401)) {
        if ((e = sf_predict_singular_values(&p, s.x, &smin, &smax))) return sf_log_fail(e);
        sf_log_verbose("Jacobian singular values: smallest %.4g, largest %.4g", smin, smax);
    }
    sf_table_add_metaf(meta, "formulation", "flow (the momentum balance sets the stress; staggered: tau, phi in blocks, u on faces)");
    if (o->hom_form)
        sf_table_add_metaf(meta, "closure_form", "homogeneous (phi = %.9g - %.9g J^%.9g, mu = %.9g + %.9g J^%.9g, Theta = %.9g J^%.9g)",
                 hom.phi_J, hom.c_phi, hom.x_phi, hom.mu_J, hom.c_mu, hom.x_mu, hom.c_Theta, hom.x_Theta);
    else
        sf_table_add_metaf(meta, "closure_form", "relations (1)-(3)");
    sf_table_add_metaf(meta, "domain", "%s", p.quarter ? "quarter (y in [0, Ly/4], mirror conditions; written over the period)"
                                             : "full (periodic)");
    sf_table_add_metaf(meta, "solve_path", "%s", path);
    sf_table_add_number(meta, "phi_lo", pl.phi_lo);
    sf_table_add_number(meta, "phi_hi", pl.phi_hi);
    sf_table_add_number(meta, "mu_min", pl.mu_min);
    sf_table_add_number(meta, "mu_max", pl.mu_max);
    sf_table_add_metaf(meta, "core", "|tau| < mu_min: phi = phi_hi, J = %.17g |tau| (J(phi_hi)/mu_min), Theta = Theta(phi_hi)",
             pl.core_slope);
    sf_table_add_number(meta, "tolerance", o->tol);
    sf_table_add_number(meta, "max_iter", o->max_iter);
    sf_table_add_number(meta, "starts", o->starts);
    sf_table_add_metaf(meta, "continuation", "%s", o->continuation ? "on" : "off");
    sf_table_add_metaf(meta, "least_squares", "%s", o->least_squares ? "on" : "off");
    sf_table_add_metaf(meta, "velocity", "on the faces (k+1) width, offset by the global drag balance; u = mean of a block's faces");
    sf_table_add_number(meta, "Lambda", s.Lambda);
    sf_table_add_number(meta, "P_over_eta_kappa", 1.0 / s.Lambda);
    sf_table_add_number(meta, "residual_norm", s.rnorm);
    sf_table_add_number(meta, "residual_max", s.rmax);
    sf_table_add_number(meta, "mass_error", s.mass_error);
    sf_table_add_number(meta, "iterations", s.iterations);
    sf_table_add_number(meta, "solutions", n_all);
    sf_table_add_metaf(meta, "admissible", "%s", admissible ? "yes" : "no");
    sf_table_add_number(meta, "periodicity_defect", s.periodicity_defect);
    sf_table_add_number(meta, "symmetry_defect", s.symmetry_defect < 0 ? NAN : s.symmetry_defect); /* - : no symmetry to test */
    sf_table_add_number(meta, "odd_even_ratio", s.odd_even);
    sf_table_add_number(meta, "smallest_singular_value", smin);
    sf_table_add_number(meta, "largest_singular_value", smax);
    char zeros[512] = "";
    for (int i = 0; i < s.n_zero && i < 16; i++) {
        size_t l = strlen(zeros);
        snprintf(zeros + l, sizeof zeros - l, "%s%.6g", i ? " " : "", s.zero[i]);
    }
    sf_table_add_metaf(meta, "zero_stress_y", "%s", s.n_zero ? zeros : "-");
    sf_table_add_number(meta, "n_core_blocks", s.n_core);
    sf_table_add_number(meta, "n_beyond_blocks", s.n_beyond);
    sf_table_add_metaf(meta, "flags", "1 = gap (J pinned), 2 = below the closure's mu maximum, 4 = clamped, 8 = core, 16 = beyond mu_max");
    sf_table_add_metaf(meta, "branch_codes", "1, 2, 3 = gap: the closure's; 4 = core");
    if (o->bands && (e = flow_bands(o, law, shape, &po, &s, o->hom_form ? &hom : NULL, hcov, out, meta)))
        return sf_log_fail(e);
    sf_predict_solution_free(&s);
    for (int i = 0; i < n_alloc; i++) sf_predict_solution_free(&all[i]);
    sf_predict_problem_free(&p);
    return 0;
}

#include "sf_io.h"
#include "sf_table.h"

/* --all-solutions: every distinct converged solution, one block per row */
static void write_all(const struct opts *o, const struct sf_predict_problem *p, struct sf_predict_solution *all,
                      int n_all, int n_full)
{
    struct sf_table_out out;
    if (sf_table_out_open(&out, o->all_solutions, "solutions")) {
        sf_log_fail(sf_err_wrap(SF_ERR_IO, "--all-solutions"));
        return;
    }
    double *buf = malloc(sizeof(double) * 6 * (size_t)n_full);
    if (!buf) {
        sf_table_out_abort(&out);
        return;
    }
    sf_table_write_magic(out.fp);
    sf_table_write_meta(out.fp, "tool", "sf-predict");
    sf_table_write_meta(out.fp, "kind", "all solutions");
    write_history(out.fp);
    static const char *names[] = {"solution", "y", "phi", "J", "mu", "Theta", "u", "Lambda", "admissible"};
    static const char *units[] = {"-", "a", "-", "-", "-", "-", "aP/eta", "-", "-"};
    sf_table_write_columns(out.fp, 9, names, units);
    for (int i = 0; i < n_all; i++) {
        double *phi = buf, *J = buf + n_full, *mu = J + n_full, *Th = mu + n_full, *u = Th + n_full, *tau = u + n_full;
        expand(p, &all[i], n_full, phi, J, mu, Th, u, tau, NULL, NULL);
        int adm = sf_predict_admissible(p, &all[i]);
        for (int k = 0; k < n_full; k++) {
            double row[9] = {i, (k + 0.5) * p->dy, phi[k], J[k], mu[k], Th[k], u[k], all[i].Lambda, adm};
            sf_table_write_row(out.fp, 9, row);
        }
    }
    free(buf);
    if (sf_table_out_commit(&out)) sf_log_fail(sf_err_wrap(SF_ERR_IO, "--all-solutions"));
}
