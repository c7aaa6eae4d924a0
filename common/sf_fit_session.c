/* sf_fit_session: a whole sf-fit run on tables, without the command line
 * (sf_fit_session.h). Moved out of tools/sf-fit.c unchanged in what it
 * computes, logs and writes. */
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sf_closure.h"
#include "sf_err.h"
#include "sf_fit.h"
#include "sf_fit_session.h"
#include "sf_flow.h"
#include "sf_frame.h"
#include "sf_law.h"
#include "sf_table.h"

static const char *const objective_names[] = {"closure", "relations"};
static const char *const use_names[SF_FIT_USE_N] = {"all", "homogeneous", "inhomogeneous"};

const char *sf_fit_use_name(enum sf_fit_use u) { return (unsigned)u < SF_FIT_USE_N ? use_names[u] : "?"; }
const char *sf_fit_objective_name(enum sf_fit_objective o) { return (unsigned)o < 2 ? objective_names[o] : "?"; }

void sf_fit_request_default(struct sf_fit_request *o)
{
    memset(o, 0, sizeof *o);
    o->fit[SF_FIT_REL1] = o->fit[SF_FIT_REL2] = o->fit[SF_FIT_REL3] = 1;
    for (int r = SF_FIT_MU_POWER; r < SF_FIT_N_RELATIONS; r++) o->fit[r] = 2;
    strcpy(o->fit_text, "1,2,3,hom");
    sf_fit_options_default(&o->fo);
    sf_fit_closure_options_default(&o->co);
    o->co.rel_floor = 0.05;
    o->phi_floor = 0.002;
    o->mu_column = "mu";
    o->shear_snr = 1.0;
    o->seed = 1;
}

/* (relation, parameter) of a law parameter name, or -1 */
static int find_rel_param(const char *name, int *rel, int *k)
{
    for (int r = SF_FIT_REL1; r <= SF_FIT_REL3; r++)
        for (int j = 0; j < sf_fit_relation_n_params(r); j++)
            if (!strcmp(sf_fit_param_name(r, j), name)) { *rel = r; *k = j; return 0; }
    return -1;
}

static void cat_list(char *dst, size_t cap, const char *item)
{
    size_t l = strlen(dst);
    if (l + strlen(item) + 2 < cap) snprintf(dst + l, cap - l, "%s%s", l ? "," : "", item);
}

/* ---- reading the tables ---- */

static const char *const exclusion_names[SF_FIT_EX_N] = {"undefined", "phi_nonpositive", "J_nonpositive", "mu_nonpositive",
                                                   "Theta_nonpositive", "P_nonpositive", "low_shear", "no_error"};

const char *sf_fit_exclusion_name(enum sf_fit_exclusion x) { return (unsigned)x < SF_FIT_EX_N ? exclusion_names[x] : "?"; }


/* does column c hold at least one positive finite value? */
static int column_usable(const struct sf_table *t, int c)
{
    if (c < 0) return 0;
    for (size_t i = 0; i < t->n_rows; i++) {
        double v = sf_table_get(t, i, c);
        if (isfinite(v) && v > 0) return 1;
    }
    return 0;
}

static enum sf_err read_group(const char *path, const char *mu_column, struct sf_fit_group *g)
{
    memset(g, 0, sizeof *g);
    g->file = path;
    enum sf_err e = sf_table_read(path, &g->t);
    if (e) return e;
    const struct sf_table *t = &g->t;
    char mu_err[32];
    snprintf(mu_err, sizeof mu_err, "%s_err", mu_column);
    g->c_phi = sf_table_column(t, "phi");
    g->c_J = sf_table_column(t, "J");
    g->c_mu = sf_table_column(t, mu_column);
    g->c_Th = sf_table_column(t, "Theta");
    const char *need[4] = {"phi", "J", mu_column, "Theta"};
    int have[4] = {g->c_phi, g->c_J, g->c_mu, g->c_Th};
    for (int k = 0; k < 4; k++)
        if (have[k] < 0)
            return sf_err_set(SF_ERR_FORMAT, "%s: no column '%s' (sf-fit needs phi, J, %s and Theta)", path, need[k],
                              mu_column);
    g->c_phi_err = sf_table_column(t, "phi_err");
    g->c_J_err = sf_table_column(t, "J_err");
    g->c_mu_err = sf_table_column(t, mu_err);
    g->c_Th_err = sf_table_column(t, "Theta_err");
    g->c_P = sf_table_column(t, "P");
    g->c_gd = sf_table_column(t, "gamma_dot");
    g->c_gd_err = sf_table_column(t, "gamma_dot_err");
    g->c_real = sf_table_column(t, "realization");
    g->c_y = sf_table_column(t, "y");
    const char *kind = sf_table_meta(t, "kind");
    g->flow = sf_table_meta(t, "flow");
    if (kind && !strcmp(kind, "homogeneous")) g->homogeneous = 1;
    else if (kind && !strcmp(kind, "inhomogeneous")) g->homogeneous = 0;
    else if (kind) return sf_err_set(SF_ERR_FORMAT, "%s: kind '%s': expected homogeneous or inhomogeneous", path, kind);
    else g->homogeneous = g->flow && sf_flow_find(g->flow) && sf_flow_find(g->flow)->homogeneous;
    if (!g->flow) g->flow = "-";
    /* optional: absent or nan, the group has none */
    if ((e = sf_table_meta_number(t, path, "phi_mean", &g->phi_mean)) && e != SF_EOF) return e;
    if ((e = sf_table_meta_number(t, path, "Ly", &g->Ly)) && e != SF_EOF) return e;
    g->n_rows = t->n_rows;
    return SF_OK;
}


