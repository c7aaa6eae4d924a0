/* The catalogue: every flow, integrator and effect a scene may name, with its
 * parameter table. man/sf-effects.7 and `sf-run --list-effects` are generated
 * from / checked against this list: the global keys and the integrators are
 * listed here; flows and effects come from their own descriptors
 * (common/flows/list.h, common/effects/list.h). */
#include "sf_engine.h"

#include <math.h>
#include <string.h>

#define N(a) (sizeof(a) / sizeof *(a))
#define INF HUGE_VAL

static const struct sf_param_desc scene_params[] = {
    {"viscosity", SF_PARAM_NUMBER, "eta", "1", 0, 1e-300, INF, NULL, "fluid viscosity eta"},
    {"density", SF_PARAM_NUMBER, "rho", "1", 0, 1e-300, INF, NULL, "particle (= fluid) density rho"},
    {"overlap_warn", SF_PARAM_NUMBER, "a", "0.05", 0, 0, INF, NULL, "warn when the largest overlap exceeds this"},
    {"overlap_abort", SF_PARAM_NUMBER, "a", "0.2", 0, 0, INF, NULL, "stop with an error when the largest overlap exceeds this"},
};

static const struct sf_param_desc verlet_params[] = {
    {"dt", SF_PARAM_NUMBER, "time", NULL, 0, 1e-300, INF, NULL, "timestep; when unset, dt = dt_over_tau_lub * tau_lub"},
    {"dt_over_tau_lub", SF_PARAM_NUMBER, "", "0.2", 0, 1e-6, 100, NULL, "timestep as a fraction of the small-small lubrication time"},
    {"skin", SF_PARAM_NUMBER, "a", "0.2", 0, 0, 10, NULL, "neighbour-list skin beyond the largest interaction range"},
};
static const struct sf_param_desc overdamped_params[] = {
    {"method", SF_PARAM_CHOICE, "", "heun", 0, 0, 0, "euler|heun", "position update: explicit Euler or predictor-corrector"},
    {"disp_max", SF_PARAM_NUMBER, "a", "0.08", 0, 1e-9, 1, NULL, "largest particle displacement per step relative to the imposed flow (adaptive dt)"},
    {"strain_max", SF_PARAM_NUMBER, "", "0.005", 0, 1e-9, 1, NULL, "largest imposed strain per step, |du_inf/dy|_max dt (adaptive dt)"},
    {"dt_max", SF_PARAM_NUMBER, "time", NULL, 0, 1e-300, INF, NULL, "upper bound on the adaptive timestep; when unset, dt_max = dt_max_over_limit * the stability limit 0.5 (c_d + 2 c(h_c))/k"},
    {"dt_max_over_limit", SF_PARAM_NUMBER, "", "0.85", 0, 1e-6, 1, NULL, "dt_max as a fraction of the stability limit of the explicit position update"},
    {"tolerance", SF_PARAM_NUMBER, "", "1e-3", 0, 1e-15, 1, NULL, "relative residual of the resistance solve"},
    {"max_iterations", SF_PARAM_INTEGER, "", "2000", 0, 1, 1e9, NULL, "conjugate-gradient iterations before the solve fails"},
    {"preconditioner", SF_PARAM_CHOICE, "", "ic", 0, 0, 0, "jacobi|block|ic", "diagonal, 3x3/6x6 block-diagonal, or block incomplete Cholesky IC(0) of the assembled matrix"},
    {"contact_implicit", SF_PARAM_CHOICE, "", "off", 0, 0, 0, "off|on", "on: the linearised contact stiffness k n n^T inside the resistance solve ((R + dt K) U = F, linearly implicit in the overlaps), so that no contact-stability bound limits dt (dt_max unset: 100x that bound); frames then carry the explicit solve's velocities and stress, and the next step's U as a checkpoint field. Off by default: at phi 0.62 (N 800, St 0.01) it missed the converged reference by P +4.5% (heun, theta 0.5) where the explicit default stays within 0.3% at 1.25x the steps (tests/bench/RESULTS-overdamped.md)"},
    {"implicit_theta", SF_PARAM_NUMBER, "", "0.5", 0, 1e-6, 1, NULL, "with contact_implicit on, the stiffness enters the solve as theta dt K: 1 is backward Euler in the overlaps (first order), 0.5 the trapezoidal rule"},
    {"ordering", SF_PARAM_CHOICE, "", "cells", 0, 0, 0, "cells|index", "the solver's order of the particles (assembled matrix): cell order in ic_domains slabs along the longest axis, the slabs' interfaces last (IC(0) then factors and applies the slabs in parallel), or the particles' own order in one piece"},
    {"ic_domains", SF_PARAM_INTEGER, "", NULL, 0, 1, 64, NULL, "slabs of the cells ordering; when unset, the largest power of 2 <= min(N/1000, 16, L/(10 a)) along the longest side L (a function of the system only: results never depend on the thread count)"},
    {"warm_start", SF_PARAM_CHOICE, "", "previous", 0, 0, 0, "previous|linear", "first guess of each solve: the last solution, or extrapolated linearly in time from the last two"},
    {"skin", SF_PARAM_NUMBER, "a", "0.2", 0, 0, 10, NULL, "neighbour-list skin beyond the largest interaction range"},
};

static const struct sf_component_desc globals = {"scene", "scene", NULL, NULL, "global physical constants and run guards",
                                                 scene_params, N(scene_params)};
static const struct sf_component_desc integrators[] = {
    {"integrator", "verlet", NULL, NULL, "velocity Verlet with particle inertia (LAMMPS nve/sphere order)", verlet_params, N(verlet_params)},
    {"integrator", "overdamped", NULL, NULL, "inertia-free: solve the resistance problem each step", overdamped_params, N(overdamped_params)},
};

size_t sf_catalogue_count(void) { return 1 + sf_flow_count() + N(integrators) + sf_effect_count(); }

const struct sf_component_desc *sf_catalogue_get(size_t i)
{
    if (i == 0) return &globals;
    i--;
    if (i < sf_flow_count()) return &sf_flow_get(i)->about;
    i -= sf_flow_count();
    if (i < N(integrators)) return &integrators[i];
    i -= N(integrators);
    const struct sf_effect_desc *d = sf_effect_get(i);
    return d ? &d->about : NULL;
}

const struct sf_component_desc *sf_catalogue_find(const char *kind, const char *name)
{
    if (!strcmp(kind, "scene")) return !strcmp(name, "scene") ? &globals : NULL;
    if (!strcmp(kind, "flow")) {
        const struct sf_flow_desc *f = sf_flow_find(name);
        return f ? &f->about : NULL;
    }
    if (!strcmp(kind, "effect")) {
        const struct sf_effect_desc *d = sf_effect_find(name);
        return d ? &d->about : NULL;
    }
    for (size_t i = 0; i < N(integrators); i++)
        if (!strcmp(integrators[i].kind, kind) && !strcmp(integrators[i].name, name)) return &integrators[i];
    return NULL;
}
