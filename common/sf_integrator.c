/* The registered integrators. Adding one = one file in common/integrators/
 * (its descriptor: catalogue entry with the parameter table, hooks) + one
 * line in common/integrators/list.h. SF_INTEGRATOR_LIST names another list
 * (the unit test of the registry adds one line to this one). */
#include "sf_engine_impl.h"

#include <string.h>

#ifndef SF_INTEGRATOR_LIST
#define SF_INTEGRATOR_LIST "integrators/list.h"
#endif

#define SF_INTEGRATOR(name) extern const struct sf_integrator_desc sf_integrator_##name;
#include SF_INTEGRATOR_LIST
#undef SF_INTEGRATOR

static const struct sf_integrator_desc *const integrators[] = {
#define SF_INTEGRATOR(name) &sf_integrator_##name,
#include SF_INTEGRATOR_LIST
#undef SF_INTEGRATOR
};

size_t sf_integrator_count(void) { return sizeof integrators / sizeof *integrators; }

const struct sf_integrator_desc *sf_integrator_get(size_t i)
{
    return i < sf_integrator_count() ? integrators[i] : NULL;
}

const struct sf_integrator_desc *sf_integrator_find(const char *name)
{
    for (size_t i = 0; i < sf_integrator_count(); i++)
        if (!strcmp(integrators[i]->about.name, name)) return integrators[i];
    return NULL;
}
