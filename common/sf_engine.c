/* sf_engine: system state, pair bookkeeping, force evaluation, Lees–Edwards
 * motion, checks and frame conversion. See sf_engine.h for the API. */
#include "sf_engine.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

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
static void update_flow_cache(struct sf_engine *e)
{
    double *c = e->flow_cache;
    if (!c) return;
    const size_t n = e->n;
    const int rot = e->rotation;
#pragma omp parallel for schedule(static) if (n >= SF_OMP_MIN)
    for (size_t i = 0; i < n; i++) {
        double y = e->x[3 * i + 1];
        c[3 * i + 1] = sf_flow_velocity(&e->flow, y);
        c[3 * i + 2] = rot ? -0.5 * sf_flow_gradient(&e->flow, y) : 0.0;
        c[3 * i] = y;
    }
}

static void *xcalloc(size_t n, size_t size, int *failed)
{
    void *p = calloc(n ? n : 1, size);
    if (!p) *failed = 1;
    return p;
}

void sf_engine_destroy(struct sf_engine *e)
{
    if (!e) return;
    if (e->integrator && e->integrator->free) e->integrator->free(e);
    for (size_t k = 0; k < e->n_effects; k++)
        if (e->effects[k].desc && e->effects[k].desc->free) e->effects[k].desc->free(e->effects[k].state);
    free(e->effects);
    sf_neighbor_free(e->neighbor);
    sf_flow_free(&e->flow);
    free(e->radius);
    free(e->mass);
    free(e->inv_mass);
    free(e->inv_inertia);
    free(e->x);
    free(e->v);
    free(e->omega);
    free(e->force);
    free(e->torque);
    free(e->stress);
    free(e->pair_start);
    free(e->pair_count);
    free(e->pairs);
    free(e->disp);
    free(e->active_start);
    free(e->pair_mirror);
    free(e->pair_cursor);
    free(e->pair_work);
    free(e->flow_cache);
    free(e);
}

static double wrap(double x, double L)
{
    if (x >= 0 && x < L) return x;
    x = fmod(x, L);
    if (x < 0) x += L;
    if (x >= L) x -= L;
    if (x < 0) x = 0;
    return x;
}

