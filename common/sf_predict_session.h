/* sf_predict_session: one whole sf-predict run without the command line (man
 * sf-predict.1): read the law and its closure, take the case from a profile
 * (--compare) or the request, solve either formulation (flow: common/
 * sf_predict.h, with continuation, starts and every distinct solution; paper:
 * common/sf_paper.h), the bands by sampling the law's (or the homogeneous
 * laws') covariance, their model-error widening, the comparison against the
 * profile, and the header lines of the output table; write the table, the
 * comparison, every solution, or (--derive-forcing) the balancing forcing.
 *
 * A request holds what the options say; sf_predict_request_default gives the
 * tool's defaults. Progress and warnings go through sf_log_* as the tool's
 * did; errors are sf_err values (nothing exits). Outputs are written to a
 * temporary name, then renamed (sf_table_out, sf_outfile). */
#ifndef SF_PREDICT_SESSION_H
#define SF_PREDICT_SESSION_H

#include <stdio.h>
#include "sf_closure.h"
#include "sf_compare.h"
#include "sf_err.h"
#include "sf_flow.h"
#include "sf_law.h"
#include "sf_paper.h"
#include "sf_table.h"

enum { SF_PREDICT_FORM_FLOW = 0, SF_PREDICT_FORM_PAPER = 1 };

struct sf_predict_request {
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
    int argc;              /* the command line for the outputs' history lines (argc 0: none) */
    char **argv;
};

/* The tool's defaults: law paper, forcing sin, Ly 100, phi 0.55, width 1,
 * drag bidisperse, the law's closure, tolerance 1e-9, mass tolerance 1e-10,
 * 500 iterations, continuation on, 3 starts, seed 1, one-sigma bands. */
void sf_predict_request_default(struct sf_predict_request *r);

/* --model-error phi=X,J=Y,mu=Z into out (SF_ERR_USAGE with its message) */
enum sf_err sf_predict_parse_model_error(const char *arg, double out[3]);
/* sin | sin3 | N:A[:P],... | a table file (two columns y u) */
enum sf_err sf_predict_make_forcing(const char *spec, double Ly, struct sf_flow *flow);
/* the forcing names of the registered flows, "sin, sin3" (sep ", ") or "sin|sin3" */
const char *sf_predict_forcing_names(char *buf, size_t size, const char *sep);

/* a prediction over the full period */
struct sf_predict_output {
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

/* every distinct solution of the flow formulation (--all-solutions), over the full period */
struct sf_predict_all {
    int n, n_full;
    double dy;
    double *phi, *J, *mu, *Theta, *u; /* n rows of n_full each */
    double *Lambda;
    int *admissible;
};

struct sf_predict_session {
    struct sf_predict_request req; /* as run: the case from --compare filled in */
    struct sf_law law;
    struct sf_closure cl;
    struct sf_profile prof;
    int have_prof;
    struct sf_flow flow;
    int have_flow;                 /* 1: owned, 2: the profile's */
    struct sf_predict_output out;  /* the profiles, bands and status */
    int have_out;
    struct sf_table meta;          /* the formulation's header lines */
    struct sf_predict_all all;     /* flow: every solution found */
    struct sf_compare_result cmp;  /* --compare: the comparison */
    int have_cmp;
    int n_derived;                 /* --derive-forcing: the forcing y u (Lambda = 1) */
    double *derived_y, *derived_u;
};

/* Run the request: *s holds the law, the case, the prediction, its bands
 * and the comparison (free it with sf_predict_session_free, also after an
 * error). With req->derive only the balancing forcing is computed.
 * SF_ERR_USAGE: a bad --law, --forcing or --compare case, --model-error
 * without --bands; SF_ERR_NUMERIC: no admissible solution (or none within
 * tolerance) without least squares, a non-finite value; the solvers' and
 * readers' errors. */
enum sf_err sf_predict_session_run(const struct sf_predict_request *req, struct sf_predict_session *s);

/* The prediction table (man sf-predict.1) to path (NULL or "-": stdout; .h5: HDF5). */
enum sf_err sf_predict_session_write(const struct sf_predict_session *s, const char *path);
/* --comparison: the block-by-block comparison table. */
enum sf_err sf_predict_session_write_comparison(const struct sf_predict_session *s, const char *path);
/* --all-solutions: every distinct solution, one block per row. */
enum sf_err sf_predict_session_write_all(const struct sf_predict_session *s, const char *path);
/* --derive-forcing: the two-column forcing y u (not HDF5). */
enum sf_err sf_predict_session_write_forcing(const struct sf_predict_session *s, const char *path);

void sf_predict_session_free(struct sf_predict_session *s);

#endif
