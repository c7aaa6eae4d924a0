/* drag: Stokes drag toward the imposed flow (SPEC §1.4, erratum E2)
 *   F_i = -6 pi eta a_d (u_i - u_inf(y_i) x),   a_d = a_i (radius own) or a_small (radius small)
 * One-body, resistive class; no stress contribution. */
#include "sf_engine_impl.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

struct drag { int small; double six_pi_eta; };

static enum sf_err init(void **state, const struct sf_scene_component *c, const struct sf_engine *e, double *range)
{
    struct drag *s = malloc(sizeof *s);
    if (!s) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    const char *r = sf_scene_text(c, "radius");
    s->small = r && !strcmp(r, "small");
    s->six_pi_eta = 6 * M_PI * e->viscosity;
    *range = 0;
    *state = s;
    return SF_OK;
}

static void compute_ws(const void *state, const struct sf_engine *e, const struct sf_eval *ev)
{
    const struct drag *s = state;
    const size_t n = e->n;
    const double *v = ev->v;
#pragma omp for schedule(static)
    for (size_t i = 0; i < n; i++) {
        double c = s->six_pi_eta * (s->small ? e->a_small : e->radius[i]);
        double u = ev->affine ? sf_engine_u_inf(e, i) : 0.0;
        ev->f[3 * i] += -c * (v[3 * i] - u);
        ev->f[3 * i + 1] += -c * v[3 * i + 1];
        ev->f[3 * i + 2] += -c * v[3 * i + 2];
    }
}

static void compute(const void *state, const struct sf_engine *e, const struct sf_eval *ev)
{
    SF_OMP_REGION(sf_omp_team(e->n), compute_ws(state, e, ev));
}

/* diagonal block of R (overdamped preconditioner): c I on the translations */
static void diagonal(const void *state, const struct sf_engine *e, double *blocks)
{
    const struct drag *s = state;
    const int w = e->rotation ? 6 : 3;
    for (size_t i = 0; i < e->n; i++) {
        double c = s->six_pi_eta * (s->small ? e->a_small : e->radius[i]);
        for (int d = 0; d < 3; d++) blocks[(size_t)w * w * i + (size_t)(w + 1) * d] += c;
    }
}

/* Verlet: the forward-Euler bound 2 tau_d = 2 m / (6 pi eta a); overdamped:
 * the resistance c_d = 6 pi eta a (small particles, whatever `radius`) */
static void timescale(const void *state, const struct sf_engine *e, struct sf_timescales *t)
{
    (void)state;
    const double a = t->a;
    sf_timescales_limit(t, 2.0 * t->mass / (6 * M_PI * e->viscosity * a), "drag");
    t->resistance += 6 * M_PI * e->viscosity * a;
}

static const struct sf_param_desc params[] = {
    {"radius", SF_PARAM_CHOICE, "", "own", 0, 0, 0, "own|small", "drag radius: the particle's own (Ness) or the small radius (paper text)"},
};

const struct sf_effect_desc sf_effect_drag = {
    .about = {"effect", "drag", "drag", NULL, "Stokes drag -6 pi eta a_i (u_i - u_inf(y_i)) toward the flow", params,
              sizeof params / sizeof *params},
    .classes = SF_EFFECT_RESISTIVE, .pairwise = 0, .torque = 0,
    .init = init, .compute = compute, .free = free, .diagonal = diagonal, .timescale = timescale,
};