enum sf_err sf_engine_create(struct sf_engine **out, const struct sf_scene *scene, const struct sf_frame *frame,
                             int force_unstable, double dt_override)
{
    *out = NULL;
    size_t n = frame->n_particles;
    const double *rad = sf_frame_f64(frame, SF_FIELD_RADIUS, 1);
    const double *pos = sf_frame_f64(frame, SF_FIELD_POSITION, 3);
    if (!rad || !pos) return sf_err_set(SF_ERR_FORMAT, "the input frame needs the fields radius (f64 x1) and position (f64 x3)");
    if (n == 0) return sf_err_set(SF_ERR_FORMAT, "the input frame has no particles");
    if (n > INT32_MAX) return sf_err_set(SF_ERR_FORMAT, "too many particles (%zu)", n);
    struct sf_engine *e = calloc(1, sizeof *e);
    if (!e) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    enum sf_err err = SF_OK;
    e->n = n;
    e->scene = scene;
    e->force_unstable = force_unstable;
    e->dt_override = dt_override;
#ifdef _OPENMP
    e->threads = omp_get_max_threads();
#else
    e->threads = 1;
#endif
    memcpy(e->box, frame->box, sizeof e->box);
    e->viscosity = sf_scene_number(&scene->globals, "viscosity");
    e->density = sf_scene_number(&scene->globals, "density");
    if ((err = sf_flow_from_scene(&e->flow, scene, e->box[1]))) goto fail;
    if (e->flow.desc->lees_edwards) {
        e->lees_edwards = 1;
        e->shear_rate = e->flow.rate;
        e->le_velocity = e->shear_rate * e->box[1];
        e->le_offset = frame->boundary == SF_BOUNDARY_LEES_EDWARDS ? wrap(frame->le_offset, e->box[0]) : 0.0;
    }
    int failed = 0;
    e->radius = xcalloc(n, sizeof(double), &failed);
    e->mass = xcalloc(n, sizeof(double), &failed);
    e->inv_mass = xcalloc(n, sizeof(double), &failed);
    e->x = xcalloc(3 * n, sizeof(double), &failed);
    e->v = xcalloc(3 * n, sizeof(double), &failed);
    e->force = xcalloc(3 * n, sizeof(double), &failed);
    e->stress = xcalloc(9 * n, sizeof(double), &failed);
    e->disp = xcalloc(3 * n, sizeof(double), &failed);
    e->pair_start = xcalloc(n + 1, sizeof(size_t), &failed);
    e->pair_count = xcalloc(n, sizeof(int32_t), &failed);
    e->active_start = xcalloc(n + 1, sizeof(size_t), &failed);
    e->pair_cursor = xcalloc(n, sizeof(int32_t), &failed);
    if (!e->flow.desc->direct) e->flow_cache = xcalloc(3 * n, sizeof(double), &failed);
    if (failed) { err = sf_err_set(SF_ERR_NOMEM, "out of memory for %zu particles", n); goto fail; }
    e->a_small = HUGE_VAL;
    for (size_t i = 0; i < n; i++) {
        if (!(rad[i] > 0) || !isfinite(rad[i])) {
            err = sf_err_set(SF_ERR_FORMAT, "particle %zu has radius %g, expected a positive number", i, rad[i]);
            goto fail;
        }
        e->radius[i] = rad[i];
        if (rad[i] < e->a_small) e->a_small = rad[i];
        e->mass[i] = 4.0 / 3.0 * M_PI * e->density * rad[i] * rad[i] * rad[i];
        e->inv_mass[i] = 1.0 / e->mass[i];
        for (int d = 0; d < 3; d++) {
            if (!isfinite(pos[3 * i + d])) {
                err = sf_err_set(SF_ERR_FORMAT, "particle %zu: position is not finite", i);
                goto fail;
            }
            e->x[3 * i + d] = wrap(pos[3 * i + d], e->box[d]);
        }
        if (e->flow_cache) e->flow_cache[3 * i] = NAN; /* nothing cached yet */
    }
    const double *vel = sf_frame_f64(frame, SF_FIELD_VELOCITY, 3);
    if (vel) memcpy(e->v, vel, 3 * n * sizeof(double));
    e->overlap_warn = sf_scene_number(&scene->globals, "overlap_warn");
    e->overlap_abort = sf_scene_number(&scene->globals, "overlap_abort");

    /* effects, in scene order */
    e->effects = calloc(scene->n_effects ? scene->n_effects : 1, sizeof *e->effects);
    if (!e->effects) { err = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto fail; }
    for (size_t k = 0; k < scene->n_effects; k++) {
        const struct sf_scene_component *c = &scene->effects[k];
        const struct sf_effect_desc *d = sf_effect_find(c->desc->name);
        if (!d) { err = sf_err_set(SF_ERR_USAGE, "effect %s: not implemented by this engine", c->desc->name); goto fail; }
        struct sf_effect_instance *inst = &e->effects[e->n_effects];
        inst->desc = d;
        inst->component = c;
        if ((err = d->init(&inst->state, c, e, &inst->range))) goto fail;
        e->n_effects++;
        if (d->pairwise) {
            e->has_pair_effects = 1;
            if (inst->range > e->range) e->range = inst->range;
        }
        if (d->torque) e->rotation = 1;
        if (d->pair_once) e->pair_once = 1;
    }
    if (e->rotation) {
        e->omega = xcalloc(3 * n, sizeof(double), &failed);
        e->torque = xcalloc(3 * n, sizeof(double), &failed);
        e->inv_inertia = xcalloc(n, sizeof(double), &failed);
        if (failed) { err = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto fail; }
        for (size_t i = 0; i < n; i++) e->inv_inertia[i] = 1.0 / (0.4 * e->mass[i] * e->radius[i] * e->radius[i]);
        const double *om = sf_frame_f64(frame, SF_FIELD_OMEGA, 3);
        if (om) memcpy(e->omega, om, 3 * n * sizeof(double));
    }

    /* integrator */
    e->integrator_component = &scene->integrator;
    e->integrator = sf_integrator_find(scene->integrator.desc->name);
    if (!e->integrator) {
        err = sf_err_set(SF_ERR_USAGE, "integrator %s: not available in this build", scene->integrator.desc->name);
        goto fail;
    }
    double skin = sf_scene_number(&scene->integrator, "skin");
    e->skin = isfinite(skin) ? skin : 0.2;
    if (e->has_pair_effects) {
        if ((err = sf_neighbor_create(&e->neighbor, n))) goto fail;
    }
    e->step = frame->step;
    e->time = frame->time;
    if ((err = e->integrator->init(e, &scene->integrator))) goto fail;
    /* time origin: kept from the frame when it was written with the same dt */
    e->origin_step = frame->step;
    e->origin_time = frame->time;
    const char *odt = sf_frame_meta_get(frame, "sf.run.dt");
    const char *ostep = sf_frame_meta_get(frame, "sf.run.origin_step");
    const char *otime = sf_frame_meta_get(frame, "sf.run.origin_time");
    if (odt && ostep && otime) {
        char buf[64];
        snprintf(buf, sizeof buf, "%.17g", e->dt);
        if (!strcmp(buf, odt)) {
            int64_t os;
            double ot;
            if ((err = sf_frame_meta_i64(frame, "sf.run.origin_step", INT64_MIN, INT64_MAX, &os)) ||
                (err = sf_frame_meta_f64(frame, "sf.run.origin_time", &ot)))
                goto fail;
            e->origin_step = os;
            e->origin_time = ot;
        }
    }
    *out = e;
    return SF_OK;
fail:
    sf_engine_destroy(e);
    return err;
}

