/* sf_flow: the imposed fluid velocity u_inf(y) = u(y) x of a scene's flow
 * section, and its gradient. y is the wrapped coordinate in [0, Ly).
 *
 * Each flow is one file, common/flows/NAME.c, exporting a descriptor (its
 * catalogue entry with the parameter table, u(y), du/dy, max |du/dy|, an
 * optional setup for parameters beyond the rate), registered by one line of
 * common/flows/list.h:
 *   shear       u = shear_rate (y - Ly/2)          (Lees–Edwards; mean zero)
 *   kolmogorov  u = amplitude sin(2 pi y / Ly)
 *   sin3        u = amplitude sin^3(2 pi y / Ly)
 *   harmonics   u = amplitude sum_m A_m sin(2 pi n_m y / Ly + P_m)   (modes "N:A[:P],...")
 *   table       u = scale * periodic linear interpolation of (y, u) rows
 *   rest        u = 0
 */
#ifndef SF_FLOW_H
#define SF_FLOW_H

#include "sf_err.h"
#include "sf_parse.h"
#include "sf_scene.h"

struct sf_flow;

struct sf_flow_desc {
    struct sf_component_desc about; /* kind "flow", name, purpose, parameters */
    const char *rate_param;  /* the parameter held in sf_flow.rate (NULL: none, rate 0) */
    const char *shape_param; /* the parameter that fixes the shape beyond the rate (modes, file), or NULL */
    const char *forcing;     /* its name as an sf-predict --forcing shape ("sin"), or NULL */
    int lees_edwards;        /* imposed by Lees–Edwards boundaries (shear) */
    int homogeneous;         /* du/dy is the same everywhere: a homogeneous-flow table (sf-bin kind) */
    int at_rest;             /* u = 0 everywhere: nothing to evaluate */
    int direct;              /* cheap enough that the engine evaluates it at every use, uncached */
    /* Optional: read the parameters beyond the rate (table file, modes); the
     * flow is initialised with the rate already. */
    enum sf_err (*setup)(struct sf_flow *flow, const struct sf_scene_component *c);
    double (*velocity)(const struct sf_flow *flow, double y);  /* [a/time] */
    double (*gradient)(const struct sf_flow *flow, double y);  /* [1/time] */
    double (*max_gradient)(const struct sf_flow *flow);        /* [1/time] largest |du/dy| over y */
};

#define SF_FLOW(name) extern const struct sf_flow_desc sf_flow_##name;
#include "flows/list.h"
#undef SF_FLOW

/* The registered flows (common/flows/list.h), in list order. */
size_t sf_flow_count(void);
const struct sf_flow_desc *sf_flow_get(size_t i);
const struct sf_flow_desc *sf_flow_find(const char *name);

struct sf_flow {
    const struct sf_flow_desc *desc;
    double Ly;          /* [a] */
    double rate;        /* the rate parameter: shear rate [1/time], amplitude [a/time], table scale */
    size_t n_table;
    double *table_y;    /* [a] sorted, in [0, Ly) */
    double *table_u;    /* [a/time] */
    int n_modes;        /* harmonics: the modes, amplitudes relative to rate */
    struct sf_harmonic modes[SF_MAX_HARMONICS];
};

/* From a parsed scene. Table files are read here (errors name the file and line). */
enum sf_err sf_flow_from_scene(struct sf_flow *flow, const struct sf_scene *scene, double Ly);
/* Direct construction (tests, sf-predict). For sf_flow_table use sf_flow_set_table. */
void sf_flow_init(struct sf_flow *flow, const struct sf_flow_desc *desc, double rate, double Ly);
enum sf_err sf_flow_set_table(struct sf_flow *flow, size_t n, const double *y, const double *u, const char *source);
/* Read a 'y u' table file into a table flow (sf_flow_init'ed: its Ly is
 * the period): two numbers a row, y increasing in [0, Ly], rows at 0 and Ly
 * agreeing (one point). sf-run's table flow and sf-predict --forcing. */
enum sf_err sf_flow_read_table(struct sf_flow *flow, const char *path);
/* sf_flow_harmonics: the modes from their text form (sf_parse_harmonics). */
enum sf_err sf_flow_set_harmonics(struct sf_flow *flow, const char *modes, const char *what);
void sf_flow_free(struct sf_flow *flow);

double sf_flow_velocity(const struct sf_flow *flow, double y);  /* [a/time] */
double sf_flow_gradient(const struct sf_flow *flow, double y);  /* [1/time] */
/* Largest |du/dy| over y (for Stokes-number estimates). */
double sf_flow_max_gradient(const struct sf_flow *flow);
/* The flow that sf-predict's --forcing calls `name` ("sin"), or NULL. */
const struct sf_flow_desc *sf_flow_forcing(const char *name);
/* The names of the registered flows that pass `keep` (NULL: all), as
 * "a, b or c" (last = " or ") or "a, b, c" (last = ", "), into buf. */
const char *sf_flow_names(char *buf, size_t size, int (*keep)(const struct sf_flow_desc *), const char *last);

#endif
