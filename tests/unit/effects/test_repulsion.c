/* test_repulsion: a constant force F x on every particle — a test-only
 * effect, written as a file in common/effects/ would be. test_registry.c
 * registers it with one line (registry_list.h) and nothing else.
 * One-body, position-independent (conservative class); no stress. Its
 * inertial limit is the time sqrt(2 d m / F) to move d = 0.01 a from rest. */
#include "sf_engine_impl.h"

#include <math.h>
#include <stdlib.h>

struct test_repulsion { double force; };

static enum sf_err init(void **state, const struct sf_scene_component *c, const struct sf_engine *e, double *range)
{
    (void)e;
    struct test_repulsion *s = malloc(sizeof *s);
    if (!s) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    s->force = sf_scene_number(c, "force");
    *range = 0;
    *state = s;
    return SF_OK;
}

static void compute(const void *state, const struct sf_engine *e, const struct sf_eval *ev)
{
    const struct test_repulsion *s = state;
    for (size_t i = 0; i < e->n; i++) ev->f[3 * i] += s->force;
}

static void timescale(const void *state, const struct sf_engine *e, struct sf_timescales *t)
{
    (void)e;
    const struct test_repulsion *s = state;
    sf_timescales_limit(t, sqrt(2 * 0.01 * t->a * t->mass / s->force), "test_repulsion");
}

static const struct sf_param_desc params[] = {
    {"force", SF_PARAM_NUMBER, "eta*a^2/time", "1", 0, 1e-300, HUGE_VAL, NULL, "the force F along x"},
};
static const struct sf_effect_meta meta[] = {
    {"sf.run.test_force", "force", "0"},
};

const struct sf_effect_desc sf_effect_test_repulsion = {
    .about = {"effect", "test_repulsion", "test_repulsion", NULL, "a constant force F x (test only)", params,
              sizeof params / sizeof *params},
    .classes = SF_EFFECT_CONSERVATIVE, .pairwise = 0, .torque = 0,
    .init = init, .compute = compute, .free = free, .timescale = timescale,
    .meta = meta, .n_meta = sizeof meta / sizeof *meta,
};