static int need_rebuild(const struct sf_engine *e)
{
    if (e->n_builds == 0) return 1;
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
#pragma omp parallel for schedule(static) reduction(max : max_overlap) if (n >= SF_OMP_MIN)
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
    e->max_overlap = max_overlap;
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

void sf_engine_advance(struct sf_engine *e, double dt, double *v)
{
    const size_t n = e->n;
    const double Lx = e->box[0], Ly = e->box[1], Lz = e->box[2];
    if (e->lees_edwards) e->le_offset = wrap(e->le_offset + e->le_velocity * dt, Lx);
    const double off = e->le_offset, lev = e->le_velocity;
    const int le = e->lees_edwards, track = e->has_pair_effects;
    double *ev = e->v;
#pragma omp parallel for schedule(static) if (n >= SF_OMP_MIN)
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
            x[1] = wrap(x[1] - k * Ly, Ly);
            if (le) {
                x[0] -= k * off;
                vi[0] -= k * lev;
                if (ev != v) ev[3 * i] -= k * lev;
            }
        }
        x[0] = wrap(x[0], Lx);
        x[2] = wrap(x[2], Lz);
    }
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

enum sf_err sf_engine_start(struct sf_engine *e, const struct sf_frame *frame)
{
    const double *f = sf_frame_f64(frame, "force", 3);
    const double *t = sf_frame_f64(frame, "torque", 3);
    const double *s = sf_frame_f64(frame, SF_FIELD_STRESS, 9);
    int restart = f && (!e->rotation || (t && sf_frame_f64(frame, SF_FIELD_OMEGA, 3)));
    if (restart) {
        const char *scene = frame->scene;
        char *mine = sf_scene_format(e->scene);
        if (!scene || !mine || strcmp(scene, mine)) restart = 0;
        free(mine);
    }
    enum sf_err err = sf_engine_update_pairs(e);
    if (err) return err;
    if (restart) {
        memcpy(e->force, f, 3 * e->n * sizeof *f);
        if (e->rotation) memcpy(e->torque, t, 3 * e->n * sizeof *t);
        if (s) memcpy(e->stress, s, 9 * e->n * sizeof *s);
    }
    if ((err = e->integrator->start(e, frame, restart))) return err;
    return sf_engine_check_finite(e);
}

enum sf_err sf_engine_step(struct sf_engine *e)
{
    if (e->step == INT64_MAX)
        return sf_err_set(SF_ERR_NUMERIC, "step %lld: the step counter cannot count further", (long long)e->step);
    enum sf_err err = e->integrator->step(e);
    if (err) return err;
    if (e->max_overlap > e->overlap_abort * e->a_small)
        return sf_err_set(SF_ERR_NUMERIC,
                          "step %lld: largest overlap %.4g a exceeds overlap_abort %g a (stiffness too low or dt too "
                          "large?)",
                          (long long)e->step, e->max_overlap / e->a_small, e->overlap_abort);
    return SF_OK;
}

static enum sf_err put_field(struct sf_frame *fr, const char *name, int comps, const char *unit, const double *src)
{
    struct sf_field *fl;
    sf_frame_remove_field(fr, name);
    enum sf_err err = sf_frame_add_field(fr, name, SF_DTYPE_F64, comps, unit, &fl);
    if (err) return err;
    memcpy(fl->data, src, fr->n_particles * (size_t)comps * sizeof(double));
    return SF_OK;
}

/* Every registered effect's metadata keys, in registry order: the scene's
 * value while the effect is on, the effect's `off` text otherwise. */
