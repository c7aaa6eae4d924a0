/* sf_engine_core: what effects and integrators call — pair bookkeeping,
 * force evaluation, Lees–Edwards motion, trial moves, the imposed flow at the
 * particles, time scales and the finiteness check. It needs neither the
 * registries nor the life cycle (sf_engine.c), so effects and integrators
 * link against it without a cycle. See sf_engine_impl.h. */
#include "sf_engine_impl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sf_neighbor.h"

double sf_engine_tau_lub(double density, double viscosity, double h_c, double ai, double aj)
{
    return 2.0 / 9.0 * density / viscosity * h_c * ai * aj * (ai + aj) * (ai + aj) / (ai * ai * ai + aj * aj * aj);
}

void sf_engine_timescales(const struct sf_engine *e, struct sf_timescales *t)
{
    const double a = e->a_small;
    t->a = a;
    t->mass = 4.0 / 3.0 * M_PI * e->density * a * a * a;
    t->tau_lub = sf_engine_tau_lub(e->density, e->viscosity, 0.001 * a, a, a);
    t->inertial = HUGE_VAL;
    snprintf(t->inertial_by, sizeof t->inertial_by, "none");
    t->stiffness = 0;
    t->resistance = 0;
    for (size_t k = 0; k < e->n_effects; k++)
        if (e->effects[k].desc->timescale) e->effects[k].desc->timescale(e->effects[k].state, e, t);
}

double sf_engine_u_inf(const struct sf_engine *e, size_t i)
{
    if (e->flow.desc->at_rest) return 0.0;
    if (e->flow_cache && e->flow_cache[3 * i] == e->x[3 * i + 1]) return e->flow_cache[3 * i + 1];
    return sf_flow_velocity(&e->flow, e->x[3 * i + 1]);
}

double sf_engine_omega_inf_z(const struct sf_engine *e, size_t i)
{
    if (e->flow.desc->at_rest) return 0.0;
    if (e->flow_cache && e->rotation && e->flow_cache[3 * i] == e->x[3 * i + 1]) return e->flow_cache[3 * i + 2];
    return -0.5 * sf_flow_gradient(&e->flow, e->x[3 * i + 1]);
}

/* u_inf (and omega_inf_z with rotation) at the current positions, so that the
 * drag, the tangential terms and the skin bookkeeping evaluate sin/cos (or a
 * table lookup) once per particle and position. Same values as uncached. */
static void update_flow_cache_ws(struct sf_engine *e)
{
    double *c = e->flow_cache;
    if (!c) return;
    const size_t n = e->n;
    const int rot = e->rotation;
#pragma omp for schedule(static)
    for (size_t i = 0; i < n; i++) {
        double y = e->x[3 * i + 1];
        c[3 * i + 1] = sf_flow_velocity(&e->flow, y);
        c[3 * i + 2] = rot ? -0.5 * sf_flow_gradient(&e->flow, y) : 0.0;
        c[3 * i] = y;
    }
}

static void update_flow_cache(struct sf_engine *e)
{
    SF_OMP_REGION(sf_omp_team(e->n), update_flow_cache_ws(e));
}

static int need_rebuild(const struct sf_engine *e)
{
    if (e->n_builds == 0 || e->pairs_invalid) return 1;
    double m2 = 0;
    const size_t n3 = 3 * e->n;
    for (size_t i = 0; i < n3; i += 3) {
        double d2 = e->disp[i] * e->disp[i] + e->disp[i + 1] * e->disp[i + 1] + e->disp[i + 2] * e->disp[i + 2];
        if (d2 > m2) m2 = d2;
    }
    /* relative displacement of two neighbours: non-affine parts plus the
     * affine shear across the list distance */
    double rlist = 0;
    for (size_t i = 0; i < e->n; i++)
        if (2 * e->radius[i] + e->range + e->skin > rlist) rlist = 2 * e->radius[i] + e->range + e->skin;
    double affine = sf_flow_max_gradient(&e->flow) * rlist * e->time_since_build;
    return 2 * sqrt(m2) + affine > e->skin;
}

