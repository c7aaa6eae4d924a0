/* lubrication_tangential: the log-singular shear lubrication with torques,
 * and the rotational Stokes drag it makes necessary (SPEC §1.2):
 *   w_ij  = (I - n n) [u_i - u_j - (a_i w_i + a_j w_j) x n]
 *   c_t   = 6 pi eta (4/15) a_i a_j (2a_i^2 + a_i a_j + 2a_j^2)/(a_i + a_j)^3 ln(1/xi_eff)
 *   xi_eff = 2 h_eff / (a_i + a_j),  h_eff = max(h, h_c),  acts for h <= h_max
 *   F_ij = -c_t w_ij,  T_i = -a_i n x F_ij
 *   T^d_i = -8 pi eta a_i^3 (w_i - w_inf),  w_inf = -1/2 du_inf/dy z
 * pump on: T_i += -c_p (I - n n)(w_i - w_j), c_p = 8 pi eta (2/5) a_i^2 a_j^2/(a_i + a_j) ln(1/xi_eff)
 * (sf's symmetric form of the Y^C term; equal spheres: 8 pi eta a^3 (1/5) ln(1/xi)).
 * h_c and h_max are those of the lubrication effect (required). Radii enter
 * through min/max so that both sides of a pair compute bitwise-equal
 * coefficients. Resistive class; adds 1/2 r_ij (x) F_ij to the stress. */
#include "sf_engine_impl.h"

#include <math.h>
#include <stdlib.h>

struct tangential { double h_c, h_max, eta; int pump; };

static enum sf_err init(void **state, const struct sf_scene_component *c, const struct sf_engine *e, double *range)
{
    const struct sf_scene_component *lub = sf_scene_effect(e->scene, "lubrication");
    if (!lub) return sf_err_set(SF_ERR_USAGE, "effect lubrication_tangential needs effect lubrication");
    struct tangential *s = malloc(sizeof *s);
    if (!s) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    s->h_c = sf_scene_number(lub, "h_c") * e->a_small;
    s->h_max = sf_scene_number(lub, "h_max") * e->a_small;
    s->eta = e->viscosity;
    s->pump = sf_scene_number(c, "pump") != 0;
    *range = s->h_max;
    *state = s;
    return SF_OK;
}

/* c_t and (pump on, else 0) c_p of a pair: the one place the force, the
 * diagonal and the off-diagonal blocks take them from (symmetric in i, j) */
struct coeff { double ct, cp; };
static inline struct coeff coefficients(const struct tangential *s, double ai, double aj, double gap)
{
    const double ct0 = 6 * M_PI * s->eta * 4.0 / 15.0, cp0 = 8 * M_PI * s->eta * 2.0 / 5.0;
    const double lo = ai < aj ? ai : aj, hi = ai < aj ? aj : ai;
    const double sum = lo + hi;
    double h = gap > s->h_c ? gap : s->h_c;
    double lg = log(sum / (2 * h));
    struct coeff c = {ct0 * lo * hi * (2 * lo * lo + lo * hi + 2 * hi * hi) / (sum * sum * sum) * lg, 0.0};
    if (s->pump) c.cp = cp0 * lo * lo * hi * hi / sum * lg;
    return c;
}

/* B += uu P, uw [n]x, wu [n]x, ww P on the four 3x3 parts of a 6x6 block */
static inline void add_block(double *B, const double *nn, double uu, double uw, double wu, double ww)
{
    const double X[9] = {0, -nn[2], nn[1], nn[2], 0, -nn[0], -nn[1], nn[0], 0};
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            double P = (a == b) - nn[a] * nn[b];
            B[6 * a + b] += uu * P;
            B[6 * a + 3 + b] += uw * X[3 * a + b];
            B[6 * (3 + a) + b] += wu * X[3 * a + b];
            B[6 * (3 + a) + 3 + b] += ww * P;
        }
}

