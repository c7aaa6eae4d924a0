/* sf_engine_impl.h: the engine's inside, for the engine itself
 * (sf_engine.c, sf_engine_core.c), the effects (common/effects/), the
 * integrators (common/integrators/), their registries and white-box unit
 * tests. Tools see only sf_engine.h (life cycle and struct sf_engine_info).
 * The state is a plain struct read directly by the hot loops (no accessor
 * calls between an effect and the positions it sums over).
 *
 * What effects see: struct sf_pair and the pair list, struct sf_eval,
 * sf_pair_virial, sf_engine_u_inf/omega_inf_z, struct sf_timescales.
 * What integrators see: sf_engine_advance, sf_engine_update_pairs,
 * sf_engine_eval, sf_engine_forces, sf_engine_timescales, and
 * sf_engine_save_motion/restore_motion/invalidate_pairs for a trial move.
 *
 * Force evaluation is split by class, so that an integrator can treat the
 * velocity-independent forces and the velocity-linear resistance separately:
 *
 *   SF_EFFECT_CONSERVATIVE  forces that depend on positions only (contact)
 *   SF_EFFECT_RESISTIVE     forces linear in the velocities (lubrication,
 *                           tangential lubrication, drag); they act on the
 *                           velocities relative to the imposed flow / the
 *                           Lees–Edwards image velocities.
 *
 *   sf_engine_update_pairs(e)     rebuild the Verlet list if the skin is
 *                                 exhausted (or sf_engine_invalidate_pairs
 *                                 asked for it), then recompute the active pairs
 *                                 (every pair with gap < range) from the
 *                                 current positions; call after positions move
 *   sf_engine_eval(e, classes, v, omega, affine, f, t, stress)
 *                                 f (3n), t (3n, or NULL when e->rotation is 0)
 *                                 and stress (9n, or NULL) are zeroed and then
 *                                 receive the forces of every effect in
 *                                 `classes`, evaluated with the velocities v
 *                                 (3n) and omega (3n or NULL). With affine = 1
 *                                 the imposed flow enters as usual (drag
 *                                 toward u_inf, LE image velocity shift in the
 *                                 pair relative velocity). With affine = 0 the
 *                                 imposed flow is set to zero (u_inf = 0,
 *                                 omega_inf = 0, no LE velocity shift): the
 *                                 result is then exactly -R v, the resistance
 *                                 matrix times v — the mat-vec an overdamped
 *                                 solver needs. So for the resistive class
 *                                 F(v) = -R (v - v_inf), and
 *                                 eval(affine=1, v) - eval(affine=0, v) = R v_inf.
 *   e->external_force (3n)        optional extra force, NULL by default; it is
 *                                 added by sf_engine_forces (tests use it)
 *   sf_engine_forces(e)           e->force/e->torque (and e->stress when
 *                                 e->want_stress) from everything, with e->v
 *   sf_engine_advance(e, dt, v)   x += dt v, Lees–Edwards remap of positions and
 *                                 velocities (e->v and, if distinct, v), LE
 *                                 offset advanced to the new time, displacement
 *                                 bookkeeping for the Verlet skin; does NOT
 *                                 update pairs or time.
 *
 * Pairs: e->pairs holds, for particle i, the entries
 * pairs[pair_start[i] .. pair_start[i] + pair_count[i]) — every j with gap
 * h_ij < e->range (a full list: the pair appears once from each side), in
 * increasing j. r_ij = r_i - (r_j + image shift); n points from j to i. The
 * velocity of j's image is v_j + image * e->le_velocity x. Each particle sums
 * its own pair forces in this fixed order, so results do not depend on the
 * thread count, and the force of a pair seen from j is bitwise the negative of
 * the one seen from i (F_ji = -F_ij exactly). An effect with pair_once = 1
 * uses this to compute each pair once: from the entry with j > i into
 * e->pair_work[SF_PAIR_WORK * (active_start[i] + q) ...]; the entry with
 * j < i finds that slot at pair_mirror[active_start[i] + q] and negates
 * (bitwise what computing it from that side gives), then each particle sums
 * its entries in list order as before.
 *
 * An integrator may keep private state in e->integrator_state, and may add
 * checkpoint fields of its own in to_frame/start.
 *
 * Which object needs which (from `nm` of build/common; an arrow points to
 * what is used; no object reaches itself back):
 *
 *   tools/sf-run -> sf_run (loop, checkpoints, replay) -> sf_engine, sf_io, sf_meta
 *   sf_engine (life cycle, to_frame) -> sf_effect, sf_integrator (registries),
 *                                       sf_flow_registry, sf_scene, sf_engine_core
 *   sf_scene (parser + catalogue) -> sf_effect, sf_integrator, sf_flow_registry,
 *                                    sf_scene_globals, sf_scene_value
 *   sf_effect -> effects/NAME;  sf_integrator -> integrators/NAME;  sf_flow_registry -> flows/NAME
 *   effects/NAME, integrators/NAME -> sf_engine_core, sf_scene_value (, sf_meta, sf_flow)
 *   flows/NAME -> sf_flow (tables, harmonics), sf_scene_value
 *   sf_engine_core (pairs, evaluation, motion, sf_engine_meta) -> sf_neighbor, sf_flow, sf_meta
 *
 * Before issue 12 item 2, sf_engine <-> sf_effect <-> effects/integrators,
 * sf_scene <-> sf_catalogue <-> the registries and sf_flow <-> flows/NAME were
 * one cycle: the registries lived beside what their entries call. */
