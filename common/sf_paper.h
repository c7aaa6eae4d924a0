/* sf_paper: the paper's discrete prediction problem (SPEC §5.4; sf-predict
 * --formulation paper) and its two solvers: finite volume (Newton on the
 * block momentum balance and the mass constraint, with continuation in the
 * mean volume fraction) and the paper's periodic-Lorentzian ansatz. The
 * default formulation (the momentum balance in the stress) is sf_predict.h.
 * Moved here from tools/sf-predict/solve.c so that it is unit-tested
 * (tests/unit/test_predict_solve.c). */
#ifndef SF_PAPER_H
#define SF_PAPER_H

#include <stddef.h>
#include "sf_closure.h"
#include "sf_flow.h"

struct sf_paper_model {
    const struct sf_closure *closure;
    int n;              /* blocks */
    double dy;          /* block width [a] */
    double Ly;          /* [a] */
    double *y;          /* block centres [a] */
    double *f;          /* forcing shape at the centres (u_inf / amplitude) */
    int *s;             /* sign of the imposed shear rate per block (-1, 0, 1) */
    int *cut;           /* face k+1/2 (between k and k+1, periodic) is a sign-change face */
    double *w;          /* n*n: d u_k / d J*_j, overlap of block j with [0, y_k] */
    double drag;        /* (9/2) x drag factor */
    double phibar, phi_lo, phi_hi;
    /* the forcing, for the Lorentzian peak positions */
    const struct sf_flow *flow;
};

struct sf_paper_result {
    double *phi, *J, *mu, *Theta, *u, *uinf, *R;   /* per block; R has n + 1 entries */
    int *branch, *flags;
    double Lambda;
    double rnorm;       /* ||R||_2 over momentum and mass */
    double rmax;        /* max |R_k| over momentum */
    double mass_error;  /* mean phi - phibar */
    int iterations;
    int converged;      /* rnorm <= tol and |mass error| <= mass_tol */
};

enum sf_paper_centring { SF_PAPER_CENTRE_HALF = 0, SF_PAPER_CENTRE_INTEGER = 1 };

enum sf_err sf_paper_model_init(struct sf_paper_model *m, const struct sf_closure *cl, const struct sf_flow *flow,
                          double Ly, double dy, enum sf_paper_centring centring, double drag_factor,
                          double phibar, double phi_lo, double phi_hi);
void sf_paper_model_free(struct sf_paper_model *m);
enum sf_err sf_paper_result_alloc(struct sf_paper_result *r, int n);
void sf_paper_result_free(struct sf_paper_result *r);

/* Evaluate everything (closure, velocity, residuals) for the profile phi and Lambda. */
void sf_paper_evaluate(const struct sf_paper_model *m, const double *phi, double Lambda, struct sf_paper_result *r);

struct sf_paper_options {
    double tol;          /* on ||R||_2 */
    double mass_tol;
    int max_iter;
    int continuation;    /* allowed */
};

/* Finite-volume solve at m->phibar. start (may be NULL = uniform) gives the
 * initial phi and Lambda. On return r holds the best result found. log lines
 * about continuation are appended to path (size cap). */
enum sf_err sf_paper_solve_fv(struct sf_paper_model *m, const struct sf_paper_options *o, const struct sf_paper_result *start,
                        struct sf_paper_result *r, char *path, size_t cap);
/* The paper's periodic-Lorentzian ansatz: least squares over amplitudes,
 * widths and Lambda; peaks where the forcing's derivative vanishes. */
enum sf_err sf_paper_solve_lorentzian(struct sf_paper_model *m, const struct sf_paper_options *o, struct sf_paper_result *r,
                                int *n_peaks);

/* The forcing Lambda f_k that balances the profile phi exactly (manufactured solutions). */
void sf_paper_balancing_forcing(const struct sf_paper_model *m, const double *phi, double *Lf);

#endif
