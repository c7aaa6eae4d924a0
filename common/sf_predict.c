/* sf_predict: the well-posed prediction problem (see sf_predict.h). */
#include "sf_predict.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- the constitutive map tau -> state ------------------------------------ */

/* the homogeneous laws at phi, in the closure's terms (branch 1; clamped above phi_J) */
static void hom_point(const struct sf_hom_law *h, double phi, struct sf_closure_point *pt)
{
    memset(pt, 0, sizeof *pt);
    pt->phi = phi;
    double gap = h->phi_J - phi;
    if (!(gap > 1e-12)) {
        gap = 1e-12;
        pt->flags |= SF_CLOSURE_FLAG_CLAMPED;
    }
    pt->lnJ = log(gap / h->c_phi) / h->x_phi;
    pt->J = exp(pt->lnJ);
    pt->dlnJ = -1.0 / (h->x_phi * gap);
    double Jx = h->c_mu * pow(pt->J, h->x_mu);
    pt->mu = h->mu_J + Jx;
    pt->lnmu = log(pt->mu);
    pt->dlnmu = h->x_mu * Jx / pt->mu * pt->dlnJ;
    pt->Theta = h->c_Theta * pow(pt->J, h->x_Theta);
    pt->lnTheta = log(pt->Theta);
    pt->dlnTheta = h->x_Theta * pt->dlnJ;
    pt->branch = SF_BRANCH_1;
}

enum sf_err sf_hom_law_from_law(const struct sf_law *law, struct sf_hom_law *h, double cov[8][8])
{
    static const char *key[8] = {"phi_power.phi_J", "phi_power.c", "phi_power.x", "mu_J.mu_J",
                                 "mu_J.c",          "mu_J.x",      "Theta_power.c", "Theta_power.x"};
    static const int fit[8] = {0, 0, 0, 1, 1, 1, 2, 2};
    double v[8];
    memset(cov, 0, sizeof(double) * 64);
    for (int i = 0; i < 8; i++) {
        const char *t = sf_law_get_extra(law, key[i]);
        char *end;
        if (!t || (v[i] = strtod(t, &end), end == t) || !isfinite(v[i]))
            return sf_err_set(SF_ERR_USAGE, "law: no homogeneous law '%s' (fit them: sf-fit --fit hom ... with "
                                            "homogeneous tables)", key[i]);
        char k2[64];
        snprintf(k2, sizeof k2, "%s.sigma", key[i]);
        const char *sg = sf_law_get_extra(law, k2);
        double sd = sg ? strtod(sg, NULL) : 0;
        cov[i][i] = isfinite(sd) ? sd * sd : 0;
    }
    for (int i = 0; i < 8; i++)
        for (int j = i + 1; j < 8; j++) {
            if (fit[i] != fit[j]) continue;
            /* "mu_J.covariance.mu_J.c": the fit's name, then the two parameter names */
            const char *fi = key[i], *pi = strchr(fi, '.') + 1, *pj = strchr(key[j], '.') + 1;
            char k2[96];
            snprintf(k2, sizeof k2, "%.*s.covariance.%s.%s", (int)(pi - fi - 1), fi, pi, pj);
            const char *c = sf_law_get_extra(law, k2);
            double cv = c ? strtod(c, NULL) : 0;
            cov[i][j] = cov[j][i] = isfinite(cv) ? cv : 0;
        }
    h->phi_J = v[0], h->c_phi = v[1], h->x_phi = v[2], h->mu_J = v[3], h->c_mu = v[4], h->x_mu = v[5];
    h->c_Theta = v[6], h->x_Theta = v[7];
    return SF_OK;
}

void sf_predict_law_point(const struct sf_predict_law *pl, double phi, struct sf_closure_point *pt)
{
    if (pl->hom) hom_point(pl->hom, phi, pt);
    else sf_closure_eval(pl->closure, phi, pt);
}

static double lnmu_at(const struct sf_predict_law *pl, double phi, struct sf_closure_point *pt)
{
    sf_predict_law_point(pl, phi, pt);
    return pt->lnmu;
}

/* mu falls strictly on [lo, hi] (sampled) */
static int falls(const struct sf_predict_law *pl, double lo, double hi)
{
    struct sf_closure_point pt;
    double prev = lnmu_at(pl, lo, &pt);
    for (int i = 1; i <= 2000; i++) {
        double m = lnmu_at(pl, lo + (hi - lo) * i / 2000, &pt);
        if (!(m < prev)) return 0;
        prev = m;
    }
    return 1;
}

static enum sf_err law_finish(struct sf_predict_law *pl, double phi_lo, double phi_hi);

enum sf_err sf_predict_law_init(struct sf_predict_law *pl, const struct sf_closure *c, double phi_lo, double phi_hi)
{
    memset(pl, 0, sizeof *pl);
    pl->closure = c;
    if (!(phi_hi > 0)) {
        /* the smallest mu above the branch-1 maximum, below the clamp */
        double from = c->phi_mu_max > 0 ? c->phi_mu_max : 0.3;
        double ephi[32], emu[32];
        int emax[32];
        int ne = sf_closure_mu_extrema(c, from, c->phi_clamp, 32, ephi, emu, emax);
        double best = HUGE_VAL;
        for (int i = 0; i < ne; i++)
            if (!emax[i] && emu[i] < best) best = emu[i], phi_hi = ephi[i];
        if (!(best < HUGE_VAL))
            return sf_err_set(SF_ERR_USAGE, "law: mu(phi) has no minimum below phi_J: give --phi-hi");
    }
    if (!(phi_lo > 0)) {
        /* the largest phi below phi_hi where mu has a maximum */
        double ephi[32], emu[32];
        int emax[32];
        int ne = sf_closure_mu_extrema(c, 0.3, phi_hi, 32, ephi, emu, emax);
        phi_lo = 0;
        for (int i = 0; i < ne; i++)
            if (emax[i] && ephi[i] < phi_hi) phi_lo = ephi[i];
        if (!(phi_lo > 0))
            return sf_err_set(SF_ERR_USAGE, "law: mu(phi) has no maximum below phi_hi = %.6g: give --phi-lo", phi_hi);
    }
    if (!(phi_lo < phi_hi) || !(phi_hi <= c->phi_clamp))
        return sf_err_set(SF_ERR_USAGE, "law: the branch [%.6g, %.6g] is empty or beyond phi_J", phi_lo, phi_hi);
    return law_finish(pl, phi_lo, phi_hi);
}

