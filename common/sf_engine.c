/* sf_engine: the life cycle — set-up from a scene and a frame (effects and
 * the integrator from their registries), start, step, frame conversion with
 * the sf.run.* metadata, and what a tool reads (sf_engine_info). The pairs,
 * evaluation and motion are in sf_engine_core.c. See sf_engine.h and
 * sf_engine_impl.h. */
#include "sf_engine_impl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "sf_neighbor.h"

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
    free(e->order);
    free(e);
}

/* e->order from the frame's engine_order field, and the per-particle arrays
 * read so far into that order; no field (or one of another shape): the
 * frame's order. */
static enum sf_err read_order(struct sf_engine *e, const struct sf_frame *frame)
{
    const struct sf_field *fl = sf_frame_field(frame, SF_ENGINE_FIELD_ORDER);
    if (!fl || fl->dtype != SF_DTYPE_I32 || fl->n_components != 1) return SF_OK;
    const size_t n = e->n;
    const int32_t *o = fl->data;
    int32_t *seen = calloc(n, sizeof *seen);
    double *scratch = malloc(9 * n * sizeof *scratch);
    e->order = malloc(n * sizeof *e->order);
    enum sf_err err = SF_OK;
    if (!seen || !scratch || !e->order) err = sf_err_set(SF_ERR_NOMEM, "out of memory (particle order)");
    for (size_t k = 0; k < n && !err; k++) {
        if (o[k] < 0 || (size_t)o[k] >= n || seen[o[k]]++)
            err = sf_err_set(SF_ERR_FORMAT, "field %s: entry %zu (%ld) makes it no permutation of 0 .. %zu",
                             SF_ENGINE_FIELD_ORDER, k, (long)o[k], n - 1);
        else e->order[k] = o[k];
    }
    if (!err) sf_engine_permute_particles(e, e->order, scratch);
    free(seen);
    free(scratch);
    return err;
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
        e->le_offset = frame->boundary == SF_BOUNDARY_LEES_EDWARDS ? sf_engine_wrap(frame->le_offset, e->box[0]) : 0.0;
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
            e->x[3 * i + d] = sf_engine_wrap(pos[3 * i + d], e->box[d]);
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

    /* the particle order a checkpoint was in (sf_engine_sort), while sorting is on */
    double sort_every = sf_scene_number(&scene->integrator, "sort_every");
    e->sort_every = isfinite(sort_every) && sort_every > 0 ? (long)sort_every : 0;
    e->sort_step = INT64_MIN;
    if (e->sort_every > 0 && (err = read_order(e, frame))) goto fail;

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
    if (sf_frame_meta_get(frame, sf_engine_meta[SF_ENGINE_META_DT].key)) {
        double odt;
        if ((err = sf_meta_get_number(frame, &sf_engine_meta[SF_ENGINE_META_DT], &odt))) goto fail;
        /* (%.17g reads back exactly: the same dt as the one written) */
        if (odt == e->dt && (err = sf_engine_read_origin(e, frame)) && err != SF_EOF) goto fail;
        err = SF_OK;
    }
    *out = e;
    return SF_OK;
fail:
    sf_engine_destroy(e);
    return err;
}

/* The spatial order is due at steps that are multiples of sort_every: a
 * function of the step, so that a restart reorders where the continuous run
 * did (the order itself travels in the checkpoint), once per step. */
static int sort_due(const struct sf_engine *e)
{
    return e->sort_every > 0 && e->has_pair_effects && e->step % e->sort_every == 0 && e->sort_step != e->step;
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
    /* a sort due at this step is done before the first neighbour list, not
     * after it (sf_engine_step skips it then) */
    enum sf_err err;
    if (sort_due(e) && (err = sf_engine_sort(e))) return err;
    if ((err = sf_engine_update_pairs(e))) return err;
    if (restart) {
        sf_engine_gather(e, f, e->force, 3);
        if (e->rotation) sf_engine_gather(e, t, e->torque, 3);
        if (s) sf_engine_gather(e, s, e->stress, 9);
    }
    if ((err = e->integrator->start(e, frame, restart))) return err;
    return sf_engine_check_finite(e);
}

enum sf_err sf_engine_step(struct sf_engine *e)
{
    if (e->step == INT64_MAX)
        return sf_err_set(SF_ERR_NUMERIC, "step %lld: the step counter cannot count further", (long long)e->step);
    enum sf_err err;
    if (sort_due(e) && (err = sf_engine_sort(e))) return err;
    if ((err = e->integrator->step(e))) return err;
    if (e->max_overlap > e->overlap_abort * e->a_small)
        return sf_err_set(SF_ERR_NUMERIC,
                          "step %lld: largest overlap %.4g a exceeds overlap_abort %g a (stiffness too low or dt too "
                          "large?)",
                          (long long)e->step, e->max_overlap / e->a_small, e->overlap_abort);
    return SF_OK;
}

