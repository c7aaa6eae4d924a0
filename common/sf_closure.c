/* sf_closure: the closed form phi -> (J, mu, Theta) of SPEC §5.2 in logs. */
#include "sf_closure.h"

#include <math.h>
#include <string.h>

#define V(c, k) ((c)->value[SF_LAW_##k])

double sf_closure_F2(const struct sf_closure *c, double phi)
{
    double x = phi - V(c, PHI_M);
    return V(c, EPSILON) * (x + sqrt(x * x + V(c, ZETA))) + V(c, LAMBDA) * phi;
}

double sf_closure_dF2(const struct sf_closure *c, double phi)
{
    double x = phi - V(c, PHI_M);
    double s = sqrt(x * x + V(c, ZETA));
    return V(c, EPSILON) * (1.0 + (s > 0 ? x / s : (x > 0 ? 1.0 : -1.0))) + V(c, LAMBDA);
}

const char *sf_closure_branch_name(int branch)
{
    switch (branch) {
    case SF_BRANCH_1: return "1";
    case SF_BRANCH_2: return "2";
    case SF_BRANCH_GAP: return "gap";
    default: return "?";
    }
}

/* Bisection for a sign change of fn on [lo, hi] (fn(lo), fn(hi) of opposite sign). */
static double bisect(const struct sf_closure *c, double (*fn)(const struct sf_closure *, double), double lo,
                     double hi)
{
    double flo = fn(c, lo);
    for (int it = 0; it < 200 && hi - lo > 1e-15 * fmax(1.0, fabs(lo)); it++) {
        double mid = 0.5 * (lo + hi), fm = fn(c, mid);
        if ((fm > 0) == (flo > 0)) {
            lo = mid;
            flo = fm;
        } else {
            hi = mid;
        }
    }
    return 0.5 * (lo + hi);
}

int sf_closure_F2_roots(const struct sf_closure *c, double roots[2])
{
    int n = 0;
    const int grid = 20000;
    double prev = sf_closure_F2(c, 1e-9);
    double xprev = 1e-9;
    for (int i = 1; i <= grid && n < 2; i++) {
        double x = (double)i / grid * (1.0 - 1e-9);
        double f = sf_closure_F2(c, x);
        if ((f > 0) != (prev > 0))
            roots[n++] = bisect(c, sf_closure_F2, xprev, x);
        prev = f;
        xprev = x;
    }
    return n;
}

static void eval_raw(const struct sf_closure *c, double phi, struct sf_closure_point *pt, int pin_gap)
{
    memset(pt, 0, sizeof *pt);
    pt->phi = phi;
    double ph = phi;
    int clamped = 0;
    if (!(ph <= c->phi_clamp)) {
        ph = c->phi_clamp;
        clamped = 1;
    }
    double gap = V(c, PHI_J) - ph;
    double lng = log(V(c, ALPHA)) + 2.0 * log(gap), dlng = -2.0 / gap;
    double F2 = sf_closure_F2(c, ph), dF2 = sf_closure_dF2(c, ph);
    if (!(F2 > c->F2_min)) {
        F2 = c->F2_min;
        dF2 = 0.0;
        clamped = 1;
    }
    double lnF2 = log(F2), dlnF2 = dF2 / F2;
    if (clamped) {
        dlng = 0.0;
        dlnF2 = 0.0;
    }
    double ap = V(c, A) / V(c, P), q = V(c, Q), p = V(c, P);
    double lnQ = (V(c, B) - q * ap) * lng + ap * lnF2;
    double dlnQ = (V(c, B) - q * ap) * dlng + ap * dlnF2;
    double lnbeta = log(V(c, BETA)), lnvt = log(V(c, VARTHETA));
    double x1 = (lnbeta + lnQ) / c->e1, x2 = (lnvt + lnQ) / c->e2;
    double lnJs = log(V(c, J_SWITCH));
    double lnJ, dlnJ;
    int branch;
    if (c->continuous) {
        if (lnbeta + V(c, N1) * x1 >= lnvt + V(c, N2) * x1) {
            lnJ = x1, dlnJ = dlnQ / c->e1, branch = SF_BRANCH_1;
        } else {
            lnJ = x2, dlnJ = dlnQ / c->e2, branch = SF_BRANCH_2;
        }
    } else if (x1 > lnJs) {
        lnJ = x1, dlnJ = dlnQ / c->e1, branch = SF_BRANCH_1;
    } else if (x2 <= lnJs || !pin_gap) {
        lnJ = x2, dlnJ = dlnQ / c->e2, branch = SF_BRANCH_2;
    } else {
        lnJ = lnJs, dlnJ = 0.0, branch = SF_BRANCH_GAP;
    }
    pt->F2 = F2;
    pt->g = exp(lng);
    pt->lnQ = lnQ;
    pt->lnJ = lnJ;
    pt->lnmu = lnJ - lng;
    pt->lnTheta = ((1.0 - q) * lnJ + q * lng - lnF2) / p;
    pt->dlnJ = dlnJ;
    pt->dlnmu = dlnJ - dlng;
    pt->dlnTheta = ((1.0 - q) * dlnJ + q * dlng - dlnF2) / p;
    pt->J = branch == SF_BRANCH_GAP ? V(c, J_SWITCH) : exp(lnJ);
    pt->mu = exp(pt->lnmu);
    pt->Theta = exp(pt->lnTheta);
    pt->branch = branch;
    if (branch == SF_BRANCH_GAP)
        pt->flags |= SF_CLOSURE_FLAG_GAP;
    if (clamped)
        pt->flags |= SF_CLOSURE_FLAG_CLAMPED;
    if (c->phi_mu_max > 0 && phi < c->phi_mu_max)
        pt->flags |= SF_CLOSURE_FLAG_LOW;
}