/* the branch's ends, checked */
static enum sf_err law_finish(struct sf_predict_law *pl, double phi_lo, double phi_hi)
{
    if (!falls(pl, phi_lo, phi_hi))
        return sf_err_set(SF_ERR_USAGE, "law: mu(phi) does not fall strictly on [%.6g, %.6g]: the inversion "
                                        "mu -> phi needs a monotone branch (--phi-lo, --phi-hi)", phi_lo, phi_hi);
    struct sf_closure_point hi, lo;
    sf_predict_law_point(pl, phi_hi, &hi);
    sf_predict_law_point(pl, phi_lo, &lo);
    pl->phi_lo = phi_lo;
    pl->phi_hi = phi_hi;
    pl->mu_min = hi.mu;
    pl->mu_max = lo.mu;
    pl->J_hi = hi.J;
    pl->Theta_hi = hi.Theta;
    pl->J_lo = lo.J;
    pl->Theta_lo = lo.Theta;
    pl->core_slope = hi.J / hi.mu;
    pl->branch_hi = hi.branch;
    pl->branch_lo = lo.branch;
    return SF_OK;
}

enum sf_err sf_predict_law_init_hom(struct sf_predict_law *pl, const struct sf_hom_law *h, double phi_lo, double phi_hi)
{
    memset(pl, 0, sizeof *pl);
    pl->hom = h;
    if (!(h->phi_J > 0 && h->phi_J < 1) || !(h->c_phi > 0) || !(h->x_phi > 0) || !(h->mu_J >= 0) || !(h->c_mu > 0) ||
        !(h->x_mu > 0) || !(h->c_Theta > 0) || !isfinite(h->x_Theta))
        return sf_err_set(SF_ERR_USAGE, "law: the homogeneous laws need 0 < phi_J < 1, c_phi, x_phi, c_mu, x_mu, "
                                        "c_Theta > 0 and mu_J >= 0 (phi_power, mu_J, Theta_power)");
    if (!(phi_hi > 0)) phi_hi = h->phi_J - 1e-4;
    if (!(phi_lo > 0)) phi_lo = h->phi_J - h->c_phi; /* J = 1 */
    if (!(phi_lo < phi_hi) || !(phi_hi < h->phi_J))
        return sf_err_set(SF_ERR_USAGE, "law: the branch [%.6g, %.6g] is empty or beyond phi_J = %.6g", phi_lo, phi_hi,
                          h->phi_J);
    return law_finish(pl, phi_lo, phi_hi);
}

/* phi on the branch with mu(phi) = m, mu_min <= m <= mu_max: safeguarded
 * Newton on ln mu, which falls strictly */
static double invert(const struct sf_predict_law *pl, double m, struct sf_closure_point *pt)
{
    double target = log(m), a = pl->phi_lo, b = pl->phi_hi;
    double la = log(pl->mu_max), lb = log(pl->mu_min);
    double x = la > lb ? a + (b - a) * (la - target) / (la - lb) : 0.5 * (a + b);
    for (int it = 0; it < 100; it++) {
        double f = lnmu_at(pl, x, pt) - target;
        if (f > 0) a = x; else b = x;       /* ln mu above the target: phi too small */
        if (f == 0 || b - a < 1e-15) break;
        double step = pt->dlnmu != 0 ? f / pt->dlnmu : 0;
        double nx = x - step;
        if (!(nx > a && nx < b) || pt->dlnmu == 0) nx = 0.5 * (a + b);
        if (fabs(nx - x) < 1e-16) { x = nx; break; }
        x = nx;
    }
    lnmu_at(pl, x, pt);
    return x;
}

void sf_predict_law_eval(const struct sf_predict_law *pl, double tau, struct sf_predict_state *s)
{
    double m = fabs(tau), sg = tau > 0 ? 1.0 : (tau < 0 ? -1.0 : 0.0);
    memset(s, 0, sizeof *s);
    s->mu = m;
    if (m < pl->mu_min) {
        s->phi = pl->phi_hi;
        s->G = pl->core_slope * tau;
        s->J = fabs(s->G);
        s->dG = pl->core_slope;
        s->Theta = pl->Theta_hi;
        s->branch = SF_PREDICT_BRANCH_CORE;
        s->flags = SF_PREDICT_FLAG_CORE;
        return;
    }
    if (m > pl->mu_max) {
        s->phi = pl->phi_lo;
        s->J = pl->J_lo;
        s->G = sg * pl->J_lo;
        s->Theta = pl->Theta_lo;
        s->branch = pl->branch_lo;
        s->flags = SF_PREDICT_FLAG_BEYOND;
        return;
    }
    struct sf_closure_point pt;
    double phi = invert(pl, m, &pt);
    s->phi = phi;
    s->J = pt.J;
    s->G = sg * pt.J;
    s->Theta = pt.Theta;
    s->branch = pt.branch;
    s->flags = pt.flags;
    /* dphi/d|tau| = 1/(mu dlnmu); dJ/dphi = J dlnJ */
    double dphi_dm = pt.dlnmu != 0 ? 1.0 / (pt.mu * pt.dlnmu) : 0.0;
    s->dphi = sg * dphi_dm;
    s->dG = pt.J * pt.dlnJ * dphi_dm;
}

/* ---- the problem ------------------------------------------------------------ */

static int odd_about_zero_even_about_quarter(const struct sf_flow *f, double Ly)
{
    double scale = 0;
    for (int i = 0; i < 256; i++) scale = fmax(scale, fabs(sf_flow_velocity(f, Ly * i / 256)));
    if (!(scale > 0)) return 0;
    for (int i = 0; i < 257; i++) {
        double y = Ly * (i + 0.123) / 257;
        double v = sf_flow_velocity(f, y);
        if (fabs(v + sf_flow_velocity(f, Ly - y)) > 1e-12 * scale) return 0;
        if (fabs(v - sf_flow_velocity(f, 0.5 * Ly - y)) > 1e-12 * scale) return 0;
    }
    return 1;
}

