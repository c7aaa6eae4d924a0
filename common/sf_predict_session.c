/* sf_predict_session: one whole sf-predict run without the command line
 * (sf_predict_session.h). Moved from tools/sf-predict (main.c, flow.c,
 * paper.c) unchanged in what it computes, logs and writes. */
#include "sf_predict_session.h"
#include "sf_frame.h"
#include "sf_io.h"
#include "sf_parse.h"
#include "sf_predict.h"
#include "sf_tool.h"

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define PROG "sf-predict"

/* the forcing names of the registered flows, "sin, sin3" (sep ", ") or "sin|sin3" */
const char *sf_predict_forcing_names(char *buf, size_t size, const char *sep)
{
    size_t len = 0;
    buf[0] = '\0';
    for (size_t i = 0; i < sf_flow_count() && len < size; i++) {
        const char *name = sf_flow_get(i)->forcing;
        if (!name) continue;
        int w = snprintf(buf + len, size - len, "%s%s", len ? sep : "", name);
        if (w > 0) len += (size_t)w;
    }
    return buf;
}


/* ---- small shared pieces ------------------------------------------------------ */

static enum sf_err pr_out_alloc(struct sf_predict_output *o, int n, int bands)
{
    memset(o, 0, sizeof *o);
    o->n = n;
    o->y = calloc((size_t)(9 + (bands ? 10 : 0)) * n, sizeof *o->y);
    o->branch = calloc(2 * (size_t)n, sizeof *o->branch);
    if (!o->y || !o->branch) {
        free(o->y), free(o->branch);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    double *p = o->y + n;
    double **f[] = {&o->phi, &o->J, &o->mu, &o->Theta, &o->u, &o->uinf, &o->sign, &o->tau};
    for (int i = 0; i < 8; i++, p += n) *f[i] = p;
    o->have_bands = bands;
    if (bands)
        for (int q = 0; q < 5; q++) {
            o->lo[q] = p, p += n;
            o->hi[q] = p, p += n;
        }
    o->flags = o->branch + n;
    return SF_OK;
}

static void pr_out_free(struct sf_predict_output *o)
{
    free(o->band_u);
    free(o->y);
    free(o->branch);
    memset(o, 0, sizeof *o);
}

struct law_sampler;
static void law_sampler_free(struct law_sampler *ls);

struct law_sampler {
    struct sf_law law;
    int idx[SF_LAW_N_PARAMS], np;
    gsl_matrix *C;
    gsl_rng *rng;
};

static enum sf_err law_sampler_create(struct law_sampler **out, const struct sf_law *law, unsigned long seed)
{
    struct law_sampler *ls = calloc(1, sizeof *ls);
    if (!ls) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    ls->law = *law;
    int have_cov = 0;
    for (int i = 0; i < SF_LAW_N_PARAMS; i++)
        for (int j = 0; j < SF_LAW_N_PARAMS; j++)
            if (law->covariance[i][j] != 0) have_cov = 1;
    for (int i = 0; i < SF_LAW_N_PARAMS; i++)
        if ((have_cov ? law->covariance[i][i] : law->sigma[i] * law->sigma[i]) > 0) ls->idx[ls->np++] = i;
    if (ls->np == 0) {
        free(ls);
        return sf_err_set(SF_ERR_USAGE, "--bands: the law has no uncertainties (all sigma 0)");
    }
    ls->C = gsl_matrix_alloc(ls->np, ls->np);
    ls->rng = gsl_rng_alloc(gsl_rng_mt19937);
    if (!ls->C || !ls->rng) {
        law_sampler_free(ls);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    for (int a = 0; a < ls->np; a++)
        for (int c = 0; c < ls->np; c++)
            gsl_matrix_set(ls->C, a, c,
                           have_cov ? law->covariance[ls->idx[a]][ls->idx[c]]
                                    : (a == c ? law->sigma[ls->idx[a]] * law->sigma[ls->idx[a]] : 0));
    if (gsl_linalg_cholesky_decomp1(ls->C)) {
        law_sampler_free(ls);
        return sf_err_set(SF_ERR_USAGE, "--bands: the law's covariance matrix is not positive definite");
    }
    gsl_rng_set(ls->rng, seed);
    *out = ls;
    return SF_OK;
}

static void law_sampler_next(struct law_sampler *ls, struct sf_law *out)
{
    double xi[SF_LAW_N_PARAMS];
    for (int a = 0; a < ls->np; a++) xi[a] = gsl_ran_gaussian(ls->rng, 1.0);
    sf_law_init(out);
    memcpy(out->value, ls->law.value, sizeof out->value);
    out->continuous = ls->law.continuous;
    for (int a = 0; a < ls->np; a++) {
        double d = 0;
        for (int c = 0; c <= a; c++) d += gsl_matrix_get(ls->C, a, c) * xi[c];
        out->value[ls->idx[a]] += d;
    }
}

static void law_sampler_free(struct law_sampler *ls)
{
    if (!ls) return;
    gsl_matrix_free(ls->C);
    gsl_rng_free(ls->rng);
    free(ls);
}

/* --model-error phi=X,J=Y,mu=Z: one sigma of the law's discrepancy, absolute
 * in phi, in ln J and ln mu (each optional; >= 0) */
enum sf_err sf_predict_parse_model_error(const char *arg, double out[3])
{
    static const char *names[3] = {"phi", "J", "mu"};
    char buf[256];
    if (strlen(arg) >= sizeof buf) {
        return sf_err_set(SF_ERR_USAGE, "--model-error: '%s' is too long", arg);
    }
    strcpy(buf, arg);
    out[0] = out[1] = out[2] = 0;
    for (char *save = NULL, *t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
        char *eq = strchr(t, '=');
        int k = -1;
        if (eq) {
            *eq = '\0';
            for (int i = 0; i < 3; i++)
                if (!strcmp(t, names[i])) k = i;
        }
        if (k < 0) {
            return sf_err_set(SF_ERR_USAGE, "--model-error: expected phi=X, J=Y or mu=Z (comma-separated), got '%s'", t);
        }
        enum sf_err e = sf_parse_double(eq + 1, 0, 10, "--model-error", &out[k]);
        if (e) return e;
    }
    return SF_OK;
}

/* the model error added to the bands in quadrature: absolute in phi, in
 * the logarithm for J and mu (sf_compare_widen_band) */
static void widen_bands(struct sf_predict_output *r, const double err[3], double zq)
{
    double *nom[3] = {r->phi, r->J, r->mu};
    for (int q = 0; q < 3; q++)
        for (int k = 0; k < r->n; k++) sf_compare_widen_band(nom[q][k], zq * err[q], q > 0, &r->lo[q][k], &r->hi[q][k]);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void band_quantiles(const double *samples, int n_ok, int w, double level, double *lo, double *hi)
{
    double *col = n_ok >= 2 ? malloc((size_t)n_ok * sizeof *col) : NULL;
    for (int q = 0; q < w; q++) {
        if (!col) {
            lo[q] = hi[q] = NAN; /* written as undefined */
            continue;
        }
        for (int s = 0; s < n_ok; s++) col[s] = samples[(size_t)s * w + q];
        qsort(col, (size_t)n_ok, sizeof *col, cmp_double);
        lo[q] = gsl_stats_quantile_from_sorted_data(col, 1, (size_t)n_ok, 0.5 * (1 - level));
        hi[q] = gsl_stats_quantile_from_sorted_data(col, 1, (size_t)n_ok, 0.5 * (1 + level));
    }
    free(col);
}

/* the progress line of the band sampling, after sample s of n (started at t0) */
static void bands_progress(int s, int n, int n_fail, double t0)
{
    if (!sf_tool_progress_due()) return;
    char eta[32];
    double el = sf_tool_now() - t0;
    sf_tool_progress("bands: %d/%d samples (%d failed), %s", s + 1, n, n_fail, sf_tool_eta(el / (s + 1) * (n - s - 1), eta));
}

static void bands_store(const struct sf_predict_request *o, const double *samples, int n_ok, int n_fail, int nq, int n, double *buf,
                 struct sf_predict_output *out, struct sf_table *meta)
{
    double *lo = buf, *hi = buf + nq * n + 1;
    if (n_ok < 2) sf_log_warn("--bands: only %d of %d samples solved; bands undefined", n_ok, o->bands);
    band_quantiles(samples, n_ok, nq * n + 1, o->band_level, lo, hi);
    for (int q = 0; q < nq; q++)
        for (int k = 0; k < n; k++) {
            out->lo[q][k] = lo[q * n + k];
            out->hi[q][k] = hi[q * n + k];
        }
    sf_table_add_number(meta, "bands", o->bands);
    sf_table_add_number(meta, "bands_seed", (double)o->seed);
    sf_table_add_number(meta, "bands_solved", n_ok);
    sf_table_add_number(meta, "bands_failed", n_fail);
    sf_table_add_metaf(meta, "bands_quantiles", "%.4g %.4g (central %.4g)", 0.5 * (1 - o->band_level), 0.5 * (1 + o->band_level),
             o->band_level);
    sf_table_add_number(meta, "Lambda_lo", lo[nq * n]);
    sf_table_add_number(meta, "Lambda_hi", hi[nq * n]);
}

/* this command's "# history" line */
static void write_history(FILE *fp, const struct sf_predict_request *r)
{
    struct sf_table h = {0};
    if (sf_table_add_history(&h, NULL, r->argc, r->argv) == SF_OK) sf_table_write_header(fp, &h);
    sf_table_free(&h);
}


/* sin | sin3 | N:A[:P],... | a table file (two columns y u: sf_flow_read_table) */
enum sf_err sf_predict_make_forcing(const char *spec, double Ly, struct sf_flow *flow)
{
    const struct sf_flow_desc *d = sf_flow_forcing(spec);
    if (d) {
        sf_flow_init(flow, d, 1.0, Ly);
        return SF_OK;
    }
    if (strchr(spec, ':') && access(spec, F_OK) != 0) {
        sf_flow_init(flow, &sf_flow_harmonics, 1.0, Ly);
        return sf_flow_set_harmonics(flow, spec, "--forcing");
    }
    char names[128];
    if (access(spec, F_OK) != 0)
        return sf_err_set(SF_ERR_USAGE, "--forcing: expected %s, harmonics N:A[:P],... or a file of two columns "
                                        "y u, got '%s' (no such name or file)", sf_predict_forcing_names(names, sizeof names, ", "), spec);
    sf_flow_init(flow, &sf_flow_table, 1.0, Ly);
    return sf_err_wrap(sf_flow_read_table(flow, spec), "--forcing");
}

/* --compare: the case comes from the profile's header; explicit options must agree */
static enum sf_err case_from_profile(struct sf_predict_request *o, const struct sf_profile *pr, struct sf_flow *flow,
                                     int *have_flow)
{
    if (o->have_Ly && fabs(o->Ly - pr->Ly) > 1e-9 * pr->Ly)
        return sf_err_set(SF_ERR_USAGE, "--compare: %s is for Ly = %g, not --Ly %g", pr->path, pr->Ly, o->Ly);
    o->Ly = pr->Ly;
    /* a box of N spheres reaches a nominal phi only to within one sphere:
     * allow the volume fraction of one large sphere (radius 1.4 a) */
    double Lx = NAN, Lz = NAN, tol_phi = 1e-3;
    enum sf_err e = sf_table_meta_number(&pr->t, pr->path, "Lx", &Lx); /* optional: absent, the default */
    if (e && e != SF_EOF) return sf_err_wrap(e, "--compare");
    e = sf_table_meta_number(&pr->t, pr->path, "Lz", &Lz);
    if (e && e != SF_EOF) return sf_err_wrap(e, "--compare");
    if (Lx > 0 && Lz > 0)
        tol_phi = 4.0 / 3.0 * M_PI * 1.4 * 1.4 * 1.4 / (Lx * pr->Ly * Lz);
    if (o->have_phi && fabs(o->phibar - pr->phibar) > tol_phi)
        return sf_err_set(SF_ERR_USAGE, "--compare: %s has mean phi %.6g, not --phi %g (omit --phi to take the "
                                        "profile's)", pr->path, pr->phibar, o->phibar);
    if (!o->have_phi) o->phibar = pr->phibar;
    if (o->have_dy) {
        double r = pr->width / o->dy;
        if (fabs(r - floor(r + 0.5)) > 1e-9 * r || r < 0.5)
            return sf_err_set(SF_ERR_USAGE, "--compare: %s has blocks of %g a; --block-width %g must divide it",
                              pr->path, pr->width, o->dy);
    } else {
        o->dy = pr->width;
    }
    if (isfinite(pr->drag_factor)) {
        if (o->have_drag && fabs(o->drag - pr->drag_factor) > 1e-12 * pr->drag_factor)
            return sf_err_set(SF_ERR_USAGE, "--compare: %s was simulated with drag factor %.6g (%s), not --drag %s",
                              pr->path, pr->drag_factor, pr->drag_name, o->drag_name);
        o->drag = pr->drag_factor;
        o->drag_name = pr->drag_name;
    }
    if (!pr->have_flow)
        return sf_err_set(SF_ERR_USAGE, "--compare: %s has no periodic forcing in its header (flow %s)", pr->path,
                          pr->forcing[0] ? pr->forcing : "unknown");
    if (o->have_forcing) {
        e = sf_predict_make_forcing(o->forcing, o->Ly, flow);
        if (e) return e;
        *have_flow = 1;
        if (!sf_flow_same_shape(flow, &pr->flow, o->Ly))
            return sf_err_set(SF_ERR_USAGE, "--compare: %s was driven by '%s', not --forcing %s", pr->path, pr->forcing,
                              o->forcing);
    } else {
        *flow = pr->flow; /* shallow: the profile owns a table flow's arrays */
        *have_flow = 2;
        o->forcing = pr->forcing;
    }
    return SF_OK;
}

static void write_comparison_meta(struct sf_table *meta, const struct sf_profile *pr, const struct sf_compare_result *c)
{
    sf_table_add_metaf(meta, "compare", "%s", pr->path);
    sf_table_add_number(meta, "compare_blocks", c->n_blocks);
    sf_table_add_number(meta, "compare_block_width", pr->width);
    for (int q = 0; q < SF_COMPARE_NQ; q++) {
        char key[48];
        snprintf(key, sizeof key, "compare_%s", sf_compare_name(q));
        if (c->n[q])
            sf_table_add_metaf(meta, key, "rms %.17g max %.17g n %ld nrms %.17g%s", c->rms[q], c->max[q], c->n[q], c->nrms[q],
                     q == SF_COMPARE_U ? " (u/kappa against u/Lambda, A = 1)" : "");
        else
            sf_table_add_metaf(meta, key, "nan (no data)");
        if (isfinite(c->rel_rms[q])) {
            snprintf(key, sizeof key, "compare_%s_relative", sf_compare_name(q));
            sf_table_add_metaf(meta, key, "rms %.17g max %.17g", c->rel_rms[q], c->rel_max[q]);
        }
        if (isfinite(c->inside[q])) {
            snprintf(key, sizeof key, "compare_%s_in_band", sf_compare_name(q));
            sf_table_add_metaf(meta, key, "%.17g (with its error bar: %.17g)", c->inside[q], c->overlap[q]);
        }
    }
    if (c->n_logJ) sf_table_add_metaf(meta, "compare_log10_J", "rms %.17g max %.17g n %ld", c->logJ_rms, c->logJ_max, c->n_logJ);
    sf_table_add_number(meta, "compare_P_predicted", c->P_pred);
    sf_table_add_number(meta, "compare_P_measured", c->P_meas);
}

static enum sf_err write_comparison(const char *path, const struct sf_profile *pr, const struct sf_compare_result *c,
                                    const struct sf_predict_request *o)
{
    struct sf_table_out out;
    enum sf_err e = sf_table_out_open(&out, path, "comparison");
    if (e) return e;
    sf_table_write_magic(out.fp);
    sf_table_write_meta(out.fp, "tool", PROG);
    sf_table_write_meta(out.fp, "kind", "comparison");
    sf_table_write_meta(out.fp, "profile", pr->path);
    write_history(out.fp, o);
    static const char *cols[] = {"phi", "J", "mu", "Theta", "ux"};
    const char *names[32] = {"y"}, *units[32] = {"a"};
    static char nm[32][24];
    int nc = 1;
    for (int q = 0; q < SF_COMPARE_NQ; q++) {
        const char *b = sf_compare_name(q);
        snprintf(nm[nc], sizeof nm[0], "%s_sim", b), names[nc] = nm[nc], units[nc] = q == 4 ? "kappa" : "-", nc++;
        snprintf(nm[nc], sizeof nm[0], "%s_sim_err", b), names[nc] = nm[nc], units[nc] = q == 4 ? "kappa" : "-", nc++;
        snprintf(nm[nc], sizeof nm[0], "%s_pred", b), names[nc] = nm[nc], units[nc] = q == 4 ? "kappa" : "-", nc++;
        if (q < 4 && c->lo[q]) {
            snprintf(nm[nc], sizeof nm[0], "%s_pred_lo", b), names[nc] = nm[nc], units[nc] = "-", nc++;
            snprintf(nm[nc], sizeof nm[0], "%s_pred_hi", b), names[nc] = nm[nc], units[nc] = "-", nc++;
        }
    }
    sf_table_write_columns(out.fp, (size_t)nc, names, units);
    const double *pred[] = {c->phi, c->J, c->mu, c->Theta, c->u};
    for (int j = 0; j < c->n_blocks; j++) {
        double row[32];
        int k = 0;
        row[k++] = (j + 0.5) * pr->width;
        for (int q = 0; q < SF_COMPARE_NQ; q++) {
            int col = sf_table_column(&pr->t, cols[q]);
            char en[32];
            snprintf(en, sizeof en, "%s_err", cols[q]);
            int ce = sf_table_column(&pr->t, en);
            double scale = q == 4 ? pr->amplitude : 1.0;
            row[k++] = col >= 0 ? sf_table_get(&pr->t, j, col) / scale : NAN;
            row[k++] = ce >= 0 ? sf_table_get(&pr->t, j, ce) / fabs(scale) : NAN;
            row[k++] = pred[q][j];
            if (q < 4 && c->lo[q]) {
                row[k++] = c->lo[q][j];
                row[k++] = c->hi[q][j];
            }
        }
        sf_table_write_row(out.fp, (size_t)k, row);
    }
    return sf_table_out_commit(&out);
}

static enum sf_err write_table(const struct sf_predict_request *o, const struct sf_law *law, const struct sf_closure *cl,
                               const struct sf_predict_output *r, const struct sf_table *meta, const char *path)
{
    struct sf_table_out out;
    enum sf_err e = sf_table_out_open(&out, path, "prediction");
    if (e) return e;
    FILE *fp = out.fp;
    char buf[128];
    sf_table_write_magic(fp);
    struct sf_table head = {0}; /* the header, collected, then written before the formulation's lines */
    sf_table_add_meta(&head, "tool", PROG);
    sf_table_add_history(&head, NULL, o->argc, o->argv);
    sf_table_add_meta(&head, "status", r->status);
    sf_table_add_meta(&head, "law", o->law);
    /* where the law comes from: the paper's constants, or a fit (its source line) */
    const char *src = sf_law_get_extra(law, "source"), *used = sf_law_get_extra(law, "blocks.used");
    char fitted[128];
    snprintf(fitted, sizeof fitted, "fitted by sf-fit to %s blocks", used ? used : "?");
    sf_table_add_meta(&head, "law_source", !strcmp(o->law, "paper") ? "Bhowmik & Ness, published constants"
                                           : src ? src : fitted);
    /* the constants of relations (1)-(3) and their closure, unless the
     * homogeneous laws predict (closure_form then gives those, and nothing
     * here may suggest relations the prediction never used) */
    for (int i = 0; i < SF_LAW_N_PARAMS && !o->hom_form; i++) {
        snprintf(buf, sizeof buf, "law_%s", sf_law_param_name(i));
        sf_table_add_number(&head, buf, law->value[i]);
    }
    if (!o->hom_form) {
        sf_table_add_meta(&head, "closure", cl->continuous ? "continuous (max of both branches)"
                                                           : "paper (switch at J_switch; gap pinned)");
        sf_table_add_number(&head, "gap_lo", cl->gap_lo);
        sf_table_add_number(&head, "gap_hi", cl->gap_hi);
        sf_table_add_number(&head, "phi_mu_max", cl->phi_mu_max);
    }
    sf_table_add_metaf(&head, "forcing", "%s", o->forcing);
    sf_table_add_number(&head, "Ly", o->Ly);
    sf_table_add_number(&head, "phi_mean", o->phibar);
    sf_table_add_number(&head, "block_width", r->dy);
    sf_table_add_number(&head, "n_blocks", r->n);
    sf_table_add_metaf(&head, "drag", "%s (%.17g x 9/2 phi)", o->drag_name, o->drag);
    sf_table_add_number(&head, "drag_factor", o->drag);
    sf_table_add_metaf(&head, "u_unit", "u eta/(a P); u_inf = Lambda f(y)");
    sf_table_write_header(fp, &head);
    sf_table_free(&head);
    sf_table_write_header(fp, meta);
    const char *names[32] = {"y", "phi", "J", "mu", "Theta", "u", "u_inf", "sign", "branch", "flags"};
    const char *units[32] = {"a", "-", "-", "-", "-", "aP/eta", "aP/eta", "-", "-", "-"};
    int nc = 10;
    static const char *bq[] = {"phi", "J", "mu", "Theta", "u"};
    static char bnames[10][16];
    if (r->have_bands)
        for (int q = 0; q < 5; q++) {
            snprintf(bnames[2 * q], sizeof bnames[0], "%s_lo", bq[q]);
            snprintf(bnames[2 * q + 1], sizeof bnames[0], "%s_hi", bq[q]);
            names[nc] = bnames[2 * q];
            names[nc + 1] = bnames[2 * q + 1];
            units[nc] = units[nc + 1] = q == 4 ? "aP/eta" : "-";
            nc += 2;
        }
    sf_table_write_columns(fp, (size_t)nc, names, units);
    for (int k = 0; k < r->n; k++) {
        double row[32] = {r->y[k], r->phi[k], r->J[k], r->mu[k], r->Theta[k], r->u[k], r->uinf[k], r->sign[k],
                          r->branch[k], r->flags[k]};
        if (r->have_bands)
            for (int q = 0; q < 5; q++) {
                row[10 + 2 * q] = r->lo[q][k];
                row[11 + 2 * q] = r->hi[q][k];
            }
        sf_table_write_row(fp, (size_t)nc, row);
    }
    return sf_table_out_commit(&out);
}

/* ---- the flow formulation (tools/sf-predict/flow.c before) ---- */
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
static enum sf_err flow_problem(const struct sf_predict_request *o, const struct sf_closure *cl, const struct sf_hom_law *hom,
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

static enum sf_err flow_bands(const struct sf_predict_request *o, const struct sf_law *law, const struct sf_flow *shape,
                              const struct sf_predict_options *po, const struct sf_predict_solution *nominal,
                              const struct sf_hom_law *hom, double hcov[8][8], struct sf_predict_output *out,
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
    double *samples = calloc((size_t)o->bands * (nq * n + 1), sizeof(double));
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
        bands_progress(s, o->bands, n_fail, t_bands);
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

/* every distinct solution over the full period into a (--all-solutions) */
static enum sf_err store_all(const struct sf_predict_problem *p, struct sf_predict_solution *all, int n_all, int n_full,
                             struct sf_predict_all *a)
{
    memset(a, 0, sizeof *a);
    double *buf = malloc(sizeof(double) * ((size_t)5 * n_all * n_full + n_full + n_all));
    int *adm = malloc(sizeof(int) * (size_t)(n_all ? n_all : 1));
    if (!buf || !adm) {
        free(buf), free(adm);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    a->n = n_all, a->n_full = n_full, a->dy = p->dy;
    size_t m = (size_t)n_all * n_full;
    a->phi = buf, a->J = buf + m, a->mu = buf + 2 * m, a->Theta = buf + 3 * m, a->u = buf + 4 * m;
    double *tau = buf + 5 * m;
    a->Lambda = tau + n_full;
    a->admissible = adm;
    for (int i = 0; i < n_all; i++) {
        size_t r = (size_t)i * n_full;
        expand(p, &all[i], n_full, a->phi + r, a->J + r, a->mu + r, a->Theta + r, a->u + r, tau, NULL, NULL);
        a->admissible[i] = sf_predict_admissible(p, &all[i]);
        a->Lambda[i] = all[i].Lambda;
    }
    return SF_OK;
}


static enum sf_err run_flow(const struct sf_predict_request *o, const struct sf_law *law, const struct sf_closure *cl, const struct sf_flow *shape,
             struct sf_predict_output *out, struct sf_table *meta, struct sf_predict_all *allout)
{
    struct sf_predict_law pl;
    struct sf_predict_problem p;
    struct sf_hom_law hom;
    double hcov[8][8];
    enum sf_err e;
    if (o->hom_form && (e = sf_hom_law_from_law(law, &hom, hcov))) return sf_err_wrap(e, "--closure-form homogeneous");
    if ((e = flow_problem(o, cl, o->hom_form ? &hom : NULL, shape, &pl, &p))) return e;
    struct sf_predict_options po;
    sf_predict_options_defaults(&po);
    po.tol = o->tol;
    po.max_iter = o->max_iter;
    po.starts = o->starts;
    po.continuation = o->continuation;
    po.lm_fallback = o->least_squares;
    struct sf_predict_solution s, all[MAX_SOLUTIONS];
    int n_alloc = 0;
    if ((e = sf_predict_solution_alloc(&s, p.n))) {
        sf_predict_problem_free(&p);
        return e;
    }
    for (; n_alloc < MAX_SOLUTIONS; n_alloc++)
        if ((e = sf_predict_solution_alloc(&all[n_alloc], p.n))) goto done;
    char path[1024];
    int n_all = 0;
    if ((e = sf_predict_solve(&p, &po, &s, all, MAX_SOLUTIONS, &n_all, path, sizeof path))) goto done;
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
            e = sf_err_set(SF_ERR_NUMERIC, "no admissible solution for %s at phi = %g, Ly = %g: %s; --least-squares "
                           "writes the best fit, labelled", o->forcing, o->phibar, o->Ly, why);
            goto done;
        }
        sf_log_warn("best fit only (no admissible solution): %s", why);
    } else if (!admissible) {
        sf_log_warn("the solution is not admissible: odd-even ratio %.3g, symmetry defect %.3g", s.odd_even,
                    s.symmetry_defect);
    }
    if (n_all > 1)
        sf_log_warn("%d distinct solutions (max |dphi| > 1e-6); the table holds the first (from the Newtonian "
                    "start)%s", n_all, o->all_solutions ? "" : "; --all-solutions FILE writes every one");
    if (o->all_solutions && (e = store_all(&p, all, n_all < MAX_SOLUTIONS ? n_all : MAX_SOLUTIONS, n_full, allout)))
        goto done;
    if (s.n_core) sf_log_info("%d blocks in the core (|sigma_xy|/P < mu_min = %.4g: relation (1) at phi_hi)", s.n_core,
                              pl.mu_min);

    if ((e = pr_out_alloc(out, n_full, o->bands > 0))) goto done;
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
        if ((e = sf_predict_singular_values(&p, s.x, &smin, &smax))) goto done;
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
    e = o->bands ? flow_bands(o, law, shape, &po, &s, o->hom_form ? &hom : NULL, hcov, out, meta) : SF_OK;
done:
    sf_predict_solution_free(&s);
    for (int i = 0; i < n_alloc; i++) sf_predict_solution_free(&all[i]);
    sf_predict_problem_free(&p);
    return e;
}


/* --all-solutions: every distinct converged solution, one block per row */
enum sf_err sf_predict_session_write_all(const struct sf_predict_session *ss, const char *path)
{
    const struct sf_predict_all *a = &ss->all;
    struct sf_table_out out;
    enum sf_err e = sf_table_out_open(&out, path, "solutions");
    if (e) return sf_err_wrap(SF_ERR_IO, "--all-solutions");
    sf_table_write_magic(out.fp);
    sf_table_write_meta(out.fp, "tool", "sf-predict");
    sf_table_write_meta(out.fp, "kind", "all solutions");
    write_history(out.fp, &ss->req);
    static const char *names[] = {"solution", "y", "phi", "J", "mu", "Theta", "u", "Lambda", "admissible"};
    static const char *units[] = {"-", "a", "-", "-", "-", "-", "aP/eta", "-", "-"};
    sf_table_write_columns(out.fp, 9, names, units);
    for (int i = 0; i < a->n; i++) {
        size_t r = (size_t)i * a->n_full;
        for (int k = 0; k < a->n_full; k++) {
            double row[9] = {i, (k + 0.5) * a->dy, a->phi[r + k], a->J[r + k], a->mu[r + k], a->Theta[r + k],
                             a->u[r + k], a->Lambda[i], a->admissible[i]};
            sf_table_write_row(out.fp, 9, row);
        }
    }
    if (sf_table_out_commit(&out)) return sf_err_wrap(SF_ERR_IO, "--all-solutions");
    return SF_OK;
}

/* ---- the paper formulation (tools/sf-predict/paper.c before) ---- */
#include <string.h>

static enum sf_err solve_one(struct sf_paper_model *m, const struct sf_predict_request *o, const struct sf_paper_options *po,
                             const struct sf_paper_result *start, struct sf_paper_result *r, char *path, size_t cap,
                             int *n_peaks)
{
    if (o->solver == 1) return sf_paper_solve_lorentzian(m, po, r, n_peaks);
    return sf_paper_solve_fv(m, po, start, r, path, cap);
}

/* --bands: solve for samples of the law's parameters */
static enum sf_err paper_bands(const struct sf_predict_request *o, const struct sf_law *law, const struct sf_flow *flow,
                               const struct sf_paper_options *po, const struct sf_paper_result *nominal, struct sf_predict_output *out,
                               struct sf_table *meta)
{
    const int n = out->n, nq = 5;
    struct law_sampler *ls;
    enum sf_err e = law_sampler_create(&ls, law, o->seed);
    if (e) return e;
    double *samples = calloc((size_t)o->bands * (nq * n + 1), sizeof(double));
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
        bands_progress(s, o->bands, n_fail, t_bands);
    }
    bands_store(o, samples, n_ok, n_fail, nq, n, lo, out, meta);
    free(samples);
    free(lo);
    sf_paper_result_free(&r);
    law_sampler_free(ls);
    return SF_OK;
}

static enum sf_err run_paper(const struct sf_predict_request *o, const struct sf_law *law, const struct sf_closure *cl,
              const struct sf_flow *shape, struct sf_predict_output *out, struct sf_table *meta)
{
    struct sf_paper_model m;
    enum sf_err e;
    if ((e = sf_paper_model_init(&m, cl, shape, o->Ly, o->dy, o->centring, o->drag, o->phibar, o->phi_lo, o->phi_hi)))
        return e;
    int n = m.n;
    struct sf_paper_options po = {.tol = o->tol, .mass_tol = o->mass_tol, .max_iter = o->max_iter,
                            .continuation = o->continuation};
    struct sf_paper_result r;
    if ((e = sf_paper_result_alloc(&r, n))) {
        sf_paper_model_free(&m);
        return e;
    }
    char path[512];
    int n_peaks = 0;
    path[0] = '\0';
    if ((e = solve_one(&m, o, &po, NULL, &r, path, sizeof path, &n_peaks))) goto done;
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
        e = sf_err_set(SF_ERR_NUMERIC, "no solution within tolerance for %s at phi = %g, Ly = %g: ||R|| = %.3g "
                       "(tolerance %g), mass error %.3g, mean phi %.6g; --least-squares gives the best fit",
                       o->forcing, o->phibar, o->Ly, r.rnorm, o->tol, r.mass_error, o->phibar + r.mass_error);
        goto done;
    }
    if (!r.converged)
        sf_log_warn("best fit only (no solution within tolerance): ||R|| = %.3g, mass error %.3g", r.rnorm,
                    r.mass_error);
    if (n_gap) sf_log_info("%d blocks in the branch gap (J pinned at J_switch)", n_gap);
    if (n_low) sf_log_info("%d blocks below the mu maximum (phi < %.6g): non-monotone side", n_low, cl->phi_mu_max);
    if (n_clamped) sf_log_warn("%d blocks outside the admissible set (clamped)", n_clamped);
    if ((e = pr_out_alloc(out, n, o->bands > 0))) goto done;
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
    e = o->bands ? paper_bands(o, law, shape, &po, &r, out, meta) : SF_OK;
done:
    sf_paper_result_free(&r);
    sf_paper_model_free(&m);
    return e;
}

/* --derive-forcing (paper formulation): the forcing y u (Lambda = 1) that
 * balances the phi(y) of a table, for manufactured solutions */
static enum sf_err derive_forcing(const struct sf_predict_request *o, const struct sf_closure *cl, const struct sf_flow *flow,
                                  struct sf_predict_session *ss)
{
    struct sf_table t;
    memset(&t, 0, sizeof t);
    enum sf_err e = sf_table_read(o->derive, &t);
    if (e) return sf_err_wrap(e, "--derive-forcing");
    int cy = sf_table_column(&t, "y"), cp = sf_table_column(&t, "phi");
    struct sf_paper_model m;
    if (cy < 0 || cp < 0) {
        sf_table_free(&t);
        return sf_err_set(SF_ERR_FORMAT, "%s: needs columns y and phi", o->derive);
    }
    if ((e = sf_paper_model_init(&m, cl, flow, o->Ly, o->dy, o->centring, o->drag, 0.5, o->phi_lo, o->phi_hi))) {
        sf_table_free(&t);
        return e;
    }
    if (t.n_rows != (size_t)m.n) {
        sf_table_free(&t);
        sf_paper_model_free(&m);
        return (sf_err_set(SF_ERR_FORMAT, "%s: %zu rows, expected one per block (%d)", o->derive,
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
        return (sf_err_set(SF_ERR_FORMAT, "%s: rows must be the block centres in order with 0 < phi < 1",
                                      o->derive));
    }
    sf_paper_balancing_forcing(&m, phi, Lf);
    for (int k = 0; k < m.n; k++) phi[k] = m.y[k];
    ss->derived_y = phi, ss->derived_u = Lf, ss->n_derived = m.n;
    sf_table_free(&t);
    sf_paper_model_free(&m);
    return SF_OK;
}

enum sf_err sf_predict_session_write_forcing(const struct sf_predict_session *s, const char *path)
{
    const struct sf_predict_request *o = &s->req;
    struct sf_outfile out;
    enum sf_err e = SF_OK;
    if (sf_table_path_is_h5(path))
        e = sf_err_set(SF_ERR_USAGE, "--derive-forcing: writes a two-column text file (y u), not HDF5: '%s'", path);
    if (e || (e = sf_outfile_open(&out, path))) return e;
    fprintf(out.fp, "# forcing that balances the phi(y) of %s (Lambda = 1)\n", o->derive);
    write_history(out.fp, o);
    for (int k = 0; k < s->n_derived; k++) fprintf(out.fp, "%.17g\t%.17g\n", s->derived_y[k], s->derived_u[k]);
    return sf_outfile_commit(&out);
}

/* ---- the session ---- */

void sf_predict_request_default(struct sf_predict_request *r)
{
    *r = (struct sf_predict_request){.law = "paper", .forcing = "sin", .Ly = 100, .phibar = 0.55, .dy = 1,
                                     .drag = 1.2 / 1.872, .drag_name = "bidisperse", .tol = 1e-9, .mass_tol = 1e-10,
                                     .closure = -1, .max_iter = 500, .continuation = 1, .seed = 1,
                                     .band_level = 0.68268949213708585, .starts = 3, .conditioning = -1};
}

enum sf_err sf_predict_session_run(const struct sf_predict_request *req, struct sf_predict_session *s)
{
    memset(s, 0, sizeof *s);
    s->req = *req;
    struct sf_predict_request *o = &s->req;
    sf_law_init(&s->law);
    if (!o->have_tol) o->tol = 1e-9;
    if (o->formulation == SF_PREDICT_FORM_PAPER) {
        if (!o->have_phi_lo) o->phi_lo = 0.47;
        if (!o->have_phi_hi) o->phi_hi = 0.6104;
    }
    enum sf_err e;
    if (!strcmp(o->law, "paper")) sf_law_paper(&s->law);
    else if (access(o->law, F_OK) != 0)
        return sf_err_set(SF_ERR_USAGE, "--law: expected paper or a law file (man sf-law.5), got '%s' (no such "
                                        "name or file)", o->law);
    else if ((e = sf_law_read(o->law, &s->law)))
        return sf_err_wrap(e, "--law");
    if ((e = sf_closure_init(&s->cl, &s->law, o->closure))) return sf_err_wrap(e, "--law %s", o->law);

    if (o->compare) {
        if ((e = sf_profile_read(o->compare, &s->prof))) return sf_err_wrap(e, "--compare");
        s->have_prof = 1;
        if ((e = case_from_profile(o, &s->prof, &s->flow, &s->have_flow))) return e;
        if (o->formulation == SF_PREDICT_FORM_PAPER && !(o->phibar > o->phi_lo && o->phibar < o->phi_hi))
            return sf_err_set(SF_ERR_USAGE, "--phi: %g (from %s) is not inside (--phi-lo, --phi-hi)", o->phibar,
                              o->compare);
    } else {
        if ((e = sf_predict_make_forcing(o->forcing, o->Ly, &s->flow))) return e;
        s->have_flow = 1;
    }
    if (o->derive) return derive_forcing(o, &s->cl, &s->flow, s);
    struct sf_predict_output *r = &s->out;
    struct sf_table *meta = &s->meta;
    s->have_out = 1;
    e = o->formulation == SF_PREDICT_FORM_PAPER ? run_paper(o, &s->law, &s->cl, &s->flow, r, meta)
                                                : run_flow(o, &s->law, &s->cl, &s->flow, r, meta, &s->all);
    if (e) return e;
    for (int k = 0; k < r->n; k++)
        if (!isfinite(r->phi[k]) || !isfinite(r->J[k]) || !isfinite(r->mu[k]) || !isfinite(r->Theta[k]) ||
            !isfinite(r->u[k]) || !isfinite(r->Lambda))
            return sf_err_set(SF_ERR_NUMERIC, "non-finite value in the prediction at y = %g", r->y[k]);
    double zq = gsl_cdf_ugaussian_Pinv(0.5 * (1 + o->band_level));
    if (o->have_model_err) {
        if (!r->have_bands) return sf_err_set(SF_ERR_USAGE, "--model-error widens the bands: give --bands N too");
        widen_bands(r, o->model_err, zq);
        sf_table_add_metaf(meta, "model_error", "phi %.6g, ln J %.6g, ln mu %.6g (one sigma; added to the bands in quadrature, "
                                       "times %.4g)", o->model_err[0], o->model_err[1], o->model_err[2], zq);
    }
    sf_table_add_number(meta, "band_level", o->band_level);
    if (o->compare) {
        struct sf_prediction_view v = {.n = r->n, .dy = r->dy, .Lambda = r->Lambda, .phi = r->phi, .tau = r->tau,
                                       .Theta = r->Theta, .u = r->u};
        if (r->have_bands) {
            v.phi_lo = r->lo[0], v.phi_hi = r->hi[0], v.J_lo = r->lo[1], v.J_hi = r->hi[1];
            v.mu_lo = r->lo[2], v.mu_hi = r->hi[2], v.Theta_lo = r->lo[3], v.Theta_hi = r->hi[3];
            v.u_samples = r->band_u, v.n_samples = r->n_band;
            v.band_level = o->band_level, v.J_widen = o->have_model_err ? zq * o->model_err[1] : 0;
        }
        struct sf_compare_result *c = &s->cmp;
        if ((e = sf_compare(&s->prof, &v, c))) return e;
        s->have_cmp = 1;
        for (int q = 0; q < SF_COMPARE_NQ; q++) {
            if (!c->n[q]) {
                sf_log_warn("compare %s: no defined values in %s", sf_compare_name(q), o->compare);
                continue;
            }
            sf_log_info("compare %s: rms %.4g max %.4g (%ld blocks)%s", sf_compare_name(q), c->rms[q], c->max[q],
                        c->n[q], q == SF_COMPARE_U ? ", u/kappa" : "");
        }
        if (c->n_logJ) sf_log_info("compare log10 J: rms %.4g max %.4g", c->logJ_rms, c->logJ_max);
        if (!isfinite(c->P_pred) || !isfinite(c->P_meas))
            sf_log_verbose("compare P: not available (the profile lacks the amplitude or P_mean)");
        else
            sf_log_info("compare P: predicted %.4g, measured %.4g (eta kappa/a units)", c->P_pred, c->P_meas);
        write_comparison_meta(meta, &s->prof, c);
    }
    return SF_OK;
}

enum sf_err sf_predict_session_write(const struct sf_predict_session *s, const char *path)
{
    return write_table(&s->req, &s->law, &s->cl, &s->out, &s->meta, path);
}

enum sf_err sf_predict_session_write_comparison(const struct sf_predict_session *s, const char *path)
{
    if (!s->have_cmp) return sf_err_set(SF_ERR_USAGE, "--comparison: needs --compare");
    return write_comparison(path, &s->prof, &s->cmp, &s->req);
}

void sf_predict_session_free(struct sf_predict_session *s)
{
    if (s->have_cmp) sf_compare_free(&s->cmp);
    sf_table_free(&s->meta);
    if (s->have_out) pr_out_free(&s->out);
    free(s->all.phi);
    free(s->all.admissible);
    free(s->derived_y);
    free(s->derived_u);
    if (s->have_flow == 1) sf_flow_free(&s->flow);
    if (s->have_prof) sf_profile_free(&s->prof);
    sf_law_free(&s->law);
    memset(s, 0, sizeof *s);
}
