#include "sf_flow.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *sf_flow_name(enum sf_flow_kind kind)
{
    static const char *names[] = {"rest", "shear", "kolmogorov", "sin3", "table", "harmonics"};
    return (unsigned)kind < sizeof names / sizeof *names ? names[kind] : "?";
}

void sf_flow_init(struct sf_flow *flow, enum sf_flow_kind kind, double rate, double Ly)
{
    memset(flow, 0, sizeof *flow);
    flow->kind = kind;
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

static enum sf_err read_table(struct sf_flow *flow, const char *path)
{
    FILE *fp = fopen(path, "r");
    if (!fp) return sf_err_set(SF_ERR_USAGE, "%s: cannot open flow table: %s", path, strerror(errno));
    size_t n = 0, cap = 0;
    double *y = NULL, *u = NULL;
    char line[1024];
    int lineno = 0;
    enum sf_err e = SF_OK;
    while (fgets(line, sizeof line, fp)) {
        lineno++;
        char *p = line;
        while (*p == ' ' || *p == '\t') p++;
        if (*p == '#' || *p == '\n' || *p == '\0') continue;
        double a, b;
        char extra;
        if (sscanf(p, "%lf %lf %c", &a, &b, &extra) != 2 || !isfinite(a) || !isfinite(b)) {
            e = sf_err_set(SF_ERR_USAGE, "%s:%d: expected two numbers 'y u'", path, lineno);
            break;
        }
        if (n == cap) {
            cap = cap ? 2 * cap : 64;
            double *ny = realloc(y, cap * sizeof *y), *nu = ny ? realloc(u, cap * sizeof *u) : NULL;
            if (ny) y = ny;
            if (nu) u = nu;
            if (!ny || !nu) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); break; }
        }
        y[n] = a;
        u[n] = b;
        n++;
    }
    fclose(fp);
    if (!e) e = sf_flow_set_table(flow, n, y, u, path);
    free(y);
    free(u);
    return e;
}

enum sf_err sf_flow_from_scene(struct sf_flow *flow, const struct sf_scene *scene, double Ly)
{
    const char *name = scene->flow.desc ? scene->flow.desc->name : "rest";
    sf_flow_init(flow, SF_FLOW_REST, 0, Ly);
    if (!strcmp(name, "shear")) sf_flow_init(flow, SF_FLOW_SHEAR, sf_scene_number(&scene->flow, "shear_rate"), Ly);
    else if (!strcmp(name, "kolmogorov")) sf_flow_init(flow, SF_FLOW_KOLMOGOROV, sf_scene_number(&scene->flow, "amplitude"), Ly);
    else if (!strcmp(name, "sin3")) sf_flow_init(flow, SF_FLOW_SIN3, sf_scene_number(&scene->flow, "amplitude"), Ly);
    else if (!strcmp(name, "table")) {
        sf_flow_init(flow, SF_FLOW_TABLE, sf_scene_number(&scene->flow, "scale"), Ly);
        return read_table(flow, sf_scene_text(&scene->flow, "file"));
    } else if (!strcmp(name, "harmonics")) {
        sf_flow_init(flow, SF_FLOW_HARMONICS, sf_scene_number(&scene->flow, "amplitude"), Ly);
        return sf_flow_set_harmonics(flow, sf_scene_text(&scene->flow, "modes"), "modes");
    } else if (strcmp(name, "rest")) return sf_err_set(SF_ERR_USAGE, "unknown flow '%s'", name);
    return SF_OK;
}

/* index of the table interval containing y, and the fraction along it (periodic) */
static void locate(const struct sf_flow *f, double y, size_t *i0, size_t *i1, double *t, double *width)
{
    size_t n = f->n_table;
    if (y < f->table_y[0] || y >= f->table_y[n - 1]) { /* wrap-around interval */
        *i0 = n - 1;
        *i1 = 0;
        *width = f->table_y[0] + f->Ly - f->table_y[n - 1];
        double d = y >= f->table_y[n - 1] ? y - f->table_y[n - 1] : y + f->Ly - f->table_y[n - 1];
        *t = d / *width;
        return;
    }
    size_t lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (f->table_y[mid] <= y) lo = mid; else hi = mid;
    }
    *i0 = lo;
    *i1 = hi;
    *width = f->table_y[hi] - f->table_y[lo];
    *t = (y - f->table_y[lo]) / *width;
}