#ifndef SF_ENGINE_IMPL_H
#define SF_ENGINE_IMPL_H

#include <math.h>
#include <omp.h>
#include <stddef.h>
#include <stdint.h>
#include "sf_engine.h"
#include "sf_err.h"
#include "sf_flow.h"
#include "sf_frame.h"
#include "sf_meta.h"
#include "sf_scene.h"

struct sf_neighbor;

enum { SF_EFFECT_CONSERVATIVE = 1, SF_EFFECT_RESISTIVE = 2, SF_EFFECT_ALL = 3 };
/* The checkpoint field of the particle order (i32 x1, written while sorting
 * is on): the engine's particle k is the frame's particle engine_order[k]. */
#define SF_ENGINE_FIELD_ORDER "engine_order"
/* Scratch doubles per active pair entry in e->pair_work. */
#define SF_PAIR_WORK 9
/* Loops over fewer particles than this run on one thread (OpenMP start-up
 * costs more than it saves, and the result does not depend on it). */
#ifndef SF_OMP_MIN
#define SF_OMP_MIN 256
#endif
/* Whether work over n items should start a team of threads. With one thread
 * a parallel region still costs libgomp a futex system call at each barrier
 * (its own and those of the worksharing loops inside): hundreds per
 * overdamped step, 7-8% of a one-thread run's CPU as system time. */
static inline int sf_omp_team(size_t n) { return n >= SF_OMP_MIN && omp_get_max_threads() > 1; }
/* CALL (code whose loops are orphaned worksharing constructs) in a parallel
 * region when TEAM, else called directly: worksharing outside any region
 * runs serially, with no barrier and no system call. Either way the same
 * operations in the same order, so the results are bitwise the same. */
#define SF_OMP_REGION(team, call)                                                                                      \
    do {                                                                                                               \
        if (team) {                                                                                                    \
            _Pragma("omp parallel") call;                                                                              \
        } else {                                                                                                       \
            call;                                                                                                      \
        }                                                                                                              \
    } while (0)

/* One interacting pair seen from particle i. */
struct sf_pair {
    int32_t j;
    int32_t image;   /* y image of j: r_j is shifted by image*(le_offset, Ly, 0) */
    double n[3];     /* unit vector from j's image to i */
    double r;        /* [a] |r_ij| (>= 1e-12 a; see SPEC §7) */
    double gap;      /* [a] h = |r_ij| - (a_i + a_j), < 0 in contact */
};

/* Arguments of an effect's compute function. */
struct sf_eval {
    const double *v;       /* [a/time] 3n velocities */
    const double *omega;   /* [1/time] 3n angular velocities or NULL */
    int affine;            /* 1: imposed flow included; 0: resistance only (see above) */
    double *f;             /* 3n forces, added to */
    double *t;             /* 3n torques or NULL, added to */
    double *stress;        /* 9n per-particle Pi_i = 1/2 sum r_ij (x) F_ij, or NULL */
};