enum sf_err sf_predict_problem_init(struct sf_predict_problem *p, const struct sf_predict_law *pl,
                                    const struct sf_flow *shape, double Ly, double dy, double drag_factor,
                                    double phibar, int quarter)
{
    memset(p, 0, sizeof *p);
    double nb = Ly / dy;
    if (!(dy > 0) || !(fabs(nb - floor(nb + 0.5)) < 1e-9 * nb) || nb < 4)
        return sf_err_set(SF_ERR_USAGE, "--block-width: Ly/width must be an integer >= 4, got %g", nb);
    int nper = (int)floor(nb + 0.5);
    p->symmetric = odd_about_zero_even_about_quarter(shape, Ly);
    if (quarter) {
        if (nper % 4)
            return sf_err_set(SF_ERR_USAGE, "--domain quarter: Ly/(4 width) must be an integer, got %g", nb / 4);
        if (!p->symmetric)
            return sf_err_set(SF_ERR_USAGE, "--domain quarter: the forcing is not odd about y = 0 and even about Ly/4");
    }
    p->law = pl;
    p->quarter = quarter != 0;
    p->n = quarter ? nper / 4 : nper;
    if (p->n < 2)
        return sf_err_set(SF_ERR_USAGE, "--block-width: only %d blocks in the solved domain", p->n);
    p->Ly = Ly;
    p->dy = Ly / nper;
    p->drag = 4.5 * drag_factor;
    p->phibar = phibar;
    int n = p->n;
    p->yc = malloc(4 * (size_t)n * sizeof *p->yc);
    if (!p->yc) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    p->yf = p->yc + n;
    p->fc = p->yf + n;
    p->ff = p->fc + n;
    for (int k = 0; k < n; k++) {
        p->yc[k] = (k + 0.5) * p->dy;
        p->yf[k] = (k + 1) * p->dy;
        p->fc[k] = sf_flow_velocity(shape, p->yc[k]);
        p->ff[k] = sf_flow_velocity(shape, p->yf[k]);
    }
    return SF_OK;
}

void sf_predict_problem_free(struct sf_predict_problem *p)
{
    free(p->yc);
    memset(p, 0, sizeof *p);
}

/* Jacobian entries as triplets (row, column, value); duplicates add */
struct triplets {
    int n, cap;
    int *row, *col;
    double *val;
};

static void put(struct triplets *t, int r, int c, double v)
{
    if (!t || t->n >= t->cap) return;
    t->row[t->n] = r;
    t->col[t->n] = c;
    t->val[t->n] = v;
    t->n++;
}

/* at most 4 entries per kinematic row, 5 per momentum row, n in the mass row */
static int triplets_alloc(struct triplets *t, int n)
{
    t->n = 0;
    t->cap = 10 * n + 8;
    t->row = malloc((size_t)t->cap * sizeof *t->row);
    t->col = malloc((size_t)t->cap * sizeof *t->col);
    t->val = malloc((size_t)t->cap * sizeof *t->val);
    if (t->row && t->col && t->val) return 0;
    free(t->row), free(t->col), free(t->val);
    return -1;
}

static void triplets_free(struct triplets *t)
{
    free(t->row), free(t->col), free(t->val);
}

static void residual_triplets(const struct sf_predict_problem *p, const double *x, double *R, struct triplets *jt)
{
    const int n = p->n;
    const double h = p->dy, D = p->drag;
    const double *tau = x, *u = x + n;
    const double L = x[2 * n];
    struct sf_predict_state st[2], *sk = &st[0], *sn = &st[1];
    if (jt) jt->n = 0;
    double mass = 0;
    sf_predict_law_eval(p->law, tau[0], sk);
    for (int k = 0; k < n; k++) {
        /* kinematics of block k */
        int km = k ? k - 1 : n - 1;
        double ul = k ? u[k - 1] : (p->quarter ? 0.0 : u[n - 1]);
        R[k] = (u[k] - ul) / h - sk->G;
        mass += sk->phi;
        put(jt, k, n + k, 1 / h);
        if (k || !p->quarter) put(jt, k, n + km, -1 / h);
        put(jt, k, k, -sk->dG);
        put(jt, 2 * n, k, sk->dphi / n);
        /* momentum at face k (between blocks k and k+1) */
        int last = k == n - 1;
        double slip = L * p->ff[k] - u[k];
        if (p->quarter && last) {
            /* tau odd about Ly/4: the ghost block carries -tau_k and the same phi */
            R[n + k] = -2 * tau[k] / h + D * sk->phi * slip;
            put(jt, n + k, k, -2 / h + D * sk->dphi * slip);
            put(jt, n + k, n + k, -D * sk->phi);
            put(jt, n + k, 2 * n, D * sk->phi * p->ff[k]);
            break;
        }
        int kp = last ? 0 : k + 1;
        sf_predict_law_eval(p->law, tau[kp], sn);
        double pf = 0.5 * (sk->phi + sn->phi);
        R[n + k] = (tau[kp] - tau[k]) / h + D * pf * slip;
        put(jt, n + k, kp, 1 / h + 0.5 * D * sn->dphi * slip);
        put(jt, n + k, k, -1 / h + 0.5 * D * sk->dphi * slip);
        put(jt, n + k, n + k, -D * pf);
        put(jt, n + k, 2 * n, D * pf * p->ff[k]);
        struct sf_predict_state *t = sk;
        sk = sn;
        sn = t;
    }
    R[2 * n] = mass / n - p->phibar;
}

void sf_predict_residual(const struct sf_predict_problem *p, const double *x, double *R, double *jac)
{
    const int m = sf_predict_unknowns(p);
    struct triplets t;
    if (!jac) {
        residual_triplets(p, x, R, NULL);
        return;
    }
    memset(jac, 0, (size_t)m * m * sizeof *jac);
    if (triplets_alloc(&t, p->n)) {
        residual_triplets(p, x, R, NULL);
        return;
    }
    residual_triplets(p, x, R, &t);
    for (int i = 0; i < t.n; i++) jac[(size_t)t.row[i] * m + t.col[i]] += t.val[i];
    triplets_free(&t);
}

/* ---- the banded Newton solve ---------------------------------------------------
 * Unknowns and equations are reordered so that the Jacobian is banded: block k
 * (tau_k, u_k; its kinematic and momentum rows) goes to position 2k for
 * k <= (n-1)/2 and 2(n-1-k)+1 above, so periodic neighbours (n-1, 0) sit side
 * by side and every coupling is within 5 places. Lambda and the mass row form
 * a border, eliminated by a Schur complement: with A the banded part, b the
 * Lambda column and c the mass row, A y1 = r, A y2 = b, dLambda =
 * (c.y1 - r_m)/(c.y2), dz = y1 - y2 dLambda. A is factorised by LU with
 * partial pivoting in band storage (kl = ku = 5; fill to kl + ku). */
