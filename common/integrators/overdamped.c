/* The overdamped (inertia-free) integrator, LF-DEM style (SPEC §2.3).
 *
 * Every solve finds the velocities at which the forces balance,
 *     F_C + F_ext + F_R(U) = 0,   F_R(U) = -R (U - U_inf)  (resistive class),
 * i.e. R U = F_C + F_ext + R v_inf: [D + L(h)] U = F^c + D U_inf, with
 * angular velocities as unknowns too when an effect makes torques (6n
 * unknowns). It is solved for the fluctuating part U' = U - U_inf(y), where
 * U_inf = (u_inf(y_i) x, omega_inf(y_i) z) per particle:
 *     R U' = b',   b' = F_total(U_inf) = sf_engine_eval(ALL, affine=1, U_inf) + F_ext,
 * by preconditioned conjugate gradients. The mat-vec is R x =
 * -sf_engine_eval(RESISTIVE, affine=0, x) (matrix-free), or, when every
 * resistive pair effect has an `offdiagonal` hook, the product with R
 * assembled per solve in block sparse rows (w x w blocks, w = 3 or 6:
 * the diagonal hooks plus one block per interacting pair). Convergence:
 * |b' - R U'|_2 <= tolerance |b'|_2, checked on the true residual (recomputed
 * with a fresh mat-vec once the recursive one has converged); |b'| = 0 gives
 * U' = 0 exactly (a lone sphere moves with the flow). Not converging within
 * max_iterations is an error naming the step and the residual.
 * The preconditioner is the diagonal (jacobi), the 3x3/6x6 per-particle
 * blocks of R (block, Cholesky-factored), or the block incomplete Cholesky
 * IC(0) of the assembled R on its own pattern (ic; sequential, so thread
 * independent; on breakdown retried with the diagonal scaled by 1 + shift,
 * then block). The warm start is the previous step's U', i.e. the frame's
 * velocities minus U_inf at the new positions (previous), or that plus the
 * linear extrapolation dt_n/dt_{n-1} (U'_n - U'_{n-1}) (linear, whose
 * history is carried in checkpoint fields); the Heun corrector starts from
 * the predictor's U'. Measured choices: tests/bench/RESULTS-overdamped.md.
 *
 * Stepping: at the end of every step e->v/e->omega hold the solved U at the
 * current positions (so frames are consistent, and the stress uses them).
 *   euler:  x_{n+1} = x_n + dt U(x_n)
 *   heun:   x* = x_n + dt U(x_n);  x_{n+1} = x_n + dt/2 (U(x_n) + U(x*))
 * then U(x_{n+1}) is solved. Euler costs one solve per step, Heun two.
 * Adaptive dt (before the step, from U(x_n)):
 *     dt = min(dt_max, disp_max a / max_i |u_i - u_inf(y_i)|, strain_max / gmax)
 * with a the small radius and gmax = max |du_inf/dy|: no particle moves more
 * than disp_max relative to the imposed flow, and no step shears more than
 * strain_max. Unset, dt_max is dt_max_over_limit times the stability limit
 * below. sf-run --dt fixes dt instead.
 * Stability (explicit in positions): an isolated contact relaxes with rate
 * 2k/(c_d + 2 c(h_c)), so Euler/Heun need dt < (c_d + 2c(h_c))/k; a caged
 * particle roughly halves it (SPEC §2.3): dt_max (or --dt) above
 * 0.5 (c_d + 2 c(h_c))/k is refused unless --force.
 *
 * Restart: everything a step needs is in the frame (positions, velocities,
 * angular velocities, LE offset, time); dt is recomputed from them, so a
 * restarted run continues bit for bit. Solver statistics are carried in the
 * sf.run.solver_* metadata. Reductions are summed in fixed-size chunks in a
 * fixed order: results do not depend on the thread count. */
#include "sf_engine_impl.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { METHOD_EULER = 0, METHOD_HEUN = 1 };
enum { PRECOND_JACOBI = 0, PRECOND_BLOCK = 1, PRECOND_IC = 2 };
enum { WARM_PREVIOUS = 0, WARM_LINEAR = 1 };
enum { GUESS_PREVIOUS = 0, GUESS_EXTRAPOLATE = 1, GUESS_STAR = 2 };
/* checkpoint fields of the linear warm start: U' of the step before the last */
#define FIELD_PREV_V "overdamped_previous_velocity"
#define FIELD_PREV_W "overdamped_previous_angular_velocity"
#define CHUNK 2048
#define DT_FLOOR 1e-12 /* the adaptive dt's floor, in units of dt_max */

struct overdamped {
    int method, precond;
    double disp_max;        /* [a] */
    double strain_max;      /* largest imposed strain per step */
    double dt_max;          /* [time] */
    double tolerance;
    long max_iterations;
    size_t m;               /* unknowns: 3n or 6n */
    int w;                  /* block width 3 or 6 */
    /* work vectors (m) */
    double *x, *r, *z, *p, *q, *b, *uinf;
    double *blocks;         /* w*w*n: factored blocks (block) */
    double *inv_diag;       /* m (jacobi) */
    double *partial;        /* chunk sums */
    /* Heun backup */
    struct sf_engine_motion saved; /* x_n and the skin bookkeeping */
    double *u0, *vn;
    /* the assembled matrix R (block sparse rows, w x w blocks, both
     * triangles, columns ascending; unknowns particle-major) */
    int assembled;          /* every resistive pair effect has an offdiagonal hook */
    size_t *row;            /* n + 1 */
    size_t *dpos;           /* n: position of the diagonal block of row i */
    int32_t *col;           /* blocks */
    double *val;            /* w*w per block */
    double *tval;           /* w*w per block: val's blocks transposed (column-major), for the product */
    double *fac;            /* w*w per block: block IC(0) factor (diagonal and upper) */
    double *tfac;           /* w*w per block: the upper blocks of fac transposed (w = 6, back substitution) */
    double *fdinv;          /* m, particle-major: 1 / the diagonal of each factored diagonal block (w = 6) */
    double *pblk;           /* w*w per pair entry (the effects' offdiagonal blocks) */
    size_t cap_blocks, cap_pairs;
    double *xa, *ya;        /* m, particle-major work vectors */
    int ic_ok;              /* the IC(0) factor of this solve exists */
    double ic_shift;        /* diagonal shift the last IC(0) factor needed */
    long long ic_failures;  /* factorisations that fell back to the block diagonal */
    /* warm start */
    int warm;
    int have_prev;          /* prev holds U' of the step before the last */
    double *cur, *prev;     /* m: U' = U - U_inf at the last two accepted steps */
    double last_dt;         /* [time] dt of the last step (prev -> cur) */
    double *ustar;          /* m: U' solved at the Heun predictor */
    /* statistics */
    long last_iterations, step_iterations, max_seen;
    double last_residual;
    long long solves, total_iterations;
    const char *dt_by;
};

/* ---- deterministic vector operations (chunked, fixed summation order) ---- */

static double sum_chunks(const struct overdamped *s, size_t nc)
{
    double t = 0;
    for (size_t c = 0; c < nc; c++) t += s->partial[c];
    return t;
}

static double dot(struct overdamped *s, const double *a, const double *b)
{
    const size_t m = s->m, nc = (m + CHUNK - 1) / CHUNK;
#pragma omp parallel for schedule(static) if (nc > 1)
    for (size_t c = 0; c < nc; c++) {
        size_t lo = c * CHUNK, hi = lo + CHUNK < m ? lo + CHUNK : m;
        double t = 0;
        for (size_t k = lo; k < hi; k++) t += a[k] * b[k];
        s->partial[c] = t;
    }
    return sum_chunks(s, nc);
}

