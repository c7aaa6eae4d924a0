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
 * IC(0) of the assembled R on its own pattern (ic; on breakdown retried with
 * the diagonal scaled by 1 + shift, then block). The assembled matrix is
 * stored in the solver's own particle order (ordering cells: cell order in
 * ic_domains slabs along the longest axis, the particles that couple two
 * slabs last), so that IC(0) factors and applies the slabs' rows in parallel
 * and the separator's after them, every row with the same operations in the
 * same order whatever the thread count (ordering index: the particles' own
 * order, one slab). The warm start is the previous step's U', i.e. the frame's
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
enum { ORDER_INDEX = 0, ORDER_CELLS = 1 };
enum { GUESS_PREVIOUS = 0, GUESS_EXTRAPOLATE = 1, GUESS_STAR = 2 };
/* checkpoint fields of the linear warm start: U' of the step before the last */
#define FIELD_PREV_V "overdamped_previous_velocity"
#define FIELD_PREV_W "overdamped_previous_angular_velocity"
/* checkpoint fields of the implicit contact: the velocities the next step moves
 * with (the frame's own velocities are the instantaneous, explicit solve) */
#define FIELD_IMP_V "overdamped_implicit_velocity"
#define FIELD_IMP_W "overdamped_implicit_angular_velocity"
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
    double *partial;        /* chunk sums; 2 x chunks, the second half for cg_assembled's alternation */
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
    float *tfac;            /* w*w per block (w = 6, written by ic_row_w): the factor as the sweeps read it, in
                               single precision: in row k, a copy of U_ik at the lower entries (k, i < k), L_k^-1
                               (lower, zeros above) at the diagonal, U_kj transposed at the upper entries; each
                               sweep then streams its rows */
    double *pblk;           /* w*w per pair entry (the effects' offdiagonal blocks) */
    size_t cap_blocks, cap_pairs;
    double *xa, *ya;        /* m, particle-major work vectors (solver order) */
    /* the solver's order of the particles (the assembled matrix, its factor
     * and the work vectors xa, ya use it): ordering index = the particles'
     * own order in one domain; cells = cell order in n_domains slabs of equal
     * particle count along the longest box axis, the particles of each slab
     * that interact with no other slab first (slab after slab), then those
     * that do (the separator). IC(0) on that order factors and applies the
     * slabs' rows independently (in parallel) and the separator's after them;
     * each row is computed with the same operations in the same order
     * whatever the threads. */
    int ordering;
    long domains_param;     /* ic_domains: 0 = automatic (a function of n and the box only) */
    int n_domains;
    int32_t *perm, *iperm;  /* n: solver position -> particle, particle -> position */
    size_t *dom_start;      /* n_domains + 2: rows of slab d are dom_start[d] ..< dom_start[d+1]; separator from dom_start[n_domains] */
    int32_t *okey, *odom, *osorted; /* n: cell key, slab, particles sorted by key */
    size_t *ocount;         /* cells + 1 */
    size_t ocells;          /* cells allocated in ocount */
    size_t *mpos;           /* per block: for an entry (k, i < k), the position of (i, k) in row i */
    size_t *src;            /* per block: the first pair entry it sums (SIZE_MAX: the diagonal) */
    int32_t *srccnt;        /* per block: how many consecutive pair entries it sums */
    int ic_ok;              /* the IC(0) factor of this solve exists */
    double ic_shift;        /* diagonal shift the last IC(0) factor needed */
    long long ic_failures;  /* factorisations that fell back to the block diagonal */
    /* warm start */
    int warm;
    int have_prev;          /* prev holds U' of the step before the last */
    double *cur, *prev;     /* m: U' = U - U_inf at the last two accepted steps */
    double last_dt;         /* [time] dt of the last step (prev -> cur) */
    double *ustar;          /* m: U' solved at the Heun predictor */
    /* implicit contact (contact_implicit on): the solve of a step of length
     * kdt is (R + kdt K) U' = b' - kdt K U_inf, K the linearised normal contact
     * stiffness k n n^T of every pair in contact, so that the overlaps relax
     * implicitly and no contact-stability bound limits dt */
    int implicit;
    double k_contact;       /* [eta*a/time] Hookean stiffness of the contact effects (their timescale hooks) */
    double theta;           /* implicit_theta: K enters with theta dt (1: backward Euler in the overlaps, 1/2: trapezoidal) */
    double kdt;             /* [time] theta times the dt of the solve in progress (0: explicit) */
    double next_dt;         /* [time] the dt the stored U was solved for: the next step's */
    double *uimp;           /* m: the implicit U while e->v holds the explicit one (frames) */
    int uimp_saved;
    /* statistics */
    long last_iterations, step_iterations, max_seen;
    double last_residual;
    long long solves, total_iterations;
    const char *dt_by;
};

static void contact_offdiagonal(const struct sf_engine *e, const struct overdamped *s, double *pblk);

/* ---- deterministic vector operations (chunked, fixed summation order) ---- */

/* Orphaned worksharing loops: every thread of the enclosing team calls them
 * (cg_assembled runs them all in one region; the wrappers below give each its
 * own), and outside a parallel region they run serially. Chunk c's sum goes
 * to buf[c]; the implicit barrier at the end of each loop makes buf complete
 * before anyone reads it. Sums are over fixed chunks in a fixed order, so no
 * result depends on the thread count. */
/* chunks of the unknowns (the vector operations) and of the particles (the block preconditioner) */
static size_t n_chunks(const struct overdamped *s) { return (s->m + CHUNK - 1) / CHUNK; }
static size_t particle_chunks(const struct sf_engine *e) { return (e->n + CHUNK - 1) / CHUNK; }

static double sum_buf(const double *buf, size_t nc)
{
    double t = 0;
    for (size_t c = 0; c < nc; c++) t += buf[c];
    return t;
}

static void dot_ws(const struct overdamped *s, const double *a, const double *b, double *buf)
{
    const size_t m = s->m, nc = n_chunks(s);
#pragma omp for schedule(static)
    for (size_t c = 0; c < nc; c++) {
        size_t lo = c * CHUNK, hi = lo + CHUNK < m ? lo + CHUNK : m;
        double t = 0;
        for (size_t k = lo; k < hi; k++) t += a[k] * b[k];
        buf[c] = t;
    }
}

/* x += alpha p; r -= alpha q; buf: chunks of |r|^2 */
static void update_ws(struct overdamped *s, double alpha, double *buf)
{
    const size_t m = s->m, nc = n_chunks(s);
    double *x = s->x, *r = s->r;
    const double *p = s->p, *q = s->q;
#pragma omp for schedule(static)
    for (size_t c = 0; c < nc; c++) {
        size_t lo = c * CHUNK, hi = lo + CHUNK < m ? lo + CHUNK : m;
        double t = 0;
        for (size_t k = lo; k < hi; k++) {
            x[k] += alpha * p[k];
            r[k] -= alpha * q[k];
            t += r[k] * r[k];
        }
        buf[c] = t;
    }
}

/* r = b - q; buf: chunks of |r|^2 */
static void residual_ws(struct overdamped *s, double *buf)
{
    const size_t m = s->m, nc = n_chunks(s);
#pragma omp for schedule(static)
    for (size_t c = 0; c < nc; c++) {
        size_t lo = c * CHUNK, hi = lo + CHUNK < m ? lo + CHUNK : m;
        double t = 0;
        for (size_t k = lo; k < hi; k++) {
            s->r[k] = s->b[k] - s->q[k];
            t += s->r[k] * s->r[k];
        }
        buf[c] = t;
    }
}

/* p = z + beta p (beta = 0: p = z) */
static void direction_ws(struct overdamped *s, double beta)
{
    const size_t m = s->m;
    double *p = s->p;
    const double *z = s->z;
    if (beta == 0) {
#pragma omp for schedule(static)
        for (size_t k = 0; k < m; k++) p[k] = z[k];
        return;
    }
#pragma omp for schedule(static)
    for (size_t k = 0; k < m; k++) p[k] = z[k] + beta * p[k];
}

/* The same, each in its own parallel region (one chunk: serial), summed */
static int chunk_team(const struct overdamped *s) { return n_chunks(s) > 1 && omp_get_max_threads() > 1; }