/* Active indices (prefix sums of pair_count) and, for every entry with j < i,
 * the active index of the same pair seen from j: pair effects compute each
 * pair once (from the side with j > i) into e->pair_work and each particle
 * then sums its entries in list order, the other side's negated — bitwise
 * what computing it again from that side gives (F_ji = -F_ij exactly). */
static enum sf_err update_mirror(struct sf_engine *e)
{
    const size_t n = e->n;
    size_t *as = e->active_start;
    as[0] = 0;
    for (size_t i = 0; i < n; i++) as[i + 1] = as[i] + (size_t)e->pair_count[i];
    size_t total = as[n];
    if (total > e->active_capacity || !e->pair_mirror) {
        size_t cap = total + total / 4 + 16;
        size_t *m = realloc(e->pair_mirror, cap * sizeof *m);
        if (m) e->pair_mirror = m;
        double *w = m ? realloc(e->pair_work, cap * SF_PAIR_WORK * sizeof *w) : NULL;
        if (!w) return sf_err_set(SF_ERR_NOMEM, "out of memory (pair scratch of %zu entries)", cap);
        e->pair_work = w;
        e->active_capacity = cap;
    }
    /* The entries of j with index > j are the i > j whose lists hold j, in
     * increasing i: walking i upwards, (i, j) is the next of them
     * (e->pair_cursor[j] starts at j's count of entries below j). */
    int32_t *cursor = e->pair_cursor;
    for (size_t i = 0; i < n; i++) {
        const struct sf_pair *p = e->pairs + e->pair_start[i];
        const int32_t m = e->pair_count[i];
        for (int32_t q = 0; q < m && (size_t)p[q].j < i; q++) {
            const size_t j = (size_t)p[q].j;
            const int32_t u = cursor[j]++;
            if (u >= e->pair_count[j] || (size_t)e->pairs[e->pair_start[j] + (size_t)u].j != i)
                return sf_err_set(SF_ERR_NUMERIC, "step %lld: internal error: the pair list is not symmetric",
                                  (long long)e->step);
            e->pair_mirror[as[i] + (size_t)q] = as[j] + (size_t)u;
        }
    }
    return SF_OK;
}

/* The active pairs of the list (gap < range) with their normals and gaps,
 * and the largest overlap into e->max_overlap (0 before the call). Orphaned:
 * see SF_OMP_REGION; the maximum does not depend on the order it is taken in. */
static void active_pairs_ws(struct sf_engine *e)
{
    const struct sf_neighbor *nl = e->neighbor;
    const double inv_box[3] = {1.0 / e->box[0], 1.0 / e->box[1], 1.0 / e->box[2]};
    const double box[3] = {e->box[0], e->box[1], e->box[2]};
    const double range = e->range, r_min = 1e-12 * e->a_small, off = e->le_offset;
    const int le = e->lees_edwards;
    /* locals, so that the stores into the pair list do not force reloads */
    const double *restrict x = e->x, *restrict rad = e->radius;
    const size_t *restrict start = nl->start;
    const int32_t *restrict list = nl->list;
    struct sf_pair *restrict pairs = e->pairs;
    int32_t *restrict count = e->pair_count, *restrict cursor = e->pair_cursor;
    double max_overlap = 0;
    const size_t n = e->n;
#pragma omp for schedule(static) nowait
    for (size_t i = 0; i < n; i++) {
        struct sf_pair *p = pairs + start[i];
        int32_t m = 0, lower = 0;
        const double ai = rad[i];
        const double *xi = x + 3 * i;
        for (size_t q = start[i]; q < start[i + 1]; q++) {
            size_t j = (size_t)list[q];
            double d[3];
            int img = sf_neighbor_separation(xi, x + 3 * j, box, inv_box, le, off, d);
            double contact = ai + rad[j];
            double rc = contact + range;
            double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if (!(r2 < rc * rc)) continue;
            double r = sqrt(r2);
            struct sf_pair *pp = &p[m++];
            pp->j = (int32_t)j;
            pp->image = img;
            if (r < r_min) {
                /* coincident centres (SPEC §7): an arbitrary but antisymmetric normal */
                double sg = i < j ? 1.0 : -1.0;
                pp->n[0] = sg;
                pp->n[1] = 0;
                pp->n[2] = 0;
                r = r_min;
            } else {
                double inv = 1.0 / r;
                pp->n[0] = d[0] * inv;
                pp->n[1] = d[1] * inv;
                pp->n[2] = d[2] * inv;
            }
            if (j < i) lower = m;
            pp->r = r;
            pp->gap = r - contact;
            if (-pp->gap > max_overlap) max_overlap = -pp->gap;
        }
        count[i] = m;
        cursor[i] = lower;
    }
#pragma omp critical(sf_max_overlap)
    if (max_overlap > e->max_overlap) e->max_overlap = max_overlap;
#pragma omp barrier
}