#define BAND_KL 5
#define BAND_KU 5
#define BAND_W (2 * BAND_KL + BAND_KU + 1)

struct band {
    int N;
    double *a; /* N rows of BAND_W: a[i][j - i + 2 BAND_KL]... stored as a[i * W + (j - i + BAND_KL + BAND_KL)] */
    int *piv;
};

static inline double *band_at(struct band *b, int i, int j)
{
    return &b->a[(size_t)i * BAND_W + (j - i + 2 * BAND_KL)];
}

static inline int fold(int k, int n) { return k <= (n - 1) / 2 ? 2 * k : 2 * (n - 1 - k) + 1; }

/* LU with partial pivoting, rows exchanged within the band; 0 or -1 (singular) */
static int band_factor(struct band *b)
{
    const int N = b->N;
    for (int j = 0; j < N; j++) {
        int last = j + BAND_KL < N ? j + BAND_KL : N - 1;
        int p = j;
        double best = fabs(*band_at(b, j, j));
        for (int i = j + 1; i <= last; i++)
            if (fabs(*band_at(b, i, j)) > best) best = fabs(*band_at(b, i, j)), p = i;
        b->piv[j] = p;
        if (!(best > 0)) return -1;
        int cmax = j + BAND_KL + BAND_KU < N ? j + BAND_KL + BAND_KU : N - 1;
        if (p != j)
            for (int c = j; c <= cmax; c++) {
                double t = *band_at(b, j, c);
                *band_at(b, j, c) = *band_at(b, p, c);
                *band_at(b, p, c) = t;
            }
        double d = *band_at(b, j, j);
        for (int i = j + 1; i <= last; i++) {
            double f = *band_at(b, i, j) / d;
            *band_at(b, i, j) = f;
            if (f != 0)
                for (int c = j + 1; c <= cmax; c++) *band_at(b, i, c) -= f * *band_at(b, j, c);
        }
    }
    return 0;
}

static void band_solve(struct band *b, double *v)
{
    const int N = b->N;
    for (int j = 0; j < N; j++) {
        int p = b->piv[j];
        if (p != j) {
            double t = v[j];
            v[j] = v[p];
            v[p] = t;
        }
        int last = j + BAND_KL < N ? j + BAND_KL : N - 1;
        for (int i = j + 1; i <= last; i++) v[i] -= *band_at(b, i, j) * v[j];
    }
    for (int j = N - 1; j >= 0; j--) {
        int cmax = j + BAND_KL + BAND_KU < N ? j + BAND_KL + BAND_KU : N - 1;
        double s = v[j];
        for (int c = j + 1; c <= cmax; c++) s -= *band_at(b, j, c) * v[c];
        v[j] = s / *band_at(b, j, j);
    }
}

struct newton_ws {
    int n, m;
    struct triplets t;
    struct band b;
    int *perm;           /* original unknown / equation index -> banded position (2n entries) */
    double *R, *Rt, *xt, *y1, *y2, *cz, *dx;
};

static void newton_ws_free(struct newton_ws *w)
{
    triplets_free(&w->t);
    free(w->b.a);
    free(w->b.piv);
    free(w->perm);
    free(w->R);
}

static int newton_ws_alloc(struct newton_ws *w, int n)
{
    memset(w, 0, sizeof *w);
    w->n = n;
    w->m = 2 * n + 1;
    int N = 2 * n;
    w->b.N = N;
    w->b.a = malloc((size_t)N * BAND_W * sizeof *w->b.a);
    w->b.piv = malloc((size_t)N * sizeof *w->b.piv);
    w->perm = malloc((size_t)N * sizeof *w->perm);
    w->R = malloc((size_t)(4 * w->m + 3 * N) * sizeof *w->R);
    if (triplets_alloc(&w->t, n) || !w->b.a || !w->b.piv || !w->perm || !w->R) {
        newton_ws_free(w);
        return -1;
    }
    w->Rt = w->R + w->m;
    w->xt = w->Rt + w->m;
    w->dx = w->xt + w->m;
    w->y1 = w->dx + w->m;
    w->y2 = w->y1 + N;
    w->cz = w->y2 + N;
    for (int k = 0; k < n; k++) {
        w->perm[k] = 2 * fold(k, n);         /* tau_k, and the kinematic row of block k */
        w->perm[n + k] = 2 * fold(k, n) + 1; /* u_k, and the momentum row at face k */
    }
    return 0;
}

static double norm2(const double *v, int m)
{
    double s = 0;
    for (int i = 0; i < m; i++) s += v[i] * v[i];
    return sqrt(s);
}

/* dx = J^-1 R from the triplets; -1 when singular */
static int newton_step(struct newton_ws *w)
{
    const int n = w->n, N = 2 * n;
    memset(w->b.a, 0, (size_t)N * BAND_W * sizeof *w->b.a);
    double *bcol = w->y2, *crow = w->cz;
    memset(bcol, 0, (size_t)N * sizeof *bcol);
    memset(crow, 0, (size_t)N * sizeof *crow);
    double d = 0;
    for (int i = 0; i < w->t.n; i++) {
        int r = w->t.row[i], c = w->t.col[i];
        double v = w->t.val[i];
        if (r == N && c == N) d += v;
        else if (r == N) crow[w->perm[c]] += v;
        else if (c == N) bcol[w->perm[r]] += v;
        else *band_at(&w->b, w->perm[r], w->perm[c]) += v;
    }
    if (band_factor(&w->b)) return -1;
    for (int i = 0; i < N; i++) w->y1[w->perm[i]] = w->R[i];
    band_solve(&w->b, w->y1);
    band_solve(&w->b, bcol); /* y2 */
    double cy1 = 0, cy2 = 0;
    for (int i = 0; i < N; i++) cy1 += crow[i] * w->y1[i], cy2 += crow[i] * bcol[i];
    double den = d - cy2;
    if (!(fabs(den) > 0)) return -1;
    double dL = (w->R[N] - cy1) / den;
    for (int i = 0; i < N; i++) w->dx[i] = w->y1[w->perm[i]] - bcol[w->perm[i]] * dL;
    w->dx[N] = dL;
    return 0;
}