/* x += alpha p; r -= alpha q; returns |r|^2 */
static double update(struct overdamped *s, double alpha)
{
    const size_t m = s->m, nc = (m + CHUNK - 1) / CHUNK;
    double *x = s->x, *r = s->r;
    const double *p = s->p, *q = s->q;
#pragma omp parallel for schedule(static) if (nc > 1)
    for (size_t c = 0; c < nc; c++) {
        size_t lo = c * CHUNK, hi = lo + CHUNK < m ? lo + CHUNK : m;
        double t = 0;
        for (size_t k = lo; k < hi; k++) {
            x[k] += alpha * p[k];
            r[k] -= alpha * q[k];
            t += r[k] * r[k];
        }
        s->partial[c] = t;
    }
    return sum_chunks(s, nc);
}

/* index of unknown d (0..w-1) of particle i in the solver layout [u (3n) | omega (3n)] */
static inline size_t uidx(size_t n3, size_t i, int d)
{
    return d < 3 ? 3 * i + (size_t)d : n3 + 3 * i + (size_t)(d - 3);
}

/* out = R in (out = -F_R(in) with the imposed flow off), matrix-free */
static void matvec_free(const struct sf_engine *e, const struct overdamped *s, const double *in, double *out)
{
    const size_t n3 = 3 * e->n;
    sf_engine_eval(e, SF_EFFECT_RESISTIVE, in, e->rotation ? in + n3 : NULL, 0, out, e->rotation ? out + n3 : NULL,
                   NULL);
    const size_t m = s->m;
    for (size_t k = 0; k < m; k++) out[k] = -out[k];
}

/* The block kernels below take the block width w as an argument and are
 * always inlined with a constant w (3 or 6), so that the compiler unrolls them. */
#define SF_INLINE static inline __attribute__((always_inline))

/* Two doubles in one SSE2 register (GNU vector extension: GCC and clang).
 * Used only across independent outputs, so every sum keeps its order and the
 * result is bitwise that of the scalar loop, on any vector width. */
typedef double sf_v2 __attribute__((vector_size(16)));
static inline sf_v2 load2(const double *p)
{
    sf_v2 v;
    memcpy(&v, p, sizeof v);
    return v;
}
static inline void store2(double *p, sf_v2 v) { memcpy(p, &v, sizeof v); }

/* For w = 6 the kernels run on rows of six as three lanes of two (row6_*):
 * the same products summed in the same order as the scalar loops. */
struct sf_row6 {
    sf_v2 v[3];
};
static inline struct sf_row6 row6_load(const double *p)
{
    return (struct sf_row6){{load2(p), load2(p + 2), load2(p + 4)}};
}
static inline void row6_store(double *p, struct sf_row6 r)
{
    store2(p, r.v[0]);
    store2(p + 2, r.v[1]);
    store2(p + 4, r.v[2]);
}
/* r += c * row p */
static inline void row6_axpy(struct sf_row6 *r, double c, const double *p)
{
    const sf_v2 cc = {c, c};
    r->v[0] += cc * load2(p);
    r->v[1] += cc * load2(p + 2);
    r->v[2] += cc * load2(p + 4);
}

/* out = R in with the assembled matrix (same layout as matvec_free), w = 3:
 * the unknowns are already particle-major */
static void matvec_bsr3(const struct sf_engine *e, const struct overdamped *s, const double *in, double *out)
{
    const size_t n = e->n;
#pragma omp parallel for schedule(static) if (n >= SF_OMP_MIN)
    for (size_t i = 0; i < n; i++) {
        double acc[3] = {0, 0, 0};
        for (size_t q = s->row[i]; q < s->row[i + 1]; q++) {
            const double *B = s->val + 9 * q;
            const double *xj = in + 3 * (size_t)s->col[q];
            for (int a = 0; a < 3; a++) {
                double t = 0;
                for (int b = 0; b < 3; b++) t += B[3 * a + b] * xj[b];
                acc[a] += t;
            }
        }
        for (int d = 0; d < 3; d++) out[3 * i + (size_t)d] = acc[d];
    }
}

/* w = 6: out_i = sum_j B_ij x_j column by column of the transposed blocks
 * (acc_a += B_ij[a][b] x_j[b], b ascending within a block, blocks in column
 * order), three lanes of two. */
static void matvec_bsr6(const struct sf_engine *e, const struct overdamped *s, const double *in, double *out)
{
    const size_t n = e->n, n3 = 3 * n;
    double *xa = s->ya; /* in, particle-major */
    for (size_t i = 0; i < n; i++)
        for (int d = 0; d < 6; d++) xa[6 * i + (size_t)d] = in[uidx(n3, i, d)];
#pragma omp parallel for schedule(static) if (n >= SF_OMP_MIN)
    for (size_t i = 0; i < n; i++) {
        sf_v2 a0 = {0, 0}, a1 = {0, 0}, a2 = {0, 0};
        for (size_t q = s->row[i]; q < s->row[i + 1]; q++) {
            const double *Bt = s->tval + 36 * q;
            const double *xj = xa + 6 * (size_t)s->col[q];
            for (int b = 0; b < 6; b++) {
                const sf_v2 xb = {xj[b], xj[b]};
                a0 += load2(Bt + 6 * b) * xb;
                a1 += load2(Bt + 6 * b + 2) * xb;
                a2 += load2(Bt + 6 * b + 4) * xb;
            }
        }
        store2(out + 3 * i, a0);
        out[3 * i + 2] = a1[0];
        out[n3 + 3 * i] = a1[1];
        store2(out + n3 + 3 * i + 1, a2);
    }
}

static void matvec_bsr(const struct sf_engine *e, const struct overdamped *s, const double *in, double *out)
{
    if (s->w == 6) matvec_bsr6(e, s, in, out);
    else matvec_bsr3(e, s, in, out);
}

static void matvec(const struct sf_engine *e, const struct overdamped *s, const double *in, double *out)
{
    if (s->assembled) matvec_bsr(e, s, in, out);
    else matvec_free(e, s, in, out);
}

/* ---- preconditioner ---- */

/* In-place Cholesky of a w x w SPD block (lower triangle); 0 on success. */
static inline __attribute__((always_inline)) int cholesky_w(double *A, const int w)
{
    for (int j = 0; j < w; j++) {
        double d = A[w * j + j];
        for (int k = 0; k < j; k++) d -= A[w * j + k] * A[w * j + k];
        if (!(d > 0)) return 1;
        d = sqrt(d);
        A[w * j + j] = d;
        for (int i = j + 1; i < w; i++) {
            double t = A[w * i + j];
            for (int k = 0; k < j; k++) t -= A[w * i + k] * A[w * j + k];
            A[w * i + j] = t / d;
        }
    }
    return 0;
}

static int cholesky(double *A, int w)
{
    return w == 6 ? cholesky_w(A, 6) : cholesky_w(A, 3);
}

/* The diagonal blocks of R from the effects' hooks (unfactored). */
static void assemble_blocks(const struct sf_engine *e, int w, double *blocks)
{
    memset(blocks, 0, (size_t)w * w * e->n * sizeof *blocks);
    for (size_t k = 0; k < e->n_effects; k++) {
        const struct sf_effect_desc *d = e->effects[k].desc;
        if ((d->classes & SF_EFFECT_RESISTIVE) && d->diagonal) d->diagonal(e->effects[k].state, e, blocks);
    }
}

/* R in block sparse rows: the diagonal blocks (in s->blocks, unfactored)
 * and the effects' pair blocks, the entries of a particle seen through two
 * images merged; columns ascending. */