void sf_closure_eval(const struct sf_closure *c, double phi, struct sf_closure_point *pt)
{
    eval_raw(c, phi, pt, 1);
}

/* ln J of branch 1 / branch 2 minus ln J_switch (for the gap edges). */
static double branch1_excess(const struct sf_closure *c, double phi)
{
    struct sf_closure_point pt;
    eval_raw(c, phi, &pt, 1);
    double lnF2 = log(pt.F2), lng = log(pt.g), ap = V(c, A) / V(c, P);
    double lnQ = (V(c, B) - V(c, Q) * ap) * lng + ap * lnF2;
    return (log(V(c, BETA)) + lnQ) / c->e1 - log(V(c, J_SWITCH));
}

static double branch2_excess(const struct sf_closure *c, double phi)
{
    struct sf_closure_point pt;
    eval_raw(c, phi, &pt, 1);
    double lnF2 = log(pt.F2), lng = log(pt.g), ap = V(c, A) / V(c, P);
    double lnQ = (V(c, B) - V(c, Q) * ap) * lng + ap * lnF2;
    return (log(V(c, VARTHETA)) + lnQ) / c->e2 - log(V(c, J_SWITCH));
}

/* The last + to - crossing of fn on the admissible interval, or 0. */
static double last_down_crossing(const struct sf_closure *c, double (*fn)(const struct sf_closure *, double),
                                 double lo, double hi)
{
    const int grid = 4000;
    double found = 0, xprev = lo, fprev = fn(c, lo);
    for (int i = 1; i <= grid; i++) {
        double x = lo + (hi - lo) * i / grid, f = fn(c, x);
        if (fprev > 0 && f <= 0)
            found = bisect(c, fn, xprev, x);
        xprev = x;
        fprev = f;
    }
    return found;
}

int sf_closure_gap(const struct sf_closure *c, double *lo, double *hi)
{
    *lo = c->gap_lo;
    *hi = c->gap_hi;
    return c->gap_hi > c->gap_lo;
}

static double mu_of(const struct sf_closure *c, double phi)
{
    struct sf_closure_point pt;
    sf_closure_eval(c, phi, &pt);
    return pt.lnmu;
}

int sf_closure_mu_extrema(const struct sf_closure *c, double lo, double hi, int max, double *phi,
                          double *mu, int *is_max)
{
    const int grid = 8000;
    int n = 0;
    double h = (hi - lo) / grid;
    double m0 = mu_of(c, lo), m1 = mu_of(c, lo + h);
    for (int i = 2; i <= grid && n < max; i++) {
        double m2 = mu_of(c, lo + i * h);
        int ismax = m1 > m0 && m1 >= m2, ismin = m1 < m0 && m1 <= m2;
        if (ismax || ismin) {
            /* golden section on [x-h, x+h] */
            double a = lo + (i - 2) * h, b = lo + i * h;
            const double gr = 0.6180339887498949;
            double x1 = b - gr * (b - a), x2 = a + gr * (b - a);
            double f1 = mu_of(c, x1), f2 = mu_of(c, x2);
            for (int it = 0; it < 200 && b - a > 1e-13; it++) {
                int left = ismax ? f1 > f2 : f1 < f2;
                if (left) {
                    b = x2, x2 = x1, f2 = f1;
                    x1 = b - gr * (b - a), f1 = mu_of(c, x1);
                } else {
                    a = x1, x1 = x2, f1 = f2;
                    x2 = a + gr * (b - a), f2 = mu_of(c, x2);
                }
            }
            double x = 0.5 * (a + b);
            /* at a kink the extremum is the edge point itself */
            if (c->gap_hi > c->gap_lo) {
                if (fabs(x - c->gap_lo) < 1e-9)
                    x = c->gap_lo;
                if (fabs(x - c->gap_hi) < 1e-9)
                    x = c->gap_hi;
            }
            phi[n] = x;
            mu[n] = exp(mu_of(c, x));
            is_max[n] = ismax;
            n++;
        }
        m0 = m1;
        m1 = m2;
    }
    return n;
}

