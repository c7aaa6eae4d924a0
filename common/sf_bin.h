/* sf_bin: the measuring stages behind sf-fluct and sf-bin (SPEC §4).
 *
 * Velocity fluctuations (sf_bin_fluct): for every particle
 *   delta_u_i = |u_ix - u†(y_i)|,  u† = mean u_x of the particles whose centres
 *   lie in [y_i - eps, y_i + eps] in the same frame (periodic in y; across a
 *   Lees–Edwards boundary the image below carries u_x - shear_rate Ly and the
 *   image above u_x + shear_rate Ly). Sort by y, then a two-pointer window
 *   over the periodic extension with long-double prefix sums: O(N log N).
 *
 * Profiles (struct sf_bin): blocks of width w along y from 0. Every particle
 * is split over the blocks by weights f_ik >= 0 with sum_k f_ik = 1:
 *   centre  f = 1 in the block holding its centre (the paper's; default);
 *   volume  f = the fraction of the sphere's volume inside block k (exact
 *           sphere–slab volume, closed form);
 *   kernel  f ∝ the sphere's volume profile convolved with a smooth kernel
 *           (Lucy quartic or truncated Gaussian of width W), sampled at the
 *           block centres and normalised so that sum_k f_ik = 1.
 * Per frame the weighted block sums (count, particle volume, velocity,
 * stress, delta_u, drag) are added to a run total, to one accumulator per
 * realization (input file) and to a blocking hierarchy (Flyvbjerg–Petersen):
 * per level l, Welford statistics of every column derived from consecutive
 * blocks of 2^l frames, with one pending block per level, so memory grows
 * only with log2(frames). sf_bin_finish forms means, then ratios, and
 * standard errors: between realizations (>= 2 input files), else from the
 * blocking analysis at its plateau (Lee et al. 2011 criterion), or from
 * batch means on request. */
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
enum sf_bin_assign { SF_BIN_ASSIGN_CENTRE = 0, SF_BIN_ASSIGN_VOLUME, SF_BIN_ASSIGN_KERNEL };
enum sf_bin_kernel { SF_BIN_KERNEL_LUCY = 0, SF_BIN_KERNEL_GAUSS };
enum sf_bin_weight { SF_BIN_WEIGHT_NUMBER = 0, SF_BIN_WEIGHT_VOLUME };
enum sf_bin_errors { SF_BIN_ERRORS_AUTO = 0, SF_BIN_ERRORS_REALIZATIONS, SF_BIN_ERRORS_BLOCKING, SF_BIN_ERRORS_BATCH };

struct sf_bin_config {
    double block_width;   /* [a], must divide Ly (ignored when n_blocks > 0) */
    long n_blocks;        /* > 0: that many blocks, width Ly / n_blocks */
    int max_batches;      /* even, >= 4 (default 32) */
    double viscosity;     /* eta for J and Theta (default 1) */
    int drag_small;       /* 1: the smallest radius for every particle (paper text; the drag effect's radius small); 0: own a_i; -1: the scene's */
    const char *scene;    /* scene text giving u_inf(y) for the drag; NULL = none (drag undefined) */
    double centreline;    /* [a] where sigma_xy_drag = 0; NAN = first sign change of du_inf/dy */
    enum sf_bin_assign assign;          /* default centre */
    enum sf_bin_kernel kernel;          /* with assign kernel; default lucy */
    double kernel_width;                /* [a] W, > 0; NAN = the block width */
    enum sf_bin_weight velocity_weight; /* weights of ux, uy, uz, delta_u: f (number) or f V_i (volume) */
    enum sf_bin_errors errors;          /* auto: realizations if >= 2, else blocking */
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
 * X and X_err, then n_eff, tau_int and plateau (per block: the fewest
 * effective samples, the longest autocorrelation time [frames] and whether
 * every series of the block reached a plateau); NAN = undefined. Metadata:
 * the computed keys (kind, flow, phi_mean, box, forcing, realizations,
 * frames, block_width, assign, kernel, error method, n_eff, P_cv,
 * momentum_balance, ...). The caller adds inputs, skip, scene, history. */
enum sf_err sf_bin_finish(struct sf_bin *b, struct sf_table *t);
/* Summary numbers from the last sf_bin_finish (NAN when not defined). */
struct sf_bin_summary {
    double P_mean, P_cv;              /* over non-empty blocks with P defined */
    double momentum_rel_rms;          /* rms(sigma_xy - sigma_xy_drag) / rms(sigma_xy) */
    double phi_roughness;             /* rms_k |phi_{k+1} - 2 phi_k + phi_{k-1}| / 4 (periodic) */
    double centreline;                /* [a] used, or NAN */
    size_t n_blocks, n_empty;
    /* errors: the "series" are the (column, block) pairs with a defined error */
    enum sf_bin_errors errors;        /* the method used (never AUTO) */
    size_t n_series;
    size_t n_no_plateau;              /* blocking series without a plateau (their errors are lower bounds) */
    size_t n_few;                     /* series whose error rests on < SF_BIN_FEW_SAMPLES samples */
    double n_eff_min;                 /* smallest effective sample number over the series */
    double tau_int_max;               /* [frames] largest integrated autocorrelation time (blocking) */
    double t_factor;                  /* 68% Student-t factor for the smallest error dof */
    char first_no_plateau[64];        /* "column in block k" of the first such series, or "" */
};
#define SF_BIN_FEW_SAMPLES 4

/* The blocking analysis of one column of one block after sf_bin_finish. */
struct sf_bin_error_info {
    double error;      /* the reported standard error (NAN: none) */
    double n_eff;      /* effective samples the error rests on */
    double tau_int;    /* [frames] g/2, g = n_frames SE^2 / var(frame values) (blocking) */
    double se_naive;   /* [as the column] level-0 standard error, as if frames were independent */
    int level;         /* chosen level: blocks of 2^level frames (-1: none) */
    size_t n_blocks;   /* blocks at that level */
    int plateau;       /* 1: the blocking criterion was met */
};
/* column: a value column name (e.g. "phi"); block 0 .. n_blocks-1. */
enum sf_err sf_bin_error_info(const struct sf_bin *b, const char *column, size_t block, struct sf_bin_error_info *out);
void sf_bin_summary(const struct sf_bin *b, struct sf_bin_summary *s);
void sf_bin_free(struct sf_bin *b);

/* The pieces of the volume and kernel assignments, for tests.
 * Fraction of the volume of a sphere of radius a between the planes at
 * heights lo <= hi relative to its centre (clipped to [-a, a]). */
double sf_bin_slab_fraction(double a, double lo, double hi);
/* [1/a] The sphere's normalised volume profile (3/(4a^3))(a^2 - s^2) on |s| < a
 * convolved with the kernel of width W, at distance d from the centre. */
double sf_bin_kernel_profile(enum sf_bin_kernel k, double W, double a, double d);
/* [a] The kernel's half-support: Lucy c = W sqrt(7/8); Gaussian 3 sigma, truncated there,
 * sigma = W/sqrt(12 (1 - 6 phi(3)/erf(3/sqrt 2))) = 0.2926 W. Both have the variance W^2/12
 * of a block of width W. */
double sf_bin_kernel_support(enum sf_bin_kernel k, double W);

#endif