/* Collect the usable blocks of every group; count the exclusions. */
static enum sf_err collect(struct sf_fit_group *gs, int ng, const struct sf_fit_request *o, int unit, int boot_by_realization,
                           struct sf_fit_blocks *out, size_t excluded[SF_FIT_EX_N])
{
    size_t total = 0;
    for (int k = 0; k < ng; k++) total += gs[k].n_rows;
    out->b = calloc(total ? total : 1, sizeof *out->b);
    out->row = calloc(total ? total : 1, sizeof *out->row);
    out->n = 0;
    if (!out->b || !out->row) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    for (int k = 0; k < ng; k++) {
        struct sf_fit_group *g = &gs[k];
        const struct sf_table *t = &g->t;
        for (size_t i = 0; i < t->n_rows; i++) {
            double phi = sf_table_get(t, i, g->c_phi), J = sf_table_get(t, i, g->c_J);
            double mu = sf_table_get(t, i, g->c_mu), Th = sf_table_get(t, i, g->c_Th);
            double P = sf_table_get(t, i, g->c_P);
            int why = -1;
            if (!isfinite(phi) || !isfinite(J) || !isfinite(mu) || !isfinite(Th) || (g->c_P >= 0 && !isfinite(P)))
                why = SF_FIT_EX_UNDEFINED;
            else if (!(phi > 0)) why = SF_FIT_EX_PHI;
            else if (!(J > 0)) why = SF_FIT_EX_J;
            else if (!(mu > 0)) why = SF_FIT_EX_MU;
            else if (!(Th > 0)) why = SF_FIT_EX_THETA;
            else if (g->c_P >= 0 && !(P > 0)) why = SF_FIT_EX_P;
            else if (o->shear_snr > 0 && g->c_gd >= 0 && g->c_gd_err >= 0) {
                double gd = sf_table_get(t, i, g->c_gd), ge = sf_table_get(t, i, g->c_gd_err);
                if (isfinite(gd) && isfinite(ge) && fabs(gd) < o->shear_snr * ge) why = SF_FIT_EX_SHEAR;
            }
            struct sf_fit_block b = {phi, J, mu, Th, 0, 0, 0, 0, k, (long)i};
            if (why < 0 && !unit) {
                b.J_err = sf_table_get(t, i, g->c_J_err);
                b.mu_err = sf_table_get(t, i, g->c_mu_err);
                b.Theta_err = sf_table_get(t, i, g->c_Th_err);
                if (!(b.J_err > 0) || !(b.mu_err > 0) || !(b.Theta_err > 0)) why = SF_FIT_EX_ERROR;
            }
            if (why < 0 && g->c_phi_err >= 0) {
                double pe = sf_table_get(t, i, g->c_phi_err);
                b.phi_err = isfinite(pe) && pe > 0 ? pe : 0;
            }
            if (why >= 0) { excluded[why]++; continue; }
            if (boot_by_realization && g->c_real >= 0) {
                double r = sf_table_get(t, i, g->c_real);
                b.cluster = isfinite(r) ? (long)llround(r) : -1;
            }
            out->b[out->n] = b;
            out->row[out->n] = i;
            out->n++;
            g->n_used++;
        }
    }
    return SF_OK;
}

/* ---- output ---- */

static enum sf_err extra_num(struct sf_law *law, const char *key, double v)
{
    char buf[64];
    if (isfinite(v)) snprintf(buf, sizeof buf, "%.17g", v);
    else snprintf(buf, sizeof buf, "-");
    return sf_law_set_extra(law, key, buf);
}