static enum sf_err assemble_matrix(const struct sf_engine *e, struct overdamped *s)
{
    const int w = s->w;
    const size_t ww = (size_t)w * w, n = e->n, np = e->pair_start[n];
    if (np > s->cap_pairs) {
        double *t = realloc(s->pblk, ww * np * sizeof *t);
        if (!t) return sf_err_set(SF_ERR_NOMEM, "out of memory for the assembled resistance matrix");
        s->pblk = t;
        s->cap_pairs = np;
    }
    if (np + n > s->cap_blocks) {
        size_t cap = (np + n) + (np + n) / 4;
        int32_t *c = realloc(s->col, cap * sizeof *c);
        if (c) s->col = c;
        double *v = realloc(s->val, ww * cap * sizeof *v);
        if (v) s->val = v;
        double *f = realloc(s->fac, ww * cap * sizeof *f);
        if (f) s->fac = f;
        double *tv = realloc(s->tval, ww * cap * sizeof *tv);
        if (tv) s->tval = tv;
        double *tf = realloc(s->tfac, ww * cap * sizeof *tf);
        if (tf) s->tfac = tf;
        if (!c || !v || !f || !tv || !tf) return sf_err_set(SF_ERR_NOMEM, "out of memory for the assembled resistance matrix");
        s->cap_blocks = cap;
    }
    if (np) memset(s->pblk, 0, ww * np * sizeof *s->pblk);
    for (size_t k = 0; k < e->n_effects; k++) {
        const struct sf_effect_desc *d = e->effects[k].desc;
        if ((d->classes & SF_EFFECT_RESISTIVE) && d->offdiagonal) d->offdiagonal(e->effects[k].state, e, s->pblk);
    }
    size_t pos = 0;
    for (size_t i = 0; i < n; i++) {
        s->row[i] = pos;
        const struct sf_pair *p = e->pairs + e->pair_start[i];
        const int32_t cnt = e->pair_count[i];
        int diag = 0;
        for (int32_t q = 0; q <= cnt; q++) {
            const int32_t j = q < cnt ? p[q].j : INT32_MAX;
            if (!diag && (size_t)j >= i) { /* the diagonal block in its place */
                s->dpos[i] = pos;
                s->col[pos] = (int32_t)i;
                memcpy(s->val + ww * pos, s->blocks + ww * i, ww * sizeof *s->val);
                pos++;
                diag = 1;
            }
            if (q == cnt) break;
            const double *B = s->pblk + ww * (e->pair_start[i] + (size_t)q);
            if (pos > s->row[i] && s->col[pos - 1] == j) { /* same particle through another image */
                for (size_t a = 0; a < ww; a++) s->val[ww * (pos - 1) + a] += B[a];
            } else if (pos > s->row[i] && s->col[pos - 1] > j) {
                return sf_err_set(SF_ERR_NUMERIC, "pair list of particle %zu is not in increasing j", i);
            } else {
                s->col[pos] = j;
                memcpy(s->val + ww * pos, B, ww * sizeof *s->val);
                pos++;
            }
        }
    }
    s->row[n] = pos;
    if (w == 6)
#pragma omp parallel for schedule(static) if (n >= SF_OMP_MIN)
        for (size_t q = 0; q < pos; q++)
            for (int a = 0; a < 6; a++)
                for (int b = 0; b < 6; b++) s->tval[36 * q + (size_t)(6 * b + a)] = s->val[36 * q + (size_t)(6 * a + b)];
    return SF_OK;
}

/* B = L^-1 B for a lower-triangular L (w x w, from cholesky) */
SF_INLINE void lower_solve_block(const double *L, double *B, const int w)
{
    if (w == 6) { /* row by row: rows k < a are final when row a is computed */
        for (int a = 0; a < 6; a++) {
            struct sf_row6 v = row6_load(B + 6 * a);
            for (int k = 0; k < a; k++) row6_axpy(&v, -L[6 * a + k], B + 6 * k);
            const sf_v2 d = {L[6 * a + a], L[6 * a + a]};
            for (int h = 0; h < 3; h++) v.v[h] /= d;
            row6_store(B + 6 * a, v);
        }
        return;
    }
    for (int c = 0; c < w; c++)
        for (int a = 0; a < w; a++) {
            double v = B[w * a + c];
            for (int k = 0; k < a; k++) v -= L[w * a + k] * B[w * k + c];
            B[w * a + c] = v / L[w * a + a];
        }
}

/* Block incomplete Cholesky IC(0) on the pattern of R: R ~ U^T U with
 * U_ii = L_i^T (L_i lower, in the diagonal block) and U_ij (j > i) in the
 * upper blocks. shift scales the diagonal (1 + shift). 0 on success. */
SF_INLINE int ic_factor_w(const struct sf_engine *e, struct overdamped *s, double shift, const int w)
{
    const size_t ww = (size_t)w * w, n = e->n;
    for (size_t i = 0; i < n; i++) {
        memcpy(s->fac + ww * s->dpos[i], s->val + ww * s->dpos[i], ww * (s->row[i + 1] - s->dpos[i]) * sizeof *s->fac);
        if (shift > 0)
            for (int d = 0; d < w; d++) s->fac[ww * s->dpos[i] + (size_t)(w + 1) * d] *= 1 + shift;
    }
    for (size_t i = 0; i < n; i++) {
        double *D = s->fac + ww * s->dpos[i];
        if (cholesky_w(D, w)) return 1;
        const size_t end = s->row[i + 1];
        for (size_t q = s->dpos[i] + 1; q < end; q++) lower_solve_block(D, s->fac + ww * q, w);
        for (size_t q1 = s->dpos[i] + 1; q1 < end; q1++) {
            const size_t j = (size_t)s->col[q1];
            const double *Ua = s->fac + ww * q1;
            size_t p = s->dpos[j];
            for (size_t q2 = q1; q2 < end; q2++) {
                const int32_t k = s->col[q2];
                while (p < s->row[j + 1] && s->col[p] < k) p++;
                if (p == s->row[j + 1]) break;
                if (s->col[p] != k) continue;
                const double *Ub = s->fac + ww * q2;
                double *T = s->fac + ww * p;
                if (w == 6) {
                    for (int a = 0; a < 6; a++) {
                        struct sf_row6 t = {{{0, 0}, {0, 0}, {0, 0}}};
                        for (int c = 0; c < 6; c++) row6_axpy(&t, Ua[6 * c + a], Ub + 6 * c);
                        struct sf_row6 r = row6_load(T + 6 * a);
                        for (int h = 0; h < 3; h++) r.v[h] -= t.v[h];
                        row6_store(T + 6 * a, r);
                    }
                    continue;
                }
                for (int a = 0; a < w; a++)
                    for (int b = 0; b < w; b++) {
                        double t = 0;
                        for (int c = 0; c < w; c++) t += Ua[w * c + a] * Ub[w * c + b];
                        T[w * a + b] -= t;
                    }
            }
        }
    }
    return 0;
}

static int ic_factor(const struct sf_engine *e, struct overdamped *s, double shift)
{
    return s->w == 6 ? ic_factor_w(e, s, shift, 6) : ic_factor_w(e, s, shift, 3);
}