enum sf_err sf_engine_update_pairs(struct sf_engine *e)
{
    e->max_overlap = 0;
    update_flow_cache(e);
    if (!e->has_pair_effects) return SF_OK;
    if (need_rebuild(e)) {
        enum sf_err err = sf_neighbor_build(e->neighbor, e->x, e->radius, e->box, e->lees_edwards, e->le_offset,
                                            e->range + e->skin);
        if (err) return err;
        memset(e->disp, 0, 3 * e->n * sizeof *e->disp);
        e->pairs_invalid = 0;
        e->time_since_build = 0;
        e->n_builds++;
        size_t total = e->neighbor->start[e->n];
        if (total > e->pair_capacity || !e->pairs) {
            size_t cap = e->neighbor->capacity;
            struct sf_pair *p = realloc(e->pairs, (cap ? cap : 1) * sizeof *p);
            if (!p) return sf_err_set(SF_ERR_NOMEM, "out of memory (pair list of %zu entries)", cap);
            e->pairs = p;
            e->pair_capacity = cap;
        }
        memcpy(e->pair_start, e->neighbor->start, (e->n + 1) * sizeof *e->pair_start);
    }
    SF_OMP_REGION(sf_omp_team(e->n), active_pairs_ws(e));
    return e->pair_once ? update_mirror(e) : SF_OK;
}

void sf_engine_eval(const struct sf_engine *e, int classes, const double *v, const double *omega, int affine,
                    double *f, double *t, double *stress)
{
    const size_t n = e->n;
    memset(f, 0, 3 * n * sizeof *f);
    if (t) memset(t, 0, 3 * n * sizeof *t);
    if (stress) memset(stress, 0, 9 * n * sizeof *stress);
    struct sf_eval ev = {v, omega, affine, f, t, stress};
    for (size_t k = 0; k < e->n_effects; k++)
        if (e->effects[k].desc->classes & classes) e->effects[k].desc->compute(e->effects[k].state, e, &ev);
}

void sf_engine_forces(struct sf_engine *e)
{
    sf_engine_eval(e, SF_EFFECT_ALL, e->v, e->omega, 1, e->force, e->torque, e->want_stress ? e->stress : NULL);
    if (e->external_force)
        for (size_t k = 0; k < 3 * e->n; k++) e->force[k] += e->external_force[k];
}

/* the loop of sf_engine_advance (orphaned: see SF_OMP_REGION) */
static void advance_ws(struct sf_engine *e, double dt, double *v)
{
    const size_t n = e->n;
    const double Lx = e->box[0], Ly = e->box[1], Lz = e->box[2];
    const double off = e->le_offset, lev = e->le_velocity;
    const int le = e->lees_edwards, track = e->has_pair_effects;
    double *ev = e->v;
#pragma omp for schedule(static)
    for (size_t i = 0; i < n; i++) {
        double *x = e->x + 3 * i;
        double *vi = v + 3 * i;
        if (track) {
            double u = sf_engine_u_inf(e, i);
            e->disp[3 * i] += dt * (vi[0] - u);
            e->disp[3 * i + 1] += dt * vi[1];
            e->disp[3 * i + 2] += dt * vi[2];
        }
        x[0] += dt * vi[0];
        x[1] += dt * vi[1];
        x[2] += dt * vi[2];
        if (x[1] >= Ly || x[1] < 0) {
            double k = floor(x[1] / Ly);
            x[1] = sf_engine_wrap(x[1] - k * Ly, Ly);
            if (le) {
                x[0] -= k * off;
                vi[0] -= k * lev;
                if (ev != v) ev[3 * i] -= k * lev;
            }
        }
        x[0] = sf_engine_wrap(x[0], Lx);
        x[2] = sf_engine_wrap(x[2], Lz);
    }
}

