/* sf_closure: the pointwise closed form phi -> (J, mu, Theta) of SPEC §5.2
 * for any struct sf_law, computed in logs.
 *
 * With g = alpha (phi_J - phi)^2 and relation (2) as Theta^a mu^b = c J^n:
 *   mu = J/g,  Theta = (J^(1-q) g^q / F2)^(1/p),
 *   ln J = (ln c + ln Q) / (E - n),   E = (a/p)(1-q) + b,
 *   ln Q = (b - q a/p) ln g + (a/p) ln F2.
 * Paper rule (continuous = 0): branch 1 (c, n) = (beta, n1) if its J > J_switch,
 * else branch 2 (vartheta, n2) if its J <= J_switch, else the gap: J = J_switch
 * exactly (flagged). Continuous variant: Theta^a mu^b = max(beta J^n1,
 * vartheta J^n2), no gap. Nothing here returns NaN: outside the admissible set
 * (phi >= phi_J or F2 <= 0) the state is evaluated at a clamped phi and flagged. */
#ifndef SF_CLOSURE_H
#define SF_CLOSURE_H

#include "sf_err.h"
#include "sf_law.h"

enum sf_closure_branch { SF_BRANCH_1 = 1, SF_BRANCH_2 = 2, SF_BRANCH_GAP = 3 };

enum {
    SF_CLOSURE_FLAG_GAP = 1,       /* J pinned at J_switch (paper rule) */
    SF_CLOSURE_FLAG_LOW = 2,       /* phi below the branch-1 maximum of mu: non-monotone side */
    SF_CLOSURE_FLAG_CLAMPED = 4    /* phi outside the admissible set: evaluated at the clamp */
};

struct sf_closure {
    double value[SF_LAW_N_PARAMS];
    int continuous;
    double e1, e2;          /* E - n1, E - n2 (> 0 required) */
    double gap_lo, gap_hi;  /* gap edges in phi (paper rule), 0 if none found */
    double phi_mu_max;      /* phi of the branch-1 local maximum of mu, 0 if none */
    double J_cross;         /* beta J^n1 = vartheta J^n2 */
    double phi_clamp;       /* largest phi evaluated: phi_J - 1e-4 or just below the F2 root */
    double F2_min;          /* clamp of F2 from below */
};

struct sf_closure_point {
    double phi;                   /* as asked */
    double F2, g, lnQ;
    double lnJ, lnmu, lnTheta;
    double J, mu, Theta;
    double dlnJ, dlnmu, dlnTheta; /* d/dphi of the logs (0 for lnJ in the gap) */
    int branch;                   /* enum sf_closure_branch */
    int flags;                    /* SF_CLOSURE_FLAG_* */
};

/* continuous < 0: take the law's own setting. Fails (SF_ERR_USAGE) on a law
 * for which the closure is not defined (p = 0, E <= n, alpha <= 0, ...). */
enum sf_err sf_closure_init(struct sf_closure *c, const struct sf_law *law, int continuous);
/* As sf_closure_init without the searches for the gap edges and the branch-1
 * maximum of mu (gap_lo = gap_hi = phi_mu_max = 0, so SF_CLOSURE_FLAG_LOW is
 * never set): sf_closure_eval then gives the same state, bit for bit, at a
 * fraction of the cost (for fits that evaluate the closure many times). */
enum sf_err sf_closure_init_point(struct sf_closure *c, const struct sf_law *law, int continuous);
void sf_closure_eval(const struct sf_closure *c, double phi, struct sf_closure_point *pt);
double sf_closure_F2(const struct sf_closure *c, double phi);
double sf_closure_dF2(const struct sf_closure *c, double phi);
/* Roots of F2 in (0, 1), ascending; returns their number (at most 2). */
int sf_closure_F2_roots(const struct sf_closure *c, double roots[2]);
/* The gap edges (paper rule): phi where branch 1 reaches J_switch and where
 * branch 2 does; returns 1 if a gap exists, else 0. */
int sf_closure_gap(const struct sf_closure *c, double *lo, double *hi);
/* Local extrema of mu(phi) on (lo, hi), including the kinks at the gap edges;
 * returns their number (<= max). is_max[i] = 1 for a maximum. */
int sf_closure_mu_extrema(const struct sf_closure *c, double lo, double hi, int max,
                          double *phi, double *mu, int *is_max);
const char *sf_closure_branch_name(int branch); /* "1", "2", "gap" */

#endif