static double dot(struct overdamped *s, const double *a, const double *b)
{
    SF_OMP_REGION(chunk_team(s), dot_ws(s, a, b, s->partial));
    return sum_buf(s->partial, n_chunks(s));
}

static double update(struct overdamped *s, double alpha)
{
    SF_OMP_REGION(chunk_team(s), update_ws(s, alpha, s->partial));
    return sum_buf(s->partial, n_chunks(s));
}

static double residual(struct overdamped *s)
{
    SF_OMP_REGION(chunk_team(s), residual_ws(s, s->partial));
    return sum_buf(s->partial, n_chunks(s));
}

static void direction(struct overdamped *s, double beta)
{
    SF_OMP_REGION(chunk_team(s), direction_ws(s, beta));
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
/* r += c * row p of single-precision values (widened exactly) */
static inline void row6_axpyf(struct sf_row6 *r, double c, const float *p)
{
    const sf_v2 cc = {c, c};
    r->v[0] += cc * (sf_v2){p[0], p[1]};
    r->v[1] += cc * (sf_v2){p[2], p[3]};
    r->v[2] += cc * (sf_v2){p[4], p[5]};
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
 * in gathered into the solver order, each row's product scattered back */
static void matvec_bsr3_ws(const struct sf_engine *e, const struct overdamped *s, const double *in, double *out)
{
    const size_t n = e->n;
    double *xa = s->ya;
    {
#pragma omp for schedule(static)
        for (size_t k = 0; k < n; k++)
            for (int d = 0; d < 3; d++) xa[3 * k + (size_t)d] = in[3 * (size_t)s->perm[k] + (size_t)d];
#pragma omp for schedule(static)
        for (size_t k = 0; k < n; k++) {
            double acc[3] = {0, 0, 0};
            for (size_t q = s->row[k]; q < s->row[k + 1]; q++) {
                const double *B = s->val + 9 * q;
                const double *xj = xa + 3 * (size_t)s->col[q];
                for (int a = 0; a < 3; a++) {
                    double t = 0;
                    for (int b = 0; b < 3; b++) t += B[3 * a + b] * xj[b];
                    acc[a] += t;
                }
            }
            const size_t i = (size_t)s->perm[k];
            for (int d = 0; d < 3; d++) out[3 * i + (size_t)d] = acc[d];
        }
    }
}

/* w = 6: out_i = sum_j B_ij x_j column by column of the transposed blocks
 * (acc_a += B_ij[a][b] x_j[b], b ascending within a block, blocks in column
 * order), three lanes of two. */
static void matvec_bsr6_ws(const struct sf_engine *e, const struct overdamped *s, const double *in, double *out)
{
    const size_t n = e->n, n3 = 3 * n;
    double *xa = s->ya; /* in, particle-major in the solver order */
    {
#pragma omp for schedule(static)
        for (size_t k = 0; k < n; k++)
            for (int d = 0; d < 6; d++) xa[6 * k + (size_t)d] = in[uidx(n3, (size_t)s->perm[k], d)];
#pragma omp for schedule(static)
        for (size_t k = 0; k < n; k++) {
            sf_v2 a0 = {0, 0}, a1 = {0, 0}, a2 = {0, 0};
            for (size_t q = s->row[k]; q < s->row[k + 1]; q++) {
                const double *Bt = s->tval + 36 * q;
                const double *xj = xa + 6 * (size_t)s->col[q];
                for (int b = 0; b < 6; b++) {
                    const sf_v2 xb = {xj[b], xj[b]};
                    a0 += load2(Bt + 6 * b) * xb;
                    a1 += load2(Bt + 6 * b + 2) * xb;
                    a2 += load2(Bt + 6 * b + 4) * xb;
                }
            }
            const size_t i = (size_t)s->perm[k];
            store2(out + 3 * i, a0);
            out[3 * i + 2] = a1[0];
            out[n3 + 3 * i] = a1[1];
            store2(out + n3 + 3 * i + 1, a2);
        }
    }
}

/* orphaned (see dot_ws): the gather and the product as two worksharing loops */
static void matvec_bsr_ws(const struct sf_engine *e, const struct overdamped *s, const double *in, double *out)
{
    if (s->w == 6) matvec_bsr6_ws(e, s, in, out);
    else matvec_bsr3_ws(e, s, in, out);
}

static void matvec_bsr(const struct sf_engine *e, const struct overdamped *s, const double *in, double *out)
{
    SF_OMP_REGION(sf_omp_team(e->n), matvec_bsr_ws(e, s, in, out));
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

/* The solver order (see struct overdamped): perm, iperm, n_domains, dom_start,
 * from the current positions and pairs only (so a restart recomputes it). */
static enum sf_err order_particles(const struct sf_engine *e, struct overdamped *s)
{
    const size_t n = e->n;
    if (s->ordering == ORDER_INDEX || n == 0) {
        for (size_t i = 0; i < n; i++) s->perm[i] = s->iperm[i] = (int32_t)i;
        s->n_domains = 1;
        s->dom_start[0] = 0;
        s->dom_start[1] = s->dom_start[2] = n;
        return SF_OK;
    }
    /* the axis of the slabs: the longest (ties: y, x, z) */
    static const int pref[3] = {1, 0, 2};
    int ax = pref[0];
    for (int k = 1; k < 3; k++)
        if (e->box[pref[k]] > e->box[ax]) ax = pref[k];
    const int o1 = ax == 0 ? 1 : 0, o2 = ax == 2 ? 1 : 2;
    const double side = 3 * e->a_small; /* [a] cell side, about one interaction range */
    size_t nc[3];
    for (int a = 0; a < 3; a++) {
        double c = floor(e->box[a] / side);
        nc[a] = c < 1 ? 1 : c > 1024 ? 1024 : (size_t)c;
    }
    const size_t cells = nc[0] * nc[1] * nc[2], layers = nc[ax];
    if (cells + 1 > s->ocells) {
        size_t *t = realloc(s->ocount, (cells + 1) * sizeof *t);
        if (!t) return sf_err_set(SF_ERR_NOMEM, "out of memory for the solver order");
        s->ocount = t;
        s->ocells = cells + 1;
    }
    /* slabs: a function of n and the box, never of the threads */
    long K = s->domains_param;
    if (K <= 0) {
        double lim = fmin((double)n / 1000.0, e->box[ax] / (10 * e->a_small));
        K = 1;
        while (2 * K <= lim && 2 * K <= 16) K *= 2;
    }
    if ((size_t)K > layers) K = (long)layers;
    if (K < 1) K = 1;
#pragma omp parallel for schedule(static) if (n >= SF_OMP_MIN)
    for (size_t i = 0; i < n; i++) {
        size_t c[3];
        for (int a = 0; a < 3; a++) {
            double u = e->x[3 * i + (size_t)a] / e->box[a];
            u -= floor(u);
            double f = floor(u * (double)nc[a]);
            c[a] = f < 0 ? 0 : f >= (double)nc[a] ? nc[a] - 1 : (size_t)f;
        }
        s->okey[i] = (int32_t)((c[ax] * nc[o1] + c[o1]) * nc[o2] + c[o2]);
    }
    /* counting sort by key, stable (particle index ascending within a cell) */
    memset(s->ocount, 0, (cells + 1) * sizeof *s->ocount);
    for (size_t i = 0; i < n; i++) s->ocount[(size_t)s->okey[i] + 1]++;
    for (size_t c = 0; c < cells; c++) s->ocount[c + 1] += s->ocount[c];
    /* slab of each layer: by the particle count before its middle */
    const size_t per_layer = cells / layers;
    for (size_t i = 0; i < n; i++) s->osorted[s->ocount[s->okey[i]]++] = (int32_t)i;
    /* ocount[c] is now the end of cell c */
    for (size_t i = 0; i < n; i++) {
        const size_t layer = (size_t)s->okey[i] / per_layer;
        const size_t before = layer ? s->ocount[layer * per_layer - 1] : 0, end = s->ocount[(layer + 1) * per_layer - 1];
        long d = (long)floor((double)K * 0.5 * (double)(before + end) / (double)n);
        s->odom[i] = (int32_t)(d < 0 ? 0 : d >= K ? K - 1 : d);
    }
    /* the separator: particles with a pair in another slab (marked by odom + K) */
#pragma omp parallel for schedule(static) if (n >= SF_OMP_MIN)
    for (size_t i = 0; i < n; i++) {
        const int32_t di = s->odom[i];
        int sep = 0;
        const struct sf_pair *p = e->pairs + e->pair_start[i];
        for (int32_t q = 0; q < e->pair_count[i] && !sep; q++) {
            int32_t dj = s->odom[p[q].j];
            if (dj >= K) dj -= (int32_t)K;
            sep = dj != di;
        }
        s->iperm[i] = sep; /* scratch */
    }
    size_t pos = 0;
    for (long d = 0; d < K; d++) s->dom_start[d] = 0;
    /* slabs are contiguous in key order (the slab grows with the layer) */
    long cur = -1;
    for (size_t k = 0; k < n; k++) {
        const int32_t i = s->osorted[k];
        if (s->iperm[i]) continue;
        while (cur < s->odom[i]) s->dom_start[++cur] = pos;
        s->perm[pos++] = i;
    }
    while (cur < K) s->dom_start[++cur] = pos;
    for (size_t k = 0; k < n; k++) {
        const int32_t i = s->osorted[k];
        if (s->iperm[i]) s->perm[pos++] = i;
    }
    s->dom_start[K + 1] = n;
    for (size_t k = 0; k < n; k++) s->iperm[s->perm[k]] = (int32_t)k;
    s->n_domains = (int)K;
    return SF_OK;
}

/* R in block sparse rows in the solver order: the diagonal blocks (in
 * s->blocks, unfactored) and the effects' pair blocks, the entries of a
 * particle seen through two images merged (summed in pair-list order);
 * columns ascending. With ordering index this is the particles' order. */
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
        float *tf = realloc(s->tfac, ww * cap * sizeof *tf);
        if (tf) s->tfac = tf;
        size_t *mp = realloc(s->mpos, cap * sizeof *mp);
        if (mp) s->mpos = mp;
        size_t *sr = realloc(s->src, cap * sizeof *sr);
        if (sr) s->src = sr;
        int32_t *sc = realloc(s->srccnt, cap * sizeof *sc);
        if (sc) s->srccnt = sc;
        if (!c || !v || !f || !tv || !tf || !mp || !sr || !sc)
            return sf_err_set(SF_ERR_NOMEM, "out of memory for the assembled resistance matrix");
        s->cap_blocks = cap;
    }
    if (np) {
#pragma omp parallel for schedule(static) if (n >= SF_OMP_MIN)
        for (size_t i = 0; i < n; i++)
            memset(s->pblk + ww * e->pair_start[i], 0, ww * (size_t)e->pair_count[i] * sizeof *s->pblk);
    }
    for (size_t k = 0; k < e->n_effects; k++) {
        const struct sf_effect_desc *d = e->effects[k].desc;
        if ((d->classes & SF_EFFECT_RESISTIVE) && d->offdiagonal) d->offdiagonal(e->effects[k].state, e, s->pblk);
    }
    if (s->kdt > 0) contact_offdiagonal(e, s, s->pblk);
    enum sf_err err = order_particles(e, s);
    if (err) return err;
    /* row sizes: the diagonal and one block per distinct j */
    s->row[0] = 0;
#pragma omp parallel for schedule(static) if (n >= SF_OMP_MIN)
    for (size_t k = 0; k < n; k++) {
        const size_t i = (size_t)s->perm[k];
        const struct sf_pair *p = e->pairs + e->pair_start[i];
        size_t c = 1;
        for (int32_t q = 0; q < e->pair_count[i]; q++) c += q == 0 || p[q].j != p[q - 1].j;
        s->row[k + 1] = c;
    }
    for (size_t k = 0; k < n; k++) s->row[k + 1] += s->row[k];
    int bad = 0;
#pragma omp parallel for schedule(static) if (n >= SF_OMP_MIN) reduction(| : bad)
    for (size_t k = 0; k < n; k++) {
        const size_t i = (size_t)s->perm[k], base = s->row[k];
        const struct sf_pair *p = e->pairs + e->pair_start[i];
        const int32_t cnt = e->pair_count[i];
        /* (column, source) per block, inserted in column order */
        size_t len = 0;
        for (int32_t q = -1; q < cnt; q++) {
            int32_t c;
            size_t from;
            if (q < 0) {
                c = (int32_t)k;
                from = SIZE_MAX;
            } else if (q > 0 && p[q].j == p[q - 1].j) {
                continue;
            } else {
                if (q > 0 && p[q].j < p[q - 1].j) bad = 1;
                c = s->iperm[p[q].j];
                from = e->pair_start[i] + (size_t)q;
            }
            int32_t run = 1;
            if (q >= 0)
                while (q + run < cnt && p[q + run].j == p[q].j) run++;
            size_t at = len;
            while (at > 0 && s->col[base + at - 1] > c) {
                s->col[base + at] = s->col[base + at - 1];
                s->src[base + at] = s->src[base + at - 1];
                s->srccnt[base + at] = s->srccnt[base + at - 1];
                at--;
            }
            s->col[base + at] = c;
            s->src[base + at] = from;
            s->srccnt[base + at] = run;
            len++;
        }
        for (size_t q = base; q < base + len; q++) {
            double *V = s->val + ww * q;
            if (s->src[q] == SIZE_MAX) {
                s->dpos[k] = q;
                memcpy(V, s->blocks + ww * i, ww * sizeof *V);
                continue;
            }
            const double *B = s->pblk + ww * s->src[q];
            memcpy(V, B, ww * sizeof *V);
            for (int32_t r = 1; r < s->srccnt[q]; r++)
                for (size_t a = 0; a < ww; a++) V[a] += B[ww * (size_t)r + a];
        }
    }
    if (bad) return sf_err_set(SF_ERR_NUMERIC, "a pair list is not in increasing j");
    const size_t pos = s->row[n];
    if (w == 6)
#pragma omp parallel for schedule(static) if (n >= SF_OMP_MIN)
        for (size_t q = 0; q < pos; q++)
            for (int a = 0; a < 6; a++)
                for (int b = 0; b < 6; b++) s->tval[36 * q + (size_t)(6 * b + a)] = s->val[36 * q + (size_t)(6 * a + b)];
    if (s->precond == PRECOND_IC)
#pragma omp parallel for schedule(static) if (n >= SF_OMP_MIN)
        for (size_t k = 0; k < n; k++)
            for (size_t q = s->row[k]; q < s->dpos[k]; q++) { /* (k, i < k): find (i, k) in row i */
                const size_t i = (size_t)s->col[q];
                size_t lo = s->dpos[i] + 1, hi = s->row[i + 1];
                while (lo < hi) {
                    size_t mid = lo + (hi - lo) / 2;
                    if ((size_t)s->col[mid] < k) lo = mid + 1;
                    else hi = mid;
                }
                s->mpos[q] = lo; /* the pattern is symmetric: col[lo] == k */
            }
    return SF_OK;
}

/* Li = L^-1 for a lower-triangular 6x6 L (from cholesky), zeros above the
 * diagonal: column by column, L x = e_c by forward substitution */
static inline void lower_inverse6(const double *L, double *Li)
{
    double rd[6];
    for (int a = 0; a < 6; a++) rd[a] = 1.0 / L[6 * a + a];
    for (int c = 0; c < 6; c++)
        for (int a = 0; a < 6; a++) {
            if (a < c) {
                Li[6 * a + c] = 0.0;
                continue;
            }
            double v = a == c ? 1.0 : 0.0;
            for (int b = c; b < a; b++) v -= L[6 * a + b] * Li[6 * b + c];
            Li[6 * a + c] = v * rd[a];
        }
}

/* B = Li B (Li lower triangular 6x6), in place: row a from rows c <= a,
 * the last row first */
static inline void lower_multiply6(const double *Li, double *B)
{
    for (int a = 5; a >= 0; a--) {
        struct sf_row6 v = {{{0, 0}, {0, 0}, {0, 0}}};
        for (int c = 0; c <= a; c++) row6_axpy(&v, Li[6 * a + c], B + 6 * c);
        row6_store(B + 6 * a, v);
    }
}

/* B = L^-1 B for a lower-triangular L (w x w, from cholesky; w = 6 uses
 * lower_inverse6 and lower_multiply6 instead) */
SF_INLINE void lower_solve_block(const double *L, double *B, const int w)
{
    for (int c = 0; c < w; c++)
        for (int a = 0; a < w; a++) {
            double v = B[w * a + c];
            for (int k = 0; k < a; k++) v -= L[w * a + k] * B[w * k + c];
            B[w * a + c] = v / L[w * a + a];
        }
}

/* Block incomplete Cholesky IC(0) on the pattern of R (solver order):
 * R ~ U^T U with U_kk = L_k^T (L_k lower, in the diagonal block) and U_kj
 * (j > k) in the upper blocks. shift scales the diagonal (1 + shift).
 * Row k is computed from the finished rows i < k it couples to ("up-looking"):
 * T_kj = R_kj - sum_i U_ik^T U_ij, i ascending, then factored. These are the
 * operations, in the order, of the right-looking sweep (each T_kj receives its
 * updates in ascending i either way), so the factor is bitwise the same; rows
 * of different slabs never couple, so the slabs run in parallel. 0 on success. */
SF_INLINE int ic_row_w(struct overdamped *s, size_t k, double shift, const int w)
{
    const size_t ww = (size_t)w * w, dk = s->dpos[k], end = s->row[k + 1];
    memcpy(s->fac + ww * dk, s->val + ww * dk, ww * (end - dk) * sizeof *s->fac);
    if (shift > 0)
        for (int d = 0; d < w; d++) s->fac[ww * dk + (size_t)(w + 1) * d] *= 1 + shift;
    for (size_t q = s->row[k]; q < dk; q++) {
        const size_t i = (size_t)s->col[q], qa = s->mpos[q], iend = s->row[i + 1];
        const double *Ua = s->fac + ww * qa;
        size_t p = dk;
        for (size_t q2 = qa; q2 < iend; q2++) {
            const int32_t c = s->col[q2];
            while (p < end && s->col[p] < c) p++;
            if (p == end) break;
            if (s->col[p] != c) continue;
            const double *Ub = s->fac + ww * q2;
            double *T = s->fac + ww * p;
            if (w == 6) {
                for (int a = 0; a < 6; a++) {
                    struct sf_row6 t = {{{0, 0}, {0, 0}, {0, 0}}};
                    for (int cc = 0; cc < 6; cc++) row6_axpy(&t, Ua[6 * cc + a], Ub + 6 * cc);
                    struct sf_row6 r = row6_load(T + 6 * a);
                    for (int h = 0; h < 3; h++) r.v[h] -= t.v[h];
                    row6_store(T + 6 * a, r);
                }
                continue;
            }
            for (int a = 0; a < w; a++)
                for (int b = 0; b < w; b++) {
                    double t = 0;
                    for (int cc = 0; cc < w; cc++) t += Ua[w * cc + a] * Ub[w * cc + b];
                    T[w * a + b] -= t;
                }
        }
    }
    double *D = s->fac + ww * dk;
    if (cholesky_w(D, w)) return 1;
    if (w == 6) {
        /* the row's blocks also go into tfac, laid out for the sweeps of
         * ic_apply: L_k^-1 at the diagonal entry (the 6x6 triangular solves
         * become products, without a chain of dependent divisions); U_kj =
         * L_k^-1 T_kj, transposed, at each upper entry (the backward sweep);
         * and at each lower entry (k, i < k) a copy of U_ik from row i, which
         * is final, so that the forward sweep streams its row's blocks instead
         * of gathering them from the rows above */
        double Li[36];
        lower_inverse6(D, Li);
        float *Lf = s->tfac + 36 * dk;
        for (int a = 0; a < 36; a++) Lf[a] = (float)Li[a];
        for (size_t q = dk + 1; q < end; q++) {
            double *B = s->fac + 36 * q;
            float *Bt = s->tfac + 36 * q;
            lower_multiply6(Li, B);
            for (int a = 0; a < 6; a++)
                for (int b = 0; b < 6; b++) Bt[6 * b + a] = (float)B[6 * a + b];
        }
        for (size_t q = s->row[k]; q < dk; q++) {
            const double *U = s->fac + 36 * s->mpos[q];
            float *Uf = s->tfac + 36 * q;
            for (int a = 0; a < 36; a++) Uf[a] = (float)U[a];
        }
        return 0;
    }
    for (size_t q = dk + 1; q < end; q++) lower_solve_block(D, s->fac + ww * q, w);
    return 0;
}

SF_INLINE int ic_factor_w(const struct sf_engine *e, struct overdamped *s, double shift, const int w)
{
    const size_t K = (size_t)s->n_domains, n = e->n;
    int fail = 0;
#pragma omp parallel for schedule(dynamic, 1) if (K > 1 && n >= SF_OMP_MIN) reduction(| : fail)
    for (size_t d = 0; d < K; d++)
        for (size_t k = s->dom_start[d]; k < s->dom_start[d + 1]; k++)
            if (ic_row_w(s, k, shift, w)) {
                fail = 1;
                break;
            }
    if (fail) return 1;
    for (size_t k = s->dom_start[K]; k < n; k++)
        if (ic_row_w(s, k, shift, w)) return 1;
    return 0;
}

static int ic_factor(const struct sf_engine *e, struct overdamped *s, double shift)
{
    return s->w == 6 ? ic_factor_w(e, s, shift, 6) : ic_factor_w(e, s, shift, 3);
}

/* U^T y = r, row k: y_k = L_k^-1 (t_k - sum_{i < k} U_ik^T y_i), i ascending
 * (the order in which the column sweep subtracted them) */
SF_INLINE void ic_forward_row(const struct overdamped *s, double *t, size_t k, const int w)
{
    const size_t ww = (size_t)w * w, dk = s->dpos[k];
    double *y = t + (size_t)w * k;
    if (w == 6) {
        struct sf_row6 acc = row6_load(y);
        for (size_t q = s->row[k]; q < dk; q++) {
            const float *U = s->tfac + 36 * q; /* U_ik */
            const double *yi = t + 6 * (size_t)s->col[q];
            struct sf_row6 v = {{{0, 0}, {0, 0}, {0, 0}}};
            for (int a = 0; a < 6; a++) row6_axpyf(&v, yi[a], U + 6 * a);
            for (int h = 0; h < 3; h++) acc.v[h] -= v.v[h];
        }
        double r[6];
        row6_store(r, acc);
        const float *Li = s->tfac + 36 * dk; /* L_k^-1: six independent dot products, no chain */
        for (int a = 0; a < 6; a++) {
            double v = 0;
            for (int c = 0; c <= a; c++) v += (double)Li[6 * a + c] * r[c];
            y[a] = v;
        }
        return;
    }
    for (size_t q = s->row[k]; q < dk; q++) {
        const double *U = s->fac + ww * s->mpos[q];
        const double *yi = t + (size_t)w * (size_t)s->col[q];
        for (int b = 0; b < w; b++) {
            double v = 0;
            for (int a = 0; a < w; a++) v += U[w * a + b] * yi[a];
            y[b] -= v;
        }
    }
    const double *L = s->fac + ww * dk;
    for (int a = 0; a < w; a++) {
        double v = y[a];
        for (int c = 0; c < a; c++) v -= L[w * a + c] * y[c];
        y[a] = v / L[w * a + a];
    }
}

/* U z = y, row k: z_k = L_k^-T (y_k - sum_{j > k} U_kj z_j) */
SF_INLINE void ic_backward_row(const struct overdamped *s, double *t, size_t k, const int w)
{
    const size_t ww = (size_t)w * w, dk = s->dpos[k];
    double *z = t + (size_t)w * k;
    if (w == 6) {
        struct sf_row6 acc = row6_load(z);
        for (size_t q = dk + 1; q < s->row[k + 1]; q++) {
            const float *Ut = s->tfac + 36 * q; /* U_kj transposed */
            const double *zj = t + 6 * (size_t)s->col[q];
            struct sf_row6 v = {{{0, 0}, {0, 0}, {0, 0}}};
            for (int b = 0; b < 6; b++) row6_axpyf(&v, zj[b], Ut + 6 * b);
            for (int h = 0; h < 3; h++) acc.v[h] -= v.v[h];
        }
        double r[6];
        row6_store(r, acc);
        /* z_k = L_k^-T r = sum_c r_c (row c of L_k^-1), zero above its diagonal */
        const float *Li = s->tfac + 36 * dk;
        struct sf_row6 out = {{{0, 0}, {0, 0}, {0, 0}}};
        for (int c = 0; c < 6; c++) row6_axpyf(&out, r[c], Li + 6 * c);
        row6_store(z, out);
        return;
    }
    for (size_t q = dk + 1; q < s->row[k + 1]; q++) {
        const double *U = s->fac + ww * q;
        const double *zj = t + (size_t)w * (size_t)s->col[q];
        for (int a = 0; a < w; a++) {
            double v = 0;
            for (int b = 0; b < w; b++) v += U[w * a + b] * zj[b];
            z[a] -= v;
        }
    }
    const double *L = s->fac + ww * dk;
    for (int a = w - 1; a >= 0; a--) {
        double v = z[a];
        for (int c = a + 1; c < w; c++) v -= L[w * c + a] * z[c];
        z[a] = v / L[w * a + a];
    }
}

/* z = (U^T U)^-1 r through the work vector in the solver order; returns r . z.
 * Forward: the slabs in parallel, then the separator; backward: the
 * separator, then the slabs in parallel. */
SF_INLINE void ic_apply_ws_w(const struct sf_engine *e, struct overdamped *s, const int w)
{
    const size_t n = e->n, n3 = 3 * n, K = (size_t)s->n_domains, sep = s->dom_start[K];
    double *t = s->xa;
#pragma omp for schedule(static)
    for (size_t k = 0; k < n; k++)
        for (int d = 0; d < w; d++) t[(size_t)w * k + (size_t)d] = s->r[uidx(n3, (size_t)s->perm[k], d)];
#pragma omp for schedule(dynamic, 1)
    for (size_t d = 0; d < K; d++)
        for (size_t k = s->dom_start[d]; k < s->dom_start[d + 1]; k++) ic_forward_row(s, t, k, w);
#pragma omp single
    {
        for (size_t k = sep; k < n; k++) ic_forward_row(s, t, k, w);
        for (size_t k = n; k-- > sep;) ic_backward_row(s, t, k, w);
    }
#pragma omp for schedule(dynamic, 1)
    for (size_t d = 0; d < K; d++)
        for (size_t k = s->dom_start[d + 1]; k-- > s->dom_start[d];) ic_backward_row(s, t, k, w);
#pragma omp for schedule(static)
    for (size_t k = 0; k < n; k++)
        for (int d = 0; d < w; d++) s->z[uidx(n3, (size_t)s->perm[k], d)] = t[(size_t)w * k + (size_t)d];
}

/* z = (U^T U)^-1 r through the work vector in the solver order, orphaned
 * (see dot_ws). Forward: the slabs in parallel, then the separator;
 * backward: the separator, then the slabs in parallel. */
static void ic_apply_ws(const struct sf_engine *e, struct overdamped *s)
{
    if (s->w == 6) ic_apply_ws_w(e, s, 6);
    else ic_apply_ws_w(e, s, 3);
}

/* the same in its own parallel region; returns r . z */
static double ic_apply(const struct sf_engine *e, struct overdamped *s)
{
    SF_OMP_REGION(sf_omp_team(e->n), ic_apply_ws(e, s));
    return dot(s, s->r, s->z);
}

/* kdt k n n^T of every pair in contact into the translational part of the
 * diagonal blocks (w x w per particle) */
static void contact_diagonal(const struct sf_engine *e, const struct overdamped *s, double *blocks)
{
    const size_t n = e->n, w = (size_t)s->w;
    const double kk = s->kdt * s->k_contact;
#pragma omp parallel for schedule(static) if (n >= SF_OMP_MIN)
    for (size_t i = 0; i < n; i++) {
        const struct sf_pair *p = e->pairs + e->pair_start[i];
        double *B = blocks + w * w * i;
        for (int32_t q = 0; q < e->pair_count[i]; q++) {
            if (!(p[q].gap < 0)) continue;
            for (size_t a = 0; a < 3; a++)
                for (size_t b = 0; b < 3; b++) B[w * a + b] += kk * p[q].n[a] * p[q].n[b];
        }
    }
}

/* -kdt k n n^T into the pair blocks of the pairs in contact */
static void contact_offdiagonal(const struct sf_engine *e, const struct overdamped *s, double *pblk)
{
    const size_t n = e->n, w = (size_t)s->w;
    const double kk = s->kdt * s->k_contact;
#pragma omp parallel for schedule(static) if (n >= SF_OMP_MIN)
    for (size_t i = 0; i < n; i++) {
        const struct sf_pair *p = e->pairs + e->pair_start[i];
        for (int32_t q = 0; q < e->pair_count[i]; q++) {
            if (!(p[q].gap < 0)) continue;
            double *B = pblk + w * w * (e->pair_start[i] + (size_t)q);
            for (size_t a = 0; a < 3; a++)
                for (size_t b = 0; b < 3; b++) B[w * a + b] -= kk * p[q].n[a] * p[q].n[b];
        }
    }
}

/* b' -= kdt K U_inf: the overlap change of the imposed flow over the step
 * (relative imposed velocity u_inf(y_i) - u_inf(y_j) - image le_velocity, along x) */
static void contact_rhs(const struct sf_engine *e, const struct overdamped *s, double *b)
{
    const size_t n = e->n;
    const double kk = s->kdt * s->k_contact;
#pragma omp parallel for schedule(static) if (n >= SF_OMP_MIN)
    for (size_t i = 0; i < n; i++) {
        const struct sf_pair *p = e->pairs + e->pair_start[i];
        double acc[3] = {0, 0, 0};
        for (int32_t q = 0; q < e->pair_count[i]; q++) {
            if (!(p[q].gap < 0)) continue;
            const double rel = s->uinf[3 * i] - s->uinf[3 * (size_t)p[q].j] - (double)p[q].image * e->le_velocity;
            const double nv = p[q].n[0] * rel;
            for (int a = 0; a < 3; a++) acc[a] += kk * p[q].n[a] * nv;
        }
        for (int a = 0; a < 3; a++) b[3 * i + (size_t)a] -= acc[a];
    }
}

#ifdef SF_DUMP_SOLVES
/* Bench-only (tests/bench/cholmod.sh builds with -DSF_DUMP_SOLVES; the normal
 * build has none of this): every solve with |b'| > 0 writes SF_DUMP_DIR/solve-NNNNNN.bin,
 * all in the solver order (s->perm), particle-major, w per particle:
 *   char magic[8] "SFDUMP1"; int64 n, w, blocks, iterations, step;
 *   double tolerance, residual, cpu_build, cpu_ic, cpu_cg  [s, thread CPU];
 *   int64 row[n + 1]; int32 col[blocks]; double val[w*w*blocks] (row-major blocks);
 *   int32 id[n] (the frame's index of the particle at each solver position);
 *   double b[w n], x0[w n] (warm start), x[w n] (sf's solution).
 * cpu_build is all of build_preconditioner (assembly included), cpu_ic its IC(0)
 * factor (with the sweeps' layout, tfac), cpu_cg cg_assembled. */
#include <time.h>
static double dump_cpu_ic; /* set by build_preconditioner */
static double *dump_x0;    /* the warm start of the solve (never freed: one per process) */
static long dump_count;
static double dump_clock(void)
{
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}
static void dump_vec(FILE *f, const struct sf_engine *e, const struct overdamped *s, const double *v)
{
    for (size_t k = 0; k < e->n; k++)
        for (int d = 0; d < s->w; d++) fwrite(&v[uidx(3 * e->n, (size_t)s->perm[k], d)], sizeof *v, 1, f);
}
static void dump_solve(const struct sf_engine *e, const struct overdamped *s, const double *x0, long long step,
                       long it, double res, double cpu_build, double cpu_cg)
{
    const char *dir = getenv("SF_DUMP_DIR");
    if (!dir || !s->assembled) return;
    char path[4096];
    snprintf(path, sizeof path, "%s/solve-%06ld.bin", dir, dump_count++);
    FILE *f = fopen(path, "wb");
    if (!f) return;
    const size_t n = e->n, nb = s->row[n], ww = (size_t)s->w * (size_t)s->w;
    const int64_t h[5] = {(int64_t)n, s->w, (int64_t)nb, it, step};
    const double d[5] = {s->tolerance, res, cpu_build, dump_cpu_ic, cpu_cg};
    fwrite("SFDUMP1", 8, 1, f);
    fwrite(h, sizeof h, 1, f);
    fwrite(d, sizeof d, 1, f);
    for (size_t k = 0; k <= n; k++) {
        int64_t r = (int64_t)s->row[k];
        fwrite(&r, sizeof r, 1, f);
    }
    fwrite(s->col, sizeof *s->col, nb, f);
    fwrite(s->val, sizeof *s->val, ww * nb, f);
    for (size_t k = 0; k < n; k++) {
        int32_t id = e->order ? e->order[s->perm[k]] : s->perm[k];
        fwrite(&id, sizeof id, 1, f);
    }
    dump_vec(f, e, s, s->b);
    dump_vec(f, e, s, x0);
    dump_vec(f, e, s, s->x);
    fclose(f);
}
#endif

static enum sf_err build_preconditioner(const struct sf_engine *e, struct overdamped *s)
{
    const int w = s->w;
    const size_t n = e->n, n3 = 3 * n;
    assemble_blocks(e, w, s->blocks);
    if (s->kdt > 0) contact_diagonal(e, s, s->blocks);
    s->ic_ok = 0;
    if (s->assembled) {
        enum sf_err err = assemble_matrix(e, s);
        if (err) return err;
        if (s->precond == PRECOND_IC) {
#ifdef SF_DUMP_SOLVES
            const double t_ic = dump_clock();
#endif
            static const double shifts[] = {0, 1e-3, 1e-2, 1e-1, 1};
            for (size_t k = 0; k < sizeof shifts / sizeof *shifts && !s->ic_ok; k++)
                if (!ic_factor(e, s, shifts[k])) {
                    s->ic_ok = 1;
                    s->ic_shift = shifts[k];
                }
            if (!s->ic_ok) s->ic_failures++;
#ifdef SF_DUMP_SOLVES
            dump_cpu_ic = dump_clock() - t_ic;
#endif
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

/* z = M^-1 r for the block-diagonal or Jacobi preconditioner, orphaned (see
 * dot_ws): chunk c of the particles' r . z into buf[c] */
static void block_precondition_ws(const struct sf_engine *e, struct overdamped *s, double *buf)
{
    const int w = s->w;
    const size_t n = e->n, n3 = 3 * n;
    const size_t nc = particle_chunks(e);
    const double *r = s->r;
    double *z = s->z;
#pragma omp for schedule(static)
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
        buf[c] = t;
    }
}

/* z = M^-1 r, orphaned (see dot_ws); returns r . z, the same in every thread */
static double precondition_ws(const struct sf_engine *e, struct overdamped *s, double *buf)
{
    if (s->ic_ok) {
        ic_apply_ws(e, s);
        dot_ws(s, s->r, s->z, buf);
        return sum_buf(buf, n_chunks(s));
    }
    block_precondition_ws(e, s, buf);
    return sum_buf(buf, particle_chunks(e));
}

/* z = M^-1 r; returns r . z */
static double precondition(const struct sf_engine *e, struct overdamped *s)
{
    if (s->ic_ok) return ic_apply(e, s);
    SF_OMP_REGION(e->n > CHUNK && omp_get_max_threads() > 1, block_precondition_ws(e, s, s->partial));
    return sum_buf(s->partial, particle_chunks(e));
}

/* Preconditioned CG on the assembled matrix from s->x, to |r| <= goal: the
 * iterations of the loop in solve(), run by every thread of one team for all
 * of them (cg_assembled) instead of five regions per iteration (each a fork
 * and a join, with passive waiting a futex sleep and wake-up), or by the one
 * thread without a region. The vector operations are worksharing loops, and
 * every thread sums the same chunk sums in the same order, so all agree on
 * alpha, beta and when to stop. The chunk sums alternate between two
 * buffers: a buffer is written again only after the barrier of the
 * reduction between, which each thread reaches after it has read it. The
 * operations and their order are those of the loop in solve(), so the
 * result is bitwise the same. The master's count and residual into *it_out,
 * *res_out. */
static void cg_assembled_ws(const struct sf_engine *e, struct overdamped *s, double goal, long *it_out,
                            double *res_out)
{
    const size_t nc = n_chunks(s);
    double *const bufs[2] = {s->partial, s->partial + (nc ? nc : 1)};
    int k = 0;
    long it = 0;
    double res = 0;
    for (;;) {
        matvec_bsr_ws(e, s, s->x, s->q);
        residual_ws(s, bufs[k]);
        double rr = sum_buf(bufs[k], nc);
        k ^= 1;
        res = sqrt(rr);
        if (res <= goal || !isfinite(res) || it >= s->max_iterations) break;
        double rz = precondition_ws(e, s, bufs[k]);
        k ^= 1;
        direction_ws(s, 0.0);
        while (it < s->max_iterations) {
            matvec_bsr_ws(e, s, s->p, s->q);
            dot_ws(s, s->p, s->q, bufs[k]);
            double pq = sum_buf(bufs[k], nc);
            k ^= 1;
            if (!(pq > 0)) { rr = NAN; break; }
            double alpha = rz / pq;
            update_ws(s, alpha, bufs[k]);
            rr = sum_buf(bufs[k], nc);
            k ^= 1;
            it++;
            if (!(sqrt(rr) > goal)) break;
            double rz_new = precondition_ws(e, s, bufs[k]);
            k ^= 1;
            double beta = rz_new / rz;
            rz = rz_new;
            direction_ws(s, beta);
        }
        if (!isfinite(rr)) { res = NAN; break; }
    }
#pragma omp master
    {
        *it_out = it;
        *res_out = res;
    }
}

static void cg_assembled(const struct sf_engine *e, struct overdamped *s, double goal, long *it_out, double *res_out)
{
    SF_OMP_REGION(sf_omp_team(e->n), cg_assembled_ws(e, s, goal, it_out, res_out));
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
    if (s->kdt > 0) contact_rhs(e, s, s->b);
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
#ifdef SF_DUMP_SOLVES
        double *x0 = realloc(dump_x0, m * sizeof *x0); /* the warm start, kept for the dump */
        if (!x0) return sf_err_set(SF_ERR_NOMEM, "out of memory for the solve dump");
        memcpy(dump_x0 = x0, s->x, m * sizeof *x0);
        const double t0 = dump_clock();
#endif
        enum sf_err err = build_preconditioner(e, s);
        if (err) return err;
        const double goal = s->tolerance * bnorm;
#ifdef SF_DUMP_SOLVES
        const double t1 = dump_clock();
#endif
        if (s->assembled) cg_assembled(e, s, goal, &it, &res);
        else for (;;) {
            /* (re)start from the true residual (the assembled product when there is
             * one: tests/unit/test_overdamped.c checks it against the matrix-free one) */
            matvec(e, s, s->x, s->q);
            double rr = residual(s);
            res = sqrt(rr);
            if (res <= goal || !isfinite(res) || it >= s->max_iterations) break;
            double rz = precondition(e, s);
            direction(s, 0.0);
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
                direction(s, beta);
            }
            if (!isfinite(rr)) { res = NAN; break; }
        }
        res /= bnorm;
#ifdef SF_DUMP_SOLVES
        dump_solve(e, s, x0, step, it, res, t1 - t0, dump_clock() - t1);
#endif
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
static enum sf_err finish(struct sf_engine *e, struct overdamped *s)
{
    /* nothing in the next step uses them: only a step that writes a frame
     * (sf-run sets want_stress then) needs forces, torques and stress */
    if (e->want_stress && s->implicit) {
        /* the frame's velocities and stress: the instantaneous (explicit)
         * solve at these positions; the implicit U waits in uimp for the next step */
        const size_t n3 = 3 * e->n;
        memcpy(s->uimp, e->v, n3 * sizeof *e->v);
        if (e->rotation) memcpy(s->uimp + n3, e->omega, n3 * sizeof *e->omega);
        s->uimp_saved = 1;
        const double kdt = s->kdt;
        s->kdt = 0;
        enum sf_err err = solve(e, s, (long long)e->step, GUESS_PREVIOUS, 0.0);
        s->kdt = kdt;
        if (err) return err;
    }
    if (e->want_stress) sf_engine_forces(e);
    snprintf(e->integrator_status, sizeof e->integrator_status, "dt %.3g (%s) CG %ld it residual %.2g", e->dt,
             s->dt_by, s->step_iterations, s->last_residual);
    return SF_OK;
}

/* the implicit U back into e->v, e->omega (after a frame's explicit solve) */
static void restore_implicit(struct sf_engine *e, struct overdamped *s)
{
    if (!s->uimp_saved) return;
    const size_t n3 = 3 * e->n;
    memcpy(e->v, s->uimp, n3 * sizeof *e->v);
    if (e->rotation) memcpy(e->omega, s->uimp + n3, n3 * sizeof *e->omega);
    s->uimp_saved = 0;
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
    restore_implicit(e, s);
    /* implicit contact: the stored U was solved for next_dt, so the step is that long */
    double dt = s->implicit ? s->next_dt : choose_dt(e, s);
    s->kdt = s->implicit ? s->theta * dt : 0;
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
    if (s->implicit) { /* the next step's dt, from the velocities of this one, then its U */
        s->next_dt = choose_dt(e, s);
        s->kdt = s->theta * s->next_dt;
    }
    if ((err = solve(e, s, (long long)e->step + 1, last, ratio))) return err;
    e->step++;
    e->time += dt;
    remember(e, s, dt, 1);
    if (s->implicit) e->dt = s->next_dt;
    return finish(e, s);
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
    free(s->fac);
    free(s->pblk);
    free(s->xa);
    free(s->ya);
    free(s->cur);
    free(s->prev);
    free(s->ustar);
    free(s->perm);
    free(s->iperm);
    free(s->dom_start);
    free(s->okey);
    free(s->odom);
    free(s->osorted);
    free(s->ocount);
    free(s->mpos);
    free(s->src);
    free(s->srccnt);
    free(s->uimp);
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
    const char *ord = sf_scene_text(c, "ordering");
    s->ordering = ord && !strcmp(ord, "index") ? ORDER_INDEX : ORDER_CELLS;
    s->domains_param = sf_scene_is_set(c, "ic_domains") ? (long)sf_scene_number(c, "ic_domains") : 0;
    const char *imp = sf_scene_text(c, "contact_implicit");
    s->implicit = imp && !strcmp(imp, "on");
    s->theta = sf_scene_number(c, "implicit_theta");
    s->n_domains = 1;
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
    size_t m = s->m, nc = n_chunks(s);
    int bad = 0;
    double **vecs[] = {&s->x, &s->r, &s->z, &s->p, &s->q, &s->b, &s->uinf, &s->inv_diag,
                       &s->xa, &s->ya, &s->cur, &s->prev, &s->ustar};
    for (size_t k = 0; k < sizeof vecs / sizeof *vecs; k++) bad |= !(*vecs[k] = calloc(m, sizeof(double)));
    bad |= !(s->blocks = calloc((size_t)s->w * s->w * n, sizeof(double)));
    bad |= !(s->partial = calloc(2 * (nc ? nc : 1), sizeof(double))); /* two buffers: cg_assembled */
    bad |= !(s->u0 = calloc(3 * n, sizeof(double)));
    bad |= !(s->vn = calloc(3 * n, sizeof(double)));
    bad |= !(s->row = calloc(n + 1, sizeof(size_t)));
    bad |= !(s->dpos = calloc(n ? n : 1, sizeof(size_t)));
    bad |= !(s->perm = calloc(n ? n : 1, sizeof(int32_t)));
    bad |= !(s->iperm = calloc(n ? n : 1, sizeof(int32_t)));
    bad |= !(s->okey = calloc(n ? n : 1, sizeof(int32_t)));
    bad |= !(s->odom = calloc(n ? n : 1, sizeof(int32_t)));
    bad |= !(s->osorted = calloc(n ? n : 1, sizeof(int32_t)));
    bad |= !(s->dom_start = calloc(64 + 2, sizeof(size_t)));
    for (size_t i = 0; i < n && !bad; i++) s->perm[i] = s->iperm[i] = (int32_t)i;
    if (s->implicit) bad |= !(s->uimp = calloc(m ? m : 1, sizeof(double)));
    if (bad) return sf_err_set(SF_ERR_NOMEM, "out of memory for the overdamped solver (%zu unknowns)", m);
    if (s->implicit && !s->assembled)
        return sf_err_set(SF_ERR_USAGE, "contact_implicit on needs the assembled matrix (every resistive pair effect "
                                        "with an offdiagonal hook)");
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
    s->k_contact = t.stiffness;
    if (!sf_scene_is_set(c, "dt_max"))
        s->dt_max = isfinite(e->dt_limit) ? sf_scene_number(c, "dt_max_over_limit") * e->dt_limit : 1.0;
    /* implicit contact: no stability bound from the contacts; unset, dt_max is
     * 100 times the explicit limit (a guard, not a limit: disp_max and
     * strain_max set dt) */
    if (s->implicit && !sf_scene_is_set(c, "dt_max") && isfinite(e->dt_limit)) s->dt_max = 100 * e->dt_limit;
    if (s->implicit) {
        e->dt_limit = HUGE_VAL;
        snprintf(e->limit_name, sizeof e->limit_name, "none (contact implicit)");
    }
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
    M_METHOD, M_PRECONDITIONER, M_MATRIX, M_ORDERING, M_IC_DOMAINS, M_IC_SEPARATOR, M_WARM_START, M_IC_SHIFT,
    M_IC_FAILURES, M_PREVIOUS_DT, M_CONTACT_IMPLICIT, M_IMPLICIT_THETA, M_IMPLICIT_DT, M_DISP_MAX,
    M_DT_MAX, M_STRAIN_MAX, M_DT_BY, M_TOLERANCE, M_MAX_ITERATIONS, M_ITERATIONS, M_ITERATIONS_STEP,
    M_ITERATIONS_MAX, M_ITERATIONS_TOTAL, M_SOLVES, M_RESIDUAL, M_UNKNOWNS, M_COUNT
};
static const struct sf_meta_desc meta[M_COUNT] = {
    {"sf.run.method", SF_META_CHOICE, "", "euler|heun", "position update"},
    {"sf.run.preconditioner", SF_META_CHOICE, "", "jacobi|block|ic", "preconditioner of the resistance solve"},
    {"sf.run.matrix", SF_META_CHOICE, "", "assembled|matrix-free", "how the resistance matrix is applied"},
    {"sf.run.ordering", SF_META_CHOICE, "", "cells|index", "the solver's order of the particles"},
    {"sf.run.ic_domains", SF_META_INTEGER, "", NULL, "slabs of the cells ordering (IC(0) in parallel)"},
    {"sf.run.ic_separator", SF_META_INTEGER, "", NULL, "particles on the slabs' interfaces, ordered last"},
    {"sf.run.warm_start", SF_META_CHOICE, "", "previous|linear", "first guess of each solve"},
    {"sf.run.ic_shift", SF_META_NUMBER, "", NULL, "diagonal shift the last IC(0) factor needed"},
    {"sf.run.ic_failures", SF_META_INTEGER, "", NULL, "IC(0) factorisations that fell back to the block diagonal"},
    {"sf.run.previous_dt", SF_META_NUMBER, "time", NULL, "dt of the last step (linear warm start; 0: no history)"},
    {"sf.run.contact_implicit", SF_META_CHOICE, "", "off|on", "linearised contact stiffness inside the solve"},
    {"sf.run.implicit_theta", SF_META_NUMBER, "", NULL, "weight of dt K in the implicit solve (0: off)"},
    {"sf.run.implicit_dt", SF_META_NUMBER, "time", NULL, "dt of the next step (contact implicit)"},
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
static const char *const fields[] = {FIELD_PREV_V, FIELD_PREV_W, FIELD_IMP_V, FIELD_IMP_W};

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
        /* implicit contact: the velocities the next step moves with, and its dt */
        int have_imp = 0;
        if (s->implicit) {
            const double *iv = sf_frame_f64(frame, FIELD_IMP_V, 3);
            const double *iw = e->rotation ? sf_frame_f64(frame, FIELD_IMP_W, 3) : NULL;
            double ndt = 0;
            if ((err = meta_num(frame, M_IMPLICIT_DT, &ndt))) return err;
            if (iv && (iw || !e->rotation) && ndt > 0) {
                sf_engine_gather(e, iv, e->v, 3);
                if (iw) sf_engine_gather(e, iw, e->omega, 3);
                s->next_dt = ndt;
                have_imp = 1;
            } else { /* from a frame without them: as a fresh start does */
                s->next_dt = choose_dt(e, s);
                s->kdt = s->theta * s->next_dt;
                if ((err = solve(e, s, (long long)e->step, GUESS_PREVIOUS, 0.0))) return err;
                have_imp = 1;
            }
        }
        /* the warm-start history: U' now from the velocities, the step
         * before from the checkpoint fields */
        imposed(e, s);
        remember(e, s, 0, 0);
        const double *pv = sf_frame_f64(frame, FIELD_PREV_V, 3);
        const double *pw = e->rotation ? sf_frame_f64(frame, FIELD_PREV_W, 3) : NULL;
        double pdt;
        if ((err = meta_num(frame, M_PREVIOUS_DT, &pdt))) return err;
        if (pv && (pw || !e->rotation) && sf_frame_meta_get(frame, meta[M_PREVIOUS_DT].key)) {
            sf_engine_gather(e, pv, s->prev, 3);
            if (pw) sf_engine_gather(e, pw, s->prev + 3 * e->n, 3);
            s->last_dt = pdt;
            s->have_prev = s->last_dt > 0;
        }
        /* the next step's dt: what sf-run sizes --strain/--time with */
        e->dt = have_imp ? s->next_dt : choose_dt(e, s);
        return SF_OK;
    }
    s->kdt = 0;
    enum sf_err err = solve(e, s, (long long)e->step, GUESS_PREVIOUS, 0.0);
    if (err) return err;
    if (s->implicit) { /* the first step's dt from the explicit solve, then U for it */
        s->next_dt = choose_dt(e, s);
        s->kdt = s->theta * s->next_dt;
        if ((err = solve(e, s, (long long)e->step, GUESS_PREVIOUS, 0.0))) return err;
    }
    remember(e, s, 0, 0);
    s->step_iterations = s->last_iterations;
    int want = e->want_stress;
    e->want_stress = 1;
    e->dt = s->implicit ? s->next_dt : choose_dt(e, s);
    err = finish(e, s);
    e->want_stress = want;
    return err;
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
    if ((err = sf_meta_set_text(f, &meta[M_ORDERING], s->ordering == ORDER_INDEX ? "index" : "cells")) ||
        (err = sf_meta_set_integer(f, &meta[M_IC_DOMAINS], s->n_domains)) ||
        (err = sf_meta_set_integer(f, &meta[M_IC_SEPARATOR], (long long)(e->n - s->dom_start[s->n_domains]))))
        return err;
    /* the warm-start history (linear): restart continues bit for bit */
    const size_t n = e->n;
    if (s->warm == WARM_LINEAR && s->have_prev) {
        struct sf_field *fv, *fw = NULL;
        if ((err = sf_frame_add_field(f, FIELD_PREV_V, SF_DTYPE_F64, 3, "a/time", &fv))) return err;
        sf_engine_scatter(e, s->prev, fv->data, 3);
        if (e->rotation) {
            if ((err = sf_frame_add_field(f, FIELD_PREV_W, SF_DTYPE_F64, 3, "1/time", &fw))) return err;
            sf_engine_scatter(e, s->prev + 3 * n, fw->data, 3);
        }
        if ((err = sf_meta_set_number(f, &meta[M_PREVIOUS_DT], s->last_dt))) return err;
    } else {
        sf_frame_remove_field(f, FIELD_PREV_V);
        sf_frame_remove_field(f, FIELD_PREV_W);
        if ((err = sf_meta_set_number(f, &meta[M_PREVIOUS_DT], 0))) return err;
    }
    if ((err = sf_meta_set_text(f, &meta[M_CONTACT_IMPLICIT], s->implicit ? "on" : "off")) ||
        (err = sf_meta_set_number(f, &meta[M_IMPLICIT_THETA], s->implicit ? s->theta : 0.0)))
        return err;
    if (s->implicit) {
        struct sf_field *fv, *fw;
        const double *u = s->uimp_saved ? s->uimp : e->v, *w = s->uimp_saved ? s->uimp + 3 * n : e->omega;
        if ((err = sf_frame_add_field(f, FIELD_IMP_V, SF_DTYPE_F64, 3, "a/time", &fv))) return err;
        sf_engine_scatter(e, u, fv->data, 3);
        if (e->rotation) {
            if ((err = sf_frame_add_field(f, FIELD_IMP_W, SF_DTYPE_F64, 3, "1/time", &fw))) return err;
            sf_engine_scatter(e, w, fw->data, 3);
        }
        if ((err = sf_meta_set_number(f, &meta[M_IMPLICIT_DT], s->next_dt))) return err;
    } else {
        sf_frame_remove_field(f, FIELD_IMP_V);
        sf_frame_remove_field(f, FIELD_IMP_W);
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

/* The engine reorders the particles (sf_engine_sort, between steps): the
 * vectors a step reads from the one before follow — the warm-start history
 * (cur, prev) and the implicit U waiting in uimp. Everything else is
 * recomputed within a step (the solver order, the matrix, its factor). */
static enum sf_err overdamped_permute(struct sf_engine *e, const int32_t *from, double *scratch)
{
    struct overdamped *s = e->integrator_state;
    const size_t n3 = 3 * e->n;
    double *vec[] = {s->cur, s->prev, s->uimp};
    for (size_t a = 0; a < sizeof vec / sizeof *vec; a++) {
        if (!vec[a]) continue;
        sf_engine_permute(e, from, vec[a], 3, scratch);
        if (s->m > n3) sf_engine_permute(e, from, vec[a] + n3, 3, scratch);
    }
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
    {"contact_implicit", SF_PARAM_CHOICE, "", "off", 0, 0, 0, "off|on", "on: the linearised contact stiffness k n n^T inside the resistance solve ((R + dt K) U = F, linearly implicit in the overlaps), so that no contact-stability bound limits dt (dt_max unset: 100x that bound); frames then carry the explicit solve's velocities and stress, and the next step's U as a checkpoint field. Off by default: at phi 0.62 (N 800, St 0.01) it missed the converged reference by P +4.5% (heun, theta 0.5) where the explicit default stays within 0.3% at 1.25x the steps (tests/bench/RESULTS-overdamped.md)"},
    {"implicit_theta", SF_PARAM_NUMBER, "", "0.5", 0, 1e-6, 1, NULL, "with contact_implicit on, the stiffness enters the solve as theta dt K: 1 is backward Euler in the overlaps (first order), 0.5 the trapezoidal rule"},
    {"ordering", SF_PARAM_CHOICE, "", "cells", 0, 0, 0, "cells|index", "the solver's order of the particles (assembled matrix): cell order in ic_domains slabs along the longest axis, the slabs' interfaces last (IC(0) then factors and applies the slabs in parallel), or the particles' own order in one piece"},
    {"ic_domains", SF_PARAM_INTEGER, "", NULL, 0, 1, 64, NULL, "slabs of the cells ordering; when unset, the largest power of 2 <= min(N/1000, 16, L/(10 a)) along the longest side L (a function of the system only: results never depend on the thread count)"},
    {"warm_start", SF_PARAM_CHOICE, "", "previous", 0, 0, 0, "previous|linear", "first guess of each solve: the last solution, or extrapolated linearly in time from the last two"},
    {"skin", SF_PARAM_NUMBER, "a", "0.2", 0, 0, 10, NULL, "neighbour-list skin beyond the largest interaction range"},
    {"sort_every", SF_PARAM_INTEGER, "", "20", 0, 0, 1e9, NULL, "steps between spatial reorderings of the particles in memory (Morton order of cells, for cache locality; frames keep the input's order); 0: never"},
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
    .permute = overdamped_permute,
};
