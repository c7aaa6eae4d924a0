/* sf_predict: the well-posed prediction problem.
 * - the constitutive map: the branch the paper's law gives (SPEC 5.2 extrema),
 *   mu(phi(tau)) = |tau|, derivatives against centred differences, continuity
 *   at the core edge;
 * - the residual's Jacobian against finite differences (full and quarter);
 * - a manufactured solution (a chosen tau(y), the forcing that balances it)
 *   solved back from the Newtonian guess;
 * - sin, sin^3 and the two-harmonic forcing at mean phi 0.57, Ly = 100a:
 *   converged, admissible, unique, a regular Jacobian; quarter = full;
 * - no odd-even mode and no admissible solution where the law cannot carry
 *   the stress. */
#include "check.h"
#include "sf_closure.h"
#include "sf_law.h"
#include "sf_predict.h"

#include <gsl/gsl_errno.h>
#include <stdlib.h>
#include <string.h>

static struct sf_law law;
static struct sf_closure cl;
static struct sf_predict_law pl;

static void test_law(void)
{
    /* SPEC 5.2: mu has a local maximum 2.3999 at phi = 0.522472 and its
     * smallest value 0.1201 at the branch-1 edge 0.610429 */
    CHECK(sf_predict_law_init(&pl, &cl, 0, 0) == SF_OK);
    CHECK_CLOSE(pl.phi_lo, 0.522472, 0, 1e-6);
    CHECK_CLOSE(pl.phi_hi, 0.610429, 0, 1e-6);
    CHECK_CLOSE(pl.mu_max, 2.3999, 0, 1e-4);
    CHECK_CLOSE(pl.mu_min, 0.1201, 0, 1e-4);
    CHECK_CLOSE(pl.core_slope * pl.mu_min, pl.J_hi, 1e-14, 0);
    /* relation (1) holds in the core: J/mu = alpha (phi_J - phi_hi)^2 */
    CHECK_CLOSE(pl.core_slope, 4.1 * (0.6555 - pl.phi_hi) * (0.6555 - pl.phi_hi), 1e-9, 0);
    for (int i = 1; i < 40; i++) {
        double tau = (i % 2 ? 1 : -1) * (pl.mu_min + (pl.mu_max - pl.mu_min) * i / 40.0);
        struct sf_predict_state s, a, b;
        sf_predict_law_eval(&pl, tau, &s);
        struct sf_closure_point pt;
        sf_closure_eval(&cl, s.phi, &pt);
        CHECK_CLOSE(pt.mu, fabs(tau), 1e-12, 0);
        CHECK_CLOSE(s.G, (tau > 0 ? 1 : -1) * pt.J, 1e-12, 0);
        double h = 1e-6;
        sf_predict_law_eval(&pl, tau + h, &a);
        sf_predict_law_eval(&pl, tau - h, &b);
        CHECK_CLOSE(s.dphi, (a.phi - b.phi) / (2 * h), 1e-5, 1e-9);
        CHECK_CLOSE(s.dG, (a.G - b.G) / (2 * h), 1e-5, 1e-9);
        CHECK(s.dG > 0); /* the flow curve rises */
    }
    /* the core edge: phi and G continuous */
    struct sf_predict_state in, out;
    sf_predict_law_eval(&pl, pl.mu_min * (1 - 1e-12), &in);
    sf_predict_law_eval(&pl, pl.mu_min * (1 + 1e-12), &out);
    CHECK(in.flags & SF_PREDICT_FLAG_CORE);
    CHECK(!(out.flags & SF_PREDICT_FLAG_CORE));
    CHECK_CLOSE(in.phi, out.phi, 0, 1e-9);
    CHECK_CLOSE(in.G, out.G, 1e-9, 0);
    sf_predict_law_eval(&pl, 0, &in);
    CHECK(in.G == 0 && in.phi == pl.phi_hi);
    sf_predict_law_eval(&pl, 1.01 * pl.mu_max, &out);
    CHECK(out.flags & SF_PREDICT_FLAG_BEYOND);
    /* bounds that enclose the maximum of mu are refused */
    struct sf_predict_law bad;
    CHECK(sf_predict_law_init(&bad, &cl, 0.50, 0.60) == SF_ERR_USAGE);
}