/* z = (U^T U)^-1 r through the particle-major work vectors; returns r . z */
SF_INLINE double ic_apply_w(const struct sf_engine *e, struct overdamped *s, const int w)
{
    const size_t ww = (size_t)w * w, n = e->n, n3 = 3 * n;
    double *t = s->xa;
    for (size_t i = 0; i < n; i++)
        for (int d = 0; d < w; d++) t[(size_t)w * i + (size_t)d] = s->r[uidx(n3, i, d)];
    /* U^T y = r: y_i = L_i^-1 t_i, then t_j -= U_ij^T y_i */
    for (size_t i = 0; i < n; i++) {
        const double *L = s->fac + ww * s->dpos[i];
        double *y = t + (size_t)w * i;
        for (int a = 0; a < w; a++) {
            double v = y[a];
            for (int k = 0; k < a; k++) v -= L[w * a + k] * y[k];
            y[a] = v / L[w * a + a];
        }
        for (size_t q = s->dpos[i] + 1; q < s->row[i + 1]; q++) {
            const double *U = s->fac + ww * q;
            double *tj = t + (size_t)w * (size_t)s->col[q];
            for (int b = 0; b < w; b++) {
                double v = 0;
                for (int a = 0; a < w; a++) v += U[w * a + b] * y[a];
                tj[b] -= v;
            }
        }
    }
    /* U z = y: z_i = L_i^-T (y_i - sum_j U_ij z_j), i descending */
    for (size_t i = n; i-- > 0;) {
        const double *L = s->fac + ww * s->dpos[i];
        double *z = t + (size_t)w * i;
        for (size_t q = s->dpos[i] + 1; q < s->row[i + 1]; q++) {
            const double *U = s->fac + ww * q;
            const double *zj = t + (size_t)w * (size_t)s->col[q];
            for (int a = 0; a < w; a++) {
                double v = 0;
                for (int b = 0; b < w; b++) v += U[w * a + b] * zj[b];
                z[a] -= v;
            }
        }
        for (int a = w - 1; a >= 0; a--) {
            double v = z[a];
            for (int k = a + 1; k < w; k++) v -= L[w * k + a] * z[k];
            z[a] = v / L[w * a + a];
        }
    }
    for (size_t i = 0; i < n; i++)
        for (int d = 0; d < w; d++) s->z[uidx(n3, i, d)] = t[(size_t)w * i + (size_t)d];
    return dot(s, s->r, s->z);
}

/* ic_apply_w for w = 6, the block products on rows of six (same sums, same order) */
static double ic_apply6(const struct sf_engine *e, struct overdamped *s)
{
    const size_t n = e->n, n3 = 3 * n;
    double *t = s->xa;
    for (size_t i = 0; i < n; i++)
        for (int d = 0; d < 6; d++) t[6 * i + (size_t)d] = s->r[uidx(n3, i, d)];
    for (size_t i = 0; i < n; i++) {
        const double *L = s->fac + 36 * s->dpos[i];
        double *y = t + 6 * i;
        const double *dinv = s->fdinv + 6 * i;
        for (int a = 0; a < 6; a++) {
            double v = y[a];
            for (int k = 0; k < a; k++) v -= L[6 * a + k] * y[k];
            y[a] = v * dinv[a];
        }
        for (size_t q = s->dpos[i] + 1; q < s->row[i + 1]; q++) {
            const double *U = s->fac + 36 * q;
            double *tj = t + 6 * (size_t)s->col[q];
            struct sf_row6 v = {{{0, 0}, {0, 0}, {0, 0}}};
            for (int a = 0; a < 6; a++) row6_axpy(&v, y[a], U + 6 * a);
            struct sf_row6 r = row6_load(tj);
            for (int h = 0; h < 3; h++) r.v[h] -= v.v[h];
            row6_store(tj, r);
        }
    }
    for (size_t i = n; i-- > 0;) {
        const double *L = s->fac + 36 * s->dpos[i];
        double *z = t + 6 * i;
        for (size_t q = s->dpos[i] + 1; q < s->row[i + 1]; q++) {
            const double *Ut = s->tfac + 36 * q;
            const double *zj = t + 6 * (size_t)s->col[q];
            struct sf_row6 v = {{{0, 0}, {0, 0}, {0, 0}}};
            for (int b = 0; b < 6; b++) row6_axpy(&v, zj[b], Ut + 6 * b);
            struct sf_row6 r = row6_load(z);
            for (int h = 0; h < 3; h++) r.v[h] -= v.v[h];
            row6_store(z, r);
        }
        const double *dinv = s->fdinv + 6 * i;
        for (int a = 5; a >= 0; a--) {
            double v = z[a];
            for (int k = a + 1; k < 6; k++) v -= L[6 * k + a] * z[k];
            z[a] = v * dinv[a];
        }
    }
    for (size_t i = 0; i < n; i++)
        for (int d = 0; d < 6; d++) s->z[uidx(n3, i, d)] = t[6 * i + (size_t)d];
    return dot(s, s->r, s->z);
}

static double ic_apply(const struct sf_engine *e, struct overdamped *s)
{
    return s->w == 6 ? ic_apply6(e, s) : ic_apply_w(e, s, 3);
}

/* tfac: the upper off-diagonal blocks of the factor transposed, and fdinv
 * the reciprocals of the factored diagonal blocks' diagonals (w = 6): the
 * triangular solves then multiply instead of dividing */
static void ic_transpose(const struct sf_engine *e, struct overdamped *s)
{
    const size_t n = e->n;
#pragma omp parallel for schedule(static) if (n >= SF_OMP_MIN)
    for (size_t i = 0; i < n; i++) {
        for (int a = 0; a < 6; a++) s->fdinv[6 * i + (size_t)a] = 1.0 / s->fac[36 * s->dpos[i] + (size_t)(7 * a)];
        for (size_t q = s->dpos[i] + 1; q < s->row[i + 1]; q++)
            for (int a = 0; a < 6; a++)
                for (int b = 0; b < 6; b++) s->tfac[36 * q + (size_t)(6 * b + a)] = s->fac[36 * q + (size_t)(6 * a + b)];
    }
}

static enum sf_err build_preconditioner(const struct sf_engine *e, struct overdamped *s)
{
    const int w = s->w;
    const size_t n = e->n, n3 = 3 * n;
    assemble_blocks(e, w, s->blocks);
    s->ic_ok = 0;
    if (s->assembled) {
        enum sf_err err = assemble_matrix(e, s);
        if (err) return err;
        if (s->precond == PRECOND_IC) {
            static const double shifts[] = {0, 1e-3, 1e-2, 1e-1, 1};
            for (size_t k = 0; k < sizeof shifts / sizeof *shifts && !s->ic_ok; k++)
                if (!ic_factor(e, s, shifts[k])) {
                    s->ic_ok = 1;
                    s->ic_shift = shifts[k];
                }
            if (!s->ic_ok) s->ic_failures++;
            else if (w == 6) ic_transpose(e, s);
        }
    }
#pragma omp parallel for schedule(static) if (n > CHUNK)
    for (size_t i = 0; i < n; i++) {
        double *B = s->blocks + (size_t)w * w * i;
        for (int d = 0; d < w; d++) {
            double v = B[(w + 1) * d];
            size_t k = d < 3 ? 3 * i + (size_t)d : n3 + 3 * i + (size_t)(d - 3);
            s->inv_diag[k] = v > 0 ? 1.0 / v : 1.0;
        }
        if (s->precond != PRECOND_JACOBI && cholesky(B, w)) B[0] = NAN; /* marks: use the diagonal */
    }
    return SF_OK;
}