/* An engine array into the frame, in the frame's order. */
static enum sf_err put_field(const struct sf_engine *e, struct sf_frame *fr, const char *name, int comps,
                             const char *unit, const double *src)
{
    struct sf_field *fl;
    sf_frame_remove_field(fr, name);
    enum sf_err err = sf_frame_add_field(fr, name, SF_DTYPE_F64, comps, unit, &fl);
    if (err) return err;
    sf_engine_scatter(e, src, fl->data, comps);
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
    if ((err = put_field(e, fr, SF_FIELD_POSITION, 3, "a", e->x))) return err;
    if ((err = put_field(e, fr, SF_FIELD_VELOCITY, 3, "a/time", e->v))) return err;
    if (e->rotation && (err = put_field(e, fr, SF_FIELD_OMEGA, 3, "1/time", e->omega))) return err;
    if ((err = put_field(e, fr, SF_FIELD_STRESS, 9, "eta*a^3/time", e->stress))) return err;
    if ((err = put_field(e, fr, "force", 3, "eta*a^2/time", e->force))) return err;
    if (e->rotation && (err = put_field(e, fr, "torque", 3, "eta*a^3/time", e->torque))) return err;
    /* the engine's order (a checkpoint field: a restart continues in it) */
    sf_frame_remove_field(fr, SF_ENGINE_FIELD_ORDER);
    if (e->order) {
        struct sf_field *fl;
        if ((err = sf_frame_add_field(fr, SF_ENGINE_FIELD_ORDER, SF_DTYPE_I32, 1, "", &fl))) return err;
        memcpy(fl->data, e->order, e->n * sizeof *e->order);
    }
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
    const struct sf_meta_desc *m = sf_engine_meta;
    if ((err = sf_meta_set_text(fr, &m[SF_ENGINE_META_INTEGRATOR], e->integrator->about.name)) ||
        (err = sf_meta_set_number(fr, &m[SF_ENGINE_META_DT], e->dt)) ||
        (err = sf_meta_set_number(fr, &m[SF_ENGINE_META_TAU_LUB], e->tau_lub)) ||
        (err = sf_meta_set_number(fr, &m[SF_ENGINE_META_DT_OVER_TAU_LUB], e->dt / e->tau_lub)) ||
        (err = sf_meta_set_number(fr, &m[SF_ENGINE_META_DT_LIMIT], e->dt_limit)) || /* "none": no limit */
        (err = sf_meta_set_text(fr, &m[SF_ENGINE_META_DT_LIMIT_BY], e->limit_name)) ||
        (err = sf_meta_set_integer(fr, &m[SF_ENGINE_META_ORIGIN_STEP], e->origin_step)) ||
        (err = sf_meta_set_number(fr, &m[SF_ENGINE_META_ORIGIN_TIME], e->origin_time)) ||
        (err = sf_meta_set_integer(fr, &m[SF_ENGINE_META_THREADS], e->threads)) ||
        (err = sf_meta_set_number(fr, &m[SF_ENGINE_META_SKIN], e->skin)) ||
        (err = sf_meta_set_number(fr, &m[SF_ENGINE_META_A_SMALL], e->a_small)) ||
        (err = sf_meta_set_text(fr, &m[SF_ENGINE_META_ROTATION], e->rotation ? "on" : "off")) ||
        (err = sf_meta_set_number(fr, &m[SF_ENGINE_META_MAX_OVERLAP], e->max_overlap)) ||
        (err = sf_meta_set_integer(fr, &m[SF_ENGINE_META_SORT_EVERY], e->sort_every)))
        return err;
    if ((err = stamp_effects(e, fr))) return err;
    if (e->integrator->to_frame && (err = e->integrator->to_frame(e, fr))) return err;
    return SF_OK;
}

void sf_engine_want_stress(struct sf_engine *e, int on) { e->want_stress = on; }
void sf_engine_set_threads(struct sf_engine *e, int threads) { e->threads = threads; }

void sf_engine_info(const struct sf_engine *e, struct sf_engine_info *info)
{
    info->n_particles = e->n;
    info->step = e->step;
    info->time = e->time;
    info->dt = e->dt;
    info->dt_limit = e->dt_limit;
    info->dt_limit_by = e->limit_name;
    info->tau_lub = e->tau_lub;
    info->adaptive_dt = e->adaptive_dt;
    info->threads = e->threads;
    info->rotation = e->rotation;
    info->max_gradient = sf_flow_max_gradient(&e->flow);
    info->max_overlap = e->max_overlap;
    info->a_small = e->a_small;
    info->overlap_warn = e->overlap_warn;
    info->n_builds = e->n_builds;
    info->integrator = e->integrator->about.name;
    info->status = e->integrator_status;
}

int sf_engine_writes_meta(const struct sf_engine *e, const char *key)
{
    if (sf_meta_find(sf_engine_meta, SF_ENGINE_META_COUNT, key)) return 1;
    for (size_t k = 0; k < sf_effect_count(); k++) {
        const struct sf_effect_desc *d = sf_effect_get(k);
        for (size_t m = 0; m < d->n_meta; m++)
            if (!strcmp(d->meta[m].key, key)) return 1;
    }
    return sf_meta_find(e->integrator->meta, e->integrator->n_meta, key) != NULL;
}

int sf_engine_writes_field(const struct sf_engine *e, const char *name)
{
    static const char *const own[] = {SF_FIELD_ID,    SF_FIELD_SPECIES, SF_FIELD_RADIUS, SF_FIELD_POSITION, SF_FIELD_VELOCITY,
                                      SF_FIELD_OMEGA, SF_FIELD_STRESS,  "force",         "torque",
                                      SF_ENGINE_FIELD_ORDER};
    for (size_t k = 0; k < sizeof own / sizeof *own; k++)
        if (!strcmp(own[k], name)) return 1;
    for (size_t k = 0; k < e->integrator->n_fields; k++)
        if (!strcmp(e->integrator->fields[k], name)) return 1;
    return 0;
}