static void check_jacobian(const struct sf_predict_problem *p, unsigned seed)
{
    int m = sf_predict_unknowns(p);
    double *x = malloc(m * sizeof *x), *R = malloc(m * sizeof *R), *R2 = malloc(m * sizeof *R2);
    double *J = malloc((size_t)m * m * sizeof *J);
    CHECK(sf_predict_guess(p, 1.0, x) == SF_OK);
    srand(seed);
    for (int i = 0; i < m; i++) x[i] *= 1 + 0.2 * (rand() / (double)RAND_MAX - 0.5);
    sf_predict_residual(p, x, R, J);
    double worst = 0;
    for (int j = 0; j < m; j++) {
        double h = 1e-7 * fmax(1e-3, fabs(x[j]));
        x[j] += h;
        sf_predict_residual(p, x, R2, NULL);
        x[j] -= h;
        for (int i = 0; i < m; i++) {
            double fd = (R2[i] - R[i]) / h, a = J[(size_t)i * m + j];
            worst = fmax(worst, fabs(fd - a) / (1 + fabs(a)));
        }
    }
    CHECK(worst < 1e-5);
    free(x), free(R), free(R2), free(J);
}

static void solve_case(struct sf_predict_problem *p, struct sf_predict_solution *s, int *n_all)
{
    struct sf_predict_options o;
    sf_predict_options_defaults(&o);
    struct sf_predict_solution all[4];
    for (int i = 0; i < 4; i++) CHECK(sf_predict_solution_alloc(&all[i], p->n) == SF_OK);
    char path[512];
    CHECK(sf_predict_solve(p, &o, s, all, 4, n_all, path, sizeof path) == SF_OK);
    for (int i = 0; i < 4; i++) sf_predict_solution_free(&all[i]);
}

static void test_cases(void)
{
    const double drag = 1.2 / 1.872, L = 100;
    struct {
        const struct sf_flow_desc *kind;
        const char *modes;
        double Lambda; /* measured when the formulation was written (2026-12-15) */
    } cases[] = {{&sf_flow_kolmogorov, NULL, 1.4456838250}, {&sf_flow_sin3, NULL, 1.5184315066},
                 {&sf_flow_harmonics, "1:1,2:0.3", 1.2848652308}};
    for (int c = 0; c < 3; c++) {
        struct sf_flow f;
        sf_flow_init(&f, cases[c].kind, 1.0, L);
        if (cases[c].modes) CHECK(sf_flow_set_harmonics(&f, cases[c].modes, "modes") == SF_OK);
        struct sf_predict_problem p;
        CHECK(sf_predict_problem_init(&p, &pl, &f, L, 1.0, drag, 0.57, 0) == SF_OK);
        CHECK(p.symmetric == (c < 2));
        check_jacobian(&p, 3 + c);
        struct sf_predict_solution s;
        CHECK(sf_predict_solution_alloc(&s, p.n) == SF_OK);
        int n_all = 0;
        solve_case(&p, &s, &n_all);
        CHECK(s.converged);
        CHECK(n_all == 1);
        CHECK(sf_predict_admissible(&p, &s));
        CHECK(s.rnorm < 1e-10);
        CHECK_CLOSE(s.mass_error, 0, 0, 1e-12);
        CHECK(s.periodicity_defect < 1e-9);
        CHECK(s.odd_even < 0.1);
        CHECK_CLOSE(s.Lambda, cases[c].Lambda, 1e-8, 0);
        if (c < 2) CHECK(s.symmetry_defect >= 0 && s.symmetry_defect < 1e-10);
        /* the zero-stress points: at Ly/4, 3Ly/4 for sin and sin^3; the
         * two-harmonic case puts them where the flow decides, not at the
         * sign changes of its du_inf/dy */
        CHECK(s.n_zero == 2);
        if (c < 2) {
            CHECK_CLOSE(s.zero[0], 25, 0, 1e-9);
            CHECK_CLOSE(s.zero[1], 75, 0, 1e-9);
        } else {
            CHECK(fabs(s.zero[0] - 25) > 5 && fabs(s.zero[1] - 75) > 5);
            CHECK_CLOSE(s.zero[0] + s.zero[1], 100, 0, 1e-6); /* f is odd about 0: zeros mirror */
        }
        /* regular Jacobian at the solution */
        double smin, smax;
        CHECK(sf_predict_singular_values(&p, s.x, &smin, &smax) == SF_OK);
        CHECK(smin > 0.1);
        if (c < 2) {
            /* the quarter solve agrees with the full period */
            struct sf_predict_problem q;
            CHECK(sf_predict_problem_init(&q, &pl, &f, L, 1.0, drag, 0.57, 1) == SF_OK);
            check_jacobian(&q, 11 + c);
            struct sf_predict_solution sq;
            CHECK(sf_predict_solution_alloc(&sq, q.n) == SF_OK);
            solve_case(&q, &sq, &n_all);
            CHECK(sq.converged);
            CHECK_CLOSE(sq.Lambda, s.Lambda, 1e-12, 0);
            double d = 0;
            for (int k = 0; k < p.n; k++) {
                d = fmax(d, fabs(sf_predict_quarter_value(&q, sq.phi, p.yc[k], 1) - s.phi[k]));
                d = fmax(d, fabs(sf_predict_quarter_value(&q, sq.tau, p.yc[k], -1) - s.tau[k]));
                d = fmax(d, fabs(sf_predict_quarter_value(&q, sq.u, p.yc[k], 0) - s.u[k]));
            }
            CHECK(d < 1e-10);
            sf_predict_solution_free(&sq);
            sf_predict_problem_free(&q);
        }
        sf_predict_solution_free(&s);
        sf_predict_problem_free(&p);
        sf_flow_free(&f);
    }
}