/* z = M^-1 r; returns r . z */
static double precondition(const struct sf_engine *e, struct overdamped *s)
{
    const int w = s->w;
    const size_t n = e->n, n3 = 3 * n;
    const size_t nc = (n + CHUNK - 1) / CHUNK;
    const double *r = s->r;
    double *z = s->z;
    if (s->ic_ok) return ic_apply(e, s);
#pragma omp parallel for schedule(static) if (nc > 1)
    for (size_t c = 0; c < nc; c++) {
        size_t lo = c * CHUNK, hi = lo + CHUNK < n ? lo + CHUNK : n;
        double t = 0;
        for (size_t i = lo; i < hi; i++) {
            size_t idx[6];
            for (int d = 0; d < w; d++) idx[d] = d < 3 ? 3 * i + (size_t)d : n3 + 3 * i + (size_t)(d - 3);
            const double *L = s->blocks + (size_t)w * w * i;
            if (s->precond != PRECOND_JACOBI && !isnan(L[0])) {
                double y[6];
                for (int a = 0; a < w; a++) {
                    double v = r[idx[a]];
                    for (int k = 0; k < a; k++) v -= L[w * a + k] * y[k];
                    y[a] = v / L[w * a + a];
                }
                for (int a = w - 1; a >= 0; a--) {
                    double v = y[a];
                    for (int k = a + 1; k < w; k++) v -= L[w * k + a] * y[k];
                    y[a] = v / L[w * a + a];
                }
                for (int a = 0; a < w; a++) z[idx[a]] = y[a];
            } else {
                for (int a = 0; a < w; a++) z[idx[a]] = r[idx[a]] * s->inv_diag[idx[a]];
            }
            for (int a = 0; a < w; a++) t += r[idx[a]] * z[idx[a]];
        }
        s->partial[c] = t;
    }
    return sum_chunks(s, nc);
}

/* ---- the solve ---- */

/* U_inf per particle into s->uinf (translations, and omega_inf z). */
static void imposed(const struct sf_engine *e, struct overdamped *s)
{
    const size_t n = e->n, n3 = 3 * n;
    memset(s->uinf, 0, s->m * sizeof *s->uinf);
#pragma omp parallel for schedule(static) if (n > CHUNK)
    for (size_t i = 0; i < n; i++) {
        s->uinf[3 * i] = sf_engine_u_inf(e, i);
        if (e->rotation) s->uinf[n3 + 3 * i + 2] = sf_engine_omega_inf_z(e, i);
    }
}

/* Solve at the current positions (pairs up to date), warm-started from
 * guess: GUESS_PREVIOUS U' = e->v - U_inf; GUESS_EXTRAPOLATE that plus
 * ratio (cur - prev); GUESS_STAR the predictor's U'. Leaves U = U_inf + U'
 * in e->v, e->omega. */
static enum sf_err solve(struct sf_engine *e, struct overdamped *s, long long step, int guess, double ratio)
{
    const size_t n3 = 3 * e->n, m = s->m;
    imposed(e, s);
    /* b' = F_total(U_inf) */
    sf_engine_eval(e, SF_EFFECT_ALL, s->uinf, e->rotation ? s->uinf + n3 : NULL, 1, s->b,
                   e->rotation ? s->b + n3 : NULL, NULL);
    if (e->external_force)
        for (size_t k = 0; k < n3; k++) s->b[k] += e->external_force[k];
    double bnorm = sqrt(dot(s, s->b, s->b));
    long it = 0;
    double res = 0;
    s->solves++;
    if (bnorm == 0) {
        memset(s->x, 0, m * sizeof *s->x);
    } else {
        if (guess == GUESS_STAR) {
            memcpy(s->x, s->ustar, m * sizeof *s->x);
        } else {
            for (size_t k = 0; k < n3; k++) s->x[k] = e->v[k] - s->uinf[k];
            if (e->rotation)
                for (size_t k = 0; k < n3; k++) s->x[n3 + k] = e->omega[k] - s->uinf[n3 + k];
            if (guess == GUESS_EXTRAPOLATE)
                for (size_t k = 0; k < m; k++) s->x[k] += ratio * (s->cur[k] - s->prev[k]);
        }
        enum sf_err err = build_preconditioner(e, s);
        if (err) return err;
        const double goal = s->tolerance * bnorm;
        for (;;) {
            /* (re)start from the true residual (the assembled product when there is
             * one: tests/unit/test_overdamped.c checks it against the matrix-free one) */
            matvec(e, s, s->x, s->q);
            for (size_t k = 0; k < m; k++) s->r[k] = s->b[k] - s->q[k];
            double rr = dot(s, s->r, s->r);
            res = sqrt(rr);
            if (res <= goal || !isfinite(res) || it >= s->max_iterations) break;
            double rz = precondition(e, s);
            memcpy(s->p, s->z, m * sizeof *s->p);
            while (it < s->max_iterations) {
                matvec(e, s, s->p, s->q);
                double pq = dot(s, s->p, s->q);
                if (!(pq > 0)) { rr = NAN; break; }
                double alpha = rz / pq;
                rr = update(s, alpha);
                it++;
                if (!(sqrt(rr) > goal)) break;
                double rz_new = precondition(e, s);
                double beta = rz_new / rz;
                rz = rz_new;
                for (size_t k = 0; k < m; k++) s->p[k] = s->z[k] + beta * s->p[k];
            }
            if (!isfinite(rr)) { res = NAN; break; }
        }
        res /= bnorm;
    }
    s->last_iterations = it;
    s->last_residual = res;
    s->total_iterations += it;
    s->step_iterations += it;
    if (it > s->max_seen) s->max_seen = it;
    if (!(res <= s->tolerance))
        return sf_err_set(SF_ERR_NUMERIC,
                          "step %lld: the resistance solve did not converge: relative residual %.3g after %ld "
                          "iterations (tolerance %g, max_iterations %ld)",
                          step, res, it, s->tolerance, s->max_iterations);
    for (size_t k = 0; k < n3; k++) e->v[k] = s->uinf[k] + s->x[k];
    if (e->rotation)
        for (size_t k = 0; k < n3; k++) e->omega[k] = s->uinf[n3 + k] + s->x[n3 + k];
    return SF_OK;
}

/* Forces (the residual of the balance), torques and stress with the solved velocities. */
static void finish(struct sf_engine *e, struct overdamped *s)
{
    /* nothing in the next step uses them: only a step that writes a frame
     * (sf-run sets want_stress then) needs forces, torques and stress */
    if (e->want_stress) sf_engine_forces(e);
    snprintf(e->integrator_status, sizeof e->integrator_status, "dt %.3g (%s) CG %ld it residual %.2g", e->dt,
             s->dt_by, s->step_iterations, s->last_residual);
}

/* ---- stepping ---- */

static double choose_dt(struct sf_engine *e, struct overdamped *s)
{
    if (e->dt_override > 0) {
        s->dt_by = "fixed";
        return e->dt_override;
    }
    double vmax2 = 0;
    for (size_t i = 0; i < e->n; i++) {
        double ux = e->v[3 * i] - sf_engine_u_inf(e, i), uy = e->v[3 * i + 1], uz = e->v[3 * i + 2];
        double v2 = ux * ux + uy * uy + uz * uz;
        if (v2 > vmax2) vmax2 = v2;
    }
    double vref = sqrt(vmax2), g = fabs(sf_flow_max_gradient(&e->flow));
    double dt = vref > 0 ? s->disp_max * e->a_small / vref : HUGE_VAL;
    s->dt_by = "disp_max";
    if (g > 0 && s->strain_max / g < dt) {
        dt = s->strain_max / g;
        s->dt_by = "strain_max";
    }
    if (!(dt < s->dt_max)) {
        dt = s->dt_max;
        s->dt_by = "dt_max";
    }
    return dt;
}

/* The accepted step's U' = U - U_inf into the warm-start history (computed
 * from e->v, e->omega, so that a restart recomputes it bit for bit). */
