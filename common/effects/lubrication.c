/* lubrication: squeeze lubrication (SPEC §1.1)
 *   F_ij = -(6 pi eta a*^2 / h_eff) [(u_i - u_j) . n] n    for h <= h_max
 *   a*^2 = (a_i a_j / (a_i + a_j))^2,   h_eff = max(h, h_c)
 * h_c and h_max are global, in units of the small radius (e->a_small).
 * cutoff smooth: 1/h_eff - 1/h_max instead of 1/h_eff (never the default).
 * u_i - u_j includes the Lees–Edwards image velocity when ev->affine.
 * Resistive class; adds 1/2 r_ij (x) F_ij to the stress. */
#include "sf_engine_impl.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

struct lubrication { double h_c, h_max, inv_h_max_smooth, six_pi_eta; };

static enum sf_err init(void **state, const struct sf_scene_component *c, const struct sf_engine *e, double *range)
{
    struct lubrication *s = malloc(sizeof *s);
    if (!s) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    s->h_c = sf_scene_number(c, "h_c") * e->a_small;
    s->h_max = sf_scene_number(c, "h_max") * e->a_small;
    const char *cut = sf_scene_text(c, "cutoff");
    s->inv_h_max_smooth = cut && !strcmp(cut, "smooth") ? 1.0 / s->h_max : 0.0;
    s->six_pi_eta = 6 * M_PI * e->viscosity;
    if (!(s->h_c < s->h_max)) {
        free(s);
        return sf_err_set(SF_ERR_USAGE, "effect lubrication: h_c (%g) must be smaller than h_max (%g)",
                          sf_scene_number(c, "h_c"), sf_scene_number(c, "h_max"));
    }
    *range = s->h_max;
    *state = s;
    return SF_OK;
}

/* c_ij = 6 pi eta (a_i a_j/(a_i + a_j))^2 (1/h_eff - 1/h_max if smooth): the
 * one place the force, the diagonal and the off-diagonal blocks take it from */
static inline double coefficient(const struct lubrication *s, double ai, double aj, double gap)
{
    double h = gap > s->h_c ? gap : s->h_c;
    double ar = ai * aj / (ai + aj);
    return s->six_pi_eta * ar * ar * (1.0 / h - s->inv_h_max_smooth);
}

static void compute_ws(const void *state, const struct sf_engine *e, const struct sf_eval *ev)
{
    const struct lubrication *s = state;
    const size_t n = e->n;
    const double lev = ev->affine ? e->le_velocity : 0.0;
    const double *v = ev->v, *rad = e->radius;
#pragma omp for schedule(static)
    for (size_t i = 0; i < n; i++) {
        const struct sf_pair *p = e->pairs + e->pair_start[i];
        const int32_t m = e->pair_count[i];
        double fx = 0, fy = 0, fz = 0;
        double S[9] = {0};
        int touched = 0;
        const double ai = rad[i];
        for (int32_t q = 0; q < m; q++) {
            if (p[q].gap > s->h_max) continue;
            const size_t j = (size_t)p[q].j;
            double c = coefficient(s, ai, rad[j], p[q].gap);
            double ux = v[3 * i] - v[3 * j] - p[q].image * lev;
            double uy = v[3 * i + 1] - v[3 * j + 1];
            double uz = v[3 * i + 2] - v[3 * j + 2];
            double un = ux * p[q].n[0] + uy * p[q].n[1] + uz * p[q].n[2];
            double mag = -c * un;
            double F[3] = {mag * p[q].n[0], mag * p[q].n[1], mag * p[q].n[2]};
            fx += F[0];
            fy += F[1];
            fz += F[2];
            touched = 1;
            if (ev->stress) sf_pair_virial(S, &p[q], F);
        }
        if (!touched) continue;
        ev->f[3 * i] += fx;
        ev->f[3 * i + 1] += fy;
        ev->f[3 * i + 2] += fz;
        if (ev->stress)
            for (int a = 0; a < 9; a++) ev->stress[9 * i + a] += S[a];
    }
}

static void compute(const void *state, const struct sf_engine *e, const struct sf_eval *ev)
{
    SF_OMP_REGION(sf_omp_team(e->n), compute_ws(state, e, ev));
}