/* The pair effects' shared stress term: add 1/2 r_ij (x) F_ij (F seen from i)
 * to a particle's 9-component sum S (SPEC §1.5). */
static inline void sf_pair_virial(double S[9], const struct sf_pair *p, const double F[3])
{
    double hr = 0.5 * p->r;
    for (int a = 0; a < 3; a++) {
        double ra = hr * p->n[a];
        for (int b = 0; b < 3; b++) S[3 * a + b] += ra * F[b];
    }
}

/* What the switched-on effects tell the integrators about time scales, for
 * two small particles (radius a_small) in contact. sf_engine_timescales
 * fills it: defaults first, then every effect's `timescale` hook in scene
 * order. */
struct sf_timescales {
    double a;            /* [a] a_small (input) */
    double mass;         /* [rho*a^3] 4/3 pi rho a_small^3 (input) */
    double tau_lub;      /* [time] small-small lubrication time; the default is
                            that of h_c = 0.001 a, the lubrication effect sets its own */
    double inertial;     /* [time] smallest limit of an explicit inertial step (HUGE_VAL: none) */
    char inertial_by[64]; /* what sets it ("none" when nothing does) */
    double stiffness;    /* [eta*a/time] summed contact stiffness k */
    double resistance;   /* [eta*a] summed resistance of the pair's relative motion
                            along the line of centres, in contact (explicit overdamped bound) */
};
/* Lower t->inertial to value (named by) when it is smaller. */
static inline void sf_timescales_limit(struct sf_timescales *t, double value, const char *by)
{
    if (value < t->inertial) {
        t->inertial = value;
        size_t k = 0;
        for (; by[k] && k + 1 < sizeof t->inertial_by; k++) t->inertial_by[k] = by[k];
        t->inertial_by[k] = '\0';
    }
}

/* A key an effect writes into every frame's metadata: the scene parameter's
 * value (numbers as %.17g, other types as their text) while the effect is
 * on, else `off`. */
struct sf_effect_meta {
    const char *key;     /* e.g. "sf.run.h_c" */
    const char *param;   /* the parameter of the effect's table */
    const char *off;     /* written while the effect is off */
};

/* An effect (common/effects/NAME.c), registered by one SF_EFFECT(NAME) line in
 * common/effects/list.h. `about` is its catalogue entry: the scene is
 * validated against its parameter table, and `sf-run --list-effects` and
 * man/sf-effects.7 print it. */
struct sf_effect_desc {
    struct sf_component_desc about; /* kind "effect", name, slot, requires, purpose, parameters */
    int classes;          /* SF_EFFECT_CONSERVATIVE or SF_EFFECT_RESISTIVE */
    int pairwise;         /* acts on pairs */
    int torque;           /* makes torques: rotation is carried when on */
    int pair_once;        /* computes each pair once into e->pair_work (needs e->pair_mirror) */
    /* Read parameters, allocate state; set *range to the largest gap [a] at
     * which the effect acts (pair effects; 0 = contact only). */
    enum sf_err (*init)(void **state, const struct sf_scene_component *c, const struct sf_engine *e, double *range);
    void (*compute)(const void *state, const struct sf_engine *e, const struct sf_eval *ev);
    void (*free)(void *state);
    /* Optional, resistive effects (the overdamped preconditioner): add each
     * particle's diagonal block of the resistance matrix R (F = -R v with
     * affine = 0) to blocks[w*w*i ...], row-major, w = 6 when e->rotation
     * (unknowns u_x u_y u_z w_x w_y w_z), else w = 3. NULL: not included in
     * the preconditioner (the solve stays exact, only slower). */
    void (*diagonal)(const void *state, const struct sf_engine *e, double *blocks);
    /* Optional, resistive pair effects (the overdamped assembled matrix): add
     * the off-diagonal block R_ij of every pair entry q of particle i (the
     * coupling of i's force/torque to j's velocity/angular velocity, with the
     * sign of R) to blocks[w*w*(pair_start[i] + q) ...], row-major, w as for
     * `diagonal`. A pair effect without it makes the overdamped solver fall
     * back to the matrix-free product (exact, only slower). */
    void (*offdiagonal)(const void *state, const struct sf_engine *e, double *blocks);
    /* Optional: this effect's part of the timestep limits (sf_timescales_limit
     * for the inertial one, added stiffness or resistance, tau_lub). An
     * effect without it limits nothing. */
    void (*timescale)(const void *state, const struct sf_engine *e, struct sf_timescales *t);
    /* Keys written into every frame (whether the effect is on or off), in order. */
    const struct sf_effect_meta *meta;
    size_t n_meta;
};
/* The registered effects (common/sf_effect.c, from common/effects/list.h),
 * in list order. */
