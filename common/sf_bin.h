/* sf_bin: the measuring stages behind sf-fluct and sf-bin (SPEC §4).
 *
 * Velocity fluctuations (sf_bin_fluct): for every particle
 *   delta_u_i = |u_ix - u†(y_i)|,  u† = mean u_x of the particles whose centres
 *   lie in [y_i - eps, y_i + eps] in the same frame (periodic in y; across a
 *   Lees–Edwards boundary the image below carries u_x - shear_rate Ly and the
 *   image above u_x + shear_rate Ly). Sort by y, then a two-pointer window
 *   over the periodic extension with long-double prefix sums: O(N log N).
 *
 * Profiles (struct sf_bin): blocks of width w along y from 0; per frame the
 * additive block sums (count, particle volume, velocity, stress, delta_u,
 * drag) are added to a run total, to one accumulator per realization (input
 * file) and to a set of batch accumulators (batch means over the correlated
 * time series, at most max_batches batches: when they are full, neighbours
 * are merged and the batch length doubles, so memory stays flat in the
 * number of frames). sf_bin_finish forms means, then ratios, and standard
 * errors (between realizations when there are >= 2, else between complete
 * batches). */
#ifndef SF_BIN_H
#define SF_BIN_H

#include <stddef.h>
#include <stdint.h>
#include "sf_err.h"
#include "sf_frame.h"
#include "sf_table.h"

/* ---- fluctuations ---- */
struct sf_fluct_options {
    double epsilon;      /* [a] half-width of the window, > 0 and < Ly/2 */
    int include_self;    /* 1: paper-literal (i is in its own window) */
    int n_components;    /* 1: x only; 3: x, y, z (LE shift on x only) */
};

/* Adds (or overwrites) the fields delta_u (f64 x n_components [a/time]) and
 * window_count (i32: particles averaged into u†; 0 when the window holds no
 * other particle and self is excluded — delta_u is then 0 and sf-bin skips
 * that particle), and the metadata sf.fluct.epsilon, sf.fluct.self,
 * sf.fluct.components, sf.fluct.mean_n. *mean_n (may be NULL) receives the
 * mean window count. Needs position and velocity (f64 x3). */
enum sf_err sf_bin_fluct(struct sf_frame *f, const struct sf_fluct_options *opt, double *mean_n);

/* ---- profiles ---- */
#define SF_BIN_MAX_BLOCKS 100000000L /* blocks along y (--blocks has the same bound) */
struct sf_bin_config {
    double block_width;   /* [a], must divide Ly (ignored when n_blocks > 0) */
    long n_blocks;        /* > 0: that many blocks, width Ly / n_blocks */
    int max_batches;      /* even, >= 4 (default 32) */
    double viscosity;     /* eta for J and Theta (default 1) */
    int drag_small;       /* 1: drag radius a = 1 for every particle (paper text); 0: own a_i */
    const char *scene;    /* scene text giving u_inf(y) for the drag; NULL = none (drag undefined) */
    double centreline;    /* [a] where sigma_xy_drag = 0; NAN = first sign change of du_inf/dy */
};

void sf_bin_config_defaults(struct sf_bin_config *c);

struct sf_bin;
enum sf_err sf_bin_create(struct sf_bin **b, const struct sf_bin_config *c);
/* Add a frame of realization r (0, 1, ... in order; a new r starts a new
 * realization). The first frame fixes the box, the blocks and which optional
 * fields (stress, delta_u) are used; later frames must agree. `what` names
 * the frame in messages. */
enum sf_err sf_bin_add(struct sf_bin *b, const struct sf_frame *f, size_t realization, const char *what);
size_t sf_bin_frames(const struct sf_bin *b);

/* The profile table: columns y and, for every quantity X in
 *   N phi phi_mono ux uy uz gamma_dot Pxx Pyy Pzz Pxy Pxz Pyz P sigma_xy mu
 *   mu_inv J Theta delta_u sign drag sigma_xy_drag
 * X and X_err; NAN = undefined. Metadata: the computed keys (kind, flow,
 * phi_mean, box, forcing, realizations, frames, block_width, error method,
 * P_cv, momentum_balance, ...). The caller adds inputs, skip, scene, history. */
enum sf_err sf_bin_finish(struct sf_bin *b, struct sf_table *t);
/* Summary numbers from the last sf_bin_finish (NAN when not defined). */
struct sf_bin_summary {
    double P_mean, P_cv;              /* over non-empty blocks with P defined */
    double momentum_rel_rms;          /* rms(sigma_xy - sigma_xy_drag) / rms(sigma_xy) */
    double centreline;                /* [a] used, or NAN */
    size_t n_blocks, n_empty;
};
void sf_bin_summary(const struct sf_bin *b, struct sf_bin_summary *s);
void sf_bin_free(struct sf_bin *b);

/* Append a "key value" metadata line to a table (value copied). */
enum sf_err sf_bin_table_meta(struct sf_table *t, const char *key, const char *value);

#endif