/* The constants, the exponent checks and the clamp; F2_lo gets the rising
 * root of F2 below the clamp (0 if none). */
static enum sf_err init_common(struct sf_closure *c, const struct sf_law *law, int continuous, double *F2_lo_out)
{
    memset(c, 0, sizeof *c);
    memcpy(c->value, law->value, sizeof c->value);
    c->continuous = continuous < 0 ? law->continuous : continuous;
    for (int i = 0; i < SF_LAW_N_PARAMS; i++)
        if (!isfinite(c->value[i]))
            return sf_err_set(SF_ERR_USAGE, "law: %s is not finite", sf_law_param_name(i));
    if (!(V(c, ALPHA) > 0) || !(V(c, BETA) > 0) || !(V(c, VARTHETA) > 0) || !(V(c, P) != 0) ||
        !(V(c, J_SWITCH) > 0) || !(V(c, ZETA) >= 0) || !(V(c, PHI_J) > 0))
        return sf_err_set(SF_ERR_USAGE, "law: closure needs alpha, beta, vartheta, J_switch, phi_J > 0, "
                                        "zeta >= 0 and p != 0");
    double E = V(c, A) / V(c, P) * (1.0 - V(c, Q)) + V(c, B);
    c->e1 = E - V(c, N1);
    c->e2 = E - V(c, N2);
    if (!(c->e1 > 0) || !(c->e2 > 0))
        return sf_err_set(SF_ERR_USAGE, "law: closure undefined: (a/p)(1-q) + b - n must be > 0 "
                                        "(got %g and %g)", c->e1, c->e2);
    if (V(c, N1) != V(c, N2))
        c->J_cross = exp((log(V(c, VARTHETA)) - log(V(c, BETA))) / (V(c, N1) - V(c, N2)));
    c->F2_min = 1e-12;
    c->phi_clamp = V(c, PHI_J) - 1e-4;
    double roots[2];
    int nr = sf_closure_F2_roots(c, roots);
    double F2_lo = 0.0;
    for (int i = 0; i < nr; i++) {
        if (sf_closure_dF2(c, roots[i]) < 0 && roots[i] - 1e-4 < c->phi_clamp)
            c->phi_clamp = roots[i] - 1e-4;
        if (sf_closure_dF2(c, roots[i]) > 0 && roots[i] < c->phi_clamp)
            F2_lo = roots[i];
    }
    if (!(c->phi_clamp > F2_lo))
        return sf_err_set(SF_ERR_USAGE, "law: no admissible volume fraction (F2 > 0 and phi < phi_J)");
    *F2_lo_out = F2_lo;
    return SF_OK;
}

enum sf_err sf_closure_init_point(struct sf_closure *c, const struct sf_law *law, int continuous)
{
    double F2_lo;
    return init_common(c, law, continuous, &F2_lo);
}

enum sf_err sf_closure_init(struct sf_closure *c, const struct sf_law *law, int continuous)
{
    double F2_lo = 0.0;
    enum sf_err e = init_common(c, law, continuous, &F2_lo);
    if (e) return e;
    if (!c->continuous) {
        double lo = F2_lo + 1e-6, hi = c->phi_clamp;
        c->gap_lo = last_down_crossing(c, branch1_excess, lo, hi);
        c->gap_hi = last_down_crossing(c, branch2_excess, lo, hi);
        if (!(c->gap_hi > c->gap_lo))
            c->gap_lo = c->gap_hi = 0;
    }
    /* the branch-1 local maximum of mu: lower end of the monotone branch */
    double ephi[16], emu[16];
    int emax[16];
    double top = c->gap_lo > 0 ? c->gap_lo : c->phi_clamp;
    int ne = sf_closure_mu_extrema(c, fmax(F2_lo + 1e-3, 0.3), top, 16, ephi, emu, emax);
    for (int i = 0; i < ne; i++) {
        struct sf_closure_point pt;
        sf_closure_eval(c, ephi[i], &pt);
        if (emax[i] && pt.branch == SF_BRANCH_1) {
            c->phi_mu_max = ephi[i];
            break;
        }
    }
    return SF_OK;
}
