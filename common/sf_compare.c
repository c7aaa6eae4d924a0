/* sf_compare: prediction against a measured profile (see sf_compare.h). */
#include "sf_compare.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sf_parse.h"
#include "sf_scene.h"

const char *sf_compare_name(int q)
{
    static const char *names[] = {"phi", "J", "mu", "Theta", "u"};
    return q >= 0 && q < SF_COMPARE_NQ ? names[q] : "?";
}

static enum sf_err meta_number(const struct sf_profile *p, const char *key, double *v, int required)
{
    enum sf_err e = sf_table_meta_number(&p->t, p->path, key, v);
    if (e == SF_EOF) return required ? sf_err_set(SF_ERR_FORMAT, "%s: no '%s' in the header", p->path, key) : SF_OK;
    if (e) return e;
    if (!isfinite(*v)) /* a profile's numbers are all defined */
        return sf_err_set(SF_ERR_FORMAT, "%s: header '%s': expected a number, got '%s'", p->path, key,
                          sf_table_meta(&p->t, key));
    return SF_OK;
}

static enum sf_err flow_from_scene_lines(struct sf_profile *p)
{
    char *text = sf_table_meta_lines(&p->t, "scene"); /* the scene an sf-bin table carries */
    if (!text) return SF_OK;
    struct sf_scene sc;
    enum sf_err e = sf_scene_parse(text, p->path, &sc);
    free(text);
    if (e) {
        sf_scene_free(&sc);
        return sf_err_set(SF_ERR_FORMAT, "%s: the scene in the header does not parse", p->path);
    }
    /* the flow's shape at unit rate; its forcing is named by sf-predict's
     * name for it, else by the parameter that fixes the shape (modes, file) */
    const char *name = sc.flow.desc ? sc.flow.desc->name : "rest";
    const struct sf_flow_desc *d = sf_flow_find(name);
    if (!d || !(d->forcing || d->shape_param)) {
        snprintf(p->forcing, sizeof p->forcing, "%s", name);
        goto done; /* shear or rest: no periodic forcing to predict */
    }
    snprintf(p->forcing, sizeof p->forcing, "%s", d->forcing ? d->forcing : sf_scene_text(&sc.flow, d->shape_param));
    if ((e = sf_flow_from_scene(&p->flow, &sc, p->Ly))) goto done;
    p->flow.rate = 1.0;
    p->have_flow = 1;
    if (sc.flow.desc && sc.flow.desc->n_params && !strcmp(sc.flow.desc->params[0].name, "amplitude"))
        p->amplitude = sf_scene_number(&sc.flow, "amplitude");
done:
    sf_scene_free(&sc);
    return e;
}