static void remember(const struct sf_engine *e, struct overdamped *s, double dt, int have_prev)
{
    const size_t n3 = 3 * e->n;
    double *t = s->prev;
    s->prev = s->cur;
    s->cur = t;
    for (size_t k = 0; k < n3; k++) s->cur[k] = e->v[k] - s->uinf[k];
    if (e->rotation)
        for (size_t k = 0; k < n3; k++) s->cur[n3 + k] = e->omega[k] - s->uinf[n3 + k];
    s->last_dt = dt;
    s->have_prev = have_prev;
}

static enum sf_err overdamped_step(struct sf_engine *e)
{
    struct overdamped *s = e->integrator_state;
    const size_t n3 = 3 * e->n;
    enum sf_err err;
    s->step_iterations = 0;
    double dt = choose_dt(e, s);
    /* the adaptive step's floor: below it the run would crawl (or, once
     * time + dt == time, never end) */
    double floor_dt = e->dt_override > 0 ? 0 : DT_FLOOR * s->dt_max;
    if (!(dt >= floor_dt) || !(e->time + dt > e->time))
        return sf_err_set(SF_ERR_NUMERIC,
                          "step %lld: the adaptive dt %g (set by %s) is below its floor %g = %g dt_max, or too short to "
                          "advance the time %g: the velocities are too large for the step (viscosity too small or forces "
                          "too large?)",
                          (long long)e->step, dt, s->dt_by, floor_dt, DT_FLOOR, e->time);
    e->dt = dt;
    const int linear = s->warm == WARM_LINEAR;
    const int first = linear && s->have_prev ? GUESS_EXTRAPOLATE : GUESS_PREVIOUS;
    const double ratio = first == GUESS_EXTRAPOLATE ? dt / s->last_dt : 0.0;
    int last = first;
    if (s->method == METHOD_EULER) {
        sf_engine_advance(e, dt, e->v);
        if ((err = sf_engine_update_pairs(e))) return err;
    } else {
        /* predictor x* = x_n + dt U_n. vn keeps U_n as it is at x_n; u0 is the
         * copy the advance moves with, remapped (with e->v) for particles
         * crossing the Lees–Edwards boundary */
        sf_engine_save_motion(e, &s->saved);
        memcpy(s->vn, e->v, n3 * sizeof *e->v);
        memcpy(s->u0, e->v, n3 * sizeof *e->v);
        sf_engine_advance(e, dt, s->u0);
        if ((err = sf_engine_update_pairs(e))) return err;
        if ((err = solve(e, s, (long long)e->step + 1, first, ratio))) return err;
        /* the corrector's solve starts from the predictor's U' (x* and x_{n+1}
         * differ by O(dt^2)) */
        memcpy(s->ustar, s->x, s->m * sizeof *s->x);
        last = GUESS_STAR;
        /* corrector: x_{n+1} = x_n + dt (U_n + (U* - U_n)/2); the difference
         * U* - U_n is the same in either Lees–Edwards frame */
        for (size_t k = 0; k < n3; k++) e->v[k] = s->vn[k] + 0.5 * (e->v[k] - s->u0[k]);
        sf_engine_restore_motion(e, &s->saved); /* x_n (a list rebuilt at x* is rebuilt at x_{n+1}) */
        sf_engine_advance(e, dt, e->v);
        if ((err = sf_engine_update_pairs(e))) return err;
    }
    if ((err = solve(e, s, (long long)e->step + 1, last, ratio))) return err;
    e->step++;
    e->time += dt;
    remember(e, s, dt, 1);
    finish(e, s);
    return SF_OK;
}

/* ---- life cycle ---- */

static void overdamped_free(struct sf_engine *e)
{
    struct overdamped *s = e->integrator_state;
    if (!s) return;
    free(s->x);
    free(s->r);
    free(s->z);
    free(s->p);
    free(s->q);
    free(s->b);
    free(s->uinf);
    free(s->blocks);
    free(s->inv_diag);
    free(s->partial);
    sf_engine_motion_free(&s->saved);
    free(s->u0);
    free(s->vn);
    free(s->row);
    free(s->dpos);
    free(s->col);
    free(s->val);
    free(s->tval);
    free(s->tfac);
    free(s->fdinv);
    free(s->fac);
    free(s->pblk);
    free(s->xa);
    free(s->ya);
    free(s->cur);
    free(s->prev);
    free(s->ustar);
    free(s);
    e->integrator_state = NULL;
}

static enum sf_err overdamped_init(struct sf_engine *e, const struct sf_scene_component *c)
{
    /* a one-body resistance (drag) resists rigid translations */
    int one_body = 0;
    for (size_t k = 0; k < e->n_effects; k++) {
        const struct sf_effect_desc *d = e->effects[k].desc;
        if ((d->classes & SF_EFFECT_RESISTIVE) && !d->pairwise) one_body = 1;
    }
    if (!one_body)
        return sf_err_set(SF_ERR_USAGE, "integrator overdamped needs effect drag (without it the resistance matrix "
                                        "is singular: nothing resists a rigid translation)");
    struct overdamped *s = calloc(1, sizeof *s);
    if (!s) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    e->integrator_state = s;
    e->adaptive_dt = e->dt_override > 0 ? 0 : 1;
    const char *method = sf_scene_text(c, "method");
    s->method = method && !strcmp(method, "euler") ? METHOD_EULER : METHOD_HEUN;
    const char *pre = sf_scene_text(c, "preconditioner");
    s->precond = pre && !strcmp(pre, "jacobi") ? PRECOND_JACOBI : pre && !strcmp(pre, "block") ? PRECOND_BLOCK
                                                                                                : PRECOND_IC;
    const char *warm = sf_scene_text(c, "warm_start");
    s->warm = warm && !strcmp(warm, "previous") ? WARM_PREVIOUS : WARM_LINEAR;
    /* the assembled matrix needs every resistive pair effect's off-diagonal blocks */
    s->assembled = 1;
    for (size_t k = 0; k < e->n_effects; k++) {
        const struct sf_effect_desc *d = e->effects[k].desc;
        if ((d->classes & SF_EFFECT_RESISTIVE) && d->pairwise && !d->offdiagonal) s->assembled = 0;
    }
    s->disp_max = sf_scene_number(c, "disp_max");
    s->strain_max = sf_scene_number(c, "strain_max");
    s->dt_max = sf_scene_number(c, "dt_max");
    s->tolerance = sf_scene_number(c, "tolerance");
    s->max_iterations = (long)sf_scene_number(c, "max_iterations");
    s->dt_by = "none";
    const size_t n = e->n;
    s->w = e->rotation ? 6 : 3;
    s->m = (size_t)(e->rotation ? 6 : 3) * n;
    size_t m = s->m, nc = (m + CHUNK - 1) / CHUNK;
    int bad = 0;
    double **vecs[] = {&s->x, &s->r, &s->z, &s->p, &s->q, &s->b, &s->uinf, &s->inv_diag, &s->fdinv,
                       &s->xa, &s->ya, &s->cur, &s->prev, &s->ustar};
    for (size_t k = 0; k < sizeof vecs / sizeof *vecs; k++) bad |= !(*vecs[k] = calloc(m, sizeof(double)));
    bad |= !(s->blocks = calloc((size_t)s->w * s->w * n, sizeof(double)));
    bad |= !(s->partial = calloc(nc ? nc : 1, sizeof(double)));
    bad |= !(s->u0 = calloc(3 * n, sizeof(double)));
    bad |= !(s->vn = calloc(3 * n, sizeof(double)));
    bad |= !(s->row = calloc(n + 1, sizeof(size_t)));
    bad |= !(s->dpos = calloc(n ? n : 1, sizeof(size_t)));
    if (bad) return sf_err_set(SF_ERR_NOMEM, "out of memory for the overdamped solver (%zu unknowns)", m);
    enum sf_err err = sf_engine_motion_alloc(e, &s->saved);
    if (err) return err;

