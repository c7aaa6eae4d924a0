/* Neighbour and pair lists against brute force: random periodic and
 * Lees–Edwards-shifted configurations (pairs across the y boundary with a
 * non-zero offset), the minimum-image separation, and the engine's active
 * pairs and compute-once mirror after several rebuilds under shear. */
#include "check.h"
#include "engine_util.h"
#include "sf_neighbor.h"

/* Smallest |r_i - r_j - image| over the images (j's image k in y shifted by
 * k*offset in x when le), written out independently of sf_neighbor. */
static double brute_distance(const double *xi, const double *xj, const double box[3], int le, double offset, int *ky_out)
{
    double best = HUGE_VAL;
    for (int ky = -1; ky <= 1; ky++)
        for (int kx = -2; kx <= 2; kx++)
            for (int kz = -1; kz <= 1; kz++) {
                double dx = xi[0] - xj[0] - kx * box[0] - (le ? ky * offset : 0.0);
                double dy = xi[1] - xj[1] - ky * box[1];
                double dz = xi[2] - xj[2] - kz * box[2];
                double r = sqrt(dx * dx + dy * dy + dz * dz);
                if (r < best) {
                    best = r;
                    if (ky_out) *ky_out = ky;
                }
            }
    return best;
}

static void random_config(size_t n, const double box[3], unsigned long long seed, double *x, double *rad)
{
    for (size_t i = 0; i < n; i++) {
        for (int d = 0; d < 3; d++) x[3 * i + d] = urand(&seed) * box[d];
        rad[i] = urand(&seed) < 0.5 ? 1.0 : 1.4;
    }
}

/* sf_neighbor_build lists == brute force; separation antisymmetric and minimal */
static void check_lists(size_t n, const double *x, const double *rad, const double box[3], int le, double offset,
                        double extra)
{
    struct sf_neighbor *nl = NULL;
    CHECK(sf_neighbor_create(&nl, n) == SF_OK);
    if (!nl) return;
    CHECK(sf_neighbor_build(nl, x, rad, box, le, offset, extra) == SF_OK);
    const double inv_box[3] = {1 / box[0], 1 / box[1], 1 / box[2]};
    int list_ok = 1, sep_ok = 1, anti_ok = 1;
    size_t across = 0;
    for (size_t i = 0; i < n; i++) {
        size_t q = nl->start[i];
        for (size_t j = 0; j < n; j++) {
            if (j == i) continue;
            int ky = 0;
            double r = brute_distance(x + 3 * i, x + 3 * j, box, le, offset, &ky);
            double rc = rad[i] + rad[j] + extra;
            int in = q < nl->start[i + 1] && (size_t)nl->list[q] == j;
            if (fabs(r - rc) > 1e-9 && in != (r < rc)) list_ok = 0;
            if (in) q++;
            if (r < rc) {
                double d[3], e[3];
                int k1 = sf_neighbor_separation(x + 3 * i, x + 3 * j, box, inv_box, le, offset, d);
                int k2 = sf_neighbor_separation(x + 3 * j, x + 3 * i, box, inv_box, le, offset, e);
                if (fabs(sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) - r) > 1e-9 || k1 != ky) sep_ok = 0;
                if (k2 != -k1 || e[0] != -d[0] || e[1] != -d[1] || e[2] != -d[2]) anti_ok = 0;
                if (k1 != 0) across++;
            }
        }
        if (q != nl->start[i + 1]) list_ok = 0; /* entries brute force does not know */
        for (size_t u = nl->start[i] + 1; u < nl->start[i + 1]; u++)
            if (nl->list[u] <= nl->list[u - 1]) list_ok = 0; /* increasing j */
    }
    CHECK(list_ok);
    CHECK(sep_ok);
    CHECK(anti_ok);
    CHECK(across > 0); /* the configurations do have pairs across the y boundary */
    sf_neighbor_free(nl);
}

static void test_random_lists(void)
{
    const size_t n = 300;
    const double box[3] = {14, 13, 15};
    double *x = malloc(3 * n * sizeof *x), *rad = malloc(n * sizeof *rad);
    const double offsets[] = {0.0, 3.7, 13.9, 7.0};
    for (unsigned long long seed = 1; seed <= 3; seed++) {
        random_config(n, box, seed, x, rad);
        check_lists(n, x, rad, box, 0, 0.0, 0.25);
        for (size_t k = 0; k < sizeof offsets / sizeof *offsets; k++) check_lists(n, x, rad, box, 1, offsets[k], 0.25);
    }
    /* a small box: fewer than 3 cells along an axis */
    const double small[3] = {7.5, 7.6, 12};
    random_config(60, small, 9, x, rad);
    check_lists(60, x, rad, small, 1, 2.2, 0.1);
    check_lists(60, x, rad, small, 0, 0.0, 0.1);
    free(x);
    free(rad);
}

/* One pair that only touches through the Lees–Edwards image: A near y = 0,
 * B near y = Ly, B's x = A's x + offset (its image below is shifted by -offset). */
