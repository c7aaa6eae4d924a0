/* sf_predict: steady profiles of a periodic forcing from a scaling law and the
 * x-momentum balance, in the well-posed ("flow") formulation.
 *
 * Lengths in a, velocities in aP/eta, tau = sigma_xy/P, forcing u_inf =
 * Lambda f(y) with Lambda = A kappa eta/(a P) unknown. In steady state the drag
 * on the particles balances the stress divergence, and the law is local:
 *
 *     dtau/dy = -D phi(tau) (Lambda f(y) - u),     du/dy = G(tau),
 *     tau and u periodic in y,   (1/Ly) int phi dy = phibar,
 *
 * D = (9/2) x drag factor. The constitutive map tau -> (phi, J* = G) comes from
 * the law's closure phi -> (J, mu, Theta) on its monotone branch
 * [phi_lo, phi_hi] (mu falls from mu_max = mu(phi_lo) to mu_min = mu(phi_hi)):
 *   mu_min <= |tau| <= mu_max:  phi = mu^-1(|tau|),  G = sign(tau) J(phi);
 *   |tau| < mu_min (the core):  phi = phi_hi,  G = (J(phi_hi)/mu_min) tau,
 *     i.e. relation (1), J/mu = alpha (phi_J - phi)^2, continued at phi_hi:
 *     the closure has no state with mu below mu_min, and a stress passing
 *     through zero needs one; Theta is held at Theta(phi_hi) there (flagged);
 *   |tau| > mu_max: no state (phi_lo, G = sign J(phi_lo), flagged: the
 *     solution is then not admissible).
 * G is continuous, odd and non-decreasing in tau; the sign of the shear rate
 * follows the stress, and the zero-stress points are wherever tau vanishes.
 *
 * Discretisation (staggered, no odd-even family): n blocks of width dy with
 * centres (k + 1/2) dy carry tau_k and phi_k = phi(tau_k); the faces
 * (k + 1) dy carry the velocity u_k. Unknowns x = (tau_0..tau_{n-1},
 * u_0..u_{n-1}, Lambda); equations, each divided by dy where it is a difference:
 *   block k:  (u_k - u_{k-1})/dy - G(tau_k) = 0                 (kinematics)
 *   face k:   (tau_{k+1} - tau_k)/dy + D (phi_k + phi_{k+1})/2 (Lambda f(y_k+1/2) - u_k) = 0
 *   mass:     (1/n) sum phi_k - phibar = 0
 * Periodicity is built into the indices, so the velocity closes over the
 * period (the sum of the kinematic rows is sum G = 0) and its offset is set by
 * the global drag balance (the sum of the momentum rows). Quarter domain: for a
 * forcing odd about y = 0 and even about Ly/4 (sin, sin^3), y in [0, Ly/4]
 * with u(0) = 0, tau even about 0 (a ghost tau_{-1} = tau_0) and odd about Ly/4
 * (a ghost -tau_{n-1}); it must agree with the full period. */
#ifndef SF_PREDICT_H
#define SF_PREDICT_H

#include <stddef.h>
#include "sf_closure.h"
#include "sf_err.h"
#include "sf_flow.h"

enum {
    SF_PREDICT_FLAG_CORE = 8,     /* |tau| < mu_min: relation (1) at phi_hi */
    SF_PREDICT_FLAG_BEYOND = 16   /* |tau| > mu_max: no state of the law */
};
enum { SF_PREDICT_BRANCH_CORE = 4 }; /* beside enum sf_closure_branch */

/* The homogeneous laws as a closure (sf-fit's phi_power, mu_J, Theta_power):
 *   phi = phi_J - c_phi J^x_phi,  mu = mu_J + c_mu J^x_mu,  Theta = c_Theta J^x_Theta,
 * i.e. J(phi) = ((phi_J - phi)/c_phi)^(1/x_phi): the local mu(J) rheology,
 * with mu falling monotonically to mu_J as phi -> phi_J. */
