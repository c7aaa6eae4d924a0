/* The flow registry: the flows of common/flows/list.h, looked up by name or
 * by forcing name, and a flow built from a scene's flow section. */
#include "sf_flow.h"

#include <stdio.h>
#include <string.h>

/* SF_FLOW_LIST names another list (the unit test of the registry adds one
 * line to this one). */
#ifndef SF_FLOW_LIST
#define SF_FLOW_LIST "flows/list.h"
#endif

#define SF_FLOW(name) extern const struct sf_flow_desc sf_flow_##name;
#include SF_FLOW_LIST
#undef SF_FLOW

static const struct sf_flow_desc *const flows[] = {
#define SF_FLOW(name) &sf_flow_##name,
#include SF_FLOW_LIST
#undef SF_FLOW
};

size_t sf_flow_count(void) { return sizeof flows / sizeof *flows; }

const struct sf_flow_desc *sf_flow_get(size_t i) { return i < sf_flow_count() ? flows[i] : NULL; }

const struct sf_flow_desc *sf_flow_find(const char *name)
{
    for (size_t i = 0; i < sf_flow_count(); i++)
        if (!strcmp(flows[i]->about.name, name)) return flows[i];
    return NULL;
}

const struct sf_flow_desc *sf_flow_forcing(const char *name)
{
    for (size_t i = 0; i < sf_flow_count(); i++)
        if (flows[i]->forcing && !strcmp(flows[i]->forcing, name)) return flows[i];
    return NULL;
}

const char *sf_flow_names(char *buf, size_t size, int (*keep)(const struct sf_flow_desc *), const char *last)
{
    size_t n = 0, k = 0, len = 0;
    for (size_t i = 0; i < sf_flow_count(); i++) n += !keep || keep(flows[i]);
    if (size) buf[0] = '\0';
    for (size_t i = 0; i < sf_flow_count(); i++) {
        if (keep && !keep(flows[i])) continue;
        const char *sep = k == 0 ? "" : k + 1 == n ? last : ", ";
        int w = snprintf(buf + len, len < size ? size - len : 0, "%s%s", sep, flows[i]->about.name);
        if (w > 0) len += (size_t)w;
        if (len >= size) break;
        k++;
    }
    return buf;
}

enum sf_err sf_flow_from_scene(struct sf_flow *flow, const struct sf_scene *scene, double Ly)
{
    const char *name = scene->flow.desc ? scene->flow.desc->name : "rest";
    const struct sf_flow_desc *d = sf_flow_find(name);
    sf_flow_init(flow, &sf_flow_rest, 0, Ly);
    if (!d) return sf_err_set(SF_ERR_USAGE, "unknown flow '%s'", name);
    sf_flow_init(flow, d, d->rate_param ? sf_scene_number(&scene->flow, d->rate_param) : 0, Ly);
    return d->setup ? d->setup(flow, &scene->flow) : SF_OK;
}

