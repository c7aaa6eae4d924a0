/* sf_pack: random bidisperse packings by radius growth and FIRE relaxation
 * of the harmonic overlap energy (see sf_pack.h). */
#include "sf_pack.h"

#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PHI_MAX 0.74 /* above close packing of equal spheres: certainly impossible */

/* FIRE 2.0 (Guenole et al., Comput. Mater. Sci. 175, 109584, 2020), unit masses, k = 1 */
#define FIRE_DT0 0.05
#define FIRE_DT_MAX 0.25
#define FIRE_DT_MIN 0.001
#define FIRE_N_DELAY 5
#define FIRE_F_INC 1.1
#define FIRE_F_DEC 0.5
#define FIRE_ALPHA0 0.25
#define FIRE_F_ALPHA 0.99
#define PROGRESS_EVERY 10
#define SKIN 0.3 /* [a] neighbour-list reach beyond contact */
#define PARALLEL_MIN 4096 /* particles below which threads cost more than they save */

void sf_pack_defaults(struct sf_pack_params *p)
{
    memset(p, 0, sizeof *p);
    p->box[0] = 20;
    p->box[1] = 50;
    p->box[2] = 20;
    p->ratio = 1.4;
    p->large_fraction = 0.5;
    p->phi = 0.60;
    p->phi_start = 0.30;
    p->growth_step = 0.01;
    p->max_overlap = 0.01;
    p->max_steps = 100000;
    p->seed = 1;
}

double sf_pack_mean_volume(double ratio, double large_fraction)
{
    return 4.0 / 3.0 * M_PI * ((1 - large_fraction) + large_fraction * ratio * ratio * ratio);
}

size_t sf_pack_n_large(size_t n, double large_fraction)
{
    double k = floor(large_fraction * (double)n + 0.5);
    if (k < 0) k = 0;
    if (k > (double)n) k = (double)n;
    return (size_t)k;
}

double sf_pack_phi(size_t n, size_t n_large, double ratio, double volume)
{
    double r3 = ratio * ratio * ratio;
    return 4.0 / 3.0 * M_PI * ((double)(n - n_large) + (double)n_large * r3) / volume;
}

size_t sf_pack_count_for_phi(double phi, const double box[3], double ratio, double large_fraction, size_t *n_large)
{
    double V = box[0] * box[1] * box[2];
    double guess = floor(phi * V / sf_pack_mean_volume(ratio, large_fraction) + 0.5);
    size_t best = 0, best_large = 0;
    double best_err = INFINITY;
    for (double c = guess - 3; c <= guess + 3; c++) {
        if (c < 1) continue;
        size_t n = (size_t)c;
        double fl = floor(large_fraction * c), cl = ceil(large_fraction * c);
        for (double k = fl; k <= cl; k++) {
            size_t m = (size_t)k;
            double err = fabs(sf_pack_phi(n, m, ratio, V) - phi);
            if (err < best_err) { best_err = err; best = n; best_large = m; }
        }
    }
    if (n_large) *n_large = best_large;
    return best;
}

/* ---- cell list ---- */

struct cells {
    int nc[3];          /* cells per axis */
    double width[3];    /* [a] */
    int n_off[3];       /* neighbour offsets per axis (1, 2 or 3, no cell twice) */
    int off[3][3];
    int *head, *next;
    size_t n_cells, cap_cells;
};

static enum sf_err cells_build(struct cells *c, const double box[3], double cutoff, size_t n, const double *x)
{
    size_t total = 1;
    for (int d = 0; d < 3; d++) {
        int k = (int)floor(box[d] / cutoff);
        if (k < 1) k = 1;
        if (k > 1000) k = 1000;
        c->nc[d] = k;
        c->width[d] = box[d] / k;
        if (k == 1) { c->n_off[d] = 1; c->off[d][0] = 0; }
        else if (k == 2) { c->n_off[d] = 2; c->off[d][0] = 0; c->off[d][1] = 1; }
        else { c->n_off[d] = 3; c->off[d][0] = -1; c->off[d][1] = 0; c->off[d][2] = 1; }
        total *= (size_t)k;
    }
    if (total > c->cap_cells) {
        int *h = realloc(c->head, total * sizeof *h);
        if (!h) return sf_err_set(SF_ERR_NOMEM, "out of memory");
        c->head = h;
        c->cap_cells = total;
    }
    c->n_cells = total;
    for (size_t k = 0; k < total; k++) c->head[k] = -1;
    for (size_t i = n; i-- > 0;) {
        int ci[3];
        for (int d = 0; d < 3; d++) {
            ci[d] = (int)(x[3 * i + d] / c->width[d]);
            if (ci[d] < 0) ci[d] = 0;
            if (ci[d] >= c->nc[d]) ci[d] = c->nc[d] - 1;
        }
        size_t k = ((size_t)ci[0] * (size_t)c->nc[1] + (size_t)ci[1]) * (size_t)c->nc[2] + (size_t)ci[2];
        c->next[i] = c->head[k];
        c->head[k] = (int)i;
    }
    return SF_OK;
}

