/* The flow registry and what every flow shares: construction from a scene,
 * table and harmonics storage, dispatch to the flow's descriptor. */
#include "sf_flow.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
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

void sf_flow_init(struct sf_flow *flow, const struct sf_flow_desc *desc, double rate, double Ly)
{
    memset(flow, 0, sizeof *flow);
    flow->desc = desc;
    flow->rate = rate;
    flow->Ly = Ly;
}

void sf_flow_free(struct sf_flow *flow)
{
    free(flow->table_y);
    free(flow->table_u);
    memset(flow, 0, sizeof *flow);
}

static int cmp_pair(const void *a, const void *b)
{
    const double *x = a, *y = b;
    return (x[0] > y[0]) - (x[0] < y[0]);
}

enum sf_err sf_flow_set_table(struct sf_flow *flow, size_t n, const double *y, const double *u, const char *source)
{
    if (n < 2) return sf_err_set(SF_ERR_USAGE, "%s: a flow table needs at least 2 rows", source);
    double *pairs = malloc(2 * n * sizeof *pairs);
    flow->table_y = malloc(n * sizeof *flow->table_y);
    flow->table_u = malloc(n * sizeof *flow->table_u);
    if (!pairs || !flow->table_y || !flow->table_u) { free(pairs); return sf_err_set(SF_ERR_NOMEM, "out of memory"); }
    for (size_t i = 0; i < n; i++) {
        double yy = fmod(y[i], flow->Ly);
        if (yy < 0) yy += flow->Ly;
        pairs[2 * i] = yy;
        pairs[2 * i + 1] = u[i];
    }
    qsort(pairs, n, 2 * sizeof *pairs, cmp_pair);
    for (size_t i = 0; i < n; i++) {
        flow->table_y[i] = pairs[2 * i];
        flow->table_u[i] = pairs[2 * i + 1];
        if (i && flow->table_y[i] == flow->table_y[i - 1]) {
            free(pairs);
            return sf_err_set(SF_ERR_USAGE, "%s: two rows at y = %g (mod Ly)", source, flow->table_y[i]);
        }
    }
    free(pairs);
    flow->n_table = n;
    return SF_OK;
}

enum sf_err sf_flow_set_harmonics(struct sf_flow *flow, const char *modes, const char *what)
{
    return sf_parse_harmonics(modes, what, flow->modes, &flow->n_modes);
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

/* a zeroed struct sf_flow (no descriptor) is the fluid at rest */
double sf_flow_velocity(const struct sf_flow *f, double y) { return f->desc ? f->desc->velocity(f, y) : 0; }
double sf_flow_gradient(const struct sf_flow *f, double y) { return f->desc ? f->desc->gradient(f, y) : 0; }
double sf_flow_max_gradient(const struct sf_flow *f) { return f->desc ? f->desc->max_gradient(f) : 0; }