size_t sf_effect_count(void);
const struct sf_effect_desc *sf_effect_get(size_t i);
const struct sf_effect_desc *sf_effect_find(const char *name);

/* An integrator (common/integrators/NAME.c), registered by one
 * SF_INTEGRATOR(NAME) line in common/integrators/list.h. `about` is its
 * catalogue entry (kind "integrator", name, purpose, parameter table): the
 * scene's integrator section is validated against it, `sf-run --list-effects`
 * and man/sf-effects.7 print it, and the engine writes its name into every
 * frame (sf.run.integrator). */
struct sf_integrator_desc {
    struct sf_component_desc about;
    /* Read parameters, choose dt (e->dt), check limits (SF_ERR_USAGE unless
     * e->force_unstable). Called once after the engine is set up. */
    enum sf_err (*init)(struct sf_engine *e, const struct sf_scene_component *c);
    /* First forces. restart = 1 when the frame carried checkpoint data. */
    enum sf_err (*start)(struct sf_engine *e, const struct sf_frame *frame, int restart);
    enum sf_err (*step)(struct sf_engine *e);
    /* Extra checkpoint fields / metadata (may be NULL). */
    enum sf_err (*to_frame)(const struct sf_engine *e, struct sf_frame *frame);
    void (*free)(struct sf_engine *e);
    /* The metadata keys to_frame writes (and start reads back), through
     * sf_meta_set_* / sf_meta_get_* with these descriptors. */
    const struct sf_meta_desc *meta;
    size_t n_meta;
    /* The checkpoint fields to_frame may write. */
    const char *const *fields;
    size_t n_fields;
    /* The engine reorders its particles (sf_engine_sort): move every
     * per-particle array the integrator keeps from one step to the next so
     * that its new entry k is its old entry from[k] (sf_engine_permute does
     * one array). May be NULL when the integrator keeps none. Its to_frame
     * writes per-particle fields in the frame's order (sf_engine_scatter)
     * and its start reads them back with sf_engine_gather. */
    enum sf_err (*permute)(struct sf_engine *e, const int32_t *from, double *scratch);
};
/* The registered integrators (common/sf_integrator.c, from
 * common/integrators/list.h), in list order; the first is a scene's default. */
size_t sf_integrator_count(void);
const struct sf_integrator_desc *sf_integrator_get(size_t i);
const struct sf_integrator_desc *sf_integrator_find(const char *name);

struct sf_effect_instance {
    const struct sf_effect_desc *desc;
    const struct sf_scene_component *component;
    void *state;
    double range;
};