enum sf_err sf_profile_read(const char *path, struct sf_profile *p)
{
    memset(p, 0, sizeof *p);
    p->path = path;
    p->amplitude = p->drag_factor = p->P_mean = NAN;
    p->viscosity = 1;
    enum sf_err e = sf_table_read(path, &p->t);
    if (e) return e;
    /* the viscosity: absent or undefined (nan) is the default 1 */
    e = sf_table_meta_number(&p->t, path, "viscosity", &p->viscosity);
    if (e == SF_EOF || (!e && isnan(p->viscosity))) p->viscosity = 1, e = SF_OK;
    else if (!e && !(p->viscosity > 0))
        e = sf_err_set(SF_ERR_FORMAT, "%s: header 'viscosity': expected a positive number, got '%s'", path,
                       sf_table_meta(&p->t, "viscosity"));
    if (e) goto fail;
    if ((e = meta_number(p, "Ly", &p->Ly, 1)) || (e = meta_number(p, "phi_mean", &p->phibar, 1)) ||
        (e = meta_number(p, "block_width", &p->width, 1)) || (e = meta_number(p, "P_mean", &p->P_mean, 0)))
        goto fail;
    int cy = sf_table_column(&p->t, "y");
    if (cy < 0 || sf_table_column(&p->t, "phi") < 0) {
        e = sf_err_set(SF_ERR_FORMAT, "%s: needs the columns y and phi", path);
        goto fail;
    }
    if (!(p->Ly > 0) || !(p->width > 0)) {
        e = sf_err_set(SF_ERR_FORMAT, "%s: Ly and block_width must be positive", path);
        goto fail;
    }
    p->n = (int)p->t.n_rows;
    double nb = p->Ly / p->width;
    if (fabs(nb - p->n) > 1e-9 * nb) {
        e = sf_err_set(SF_ERR_FORMAT, "%s: %d rows, but Ly/block_width = %g blocks", path, p->n, nb);
        goto fail;
    }
    for (int k = 0; k < p->n; k++)
        if (!(fabs(sf_table_get(&p->t, k, cy) - (k + 0.5) * p->width) <= 1e-9 * p->Ly)) {
            e = sf_err_set(SF_ERR_FORMAT, "%s: row %d is at y = %g, not at the block centre (k + 1/2) width = %g", path,
                           k + 1, sf_table_get(&p->t, k, cy), (k + 0.5) * p->width);
            goto fail;
        }
    /* the forcing: an sf-predict table names it, an sf-bin table carries its scene */
    const char *fname = sf_table_meta(&p->t, "forcing");
    const char *tool = sf_table_meta(&p->t, "tool");
    if (tool && !strcmp(tool, "sf-predict") && fname) {
        snprintf(p->forcing, sizeof p->forcing, "%s", fname);
        const struct sf_flow_desc *d = sf_flow_forcing(fname);
        if (d) sf_flow_init(&p->flow, d, 1.0, p->Ly), p->have_flow = 1;
        else if (strchr(fname, ':')) {
            sf_flow_init(&p->flow, &sf_flow_harmonics, 1.0, p->Ly);
            if (sf_flow_set_harmonics(&p->flow, fname, "forcing") == SF_OK) p->have_flow = 1;
        }
        /* drag_factor, a checked number; tables before it have only the text
         * "NAME (FACTOR x 9/2 phi)" */
        const char *drag = sf_table_meta(&p->t, "drag");
        double f;
        if (sf_table_meta(&p->t, "drag_factor")) {
            if ((e = sf_table_meta_number(&p->t, path, "drag_factor", &f))) goto fail;
            p->drag_factor = f, p->drag_name = drag ? drag : "drag_factor";
        } else if (drag) {
            const char *x = strchr(drag, '(');
            char *end;
            f = x ? strtod(x + 1, &end) : NAN;
            if (x && end != x + 1 && isfinite(f)) p->drag_factor = f, p->drag_name = drag;
        }
    } else {
        if ((e = flow_from_scene_lines(p))) goto fail;
        const char *dr = sf_table_meta(&p->t, "drag_radius");
        if (dr && !strcmp(dr, "own")) p->drag_factor = 1.2 / 1.872, p->drag_name = "bidisperse";
        else if (dr && !strcmp(dr, "small")) p->drag_factor = 1.0 / 1.872, p->drag_name = "small-radius";
    }
    return SF_OK;
fail:
    sf_profile_free(p);
    return e;
}

void sf_profile_free(struct sf_profile *p)
{
    sf_table_free(&p->t);
    if (p->have_flow) sf_flow_free(&p->flow);
    p->have_flow = 0;
}

int sf_flow_same_shape(const struct sf_flow *a, const struct sf_flow *b, double Ly)
{
    double fa[64], fb[64], ma = 0, mb = 0;
    for (int i = 0; i < 64; i++) {
        double y = Ly * (i + 0.25) / 64;
        fa[i] = sf_flow_velocity(a, y);
        fb[i] = sf_flow_velocity(b, y);
        ma = fmax(ma, fabs(fa[i]));
        mb = fmax(mb, fabs(fb[i]));
    }
    if (!(ma > 0) || !(mb > 0)) return 0;
    for (int i = 0; i < 64; i++)
        if (fabs(fa[i] / ma - fb[i] / mb) > 1e-9) return 0;
    return 1;
}

