/* table: u = scale * the periodic linear interpolation of (y, u) rows of a
 * two-column file (sf_flow_set_table holds them sorted in [0, Ly)). */
#include "sf_flow.h"
#include "sf_parse.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The one reader of a 'y u' table, for sf-run's table flow and sf-predict
 * --forcing (sf_flow.h). Strict, so that a table means one thing: two
 * numbers a row ('#' comments and blank lines aside), y increasing within
 * [0, Ly]; rows at both 0 and Ly are one point of the period and must agree
 * (the last is dropped). Errors: SF_ERR_IO (open), SF_ERR_USAGE for a value
 * that is not a number (sf_parse_double's), SF_ERR_FORMAT for the rest,
 * naming path:line (tests/unit/test_flow_table.c). */
enum sf_err sf_flow_read_table(struct sf_flow *flow, const char *path)
{
    double Ly = flow->Ly; /* [a] */
    FILE *fp = fopen(path, "r");
    if (!fp) return sf_err_set(SF_ERR_IO, "%s: %s", path, strerror(errno));
    size_t n = 0, cap = 0;
    double *y = NULL, *u = NULL; /* [a], [a/time] */
    char *line = NULL;
    size_t lcap = 0;
    long lineno = 0;
    enum sf_err e = SF_OK;
    while (getline(&line, &lcap, fp) >= 0) {
        lineno++;
        char *p = line;
        while (*p == ' ' || *p == '\t') p++;
        if (*p == '#' || *p == '\n' || *p == '\r' || *p == '\0') continue;
        char *tok[3], *save = NULL;
        int nt = 0;
        for (char *t = strtok_r(p, " \t\r\n", &save); t && nt < 3; t = strtok_r(NULL, " \t\r\n", &save)) tok[nt++] = t;
        if (nt != 2) {
            e = sf_err_set(SF_ERR_FORMAT, "%s:%ld: expected two columns y u", path, lineno);
            break;
        }
        if (n == cap) {
            cap = cap ? 2 * cap : 64;
            double *ny = realloc(y, cap * sizeof *y), *nu = ny ? realloc(u, cap * sizeof *u) : NULL;
            if (ny) y = ny;
            if (nu) u = nu;
            if (!ny || !nu) {
                e = sf_err_set(SF_ERR_NOMEM, "out of memory");
                break;
            }
        }
        if ((e = sf_parse_double(tok[0], -HUGE_VAL, HUGE_VAL, "y", &y[n])) ||
            (e = sf_parse_double(tok[1], -HUGE_VAL, HUGE_VAL, "u", &u[n]))) {
            sf_err_wrap(e, "%s:%ld", path, lineno);
            break;
        }
        if (!(y[n] >= 0 && y[n] <= Ly)) {
            e = sf_err_set(SF_ERR_FORMAT, "%s:%ld: y = %g is outside the period [0, Ly = %g]", path, lineno, y[n], Ly);
            break;
        }
        if (n && !(y[n] > y[n - 1])) {
            e = sf_err_set(SF_ERR_FORMAT, "%s:%ld: y = %g does not increase (after %g)", path, lineno, y[n], y[n - 1]);
            break;
        }
        n++;
    }
    free(line);
    fclose(fp);
    /* rows at both ends of the period are one point: they must agree */
    if (!e && n >= 2 && y[0] == 0 && y[n - 1] == Ly) {
        if (u[n - 1] != u[0])
            e = sf_err_set(SF_ERR_FORMAT, "%s: the ends are not periodic: u(0) = %g but u(Ly = %g) = %g", path, u[0], Ly,
                           u[n - 1]);
        n--;
    }
    if (!e && n < 2) e = sf_err_set(SF_ERR_FORMAT, "%s: a forcing table needs at least 2 rows in [0, Ly)", path);
    if (!e) e = sf_flow_set_table(flow, n, y, u, path);
    free(y);
    free(u);
    return e;
}

/* a table the reader refuses is an invalid scene (exit 2), as before */
static enum sf_err setup(struct sf_flow *f, const struct sf_scene_component *c)
{
    enum sf_err e = sf_flow_read_table(f, sf_scene_text(c, "file"));
    return e && e != SF_ERR_NOMEM ? sf_err_wrap(SF_ERR_USAGE, "flow table") : e;
}

static double wrap(double y, double L)
{
    double w = fmod(y, L);
    return w < 0 ? w + L : w;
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

static double velocity(const struct sf_flow *f, double y)
{
    size_t i0, i1;
    double t, w;
    locate(f, wrap(y, f->Ly), &i0, &i1, &t, &w);
    return f->rate * ((1 - t) * f->table_u[i0] + t * f->table_u[i1]);
}

static double gradient(const struct sf_flow *f, double y)
{
    size_t i0, i1;
    double t, w;
    locate(f, wrap(y, f->Ly), &i0, &i1, &t, &w);
    return f->rate * (f->table_u[i1] - f->table_u[i0]) / w;
}

static double max_gradient(const struct sf_flow *f)
{
    double m = 0;
    for (size_t i = 0; i < f->n_table; i++) {
        size_t j = (i + 1) % f->n_table;
        double w = j ? f->table_y[j] - f->table_y[i] : f->table_y[0] + f->Ly - f->table_y[i];
        double g = fabs(f->table_u[j] - f->table_u[i]) / w;
        if (g > m) m = g;
    }
    return fabs(f->rate) * m;
}

static const struct sf_param_desc params[] = {
    {"file", SF_PARAM_PATH, "", NULL, 1, 0, 0, NULL, "two columns y [a] and u_x [a/time], y increasing in [0, Ly] (rows at 0 and Ly must agree), periodic, linearly interpolated"},
    {"scale", SF_PARAM_NUMBER, "", "1", 0, -HUGE_VAL, HUGE_VAL, NULL, "factor applied to the tabulated velocity"},
};

const struct sf_flow_desc sf_flow_table = {
    .about = {"flow", "table", NULL, NULL, "u_x(y) from a two-column table, periodic", params, sizeof params / sizeof *params},
    .rate_param = "scale", .shape_param = "file",
    .setup = setup, .velocity = velocity, .gradient = gradient, .max_gradient = max_gradient,
};