/* damped Newton with backtracking on ||R||; returns iterations, x updated */
static int newton(const struct sf_predict_problem *p, struct newton_ws *w, double *x, double tol, int max_iter)
{
    const int m = w->m;
    residual_triplets(p, x, w->R, &w->t);
    double r = norm2(w->R, m);
    int it;
    for (it = 0; it < max_iter && r > tol; it++) {
        if (newton_step(w)) break;
        double t = 1, rt = HUGE_VAL;
        for (int ls = 0; ls < 40; ls++, t *= 0.5) {
            for (int i = 0; i < m; i++) w->xt[i] = x[i] - t * w->dx[i];
            residual_triplets(p, w->xt, w->Rt, NULL);
            rt = norm2(w->Rt, m);
            if (rt < (1 - 1e-4 * t) * r) break;
        }
        if (!(rt < r)) break; /* no descent */
        memcpy(x, w->xt, (size_t)m * sizeof *x);
        residual_triplets(p, x, w->R, &w->t);
        r = norm2(w->R, m);
    }
    return it;
}

void sf_predict_options_defaults(struct sf_predict_options *o)
{
    o->tol = 1e-9;
    o->max_iter = 500;
    o->starts = 3;
    o->continuation = 1;
    o->lm_fallback = 0;
}

/* ---- solutions ---------------------------------------------------------------- */