/* The harmonic overlap push of one pair on particle i (minimum image):
 * f += delta n_ij for an overlap delta = sigma - |r_ij| > 0, and the largest
 * delta so far in *worst. Shared by the cell-list and neighbour-list paths. */
static inline void pair_push(const double xi[3], const double xj[3], const double box[3], double sigma,
                             int i_before_j, double f[3], double *worst)
{
    double dr[3], r2 = 0;
    for (int d = 0; d < 3; d++) {
        dr[d] = xi[d] - xj[d];
        dr[d] -= box[d] * rint(dr[d] / box[d]);
        r2 += dr[d] * dr[d];
    }
    if (r2 >= sigma * sigma) return;
    double r = sqrt(r2), delta = sigma - r;
    if (delta > *worst) *worst = delta;
    if (r > 0) {
        for (int d = 0; d < 3; d++) f[d] += delta * dr[d] / r;
    } else {
        f[0] += i_before_j ? delta : -delta; /* coincident: split along x */
    }
}

/* Forces F = -grad U (may be NULL) and the largest overlap, with radii
 * scaled by `scale`. Each particle sums its own force: no reduction, so the
 * result does not depend on the number of threads. */
static double overlap_forces(const struct cells *c, const double box[3], size_t n, const double *radius,
                             double scale, const double *x, double *F, double *ov)
{
    long nn = (long)n;
#pragma omp parallel for schedule(static) if (nn >= PARALLEL_MIN)
    for (long il = 0; il < nn; il++) {
        size_t i = (size_t)il;
        double xi[3] = {x[3 * i], x[3 * i + 1], x[3 * i + 2]};
        int ci[3];
        for (int d = 0; d < 3; d++) {
            ci[d] = (int)(xi[d] / c->width[d]);
            if (ci[d] < 0) ci[d] = 0;
            if (ci[d] >= c->nc[d]) ci[d] = c->nc[d] - 1;
        }
        double f[3] = {0, 0, 0}, worst = 0;
        for (int a = 0; a < c->n_off[0]; a++)
            for (int b = 0; b < c->n_off[1]; b++)
                for (int e = 0; e < c->n_off[2]; e++) {
                    int cx = (ci[0] + c->off[0][a] + c->nc[0]) % c->nc[0];
                    int cy = (ci[1] + c->off[1][b] + c->nc[1]) % c->nc[1];
                    int cz = (ci[2] + c->off[2][e] + c->nc[2]) % c->nc[2];
                    size_t k = ((size_t)cx * (size_t)c->nc[1] + (size_t)cy) * (size_t)c->nc[2] + (size_t)cz;
                    for (int j = c->head[k]; j >= 0; j = c->next[j]) {
                        if ((size_t)j == i) continue;
                        pair_push(xi, x + 3 * (size_t)j, box, scale * (radius[i] + radius[j]), i < (size_t)j, f,
                                  &worst);
                    }
                }
        if (F) {
            F[3 * i] = f[0];
            F[3 * i + 1] = f[1];
            F[3 * i + 2] = f[2];
        }
        ov[i] = worst;
    }
    double worst = 0;
    for (size_t i = 0; i < n; i++)
        if (ov[i] > worst) worst = ov[i];
    return worst;
}

static void wrap(size_t n, const double box[3], double *x)
{
    for (size_t i = 0; i < n; i++)
        for (int d = 0; d < 3; d++) {
            double *v = &x[3 * i + d];
            if (*v >= 0 && *v < box[d]) continue;
            *v -= box[d] * floor(*v / box[d]);
            if (*v >= box[d] || *v < 0) *v = 0;
        }
}

static double max_radius(size_t n, const double *radius)
{
    double m = 0;
    for (size_t i = 0; i < n; i++)
        if (radius[i] > m) m = radius[i];
    return m;
}

double sf_pack_max_overlap(size_t n, const double *radius, const double *position, const double box[3])
{
    if (n < 2) return 0;
    struct cells c = {0};
    double *x = malloc(3 * n * sizeof *x), *ov = malloc(n * sizeof *ov);
    c.next = malloc(n * sizeof *c.next);
    double worst = NAN;
    if (x && ov && c.next) {
        memcpy(x, position, 3 * n * sizeof *x);
        wrap(n, box, x);
        if (!cells_build(&c, box, 2 * max_radius(n, radius), n, x))
            worst = overlap_forces(&c, box, n, radius, 1.0, x, NULL, ov);
    }
    free(x);
    free(ov);
    free(c.next);
    free(c.head);
    return worst;
}

