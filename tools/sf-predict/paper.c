/* sf-predict --formulation paper: the paper's discrete problem (SPEC §5.4),
 * kept to reproduce the paper and to show its limits: face-averaged stress
 * with tau = 0 pinned at the forcing's sign changes, velocity integrated from
 * y = 0 (right only for forcings odd about 0). Solvers: finite volume (fv)
 * or the periodic Lorentzian ansatz. */
#include "predict.h"
#include "sf_frame.h"
#include "sf_io.h"
#include "sf_err.h"
#include "sf_table.h"
#include "sf_tool.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static enum sf_err solve_one(struct sf_paper_model *m, const struct opts *o, const struct sf_paper_options *po,
                             const struct sf_paper_result *start, struct sf_paper_result *r, char *path, size_t cap,
                             int *n_peaks)
{
    if (o->solver == 1) return sf_paper_solve_lorentzian(m, po, r, n_peaks);
    return sf_paper_solve_fv(m, po, start, r, path, cap);
}

/* --bands: solve for samples of the law's parameters */
static enum sf_err paper_bands(const struct opts *o, const struct sf_law *law, const struct sf_flow *flow,
                               const struct sf_paper_options *po, const struct sf_paper_result *nominal, struct pr_out *out,
                               struct sf_table *meta)
{
    const int n = out->n, nq = 5;
    struct law_sampler *ls;
    enum sf_err e = law_sampler_create(&ls, law, o->seed);
    if (e) return e;
    double *samples = malloc(sizeof(double) * ((size_t)o->bands * (nq * n + 1)));
    double *lo = malloc(sizeof(double) * (2 * ((size_t)nq * n + 1)));
    struct sf_paper_result r;
    if (!samples || !lo || sf_paper_result_alloc(&r, n)) {
        free(samples), free(lo), law_sampler_free(ls);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    int n_ok = 0, n_fail = 0;
    char path[256];
    double t_bands = sf_tool_now();
    for (int s = 0; s < o->bands && !sf_tool_interrupted(); s++) {
        struct sf_law sl;
        law_sampler_next(ls, &sl);
        struct sf_closure cl;
        struct sf_paper_model m;
        int peaks = 0, ok = 0;
        if (sf_closure_init(&cl, &sl, o->closure) == SF_OK &&
            sf_paper_model_init(&m, &cl, flow, o->Ly, o->dy, o->centring, o->drag, o->phibar, o->phi_lo, o->phi_hi) ==
                SF_OK) {
            if (solve_one(&m, o, po, nominal, &r, path, sizeof path, &peaks) == SF_OK &&
                (r.converged || o->least_squares))
                ok = 1;
            sf_paper_model_free(&m);
        }
        if (!ok) {
            n_fail++;
            continue;
        }
        double *row = samples + (size_t)n_ok * (nq * n + 1);
        for (int k = 0; k < n; k++) {
            row[k] = r.phi[k];
            row[n + k] = r.J[k];
            row[2 * n + k] = r.mu[k];
            row[3 * n + k] = r.Theta[k];
            row[4 * n + k] = r.u[k];
        }
        row[nq * n] = r.Lambda;
        n_ok++;
        if (sf_tool_progress_due()) {
            char eta[32];
            double el = sf_tool_now() - t_bands;
            sf_tool_progress("bands: %d/%d samples (%d failed), %s", s + 1, o->bands, n_fail,
                             sf_tool_eta(el / (s + 1) * (o->bands - s - 1), eta));
        }
    }
    bands_store(o, samples, n_ok, n_fail, nq, n, lo, out, meta);
    free(samples);
    free(lo);
    sf_paper_result_free(&r);
    law_sampler_free(ls);
    return SF_OK;
}

int run_paper(const struct opts *o, const struct sf_law *law, const struct sf_closure *cl,
              const struct sf_flow *shape, struct pr_out *out, struct sf_table *meta)
{
    struct sf_paper_model m;
    enum sf_err e;
    if ((e = sf_paper_model_init(&m, cl, shape, o->Ly, o->dy, o->centring, o->drag, o->phibar, o->phi_lo, o->phi_hi)))
        return sf_log_fail(e);
    int n = m.n;
    struct sf_paper_options po = {.tol = o->tol, .mass_tol = o->mass_tol, .max_iter = o->max_iter,
                            .continuation = o->continuation};
    struct sf_paper_result r;
    if ((e = sf_paper_result_alloc(&r, n))) return sf_log_fail(e);
    char path[512];
    int n_peaks = 0;
    path[0] = '\0';
    if ((e = solve_one(&m, o, &po, NULL, &r, path, sizeof path, &n_peaks))) return sf_log_fail(e);
    int n_gap = 0, n_low = 0, n_clamped = 0, n_zero = 0;
    for (int k = 0; k < n; k++) {
        n_gap += (r.flags[k] & SF_CLOSURE_FLAG_GAP) != 0;
        n_low += (r.flags[k] & SF_CLOSURE_FLAG_LOW) != 0;
        n_clamped += (r.flags[k] & SF_CLOSURE_FLAG_CLAMPED) != 0;
        n_zero += m.s[k] == 0;
    }
    sf_log_verbose("solver: %s; Lambda %.10g, ||R|| %.3g, max |R_k| %.3g, mass error %.3g, %d iterations",
                   path[0] ? path : (o->solver ? "lorentzian" : "fv"), r.Lambda, r.rnorm, r.rmax, r.mass_error,
                   r.iterations);
    if (!r.converged && !o->least_squares) {
        sf_log_error("no solution within tolerance for %s at phi = %g, Ly = %g: ||R|| = %.3g (tolerance %g), "
                     "mass error %.3g, mean phi %.6g; --least-squares gives the best fit",
                     o->forcing, o->phibar, o->Ly, r.rnorm, o->tol, r.mass_error, o->phibar + r.mass_error);
        return 1;
    }
    if (!r.converged)
        sf_log_warn("best fit only (no solution within tolerance): ||R|| = %.3g, mass error %.3g", r.rnorm,
                    r.mass_error);
    if (n_gap) sf_log_info("%d blocks in the branch gap (J pinned at J_switch)", n_gap);
    if (n_low) sf_log_info("%d blocks below the mu maximum (phi < %.6g): non-monotone side", n_low, cl->phi_mu_max);
    if (n_clamped) sf_log_warn("%d blocks outside the admissible set (clamped)", n_clamped);
    if ((e = pr_out_alloc(out, n, o->bands > 0))) return sf_log_fail(e);
    out->dy = m.dy;
    out->Lambda = r.Lambda;
    out->converged = r.converged;
    out->status = r.converged ? "converged" : "best-fit (least squares; NOT a solution)";
    for (int k = 0; k < n; k++) {
        out->y[k] = m.y[k];
        out->phi[k] = r.phi[k];
        out->J[k] = r.J[k];
        out->mu[k] = r.mu[k];
        out->Theta[k] = r.Theta[k];
        out->u[k] = r.u[k];
        out->uinf[k] = r.uinf[k];
        out->sign[k] = m.s[k];
        out->tau[k] = m.s[k] * r.mu[k];
        out->branch[k] = r.branch[k];
        out->flags[k] = r.flags[k];
    }
    sf_table_add_metaf(meta, "formulation", "paper (the paper's discrete problem: face-averaged stress, "
                                  "tau = 0 at the forcing's sign changes, u from y = 0)");
    sf_table_add_metaf(meta, "solver", "%s", o->solver ? "lorentzian (periodic Lorentzian ansatz)"
                                              : "fv (finite volume, Levenberg-Marquardt, logistic bounds)");
    if (o->solver) sf_table_add_number(meta, "lorentzian_peaks", n_peaks);
    else sf_table_add_metaf(meta, "solve_path", "%s", path);
    sf_table_add_metaf(meta, "centring", "%s", o->centring == SF_PAPER_CENTRE_HALF ? "half ((k+1/2) width)" : "integer (k width)");
    sf_table_add_metaf(meta, "velocity", "midpoint cumulative from y = 0");
    sf_table_add_number(meta, "phi_lo", o->phi_lo);
    sf_table_add_number(meta, "phi_hi", o->phi_hi);
    sf_table_add_number(meta, "tolerance", o->tol);
    sf_table_add_number(meta, "mass_tolerance", o->mass_tol);
    sf_table_add_number(meta, "max_iter", o->max_iter);
    sf_table_add_metaf(meta, "continuation", "%s", o->continuation ? "on" : "off");
    sf_table_add_metaf(meta, "least_squares", "%s", o->least_squares ? "on" : "off");
    sf_table_add_number(meta, "Lambda", r.Lambda);
    sf_table_add_number(meta, "residual_norm", r.rnorm);
    sf_table_add_number(meta, "residual_max", r.rmax);
    sf_table_add_number(meta, "mass_error", r.mass_error);
    sf_table_add_number(meta, "iterations", r.iterations);
    sf_table_add_number(meta, "n_gap_blocks", n_gap);
    sf_table_add_number(meta, "n_low_blocks", n_low);
    sf_table_add_number(meta, "n_clamped_blocks", n_clamped);
    sf_table_add_number(meta, "n_zero_sign_blocks", n_zero);
    sf_table_add_metaf(meta, "flags", "1 = gap (J pinned), 2 = below the mu maximum, 4 = clamped");
    if (o->bands && (e = paper_bands(o, law, shape, &po, &r, out, meta))) return sf_log_fail(e);
    sf_paper_result_free(&r);
    sf_paper_model_free(&m);
    return 0;
}

/* --derive-forcing (paper formulation): the forcing y u (Lambda = 1) that
 * balances the phi(y) of a table, for manufactured solutions */
int derive_forcing(const struct opts *o, const struct sf_closure *cl, const struct sf_flow *flow)
{
    struct sf_table t;
    memset(&t, 0, sizeof t);
    enum sf_err e = sf_table_read(o->derive, &t);
    if (e) return sf_log_fail(sf_err_wrap(e, "--derive-forcing"));
    int cy = sf_table_column(&t, "y"), cp = sf_table_column(&t, "phi");
    struct sf_paper_model m;
    if (cy < 0 || cp < 0) {
        sf_table_free(&t);
        return sf_log_fail(sf_err_set(SF_ERR_FORMAT, "%s: needs columns y and phi", o->derive));
    }
    if ((e = sf_paper_model_init(&m, cl, flow, o->Ly, o->dy, o->centring, o->drag, 0.5, o->phi_lo, o->phi_hi))) {
        sf_table_free(&t);
        return sf_log_fail(e);
    }
    if (t.n_rows != (size_t)m.n) {
        sf_table_free(&t);
        sf_paper_model_free(&m);
        return sf_log_fail(sf_err_set(SF_ERR_FORMAT, "%s: %zu rows, expected one per block (%d)", o->derive,
                                      t.n_rows, m.n));
    }
    double *phi = malloc(m.n * sizeof *phi), *Lf = malloc(m.n * sizeof *Lf);
    int bad = !phi || !Lf;
    for (int k = 0; !bad && k < m.n; k++) {
        phi[k] = sf_table_get(&t, k, cp);
        if (!(fabs(sf_table_get(&t, k, cy) - m.y[k]) < 1e-9 * m.Ly) || !(phi[k] > 0 && phi[k] < 1)) bad = 1;
    }
    if (bad) {
        free(phi);
        free(Lf);
        sf_table_free(&t);
        sf_paper_model_free(&m);
        return sf_log_fail(sf_err_set(SF_ERR_FORMAT, "%s: rows must be the block centres in order with 0 < phi < 1",
                                      o->derive));
    }
    sf_paper_balancing_forcing(&m, phi, Lf);
    struct sf_outfile out;
    if (sf_table_path_is_h5(o->output))
        e = sf_err_set(SF_ERR_USAGE, "--derive-forcing: writes a two-column text file (y u), not HDF5: '%s'", o->output);
    if (e || (e = sf_outfile_open(&out, o->output))) return sf_log_fail(e);
    fprintf(out.fp, "# forcing that balances the phi(y) of %s (Lambda = 1)\n", o->derive);
    write_history(out.fp);
    for (int k = 0; k < m.n; k++) fprintf(out.fp, "%.17g\t%.17g\n", m.y[k], Lf[k]);
    free(phi);
    free(Lf);
    sf_table_free(&t);
    sf_paper_model_free(&m);
    if ((e = sf_outfile_commit(&out))) return sf_log_fail(e);
    return 0;
}