struct sf_hom_law {
    double phi_J, c_phi, x_phi, mu_J, c_mu, x_mu, c_Theta, x_Theta;
};

/* The homogeneous laws of a law file (sf-fit --fit hom: the keys phi_power.*,
 * mu_J.*, Theta_power.*), with their covariance (8 x 8, block diagonal over
 * the three fits, in the order of struct sf_hom_law; 0 where unknown). */
#include "sf_law.h"
enum sf_err sf_hom_law_from_law(const struct sf_law *law, struct sf_hom_law *h, double cov[8][8]);

struct sf_predict_law {
    const struct sf_closure *closure;   /* the law's relations (1)-(3); NULL with hom */
    const struct sf_hom_law *hom;       /* or the homogeneous laws */
    double phi_lo, phi_hi;     /* the monotone branch */
    double mu_min, mu_max;     /* mu(phi_hi), mu(phi_lo) */
    double J_hi, Theta_hi;     /* at phi_hi */
    double J_lo, Theta_lo;     /* at phi_lo */
    double core_slope;         /* J_hi / mu_min */
    int branch_hi, branch_lo;  /* closure branch at the ends */
};

/* phi_lo, phi_hi <= 0: found from the closure (phi_hi where mu is smallest on
 * (phi of the branch-1 maximum, phi clamp), phi_lo the maximum of mu below it).
 * Given bounds must enclose a stretch on which mu falls strictly. */
enum sf_err sf_predict_law_init(struct sf_predict_law *pl, const struct sf_closure *c, double phi_lo, double phi_hi);
/* The same from the homogeneous laws: phi_hi <= 0 takes phi_J - 1e-4, phi_lo
 * <= 0 the phi where J = 1 (beyond every homogeneous datum). */
enum sf_err sf_predict_law_init_hom(struct sf_predict_law *pl, const struct sf_hom_law *h, double phi_lo, double phi_hi);
/* The closure's state at phi (either form), as sf_closure_eval gives it. */
void sf_predict_law_point(const struct sf_predict_law *pl, double phi, struct sf_closure_point *pt);

struct sf_predict_state {
    double phi, G, J, mu, Theta;   /* G = J* (signed); mu = |tau| */
    double dphi, dG;               /* d/dtau */
    int branch, flags;
};
void sf_predict_law_eval(const struct sf_predict_law *pl, double tau, struct sf_predict_state *s);

struct sf_predict_problem {
    const struct sf_predict_law *law;
    int n;           /* blocks solved */
    int quarter;     /* 1: [0, Ly/4] with mirror conditions */
    double Ly, dy;   /* [a] */
    double drag;     /* D = (9/2) x drag factor */
    double phibar;
    double *yc, *yf; /* block centres, velocity faces (k + 1) dy */
    double *fc, *ff; /* forcing shape there */
    int symmetric;   /* the forcing is odd about 0 and even about Ly/4 (to 1e-12) */
};

/* shape: the forcing u_inf/Lambda as a flow (its rate multiplies f). Ly/dy
 * must be an integer >= 4 (quarter: Ly/(4 dy) an integer >= 2, and the
 * forcing must have the symmetry). */
enum sf_err sf_predict_problem_init(struct sf_predict_problem *p, const struct sf_predict_law *pl,
                                    const struct sf_flow *shape, double Ly, double dy, double drag_factor,
                                    double phibar, int quarter);
void sf_predict_problem_free(struct sf_predict_problem *p);
static inline int sf_predict_unknowns(const struct sf_predict_problem *p) { return 2 * p->n + 1; }

/* Residuals R (2n+1) and, when jac != NULL, the Jacobian dR/dx (row-major). */
void sf_predict_residual(const struct sf_predict_problem *p, const double *x, double *R, double *jac);

