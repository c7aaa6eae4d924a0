/* test_closure: the closed form of SPEC §5.2 against an independent oracle
 * (the formulas written out here with the paper's constants), the printed
 * reference table, the gap edges, F2 roots, mu extrema and derivatives. */
#include "check.h"
#include "sf_closure.h"

#include <string.h>

/* Oracle: SPEC §5.2 written directly, exponents exact (1/0.14, 1/0.81). */
static void oracle(double phi, double *F2, double *g, double *Q, int *branch, double *J, double *mu,
                   double *Theta)
{
    double x = phi - 0.618;
    *F2 = -10.98 * (x + sqrt(x * x + 0.0004)) + 1.533 * phi;
    *g = 4.1 * (0.6555 - phi) * (0.6555 - phi);
    *Q = pow(*g, 0.34) * pow(*F2, 1.8);
    double J1 = pow(3.0 * *Q, 1.0 / 0.14), J2 = pow(0.06 * *Q, 1.0 / 0.81);
    if (J1 > 1e-3)
        *J = J1, *branch = 1;
    else if (J2 <= 1e-3)
        *J = J2, *branch = 2;
    else
        *J = 1e-3, *branch = 3;
    *mu = *J / *g;
    *Theta = pow(*J, -0.25) * pow(*g, 1.5) * pow(*F2, -1.25);
}

/* the SPEC §5.2 table as printed: phi F2 g Q branch J mu Theta eta_s, with the
 * number of significant digits printed for each value */
struct row { double phi, F2, g, Q; int branch; double J, mu, Theta, eta; };
static const struct row table[] = {
    {0.500, 0.74802, 9.9139e-2, 0.27025, 1, 2.2347e-1, 2.2541, 6.5264e-2, 10.09},
    {0.520, 0.77498, 7.5277e-2, 0.26229, 1, 1.8051e-1, 2.3979, 4.3577e-2, 13.28},
    {0.550, 0.81153, 4.5634e-2, 0.24038, 1, 9.6801e-2, 2.1213, 2.2690e-2, 21.91},
    {0.570, 0.82989, 2.9972e-2, 0.21693, 1, 4.6499e-2, 1.5514, 1.4107e-2, 33.36},
    {0.580, 0.83488, 2.3371e-2, 0.20150, 1, 2.7449e-2, 1.1745, 1.0999e-2, 42.79},
    {0.590, 0.83410, 1.7590e-2, 0.18263, 1, 1.3601e-2, 0.7732, 8.5701e-3, 56.85},
    {0.600, 0.82200, 1.2629e-2, 0.15894, 1, 5.0412e-3, 0.3992, 6.8051e-3, 79.18},
    {0.610, 0.78645, 8.4880e-3, 0.12823, 1, 1.0880e-3, 0.1282, 5.8138e-3, 117.8},
    {0.615, 0.75368, 6.7250e-3, 0.10974, 3, 1.0000e-3, 0.1487, 4.4163e-3, 148.7},
    {0.620, 0.70780, 5.1670e-3, 0.08961, 3, 1.0000e-3, 0.1935, 3.2171e-3, 193.5},
    {0.630, 0.57793, 2.6660e-3, 0.04968, 2, 7.6188e-4, 0.2858, 1.6443e-3, 375.1},
    {0.640, 0.41310, 9.8503e-4, 0.01935, 2, 2.3786e-4, 0.2415, 7.5166e-4, 1015},
    {0.645, 0.32339, 4.5203e-4, 0.00956, 2, 9.9551e-5, 0.2202, 3.9452e-4, 2212},
    {0.650, 0.23075, 1.2403e-4, 0.00335, 2, 2.7324e-5, 0.2203, 1.1945e-4, 8063},
    {0.654, 0.15512, 9.2250e-6, 0.00068, 2, 3.7979e-6, 0.4117, 6.5198e-6, 1.084e5},
};

/* half a unit in the last printed digit, for a value printed with `sig`
 * significant digits (mantissa digits) */