static void cross(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* Each pair once, from the side with j > i, into e->pair_work (F, n x F, pump
 * torque); see sf_engine_update_pairs. Seen from j, F and the pump torque are
 * negated and n x F is unchanged, bitwise. */
static void compute_ws(const void *state, const struct sf_engine *e, const struct sf_eval *ev)
{
    const struct tangential *s = state;
    const size_t n = e->n;
    const double lev = ev->affine ? e->le_velocity : 0.0;
    const double *v = ev->v, *w = ev->omega, *rad = e->radius;
    const double rot0 = 8 * M_PI * s->eta;
    double *work = e->pair_work;
    const size_t *as = e->active_start, *mirror = e->pair_mirror;
    const int pump = s->pump;
#pragma omp for schedule(static)
    for (size_t i = 0; i < n; i++) {
        const struct sf_pair *p = e->pairs + e->pair_start[i];
        const int32_t m = e->pair_count[i];
        const double ai = rad[i];
        for (int32_t q = 0; q < m; q++) {
            const size_t j = (size_t)p[q].j;
            if (j < i || p[q].gap > s->h_max) continue;
            const double aj = rad[j];
            const struct coeff k = coefficients(s, ai, aj, p[q].gap);
            const double ct = k.ct;
            const double *nn = p[q].n;
            double aw[3], c[3], u[3];
            for (int d = 0; d < 3; d++) aw[d] = ai * w[3 * i + d] + aj * w[3 * j + d];
            cross(aw, nn, c);
            u[0] = v[3 * i] - v[3 * j] - p[q].image * lev - c[0];
            u[1] = v[3 * i + 1] - v[3 * j + 1] - c[1];
            u[2] = v[3 * i + 2] - v[3 * j + 2] - c[2];
            double un = u[0] * nn[0] + u[1] * nn[1] + u[2] * nn[2];
            double *W = work + SF_PAIR_WORK * (as[i] + (size_t)q);
            for (int d = 0; d < 3; d++) W[d] = -ct * (u[d] - un * nn[d]);
            cross(nn, W, W + 3);
            if (pump) {
                double cp = k.cp;
                double dw[3] = {w[3 * i] - w[3 * j], w[3 * i + 1] - w[3 * j + 1], w[3 * i + 2] - w[3 * j + 2]};
                double dn = dw[0] * nn[0] + dw[1] * nn[1] + dw[2] * nn[2];
                for (int d = 0; d < 3; d++) W[6 + d] = -cp * (dw[d] - dn * nn[d]);
            }
        }
    }
#pragma omp for schedule(static)
    for (size_t i = 0; i < n; i++) {
        const struct sf_pair *p = e->pairs + e->pair_start[i];
        const int32_t m = e->pair_count[i];
        double f[3] = {0, 0, 0}, t[3] = {0, 0, 0};
        double S[9] = {0};
        const double ai = rad[i];
        for (int32_t q = 0; q < m; q++) {
            if (p[q].gap > s->h_max) continue;
            const size_t k = as[i] + (size_t)q;
            const double *W;
            double F[3], P[3];
            if ((size_t)p[q].j > i) {
                W = work + SF_PAIR_WORK * k;
                for (int d = 0; d < 3; d++) F[d] = W[d], P[d] = W[6 + d];
            } else {
                W = work + SF_PAIR_WORK * mirror[k];
                for (int d = 0; d < 3; d++) F[d] = -W[d], P[d] = -W[6 + d];
            }
            for (int d = 0; d < 3; d++) {
                f[d] += F[d];
                t[d] += -ai * W[3 + d];
            }
            if (pump)
                for (int d = 0; d < 3; d++) t[d] += P[d];
            if (ev->stress) sf_pair_virial(S, &p[q], F);
        }
        /* rotational drag toward the flow's vorticity */
        double wz_inf = ev->affine ? sf_engine_omega_inf_z(e, i) : 0.0;
        double cr = rot0 * ai * ai * ai;
        t[0] += -cr * w[3 * i];
        t[1] += -cr * w[3 * i + 1];
        t[2] += -cr * (w[3 * i + 2] - wz_inf);
        for (int d = 0; d < 3; d++) {
            ev->f[3 * i + d] += f[d];
            if (ev->t) ev->t[3 * i + d] += t[d];
        }
        if (ev->stress)
            for (int a = 0; a < 9; a++) ev->stress[9 * i + a] += S[a];
    }
}

static void compute(const void *state, const struct sf_engine *e, const struct sf_eval *ev)
{
    SF_OMP_REGION(sf_omp_team(e->n), compute_ws(state, e, ev));
}

/* diagonal 6x6 block of R (overdamped preconditioner), per pair with P = I - n n
 * and [n]x the cross-product matrix:
 *   uu: c_t P    uw: c_t a_i [n]x    wu: -c_t a_i [n]x    ww: c_t a_i^2 P (+ c_p P)
 * plus the rotational drag 8 pi eta a_i^3 I on ww. */
static void diagonal_ws(const void *state, const struct sf_engine *e, double *blocks)
{
    const struct tangential *s = state;
    const double *rad = e->radius;
    const double rot0 = 8 * M_PI * s->eta;
#pragma omp for schedule(static)
    for (size_t i = 0; i < e->n; i++) {
        const struct sf_pair *p = e->pairs + e->pair_start[i];
        double *B = blocks + 36 * i;
        const double ai = rad[i];
        for (int32_t q = 0; q < e->pair_count[i]; q++) {
            if (p[q].gap > s->h_max) continue;
            const struct coeff k = coefficients(s, ai, rad[p[q].j], p[q].gap);
            add_block(B, p[q].n, k.ct, k.ct * ai, -k.ct * ai, k.ct * ai * ai + k.cp);
        }
        for (int d = 3; d < 6; d++) B[7 * d] += rot0 * ai * ai * ai;
    }
}

static void diagonal(const void *state, const struct sf_engine *e, double *blocks)
{
    SF_OMP_REGION(sf_omp_team(e->n), diagonal_ws(state, e, blocks));
}

/* off-diagonal 6x6 block of R per pair entry (overdamped assembled matrix):
 *   uu: -c_t P    uw: c_t a_j [n]x    wu: c_t a_i [n]x    ww: c_t a_i a_j P (- c_p P) */
static void offdiagonal_ws(const void *state, const struct sf_engine *e, double *blocks)
{
    const struct tangential *s = state;
    const double *rad = e->radius;
#pragma omp for schedule(static)
    for (size_t i = 0; i < e->n; i++) {
        const struct sf_pair *p = e->pairs + e->pair_start[i];
        const double ai = rad[i];
        for (int32_t q = 0; q < e->pair_count[i]; q++) {
            if (p[q].gap > s->h_max) continue;
            const double aj = rad[p[q].j];
            const struct coeff k = coefficients(s, ai, aj, p[q].gap);
            add_block(blocks + 36 * (e->pair_start[i] + (size_t)q), p[q].n, -k.ct, k.ct * aj, k.ct * ai,
                      k.ct * ai * aj - k.cp);
        }
    }
}

static void offdiagonal(const void *state, const struct sf_engine *e, double *blocks)
{
    SF_OMP_REGION(sf_omp_team(e->n), offdiagonal_ws(state, e, blocks));
}

/* Verlet: the rotational drag's forward-Euler bound 2 tau_r = 2 I / (8 pi eta a^3) */
static void timescale(const void *state, const struct sf_engine *e, struct sf_timescales *t)
{
    (void)state;
    const double a = t->a, m = t->mass;
    sf_timescales_limit(t, 2.0 * 0.4 * m * a * a / (8 * M_PI * e->viscosity * a * a * a), "rotational drag");
}

static const struct sf_param_desc params[] = {
    {"pump", SF_PARAM_BOOL, "", "on", 0, 0, 0, NULL, "also apply the rotational pump (Y^C) log term (on: what LAMMPS flaglog 1 carries, and what reproduces the paper; off gives a J 12-20% higher)"},
};

const struct sf_effect_desc sf_effect_lubrication_tangential = {
    .about = {"effect", "lubrication_tangential", "lubrication_tangential", "lubrication",
              "log-singular shear lubrication with torques; turns on rotation and rotational drag", params,
              sizeof params / sizeof *params},
    .classes = SF_EFFECT_RESISTIVE, .pairwise = 1, .torque = 1, .pair_once = 1,
    .init = init, .compute = compute, .free = free, .diagonal = diagonal, .offdiagonal = offdiagonal,
    .timescale = timescale,
};