/* ---- Verlet neighbour list (full: each particle lists all its neighbours) ---- */

struct nblist {
    size_t *start;      /* n + 1 offsets into j */
    int *j;
    size_t cap;
    double *x0;         /* positions at the last build */
    double reach;       /* [a] skin beyond contact */
};

static int nb_visit(const struct cells *c, const double box[3], const double *radius, double scale, double reach,
                    const double *x, size_t i, int *out)
{
    int ci[3], count = 0;
    for (int d = 0; d < 3; d++) {
        ci[d] = (int)(x[3 * i + d] / c->width[d]);
        if (ci[d] < 0) ci[d] = 0;
        if (ci[d] >= c->nc[d]) ci[d] = c->nc[d] - 1;
    }
    for (int a = 0; a < c->n_off[0]; a++)
        for (int b = 0; b < c->n_off[1]; b++)
            for (int e = 0; e < c->n_off[2]; e++) {
                int cx = (ci[0] + c->off[0][a] + c->nc[0]) % c->nc[0];
                int cy = (ci[1] + c->off[1][b] + c->nc[1]) % c->nc[1];
                int cz = (ci[2] + c->off[2][e] + c->nc[2]) % c->nc[2];
                size_t k = ((size_t)cx * (size_t)c->nc[1] + (size_t)cy) * (size_t)c->nc[2] + (size_t)cz;
                for (int j = c->head[k]; j >= 0; j = c->next[j]) {
                    if ((size_t)j == i) continue;
                    double r2 = 0;
                    for (int d = 0; d < 3; d++) {
                        double dr = x[3 * i + d] - x[3 * (size_t)j + d];
                        dr -= box[d] * rint(dr / box[d]);
                        r2 += dr * dr;
                    }
                    double lim = scale * (radius[i] + radius[j]) + reach;
                    if (r2 < lim * lim) {
                        if (out) out[count] = j;
                        count++;
                    }
                }
            }
    return count;
}

static enum sf_err nb_build(struct nblist *nb, struct cells *c, const double box[3], size_t n, const double *radius,
                            double scale, const double *x)
{
    enum sf_err e;
    if ((e = cells_build(c, box, 2 * scale * max_radius(n, radius) + nb->reach, n, x))) return e;
    long nn = (long)n;
    /* pass 1: counts (into start[i + 1]); pass 2: fill. Both per particle. */
#pragma omp parallel for schedule(static) if (nn >= PARALLEL_MIN)
    for (long i = 0; i < nn; i++)
        nb->start[i + 1] = (size_t)nb_visit(c, box, radius, scale, nb->reach, x, (size_t)i, NULL);
    nb->start[0] = 0;
    for (size_t i = 0; i < n; i++) nb->start[i + 1] += nb->start[i];
    if (nb->start[n] > nb->cap) {
        size_t cap = nb->start[n] + nb->start[n] / 4 + 16;
        int *j = realloc(nb->j, cap * sizeof *j);
        if (!j) return sf_err_set(SF_ERR_NOMEM, "out of memory");
        nb->j = j;
        nb->cap = cap;
    }
#pragma omp parallel for schedule(static) if (nn >= PARALLEL_MIN)
    for (long i = 0; i < nn; i++) nb_visit(c, box, radius, scale, nb->reach, x, (size_t)i, nb->j + nb->start[i]);
    memcpy(nb->x0, x, 3 * n * sizeof *x);
    return SF_OK;
}

/* Largest displacement since the last build, squared [a^2]. */
static double nb_moved2(const struct nblist *nb, const double box[3], size_t n, const double *x)
{
    double worst = 0;
    for (size_t i = 0; i < n; i++) {
        double r2 = 0;
        for (int d = 0; d < 3; d++) {
            double dr = x[3 * i + d] - nb->x0[3 * i + d];
            dr -= box[d] * rint(dr / box[d]);
            r2 += dr * dr;
        }
        if (r2 > worst) worst = r2;
    }
    return worst;
}

/* Forces F = -grad U and the largest overlap over the neighbour list; each
 * particle sums its own force in list order (no reduction). */
