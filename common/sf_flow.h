/* sf_flow: the imposed fluid velocity u_inf(y) = u(y) x of a scene's flow
 * section, and its gradient. y is the wrapped coordinate in [0, Ly).
 *   shear       u = shear_rate (y - Ly/2)          (Lees–Edwards; mean zero)
 *   kolmogorov  u = amplitude sin(2 pi y / Ly)
 *   sin3        u = amplitude sin^3(2 pi y / Ly)
 *   table       u = scale * periodic linear interpolation of (y, u) rows
 *   harmonics   u = amplitude sum_m A_m sin(2 pi n_m y / Ly + P_m)   (modes "N:A[:P],...")
 *   rest        u = 0
 */
#ifndef SF_FLOW_H
#define SF_FLOW_H

#include "sf_err.h"
#include "sf_parse.h"
#include "sf_scene.h"

enum sf_flow_kind { SF_FLOW_REST = 0, SF_FLOW_SHEAR, SF_FLOW_KOLMOGOROV, SF_FLOW_SIN3, SF_FLOW_TABLE, SF_FLOW_HARMONICS };

struct sf_flow {
    enum sf_flow_kind kind;
    double Ly;          /* [a] */
    double rate;        /* shear: shear rate [1/time]; kolmogorov/sin3: amplitude [a/time]; table: scale */
    size_t n_table;
    double *table_y;    /* [a] sorted, in [0, Ly) */
    double *table_u;    /* [a/time] */
    int n_modes;        /* harmonics: the modes, amplitudes relative to rate */
    struct sf_harmonic modes[SF_MAX_HARMONICS];
};

/* From a parsed scene. Table files are read here (errors name the file and line). */
enum sf_err sf_flow_from_scene(struct sf_flow *flow, const struct sf_scene *scene, double Ly);
/* Direct construction (tests, sf-predict). For SF_FLOW_TABLE use sf_flow_set_table. */
void sf_flow_init(struct sf_flow *flow, enum sf_flow_kind kind, double rate, double Ly);
enum sf_err sf_flow_set_table(struct sf_flow *flow, size_t n, const double *y, const double *u, const char *source);
/* SF_FLOW_HARMONICS: the modes from their text form (sf_parse_harmonics). */
enum sf_err sf_flow_set_harmonics(struct sf_flow *flow, const char *modes, const char *what);
void sf_flow_free(struct sf_flow *flow);

double sf_flow_velocity(const struct sf_flow *flow, double y);  /* [a/time] */
double sf_flow_gradient(const struct sf_flow *flow, double y);  /* [1/time] */
/* Largest |du/dy| over y (for Stokes-number estimates). */
double sf_flow_max_gradient(const struct sf_flow *flow);
const char *sf_flow_name(enum sf_flow_kind kind);

#endif
