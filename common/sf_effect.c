/* The registered effects and integrators. Adding an effect = one file in
 * common/effects/ (its descriptor) + one line here + its parameter table in
 * sf_catalogue.c. */
#include "sf_engine.h"

#include <string.h>

extern const struct sf_effect_desc sf_effect_contact, sf_effect_lubrication, sf_effect_lubrication_tangential,
    sf_effect_drag;

static const struct sf_effect_desc *const effects[] = {
    &sf_effect_contact,
    &sf_effect_lubrication,
    &sf_effect_lubrication_tangential,
    &sf_effect_drag,
};

size_t sf_effect_count(void) { return sizeof effects / sizeof *effects; }

const struct sf_effect_desc *sf_effect_get(size_t i)
{
    return i < sf_effect_count() ? effects[i] : NULL;
}

const struct sf_effect_desc *sf_effect_find(const char *name)
{
    for (size_t i = 0; i < sf_effect_count(); i++)
        if (!strcmp(effects[i]->name, name)) return effects[i];
    return NULL;
}

const struct sf_integrator_desc *sf_integrator_find(const char *name)
{
    if (!strcmp(name, sf_integrator_verlet.name)) return &sf_integrator_verlet;
    if (!strcmp(name, sf_integrator_overdamped.name)) return &sf_integrator_overdamped;
    return NULL;
}