static double wrap(double y, double L)
{
    double w = fmod(y, L);
    return w < 0 ? w + L : w;
}

/* sum_m A_m sin(k n_m y + P_m) (deriv 0) or its y-derivative (deriv 1) */
static double harmonic_sum(const struct sf_flow *f, double y, int deriv)
{
    double k = 2 * M_PI / f->Ly, s = 0;
    for (int m = 0; m < f->n_modes; m++) {
        const struct sf_harmonic *h = &f->modes[m];
        double arg = k * h->n * y + h->phase;
        s += deriv ? h->amplitude * k * h->n * cos(arg) : h->amplitude * sin(arg);
    }
    return s;
}

double sf_flow_velocity(const struct sf_flow *f, double y)
{
    double k = 2 * M_PI / f->Ly, s;
    switch (f->kind) {
    case SF_FLOW_SHEAR: return f->rate * (y - 0.5 * f->Ly);
    case SF_FLOW_KOLMOGOROV: return f->rate * sin(k * y);
    case SF_FLOW_SIN3: s = sin(k * y); return f->rate * s * s * s;
    case SF_FLOW_TABLE: {
        size_t i0, i1;
        double t, w;
        locate(f, wrap(y, f->Ly), &i0, &i1, &t, &w);
        return f->rate * ((1 - t) * f->table_u[i0] + t * f->table_u[i1]);
    }
    case SF_FLOW_HARMONICS: return f->rate * harmonic_sum(f, y, 0);
    default: return 0;
    }
}

double sf_flow_gradient(const struct sf_flow *f, double y)
{
    double k = 2 * M_PI / f->Ly, s;
    switch (f->kind) {
    case SF_FLOW_SHEAR: return f->rate;
    case SF_FLOW_KOLMOGOROV: return f->rate * k * cos(k * y);
    case SF_FLOW_SIN3: s = sin(k * y); return 3 * f->rate * k * s * s * cos(k * y);
    case SF_FLOW_TABLE: {
        size_t i0, i1;
        double t, w;
        locate(f, wrap(y, f->Ly), &i0, &i1, &t, &w);
        return f->rate * (f->table_u[i1] - f->table_u[i0]) / w;
    }
    case SF_FLOW_HARMONICS: return f->rate * harmonic_sum(f, y, 1);
    default: return 0;
    }
}

double sf_flow_max_gradient(const struct sf_flow *f)
{
    double k = 2 * M_PI / f->Ly, m = 0;
    switch (f->kind) {
    case SF_FLOW_SHEAR: return fabs(f->rate);
    case SF_FLOW_KOLMOGOROV: return fabs(f->rate) * k;
    case SF_FLOW_SIN3: return fabs(f->rate) * k * 2 / sqrt(3.0);
    case SF_FLOW_TABLE:
        for (size_t i = 0; i < f->n_table; i++) {
            size_t j = (i + 1) % f->n_table;
            double w = j ? f->table_y[j] - f->table_y[i] : f->table_y[0] + f->Ly - f->table_y[i];
            double g = fabs(f->table_u[j] - f->table_u[i]) / w;
            if (g > m) m = g;
        }
        return fabs(f->rate) * m;
    case SF_FLOW_HARMONICS: {
        /* sample 64 points per period of the highest mode, then refine the
         * best sample by golden-section search on its bracket */
        int nmax = 1;
        for (int i = 0; i < f->n_modes; i++) nmax = f->modes[i].n > nmax ? f->modes[i].n : nmax;
        int ns = 64 * nmax;
        double h = f->Ly / ns, ybest = 0;
        for (int i = 0; i < ns; i++) {
            double g = fabs(harmonic_sum(f, i * h, 1));
            if (g > m) { m = g; ybest = i * h; }
        }
        double lo = ybest - h, hi = ybest + h, r = 0.5 * (sqrt(5.0) - 1);
        for (int it = 0; it < 60; it++) {
            double c = hi - r * (hi - lo), d = lo + r * (hi - lo);
            if (fabs(harmonic_sum(f, c, 1)) > fabs(harmonic_sum(f, d, 1))) hi = d; else lo = c;
        }
        double g = fabs(harmonic_sum(f, 0.5 * (lo + hi), 1));
        return fabs(f->rate) * (g > m ? g : m);
    }
    default: return 0;
    }
}