struct sf_predict_options {
    double tol;          /* on ||R||_2 (default 1e-9) */
    int max_iter;        /* per solve (default 500) */
    int starts;          /* initial guesses tried for other solutions (default 3; 1 = only the first) */
    int continuation;    /* continue in phibar (and the forcing's shape from sin) when a direct solve fails */
    int lm_fallback;     /* Levenberg-Marquardt (dense) from where the banded Newton stopped (default 0) */
};
void sf_predict_options_defaults(struct sf_predict_options *o);

struct sf_predict_solution {
    int n;
    double *x;                      /* the unknowns (2n+1) */
    double *phi, *J, *mu, *Theta, *tau, *u; /* per block (u at the centre: mean of its faces) */
    int *branch, *flags;
    double Lambda;
    double rnorm, rmax, mass_error;
    int iterations, converged;      /* ||R|| <= tol and no block beyond mu_max */
    int n_core, n_beyond;
    /* admissibility */
    double periodicity_defect;      /* |sum G dy| / sum |G| dy */
    double symmetry_defect;         /* max |phi_k - phi(mirror)| (symmetric forcings, full domain; else -1) */
    double odd_even;                /* |Nyquist coefficient| / rms of the second difference of phi, in [0, 1] */
    int n_zero;                     /* zero-stress points */
    double zero[16];                /* their y [a] (first 16) */
};
enum sf_err sf_predict_solution_alloc(struct sf_predict_solution *s, int n);
void sf_predict_solution_free(struct sf_predict_solution *s);
void sf_predict_solution_copy(struct sf_predict_solution *dst, const struct sf_predict_solution *src);
/* Fill every derived field of s from s->x. */
void sf_predict_evaluate(const struct sf_predict_problem *p, struct sf_predict_solution *s);
/* admissible: converged, no odd-even mode (ratio < 0.5), symmetric when the forcing is */
int sf_predict_admissible(const struct sf_predict_problem *p, const struct sf_predict_solution *s);

/* The Newtonian first guess: uniform phibar, the viscosity mu/J at phibar,
 * the amplitude that puts the mean of phi(tau) at phibar. eta_factor scales
 * that viscosity (other starts). Fails when phibar is outside (phi_lo, phi_hi). */
enum sf_err sf_predict_guess(const struct sf_predict_problem *p, double eta_factor, double *x0);

/* One solve from x0 (NULL: the Newtonian guess): damped Newton on the banded
 * Jacobian, then Levenberg-Marquardt when o->lm_fallback and Newton stopped short. */
enum sf_err sf_predict_solve_from(const struct sf_predict_problem *p, const struct sf_predict_options *o,
                                  const double *x0, struct sf_predict_solution *s);

/* The solve sf-predict does: the direct solve from the Newtonian guess, then
 * (o->continuation, shape given) continuation from the sine, then o->starts - 1
 * other starts; every distinct converged solution (max |dphi| > 1e-6) goes
 * into all[0 .. *n_all) (cap), all[0] being the one from the first start that
 * converged. s receives all[0], or the best residual when none converged.
 * path (cap bytes) describes what was tried. */
enum sf_err sf_predict_solve(const struct sf_predict_problem *p, const struct sf_predict_options *o,
                             struct sf_predict_solution *s, struct sf_predict_solution *all, int cap,
                             int *n_all, char *path, size_t path_cap);

/* Smallest and largest singular values of the Jacobian at x. */
enum sf_err sf_predict_singular_values(const struct sf_predict_problem *p, const double *x, double *smin,
                                       double *smax);

/* Interpolate a full-period profile (phi, tau, ...) of a quarter solve: the
 * value at any y in [0, Ly) from the quarter's block values by the symmetry
 * (even about 0 and Ly/4 for phi; parity for tau and u). parity: +1 for
 * quantities even about both points (phi, J, mu, Theta), -1 for tau (even
 * about 0, odd about Ly/4), 0 for u (odd about 0, even about Ly/4). */
double sf_predict_quarter_value(const struct sf_predict_problem *p, const double *v, double y, int parity);

#endif
