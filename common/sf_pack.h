/* sf_pack: dense random packings of bidisperse spheres in a periodic box.
 *
 * Radii a = 1 (species 0) and ratio*a (species 1). Protocol:
 *   1. random positions (GSL mt19937, seeded) in the final box, radii scaled
 *      down so that the volume fraction is phi_start;
 *   2. the radii grow in equal steps of at most growth_step in phi up to the
 *      target; after each step the harmonic overlap energy
 *      U = sum_pairs delta^2 / 2, delta = a_i + a_j - |r_ij| > 0, is minimised
 *      with FIRE 2.0 over a cell list until the largest overlap is below
 *      max_overlap.
 * Deterministic: the force on each particle is summed by that particle in a
 * fixed order (the OpenMP loop has no reductions), and every global sum is
 * serial, so equal seeds give identical positions for any thread count. */
#ifndef SF_PACK_H
#define SF_PACK_H

#include <stddef.h>
#include <stdint.h>
#include "sf_err.h"
#include "sf_frame.h"

struct sf_pack_params {
    double box[3];          /* [a] edges Lx Ly Lz */
    double ratio;           /* large/small radius, >= 1 */
    double large_fraction;  /* number fraction of large spheres, [0, 1] */
    double phi;             /* target volume fraction */
    double phi_start;       /* volume fraction of the random start */
    double growth_step;     /* increase of phi per growth stage */
    double max_overlap;     /* [a] tolerance on the largest pair overlap */
    long max_steps;         /* FIRE iterations allowed per stage */
    uint64_t seed;
};

/* Defaults: box 20,50,20; ratio 1.4; large_fraction 0.5; phi 0.60;
 * phi_start 0.30; growth_step 0.01; max_overlap 0.01; max_steps 100000;
 * seed 1. */
void sf_pack_defaults(struct sf_pack_params *p);

/* Mean particle volume [a^3] for a number fraction f of radius-r spheres. */
double sf_pack_mean_volume(double ratio, double large_fraction);
/* Number of large spheres among n: round(large_fraction * n). */
size_t sf_pack_n_large(size_t n, double large_fraction);
/* Volume fraction of n spheres (n_large of them large) in volume V. */
double sf_pack_phi(size_t n, size_t n_large, double ratio, double volume);
/* The particle count N (within 3 of phi*V/mean volume) and the number of
 * large ones (floor or ceil of large_fraction*N) whose exact phi is nearest
 * the target (ties: the smaller N, then fewer large). */
size_t sf_pack_count_for_phi(double phi, const double box[3], double ratio, double large_fraction, size_t *n_large);

/* Progress: called every few hundred iterations; a nonzero return stops the
 * packing with SF_ERR_INTERRUPTED. */
struct sf_pack_status {
    int stage, n_stages;
    double phi;          /* of the current stage */
    long step;           /* within the stage */
    long total_steps;
    double max_overlap;  /* [a] current */
};
typedef int (*sf_pack_progress_fn)(void *ctx, const struct sf_pack_status *status);

struct sf_pack_result {
    double phi;          /* achieved, exact from the radii */
    double max_overlap;  /* [a] largest overlap at the end */
    long total_steps;    /* FIRE iterations over all stages */
    int n_stages;
    size_t n_large;      /* sf_pack_frame: large spheres; sf_pack_positions: radii != radius[0] */
};

/* Pack n spheres with the given radii [a] (length n) into p->box: writes
 * position (3n, wrapped into [0, L)). p->phi is ignored: the target is the
 * volume fraction of the given radii. Errors: SF_ERR_USAGE for a box too
 * small for the minimum image or phi >= 0.74; SF_ERR_NUMERIC when a stage
 * does not relax within max_steps (jammed); SF_ERR_INTERRUPTED. */
enum sf_err sf_pack_positions(const struct sf_pack_params *p, size_t n, const double *radius,
                              double *position, sf_pack_progress_fn progress, void *ctx,
                              struct sf_pack_result *result);

/* Fill a frame: n particles (0: n and n_large from sf_pack_count_for_phi;
 * otherwise n_large = sf_pack_n_large(n, ...)), the
 * standard fields (id, species 0 small first then 1 large, radius, position,
 * velocity zero), box, periodic boundary; then pack. */
enum sf_err sf_pack_frame(const struct sf_pack_params *p, size_t n, struct sf_frame *f,
                          sf_pack_progress_fn progress, void *ctx, struct sf_pack_result *result);

/* Largest overlap a_i + a_j - |r_ij| over all pairs (0 if none), by cell
 * list, periodic minimum image. */
double sf_pack_max_overlap(size_t n, const double *radius, const double *position, const double box[3]);

#endif