enum sf_err sf_predict_solution_alloc(struct sf_predict_solution *s, int n)
{
    memset(s, 0, sizeof *s);
    s->n = n;
    s->x = calloc((size_t)(2 * n + 1) + 6 * (size_t)n, sizeof *s->x);
    s->branch = calloc(2 * (size_t)n, sizeof *s->branch);
    if (!s->x || !s->branch) {
        free(s->x);
        free(s->branch);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    s->phi = s->x + 2 * n + 1;
    s->J = s->phi + n;
    s->mu = s->J + n;
    s->Theta = s->mu + n;
    s->tau = s->Theta + n;
    s->u = s->tau + n;
    s->flags = s->branch + n;
    return SF_OK;
}

void sf_predict_solution_free(struct sf_predict_solution *s)
{
    free(s->x);
    free(s->branch);
    memset(s, 0, sizeof *s);
}

void sf_predict_solution_copy(struct sf_predict_solution *dst, const struct sf_predict_solution *src)
{
    int n = src->n;
    double *x = dst->x;
    int *b = dst->branch;
    memcpy(x, src->x, ((size_t)(2 * n + 1) + 6 * (size_t)n) * sizeof *x);
    memcpy(b, src->branch, 2 * (size_t)n * sizeof *b);
    *dst = *src;
    dst->x = x;
    dst->branch = b;
    dst->phi = x + 2 * n + 1;
    dst->J = dst->phi + n;
    dst->mu = dst->J + n;
    dst->Theta = dst->mu + n;
    dst->tau = dst->Theta + n;
    dst->u = dst->tau + n;
    dst->flags = b + n;
}

static double odd_even_ratio(const double *v, int n, int periodic)
{
    /* the second difference d_k and its alternating (Nyquist) component */
    double s2 = 0, alt = 0;
    int cnt = 0;
    for (int k = 0; k < n; k++) {
        if (!periodic && (k == 0 || k == n - 1)) continue;
        double d = v[(k + 1) % n] - 2 * v[k] + v[(k + n - 1) % n];
        s2 += d * d;
        alt += (k % 2 ? -d : d);
        cnt++;
    }
    if (!(s2 > 0) || cnt < 2) return 0;
    return fabs(alt) / cnt / sqrt(s2 / cnt);
}

void sf_predict_evaluate(const struct sf_predict_problem *p, struct sf_predict_solution *s)
{
    const int n = p->n, m = 2 * n + 1;
    double *R = malloc((size_t)m * sizeof *R);
    if (!R) return;
    sf_predict_residual(p, s->x, R, NULL);
    double r2 = 0, rmax = 0;
    for (int i = 0; i < m; i++) {
        r2 += R[i] * R[i];
        if (i < 2 * n) rmax = fmax(rmax, fabs(R[i]));
    }
    s->rnorm = sqrt(r2);
    s->rmax = rmax;
    s->mass_error = R[2 * n];
    free(R);
    s->Lambda = s->x[2 * n];
    double gsum = 0, gabs = 0;
    s->n_core = s->n_beyond = 0;
    for (int k = 0; k < n; k++) {
        struct sf_predict_state st;
        sf_predict_law_eval(p->law, s->x[k], &st);
        s->tau[k] = s->x[k];
        s->phi[k] = st.phi;
        s->J[k] = st.J;
        s->mu[k] = st.mu;
        s->Theta[k] = st.Theta;
        s->branch[k] = st.branch;
        s->flags[k] = st.flags;
        s->n_core += (st.flags & SF_PREDICT_FLAG_CORE) != 0;
        s->n_beyond += (st.flags & SF_PREDICT_FLAG_BEYOND) != 0;
        double ul = k ? s->x[n + k - 1] : (p->quarter ? 0.0 : s->x[2 * n - 1]);
        s->u[k] = 0.5 * (ul + s->x[n + k]);
        gsum += st.G * p->dy;
        gabs += fabs(st.G) * p->dy;
    }
    s->periodicity_defect = p->quarter ? 0 : (gabs > 0 ? fabs(gsum) / gabs : 0);
    s->odd_even = odd_even_ratio(s->phi, n, !p->quarter);
    s->symmetry_defect = -1;
    if (p->symmetric && !p->quarter && n % 4 == 0) {
        double d = 0;
        for (int k = 0; k < n; k++) {
            d = fmax(d, fabs(s->phi[k] - s->phi[n - 1 - k]));       /* about y = 0 (= Ly) */
            d = fmax(d, fabs(s->phi[k] - s->phi[(n / 2 - 1 - k + n) % n])); /* about Ly/4 */
        }
        s->symmetry_defect = d;
    }
    /* zero-stress points: sign changes of tau between centres (and the
     * symmetry point Ly/4 of a quarter solve) */
    s->n_zero = 0;
    int top = p->quarter ? n - 1 : n;
    for (int k = 0; k < top; k++) {
        double a = s->x[k], b = s->x[(k + 1) % n];
        if ((a > 0 && b <= 0) || (a < 0 && b >= 0)) {
            double y = p->yc[k] + p->dy * a / (a - b);
            if (s->n_zero < 16) s->zero[s->n_zero] = fmod(y, p->Ly);
            s->n_zero++;
        }
    }
    if (p->quarter && s->n_zero < 16) s->zero[s->n_zero++] = 0.25 * p->Ly;
    s->converged = s->rnorm <= 1e-6 && s->n_beyond == 0; /* refined by the solver's tolerance */
}

int sf_predict_admissible(const struct sf_predict_problem *p, const struct sf_predict_solution *s)
{
    (void)p;
    if (!s->converged) return 0;
    if (s->odd_even >= 0.5) return 0;
    if (s->symmetry_defect > 1e-6) return 0;
    return 1;
}

/* ---- the Newtonian guess -------------------------------------------------------- */

enum sf_err sf_predict_guess(const struct sf_predict_problem *p, double eta_factor, double *x0)
{
    const struct sf_predict_law *pl = p->law;
    const int n = p->n, N = 2 * n;
    if (!(p->phibar > pl->phi_lo && p->phibar < pl->phi_hi))
        return sf_err_set(SF_ERR_USAGE, "--phi: the mean %g is outside the law's monotone branch (%.6g, %.6g), "
                                        "where mu(phi) can be inverted: no admissible solution", p->phibar,
                          pl->phi_lo, pl->phi_hi);
    struct sf_closure_point pt;
    sf_predict_law_point(pl, p->phibar, &pt);
    double eta = pt.mu / pt.J * eta_factor, h = p->dy, D = p->drag * p->phibar;
    /* the linear problem for Lambda = 1 (same rows, mirror rules and banded
     * ordering as the Newton solve): (u_k - u_{k-1})/h - tau_k/eta = 0,
     * (tau_{k+1} - tau_k)/h + D (f_k - u_k) = 0 */
    struct newton_ws w;
    if (newton_ws_alloc(&w, n)) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    memset(w.b.a, 0, (size_t)N * BAND_W * sizeof *w.b.a);
    double *rhs = w.y1;
    memset(rhs, 0, (size_t)N * sizeof *rhs);
#define A(r, c, v) (*band_at(&w.b, w.perm[r], w.perm[c]) += (v))
    for (int k = 0; k < n; k++) {
        A(k, n + k, 1 / h);
        if (k || !p->quarter) A(k, n + (k ? k - 1 : n - 1), -1 / h);
        A(k, k, -1 / eta);
        if (p->quarter && k == n - 1) {
            A(n + k, k, -2 / h);
        } else {
            A(n + k, k == n - 1 ? 0 : k + 1, 1 / h);
            A(n + k, k, -1 / h);
        }
        A(n + k, n + k, -D);
        rhs[w.perm[n + k]] = -D * p->ff[k];
    }
#undef A
    if (band_factor(&w.b)) {
        newton_ws_free(&w);
        return sf_err_set(SF_ERR_NUMERIC, "the Newtonian first guess is singular");
    }
    band_solve(&w.b, rhs);
    double *sol = w.dx; /* back to the natural order */
    for (int i = 0; i < N; i++) sol[i] = rhs[w.perm[i]];
    double tmax = 0;
    for (int k = 0; k < n; k++) tmax = fmax(tmax, fabs(sol[k]));
    if (!(tmax > 0)) {
        newton_ws_free(&w);
        return sf_err_set(SF_ERR_USAGE, "--forcing: the forcing drives no stress");
    }
    /* the amplitude a (largest |tau|) with mean phi(a t_k) = phibar: mean phi
     * falls from phi_hi (a -> 0) as a grows; bisect in log a */
    double lo = log(pl->mu_min * 1e-3), hi = log(pl->mu_max);
    for (int it = 0; it < 100; it++) {
        double mid = 0.5 * (lo + hi), mean = 0;
        for (int k = 0; k < n; k++) {
            struct sf_predict_state st;
            sf_predict_law_eval(pl, exp(mid) * sol[k] / tmax, &st);
            mean += st.phi / n;
        }
        if (mean > p->phibar) lo = mid; else hi = mid;
    }
    double a = exp(0.5 * (lo + hi)), Lambda = a / tmax;
    for (int k = 0; k < n; k++) {
        x0[k] = Lambda * sol[k];
        x0[n + k] = Lambda * sol[n + k];
    }
    x0[2 * n] = Lambda;
    newton_ws_free(&w);
    return SF_OK;
}

/* ---- Levenberg-Marquardt ------------------------------------------------------------ */

struct lm_ctx {
    const struct sf_predict_problem *p;
    double *R, *jac;
};

static int lm_f(const gsl_vector *x, void *params, gsl_vector *f)
{
    struct lm_ctx *c = params;
    sf_predict_residual(c->p, x->data, f->data, NULL);
    return GSL_SUCCESS;
}

static int lm_df(const gsl_vector *x, void *params, gsl_matrix *J)
{
    struct lm_ctx *c = params;
    int m = sf_predict_unknowns(c->p);
    sf_predict_residual(c->p, x->data, c->R, c->jac);
    for (int i = 0; i < m; i++)
        for (int j = 0; j < m; j++) gsl_matrix_set(J, i, j, c->jac[(size_t)i * m + j]);
    return GSL_SUCCESS;
}

static enum sf_err lm_solve(const struct sf_predict_problem *p, const struct sf_predict_options *o,
                            const double *x0, struct sf_predict_solution *s)
{
    const int m = sf_predict_unknowns(p);
    struct lm_ctx c = {.p = p};
    c.R = malloc((size_t)m * sizeof *c.R);
    c.jac = malloc((size_t)m * m * sizeof *c.jac);
    gsl_vector *x = gsl_vector_alloc(m);
    gsl_multifit_nlinear_parameters params = gsl_multifit_nlinear_default_parameters();
    params.trs = gsl_multifit_nlinear_trs_lm;
    params.scale = gsl_multifit_nlinear_scale_more;
    gsl_multifit_nlinear_workspace *ws = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, m, m);
    enum sf_err e = SF_OK;
    if (!c.R || !c.jac || !x || !ws) {
        e = sf_err_set(SF_ERR_NOMEM, "out of memory");
        goto done;
    }
    memcpy(x->data, x0, (size_t)m * sizeof *x0);
    gsl_multifit_nlinear_fdf fdf = {.f = lm_f, .df = lm_df, .fvv = NULL, .n = (size_t)m, .p = (size_t)m, .params = &c};
    int info = 0;
    gsl_multifit_nlinear_init(x, &fdf, ws);
    gsl_multifit_nlinear_driver((size_t)o->max_iter, 1e-15, 1e-30, 0.0, NULL, NULL, &info, ws);
    memcpy(s->x, gsl_multifit_nlinear_position(ws)->data, (size_t)m * sizeof *s->x);
    s->iterations = (int)gsl_multifit_nlinear_niter(ws);
    sf_predict_evaluate(p, s);
done:
    if (ws) gsl_multifit_nlinear_free(ws);
    gsl_vector_free(x);
    free(c.R);
    free(c.jac);
    return e;
}