    /* stability of the explicit position update (SPEC §2.3): 0.5 (c_d + 2 c(h_c))/k,
     * the resistances and the stiffness as the effects' timescale hooks state them */
    struct sf_timescales t;
    sf_engine_timescales(e, &t);
    e->tau_lub = t.tau_lub;
    e->dt_limit = HUGE_VAL;
    snprintf(e->limit_name, sizeof e->limit_name, "none");
    if (t.stiffness > 0) {
        e->dt_limit = 0.5 * t.resistance / t.stiffness;
        snprintf(e->limit_name, sizeof e->limit_name, "contact relaxation (overdamped)");
    }
    /* unset dt_max: a fraction of that limit (without contacts nothing sets a
     * time scale but the flow and disp_max: one time unit) */
    if (!sf_scene_is_set(c, "dt_max"))
        s->dt_max = isfinite(e->dt_limit) ? sf_scene_number(c, "dt_max_over_limit") * e->dt_limit : 1.0;
    double top = e->dt_override > 0 ? e->dt_override : s->dt_max;
    if (top > e->dt_limit && !e->force_unstable)
        return sf_err_set(SF_ERR_USAGE,
                          "%s = %g is above the stability limit %g of the explicit overdamped update "
                          "(0.5 (c_d + 2 c(h_c))/k); use --force to run anyway",
                          e->dt_override > 0 ? "dt" : "dt_max", top, e->dt_limit);
    e->dt = top;
    return SF_OK;
}

/* The keys to_frame writes, in order (typed: sf_meta.h); start reads the
 * solver counters, dt_by and previous_dt back on a restart. */
enum {
    M_METHOD, M_PRECONDITIONER, M_MATRIX, M_WARM_START, M_IC_SHIFT, M_IC_FAILURES, M_PREVIOUS_DT, M_DISP_MAX,
    M_DT_MAX, M_STRAIN_MAX, M_DT_BY, M_TOLERANCE, M_MAX_ITERATIONS, M_ITERATIONS, M_ITERATIONS_STEP,
    M_ITERATIONS_MAX, M_ITERATIONS_TOTAL, M_SOLVES, M_RESIDUAL, M_UNKNOWNS, M_COUNT
};
static const struct sf_meta_desc meta[M_COUNT] = {
    {"sf.run.method", SF_META_CHOICE, "", "euler|heun", "position update"},
    {"sf.run.preconditioner", SF_META_CHOICE, "", "jacobi|block|ic", "preconditioner of the resistance solve"},
    {"sf.run.matrix", SF_META_CHOICE, "", "assembled|matrix-free", "how the resistance matrix is applied"},
    {"sf.run.warm_start", SF_META_CHOICE, "", "previous|linear", "first guess of each solve"},
    {"sf.run.ic_shift", SF_META_NUMBER, "", NULL, "diagonal shift the last IC(0) factor needed"},
    {"sf.run.ic_failures", SF_META_INTEGER, "", NULL, "IC(0) factorisations that fell back to the block diagonal"},
    {"sf.run.previous_dt", SF_META_NUMBER, "time", NULL, "dt of the last step (linear warm start; 0: no history)"},
    {"sf.run.disp_max", SF_META_NUMBER, "a", NULL, "largest displacement per step relative to the flow"},
    {"sf.run.dt_max", SF_META_NUMBER, "time", NULL, "upper bound on the adaptive dt"},
    {"sf.run.strain_max", SF_META_NUMBER, "", NULL, "largest imposed strain per step"},
    {"sf.run.dt_by", SF_META_CHOICE, "", "disp_max|dt_max|strain_max|fixed|none", "what set the last dt"},
    {"sf.run.solver_tolerance", SF_META_NUMBER, "", NULL, "relative residual of the solve"},
    {"sf.run.solver_max_iterations", SF_META_INTEGER, "", NULL, "iterations before a solve fails"},
    {"sf.run.solver_iterations", SF_META_INTEGER, "", NULL, "iterations of the last solve"},
    {"sf.run.solver_iterations_step", SF_META_INTEGER, "", NULL, "iterations of the last step"},
    {"sf.run.solver_iterations_max", SF_META_INTEGER, "", NULL, "most iterations of one solve"},
    {"sf.run.solver_iterations_total", SF_META_INTEGER, "", NULL, "iterations of every solve"},
    {"sf.run.solver_solves", SF_META_INTEGER, "", NULL, "solves"},
    {"sf.run.solver_residual", SF_META_NUMBER, "", NULL, "relative residual of the last solve"},
    {"sf.run.solver_unknowns", SF_META_INTEGER, "", NULL, "unknowns of the solve (3n or 6n)"},
};
static const char *const fields[] = {FIELD_PREV_V, FIELD_PREV_W};

/* A restart counter from the frame's metadata (0 when absent). */
static enum sf_err meta_ll(const struct sf_frame *f, int key, long long *out)
{
    long long v = 0;
    enum sf_err e = sf_meta_get_integer(f, &meta[key], 0, INT64_MAX, &v);
    if (e == SF_EOF) v = 0, e = SF_OK;
    *out = v;
    return e;
}

static enum sf_err meta_num(const struct sf_frame *f, int key, double *out)
{
    double v = 0;
    enum sf_err e = sf_meta_get_number(f, &meta[key], &v);
    if (e == SF_EOF) v = 0, e = SF_OK;
    *out = v;
    return e;
}

static enum sf_err overdamped_start(struct sf_engine *e, const struct sf_frame *frame, int restart)
{
    struct overdamped *s = e->integrator_state;
    if (restart) {
        /* e->v, e->omega are the solved velocities at these positions */
        long long max_seen, last_it, step_it;
        enum sf_err err;
        if ((err = meta_ll(frame, M_SOLVES, &s->solves)) ||
            (err = meta_ll(frame, M_ITERATIONS_TOTAL, &s->total_iterations)) ||
            (err = meta_ll(frame, M_ITERATIONS_MAX, &max_seen)) ||
            (err = meta_ll(frame, M_ITERATIONS, &last_it)) ||
            (err = meta_ll(frame, M_ITERATIONS_STEP, &step_it)) ||
            (err = meta_ll(frame, M_IC_FAILURES, &s->ic_failures)) ||
            (err = meta_num(frame, M_IC_SHIFT, &s->ic_shift)) ||
            (err = meta_num(frame, M_RESIDUAL, &s->last_residual)))
            return err;
        if (max_seen > LONG_MAX || last_it > LONG_MAX || step_it > LONG_MAX)
            return sf_err_set(SF_ERR_FORMAT, "metadata sf.run.solver_iterations*: out of range");
        s->max_seen = (long)max_seen;
        s->last_iterations = (long)last_it;
        s->step_iterations = (long)step_it;
        /* dt_by: one of its choices (another value is an error naming the key) */
        const char *by = NULL;
        if ((err = sf_meta_get_text(frame, &meta[M_DT_BY], &by)) && err != SF_EOF) return err;
        s->dt_by = by && !strcmp(by, "disp_max") ? "disp_max" : by && !strcmp(by, "dt_max") ? "dt_max"
                   : by && !strcmp(by, "strain_max") ? "strain_max"
                   : by && !strcmp(by, "fixed") ? "fixed" : "none";
        /* the time origin of the run is bookkeeping only here (time is summed
         * step by step), but it travels in the metadata: keep it */
        if ((err = sf_engine_read_origin(e, frame)) && err != SF_EOF) return err;
        /* the warm-start history: U' now from the velocities, the step
         * before from the checkpoint fields */
        imposed(e, s);
        remember(e, s, 0, 0);
        const double *pv = sf_frame_f64(frame, FIELD_PREV_V, 3);
        const double *pw = e->rotation ? sf_frame_f64(frame, FIELD_PREV_W, 3) : NULL;
        double pdt;
        if ((err = meta_num(frame, M_PREVIOUS_DT, &pdt))) return err;
        if (pv && (pw || !e->rotation) && sf_frame_meta_get(frame, meta[M_PREVIOUS_DT].key)) {
            memcpy(s->prev, pv, 3 * e->n * sizeof *s->prev);
            if (pw) memcpy(s->prev + 3 * e->n, pw, 3 * e->n * sizeof *s->prev);
            s->last_dt = pdt;
            s->have_prev = s->last_dt > 0;
        }
        e->dt = choose_dt(e, s); /* the next step's dt: what sf-run sizes --strain/--time with */
        return SF_OK;
    }
    enum sf_err err = solve(e, s, (long long)e->step, GUESS_PREVIOUS, 0.0);
    if (err) return err;
    remember(e, s, 0, 0);
    s->step_iterations = s->last_iterations;
    int want = e->want_stress;
    e->want_stress = 1;
    e->dt = choose_dt(e, s);
    finish(e, s);
    e->want_stress = want;
    return SF_OK;
}