static enum sf_err extra_fmt(struct sf_law *law, const char *value, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static enum sf_err extra_fmt(struct sf_law *law, const char *value, const char *fmt, ...)
{
    char key[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(key, sizeof key, fmt, ap);
    va_end(ap);
    return sf_law_set_extra(law, key, value);
}

static enum sf_err extra_numf(struct sf_law *law, double v, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static enum sf_err extra_numf(struct sf_law *law, double v, const char *fmt, ...)
{
    char key[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(key, sizeof key, fmt, ap);
    va_end(ap);
    return extra_num(law, key, v);
}

/* history: the inputs' history lines, then this command */
static enum sf_err build_history(const struct sf_fit_group *gs, int ng, int argc, char **argv, char **out)
{
    struct sf_frame f;
    sf_frame_init(&f);
    enum sf_err e = SF_OK;
    for (int k = 0; k < ng && !e; k++)
        for (size_t i = 0; i < gs[k].t.n_meta && !e; i++)
            if (!strcmp(gs[k].t.meta[i].key, "history")) e = sf_frame_history_append(&f, gs[k].t.meta[i].value);
    if (!e) e = sf_frame_history_command(&f, argc, argv);
    *out = f.history;
    f.history = NULL;
    sf_frame_free(&f);
    return e;
}

static void list_free(char *buf, size_t cap, const int *is_free)
{
    buf[0] = '\0';
    for (int i = 0; i < SF_LAW_N_PARAMS; i++)
        if (is_free[i]) cat_list(buf, cap, sf_law_param_name(i));
}

/* The closure objective: start from the paper's (or --set) values and from
 * the relation fits' constants when all three were fitted; report. */
static enum sf_err run_closure_fit(const struct sf_fit_request *o, const struct sf_fit_fitted *fr, const struct sf_fit_blocks *set, int ng,
                                   int by_real, struct sf_fit_session_closure *cf)
{
    double extra[1][SF_LAW_N_PARAMS];
    size_t n_extra = 0;
    if (fr[SF_FIT_REL1].done && fr[SF_FIT_REL2].done && fr[SF_FIT_REL3].done) {
        memcpy(extra[0], o->co.start, sizeof extra[0]);
        for (int rel = SF_FIT_REL1; rel <= SF_FIT_REL3; rel++)
            for (int k = 0; k < fr[rel].r.n_params; k++) extra[0][sf_fit_param_law_index(rel, k)] = fr[rel].r.value[k];
        n_extra = 1;
    }
    enum sf_err e = sf_fit_closure_fit(set->b, set->n, &o->co, n_extra, (const double(*)[SF_LAW_N_PARAMS])extra, &cf->r);
    if (e) return e;
    cf->done = 1;
    cf->start_relations = cf->r.start == 1;
    cf->n_residuals = 3 * set->n;
    if (o->n_boot > 0) {
        e = sf_fit_closure_bootstrap_run(set->b, set->n, &o->co, &cf->r, (size_t)o->n_boot, o->seed + 100, &cf->bs);
        if (e) return e;
        cf->have_bs = 1;
        if (cf->bs.pooled)
            sf_log_info("closure bootstrap: every group holds one unit: the %zu units are resampled across groups",
                        cf->bs.n_clusters);
        else if (cf->bs.n_clusters < 10 * (size_t)ng)
            sf_log_warn("closure fit: only %zu bootstrap units (%s) in %d group%s: the bootstrap spread is coarse "
                        "(try --bootstrap-unit block)", cf->bs.n_clusters, by_real ? "realizations" : "blocks", ng,
                        ng == 1 ? "" : "s");
        if (cf->bs.n_failed)
            sf_log_warn("closure fit: %zu of %ld bootstrap replicates failed to fit and were dropped", cf->bs.n_failed,
                        o->n_boot);
    }
    char line[2048];
    size_t len = (size_t)snprintf(line, sizeof line, "closure fit (%zu blocks, phi %.4g-%.4g, error floor %g):",
                                  cf->r.n_blocks, cf->r.phi_min, cf->r.phi_max, o->co.rel_floor);
    for (int i = 0; i < SF_LAW_N_PARAMS && len < sizeof line; i++)
        if (cf->r.is_free[i])
            len += (size_t)snprintf(line + len, sizeof line - len, " %s = %.6g +- %.2g", sf_law_param_name(i),
                                    cf->r.value[i], cf->have_bs && o->sigma_bootstrap ? cf->bs.sd[i] : cf->r.sigma[i]);
    if (len < sizeof line)
        snprintf(line + len, sizeof line - len, "; chi2/dof %.4g (%d dof), start %s",
                 cf->r.dof > 0 ? cf->r.chi2 / cf->r.dof : NAN, cf->r.dof, cf->start_relations ? "relations" : "paper/--set");
    sf_log_info("%s", line);
    return SF_OK;
}

static enum sf_err closure_fit_extras(const struct sf_fit_request *o, const struct sf_fit_session_closure *cf, struct sf_law *law)
{
    char buf[512];
    enum sf_err e = extra_num(law, "fit.closure.chi2", cf->r.chi2);
    if (!e) e = extra_num(law, "fit.closure.dof", cf->r.dof);
    if (!e) e = extra_num(law, "fit.closure.chi2_dof", cf->r.dof > 0 ? cf->r.chi2 / cf->r.dof : NAN);
    if (!e) e = extra_num(law, "fit.closure.blocks", (double)cf->r.n_blocks);
    if (!e) e = extra_num(law, "fit.closure.residuals", (double)cf->n_residuals);
    if (!e) e = extra_num(law, "fit.closure.phi_min", cf->r.phi_min);
    if (!e) e = extra_num(law, "fit.closure.phi_max", cf->r.phi_max);
    if (!e) e = extra_num(law, "fit.closure.error_floor", o->co.rel_floor);
    if (!e) e = extra_num(law, "fit.closure.iterations", (double)cf->r.iterations);
    if (!e) e = sf_law_set_extra(law, "fit.closure.start", cf->start_relations ? "relations" : "paper/--set");
    list_free(buf, sizeof buf, cf->r.is_free);
    if (!e) e = sf_law_set_extra(law, "fit.closure.free", buf[0] ? buf : "-");
    for (int i = 0; i < SF_LAW_N_PARAMS && !e; i++)
        for (int j = i + 1; j < SF_LAW_N_PARAMS && !e; j++)
            if (cf->r.is_free[i] && cf->r.is_free[j] && cf->r.sigma[i] > 0 && cf->r.sigma[j] > 0)
                e = extra_numf(law, cf->r.covariance[i][j] / (cf->r.sigma[i] * cf->r.sigma[j]), "correlation.closure.%s.%s",
                               sf_law_param_name(i), sf_law_param_name(j));
    if (cf->have_bs && !e) {
        e = extra_num(law, "bootstrap.closure.replicates", (double)cf->bs.n_ok);
        if (!e) e = extra_num(law, "bootstrap.closure.failed", (double)cf->bs.n_failed);
        if (!e) e = extra_num(law, "bootstrap.closure.units", (double)cf->bs.n_clusters);
        if (!e) e = sf_law_set_extra(law, "bootstrap.closure.strata", cf->bs.pooled ? "pooled" : "group");
        for (int i = 0; i < SF_LAW_N_PARAMS && !e; i++) {
            if (!cf->r.is_free[i]) continue;
            const char *pn = sf_law_param_name(i);
            e = extra_numf(law, cf->bs.median[i], "bootstrap.closure.%s.median", pn);
            if (!e) e = extra_numf(law, cf->bs.sd[i], "bootstrap.closure.%s.sd", pn);
            if (!e) e = extra_numf(law, cf->bs.p16[i], "bootstrap.closure.%s.p16", pn);
            if (!e) e = extra_numf(law, cf->bs.p84[i], "bootstrap.closure.%s.p84", pn);
        }
    }
    return e;
}

static enum sf_err closure_error_extras(struct sf_law *law, const struct sf_fit_closure_error *ce, const char *prefix)
{
    static const char *const q[3] = {"J", "mu", "Theta"};
    enum sf_err e = extra_numf(law, (double)ce->n, "%s.blocks", prefix);
    if (!e) e = extra_numf(law, ce->phi_min, "%s.phi_min", prefix);
    if (!e) e = extra_numf(law, ce->phi_max, "%s.phi_max", prefix);
    for (int k = 0; k < 3 && !e; k++) {
        e = extra_numf(law, ce->rms[k], "%s.rms_log10_%s", prefix, q[k]);
        if (!e) e = extra_numf(law, ce->max[k], "%s.max_log10_%s", prefix, q[k]);
        if (!e) e = extra_numf(law, ce->mean[k], "%s.mean_log10_%s", prefix, q[k]);
    }
    if (!e) e = extra_numf(law, (double)ce->n_clamped, "%s.clamped", prefix);
    if (!e) e = extra_numf(law, (double)ce->n_gap, "%s.gap", prefix);
    return e;
}

static void closure_error_line(const char *what, const struct sf_fit_closure_error *ce)
{
    sf_log_info("%s: closure error on %zu blocks (phi %.4g-%.4g): rms log10 J %.3g (max %.3g at phi %.4g), mu %.3g (max "
                "%.3g at %.4g), Theta %.3g (max %.3g at %.4g)%s%s", what, ce->n, ce->phi_min, ce->phi_max, ce->rms[0],
                ce->max[0], ce->phi_at_max[0], ce->rms[1], ce->max[1], ce->phi_at_max[1], ce->rms[2], ce->max[2],
                ce->phi_at_max[2], ce->n_clamped ? "; clamped (phi >= phi_J - 1e-4 or F2 <= 0): " : "",
                ce->n_clamped ? "yes" : "");
}

/* Whatever the objective: the written law's closure error (overall and per
 * group), each relation's own residual under the written law, and the shape
 * of the closure's mu(phi) over the data window; to the law file and stderr. */
static enum sf_err closure_report(const struct sf_fit_request *o, const struct sf_fit_group *gs, int ng, const struct sf_fit_fitted *fr,
                                  const struct sf_fit_blocks *set, int unit, struct sf_law *law)
{
    (void)fr;
    struct sf_fit_closure_error ce;
    enum sf_err e = sf_fit_closure_error_eval(law, set->b, set->n, -1, &ce);
    if (e) {
        sf_log_warn("the written law has no closure (%s): no closure error reported", sf_err_message());
        return sf_law_set_extra(law, "closure_error", "undefined: the law has no closure");
    }
    if (!ce.n) return SF_OK;
    e = closure_error_extras(law, &ce, "closure_error");
    closure_error_line("law", &ce);
    if (ce.n_clamped)
        sf_log_warn("%zu block%s at or above the law's phi_J - 1e-4 = %.6g (or where F2 <= 0): the closure is evaluated "
                    "at its clamp there; their error is finite and counted", ce.n_clamped, ce.n_clamped == 1 ? "" : "s",
                    law->value[SF_LAW_PHI_J] - 1e-4);
    for (int g = 0; g < ng && !e; g++) {
        struct sf_fit_closure_error cg;
        e = sf_fit_closure_error_eval(law, set->b, set->n, g, &cg);
        if (e || !cg.n) continue;
        char prefix[64], what[512];
        snprintf(prefix, sizeof prefix, "closure_error.group.%d", g + 1);
        e = closure_error_extras(law, &cg, prefix);
        snprintf(what, sizeof what, "group %d (%s)", g + 1, gs[g].file);
        if (ng > 1) closure_error_line(what, &cg);
    }
    /* each relation's own residual under the written law */
    for (int rel = SF_FIT_REL1; rel <= SF_FIT_REL3 && !e; rel++) {
        double v[SF_FIT_MAX_PARAMS];
        for (int k = 0; k < sf_fit_relation_n_params(rel); k++) v[k] = law->value[sf_fit_param_law_index(rel, k)];
        size_t cnt = 0;
        double Js = law->value[SF_LAW_J_SWITCH];
        double chi2 = sf_fit_relation_chi2(rel, v, Js, law->continuous, set->b, set->n, unit, &cnt);
        double sc = sf_fit_score(rel, v, Js, law->continuous, set->b, set->n, -1, unit, NULL);
        const char *rn = sf_fit_relation_name(rel);
        e = extra_numf(law, cnt ? chi2 / (double)cnt : NAN, "residual.%s.chi2_per_block", rn);
        if (!e) e = extra_numf(law, sc, "residual.%s.collapse", rn);
        sf_log_verbose("law: relation (%s)'s own residual: chi2/block %.4g, collapse %.4g", rn, cnt ? chi2 / (double)cnt : NAN, sc);
    }
    /* mu(phi) of the closure over the data window */
    struct sf_closure c;
    if (!e && sf_closure_init(&c, law, law->continuous) == SF_OK) {
        double ephi[16], emu[16];
        int emax[16];
        int ne = sf_closure_mu_extrema(&c, ce.phi_min, ce.phi_max, 16, ephi, emu, emax);
        char buf[512] = "";
        size_t len = 0;
        for (int i = 0; i < ne && len < sizeof buf; i++)
            len += (size_t)snprintf(buf + len, sizeof buf - len, "%s%s %.6g %.6g", i ? "," : "", emax[i] ? "max" : "min",
                                    ephi[i], emu[i]);
        e = sf_law_set_extra(law, "closure.mu_monotone_on_data", ne ? "0" : "1");
        if (!e) e = sf_law_set_extra(law, "closure.mu_extrema_on_data", ne ? buf : "-");
        if (ne) sf_log_info("law: the closure's mu(phi) is not monotone on the data's phi %.4g-%.4g: %s", ce.phi_min, ce.phi_max, buf);
        else sf_log_info("law: the closure's mu(phi) is monotone on the data's phi %.4g-%.4g", ce.phi_min, ce.phi_max);
    }
    (void)o;
    return e;
}

static const char *space_name(enum sf_fit_relation r) { return sf_fit_relation_space(r); }

static enum sf_err fill_law(const struct sf_fit_request *o, struct sf_fit_group *gs, int ng, const struct sf_fit_fitted *fr,
                            const struct sf_fit_session_closure *cf, const size_t excluded[SF_FIT_EX_N], size_t n_used, int unit,
                            const char *boot_unit, struct sf_law *law)
{
    enum sf_err e = SF_OK;
    /* parameter values: paper, then --set, then the fits */
    for (int i = 0; i < SF_LAW_N_PARAMS; i++)
        if (o->set_given[i]) law->value[i] = o->set_value[i];
    law->value[SF_LAW_J_SWITCH] = o->fo.J_switch;
    law->continuous = o->fo.continuous;
    for (int rel = SF_FIT_REL1; rel <= SF_FIT_REL3 && !cf->done; rel++) {
        const struct sf_fit_fitted *f = &fr[rel];
        if (!f->done) continue;
        int np = f->r.n_params;
        for (int k = 0; k < np; k++) {
            int li = sf_fit_param_law_index(rel, k);
            law->value[li] = f->r.value[k];
            law->sigma[li] = o->sigma_bootstrap && f->have_bs && f->r.is_free[k] ? f->bs.sd[k] : f->r.sigma[k];
            for (int j = 0; j < np; j++) {
                int lj = sf_fit_param_law_index(rel, j);
                double c = f->r.covariance[k][j];
                if (o->sigma_bootstrap && f->have_bs && f->r.sigma[k] > 0 && f->r.sigma[j] > 0)
                    c *= f->bs.sd[k] * f->bs.sd[j] / (f->r.sigma[k] * f->r.sigma[j]);
                law->covariance[li][lj] = c;
            }
        }
        if (rel == SF_FIT_REL2) {
            law->value[SF_LAW_J_SWITCH] = f->r.J_switch;
            if (f->r.J_switch_fitted && f->have_bs) law->sigma[SF_LAW_J_SWITCH] = f->bs.sd[np];
        }
    }
    if (cf->done) {
        /* the closure fit's constants, with its (or its bootstrap's) covariance */
        int bs = o->sigma_bootstrap && cf->have_bs;
        for (int i = 0; i < SF_LAW_N_PARAMS; i++) {
            law->value[i] = cf->r.value[i];
            law->sigma[i] = cf->r.is_free[i] ? (bs ? cf->bs.sd[i] : cf->r.sigma[i]) : 0.0;
            for (int j = 0; j < SF_LAW_N_PARAMS; j++)
                law->covariance[i][j] = cf->r.is_free[i] && cf->r.is_free[j] ? (bs ? cf->bs.covariance[i][j]
                                                                                  : cf->r.covariance[i][j]) : 0.0;
        }
    }
    /* knobs */
    char buf[512];
    if (!e) e = sf_law_set_extra(law, "objective", objective_names[o->objective]);
    if (!e && o->objective == SF_FIT_OBJ_CLOSURE) e = extra_num(law, "option.error_floor", o->co.rel_floor);
    if (!e) e = extra_num(law, "option.hom_error_floor", o->co.rel_floor);
    if (!e) e = extra_num(law, "option.phi_floor", o->phi_floor);
    if (!e) e = sf_law_set_extra(law, "option.fit", o->fit_text);
    if (!e) e = sf_law_set_extra(law, "option.free", o->free_text[0] ? o->free_text : "-");
    if (!e) e = sf_law_set_extra(law, "option.fix", o->fix_text[0] ? o->fix_text : "-");
    if (!e) e = sf_law_set_extra(law, "option.continuous", o->fo.continuous ? "1" : "0");
    if (!e) e = sf_law_set_extra(law, "option.mu", o->mu_column);
    if (!e) e = sf_law_set_extra(law, "option.use", use_names[o->use]);
    if (!e) e = extra_num(law, "option.shear_snr", o->shear_snr);
    if (!e) e = sf_law_set_extra(law, "option.weights", unit ? "unit" : "errors (effective variance)");
    if (!e) e = sf_law_set_extra(law, "option.covariance",
                                 unit || o->fo.scale_covariance ? "jacobian, scaled by chi2/dof" : "jacobian");
    if (!e) e = sf_law_set_extra(law, "option.sigma", o->sigma_bootstrap ? "bootstrap" : "jacobian");
    snprintf(buf, sizeof buf, "%ld", o->n_boot);
    if (!e) e = sf_law_set_extra(law, "option.bootstrap", buf);
    snprintf(buf, sizeof buf, "%" PRIu64, o->seed);
    if (!e) e = sf_law_set_extra(law, "option.seed", buf);
    if (!e) e = sf_law_set_extra(law, "option.bootstrap_unit", boot_unit);
    if (!e) e = sf_law_set_extra(law, "solver", "gsl_multifit_nlinear trust region (levenberg-marquardt), central differences");
    /* blocks */
    size_t n_ex = 0;
    for (int k = 0; k < SF_FIT_EX_N; k++) n_ex += excluded[k];
    snprintf(buf, sizeof buf, "%zu", n_used);
    if (!e) e = sf_law_set_extra(law, "blocks.used", buf);
    snprintf(buf, sizeof buf, "%zu", n_ex);
    if (!e) e = sf_law_set_extra(law, "blocks.excluded", buf);
    for (int k = 0; k < SF_FIT_EX_N && !e; k++) {
        snprintf(buf, sizeof buf, "%zu", excluded[k]);
        e = extra_fmt(law, buf, "excluded.%s", exclusion_names[k]);
    }
    /* groups */
    for (int g = 0; g < ng && !e; g++) {
        e = extra_fmt(law, gs[g].file, "group.%d.file", g + 1);
        if (!e) e = extra_fmt(law, gs[g].homogeneous ? "homogeneous" : "inhomogeneous", "group.%d.kind", g + 1);
        if (!e) e = extra_fmt(law, gs[g].flow, "group.%d.flow", g + 1);
        if (!e) e = extra_numf(law, gs[g].phi_mean, "group.%d.phi_mean", g + 1);
        if (!e) e = extra_numf(law, gs[g].Ly, "group.%d.Ly", g + 1);
        if (!e) e = extra_numf(law, (double)gs[g].n_used, "group.%d.blocks", g + 1);
    }
    if (cf->done && !e) e = closure_fit_extras(o, cf, law);
    /* per relation */
    for (int rel = 0; rel < SF_FIT_N_RELATIONS && !e; rel++) {
        const struct sf_fit_fitted *f = &fr[rel];
        const char *rn = sf_fit_relation_name(rel);
        if (!f->done) continue;
        int np = f->r.n_params;
        e = extra_fmt(law, space_name(rel), "fit.%s.space", rn);
        if (!e) e = extra_numf(law, f->r.chi2, "fit.%s.chi2", rn);
        if (!e) e = extra_numf(law, f->r.dof, "fit.%s.dof", rn);
        if (!e) e = extra_numf(law, f->r.dof > 0 ? f->r.chi2 / f->r.dof : NAN, "fit.%s.chi2_dof", rn);
        if (!e) e = extra_numf(law, f->r.phi_min, "fit.%s.phi_min", rn);
        if (!e) e = extra_numf(law, f->r.phi_max, "fit.%s.phi_max", rn);
        if (!e && f->r.n_undefined) e = extra_numf(law, (double)f->r.n_undefined, "fit.%s.blocks_rhs_undefined", rn);
        if (!e) e = extra_numf(law, (double)f->r.n_blocks, "fit.%s.blocks", rn);
        if (!e) e = extra_numf(law, (double)f->r.iterations, "fit.%s.iterations", rn);
        buf[0] = '\0';
        for (int k = 0; k < np; k++)
            if (f->r.is_free[k]) cat_list(buf, sizeof buf, sf_fit_param_name(rel, k));
        if (f->r.J_switch_fitted) cat_list(buf, sizeof buf, "J_switch");
        if (!e) e = extra_fmt(law, buf[0] ? buf : "-", "fit.%s.free", rn);
        if (rel >= SF_FIT_MU_POWER)
            for (int k = 0; k < np && !e; k++) {
                e = extra_numf(law, f->r.value[k], "%s.%s", rn, sf_fit_param_name(rel, k));
                if (!e) e = extra_numf(law, o->sigma_bootstrap && f->have_bs ? f->bs.sd[k] : f->r.sigma[k], "%s.%s.sigma", rn,
                                       sf_fit_param_name(rel, k));
            }
        for (int k = 0; k < np && !e; k++)
            for (int j = k + 1; j < np && !e; j++)
                if (f->r.is_free[k] && f->r.is_free[j] && f->r.sigma[k] > 0 && f->r.sigma[j] > 0)
                    e = extra_numf(law, f->r.covariance[k][j] / (f->r.sigma[k] * f->r.sigma[j]), "correlation.%s.%s.%s", rn,
                                   sf_fit_param_name(rel, k), sf_fit_param_name(rel, j));
        if (rel >= SF_FIT_MU_POWER && !e)
            for (int k = 0; k < np && !e; k++)
                for (int j = k + 1; j < np && !e; j++)
                    if (f->r.is_free[k] && f->r.is_free[j])
                        e = extra_numf(law, o->sigma_bootstrap && f->have_bs ? f->bs.covariance[k][j] : f->r.covariance[k][j],
                                       "%s.covariance.%s.%s", rn, sf_fit_param_name(rel, k), sf_fit_param_name(rel, j));
        if (!e) e = extra_numf(law, f->r.score, "collapse.%s", rn);
        for (int g = 0; g < ng && !e; g++) {
            size_t cnt;
            double s = sf_fit_score(rel, f->r.value, f->r.J_switch, o->fo.continuous, f->set->b, f->set->n, g, unit, &cnt);
            if (cnt) e = extra_numf(law, s, "collapse.%s.group.%d", rn, g + 1);
        }
        if (f->have_bs && !e) {
            e = extra_numf(law, (double)f->bs.n_ok, "bootstrap.%s.replicates", rn);
            if (!e) e = extra_numf(law, (double)f->bs.n_failed, "bootstrap.%s.failed", rn);
            if (!e) e = extra_numf(law, (double)f->bs.n_clusters, "bootstrap.%s.units", rn);
            if (!e) e = extra_fmt(law, f->bs.pooled ? "pooled" : "group", "bootstrap.%s.strata", rn);
            for (int k = 0; k < f->bs.n_stats && !e; k++) {
                const char *pn = k < np ? sf_fit_param_name(rel, k) : "J_switch";
                if (k < np && !f->r.is_free[k]) continue;
                e = extra_numf(law, f->bs.median[k], "bootstrap.%s.%s.median", rn, pn);
                if (!e) e = extra_numf(law, f->bs.sd[k], "bootstrap.%s.%s.sd", rn, pn);
                if (!e) e = extra_numf(law, f->bs.p16[k], "bootstrap.%s.%s.p16", rn, pn);
                if (!e) e = extra_numf(law, f->bs.p84[k], "bootstrap.%s.%s.p84", rn, pn);
            }
        }
    }
    return e;
}

/* collapse table: per block, both sides of relations (1)-(3) under the law */
static enum sf_err write_collapse(const struct sf_fit_request *o, const char *path, const struct sf_fit_group *gs, int ng,
                                  const struct sf_fit_blocks *all,
                                  const struct sf_law *law, int unit)
{
    struct sf_table_out of;
    enum sf_err e = sf_table_out_open(&of, path, "collapse");
    if (e) return e;
    FILE *fp = of.fp;
    sf_table_write_magic(fp);
    struct sf_table head = {0}; /* the header, collected, then written */
    e = sf_table_add_meta(&head, "kind", "collapse");
    if (!e) e = sf_table_add_history(&head, law->history, 0, NULL); /* the law's history ends with this fit */
    for (int i = 0; !e && i < SF_LAW_N_PARAMS; i++)
        e = sf_table_add_metaf(&head, "law", "%s %.17g +- %.17g", sf_law_param_name(i), law->value[i], law->sigma[i]);
    if (!e) e = sf_table_add_meta(&head, "continuous", law->continuous ? "1" : "0");
    if (!e) e = sf_table_add_meta(&head, "mu_column", o->mu_column);
    if (!e) e = sf_table_add_meta(&head, "relation.1", "lhs1 = J/mu, rhs1 = alpha (phi_J - phi)^2 (plot against phi)");
    if (!e) e = sf_table_add_meta(&head, "relation.2", "lhs2 = Theta^a mu^b, rhs2 = beta J^n1 or vartheta J^n2 (plot against J)");
    if (!e) e = sf_table_add_meta(&head, "relation.3", "lhs3 = J/(Theta^p mu^q), rhs3 = F2(phi) (plot against phi)");
    for (int g = 0; !e && g < ng; g++) {
        char pm[32] = "-", ly[32] = "-";
        if (isfinite(gs[g].phi_mean)) snprintf(pm, sizeof pm, "%.17g", gs[g].phi_mean);
        if (isfinite(gs[g].Ly)) snprintf(ly, sizeof ly, "%.17g", gs[g].Ly);
        e = sf_table_add_metaf(&head, "group", "%d file %s kind %s flow %s phi_mean %s Ly %s blocks %zu", g + 1,
                               gs[g].file, gs[g].homogeneous ? "homogeneous" : "inhomogeneous", gs[g].flow, pm, ly,
                               gs[g].n_used);
    }
    if (!e) sf_table_write_header(fp, &head);
    sf_table_free(&head);
    if (e) {
        sf_table_out_abort(&of);
        return e;
    }
    static const char *const names[] = {"group", "homogeneous", "group_phi_mean", "group_Ly", "y", "phi", "J", "mu",
                                        "Theta", "lhs1", "rhs1", "lhs2", "rhs2", "branch2", "lhs3", "rhs3"};
    static const char *const units[] = {"-", "-", "-", "a", "a", "-", "-", "-", "-", "-", "-", "-", "-", "-", "-", "-"};
    enum { NC = sizeof names / sizeof *names };
    sf_table_write_columns(fp, NC, names, units);
    double v[3][SF_FIT_MAX_PARAMS];
    for (int rel = 0; rel < 3; rel++)
        for (int k = 0; k < sf_fit_relation_n_params(rel); k++) v[rel][k] = law->value[sf_fit_param_law_index(rel, k)];
    double Js = law->value[SF_LAW_J_SWITCH];
    for (size_t i = 0; i < all->n; i++) {
        const struct sf_fit_block *b = &all->b[i];
        const struct sf_fit_group *g = &gs[b->group];
        double row[NC], ll, lr, s;
        row[0] = b->group + 1;
        row[1] = g->homogeneous;
        row[2] = g->phi_mean;
        row[3] = g->Ly;
        row[4] = sf_table_get(&g->t, all->row[i], g->c_y);
        row[5] = b->phi; row[6] = b->J; row[7] = b->mu; row[8] = b->Theta;
        for (int rel = 0; rel < 3; rel++) {
            int col = rel == 0 ? 9 : rel == 1 ? 11 : 14;
            sf_fit_sides(rel, v[rel], Js, law->continuous, b, unit, &ll, &lr, &s);
            row[col] = exp(ll);
            row[col + 1] = exp(lr);
        }
        double r1 = log(v[1][0]) + v[1][4] * log(b->J), r2 = log(v[1][1]) + v[1][5] * log(b->J);
        row[13] = law->continuous ? (r1 >= r2 ? 1 : 2) : (b->J > Js ? 1 : 2);
        sf_table_write_row(fp, NC, row);
    }
    return sf_table_out_commit(&of);
}

static void report(const struct sf_fit_fitted *f, enum sf_fit_relation rel)
{
    char line[1024];
    size_t len = (size_t)snprintf(line, sizeof line, "%s %s (%s space, %zu blocks, phi %.4g-%.4g):",
                                  rel < SF_FIT_MU_POWER ? "relation" : "law", sf_fit_relation_name(rel), space_name(rel),
                                  f->r.n_blocks, f->r.phi_min, f->r.phi_max);
    for (int k = 0; k < f->r.n_params && len < sizeof line; k++)
        if (f->r.is_free[k])
            len += (size_t)snprintf(line + len, sizeof line - len, " %s = %.6g +- %.2g", sf_fit_param_name(rel, k),
                                    f->r.value[k], f->r.sigma[k]);
    if (f->r.J_switch_fitted && len < sizeof line)
        len += (size_t)snprintf(line + len, sizeof line - len, " J_switch = %.4g", f->r.J_switch);
    if (len < sizeof line)
        snprintf(line + len, sizeof line - len, "; chi2/dof %.4g, collapse %.4g", f->r.dof > 0 ? f->r.chi2 / f->r.dof : NAN,
                 f->r.score);
    sf_log_info("%s", line);
}

enum sf_err sf_fit_session_run(const struct sf_fit_request *req, struct sf_fit_session *s, struct sf_law *law)
{
    memset(s, 0, sizeof *s);
    s->req = *req;
    struct sf_fit_request *o = &s->req;
    /* what the options imply: the closure's knobs follow the relations', --set gives the starts */
    o->co.continuous = o->fo.continuous;
    o->co.max_iterations = o->fo.max_iterations;
    for (int i = 0; i < SF_LAW_N_PARAMS; i++) {
        if (!o->set_given[i]) continue;
        o->co.start[i] = o->set_value[i];
        int r, k;
        if (i == SF_LAW_J_SWITCH) o->fo.J_switch = o->set_value[i];
        else if (!find_rel_param(sf_law_param_name(i), &r, &k)) o->fo.start[r][k] = o->set_value[i];
    }

    static char *stdin_name[] = {"-"};
    char **inputs = o->n_inputs ? o->inputs : stdin_name;
    int ng = o->n_inputs ? o->n_inputs : 1;
    struct sf_fit_group *gs = s->groups = calloc((size_t)ng, sizeof *gs);
    if (!gs) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    s->n_groups = ng;
    enum sf_err e = SF_OK;
    for (int k = 0; k < ng && !e; k++) {
        e = read_group(inputs[k], o->mu_column, &gs[k]);
        s->n_read = k + 1;
    }
    if (e) return e;

    /* weights: unit when asked, or when some table has no usable errors */
    int unit = o->fo.unit_weights, any_real = 0;
    for (int k = 0; k < ng && !unit; k++) {
        const struct sf_table *t = &gs[k].t;
        const char *missing = !column_usable(t, gs[k].c_J_err)    ? "J_err"
                              : !column_usable(t, gs[k].c_mu_err) ? "mu_err"
                              : !column_usable(t, gs[k].c_Th_err) ? "Theta_err"
                                                                  : NULL;
        if (missing) {
            sf_log_warn("%s: no usable '%s' column: fitting with unit weights (covariance scaled by chi2/dof)", gs[k].file,
                        missing);
            unit = 1;
        }
    }
    for (int k = 0; k < ng; k++) any_real |= gs[k].c_real >= 0;
    int by_real = o->boot_unit == SF_FIT_BOOT_REALIZATION || (o->boot_unit == SF_FIT_BOOT_AUTO && any_real);
    if (o->boot_unit == SF_FIT_BOOT_REALIZATION && !any_real) {
        return sf_err_set(SF_ERR_USAGE, "--bootstrap-unit realization: no input table has a 'realization' column");
    }
    o->fo.unit_weights = unit;
    o->fo.hom_floor = o->co.rel_floor;
    o->fo.phi_floor = o->phi_floor;
    o->co.unit_weights = unit;
    o->co.scale_covariance = o->fo.scale_covariance;
    s->unit = unit;
    s->by_real = by_real;
    e = collect(gs, ng, o, unit, by_real, &s->all, s->excluded);
    if (e) return e;
    size_t n_ex = 0;
    for (int k = 0; k < SF_FIT_EX_N; k++) n_ex += s->excluded[k];
    if (n_ex) {
        char detail[512] = "";
        size_t len = 0;
        for (int k = 0; k < SF_FIT_EX_N; k++)
            if (s->excluded[k] && len < sizeof detail)
                len += (size_t)snprintf(detail + len, sizeof detail - len, "%s%s %zu", len ? ", " : "", exclusion_names[k],
                                        s->excluded[k]);
        sf_log_info("%zu of %zu blocks excluded (%s)", n_ex, n_ex + s->all.n, detail);
    }
    /* block sets: relations 1-3 (by --use) and the homogeneous laws */
    s->rel_set.b = calloc(s->all.n ? s->all.n : 1, sizeof *s->rel_set.b);
    s->hom_set.b = calloc(s->all.n ? s->all.n : 1, sizeof *s->hom_set.b);
    if (!s->rel_set.b || !s->hom_set.b) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    int any_hom = 0;
    for (size_t i = 0; i < s->all.n; i++) {
        int h = gs[s->all.b[i].group].homogeneous;
        any_hom |= h;
        if (o->use == SF_FIT_USE_ALL || (o->use == SF_FIT_USE_HOMOGENEOUS) == (h != 0)) s->rel_set.b[s->rel_set.n++] = s->all.b[i];
        if (h) s->hom_set.b[s->hom_set.n++] = s->all.b[i];
    }
    for (int rel = SF_FIT_MU_POWER; rel < SF_FIT_N_RELATIONS; rel++) {
        if (o->fit[rel] == 2 && !s->hom_set.n) o->fit[rel] = 0;
        if (o->fit[rel] == 1 && !s->hom_set.n) {
            return sf_err_set(SF_ERR_USAGE, "--fit %s: no blocks from a homogeneous table (header 'kind homogeneous')",
                              sf_fit_relation_name(rel));
        }
    }
    if (!any_hom) sf_log_verbose("no homogeneous table: homogeneous laws not fitted");

    const char *boot_unit = by_real ? "realization" : "block";
    for (int rel = 0; rel < SF_FIT_N_RELATIONS && !e; rel++) {
        if (!o->fit[rel]) continue;
        struct sf_fit_blocks *set = rel >= SF_FIT_MU_POWER ? &s->hom_set : &s->rel_set;
        s->fr[rel].set = set;
        e = sf_fit_relation_fit(rel, set->b, set->n, &o->fo, &s->fr[rel].r);
        if (e && o->objective == SF_FIT_OBJ_CLOSURE && rel <= SF_FIT_REL3 && e != SF_ERR_NOMEM) {
            /* the closure fit does not need it: it then starts from the paper's (or --set) values only */
            sf_log_warn("%s (the closure fit goes on without this relation's constants as a start)", sf_err_message());
            e = SF_OK;
            continue;
        }
        if (e) break;
        s->fr[rel].done = 1;
        if (o->n_boot > 0) {
            e = sf_fit_bootstrap_run(rel, set->b, set->n, &o->fo, &s->fr[rel].r, (size_t)o->n_boot, o->seed + (uint64_t)rel,
                                     &s->fr[rel].bs);
            if (e) break;
            s->fr[rel].have_bs = 1;
            if (s->fr[rel].bs.pooled)
                sf_log_info("%s bootstrap: every table holds one unit: the %zu units are resampled across tables",
                            sf_fit_relation_name(rel), s->fr[rel].bs.n_clusters);
            else if (s->fr[rel].bs.n_clusters < 10 * (size_t)ng)
                sf_log_warn("relation %s: only %zu bootstrap units (%s) in %d group%s: the bootstrap spread is coarse "
                            "(try --bootstrap-unit block)", sf_fit_relation_name(rel), s->fr[rel].bs.n_clusters,
                            by_real ? "realizations" : "blocks", ng, ng == 1 ? "" : "s");
            if (s->fr[rel].bs.n_failed)
                sf_log_warn("relation %s: %zu of %ld bootstrap replicates failed to fit and were dropped",
                            sf_fit_relation_name(rel), s->fr[rel].bs.n_failed, o->n_boot);
        }
        report(&s->fr[rel], rel);
        if (rel == SF_FIT_REL1 && s->fr[rel].r.n_undefined)
            sf_log_warn("relation (1): %zu block%s at or above the fitted phi_J = %.6g (densest phi = %.6g): fitted in the "
                        "sqrt form, they only add residual; left out of the collapse score",
                        s->fr[rel].r.n_undefined, s->fr[rel].r.n_undefined == 1 ? "" : "s", s->fr[rel].r.value[1], s->fr[rel].r.phi_max);
    }
    if (e) return e;
    if (o->objective == SF_FIT_OBJ_CLOSURE) {
        e = run_closure_fit(o, s->fr, &s->rel_set, ng, by_real, &s->cf);
        if (e) return e;
    }
    free(law->history); /* replaced: the inputs' history, then this command */
    law->history = NULL;
    e = build_history(gs, ng, o->argc, o->argv, &law->history);
    if (!e) e = fill_law(o, gs, ng, s->fr, &s->cf, s->excluded, s->all.n, unit, boot_unit, law);
    if (!e) e = closure_report(o, gs, ng, s->fr, &s->rel_set, unit, law);
    return e;
}

enum sf_err sf_fit_session_write_collapse(const struct sf_fit_session *s, const struct sf_law *law, const char *path)
{
    return write_collapse(&s->req, path, s->groups, s->n_groups, &s->all, law, s->unit);
}

void sf_fit_session_free(struct sf_fit_session *s)
{
    for (int k = 0; k < s->n_read; k++) sf_table_free(&s->groups[k].t);
    free(s->groups);
    free(s->all.b);
    free(s->all.row);
    free(s->rel_set.b);
    free(s->hom_set.b);
    memset(s, 0, sizeof *s);
}