enum sf_err sf_predict_solve_from(const struct sf_predict_problem *p, const struct sf_predict_options *o,
                                  const double *x0, struct sf_predict_solution *s)
{
    const int n = p->n, m = 2 * n + 1;
    struct newton_ws w;
    if (newton_ws_alloc(&w, n)) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    enum sf_err e = SF_OK;
    if (x0) memcpy(s->x, x0, (size_t)m * sizeof *x0);
    else if ((e = sf_predict_guess(p, 1.0, s->x))) goto done;
    s->iterations = newton(p, &w, s->x, o->tol, o->max_iter);
    sf_predict_evaluate(p, s);
    s->converged = s->rnorm <= o->tol && s->n_beyond == 0;
    if (!s->converged && o->lm_fallback) {
        double r0 = s->rnorm;
        double *keep = malloc((size_t)m * sizeof *keep);
        if (!keep) {
            e = sf_err_set(SF_ERR_NOMEM, "out of memory");
            goto done;
        }
        memcpy(keep, s->x, (size_t)m * sizeof *keep);
        int it0 = s->iterations;
        if ((e = lm_solve(p, o, keep, s))) {
            free(keep);
            goto done;
        }
        s->iterations += it0;
        if (s->rnorm > r0) { /* keep the better one */
            memcpy(s->x, keep, (size_t)m * sizeof *keep);
            sf_predict_evaluate(p, s);
        }
        free(keep);
        s->converged = s->rnorm <= o->tol && s->n_beyond == 0;
    }
done:
    newton_ws_free(&w);
    return e;
}

static double max_dphi(const struct sf_predict_solution *a, const struct sf_predict_solution *b)
{
    double d = 0;
    for (int k = 0; k < a->n; k++) d = fmax(d, fabs(a->phi[k] - b->phi[k]));
    return d;
}

