/* sf_engine: the particle engine behind sf-run — what a tool sees of it.
 *
 * Units (SPEC §0): lengths in a (the small radius), viscosity eta, density
 * rho; "a_small" below is the smallest radius in the frame, and the global
 * lubrication gaps h_c, h_max of the scene are multiplied by it.
 *
 * Life cycle (what sf_run does; a test does the same):
 *
 *   struct sf_engine *e;
 *   sf_engine_create(&e, &scene, &frame, ...);  validates, sets up effects,
 *                                               neighbour list, integrator
 *   sf_engine_start(e, &frame);                 initial forces (or the ones
 *                                               stored in the frame: restart)
 *   while (...) sf_engine_step(e);              one integrator step
 *   sf_engine_info(e, &info);                   step, time, dt, limits, overlap
 *   sf_engine_to_frame(e, &frame);              positions, velocities,
 *                                               stress, checkpoint fields
 *   sf_engine_destroy(e);
 *
 * The engine is opaque here. Its state, the effect and integrator
 * descriptors and the functions they call (pairs, evaluation, motion) are in
 * sf_engine_impl.h, which only the engine, the effects, the integrators and
 * white-box tests include. Effects (common/effects/) and integrators
 * (common/integrators/) register themselves by one line of their list.h.
 */
#ifndef SF_ENGINE_H
#define SF_ENGINE_H

#include <stddef.h>
#include <stdint.h>
#include "sf_err.h"
#include "sf_frame.h"
#include "sf_scene.h"

struct sf_engine;

/* What a tool reads of a running engine (sf_engine_info); the strings live
 * as long as the engine. */
struct sf_engine_info {
    size_t n_particles;
    int64_t step;
    double time;               /* [time] */
    double dt;                 /* [time] the current (or next, adaptive) step */
    double dt_limit;           /* [time] the stability limit dt was checked against (HUGE_VAL: none) */
    const char *dt_limit_by;   /* what sets it */
    double tau_lub;            /* [time] small-small lubrication relaxation time */
    int adaptive_dt;           /* the integrator changes dt every step: run by time, not by steps */
    int threads;
    int rotation;              /* angular velocities carried */
    double max_gradient;       /* [1/time] largest |du_inf/dy| of the imposed flow */
    double max_overlap;        /* [a] largest overlap at the last pair update */
    double a_small;            /* [a] smallest radius */
    double overlap_warn;       /* [a_small] the scene's overlap_warn */
    long n_builds;             /* neighbour-list builds so far */
    const char *integrator;    /* its name */
    const char *status;        /* the integrator's short text for a progress line ("" if none) */
};

/* Set up from a validated scene and an input frame (radius, position needed;
 * velocity, angular_velocity and checkpoint fields used when present).
 * force_unstable: accept dt above the stability limit; dt_override > 0: use
 * this dt. The scene must outlive the engine. */
enum sf_err sf_engine_create(struct sf_engine **e, const struct sf_scene *scene, const struct sf_frame *frame,
                             int force_unstable, double dt_override);
/* First force evaluation, or restore the stored forces (restart). */
enum sf_err sf_engine_start(struct sf_engine *e, const struct sf_frame *frame);
/* Compute the per-particle stress in the following steps (a frame is due). */
void sf_engine_want_stress(struct sf_engine *e, int on);
/* The OpenMP thread count now in use (omp_set_num_threads done by the caller),
 * for the frames' metadata; results do not depend on it. */
void sf_engine_set_threads(struct sf_engine *e, int threads);
/* One step of the integrator, then the overlap check. */
enum sf_err sf_engine_step(struct sf_engine *e);
/* Check x, v, omega, force for NaN/Inf; message names step, particle, quantity. */
enum sf_err sf_engine_check_finite(const struct sf_engine *e);
void sf_engine_info(const struct sf_engine *e, struct sf_engine_info *info);
void sf_engine_destroy(struct sf_engine *e);

/* Write the state into frame (fields position, velocity, [angular_velocity],
 * stress, force, [torque], step, time, LE offset, sf.run.* metadata). */
enum sf_err sf_engine_to_frame(const struct sf_engine *e, struct sf_frame *frame);

/* What a frame sf_engine_to_frame writes carries: whether `key` is a
 * metadata key the engine, a registered effect or this run's integrator
 * writes, and whether `name` is a field it writes (position, velocity,
 * angular_velocity, stress, force, torque, the integrator's checkpoint
 * fields) or one of the particles' identity it keeps (id, species, radius). */
int sf_engine_writes_meta(const struct sf_engine *e, const char *key);
int sf_engine_writes_field(const struct sf_engine *e, const char *name);

/* tau_lub = (2/9)(rho/eta) h_c a_i a_j (a_i+a_j)^2/(a_i^3+a_j^3) (SPEC §2.2). */
double sf_engine_tau_lub(double density, double viscosity, double h_c, double ai, double aj);

#endif