/* A chosen stress tau(y) = T cos(2 pi y/L) + T3 cos(6 pi y/L) (sum G = 0 by
 * the odd symmetry of G about Ly/4): u from the kinematic rows, the forcing at
 * the faces from the momentum rows with Lambda = 1; solved back. */
static void test_manufactured(void)
{
    const double L = 100, drag = 1.2 / 1.872;
    struct sf_flow f;
    sf_flow_init(&f, &sf_flow_kolmogorov, 1.0, L);
    struct sf_predict_problem p;
    CHECK(sf_predict_problem_init(&p, &pl, &f, L, 1.0, drag, 0.5, 0) == SF_OK);
    int n = p.n, m = 2 * n + 1;
    double *x = calloc(m, sizeof *x);
    double mean = 0;
    struct sf_predict_state st[100];
    for (int k = 0; k < n; k++) {
        double y = p.yc[k];
        x[k] = 1.4 * cos(2 * M_PI * y / L) + 0.25 * cos(6 * M_PI * y / L);
        sf_predict_law_eval(&pl, x[k], &st[k]);
        mean += st[k].phi / n;
    }
    /* u from the kinematic rows, offset chosen arbitrarily (0.01); the forcing
     * at each face from its momentum row */
    double u = 0.01;
    for (int k = 0; k < n; k++) {
        u += p.dy * st[k].G;
        x[n + k] = u;
    }
    for (int k = 0; k < n; k++) {
        int kp = (k + 1) % n;
        double pf = 0.5 * (st[k].phi + st[kp].phi);
        p.ff[k] = x[n + k] - (x[kp] - x[k]) / p.dy / (p.drag * pf);
    }
    x[2 * n] = 1.0;
    p.phibar = mean;
    double *R = malloc(m * sizeof *R);
    sf_predict_residual(&p, x, R, NULL);
    double r = 0;
    for (int i = 0; i < m; i++) r = fmax(r, fabs(R[i]));
    CHECK(r < 1e-12); /* the manufactured state is exact */
    struct sf_predict_options o;
    sf_predict_options_defaults(&o);
    struct sf_predict_solution s;
    CHECK(sf_predict_solution_alloc(&s, n) == SF_OK);
    CHECK(sf_predict_solve_from(&p, &o, NULL, &s) == SF_OK);
    if (!s.converged) { /* by continuation, as sf-predict does */
        struct sf_predict_solution all[2];
        int n_all;
        char path[512];
        for (int i = 0; i < 2; i++) sf_predict_solution_alloc(&all[i], n);
        o.starts = 1;
        CHECK(sf_predict_solve(&p, &o, &s, all, 2, &n_all, path, sizeof path) == SF_OK);
        for (int i = 0; i < 2; i++) sf_predict_solution_free(&all[i]);
    }
    CHECK(s.converged);
    CHECK_CLOSE(s.Lambda, 1.0, 1e-9, 0);
    for (int i = 0; i < 2 * n; i++) CHECK_CLOSE(s.x[i], x[i], 1e-8, 1e-9);
    free(R);
    free(x);
    sf_predict_solution_free(&s);
    sf_predict_problem_free(&p);
}

static void test_no_solution(void)
{
    /* sin at mean phi 0.55 needs |sigma_xy|/P above mu_max: not admissible */
    struct sf_flow f;
    sf_flow_init(&f, &sf_flow_kolmogorov, 1.0, 100);
    struct sf_predict_problem p;
    CHECK(sf_predict_problem_init(&p, &pl, &f, 100, 1.0, 1.2 / 1.872, 0.55, 0) == SF_OK);
    struct sf_predict_solution s;
    CHECK(sf_predict_solution_alloc(&s, p.n) == SF_OK);
    int n_all;
    solve_case(&p, &s, &n_all);
    CHECK(!s.converged);
    CHECK(s.n_beyond > 0);
    CHECK(n_all == 0);
    CHECK(!sf_predict_admissible(&p, &s));
    sf_predict_solution_free(&s);
    sf_predict_problem_free(&p);
    /* a mean outside the branch: a clear usage error */
    CHECK(sf_predict_problem_init(&p, &pl, &f, 100, 1.0, 1.2 / 1.872, 0.62, 0) == SF_OK);
    double x[201];
    CHECK(sf_predict_guess(&p, 1.0, x) == SF_ERR_USAGE);
    sf_predict_problem_free(&p);
    /* grids the problem refuses */
    CHECK(sf_predict_problem_init(&p, &pl, &f, 100, 3.0, 1, 0.57, 0) == SF_ERR_USAGE);
    CHECK(sf_predict_problem_init(&p, &pl, &f, 50, 1.0, 1, 0.57, 1) == SF_ERR_USAGE); /* 50/4 not whole */
    struct sf_flow h;
    sf_flow_init(&h, &sf_flow_harmonics, 1.0, 100);
    sf_flow_set_harmonics(&h, "1:1,2:0.3", "m");
    CHECK(sf_predict_problem_init(&p, &pl, &h, 100, 1.0, 1, 0.57, 1) == SF_ERR_USAGE); /* no quarter symmetry */
}