static void appendf(char *path, size_t cap, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
#include <stdarg.h>
static void appendf(char *path, size_t cap, const char *fmt, ...)
{
    size_t len = strlen(path);
    if (len + 1 >= cap) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(path + len, cap - len, fmt, ap);
    va_end(ap);
}

/* keep s among the distinct converged solutions */
static void remember(struct sf_predict_solution *all, int cap, int *n_all, const struct sf_predict_solution *s)
{
    if (!s->converged) return;
    for (int i = 0; i < *n_all && i < cap; i++)
        if (max_dphi(&all[i], s) <= 1e-6) return;
    if (*n_all < cap) sf_predict_solution_copy(&all[*n_all], s);
    (*n_all)++;
}

/* continuation in the mean volume fraction: from just below phi_hi, where
 * the solution is nearly all core (Newtonian, so the first guess is close), to
 * p->phibar, each solve starting from the last solved profile */
static enum sf_err phibar_continuation(const struct sf_predict_problem *p, const struct sf_predict_options *o,
                                       struct sf_predict_solution *s, int *ok, char *path, size_t cap)
{
    const int n = p->n, m = 2 * n + 1;
    const struct sf_predict_law *pl = p->law;
    struct sf_predict_problem q = *p;
    struct sf_predict_solution cur;
    double *x0 = malloc((size_t)m * sizeof *x0);
    enum sf_err e = SF_OK;
    *ok = 0;
    if (!x0 || sf_predict_solution_alloc(&cur, n)) {
        free(x0);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    double span = pl->phi_hi - pl->phi_lo, start = pl->phi_hi - 1e-3 * span;
    double dir = p->phibar < start ? -1 : 1, at = start, step = 0.01 * span;
    q.phibar = start;
    s->rnorm = HUGE_VAL; /* nothing solved yet */
    if ((e = sf_predict_guess(&q, 1.0, x0)) || (e = sf_predict_solve_from(&q, o, x0, &cur))) goto done;
    if (!cur.converged) {
        appendf(path, cap, "; phibar continuation: no solution at its start %.6g", start);
        goto done;
    }
    int solves = 1;
    while ((p->phibar - at) * dir > 0 && step > 1e-6 * span && solves < 400) {
        double next = at + dir * step;
        if ((next - p->phibar) * dir > 0) next = p->phibar;
        q.phibar = next;
        /* start from the solved profile with the amplitude scaled by the change */
        if ((e = sf_predict_solve_from(&q, o, cur.x, s))) goto done;
        solves++;
        if (s->converged) {
            sf_predict_solution_copy(&cur, s);
            at = next;
            step = fmin(1.5 * step, 0.05 * span);
        } else {
            step *= 0.5;
        }
    }
    *ok = at == p->phibar && cur.converged;
    appendf(path, cap, "; phibar continuation from %.6g %s %.6g (%d solves)", start,
            *ok ? "reached" : "stopped at", at, solves);
    if (!*ok) {
        /* least squares at the target from the last solved profile */
        if ((e = sf_predict_solve_from(p, o, cur.x, s))) goto done;
    } else {
        sf_predict_solution_copy(s, &cur);
    }
done:
    free(x0);
    sf_predict_solution_free(&cur);
    return e;
}

/* continuation in the forcing's shape: f_s = (1 - s) sin + s f, s: 0 -> 1,
 * from the sine solved at the target mean (by phibar continuation if need be) */
static enum sf_err shape_continuation(const struct sf_predict_problem *p, const struct sf_predict_options *o,
                                      struct sf_predict_solution *s, char *path, size_t cap)
{
    const int n = p->n;
    struct sf_predict_problem q = *p;
    double *ff = malloc(2 * (size_t)n * sizeof *ff);
    struct sf_predict_solution cur;
    if (!ff || sf_predict_solution_alloc(&cur, n)) {
        free(ff);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    double fmax_t = 0;
    for (int k = 0; k < n; k++) fmax_t = fmax(fmax_t, fabs(p->ff[k]));
    q.ff = ff;
    q.fc = ff + n;
    for (int k = 0; k < n; k++) ff[k] = ff[n + k] = fmax_t * sin(2 * M_PI * p->yf[k] / p->Ly);
    double sv = 0, step = 0.1;
    enum sf_err e = SF_OK;
    int ok = 0;
    if ((e = sf_predict_solve_from(&q, o, NULL, &cur))) goto done;
    if (!cur.converged) {
        if ((e = phibar_continuation(&q, o, &cur, &ok, path, cap))) goto done;
        if (!ok) {
            appendf(path, cap, "; shape continuation: the sine itself did not solve");
            s->rnorm = HUGE_VAL;
            goto done;
        }
    }
    while (sv < 1 && step > 1e-4) {
        double next = fmin(1.0, sv + step);
        for (int k = 0; k < n; k++)
            ff[k] = (1 - next) * fmax_t * sin(2 * M_PI * p->yf[k] / p->Ly) + next * p->ff[k];
        if ((e = sf_predict_solve_from(&q, o, cur.x, s))) goto done;
        if (s->converged) {
            sf_predict_solution_copy(&cur, s);
            sv = next;
            step = fmin(2 * step, 0.25);
        } else {
            step *= 0.5;
        }
    }
    ok = sv >= 1;
    appendf(path, cap, "; shape continuation from the sine %s (s = %.4g)", ok ? "reached the forcing" : "stopped", sv);
    if ((e = sf_predict_solve_from(p, o, cur.x, s))) goto done;
done:
    free(ff);
    sf_predict_solution_free(&cur);
    return e;
}

enum sf_err sf_predict_solve(const struct sf_predict_problem *p, const struct sf_predict_options *o,
                             struct sf_predict_solution *s, struct sf_predict_solution *all, int cap,
                             int *n_all, char *path, size_t path_cap)
{
    const int n = p->n, m = 2 * n + 1;
    enum sf_err e;
    struct sf_predict_solution t;
    double *x0 = malloc((size_t)m * sizeof *x0);
    if (!x0 || sf_predict_solution_alloc(&t, n)) {
        free(x0);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    *n_all = 0;
    path[0] = '\0';
    if ((e = sf_predict_guess(p, 1.0, x0))) goto done;
    if ((e = sf_predict_solve_from(p, o, x0, s))) goto done;
    appendf(path, path_cap, "direct: %s (||R|| %.3g, %d iterations)", s->converged ? "solved" : "not solved",
            s->rnorm, s->iterations);
    remember(all, cap, n_all, s);
    if (!s->converged && o->continuation) {
        int ok;
        t.rnorm = HUGE_VAL;
        if ((e = phibar_continuation(p, o, &t, &ok, path, path_cap))) goto done;
        if (t.converged || t.rnorm < s->rnorm) sf_predict_solution_copy(s, &t);
        remember(all, cap, n_all, &t);
        if (!s->converged) {
            t.rnorm = HUGE_VAL;
            if ((e = shape_continuation(p, o, &t, path, path_cap))) goto done;
            if (t.converged || t.rnorm < s->rnorm) sf_predict_solution_copy(s, &t);
            remember(all, cap, n_all, &t);
        }
    }
    /* other starts: the continuation path and stiffer and softer Newtonian guesses */
    static const double factor[] = {0.3, 3.0, 0.1, 10.0};
    for (int i = 0; i + 1 < o->starts && i < 4; i++) {
        if ((e = sf_predict_guess(p, factor[i], x0))) goto done;
        if ((e = sf_predict_solve_from(p, o, x0, &t))) goto done;
        if (!s->converged && t.rnorm < s->rnorm) sf_predict_solution_copy(s, &t);
        remember(all, cap, n_all, &t);
    }
    if (o->starts > 1 && s->converged && strstr(path, "phibar continuation") == NULL) {
        int ok;
        if ((e = phibar_continuation(p, o, &t, &ok, path, path_cap))) goto done;
        remember(all, cap, n_all, &t);
    }
    appendf(path, path_cap, "; %d distinct solution%s", *n_all, *n_all == 1 ? "" : "s");
    if (*n_all > 0 && cap > 0) sf_predict_solution_copy(s, &all[0]);
done:
    free(x0);
    sf_predict_solution_free(&t);
    return e;
}

enum sf_err sf_predict_singular_values(const struct sf_predict_problem *p, const double *x, double *smin,
                                       double *smax)
{
    int m = sf_predict_unknowns(p);
    double *R = malloc((size_t)m * sizeof *R);
    gsl_matrix *A = gsl_matrix_alloc(m, m), *V = gsl_matrix_alloc(m, m);
    gsl_vector *S = gsl_vector_alloc(m);
    if (!R || !A || !V || !S) {
        free(R), gsl_matrix_free(A), gsl_matrix_free(V), gsl_vector_free(S);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    sf_predict_residual(p, x, R, A->data);
    int bad = gsl_linalg_SV_decomp_jacobi(A, V, S);
    *smax = gsl_vector_get(S, 0);
    *smin = gsl_vector_get(S, m - 1);
    free(R);
    gsl_matrix_free(A);
    gsl_matrix_free(V);
    gsl_vector_free(S);
    return bad ? sf_err_set(SF_ERR_NUMERIC, "singular value decomposition failed") : SF_OK;
}

double sf_predict_quarter_value(const struct sf_predict_problem *p, const double *v, double y, int parity)
{
    double L = p->Ly, sign = 1;
    y = fmod(y, L);
    if (y < 0) y += L;
    if (y > 0.5 * L) y -= L;
    if (y < 0) {
        y = -y;
        if (parity == 0) sign = -sign; /* u odd about 0 */
    }
    if (y > 0.25 * L) {
        y = 0.5 * L - y;
        if (parity == -1) sign = -sign; /* tau odd about Ly/4 */
    }
    int k = (int)floor(y / p->dy);
    if (k >= p->n) k = p->n - 1;
    if (k < 0) k = 0;
    return sign * v[k];
}
