/* sf_compare: a predicted profile against a measured one, on the measured
 * profile's own blocks.
 *
 * The measured profile is an sf-bin table (or an sf-predict table): its header
 * gives Ly, the mean phi, the block width and centring, the forcing (the scene
 * an sf-bin table carries, or an sf-predict table's "forcing" key) and the drag
 * radius, so a prediction can be made for exactly that case and a mismatch
 * refused. The prediction (on blocks of width dy dividing the profile's width
 * W) is coarse-grained the way sf-bin coarse-grains particles: block means of
 * phi, sigma_xy/P (mu = |mean|), Theta and u, and J = |u_{j+1} - u_{j-1}|/(2W)
 * from the block-mean velocity (sf-bin's central difference). */
#ifndef SF_COMPARE_H
#define SF_COMPARE_H

#include "sf_err.h"
#include "sf_flow.h"
#include "sf_table.h"

struct sf_profile {
    struct sf_table t;
    const char *path;
    double Ly, phibar, width;        /* [a] */
    int n;                           /* rows = blocks */
    int have_flow;
    struct sf_flow flow;             /* the forcing shape (rate 1) */
    char forcing[512];               /* as sf-predict names it: sin, sin3, N:A[:P],..., or a table file */
    double amplitude;                /* kappa [a/time], NAN if unknown */
    double drag_factor;              /* <a_drag> a^2 / <a^3> for radii 1, 1.4 in equal numbers; NAN if unknown */
    const char *drag_name;           /* bidisperse | small-radius | the sf-predict drag text */
    double P_mean;                   /* [eta/time] from an sf-bin header, NAN if unknown */
    double viscosity;                /* [eta] from the header, 1 when it has none */
};

/* Read and check (rows at the block centres (k + 1/2) W, k = 0 .. n-1). */
enum sf_err sf_profile_read(const char *path, struct sf_profile *p);
void sf_profile_free(struct sf_profile *p);

/* The same forcing shape up to a positive factor (sampled at 64 points, 1e-9). */
int sf_flow_same_shape(const struct sf_flow *a, const struct sf_flow *b, double Ly);

/* A prediction over the full period: n blocks of width dy from y = 0, block
 * values phi, tau (signed sigma_xy/P), Theta, u (aP/eta, block centre);
 * optional one-sigma bands (NULL when none) of phi, J, mu, Theta. */
struct sf_prediction_view {
    int n;
    double dy, Lambda;
    const double *phi, *tau, *Theta, *u;
    const double *phi_lo, *phi_hi, *J_lo, *J_hi, *mu_lo, *mu_hi, *Theta_lo, *Theta_hi;
    /* optional: the u profiles (n_samples rows of n) the bands came from; J's
     * band is then the one-sigma quantiles of J measured from each sample's
     * block velocities as the prediction's J is (J_lo, J_hi unused) */
    const double *u_samples;
    int n_samples;
    double band_level;  /* central probability of the bands (0: one sigma) */
    double J_widen;     /* added in quadrature to J's band, in ln J (the model error times its quantile) */
};

enum { SF_COMPARE_PHI = 0, SF_COMPARE_J, SF_COMPARE_MU, SF_COMPARE_THETA, SF_COMPARE_U, SF_COMPARE_NQ };

struct sf_compare_result {
    int n_blocks;
    /* per quantity: blocks with a defined measured value, rms and max of the
     * difference measured - predicted; the normalised rms, rms(difference) /
     * rms(measured); and for J, mu, Theta the rms and max of the pointwise
     * relative error (predicted - measured)/measured over blocks with a
     * measured value > 0 (large where mu -> 0 at a zero-stress plane: the
     * normalised rms is the robust measure). u is compared as u/kappa against
     * u/Lambda (A = 1). */
    long n[SF_COMPARE_NQ];
    double rms[SF_COMPARE_NQ], max[SF_COMPARE_NQ], nrms[SF_COMPARE_NQ], rel_rms[SF_COMPARE_NQ], rel_max[SF_COMPARE_NQ];
    /* log10 J over blocks where both are > 0 */
    long n_logJ;
    double logJ_rms, logJ_max;
    /* bands: fraction of blocks whose measured value lies inside the band, and
     * whose measured value +- its error overlaps the band (NAN without bands) */
    double inside[SF_COMPARE_NQ], overlap[SF_COMPARE_NQ];
    /* pressure: P = eta kappa A/(a Lambda) against the profile's P_mean */
    double P_pred, P_meas;
    /* the coarse-grained prediction, per profile block (n_blocks each) */
    double *phi, *J, *mu, *Theta, *u;       /* u in units of kappa (u/Lambda) */
    double *lo[SF_COMPARE_NQ], *hi[SF_COMPARE_NQ]; /* bands (NULL without) */
};

/* Coarse-grain and compare; r receives allocated arrays (sf_compare_free). */
enum sf_err sf_compare(const struct sf_profile *p, const struct sf_prediction_view *v, struct sf_compare_result *r);
void sf_compare_free(struct sf_compare_result *r);
const char *sf_compare_name(int q); /* phi, J, mu, Theta, u */

/* Widen a band [*lo, *hi] around the nominal x by a discrepancy d (a
 * half-width: z times one sigma), added in quadrature on each side:
 * absolute (log_space 0: phi) or in ln x (log_space 1: J, mu; only when x,
 * lo and hi are positive). A band that is not finite, or d <= 0, is left as
 * it is. sf-predict --model-error and the compared J band use it. */
void sf_compare_widen_band(double x, double d, int log_space, double *lo, double *hi);

#endif
