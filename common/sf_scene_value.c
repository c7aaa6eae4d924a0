/* A parsed scene's values: what effects, flows, integrators and the engine
 * read (kept apart from the parser, sf_scene.c, which needs the registries:
 * the components link against this without a cycle). */
#include "sf_scene.h"

#include <math.h>
#include <string.h>

const struct sf_scene_component *sf_scene_effect(const struct sf_scene *s, const char *name)
{
    for (size_t i = 0; i < s->n_effects; i++)
        if (!strcmp(s->effects[i].desc->name, name)) return &s->effects[i];
    return NULL;
}

const struct sf_scene_value *sf_scene_get(const struct sf_scene_component *c, const char *param)
{
    if (!c || !c->desc) return NULL;
    for (size_t i = 0; i < c->desc->n_params; i++)
        if (!strcmp(c->desc->params[i].name, param)) return &c->values[i];
    return NULL;
}

double sf_scene_number(const struct sf_scene_component *c, const char *param)
{
    const struct sf_scene_value *v = sf_scene_get(c, param);
    return v && v->text ? v->number : NAN;
}

const char *sf_scene_text(const struct sf_scene_component *c, const char *param)
{
    const struct sf_scene_value *v = sf_scene_get(c, param);
    return v ? v->text : NULL;
}

int sf_scene_is_set(const struct sf_scene_component *c, const char *param)
{
    return sf_scene_text(c, param) != NULL;
}
