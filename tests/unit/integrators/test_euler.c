/* test_euler: explicit Euler, v += dt F/m then x += dt v — a test-only
 * integrator, written as a file in common/integrators/ would be.
 * test_integrator_registry.c registers it with one line
 * (integrator_list.h) and nothing else. It writes one metadata key of its own
 * (its step count, read back on a restart) through its descriptor's table. */
#include "sf_engine_impl.h"

#include <stdio.h>
#include <stdlib.h>

struct test_euler { long long steps; };

static const struct sf_meta_desc meta[] = {
    {"sf.run.test_euler_steps", SF_META_INTEGER, "", NULL, "steps taken by test_euler"},
};

static enum sf_err init(struct sf_engine *e, const struct sf_scene_component *c)
{
    struct test_euler *s = calloc(1, sizeof *s);
    if (!s) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    e->integrator_state = s;
    e->dt = sf_scene_number(c, "dt");
    e->tau_lub = 1;
    e->dt_limit = HUGE_VAL;
    snprintf(e->limit_name, sizeof e->limit_name, "none");
    return SF_OK;
}

static enum sf_err start(struct sf_engine *e, const struct sf_frame *frame, int restart)
{
    struct test_euler *s = e->integrator_state;
    enum sf_err err = sf_meta_get_integer(frame, &meta[0], 0, INT64_MAX, &s->steps);
    if (err && err != SF_EOF) return err;
    if (!restart) sf_engine_forces(e);
    return SF_OK;
}

static enum sf_err step(struct sf_engine *e)
{
    struct test_euler *s = e->integrator_state;
    for (size_t i = 0; i < e->n; i++)
        for (int d = 0; d < 3; d++) e->v[3 * i + d] += e->dt * e->inv_mass[i] * e->force[3 * i + d];
    sf_engine_advance(e, e->dt, e->v);
    enum sf_err err = sf_engine_update_pairs(e);
    if (err) return err;
    sf_engine_forces(e);
    e->step++;
    e->time += e->dt;
    s->steps++;
    return SF_OK;
}

static enum sf_err to_frame(const struct sf_engine *e, struct sf_frame *f)
{
    const struct test_euler *s = e->integrator_state;
    return sf_meta_set_integer(f, &meta[0], s->steps);
}

static void release(struct sf_engine *e)
{
    free(e->integrator_state);
    e->integrator_state = NULL;
}

static const struct sf_param_desc params[] = {
    {"dt", SF_PARAM_NUMBER, "time", "0.01", 0, 1e-300, 1, NULL, "timestep"},
    {"skin", SF_PARAM_NUMBER, "a", "0.2", 0, 0, 10, NULL, "neighbour-list skin beyond the largest interaction range"},
};

const struct sf_integrator_desc sf_integrator_test_euler = {
    .about = {"integrator", "test_euler", NULL, NULL, "explicit Euler (test only)", params, sizeof params / sizeof *params},
    .init = init, .start = start, .step = step, .to_frame = to_frame, .free = release,
    .meta = meta, .n_meta = 1,
};
