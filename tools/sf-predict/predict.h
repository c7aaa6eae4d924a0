/* sf-predict internals: the tool's shared pieces. The two formulations'
 * problems and solvers are the library's (common/sf_predict.h: flow;
 * common/sf_paper.h: paper). */
#ifndef SF_PREDICT_TOOL_H
#define SF_PREDICT_TOOL_H

#include "sf_closure.h"
#include "sf_flow.h"
#include "sf_paper.h"

/* ---- the tool ------------------------------------------------------------------ */

#include <stdio.h>
#include "sf_law.h"
#include "sf_table.h"

enum { FORM_FLOW = 0, FORM_PAPER = 1 };

struct opts {
    const char *law, *forcing, *compare, *derive, *output, *all_solutions, *comparison;
    double Ly, phibar, dy, drag, phi_lo, phi_hi, tol, mass_tol;
    const char *drag_name;
    int formulation, quarter, centring, closure, solver, max_iter, continuation, least_squares, bands, starts;
    int conditioning;
    int hom_form;   /* --closure-form homogeneous: the homogeneous laws, not relations (1)-(3) */
    int have_Ly, have_phi, have_dy, have_drag, have_forcing, have_phi_lo, have_phi_hi;
    unsigned long seed;
    double band_level;     /* --band-level: the central probability of the bands (default one sigma) */
    double model_err[3];   /* --model-error: the law's discrepancy (one sigma) in phi, ln J, ln mu; 0: none */
    int have_model_err;
    int have_tol;          /* --tolerance given */
};

/* header lines collected by a formulation, written by the shared writer: a
 * struct sf_table holding only metadata (sf_table_add_metaf, _add_number) */

/* a prediction over the full period, ready to write and compare */
struct pr_out {
    int n;
    double dy, Lambda;
    double *y, *phi, *J, *mu, *Theta, *u, *uinf, *sign, *tau;
    int *branch, *flags;
    int have_bands;
    double *lo[5], *hi[5];      /* phi J mu Theta u */
    double *band_u;             /* the bands' solved samples' u (n_band rows of n), or NULL */
    int n_band;
    int converged;
    const char *status;
};
enum sf_err pr_out_alloc(struct pr_out *o, int n, int bands);
void pr_out_free(struct pr_out *o);

/* samples of the law's parameters from its covariance (or sigmas) */
struct law_sampler;
enum sf_err law_sampler_create(struct law_sampler **ls, const struct sf_law *law, unsigned long seed);
void law_sampler_next(struct law_sampler *ls, struct sf_law *out);
void law_sampler_free(struct law_sampler *ls);
/* the central `level` quantiles of samples (n_ok rows of width w) into lo, hi (w each) */
void band_quantiles(const double *samples, int n_ok, int w, double level, double *lo, double *hi);
/* the bands of the n_ok solved samples (rows of nq*n + 1: the nq profiles,
 * then Lambda) into out's _lo/_hi columns and their header lines into meta;
 * buf holds 2 (nq*n + 1) doubles of scratch */
void bands_store(const struct opts *o, const double *samples, int n_ok, int n_fail, int nq, int n, double *buf,
                 struct pr_out *out, struct sf_table *meta);

/* the two formulations: fill out (and meta); return 0, or an exit status */
int run_flow(const struct opts *o, const struct sf_law *law, const struct sf_closure *cl, const struct sf_flow *shape,
             struct pr_out *out, struct sf_table *meta);
int run_paper(const struct opts *o, const struct sf_law *law, const struct sf_closure *cl,
              const struct sf_flow *shape, struct pr_out *out, struct sf_table *meta);
int derive_forcing(const struct opts *o, const struct sf_closure *cl, const struct sf_flow *flow);
void write_history(FILE *fp); /* this command's "# history" line */

#endif