struct sf_engine {
    /* geometry */
    size_t n;
    double box[3];               /* [a] */
    int lees_edwards;            /* 1 for the shear flow */
    double le_offset;            /* [a] in [0, Lx) */
    double shear_rate;           /* [1/time] LE shear rate (0 otherwise) */
    double le_velocity;          /* [a/time] shear_rate * Ly: velocity of the image above */
    /* physics */
    const struct sf_scene *scene;
    struct sf_flow flow;
    double viscosity;            /* [eta] */
    double density;              /* [rho] */
    double a_small;              /* [a] smallest radius */
    double overlap_warn, overlap_abort; /* [a_small] */
    /* per particle */
    double *radius;              /* n */
    double *mass, *inv_mass;     /* n */
    double *inv_inertia;         /* n, or NULL without rotation */
    double *x, *v;               /* 3n [a], [a/time] */
    double *omega;               /* 3n [1/time] or NULL */
    double *force, *torque;      /* 3n, torque NULL without rotation */
    double *stress;              /* 9n, valid after a force evaluation with want_stress */
    double *external_force;      /* 3n or NULL */
    int rotation;                /* angular velocities carried and integrated */
    int want_stress;             /* compute stress in the next sf_engine_forces */
    /* effects */
    size_t n_effects;
    struct sf_effect_instance *effects;
    double range;                /* [a] largest interaction gap over pair effects */
    int has_pair_effects;
    int pair_once;               /* an effect uses pair_mirror / pair_work */
    /* neighbours and active pairs */
    double skin;                 /* [a] */
    int pairs_invalid;           /* the next sf_engine_update_pairs rebuilds the list (sf_engine_invalidate_pairs) */
    struct sf_neighbor *neighbor;
    size_t *pair_start;          /* n + 1 */
    int32_t *pair_count;         /* n */
    struct sf_pair *pairs;
    size_t pair_capacity;
    double *disp;                /* 3n non-affine displacement since the last rebuild */
    double time_since_build;
    long n_builds;
    double max_overlap;          /* [a] largest overlap at the last pair update */
    /* compute-once pair forces (effects with pair_once; see "Pairs" above) */
    size_t *active_start;        /* n + 1: entry q of particle i has active index active_start[i] + q */
    size_t *pair_mirror;         /* per active index of an entry with j < i: the active index of the
                                    same pair seen from j (the entry with j > i computes it) */
    double *pair_work;           /* SF_PAIR_WORK doubles per active index, scratch for effects */
    int32_t *pair_cursor;        /* n, scratch of the mirror computation */
    size_t active_capacity;
    /* imposed flow at the positions of the last pair update (non-shear flows):
     * 3n of (y, u_inf, omega_inf_z); sf_engine_u_inf uses an entry while y is unchanged */
    double *flow_cache;
    /* time */
    int64_t step;
    double time;
    double dt;
    int64_t origin_step;         /* time = origin_time + (step - origin_step) * dt */
    double origin_time;
    /* integrator */
    const struct sf_integrator_desc *integrator;
    const struct sf_scene_component *integrator_component;
    void *integrator_state;
    int force_unstable;          /* --force: accept dt above the stability limit */
    double tau_lub;              /* [time] small-small lubrication relaxation time */
    double dt_limit;             /* [time] the limit dt was checked against */
    char limit_name[64];         /* what sets dt_limit */
    double dt_override;          /* > 0: use this dt (sf-run --dt) */
    int threads;
    /* spatial order (sf_engine_sort): every per-particle array holds the
     * particles in the order of their cells (Morton order of the
     * neighbour-list cells), so that a pair walk reads memory close to where
     * it last read; what a user sees stays in the frame's order */
    long sort_every;             /* steps between reorderings (at the start of a step with step % sort_every == 0), 0 = off */
    int32_t *order;              /* n: the engine's particle k is the frame's particle order[k] */
    long n_sorts;                /* reorderings so far (this process) */
    int64_t sort_step;           /* the step of the last reordering (INT64_MIN: none) */
    int adaptive_dt;             /* 1: the integrator changes e->dt every step (overdamped):
                                    run by time, not by a step count */
    char integrator_status[128]; /* short text for the progress line, e.g. solver iterations */
};

/* ---- what effects and integrators call (sf_engine_core.c) ---- */

/* x wrapped into [0, L). */
static inline double sf_engine_wrap(double x, double L)
{
    if (x >= 0 && x < L) return x;
    x = fmod(x, L);
    if (x < 0) x += L;
    if (x >= L) x -= L;
    if (x < 0) x = 0;
    return x;
}

enum sf_err sf_engine_update_pairs(struct sf_engine *e);
void sf_engine_eval(const struct sf_engine *e, int classes, const double *v, const double *omega, int affine,
                    double *f, double *t, double *stress);