void sf_engine_advance(struct sf_engine *e, double dt, double *v)
{
    if (e->lees_edwards) e->le_offset = sf_engine_wrap(e->le_offset + e->le_velocity * dt, e->box[0]);
    SF_OMP_REGION(sf_omp_team(e->n), advance_ws(e, dt, v));
    e->time_since_build += dt;
}

/* x * 0 is 0 for finite x and NaN for NaN or Inf; NaN survives the sums. */
static int all_finite(const double *p, size_t n)
{
    double a0 = 0, a1 = 0, a2 = 0, a3 = 0;
    size_t m = 0;
    for (; m + 4 <= n; m += 4) {
        a0 += p[m] * 0.0;
        a1 += p[m + 1] * 0.0;
        a2 += p[m + 2] * 0.0;
        a3 += p[m + 3] * 0.0;
    }
    for (; m < n; m++) a0 += p[m] * 0.0;
    return (a0 + a1) + (a2 + a3) == 0;
}

enum sf_err sf_engine_check_finite(const struct sf_engine *e)
{
    struct { const char *name; const double *p; } q[] = {
        {"position", e->x}, {"velocity", e->v}, {"force", e->force}, {"angular_velocity", e->omega}, {"torque", e->torque},
    };
    for (size_t k = 0; k < sizeof q / sizeof *q; k++) {
        if (!q[k].p) continue;
        const size_t n3 = 3 * e->n;
        if (all_finite(q[k].p, n3)) continue;
        for (size_t m = 0; m < n3; m++)
            if (!isfinite(q[k].p[m]))
                return sf_err_set(SF_ERR_NUMERIC, "step %lld: particle %zu: %s component %zu is %g",
                                  (long long)e->step, m / 3, q[k].name, m % 3, q[k].p[m]);
    }
    return SF_OK;
}

enum sf_err sf_engine_motion_alloc(const struct sf_engine *e, struct sf_engine_motion *m)
{
    memset(m, 0, sizeof *m);
    m->x = calloc(3 * e->n, sizeof *m->x);
    m->disp = calloc(3 * e->n, sizeof *m->disp);
    if (!m->x || !m->disp) {
        sf_engine_motion_free(m);
        return sf_err_set(SF_ERR_NOMEM, "out of memory for a trial move of %zu particles", e->n);
    }
    return SF_OK;
}

void sf_engine_motion_free(struct sf_engine_motion *m)
{
    free(m->x);
    free(m->disp);
    m->x = m->disp = NULL;
}

void sf_engine_save_motion(const struct sf_engine *e, struct sf_engine_motion *m)
{
    const size_t n3 = 3 * e->n;
    memcpy(m->x, e->x, n3 * sizeof *e->x);
    memcpy(m->disp, e->disp, n3 * sizeof *e->disp);
    m->le_offset = e->le_offset;
    m->time_since_build = e->time_since_build;
    m->n_builds = e->n_builds;
}

void sf_engine_restore_motion(struct sf_engine *e, const struct sf_engine_motion *m)
{
    const size_t n3 = 3 * e->n;
    memcpy(e->x, m->x, n3 * sizeof *e->x);
    e->le_offset = m->le_offset;
    if (e->n_builds == m->n_builds) {
        memcpy(e->disp, m->disp, n3 * sizeof *e->disp);
        e->time_since_build = m->time_since_build;
    } else {
        /* the list was rebuilt at the trial positions: rebuild at these */
        sf_engine_invalidate_pairs(e);
    }
}

