/* The registered effects. Adding an effect = one file in
 * common/effects/ (its descriptor, with its catalogue entry, timestep limits
 * and frame metadata) + one line in common/effects/list.h. SF_EFFECT_LIST
 * names another list (the unit test of the registry adds one line to this one). */
#include "sf_engine_impl.h"

#include <string.h>

#ifndef SF_EFFECT_LIST
#define SF_EFFECT_LIST "effects/list.h"
#endif

#define SF_EFFECT(name) extern const struct sf_effect_desc sf_effect_##name;
#include SF_EFFECT_LIST
#undef SF_EFFECT

static const struct sf_effect_desc *const effects[] = {
#define SF_EFFECT(name) &sf_effect_##name,
#include SF_EFFECT_LIST
#undef SF_EFFECT
};

size_t sf_effect_count(void) { return sizeof effects / sizeof *effects; }

const struct sf_effect_desc *sf_effect_get(size_t i)
{
    return i < sf_effect_count() ? effects[i] : NULL;
}

const struct sf_effect_desc *sf_effect_find(const char *name)
{
    for (size_t i = 0; i < sf_effect_count(); i++)
        if (!strcmp(effects[i]->about.name, name)) return effects[i];
    return NULL;
}