static double nb_forces(const struct nblist *nb, const double box[3], size_t n, const double *radius, double scale,
                        const double *x, double *F, double *ov)
{
    long nn = (long)n;
#pragma omp parallel for schedule(static) if (nn >= PARALLEL_MIN)
    for (long il = 0; il < nn; il++) {
        size_t i = (size_t)il;
        double f[3] = {0, 0, 0}, worst = 0;
        for (size_t k = nb->start[i]; k < nb->start[i + 1]; k++) {
            size_t j = (size_t)nb->j[k];
            pair_push(x + 3 * i, x + 3 * j, box, scale * (radius[i] + radius[j]), i < j, f, &worst);
        }
        F[3 * i] = f[0];
        F[3 * i + 1] = f[1];
        F[3 * i + 2] = f[2];
        ov[i] = worst;
    }
    double worst = 0;
    for (size_t i = 0; i < n; i++)
        if (ov[i] > worst) worst = ov[i];
    return worst;
}

/* Forces, rebuilding the list first when some particle moved by more than
 * half the skin. */
static enum sf_err forces(struct nblist *nb, struct cells *c, const double box[3], size_t n, const double *radius,
                          double scale, const double *x, double *F, double *ov, double *worst)
{
    enum sf_err e;
    double half = 0.5 * nb->reach;
    if (nb_moved2(nb, box, n, x) > half * half && (e = nb_build(nb, c, box, n, radius, scale, x))) return e;
    *worst = nb_forces(nb, box, n, radius, scale, x, F, ov);
    return SF_OK;
}

/* One FIRE 2.0 minimisation at radius scale `scale` until the largest
 * overlap is below tol. */
static enum sf_err relax(const struct sf_pack_params *p, size_t n, const double *radius, double scale,
                         double *x, double *v, double *F, double *ov, struct cells *c, struct nblist *nb,
                         struct sf_pack_status *st, sf_pack_progress_fn progress, void *ctx)
{
    enum sf_err e;
    double worst;
    if ((e = nb_build(nb, c, p->box, n, radius, scale, x))) return e;
    if ((e = forces(nb, c, p->box, n, radius, scale, x, F, ov, &worst))) return e;
    memset(v, 0, 3 * n * sizeof *v);
    double dt = FIRE_DT0, alpha = FIRE_ALPHA0;
    long n_positive = 0;
    st->step = 0;
    st->max_overlap = worst;
    while (worst >= p->max_overlap) {
        if (st->step >= p->max_steps)
            return sf_err_set(SF_ERR_NUMERIC,
                              "no relaxed packing at phi = %.6g after %ld steps (largest overlap %.3g a, wanted < %g a): "
                              "the packing is jammed; lower the volume fraction, raise --max-steps or grow more slowly",
                              st->phi, st->step, worst, p->max_overlap);
        if (progress && st->step % PROGRESS_EVERY == 0 && progress(ctx, st))
            return sf_err_set(SF_ERR_INTERRUPTED, "interrupted");
        double P = 0;
        for (size_t k = 0; k < 3 * n; k++) P += F[k] * v[k];
        if (P > 0) {
            if (++n_positive > FIRE_N_DELAY) {
                dt = fmin(dt * FIRE_F_INC, FIRE_DT_MAX);
                alpha *= FIRE_F_ALPHA;
            }
        } else {
            n_positive = 0;
            dt = fmax(dt * FIRE_F_DEC, FIRE_DT_MIN);
            alpha = FIRE_ALPHA0;
            for (size_t k = 0; k < 3 * n; k++) {
                x[k] -= 0.5 * dt * v[k];
                v[k] = 0;
            }
        }
        double vv = 0, ff = 0;
        for (size_t k = 0; k < 3 * n; k++) {
            v[k] += dt * F[k];
            vv += v[k] * v[k];
            ff += F[k] * F[k];
        }
        double mix = ff > 0 ? alpha * sqrt(vv / ff) : 0;
        for (size_t k = 0; k < 3 * n; k++) {
            v[k] = (1 - alpha) * v[k] + mix * F[k];
            x[k] += dt * v[k];
        }
        wrap(n, p->box, x);
        if ((e = forces(nb, c, p->box, n, radius, scale, x, F, ov, &worst))) return e;
        st->step++;
        st->total_steps++;
        st->max_overlap = worst;
    }
    return SF_OK;
}

