/* What every flow shares: table and harmonics storage, dispatch to the
 * flow's descriptor. The registry is sf_flow_registry.c (the flows use this
 * file, the registry uses the flows: apart, they link without a cycle). */
#include "sf_flow.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

/* a zeroed struct sf_flow (no descriptor) is the fluid at rest */
double sf_flow_velocity(const struct sf_flow *f, double y) { return f->desc ? f->desc->velocity(f, y) : 0; }
double sf_flow_gradient(const struct sf_flow *f, double y) { return f->desc ? f->desc->gradient(f, y) : 0; }
double sf_flow_max_gradient(const struct sf_flow *f) { return f->desc ? f->desc->max_gradient(f) : 0; }
