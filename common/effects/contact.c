/* contact: frictionless Hookean normal contact (SPEC §1.3)
 *   F_ij = k [(a_i + a_j) - |r_ij|] n_ij   if |r_ij| < a_i + a_j
 * Position-only (conservative class); adds 1/2 r_ij (x) F_ij to the stress. */
#include "sf_engine_impl.h"

#include <math.h>
#include <stdlib.h>

struct contact { double k; };

static enum sf_err init(void **state, const struct sf_scene_component *c, const struct sf_engine *e, double *range)
{
    (void)e;
    struct contact *s = malloc(sizeof *s);
    if (!s) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    s->k = sf_scene_number(c, "stiffness");
    *range = 0;
    *state = s;
    return SF_OK;
}

static void compute_ws(const void *state, const struct sf_engine *e, const struct sf_eval *ev)
{
    const struct contact *s = state;
    const double k = s->k;
    const size_t n = e->n;
#pragma omp for schedule(static)
    for (size_t i = 0; i < n; i++) {
        const struct sf_pair *p = e->pairs + e->pair_start[i];
        const int32_t m = e->pair_count[i];
        double fx = 0, fy = 0, fz = 0;
        double S[9] = {0};
        int touched = 0;
        for (int32_t q = 0; q < m; q++) {
            if (!(p[q].gap < 0)) continue;
            double mag = k * (-p[q].gap);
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

/* Verlet: 2/omega_max, omega_max = sqrt(2 Z k / m_small), Z = 6 neighbours;
 * overdamped: its stiffness k against the resistances */
static void timescale(const void *state, const struct sf_engine *e, struct sf_timescales *t)
{
    (void)e;
    const struct contact *s = state;
    sf_timescales_limit(t, 2.0 / sqrt(2.0 * 6.0 * s->k / t->mass), "contact");
    t->stiffness += s->k;
}

static const struct sf_param_desc params[] = {
    {"stiffness", SF_PARAM_NUMBER, "eta*a/time", "1e4", 0, 1e-300, HUGE_VAL, NULL, "Hookean normal stiffness k"},
};
static const struct sf_effect_meta meta[] = {
    {"sf.run.stiffness", "stiffness", "0"},
};

const struct sf_effect_desc sf_effect_contact = {
    .about = {"effect", "contact", "contact", NULL, "frictionless Hookean normal contact", params,
              sizeof params / sizeof *params},
    .classes = SF_EFFECT_CONSERVATIVE, .pairwise = 1, .torque = 0,
    .init = init, .compute = compute, .free = free, .timescale = timescale,
    .meta = meta, .n_meta = sizeof meta / sizeof *meta,
};
