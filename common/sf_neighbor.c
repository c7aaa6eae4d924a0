#include "sf_neighbor.h"

#include <stdlib.h>
#include <string.h>

enum sf_err sf_neighbor_create(struct sf_neighbor **out, size_t n)
{
    struct sf_neighbor *nl = calloc(1, sizeof *nl);
    if (!nl) return sf_err_set(SF_ERR_NOMEM, "out of memory (neighbour list)");
    nl->n = n;
    nl->start = calloc(n + 1, sizeof *nl->start);
    nl->particle_cell = malloc((n ? n : 1) * sizeof *nl->particle_cell);
    nl->cell_particles = malloc((n ? n : 1) * sizeof *nl->cell_particles);
    nl->count = calloc(n + 1, sizeof *nl->count);
    if (!nl->start || !nl->particle_cell || !nl->cell_particles || !nl->count) {
        sf_neighbor_free(nl);
        return sf_err_set(SF_ERR_NOMEM, "out of memory (neighbour list)");
    }
    *out = nl;
    return SF_OK;
}

void sf_neighbor_free(struct sf_neighbor *nl)
{
    if (!nl) return;
    free(nl->start);
    free(nl->list);
    free(nl->cell_start);
    free(nl->cell_particles);
    free(nl->particle_cell);
    free(nl->count);
    free(nl);
}

/* The cell indices to visit along one axis from cell c: c-1, c, c+1 (periodic)
 * when there are >= 3 cells, otherwise every cell once. */
static int axis_cells(int c, int nc, int *out)
{
    if (nc < 3) {
        for (int k = 0; k < nc; k++) out[k] = k;
        return nc;
    }
    out[0] = (c + nc - 1) % nc;
    out[1] = c;
    out[2] = (c + 1) % nc;
    return 3;
}

static int cmp_i32(const void *a, const void *b)
{
    int32_t x = *(const int32_t *)a, y = *(const int32_t *)b;
    return (x > y) - (x < y);
}

enum sf_err sf_neighbor_build(struct sf_neighbor *nl, const double *x, const double *radius, const double box[3],
                              int le, double offset, double extra)
{
    size_t n = nl->n;
    double amax = 0;
    for (size_t i = 0; i < n; i++)
        if (radius[i] > amax) amax = radius[i];
    double cut = 2 * amax + extra;
    int nc[3];
    double inv_box[3];
    for (int d = 0; d < 3; d++) {
        if (box[d] <= 2 * cut)
            return sf_err_set(SF_ERR_USAGE,
                              "box edge %d is %g, but the neighbour range needs more than 2 x %g (largest diameter + "
                              "interaction range + skin)",
                              d, box[d], cut);
        nc[d] = (int)floor(box[d] / cut);
        if (nc[d] < 1) nc[d] = 1;
        if (nc[d] > 1024) nc[d] = 1024;
        inv_box[d] = 1.0 / box[d];
    }
    size_t n_cells = (size_t)nc[0] * (size_t)nc[1] * (size_t)nc[2];
    if (n_cells + 1 > nl->n_cells_alloc) {
        size_t *cs = realloc(nl->cell_start, (n_cells + 1) * sizeof *cs);
        if (!cs) return sf_err_set(SF_ERR_NOMEM, "out of memory (cell list)");
        nl->cell_start = cs;
        nl->n_cells_alloc = n_cells + 1;
    }
    /* counting sort of particles into cells, in index order */
    memset(nl->cell_start, 0, (n_cells + 1) * sizeof *nl->cell_start);
    for (size_t i = 0; i < n; i++) {
        int c[3];
        for (int d = 0; d < 3; d++) {
            c[d] = (int)floor(x[3 * i + d] * inv_box[d] * nc[d]);
            if (c[d] < 0) c[d] = 0;
            if (c[d] >= nc[d]) c[d] = nc[d] - 1;
        }
        int32_t cell = (int32_t)(((size_t)c[2] * (size_t)nc[1] + (size_t)c[1]) * (size_t)nc[0] + (size_t)c[0]);
        nl->particle_cell[i] = cell;
        nl->cell_start[cell + 1]++;
    }
    for (size_t c = 0; c < n_cells; c++) nl->cell_start[c + 1] += nl->cell_start[c];
    size_t *fill = malloc((n_cells ? n_cells : 1) * sizeof *fill);
    if (!fill) return sf_err_set(SF_ERR_NOMEM, "out of memory (cell list)");
    memcpy(fill, nl->cell_start, n_cells * sizeof *fill);
    for (size_t i = 0; i < n; i++) nl->cell_particles[fill[nl->particle_cell[i]]++] = (int32_t)i;
    free(fill);

    /* two passes: count, then fill (the same loop) */
    for (int pass = 0; pass < 2; pass++) {
#pragma omp parallel for schedule(dynamic, 64) if (n >= SF_OMP_MIN)
        for (size_t i = 0; i < n; i++) {
            int32_t cell = nl->particle_cell[i];
            int cx = cell % nc[0], cy = (cell / nc[0]) % nc[1], cz = cell / (nc[0] * nc[1]);
            int ys[3], zs[3], xs[3];
            int nys = axis_cells(cy, nc[1], ys), nzs = axis_cells(cz, nc[2], zs);
            int nxs = axis_cells(cx, nc[0], xs);
            size_t m = 0, base = pass ? nl->start[i] : 0;
            for (int a = 0; a < nys; a++) {
                int wraps = le && nc[1] >= 3 && ((cy == 0 && ys[a] == nc[1] - 1) || (cy == nc[1] - 1 && ys[a] == 0));
                if (le && nc[1] < 3) wraps = 1;
                int nxl = wraps ? nc[0] : nxs;
                for (int b = 0; b < nzs; b++)
                    for (int c = 0; c < nxl; c++) {
                        size_t cc = ((size_t)zs[b] * (size_t)nc[1] + (size_t)ys[a]) * (size_t)nc[0] + (size_t)(wraps ? c : xs[c]);
                        for (size_t q = nl->cell_start[cc]; q < nl->cell_start[cc + 1]; q++) {
                            size_t j = (size_t)nl->cell_particles[q];
                            if (j == i) continue;
                            double d[3];
                            sf_neighbor_separation(x + 3 * i, x + 3 * j, box, inv_box, le, offset, d);
                            double rc = radius[i] + radius[j] + extra;
                            if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < rc * rc) {
                                if (pass) nl->list[base + m] = (int32_t)j;
                                m++;
                            }
                        }
                    }
            }
            if (pass) qsort(nl->list + base, m, sizeof *nl->list, cmp_i32);
            else nl->count[i] = m;
        }
        if (!pass) {
            nl->start[0] = 0;
            for (size_t i = 0; i < n; i++) nl->start[i + 1] = nl->start[i] + nl->count[i];
            size_t total = nl->start[n];
            if (total > nl->capacity || !nl->list) {
                size_t cap = total + total / 4 + 16;
                int32_t *l = realloc(nl->list, cap * sizeof *l);
                if (!l) return sf_err_set(SF_ERR_NOMEM, "out of memory (neighbour list of %zu entries)", total);
                nl->list = l;
                nl->capacity = cap;
            }
        }
    }
    return SF_OK;
}
