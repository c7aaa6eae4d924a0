/* sf_fit_session: one whole sf-fit run without the command line (man
 * sf-fit.1): read the profile tables into groups (one per table), collect
 * their usable blocks, fit the requested relations and homogeneous laws (and
 * their bootstrap), the closure objective, and fill the law with its values,
 * covariance, history and extras (the knobs, the blocks, the groups, each
 * fit's statistics, the closure error); write the collapse table.
 *
 * A request holds what the options say; sf_fit_request_default gives the
 * tool's defaults. Progress and warnings go through sf_log_* as the tool's
 * did; errors are sf_err values (nothing exits). */
#ifndef SF_FIT_SESSION_H
#define SF_FIT_SESSION_H

#include <stddef.h>
#include <stdint.h>
#include "sf_err.h"
#include "sf_fit.h"
#include "sf_law.h"
#include "sf_table.h"

enum sf_fit_objective { SF_FIT_OBJ_CLOSURE = 0, SF_FIT_OBJ_RELATIONS };
enum sf_fit_use { SF_FIT_USE_ALL = 0, SF_FIT_USE_HOMOGENEOUS, SF_FIT_USE_INHOMOGENEOUS, SF_FIT_USE_N };
enum sf_fit_boot_unit { SF_FIT_BOOT_AUTO = 0, SF_FIT_BOOT_REALIZATION, SF_FIT_BOOT_BLOCK };

/* "all", "homogeneous", "inhomogeneous" (--use); "closure", "relations" (--objective) */
const char *sf_fit_use_name(enum sf_fit_use u);
const char *sf_fit_objective_name(enum sf_fit_objective o);

struct sf_fit_request {
    int fit[SF_FIT_N_RELATIONS]; /* 1 requested, 2 = hom by default (only with homogeneous data) */
    char fit_text[256], free_text[256], fix_text[256]; /* as given, for option.fit/free/fix */
    struct sf_fit_options fo;
    enum sf_fit_objective objective;
    struct sf_fit_closure_options co; /* closure objective: free parameters, floor */
    double phi_floor;                 /* phi(J): absolute phi error floor */
    double set_value[SF_LAW_N_PARAMS]; /* --set: starting (or fixed) values */
    int set_given[SF_LAW_N_PARAMS];
    const char *mu_column; /* "mu" or "mu_inv" */
    enum sf_fit_use use;   /* blocks for relations 1-3 */
    double shear_snr;      /* exclude |gamma_dot| < shear_snr gamma_dot_err; 0 keeps them */
    long n_boot;           /* bootstrap replicates, 0 none */
    enum sf_fit_boot_unit boot_unit;
    uint64_t seed;
    int sigma_bootstrap; /* sigma from the bootstrap's sd */
    char **inputs;       /* tables ("-": stdin); none: stdin */
    int n_inputs;
    int argc;            /* the command line for the law's history (argc 0: none) */
    char **argv;
};

/* The tool's defaults: fit 1,2,3,hom, closure objective, error floor 0.05,
 * phi floor 0.002, mu, --use all, shear SNR 1, no bootstrap, seed 1. */
void sf_fit_request_default(struct sf_fit_request *r);

enum sf_fit_exclusion {
    SF_FIT_EX_UNDEFINED = 0, SF_FIT_EX_PHI, SF_FIT_EX_J, SF_FIT_EX_MU, SF_FIT_EX_THETA, SF_FIT_EX_P, SF_FIT_EX_SHEAR,
    SF_FIT_EX_ERROR, SF_FIT_EX_N
};
/* "undefined", "phi_nonpositive", ... (the law's excluded.* keys) */
const char *sf_fit_exclusion_name(enum sf_fit_exclusion x);

/* One input table. */
struct sf_fit_group {
    const char *file;
    struct sf_table t;
    int homogeneous;
    const char *flow;
    double phi_mean, Ly; /* NAN when the header has none */
    size_t n_rows, n_used;
    int c_phi, c_J, c_mu, c_Th, c_phi_err, c_J_err, c_mu_err, c_Th_err, c_P, c_gd, c_gd_err, c_real, c_y;
};

struct sf_fit_blocks {
    struct sf_fit_block *b;
    size_t *row; /* table row of each block (the collected set only) */
    size_t n;
};

/* One relation's (or law's) fit. */
struct sf_fit_fitted {
    int done;
    struct sf_fit_result r;
    struct sf_fit_bootstrap bs;
    int have_bs;
    struct sf_fit_blocks *set; /* the blocks it was fitted to */
};

/* The closure objective's fit. */
struct sf_fit_session_closure {
    int done, have_bs, start_relations; /* start_relations: the relation fits' constants were a start */
    struct sf_fit_closure_result r;
    struct sf_fit_closure_bootstrap bs;
    size_t n_residuals;
};

struct sf_fit_session {
    struct sf_fit_request req; /* as run: weights and floors filled in */
    struct sf_fit_group *groups;
    int n_groups, n_read;
    struct sf_fit_blocks all, rel_set, hom_set; /* every usable block; relations 1-3 (--use); homogeneous */
    size_t excluded[SF_FIT_EX_N];
    int unit;    /* unit weights (asked, or some table has no usable errors) */
    int by_real; /* bootstrap by realization */
    struct sf_fit_fitted fr[SF_FIT_N_RELATIONS];
    struct sf_fit_session_closure cf;
};

/* Run the request: *s holds the groups, blocks and fits (free it with
 * sf_fit_session_free, also after an error); *law (initialised by the
 * caller, e.g. sf_law_paper: the values not fitted) receives the fitted
 * constants, the extras and the history (replaced: the inputs' history
 * lines, then req->argv).
 * SF_ERR_USAGE: --fit of a homogeneous law without a homogeneous table,
 * --bootstrap-unit realization without a 'realization' column; SF_ERR_FORMAT:
 * a table without phi, J, mu or Theta, or with a bad kind; the fits' errors. */
enum sf_err sf_fit_session_run(const struct sf_fit_request *req, struct sf_fit_session *s, struct sf_law *law);

/* The collapse table (man sf-fit.1: both sides of relations 1-3 per block
 * under law) to path (.h5: HDF5). */
enum sf_err sf_fit_session_write_collapse(const struct sf_fit_session *s, const struct sf_law *law, const char *path);

void sf_fit_session_free(struct sf_fit_session *s);

#endif