static double half_ulp(double v, int sig)
{
    double e = floor(log10(fabs(v)));
    return 0.5 * pow(10.0, e - (sig - 1)) * (1 + 1e-9);
}

int main(void)
{
    struct sf_law law;
    sf_law_paper(&law);
    struct sf_closure c;
    CHECK(sf_closure_init(&c, &law, 0) == SF_OK);

    size_t nrows = sizeof table / sizeof table[0];
    for (size_t i = 0; i < nrows; i++) {
        const struct row *r = &table[i];
        struct sf_closure_point pt;
        sf_closure_eval(&c, r->phi, &pt);
        double F2, g, Q, J, mu, Th;
        int br;
        oracle(r->phi, &F2, &g, &Q, &br, &J, &mu, &Th);
        /* 1e-9 against the regenerated oracle */
        CHECK_CLOSE(pt.F2, F2, 1e-9, 0);
        CHECK_CLOSE(pt.g, g, 1e-9, 0);
        CHECK_CLOSE(exp(pt.lnQ), Q, 1e-9, 0);
        CHECK(pt.branch == br);
        CHECK_CLOSE(pt.J, J, 1e-9, 0);
        CHECK_CLOSE(pt.mu, mu, 1e-9, 0);
        CHECK_CLOSE(pt.Theta, Th, 1e-9, 0);
        CHECK((pt.flags & SF_CLOSURE_FLAG_GAP) == (br == 3 ? SF_CLOSURE_FLAG_GAP : 0));
        /* the printed table to half a unit in its last digit */
        CHECK(pt.branch == r->branch);
        CHECK_CLOSE(pt.F2, r->F2, 0, half_ulp(r->F2, 5));
        CHECK_CLOSE(pt.g, r->g, 0, half_ulp(r->g, 5));
        int qsig = r->Q < 0.01 ? (r->Q < 0.001 ? 2 : 3) : (r->Q < 0.1 ? 4 : 5);
        CHECK_CLOSE(exp(pt.lnQ), r->Q, 0, half_ulp(r->Q, qsig));
        CHECK_CLOSE(pt.J, r->J, 0, half_ulp(r->J, 5));
        CHECK_CLOSE(pt.mu, r->mu, 0, half_ulp(r->mu, r->mu < 1 ? 4 : 5));
        CHECK_CLOSE(pt.Theta, r->Theta, 0, half_ulp(r->Theta, 5));
        CHECK_CLOSE(pt.mu / pt.J, r->eta, 0, half_ulp(r->eta, 4));
    }

    /* gap edges, F2 roots, crossing */
    double lo, hi;
    CHECK(sf_closure_gap(&c, &lo, &hi) == 1);
    CHECK_CLOSE(lo, 0.610429, 0, 5e-7);
    CHECK_CLOSE(hi, 0.626786, 0, 5e-7);
    struct sf_closure_point pl, ph;
    sf_closure_eval(&c, lo - 1e-9, &pl);
    sf_closure_eval(&c, lo + 1e-9, &ph);
    CHECK(pl.branch == 1 && ph.branch == 3);
    sf_closure_eval(&c, hi - 1e-9, &pl);
    sf_closure_eval(&c, hi + 1e-9, &ph);
    CHECK(pl.branch == 3 && ph.branch == 2);
    CHECK_CLOSE(pl.J, 1e-3, 1e-12, 0);
    CHECK_CLOSE(ph.J, 1e-3, 1e-6, 0); /* continuous at the upper edge */
    double roots[2];
    CHECK(sf_closure_F2_roots(&c, roots) == 2);
    CHECK_CLOSE(roots[0], 0.0023261, 0, 5e-8);
    CHECK_CLOSE(roots[1], 0.6620534, 0, 5e-8);
    CHECK_CLOSE(sf_closure_F2(&c, roots[0]), 0, 0, 1e-12);
    CHECK_CLOSE(sf_closure_F2(&c, 0.6555), 0.12648, 0, 5e-6);
    CHECK_CLOSE(sf_closure_F2(&c, 0.0), -0.00355, 0, 5e-6);
    CHECK_CLOSE(c.J_cross, 2.912e-3, 0, 5e-7);

    /* mu extrema: max 2.400 at 0.5225, min 0.1201 at 0.6104, max 0.296 at
     * 0.6268, min 0.2145 at 0.6479 (SPEC §5.2, §7) */
    double ephi[8], emu[8];
    int emax[8];
    int ne = sf_closure_mu_extrema(&c, 0.47, 0.6554, 8, ephi, emu, emax);
    CHECK(ne == 4);
    if (ne == 4) {
        CHECK(emax[0] == 1 && emax[1] == 0 && emax[2] == 1 && emax[3] == 0);
        CHECK_CLOSE(ephi[0], 0.522472, 0, 5e-7);
        CHECK_CLOSE(emu[0], 2.3999, 0, 5e-5);
        CHECK_CLOSE(ephi[1], 0.610429, 0, 5e-7);
        CHECK_CLOSE(emu[1], 0.1201, 0, 5e-5);
        CHECK_CLOSE(ephi[2], 0.626786, 0, 5e-7);
        CHECK_CLOSE(emu[2], 0.296, 0, 5e-4);
        CHECK_CLOSE(ephi[3], 0.6479, 0, 5e-5);
        CHECK_CLOSE(emu[3], 0.2145, 0, 5e-5);
    }
    CHECK_CLOSE(c.phi_mu_max, 0.522472, 0, 5e-7);
    struct sf_closure_point pt;
    sf_closure_eval(&c, 0.50, &pt);
    CHECK(pt.flags & SF_CLOSURE_FLAG_LOW);
    sf_closure_eval(&c, 0.55, &pt);
    CHECK(!(pt.flags & SF_CLOSURE_FLAG_LOW));

    /* J decreasing for phi > 0.4697 with J_max = 0.249 */
    double jmax = 0, phimax = 0;
    for (double p = 0.40; p < 0.52; p += 1e-5) {
        sf_closure_eval(&c, p, &pt);
        if (pt.J > jmax)
            jmax = pt.J, phimax = p;
    }
    CHECK_CLOSE(phimax, 0.4697, 0, 1e-4);
    CHECK_CLOSE(jmax, 0.249, 0, 5e-4);

    /* analytic derivatives against central differences, away from kinks */
    const double probes[] = {0.48, 0.55, 0.60, 0.615, 0.63, 0.65};
    for (size_t i = 0; i < sizeof probes / sizeof probes[0]; i++) {
        struct sf_closure_point a, b, m;
        double h = 1e-7;
        sf_closure_eval(&c, probes[i], &m);
        sf_closure_eval(&c, probes[i] + h, &b);
        sf_closure_eval(&c, probes[i] - h, &a);
        CHECK_CLOSE(m.dlnJ, (b.lnJ - a.lnJ) / (2 * h), 1e-5, 1e-6);
        CHECK_CLOSE(m.dlnmu, (b.lnmu - a.lnmu) / (2 * h), 1e-5, 1e-6);
        CHECK_CLOSE(m.dlnTheta, (b.lnTheta - a.lnTheta) / (2 * h), 1e-5, 1e-6);
    }

    /* clamping: at and beyond phi_J, and beyond the F2 root: finite, flagged */
    const double bad[] = {0.6555, 0.66, 0.7, 1.5, 0.001, -1.0};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        sf_closure_eval(&c, bad[i], &pt);
        CHECK(isfinite(pt.J) && isfinite(pt.mu) && isfinite(pt.Theta) && pt.J > 0);
        CHECK(isfinite(pt.dlnJ) && isfinite(pt.dlnmu));
        CHECK(pt.flags & SF_CLOSURE_FLAG_CLAMPED);
    }
    /* phi -> phi_J on branch 2: J ~ (phi_J - phi)^0.840, Theta ~ ^2.79 */
    struct sf_closure_point n1, n2;
    sf_closure_eval(&c, 0.6555 - 2e-4, &n1);
    sf_closure_eval(&c, 0.6555 - 1e-4 - 1e-12, &n2);
    /* local exponent d ln J / d ln(phi_J - phi) = (0.68 - 1.8 x F2'/F2)/0.81 -> 0.840 as x -> 0 */
    double xj = 1e-4 + 1e-12;
    CHECK_CLOSE(-xj * n2.dlnJ, (0.68 - 1.8 * xj * sf_closure_dF2(&c, n2.phi) / n2.F2) / 0.81, 1e-9, 0);
    CHECK_CLOSE(0.68 / 0.81, 0.840, 0, 5e-4);
    CHECK(n1.J > n2.J && n2.J > 0);
    CHECK(!(n2.flags & SF_CLOSURE_FLAG_CLAMPED));

    /* continuous variant: no gap, switch at J_cross, J continuous */
    struct sf_closure cc;
    CHECK(sf_closure_init(&cc, &law, 1) == SF_OK);
    CHECK(sf_closure_gap(&cc, &lo, &hi) == 0);
    double prev = 1;
    int monotone = 1, gapflag = 0;
    for (double p = 0.50; p < 0.65; p += 1e-5) {
        sf_closure_eval(&cc, p, &pt);
        if (pt.J > prev * (1 + 1e-12))
            monotone = 0;
        if (p > 0.5 && fabs(log(pt.J / prev)) > 0.01)
            monotone = 0; /* no jump */
        if (pt.flags & SF_CLOSURE_FLAG_GAP)
            gapflag = 1;
        prev = pt.J;
        CHECK(pt.branch == (pt.J > cc.J_cross * (1 + 1e-9) ? 1 : pt.J < cc.J_cross * (1 - 1e-9) ? 2 : pt.branch));
    }
    CHECK(monotone && !gapflag);
    /* at J_cross both branches agree: relation (2) holds with both prefactors */
    sf_closure_eval(&cc, 0.605, &pt);
    double lhs = 1.44 * pt.lnTheta + 2.5 * pt.lnmu;
    double rhs = fmax(log(3.0) + 2 * pt.lnJ, log(0.06) + 1.33 * pt.lnJ);
    CHECK_CLOSE(lhs, rhs, 0, 1e-12);
    /* law setting used when asked with -1 */
    law.continuous = 1;
    CHECK(sf_closure_init(&cc, &law, -1) == SF_OK && cc.continuous == 1);

    /* relations (1)-(3) hold at every point for a modified law */
    law.value[SF_LAW_ALPHA] = 3.7;
    law.value[SF_LAW_N1] = 1.9;
    law.value[SF_LAW_Q] = 1.1;
    CHECK(sf_closure_init(&cc, &law, 0) == SF_OK);
    for (double p = 0.50; p < 0.655; p += 0.01) {
        sf_closure_eval(&cc, p, &pt);
        CHECK_CLOSE(pt.lnJ - pt.lnmu, log(3.7 * (0.6555 - p) * (0.6555 - p)), 0, 1e-12);
        CHECK_CLOSE(pt.lnJ - 0.8 * pt.lnTheta - 1.1 * pt.lnmu, log(pt.F2), 0, 1e-12);
        double l2 = 1.44 * pt.lnTheta + 2.5 * pt.lnmu;
        if (pt.branch == 1)
            CHECK_CLOSE(l2, log(3.0) + 1.9 * pt.lnJ, 0, 1e-12);
        if (pt.branch == 2)
            CHECK_CLOSE(l2, log(0.06) + 1.33 * pt.lnJ, 0, 1e-12);
    }
    /* laws without a closure are refused */
    law.value[SF_LAW_N1] = 3.0;
    CHECK(sf_closure_init(&cc, &law, 0) == SF_ERR_USAGE);
    CHECK_DONE();
}