static void test_le_pair_across(void)
{
    const double box[3] = {12, 12, 12}, off = 4.25;
    double x[6] = {3.0, 1.0, 6.0, 3.0 + off + 0.5, 12.0 - 1.0, 6.0};
    double rad[2] = {1, 1};
    struct sf_neighbor *nl = NULL;
    CHECK(sf_neighbor_create(&nl, 2) == SF_OK);
    CHECK(sf_neighbor_build(nl, x, rad, box, 1, off, 0.25) == SF_OK);
    CHECK(nl->start[1] == 1 && nl->list[0] == 1 && nl->start[2] == 2 && nl->list[1] == 0);
    const double inv_box[3] = {1 / box[0], 1 / box[1], 1 / box[2]};
    double d[3];
    int k = sf_neighbor_separation(x, x + 3, box, inv_box, 1, off, d);
    CHECK(k == -1);
    CHECK_CLOSE(d[0], -0.5, 0, 1e-12);
    CHECK_CLOSE(d[1], 2.0, 0, 1e-12);
    CHECK_CLOSE(d[2], 0.0, 0, 1e-12);
    /* without the offset they are far apart */
    CHECK(sf_neighbor_build(nl, x, rad, box, 0, 0.0, 0.25) == SF_OK);
    CHECK(nl->start[2] == 0);
    sf_neighbor_free(nl);
}

/* The engine's active pairs (gap < range) equal brute force at every step of a
 * sheared run that rebuilds many times; the mirror index points at the same
 * pair seen from the other side. */
static void test_engine_pairs_rebuilds(void)
{
    const size_t side = 6, n = side * side * side;
    const double spacing = 2.12, L = side * spacing;
    const double box[3] = {L, L, L};
    double *x = malloc(3 * n * sizeof *x), *rad = malloc(n * sizeof *rad), *v = calloc(3 * n, sizeof *v);
    unsigned long long seed = 5;
    for (size_t i = 0; i < n; i++) {
        size_t c[3] = {i % side, (i / side) % side, i / (side * side)};
        for (int d = 0; d < 3; d++) x[3 * i + d] = (c[d] + 0.5) * spacing + 0.04 * (urand(&seed) - 0.5);
        rad[i] = urand(&seed) < 0.5 ? 1.0 : 1.03;
        v[3 * i] = 2.0 * (x[3 * i + 1] - 0.5 * L);
    }
    struct sys s;
    const char *scene = "flow shear\n  shear_rate 2\nintegrator verlet\n  skin 0.02\neffect contact\neffect lubrication\n"
                        "effect lubrication_tangential\neffect drag\n";
    if (sys_open(&s, scene, n, box, rad, x, v, 0, 0)) {
        CHECK(0);
        return;
    }
    struct sf_engine *e = s.e;
    int pairs_ok = 1, mirror_ok = 1;
    size_t n_across = 0;
    for (int step = 0; step < 600; step++) {
        if (step % 30 == 0) {
            for (size_t i = 0; i < n; i++) {
                const struct sf_pair *p = e->pairs + e->pair_start[i];
                int32_t q = 0;
                for (size_t j = 0; j < n; j++) {
                    if (j == i) continue;
                    int ky = 0;
                    double r = brute_distance(e->x + 3 * i, e->x + 3 * j, e->box, 1, e->le_offset, &ky);
                    double gap = r - (e->radius[i] + e->radius[j]);
                    int in = q < e->pair_count[i] && (size_t)p[q].j == j;
                    if (fabs(gap - e->range) > 1e-9 && in != (gap < e->range)) pairs_ok = 0;
                    if (in) {
                        if (fabs(p[q].gap - gap) > 1e-9 || p[q].image != ky) pairs_ok = 0;
                        if (ky != 0 && e->le_offset > 0.5 && e->le_offset < L - 0.5) n_across++;
                        if (j < i) {
                            const struct sf_pair *m = e->pairs + e->pair_start[j];
                            size_t k = e->pair_mirror[e->active_start[i] + (size_t)q] - e->active_start[j];
                            if (k >= (size_t)e->pair_count[j] || (size_t)m[k].j != i || m[k].gap != p[q].gap ||
                                m[k].image != -p[q].image || m[k].n[0] != -p[q].n[0])
                                mirror_ok = 0;
                        }
                        q++;
                    }
                }
                if (q != e->pair_count[i]) pairs_ok = 0;
            }
        }
        if (sf_engine_step(e)) {
            fprintf(stderr, "step: %s\n", sf_err_message());
            CHECK(0);
            break;
        }
    }
    CHECK(pairs_ok);
    CHECK(mirror_ok);
    CHECK(e->n_builds >= 4);
    CHECK(n_across > 0);
    sys_close(&s);
    free(x);
    free(rad);
    free(v);
}

int main(void)
{
    test_random_lists();
    test_le_pair_across();
    test_engine_pairs_rebuilds();
    CHECK_DONE();
}