void sf_engine_invalidate_pairs(struct sf_engine *e) { e->pairs_invalid = 1; }

/* ---- the particle order ---- */

void sf_engine_scatter(const struct sf_engine *e, const double *src, double *dst, int comps)
{
    const size_t n = e->n, c = (size_t)comps;
    if (!e->order) {
        memcpy(dst, src, n * c * sizeof *dst);
        return;
    }
    for (size_t k = 0; k < n; k++) memcpy(dst + c * (size_t)e->order[k], src + c * k, c * sizeof *dst);
}

void sf_engine_gather(const struct sf_engine *e, const double *src, double *dst, int comps)
{
    const size_t n = e->n, c = (size_t)comps;
    if (!e->order) {
        memcpy(dst, src, n * c * sizeof *dst);
        return;
    }
    for (size_t k = 0; k < n; k++) memcpy(dst + c * k, src + c * (size_t)e->order[k], c * sizeof *dst);
}

void sf_engine_permute(const struct sf_engine *e, const int32_t *from, double *a, int comps, double *scratch)
{
    if (!a) return;
    const size_t n = e->n, c = (size_t)comps;
    for (size_t k = 0; k < n; k++) memcpy(scratch + c * k, a + c * (size_t)from[k], c * sizeof *a);
    memcpy(a, scratch, n * c * sizeof *a);
}

void sf_engine_permute_particles(struct sf_engine *e, const int32_t *from, double *scratch)
{
    double *one[] = {e->radius, e->mass, e->inv_mass, e->inv_inertia};
    double *three[] = {e->x, e->v, e->omega, e->force, e->torque, e->disp, e->external_force, e->flow_cache};
    for (size_t a = 0; a < sizeof one / sizeof *one; a++) sf_engine_permute(e, from, one[a], 1, scratch);
    for (size_t a = 0; a < sizeof three / sizeof *three; a++) sf_engine_permute(e, from, three[a], 3, scratch);
    sf_engine_permute(e, from, e->stress, 9, scratch);
}

/* The bits of v (10 used) spread to every third bit. */
static uint64_t spread3(uint64_t v)
{
    v &= 0x3ff;
    v = (v | v << 16) & 0x30000ffULL;
    v = (v | v << 8) & 0x300f00fULL;
    v = (v | v << 4) & 0x30c30c3ULL;
    v = (v | v << 2) & 0x9249249ULL;
    return v;
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return (x > y) - (x < y);
}

/* Cells of the neighbour list's size (largest diameter + range + skin, at
 * most 1024 a side), visited in Morton (Z) order, the particles of a cell in
 * their current order: a particle's neighbours are then mostly a few cache
 * lines away, and the cells of a 3 x 3 x 3 block close together. */
