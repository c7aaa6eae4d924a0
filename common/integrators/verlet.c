/* The velocity-Verlet integrator, in the order of LAMMPS fix nve/sphere
 * (SPEC §2.1):
 *   v_{n+1/2} = v_n + dt/(2m) F_n          (w likewise with T and I = 2/5 m a^2)
 *   x_{n+1}   = x_n + dt v_{n+1/2}         (Lees–Edwards remap of x and v)
 *   F_{n+1}   = F(x_{n+1}, v_{n+1/2})
 *   v_{n+1}   = v_{n+1/2} + dt/(2m) F_{n+1}
 * The checkpoint is (x_{n+1}, v_{n+1}, F_{n+1}, T_{n+1}): the frame's
 * velocity, force and torque fields, so a restart continues bit for bit.
 *
 * Timestep (SPEC §2.2): dt = dt_over_tau_lub * tau_lub unless dt is given.
 * The limit is the smallest inertial limit of the effects that are on
 * (sf_engine_timescales; each effect's `timescale` hook states its own:
 *   tau_lub (caged bound; lubrication),
 *   2/omega_max with omega_max = sqrt(2 Z k / m_small), Z = 6 (contact),
 *   2 tau_d = 2 m / (6 pi eta a_d) (drag; forward-Euler bound b < 2),
 *   2 tau_r = 2 I / (8 pi eta a^3) (lubrication_tangential's rotational drag)),
 * and dt above it is refused unless --force. */
#include "sf_engine_impl.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static enum sf_err verlet_init(struct sf_engine *e, const struct sf_scene_component *c)
{
    struct sf_timescales t;
    sf_engine_timescales(e, &t);
    e->tau_lub = t.tau_lub;
    e->dt_limit = t.inertial;
    snprintf(e->limit_name, sizeof e->limit_name, "%s", t.inertial_by);
    if (e->dt_override > 0) e->dt = e->dt_override;
    else if (sf_scene_is_set(c, "dt")) e->dt = sf_scene_number(c, "dt");
    else e->dt = sf_scene_number(c, "dt_over_tau_lub") * e->tau_lub;
    if (!(e->dt > 0) || !isfinite(e->dt)) return sf_err_set(SF_ERR_USAGE, "dt: expected a positive number, got %g", e->dt);
    if (e->dt > e->dt_limit && !e->force_unstable)
        return sf_err_set(SF_ERR_USAGE,
                          "dt = %g is above the stability limit %g set by %s (dt/tau_lub = %.3g, tau_lub = %.4g); "
                          "use --force to run anyway",
                          e->dt, e->dt_limit, e->limit_name, e->dt / e->tau_lub, e->tau_lub);
    return SF_OK;
}

static enum sf_err verlet_start(struct sf_engine *e, const struct sf_frame *frame, int restart)
{
    (void)frame;
    if (!restart) sf_engine_forces(e);
    return SF_OK;
}

static void kick_ws(struct sf_engine *e)
{
    const size_t n = e->n;
    const double hdt = 0.5 * e->dt;
    double *restrict v = e->v;
    const double *restrict f = e->force, *restrict im = e->inv_mass;
#pragma omp for schedule(static)
    for (size_t i = 0; i < n; i++) {
        double s = hdt * im[i];
        for (int d = 0; d < 3; d++) v[3 * i + d] += s * f[3 * i + d];
    }
    if (!e->rotation) return;
    double *restrict w = e->omega;
    const double *restrict t = e->torque, *restrict ii = e->inv_inertia;
#pragma omp for schedule(static)
    for (size_t i = 0; i < n; i++) {
        double r = hdt * ii[i];
        for (int d = 0; d < 3; d++) w[3 * i + d] += r * t[3 * i + d];
    }
}

static void kick(struct sf_engine *e) { SF_OMP_REGION(sf_omp_team(e->n), kick_ws(e)); }

static enum sf_err verlet_step(struct sf_engine *e)
{
    kick(e);
    sf_engine_advance(e, e->dt, e->v);
    enum sf_err err = sf_engine_update_pairs(e);
    if (err) return err;
    sf_engine_forces(e);
    kick(e);
    e->step++;
    e->time = e->origin_time + (double)(e->step - e->origin_step) * e->dt;
    return SF_OK;
}

static const struct sf_param_desc params[] = {
    {"dt", SF_PARAM_NUMBER, "time", NULL, 0, 1e-300, HUGE_VAL, NULL, "timestep; when unset, dt = dt_over_tau_lub * tau_lub"},
    {"dt_over_tau_lub", SF_PARAM_NUMBER, "", "0.2", 0, 1e-6, 100, NULL, "timestep as a fraction of the small-small lubrication time"},
    {"skin", SF_PARAM_NUMBER, "a", "0.2", 0, 0, 10, NULL, "neighbour-list skin beyond the largest interaction range"},
    {"sort_every", SF_PARAM_INTEGER, "", "10000", 0, 0, 1e9, NULL, "steps between spatial reorderings of the particles in memory (Morton order of cells, for cache locality; frames keep the input's order); 0: never"},
};

const struct sf_integrator_desc sf_integrator_verlet = {
    .about = {"integrator", "verlet", NULL, NULL, "velocity Verlet with particle inertia (LAMMPS nve/sphere order)", params,
              sizeof params / sizeof *params},
    .init = verlet_init, .start = verlet_start, .step = verlet_step, .to_frame = NULL, .free = NULL,
};