static enum sf_err stamp_effects(const struct sf_engine *e, struct sf_frame *fr)
{
    for (size_t k = 0; k < sf_effect_count(); k++) {
        const struct sf_effect_desc *d = sf_effect_get(k);
        const struct sf_scene_component *c = sf_scene_effect(e->scene, d->about.name);
        for (size_t m = 0; m < d->n_meta; m++) {
            const struct sf_effect_meta *mk = &d->meta[m];
            const struct sf_scene_value *v = c ? sf_scene_get(c, mk->param) : NULL;
            enum sf_err err;
            if (!v || !v->text) err = sf_frame_meta_setf(fr, mk->key, "%s", mk->off);
            else if (v->desc->type == SF_PARAM_NUMBER || v->desc->type == SF_PARAM_INTEGER)
                err = sf_frame_meta_setf(fr, mk->key, "%.17g", sf_scene_number(c, mk->param));
            else err = sf_frame_meta_setf(fr, mk->key, "%s", v->text);
            if (err) return err;
        }
    }
    return SF_OK;
}

enum sf_err sf_engine_to_frame(const struct sf_engine *e, struct sf_frame *fr)
{
    enum sf_err err;
    if (fr->n_particles != e->n) return sf_err_set(SF_ERR_USAGE, "frame has %zu particles, engine %zu", fr->n_particles, e->n);
    if ((err = put_field(fr, SF_FIELD_POSITION, 3, "a", e->x))) return err;
    if ((err = put_field(fr, SF_FIELD_VELOCITY, 3, "a/time", e->v))) return err;
    if (e->rotation && (err = put_field(fr, SF_FIELD_OMEGA, 3, "1/time", e->omega))) return err;
    if ((err = put_field(fr, SF_FIELD_STRESS, 9, "eta*a^3/time", e->stress))) return err;
    if ((err = put_field(fr, "force", 3, "eta*a^2/time", e->force))) return err;
    if (e->rotation && (err = put_field(fr, "torque", 3, "eta*a^3/time", e->torque))) return err;
    fr->step = e->step;
    fr->time = e->time;
    memcpy(fr->box, e->box, sizeof e->box);
    fr->boundary = e->lees_edwards ? SF_BOUNDARY_LEES_EDWARDS : SF_BOUNDARY_PERIODIC;
    fr->le_offset = e->lees_edwards ? e->le_offset : 0.0;
    fr->shear_rate = e->lees_edwards ? e->shear_rate : 0.0;
    char *scene = sf_scene_format(e->scene);
    if (!scene) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    err = sf_frame_set_scene(fr, scene);
    free(scene);
    if (err) return err;
    if ((err = sf_frame_meta_setf(fr, "sf.run.integrator", "%s", e->integrator->name))) return err;
    if ((err = sf_frame_meta_setf(fr, "sf.run.dt", "%.17g", e->dt))) return err;
    if ((err = sf_frame_meta_setf(fr, "sf.run.tau_lub", "%.17g", e->tau_lub))) return err;
    if ((err = sf_frame_meta_setf(fr, "sf.run.dt_over_tau_lub", "%.17g", e->dt / e->tau_lub))) return err;
    /* (no header carries a non-finite number: no limit is "none") */
    if ((err = isfinite(e->dt_limit) ? sf_frame_meta_setf(fr, "sf.run.dt_limit", "%.17g", e->dt_limit)
                                     : sf_frame_meta_set(fr, "sf.run.dt_limit", "none")))
        return err;
    if ((err = sf_frame_meta_setf(fr, "sf.run.dt_limit_by", "%s", e->limit_name))) return err;
    if ((err = sf_frame_meta_setf(fr, "sf.run.origin_step", "%lld", (long long)e->origin_step))) return err;
    if ((err = sf_frame_meta_setf(fr, "sf.run.origin_time", "%.17g", e->origin_time))) return err;
    if ((err = sf_frame_meta_setf(fr, "sf.run.threads", "%d", e->threads))) return err;
    if ((err = sf_frame_meta_setf(fr, "sf.run.skin", "%.17g", e->skin))) return err;
    if ((err = sf_frame_meta_setf(fr, "sf.run.a_small", "%.17g", e->a_small))) return err;
    if ((err = sf_frame_meta_setf(fr, "sf.run.rotation", "%s", e->rotation ? "on" : "off"))) return err;
    if ((err = sf_frame_meta_setf(fr, "sf.run.max_overlap", "%.17g", e->max_overlap))) return err;
    if ((err = stamp_effects(e, fr))) return err;
    if (e->integrator->to_frame && (err = e->integrator->to_frame(e, fr))) return err;
    return SF_OK;
}