/* diagonal block of R (overdamped preconditioner): sum_j c_ij n n^T */
static void diagonal_ws(const void *state, const struct sf_engine *e, double *blocks)
{
    const struct lubrication *s = state;
    const int w = e->rotation ? 6 : 3;
    const double *rad = e->radius;
#pragma omp for schedule(static)
    for (size_t i = 0; i < e->n; i++) {
        const struct sf_pair *p = e->pairs + e->pair_start[i];
        double *B = blocks + (size_t)w * w * i;
        for (int32_t q = 0; q < e->pair_count[i]; q++) {
            if (p[q].gap > s->h_max) continue;
            double c = coefficient(s, rad[i], rad[p[q].j], p[q].gap);
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) B[w * a + b] += c * p[q].n[a] * p[q].n[b];
        }
    }
}

static void diagonal(const void *state, const struct sf_engine *e, double *blocks)
{
    SF_OMP_REGION(sf_omp_team(e->n), diagonal_ws(state, e, blocks));
}

/* off-diagonal block of R per pair entry (overdamped assembled matrix): -c_ij n n^T */
static void offdiagonal_ws(const void *state, const struct sf_engine *e, double *blocks)
{
    const struct lubrication *s = state;
    const int w = e->rotation ? 6 : 3;
    const double *rad = e->radius;
#pragma omp for schedule(static)
    for (size_t i = 0; i < e->n; i++) {
        const struct sf_pair *p = e->pairs + e->pair_start[i];
        for (int32_t q = 0; q < e->pair_count[i]; q++) {
            if (p[q].gap > s->h_max) continue;
            double *B = blocks + (size_t)w * w * (e->pair_start[i] + (size_t)q);
            double c = coefficient(s, rad[i], rad[p[q].j], p[q].gap);
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) B[w * a + b] -= c * p[q].n[a] * p[q].n[b];
        }
    }
}

static void offdiagonal(const void *state, const struct sf_engine *e, double *blocks)
{
    SF_OMP_REGION(sf_omp_team(e->n), offdiagonal_ws(state, e, blocks));
}

/* tau_lub of two small particles at h_c, which is also the Verlet limit (caged
 * bound); overdamped: the resistance 2 c(h_c) = 2 * 6 pi eta (a/2)^2 / h_c */
static void timescale(const void *state, const struct sf_engine *e, struct sf_timescales *t)
{
    const struct lubrication *s = state;
    const double a = t->a;
    t->tau_lub = sf_engine_tau_lub(e->density, e->viscosity, s->h_c, a, a);
    sf_timescales_limit(t, t->tau_lub, "tau_lub");
    t->resistance += 2 * (6 * M_PI * e->viscosity * 0.25 * a * a / s->h_c);
}

static const struct sf_param_desc params[] = {
    {"h_c", SF_PARAM_NUMBER, "a", "0.001", 0, 1e-12, 1, NULL, "gap below which the resistance saturates (h_eff = max(h, h_c))"},
    {"h_max", SF_PARAM_NUMBER, "a", "0.05", 0, 1e-12, 10, NULL, "gap beyond which no lubrication force acts"},
    {"cutoff", SF_PARAM_CHOICE, "", "hard", 0, 0, 0, "hard|smooth", "hard: paper-literal 1/h_eff; smooth: 1/h_eff - 1/h_max"},
};
static const struct sf_effect_meta meta[] = {
    {"sf.run.h_c", "h_c", "0"},
    {"sf.run.h_max", "h_max", "0"},
    {"sf.run.lubrication_cutoff", "cutoff", "none"},
};

const struct sf_effect_desc sf_effect_lubrication = {
    .about = {"effect", "lubrication", "lubrication", NULL, "squeeze lubrication 6 pi eta a*^2 / h_eff", params,
              sizeof params / sizeof *params},
    .classes = SF_EFFECT_RESISTIVE, .pairwise = 1, .torque = 0,
    .init = init, .compute = compute, .free = free, .diagonal = diagonal, .offdiagonal = offdiagonal,
    .timescale = timescale, .meta = meta, .n_meta = sizeof meta / sizeof *meta,
};