static void test_odd_even(void)
{
    /* the admissibility measure sees a zig-zag */
    struct sf_flow f;
    sf_flow_init(&f, &sf_flow_kolmogorov, 1.0, 100);
    struct sf_predict_problem p;
    CHECK(sf_predict_problem_init(&p, &pl, &f, 100, 1.0, 1.2 / 1.872, 0.57, 0) == SF_OK);
    struct sf_predict_solution s;
    CHECK(sf_predict_solution_alloc(&s, p.n) == SF_OK);
    for (int k = 0; k < p.n; k++) s.x[k] = 1.0 + 0.2 * (k % 2 ? 1 : -1);
    s.x[2 * p.n] = 1;
    sf_predict_evaluate(&p, &s);
    CHECK(s.odd_even > 0.9);
    sf_predict_solution_free(&s);
    sf_predict_problem_free(&p);
}

/* The homogeneous laws as the closure: closed forms and their inversion */
static void test_hom(void)
{
    struct sf_hom_law h = {0.6566, 0.372, 0.377, 0.115, 2.66, 0.401, 0.280, 0.745};
    struct sf_predict_law hl;
    CHECK(sf_predict_law_init_hom(&hl, &h, 0, 0) == SF_OK);
    CHECK_CLOSE(hl.phi_hi, h.phi_J - 1e-4, 1e-14, 0);
    CHECK_CLOSE(hl.phi_lo, h.phi_J - h.c_phi, 1e-14, 0); /* where J = 1 */
    CHECK_CLOSE(hl.mu_max, h.mu_J + h.c_mu, 1e-12, 0);
    for (int i = 1; i < 30; i++) {
        double tau = hl.mu_min + (hl.mu_max - hl.mu_min) * i / 30.0;
        struct sf_predict_state s, a, b;
        sf_predict_law_eval(&hl, tau, &s);
        /* mu = mu_J + c J^x and phi = phi_J - c J^x: exact */
        double J = pow((tau - h.mu_J) / h.c_mu, 1 / h.x_mu);
        CHECK_CLOSE(s.J, J, 1e-10, 0);
        CHECK_CLOSE(s.phi, h.phi_J - h.c_phi * pow(J, h.x_phi), 0, 1e-12);
        CHECK_CLOSE(s.Theta, h.c_Theta * pow(J, h.x_Theta), 1e-10, 0);
        double d = 1e-7;
        sf_predict_law_eval(&hl, tau + d, &a);
        sf_predict_law_eval(&hl, tau - d, &b);
        CHECK_CLOSE(s.dphi, (a.phi - b.phi) / (2 * d), 1e-5, 1e-9);
        CHECK_CLOSE(s.dG, (a.G - b.G) / (2 * d), 1e-5, 1e-9);
    }
    /* and a flow solves with it (sin, mean phi 0.60, Ly 100a) */
    struct sf_flow f;
    sf_flow_init(&f, &sf_flow_kolmogorov, 1.0, 100);
    struct sf_predict_problem p;
    CHECK(sf_predict_problem_init(&p, &hl, &f, 100, 1.0, 1.2 / 1.872, 0.60, 0) == SF_OK);
    check_jacobian(&p, 21);
    struct sf_predict_solution s;
    CHECK(sf_predict_solution_alloc(&s, p.n) == SF_OK);
    int n_all;
    solve_case(&p, &s, &n_all);
    CHECK(s.converged && n_all == 1 && sf_predict_admissible(&p, &s));
    sf_predict_solution_free(&s);
    sf_predict_problem_free(&p);
    /* bad laws */
    struct sf_hom_law bad = h;
    bad.c_phi = -1;
    CHECK(sf_predict_law_init_hom(&hl, &bad, 0, 0) == SF_ERR_USAGE);
}

int main(void)
{
    gsl_set_error_handler_off();
    sf_law_init(&law);
    sf_law_paper(&law);
    CHECK(sf_closure_init(&cl, &law, 0) == SF_OK);
    test_law();
    test_cases();
    test_manufactured();
    test_no_solution();
    test_odd_even();
    test_hom();
    CHECK_DONE();
}