static enum sf_err overdamped_to_frame(const struct sf_engine *e, struct sf_frame *f)
{
    const struct overdamped *s = e->integrator_state;
    enum sf_err err;
    if ((err = sf_meta_set_text(f, &meta[M_METHOD], s->method == METHOD_EULER ? "euler" : "heun")) ||
        (err = sf_meta_set_text(f, &meta[M_PRECONDITIONER],
                                s->precond == PRECOND_JACOBI ? "jacobi" : s->precond == PRECOND_BLOCK ? "block" : "ic")) ||
        (err = sf_meta_set_text(f, &meta[M_MATRIX], s->assembled ? "assembled" : "matrix-free")) ||
        (err = sf_meta_set_text(f, &meta[M_WARM_START], s->warm == WARM_LINEAR ? "linear" : "previous")) ||
        (err = sf_meta_set_number(f, &meta[M_IC_SHIFT], s->ic_shift)) ||
        (err = sf_meta_set_integer(f, &meta[M_IC_FAILURES], s->ic_failures)))
        return err;
    /* the warm-start history (linear): restart continues bit for bit */
    const size_t n = e->n;
    if (s->warm == WARM_LINEAR && s->have_prev) {
        struct sf_field *fv, *fw = NULL;
        if ((err = sf_frame_add_field(f, FIELD_PREV_V, SF_DTYPE_F64, 3, "a/time", &fv))) return err;
        memcpy(fv->data, s->prev, 3 * n * sizeof *s->prev);
        if (e->rotation) {
            if ((err = sf_frame_add_field(f, FIELD_PREV_W, SF_DTYPE_F64, 3, "1/time", &fw))) return err;
            memcpy(fw->data, s->prev + 3 * n, 3 * n * sizeof *s->prev);
        }
        if ((err = sf_meta_set_number(f, &meta[M_PREVIOUS_DT], s->last_dt))) return err;
    } else {
        sf_frame_remove_field(f, FIELD_PREV_V);
        sf_frame_remove_field(f, FIELD_PREV_W);
        if ((err = sf_meta_set_number(f, &meta[M_PREVIOUS_DT], 0))) return err;
    }
    if ((err = sf_meta_set_number(f, &meta[M_DISP_MAX], s->disp_max)) ||
        (err = sf_meta_set_number(f, &meta[M_DT_MAX], s->dt_max)) ||
        (err = sf_meta_set_number(f, &meta[M_STRAIN_MAX], s->strain_max)) ||
        (err = sf_meta_set_text(f, &meta[M_DT_BY], s->dt_by)) ||
        (err = sf_meta_set_number(f, &meta[M_TOLERANCE], s->tolerance)) ||
        (err = sf_meta_set_integer(f, &meta[M_MAX_ITERATIONS], s->max_iterations)) ||
        (err = sf_meta_set_integer(f, &meta[M_ITERATIONS], s->last_iterations)) ||
        (err = sf_meta_set_integer(f, &meta[M_ITERATIONS_STEP], s->step_iterations)) ||
        (err = sf_meta_set_integer(f, &meta[M_ITERATIONS_MAX], s->max_seen)) ||
        (err = sf_meta_set_integer(f, &meta[M_ITERATIONS_TOTAL], s->total_iterations)) ||
        (err = sf_meta_set_integer(f, &meta[M_SOLVES], s->solves)) ||
        (err = sf_meta_set_number(f, &meta[M_RESIDUAL], s->last_residual)) ||
        (err = sf_meta_set_integer(f, &meta[M_UNKNOWNS], (long long)s->m)))
        return err;
    return SF_OK;
}

static const struct sf_param_desc params[] = {
    {"method", SF_PARAM_CHOICE, "", "heun", 0, 0, 0, "euler|heun", "position update: explicit Euler or predictor-corrector"},
    {"disp_max", SF_PARAM_NUMBER, "a", "0.08", 0, 1e-9, 1, NULL, "largest particle displacement per step relative to the imposed flow (adaptive dt)"},
    {"strain_max", SF_PARAM_NUMBER, "", "0.005", 0, 1e-9, 1, NULL, "largest imposed strain per step, |du_inf/dy|_max dt (adaptive dt)"},
    {"dt_max", SF_PARAM_NUMBER, "time", NULL, 0, 1e-300, HUGE_VAL, NULL, "upper bound on the adaptive timestep; when unset, dt_max = dt_max_over_limit * the stability limit 0.5 (c_d + 2 c(h_c))/k"},
    {"dt_max_over_limit", SF_PARAM_NUMBER, "", "0.85", 0, 1e-6, 1, NULL, "dt_max as a fraction of the stability limit of the explicit position update"},
    {"tolerance", SF_PARAM_NUMBER, "", "1e-3", 0, 1e-15, 1, NULL, "relative residual of the resistance solve"},
    {"max_iterations", SF_PARAM_INTEGER, "", "2000", 0, 1, 1e9, NULL, "conjugate-gradient iterations before the solve fails"},
    {"preconditioner", SF_PARAM_CHOICE, "", "ic", 0, 0, 0, "jacobi|block|ic", "diagonal, 3x3/6x6 block-diagonal, or block incomplete Cholesky IC(0) of the assembled matrix"},
    {"warm_start", SF_PARAM_CHOICE, "", "previous", 0, 0, 0, "previous|linear", "first guess of each solve: the last solution, or extrapolated linearly in time from the last two"},
    {"skin", SF_PARAM_NUMBER, "a", "0.2", 0, 0, 10, NULL, "neighbour-list skin beyond the largest interaction range"},
};

const struct sf_integrator_desc sf_integrator_overdamped = {
    .about = {"integrator", "overdamped", NULL, NULL, "inertia-free: solve the resistance problem each step", params,
              sizeof params / sizeof *params},
    .init = overdamped_init,
    .start = overdamped_start,
    .step = overdamped_step,
    .to_frame = overdamped_to_frame,
    .free = overdamped_free,
    .meta = meta,
    .n_meta = M_COUNT,
    .fields = fields,
    .n_fields = sizeof fields / sizeof *fields,
};