enum sf_err sf_pack_positions(const struct sf_pack_params *p, size_t n, const double *radius,
                              double *position, sf_pack_progress_fn progress, void *ctx,
                              struct sf_pack_result *result)
{
    double V = p->box[0] * p->box[1] * p->box[2];
    double vol = 0;
    for (size_t i = 0; i < n; i++) vol += radius[i] * radius[i] * radius[i];
    double phi = 4.0 / 3.0 * M_PI * vol / V;
    if (!(phi < PHI_MAX))
        return sf_err_set(SF_ERR_USAGE, "volume fraction %.6g is not below %g: no packing exists", phi, PHI_MAX);
    double rmax = max_radius(n, radius);
    for (int d = 0; d < 3; d++)
        if (!(p->box[d] >= 4 * rmax))
            return sf_err_set(SF_ERR_USAGE, "box edge %d is %g a, below twice the largest diameter (%g a)", d,
                              p->box[d], 4 * rmax);
    if (!(p->growth_step > 0) || !(p->phi_start > 0) || !(p->max_overlap > 0) || p->max_steps < 1)
        return sf_err_set(SF_ERR_USAGE, "packing parameters must be positive");

    double *v = malloc(3 * n * sizeof *v), *F = malloc(3 * n * sizeof *F), *ov = malloc(n * sizeof *ov);
    struct cells c = {0};
    struct nblist nb = {0};
    nb.reach = SKIN;
    c.next = malloc(n * sizeof *c.next);
    nb.start = malloc((n + 1) * sizeof *nb.start);
    nb.x0 = malloc(3 * n * sizeof *nb.x0);
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    enum sf_err e = SF_OK;
    if (!v || !F || !ov || !c.next || !nb.start || !nb.x0 || !rng) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
    gsl_rng_set(rng, (unsigned long)p->seed);
    for (size_t i = 0; i < n; i++)
        for (int d = 0; d < 3; d++) position[3 * i + d] = p->box[d] * gsl_rng_uniform(rng);
    wrap(n, p->box, position);

    double phi0 = p->phi_start < phi ? p->phi_start : phi;
    int n_stages = 1 + (int)ceil((phi - phi0) / p->growth_step - 1e-9);
    if (n_stages < 1) n_stages = 1;
    struct sf_pack_status st = {0};
    st.n_stages = n_stages;
    for (int s = 0; s < n_stages && n > 0; s++) {
        double phi_s = (s == n_stages - 1) ? phi : phi0 + s * (phi - phi0) / (n_stages - 1);
        double scale = (s == n_stages - 1) ? 1.0 : cbrt(phi_s / phi);
        st.stage = s + 1;
        st.phi = phi_s;
        if ((e = relax(p, n, radius, scale, position, v, F, ov, &c, &nb, &st, progress, ctx))) goto done;
    }
    if (progress) progress(ctx, &st);
    if (result) {
        result->phi = phi;
        result->max_overlap = n > 1 ? st.max_overlap : 0;
        result->total_steps = st.total_steps;
        result->n_stages = n_stages;
        result->n_large = 0;
        for (size_t i = 0; i < n; i++) result->n_large += radius[i] != radius[0];
    }
done:
    gsl_rng_free(rng);
    free(v);
    free(F);
    free(ov);
    free(c.next);
    free(c.head);
    free(nb.start);
    free(nb.j);
    free(nb.x0);
    return e;
}

enum sf_err sf_pack_frame(const struct sf_pack_params *p, size_t n, struct sf_frame *f,
                          sf_pack_progress_fn progress, void *ctx, struct sf_pack_result *result)
{
    size_t n_large;
    if (n == 0)
        n = sf_pack_count_for_phi(p->phi, p->box, p->ratio, p->large_fraction, &n_large);
    else
        n_large = sf_pack_n_large(n, p->large_fraction);
    if (n == 0) return sf_err_set(SF_ERR_USAGE, "no particles fit: volume fraction %g in this box", p->phi);
    enum sf_err e;
    sf_frame_free(f);
    if ((e = sf_frame_add_standard(f))) return e;
    if ((e = sf_frame_resize(f, n))) return e;
    for (int d = 0; d < 3; d++) f->box[d] = p->box[d];
    f->boundary = SF_BOUNDARY_PERIODIC;
    int64_t *id = sf_frame_field(f, SF_FIELD_ID)->data;
    int32_t *species = sf_frame_field(f, SF_FIELD_SPECIES)->data;
    double *radius = sf_frame_f64(f, SF_FIELD_RADIUS, 1);
    double *position = sf_frame_f64(f, SF_FIELD_POSITION, 3);
    for (size_t i = 0; i < n; i++) {
        int large = i >= n - n_large;
        id[i] = (int64_t)i;
        species[i] = large;
        radius[i] = large ? p->ratio : 1.0;
    }
    if ((e = sf_pack_positions(p, n, radius, position, progress, ctx, result))) return e;
    if (result) {
        result->phi = sf_frame_volume_fraction(f);
        result->n_large = n_large;
    }
    return SF_OK;
}