enum sf_err sf_engine_sort(struct sf_engine *e)
{
    const size_t n = e->n;
    if (n < 2) return SF_OK;
    uint64_t *key = malloc(n * sizeof *key);
    int32_t *from = malloc(n * sizeof *from);
    double *scratch = malloc(9 * n * sizeof *scratch);
    if (!e->order) {
        e->order = malloc(n * sizeof *e->order);
        if (e->order)
            for (size_t i = 0; i < n; i++) e->order[i] = (int32_t)i;
    }
    if (!key || !from || !scratch || !e->order) {
        free(key);
        free(from);
        free(scratch);
        return sf_err_set(SF_ERR_NOMEM, "out of memory (particle order of %zu particles)", n);
    }
    double amax = 0;
    for (size_t i = 0; i < n; i++)
        if (e->radius[i] > amax) amax = e->radius[i];
    const double side = 2 * amax + e->range + e->skin;
    double scale[3];
    int nc[3];
    for (int d = 0; d < 3; d++) {
        double c = floor(e->box[d] / side);
        nc[d] = c < 1 ? 1 : c > 1024 ? 1024 : (int)c;
        scale[d] = nc[d] / e->box[d];
    }
    for (size_t i = 0; i < n; i++) {
        uint64_t c[3];
        for (int d = 0; d < 3; d++) {
            double f = floor(e->x[3 * i + (size_t)d] * scale[d]);
            c[d] = f < 0 ? 0 : f >= nc[d] ? (uint64_t)(nc[d] - 1) : (uint64_t)f;
        }
        key[i] = (spread3(c[0]) | spread3(c[1]) << 1 | spread3(c[2]) << 2) << 32 | (uint64_t)i;
    }
    qsort(key, n, sizeof *key, cmp_u64);
    int moved = 0;
    for (size_t k = 0; k < n; k++) {
        from[k] = (int32_t)(key[k] & 0xffffffffu);
        if ((size_t)from[k] != k) moved = 1;
    }
    free(key);
    enum sf_err err = SF_OK;
    if (moved) {
        sf_engine_permute_particles(e, from, scratch); /* the pair arrays are rebuilt */
        int32_t *o = (int32_t *)scratch;
        for (size_t k = 0; k < n; k++) o[k] = e->order[from[k]];
        memcpy(e->order, o, n * sizeof *o);
        if (e->integrator && e->integrator->permute) err = e->integrator->permute(e, from, scratch);
        sf_engine_invalidate_pairs(e);
    }
    e->n_sorts++;
    e->sort_step = e->step;
    free(from);
    free(scratch);
    return err;
}

const struct sf_meta_desc sf_engine_meta[SF_ENGINE_META_COUNT] = {
    {"sf.run.integrator", SF_META_TEXT, "", NULL, "the integrator"},
    {"sf.run.dt", SF_META_NUMBER, "time", NULL, "timestep (adaptive: the next step's)"},
    {"sf.run.tau_lub", SF_META_NUMBER, "time", NULL, "small-small lubrication relaxation time"},
    {"sf.run.dt_over_tau_lub", SF_META_NUMBER, "", NULL, "dt / tau_lub"},
    {"sf.run.dt_limit", SF_META_NUMBER, "time", "none", "the stability limit dt was checked against"},
    {"sf.run.dt_limit_by", SF_META_TEXT, "", NULL, "what sets dt_limit"},
    {"sf.run.origin_step", SF_META_INTEGER, "", NULL, "step of the run's time origin"},
    {"sf.run.origin_time", SF_META_NUMBER, "time", NULL, "time at origin_step: time = origin_time + (step - origin_step) dt"},
    {"sf.run.threads", SF_META_INTEGER, "", NULL, "OpenMP threads"},
    {"sf.run.skin", SF_META_NUMBER, "a", NULL, "neighbour-list skin"},
    {"sf.run.a_small", SF_META_NUMBER, "a", NULL, "smallest radius"},
    {"sf.run.rotation", SF_META_CHOICE, "", "on|off", "angular velocities carried"},
    {"sf.run.max_overlap", SF_META_NUMBER, "a", NULL, "largest overlap at the last pair update"},
    {"sf.run.sort_every", SF_META_INTEGER, "", NULL, "steps between spatial reorderings of the particles (0: never)"},
};

enum sf_err sf_engine_read_origin(struct sf_engine *e, const struct sf_frame *frame)
{
    const struct sf_meta_desc *ds = &sf_engine_meta[SF_ENGINE_META_ORIGIN_STEP];
    const struct sf_meta_desc *dt = &sf_engine_meta[SF_ENGINE_META_ORIGIN_TIME];
    if (!sf_frame_meta_get(frame, ds->key) || !sf_frame_meta_get(frame, dt->key)) return SF_EOF;
    long long os;
    double ot;
    enum sf_err err;
    if ((err = sf_meta_get_integer(frame, ds, INT64_MIN, INT64_MAX, &os)) || (err = sf_meta_get_number(frame, dt, &ot)))
        return err;
    e->origin_step = os;
    e->origin_time = ot;
    return SF_OK;
}