void sf_compare_free(struct sf_compare_result *r)
{
    free(r->phi);
    for (int q = 0; q < SF_COMPARE_NQ; q++) free(r->lo[q]);
    memset(r, 0, sizeof *r);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* the q-quantile of n sorted values, linear between order statistics (as GSL's) */
static double quantile_sorted(const double *x, int n, double q)
{
    double h = (n - 1) * q;
    int i = (int)floor(h);
    if (i >= n - 1) return x[n - 1];
    return x[i] + (h - i) * (x[i + 1] - x[i]);
}

static void block_mean(const double *v, int n_fine, int ratio, int j, double *out)
{
    double s = 0;
    for (int i = 0; i < ratio; i++) s += v[(j * ratio + i) % n_fine];
    *out = s / ratio;
}

/* A sum of squares, also kept as scale^2 ssq (as LAPACK's dnrm2) so that
 * values near the largest double do not overflow it into inf; the plain sum
 * is used whenever it is finite (the results of every ordinary profile stay
 * as they were, to the last bit). */
struct sumsq { double sum, scale, ssq; };

static void sumsq_add(struct sumsq *s, double x)
{
    double a = fabs(x);
    s->sum += x * x;
    if (a == 0) return;
    if (a > s->scale) {
        s->ssq = 1 + s->ssq * (s->scale / a) * (s->scale / a);
        s->scale = a;
    } else {
        s->ssq += (a / s->scale) * (a / s->scale);
    }
}

static double sumsq_rms(const struct sumsq *s, long n)
{
    return isfinite(s->sum) ? sqrt(s->sum / (double)n) : s->scale * sqrt(s->ssq / (double)n);
}

/* sqrt(a / b) of two sums of squares */
static double sumsq_ratio(const struct sumsq *a, const struct sumsq *b)
{
    if (isfinite(a->sum) && isfinite(b->sum) && b->sum > 0) return sqrt(a->sum / b->sum);
    return a->scale == 0 ? 0 : a->scale / b->scale * sqrt(a->ssq / b->ssq);
}

enum sf_err sf_compare(const struct sf_profile *p, const struct sf_prediction_view *v, struct sf_compare_result *r)
{
    memset(r, 0, sizeof *r);
    double ratio_d = p->width / v->dy;
    int ratio = (int)floor(ratio_d + 0.5);
    if (ratio < 1 || fabs(ratio_d - ratio) > 1e-9 * ratio_d || fabs(v->n * v->dy - p->Ly) > 1e-9 * p->Ly)
        return sf_err_set(SF_ERR_USAGE, "--compare: %s has blocks of %g a over Ly = %g; the prediction's width %g "
                                        "must divide it", p->path, p->width, p->Ly, v->dy);
    const int nb = p->n;
    r->n_blocks = nb;
    r->phi = calloc(5 * (size_t)nb, sizeof *r->phi);
    if (!r->phi) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    r->J = r->phi + nb;
    r->mu = r->J + nb;
    r->Theta = r->mu + nb;
    r->u = r->Theta + nb;
    int have_bands = v->phi_lo != NULL;
    if (have_bands)
        for (int q = 0; q < 4; q++) {
            r->lo[q] = calloc(2 * (size_t)nb, sizeof *r->lo[q]);
            if (!r->lo[q]) return sf_err_set(SF_ERR_NOMEM, "out of memory");
            r->hi[q] = r->lo[q] + nb;
        }
    double *tau = malloc((size_t)nb * sizeof *tau);
    if (!tau) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    for (int j = 0; j < nb; j++) {
        block_mean(v->phi, v->n, ratio, j, &r->phi[j]);
        block_mean(v->tau, v->n, ratio, j, &tau[j]);
        r->mu[j] = fabs(tau[j]);
        block_mean(v->Theta, v->n, ratio, j, &r->Theta[j]);
        block_mean(v->u, v->n, ratio, j, &r->u[j]);
        if (have_bands) {
            const double *lo[4] = {v->phi_lo, v->J_lo, v->mu_lo, v->Theta_lo}, *hi[4] = {v->phi_hi, v->J_hi, v->mu_hi, v->Theta_hi};
            for (int q = 0; q < 4; q++) {
                block_mean(lo[q], v->n, ratio, j, &r->lo[q][j]);
                block_mean(hi[q], v->n, ratio, j, &r->hi[q][j]);
            }
        }
    }
    free(tau);
    for (int j = 0; j < nb; j++)
        r->J[j] = fabs(r->u[(j + 1) % nb] - r->u[(j + nb - 1) % nb]) / (2 * p->width);
    if (have_bands && v->u_samples && v->n_samples >= 2) {
        /* J's band as J is compared: central differences of block velocities, per sample */
        const int ns = v->n_samples;
        double *ub = malloc(sizeof(double) * ((size_t)nb + (size_t)ns));
        double *col = ub ? ub + nb : NULL;
        double *Js = malloc(sizeof(double) * (size_t)ns * nb);
        if (!ub || !Js) {
            free(ub), free(Js);
            return sf_err_set(SF_ERR_NOMEM, "out of memory");
        }
        for (int s = 0; s < ns; s++) {
            const double *us = v->u_samples + (size_t)s * v->n;
            for (int j = 0; j < nb; j++) block_mean(us, v->n, ratio, j, &ub[j]);
            for (int j = 0; j < nb; j++)
                Js[(size_t)j * ns + s] = fabs(ub[(j + 1) % nb] - ub[(j + nb - 1) % nb]) / (2 * p->width);
        }
        for (int j = 0; j < nb; j++) {
            memcpy(col, Js + (size_t)j * ns, sizeof(double) * ns);
            qsort(col, (size_t)ns, sizeof *col, cmp_double);
            double level = v->band_level > 0 ? v->band_level : 0.68268949213708585;
            double lo = quantile_sorted(col, ns, 0.5 * (1 - level)), hi = quantile_sorted(col, ns, 0.5 * (1 + level));
            sf_compare_widen_band(r->J[j], v->J_widen, 1, &lo, &hi);
            r->lo[SF_COMPARE_J][j] = lo;
            r->hi[SF_COMPARE_J][j] = hi;
        }
        free(ub);
        free(Js);
    }
    for (int j = 0; j < nb; j++) r->u[j] /= v->Lambda; /* u/kappa with A = 1 */
    /* the measured columns */
    static const char *col[SF_COMPARE_NQ] = {"phi", "J", "mu", "Theta", "ux"};
    const double *pred[SF_COMPARE_NQ] = {r->phi, r->J, r->mu, r->Theta, r->u};
    for (int q = 0; q < SF_COMPARE_NQ; q++) {
        r->rms[q] = r->max[q] = r->nrms[q] = r->rel_rms[q] = r->rel_max[q] = NAN; /* undefined until measured */
        r->inside[q] = r->overlap[q] = NAN;
        int c = sf_table_column(&p->t, col[q]);
        char ename[32];
        snprintf(ename, sizeof ename, "%s_err", col[q]);
        int ce = sf_table_column(&p->t, ename);
        if (c < 0) continue;
        double scale = q == SF_COMPARE_U ? p->amplitude : 1.0;
        if (q == SF_COMPARE_U && !(isfinite(scale) && scale != 0)) continue;
        struct sumsq s2 = {0, 0, 0}, rs2 = {0, 0, 0}, m2 = {0, 0, 0};
        double mx = 0, rmx = 0;
        long cnt = 0, rel = 0, in = 0, ov = 0, nband = 0;
        for (int j = 0; j < nb; j++) {
            double m = sf_table_get(&p->t, j, c) / scale, err = ce >= 0 ? sf_table_get(&p->t, j, ce) / fabs(scale) : 0;
            if (!isfinite(m)) continue;
            double d = m - pred[q][j], rd = m > 0 ? -d / m : 0;
            if (!isfinite(d) || !isfinite(rd)) /* no table or header gets an inf */
                return sf_err_set(SF_ERR_FORMAT, "--compare: %s: y = %g: %s = %g, whose error against the prediction "
                                                 "(%g) is not a finite number: not a profile of this flow",
                                  p->path, (j + 0.5) * p->width, col[q], m * scale, pred[q][j] * scale);
            sumsq_add(&s2, d);
            sumsq_add(&m2, m);
            mx = fmax(mx, fabs(d));
            cnt++;
            if (q != SF_COMPARE_PHI && q != SF_COMPARE_U && m > 0) {
                sumsq_add(&rs2, rd);
                rmx = fmax(rmx, fabs(rd));
                rel++;
            }
            if (q == SF_COMPARE_J && m > 0 && pred[q][j] > 0) {
                double dl = log10(m) - log10(pred[q][j]);
                r->logJ_rms += dl * dl;
                r->logJ_max = fmax(r->logJ_max, fabs(dl));
                r->n_logJ++;
            }
            if (have_bands && q < 4) {
                double lo = fmin(r->lo[q][j], r->hi[q][j]), hi = fmax(r->lo[q][j], r->hi[q][j]);
                nband++;
                in += m >= lo && m <= hi;
                if (!isfinite(err)) err = 0;
                ov += m + err >= lo && m - err <= hi;
            }
        }
        r->n[q] = cnt;
        r->rms[q] = cnt ? sumsq_rms(&s2, cnt) : NAN;
        r->nrms[q] = cnt && m2.scale > 0 ? sumsq_ratio(&s2, &m2) : NAN;
        if (!isfinite(r->nrms[q])) r->nrms[q] = NAN; /* measured values ~ 0: no scale to normalise by */
        r->max[q] = cnt ? mx : NAN;
        r->rel_rms[q] = rel ? sumsq_rms(&rs2, rel) : NAN;
        r->rel_max[q] = rel ? rmx : NAN;
        if (nband) {
            r->inside[q] = (double)in / nband;
            r->overlap[q] = (double)ov / nband;
        }
    }
    r->logJ_rms = r->n_logJ ? sqrt(r->logJ_rms / r->n_logJ) : NAN;
    if (!r->n_logJ) r->logJ_max = NAN;
    double eta = p->viscosity;
    r->P_pred = isfinite(p->amplitude) ? eta * fabs(p->amplitude) / v->Lambda : NAN; /* a = A = 1 */
    r->P_meas = p->P_mean;
    return SF_OK;
}

void sf_compare_widen_band(double x, double d, int log_space, double *lo, double *hi)
{
    if (!(d > 0) || !isfinite(*lo) || !isfinite(*hi)) return;
    if (!log_space) {
        double l = x - *lo, h = *hi - x;
        *lo = x - sqrt(l * l + d * d);
        *hi = x + sqrt(h * h + d * d);
    } else if (x > 0 && *lo > 0 && *hi > 0) {
        double l = log(x / *lo), h = log(*hi / x);
        *lo = x * exp(-sqrt(l * l + d * d));
        *hi = x * exp(sqrt(h * h + d * d));
    }
}
