/* sf_neighbor: cell lists and full Verlet neighbour lists in a periodic box,
 * optionally with Lees–Edwards images (simple shear, SPEC §3.1).
 *
 * The list of particle i holds every j != i with |r_ij| < a_i + a_j + extra,
 * where extra = interaction range + skin, sorted by j, so that force sums are
 * done in a fixed order whatever the thread count. The box must be larger
 * than twice the largest list distance in every direction (one image only). */
#ifndef SF_NEIGHBOR_H
#define SF_NEIGHBOR_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include "sf_err.h"

#ifndef SF_OMP_MIN
#define SF_OMP_MIN 256 /* see sf_engine.h */
#endif

struct sf_neighbor {
    size_t n;
    size_t *start;     /* n + 1: list of i is list[start[i] .. start[i+1]) */
    int32_t *list;
    size_t capacity;
    /* cell scratch */
    size_t n_cells_alloc;
    size_t *cell_start;  /* n_cells + 1 */
    int32_t *cell_particles;
    int32_t *particle_cell;
    size_t *count;
};

enum sf_err sf_neighbor_create(struct sf_neighbor **nl, size_t n);
void sf_neighbor_free(struct sf_neighbor *nl);
/* Build the lists. le = 1 for Lees–Edwards images with x-offset `offset`. */
enum sf_err sf_neighbor_build(struct sf_neighbor *nl, const double *x, const double *radius, const double box[3],
                              int le, double offset, double extra);

/* Minimum-image separation d = r_i - r_j (Lees–Edwards aware: j's image in
 * y-direction k is shifted by k*offset in x when le). Returns the y image k.
 * Bitwise antisymmetric: swapping i and j negates d and k exactly. */
static inline int sf_neighbor_separation(const double *xi, const double *xj, const double box[3],
                                         const double inv_box[3], int le, double offset, double d[3])
{
    /* rint(t) is 0 for |t| <= 0.5 (ties to even): the shift is skipped then,
     * which is the common case for wrapped positions (same result) */
    double dy = xi[1] - xj[1];
    double ty = dy * inv_box[1], ky = 0;
    if (fabs(ty) > 0.5) {
        ky = rint(ty);
        dy -= ky * box[1];
    }
    double dx = xi[0] - xj[0];
    if (le && ky != 0) dx -= ky * offset;
    double tx = dx * inv_box[0];
    if (fabs(tx) > 0.5) dx -= box[0] * rint(tx);
    double dz = xi[2] - xj[2];
    double tz = dz * inv_box[2];
    if (fabs(tz) > 0.5) dz -= box[2] * rint(tz);
    d[0] = dx;
    d[1] = dy;
    d[2] = dz;
    return (int)ky;
}

#endif