void sf_engine_forces(struct sf_engine *e);
void sf_engine_advance(struct sf_engine *e, double dt, double *v);
/* Imposed velocity / vorticity at particle i (its wrapped y). */
double sf_engine_u_inf(const struct sf_engine *e, size_t i);
double sf_engine_omega_inf_z(const struct sf_engine *e, size_t i);
/* The time scales of the effects that are on (see struct sf_timescales). */
void sf_engine_timescales(const struct sf_engine *e, struct sf_timescales *t);

/* A move an integrator tries and takes back (the Heun predictor): the
 * positions, the Lees–Edwards offset and the neighbour-list bookkeeping. */
struct sf_engine_motion {
    double *x;               /* 3n [a] */
    double *disp;            /* 3n [a] displacement since the last rebuild */
    double le_offset;        /* [a] */
    double time_since_build; /* [time] */
    long n_builds;
};
enum sf_err sf_engine_motion_alloc(const struct sf_engine *e, struct sf_engine_motion *m);
void sf_engine_motion_free(struct sf_engine_motion *m);
void sf_engine_save_motion(const struct sf_engine *e, struct sf_engine_motion *m);
/* Positions and offset as saved; the skin bookkeeping as saved when the list
 * was not rebuilt since, else the list is invalidated (the next
 * sf_engine_update_pairs rebuilds it at the restored positions). Velocities
 * are the integrator's. */
void sf_engine_restore_motion(struct sf_engine *e, const struct sf_engine_motion *m);
/* Make the next sf_engine_update_pairs rebuild the neighbour list. */
void sf_engine_invalidate_pairs(struct sf_engine *e);

/* The particle order. The engine's arrays hold its particles in its own
 * order (e->order maps it to the frame's); frames are always in the frame's
 * (the input's) order. sf_engine_scatter copies an engine array of `comps`
 * doubles per particle into frame order, sf_engine_gather a frame array into
 * engine order. sf_engine_permute reorders one engine array in place so that
 * its new entry k is its old entry from[k] (scratch: comps * n doubles).
 * sf_engine_sort puts the particles into cell order now (sf_engine_step does
 * it every e->sort_every steps): every array of the engine and, through its
 * permute hook, of the integrator follows; the neighbour list is rebuilt at
 * the next sf_engine_update_pairs. Deterministic: a function of the
 * positions, the radii and the current order only. */
void sf_engine_scatter(const struct sf_engine *e, const double *src, double *dst, int comps);
void sf_engine_gather(const struct sf_engine *e, const double *src, double *dst, int comps);
void sf_engine_permute(const struct sf_engine *e, const int32_t *from, double *a, int comps, double *scratch);
/* sf_engine_permute on every per-particle array of the engine itself (not
 * the order, not the pair arrays, not the integrator's); scratch: 9n doubles. */
void sf_engine_permute_particles(struct sf_engine *e, const int32_t *from, double *scratch);
enum sf_err sf_engine_sort(struct sf_engine *e);

/* The keys the engine writes into every frame (sf_engine_to_frame), in
 * order; indices SF_ENGINE_META_*. */
enum {
    SF_ENGINE_META_INTEGRATOR, SF_ENGINE_META_DT, SF_ENGINE_META_TAU_LUB, SF_ENGINE_META_DT_OVER_TAU_LUB,
    SF_ENGINE_META_DT_LIMIT, SF_ENGINE_META_DT_LIMIT_BY, SF_ENGINE_META_ORIGIN_STEP, SF_ENGINE_META_ORIGIN_TIME,
    SF_ENGINE_META_THREADS, SF_ENGINE_META_SKIN, SF_ENGINE_META_A_SMALL, SF_ENGINE_META_ROTATION,
    SF_ENGINE_META_MAX_OVERLAP, SF_ENGINE_META_SORT_EVERY, SF_ENGINE_META_COUNT
};
extern const struct sf_meta_desc sf_engine_meta[SF_ENGINE_META_COUNT];
/* The run's time origin (e->origin_step, e->origin_time) from the frame's
 * sf.run.origin_step and sf.run.origin_time when it has both (SF_EOF when
 * not; SF_ERR_FORMAT naming the key when one is not a number). */
enum sf_err sf_engine_read_origin(struct sf_engine *e, const struct sf_frame *frame);

#endif
