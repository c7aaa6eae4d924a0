/* sf_bin: velocity fluctuations and block profiles (see sf_bin.h, SPEC §4). */
#include "sf_bin.h"

#include <gsl/gsl_cdf.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sf_flow.h"
#include "sf_scene.h"

/* ------------------------------------------------------------------ */
/* wrapping                                                            */

/* Wrap y into [0, Ly); returns the number of periods removed. */
static double wrap_y(double y, double Ly, double *periods)
{
    double n = floor(y / Ly), w;
    if (fabs(n) <= 2) {
        w = y - n * Ly;
        if (w >= Ly) { w -= Ly; n += 1; }
        if (w < 0) w = 0;
    } else { /* many periods away, y - n Ly keeps none of y's digits (y = 1e300 gave 1e47): fmod is exact */
        w = fmod(y, Ly);
        if (w < 0) w += Ly;
        if (!(w < Ly)) w = 0;
    }
    *periods = n;
    return w;
}

static double le_jump(const struct sf_frame *f)
{
    return f->boundary == SF_BOUNDARY_LEES_EDWARDS ? f->shear_rate * f->box[1] : 0.0;
}

/* ------------------------------------------------------------------ */
/* fluctuations                                                        */

struct yidx { double y; size_t i; };

static int cmp_yidx(const void *a, const void *b)
{
    const struct yidx *p = a, *q = b;
    if (p->y < q->y) return -1;
    if (p->y > q->y) return 1;
    return (p->i > q->i) - (p->i < q->i);
}

/* sum over virtual indices [a, b) of the periodic extension (a >= -N, b <= 2N):
 * virtual index m N + r is particle r with value v[r] + m shift */
static long double window_sum(const long double *prefix, size_t N, long a, long b, double shift)
{
    long double s = 0;
    long n = (long)N;
    for (long m = -1; m <= 1; m++) {
        long lo = a > m * n ? a : m * n, hi = b < (m + 1) * n ? b : (m + 1) * n;
        if (hi <= lo) continue;
        long r0 = lo - m * n, r1 = hi - m * n;
        s += prefix[r1] - prefix[r0] + (long double)(r1 - r0) * (long double)m * (long double)shift;
    }
    return s;
}

enum sf_err sf_bin_fluct(struct sf_frame *f, const struct sf_fluct_options *opt, double *mean_n)
{
    const double *pos = sf_frame_f64(f, SF_FIELD_POSITION, 3);
    const double *vel = sf_frame_f64(f, SF_FIELD_VELOCITY, 3);
    if (!pos) return sf_err_set(SF_ERR_FORMAT, "no '%s' field (f64 x3)", SF_FIELD_POSITION);
    if (!vel) return sf_err_set(SF_ERR_FORMAT, "no '%s' field (f64 x3): delta_u needs velocities", SF_FIELD_VELOCITY);
    int nc = opt->n_components;
    if (nc != 1 && nc != 3) return sf_err_set(SF_ERR_USAGE, "components: expected 1 or 3, got %d", nc);
    double Ly = f->box[1], eps = opt->epsilon;
    if (!(eps > 0) || !(2 * eps < Ly))
        return sf_err_set(SF_ERR_USAGE, "epsilon %g: expected 0 < epsilon < Ly/2 = %g", eps, Ly / 2);
    size_t N = f->n_particles;
    struct sf_field *fd = sf_frame_field(f, SF_FIELD_DELTA_U);
    if (fd && (fd->dtype != SF_DTYPE_F64 || fd->n_components != nc)) sf_frame_remove_field(f, SF_FIELD_DELTA_U);
    struct sf_field *fw = sf_frame_field(f, SF_FIELD_WINDOW_N);
    if (fw && (fw->dtype != SF_DTYPE_I32 || fw->n_components != 1)) sf_frame_remove_field(f, SF_FIELD_WINDOW_N);
    enum sf_err e = sf_frame_add_field(f, SF_FIELD_DELTA_U, SF_DTYPE_F64, nc, "a/time", &fd);
    if (!e) e = sf_frame_add_field(f, SF_FIELD_WINDOW_N, SF_DTYPE_I32, 1, "", &fw);
    if (e) return e;
    /* adding fields may move the field array: look everything up again */
    fd = sf_frame_field(f, SF_FIELD_DELTA_U);
    fw = sf_frame_field(f, SF_FIELD_WINDOW_N);
    pos = sf_frame_f64(f, SF_FIELD_POSITION, 3);
    vel = sf_frame_f64(f, SF_FIELD_VELOCITY, 3);
    double *du = fd->data;
    int32_t *cnt = fw->data;
    double total_n = 0;
    if (N) {
        struct yidx *order = malloc(N * sizeof *order);
        long double *prefix = malloc((size_t)nc * (N + 1) * sizeof *prefix);
        double *ys = malloc(N * sizeof *ys);
        double *us = malloc((size_t)nc * N * sizeof *us);
        if (!order || !prefix || !ys || !us) {
            free(order); free(prefix); free(ys); free(us);
            return sf_err_set(SF_ERR_NOMEM, "out of memory (%zu particles)", N);
        }
        double jump = le_jump(f);
        for (size_t i = 0; i < N; i++) {
            double periods;
            order[i].y = wrap_y(pos[3 * i + 1], Ly, &periods);
            order[i].i = i;
            /* the x velocity of the wrapped image (LE remap) */
            us[i] = vel[3 * i] - periods * jump;
        }
        qsort(order, N, sizeof *order, cmp_yidx);
        double *ux_wrapped = malloc(N * sizeof *ux_wrapped);
        if (!ux_wrapped) {
            free(order); free(prefix); free(ys); free(us);
            return sf_err_set(SF_ERR_NOMEM, "out of memory (%zu particles)", N);
        }
        memcpy(ux_wrapped, us, N * sizeof *us);
        for (size_t s = 0; s < N; s++) {
            size_t i = order[s].i;
            ys[s] = order[s].y;
            us[s] = ux_wrapped[i];
            for (int c = 1; c < nc; c++) us[(size_t)c * N + s] = vel[3 * i + (size_t)c];
        }
        for (int c = 0; c < nc; c++) {
            long double *p = prefix + (size_t)c * (N + 1);
            p[0] = 0;
            for (size_t s = 0; s < N; s++) p[s + 1] = p[s] + us[(size_t)c * N + s];
        }
        long n = (long)N, lo = -n, hi = 0;
#define VPOS(j) (ys[((j) % n + n) % n] + (double)((j) >= 0 ? (j) / n : -1) * Ly)
        for (long s = 0; s < n; s++) {
            double y = ys[s];
            while (lo < s && VPOS(lo) < y - eps) lo++;
            if (hi < s + 1) hi = s + 1;
            while (hi < 2 * n && VPOS(hi) <= y + eps) hi++;
            long count = hi - lo;
            size_t i = order[s].i;
            if (!opt->include_self) count--;
            cnt[i] = (int32_t)count;
            total_n += (double)count;
            for (int c = 0; c < nc; c++) {
                double shift = c == 0 ? jump : 0.0;
                double ui = us[(size_t)c * N + (size_t)s];
                long double sum = window_sum(prefix + (size_t)c * (N + 1), N, lo, hi, shift);
                if (!opt->include_self) sum -= ui;
                du[(size_t)nc * i + (size_t)c] = count > 0 ? fabs(ui - (double)(sum / (long double)count)) : 0.0;
            }
        }
#undef VPOS
        free(order); free(prefix); free(ys); free(us); free(ux_wrapped);
    }
    double mn = N ? total_n / (double)N : 0.0;
    if (mean_n) *mean_n = mn;
    e = sf_frame_meta_setf(f, "sf.fluct.epsilon", "%.17g", eps);
    if (!e) e = sf_frame_meta_set(f, "sf.fluct.self", opt->include_self ? "included" : "excluded");
    if (!e) e = sf_frame_meta_setf(f, "sf.fluct.components", "%d", nc);
    if (!e) e = sf_frame_meta_setf(f, "sf.fluct.mean_n", "%.17g", mn);
    return e;
}

/* ------------------------------------------------------------------ */
/* assignment: sphere–slab volumes and kernels                         */

double sf_bin_slab_fraction(double a, double lo, double hi)
{
    /* the volume fraction below height t is 1/2 + (3u - u^3)/4, u = t/a in [-1, 1];
     * the difference is written so that a thin slab loses no digits */
    double u0 = fmax(-1.0, fmin(1.0, lo / a)), u1 = fmax(-1.0, fmin(1.0, hi / a));
    if (!(u1 > u0)) return 0.0;
    return (u1 - u0) * (3.0 - (u1 * u1 + u1 * u0 + u0 * u0)) / 4.0;
}

/* [a] the standard deviation of the Gaussian before truncation at 3 sg, chosen so that
 * the truncated kernel has the variance W^2/12: truncation leaves sg^2 (1 - 6 phi(3)/erf(3/sqrt 2)) */
static double gauss_sigma(double W)
{
    double kappa = 1.0 - 6.0 * exp(-4.5) / sqrt(2 * M_PI) / erf(3.0 / M_SQRT2);
    return W / sqrt(12.0 * kappa);
}

double sf_bin_kernel_support(enum sf_bin_kernel k, double W)
{
    return k == SF_BIN_KERNEL_GAUSS ? 3.0 * gauss_sigma(W) : W * sqrt(7.0 / 8.0);
}

/* the 1D Lucy kernel of half-support c, normalised: (5/(4c)) (1 + 3u)(1 - u)^3, u = |t|/c < 1 */
static double lucy(double t, double c)
{
    double u = fabs(t) / c;
    if (u >= 1) return 0;
    double v = 1 - u;
    return 5.0 / (4.0 * c) * (1 + 3 * u) * v * v * v;
}

/* int_lo^hi (a^2 - s^2) lucy(d - s) ds on a piece where d - s keeps its sign:
 * the integrand is a polynomial of degree 6, so 4-point Gauss–Legendre is exact */
static double lucy_piece(double a, double c, double d, double lo, double hi)
{
    static const double x[4] = {-0.86113631159405257522, -0.33998104358485626480, 0.33998104358485626480,
                                0.86113631159405257522};
    static const double w[4] = {0.34785484513745385737, 0.65214515486254614263, 0.65214515486254614263,
                                0.34785484513745385737};
    if (!(hi > lo)) return 0;
    double m = 0.5 * (lo + hi), h = 0.5 * (hi - lo), s = 0;
    for (int i = 0; i < 4; i++) {
        double y = m + h * x[i];
        s += w[i] * (a * a - y * y) * lucy(d - y, c);
    }
    return s * h;
}

/* Phi(u2) - Phi(u1) for u1 <= u2, from the tail that keeps the digits */
static double normal_mass(double u1, double u2)
{
    if (u1 >= 0) return 0.5 * (erfc(u1 / M_SQRT2) - erfc(u2 / M_SQRT2));
    if (u2 <= 0) return 0.5 * (erfc(-u2 / M_SQRT2) - erfc(-u1 / M_SQRT2));
    return 0.5 * (erf(u2 / M_SQRT2) - erf(u1 / M_SQRT2));
}

double sf_bin_kernel_profile(enum sf_bin_kernel k, double W, double a, double d)
{
    double c = sf_bin_kernel_support(k, W);
    double lo = fmax(-a, d - c), hi = fmin(a, d + c);
    if (!(hi > lo)) return 0;
    double norm = 3.0 / (4.0 * a * a * a);
    if (k == SF_BIN_KERNEL_LUCY) {
        double mid = fmin(fmax(d, lo), hi);
        return norm * (lucy_piece(a, c, d, lo, mid) + lucy_piece(a, c, d, mid, hi));
    }
    /* Gaussian of standard deviation sg truncated at 3 sg: with s = d + sg u,
     * a^2 - s^2 = (a^2 - d^2) - 2 d sg u - sg^2 u^2 against the standard normal
     * density over [u1, u2]: moments I0, I1, I2 in closed form */
    double sg = gauss_sigma(W);
    double u1 = (lo - d) / sg, u2 = (hi - d) / sg;
    double p1 = exp(-0.5 * u1 * u1) / sqrt(2 * M_PI), p2 = exp(-0.5 * u2 * u2) / sqrt(2 * M_PI);
    double I0 = normal_mass(u1, u2), I1 = p1 - p2, I2 = I0 + u1 * p1 - u2 * p2;
    double v = norm / erf(3.0 / M_SQRT2) * ((a * a - d * d) * I0 - 2 * d * sg * I1 - sg * sg * I2);
    return v > 0 ? v : 0;
}

/* ------------------------------------------------------------------ */
/* profiles                                                            */

enum { Q_N, Q_VOL, Q_UX, Q_UY, Q_UZ, Q_PXX, Q_PYY, Q_PZZ, Q_PXY, Q_PXZ, Q_PYZ, Q_DU, Q_DUN, Q_DRAG, NQ };

/* The profile's columns, declared once: enum id, name, unit, how it is
 * computed. The enum, the names and units of the table (header, units line,
 * HDF5 attributes) and sf_bin_error_info's lookup all come from this list,
 * so a column cannot lack a name or a unit. Each has an _err column of the
 * same unit after it. */
#define SF_BIN_COLUMNS(X)                                                                                             \
    X(C_N, "N", "-", "particles per block (their share of it with --assign volume/kernel), mean over frames")      \
    X(C_PHI, "phi", "-", "particle volume in the block / block volume")                                             \
    X(C_PHIMONO, "phi_mono", "-", "4/3 pi N / block volume: phi were every particle of radius a")                 \
    X(C_UX, "ux", "a/time", "mean u_x of the block's particles (weights: --velocity-weight)")                      \
    X(C_UY, "uy", "a/time", "mean u_y")                                                                              \
    X(C_UZ, "uz", "a/time", "mean u_z")                                                                              \
    X(C_GD, "gamma_dot", "1/time", "d ux/dy, central difference over the neighbouring blocks (Lees-Edwards jump)") \
    X(C_PXX, "Pxx", "eta/time", "particle stress xx: sum of the particles' stresslets / block volume")             \
    X(C_PYY, "Pyy", "eta/time", "particle stress yy")                                                              \
    X(C_PZZ, "Pzz", "eta/time", "particle stress zz")                                                              \
    X(C_PXY, "Pxy", "eta/time", "particle stress xy")                                                              \
    X(C_PXZ, "Pxz", "eta/time", "particle stress xz")                                                              \
    X(C_PYZ, "Pyz", "eta/time", "particle stress yz")                                                              \
    X(C_P, "P", "eta/time", "particle pressure (Pxx + Pyy + Pzz)/3")                                                \
    X(C_SXY, "sigma_xy", "eta/time", "shear stress -Pxy")                                                          \
    X(C_MU, "mu", "-", "|Pxy| / P")                                                                                  \
    X(C_MUINV, "mu_inv", "-", "sqrt(s:s/2) / P with s the deviatoric particle stress")                            \
    X(C_J, "J", "-", "viscous number eta |gamma_dot| / P")                                                          \
    X(C_THETA, "Theta", "-", "fluctuation number eta delta_u / (a P)")                                             \
    X(C_DU, "delta_u", "a/time", "mean of the frames' delta_u field (sf-fluct; weights: --velocity-weight)")       \
    X(C_SIGN, "sign", "-", "sign of gamma_dot")                                                                      \
    X(C_DRAG, "drag", "eta/(a*time)", "x force density of the drag toward u_inf (the scene's drag radius)")        \
    X(C_SDRAG, "sigma_xy_drag", "eta/time", "shear stress the drag implies: -integral of drag from the centreline")
/* the per-block columns after the X, X_err pairs, without an error */
#define SF_BIN_EXTRA_COLUMNS(X)                                                                                       \
    X(E_NEFF, "n_eff", "-", "effective samples the block's errors rest on (fewest over its columns)")              \
    X(E_TAU, "tau_int", "frames", "integrated autocorrelation time of the blocking analysis")                      \
    X(E_PLATEAU, "plateau", "-", "1 when the blocking analysis found a plateau")                                    \
    X(E_UINF, "u_inf", "a/time", "the imposed flow's u_x at the block centre")                                      \
    X(E_GINF, "gamma_dot_inf", "1/time", "the imposed flow's du_x/dy at the block centre")
#define SF_BIN_AS_ENUM(id, name, unit, doc) id,
#define SF_BIN_AS_ROW(id, name, unit, doc) {name, unit, doc},
struct column {
    const char *name, *unit, *doc;
};
enum { SF_BIN_COLUMNS(SF_BIN_AS_ENUM) NCOL };
enum { SF_BIN_EXTRA_COLUMNS(SF_BIN_AS_ENUM) NEXTRA };
static const struct column columns[NCOL] = {SF_BIN_COLUMNS(SF_BIN_AS_ROW)};
static const struct column extra_columns[NEXTRA] = {SF_BIN_EXTRA_COLUMNS(SF_BIN_AS_ROW)};

/* the blocking analysis needs at least this many blocks at a level */
#define MIN_BLOCKS 4

struct acc {
    double *q;        /* n_blocks * NQ */
    size_t n_frames;
    double sum_jump;  /* sum over frames of the LE velocity jump shear_rate*Ly */
};

/* one level of the blocking hierarchy: blocks of 2^l consecutive frames of one realization */
struct level {
    struct acc pend;             /* the block being filled (level >= 1) */
    double *mean, *m2, *cnt;     /* Welford statistics of each column over complete blocks, NCOL * nb */
    size_t n_done;               /* complete blocks */
};

/* the weight of a particle in the unwrapped block j (block j mod n_blocks) */
struct wgt { long j; double f; };

struct sf_bin {
    struct sf_bin_config cfg;
    int started;
    double box[3];
    size_t n_blocks;
    double Vb;               /* [a^3] */
    double kernel_width;     /* [a] W (assign kernel) */
    double kernel_support;   /* [a] half-support of the kernel */
    double centreline;       /* [a] or NAN */
    int has_stress, has_du, boundary;
    struct sf_scene scene;
    int scene_ok;
    struct sf_flow flow;
    int has_flow;
    int drag_off; /* the scene has no drag effect: no drag acted, the drag columns are NaN */
    double viscosity;
    int drag_small;
    char flow_name[32];
    char forcing_key[32];
    double forcing;
    char fluct_eps[64], fluct_self[32];
    struct acc total;
    struct acc *real;
    size_t n_real;
    struct level *lev;       /* the blocking hierarchy, levels 0 .. n_lev-1 */
    size_t n_lev;
    size_t lev_real;         /* the realization whose frames the pending blocks hold */
    double t_first, t_last;  /* [time] first and last frame of the current realization */
    double time_span;        /* [time] sum over finished realizations of t_last - t_first */
    size_t n_intervals;      /* frame intervals in time_span */
    size_t real_frames;      /* frames of the current realization */
    double *frame_q;         /* scratch, one frame */
    double *dv;              /* scratch, NCOL * nb derived values */
    double *cum;             /* scratch, nb + 1 */
    struct wgt *w;           /* scratch, particle weights */
    size_t w_cap;
    struct sf_bin_error_info *info;  /* NCOL * nb, after sf_bin_finish */
    struct sf_bin_summary summary;
};

static int acc_init(struct acc *a, size_t nb)
{
    a->q = calloc(nb * NQ, sizeof *a->q);
    a->n_frames = 0;
    a->sum_jump = 0;
    return a->q != NULL;
}

static void acc_add(struct acc *a, const double *q, size_t nb, size_t frames, double jump)
{
    for (size_t i = 0; i < nb * NQ; i++) a->q[i] += q[i];
    a->n_frames += frames;
    a->sum_jump += jump;
}

static void acc_clear(struct acc *a, size_t nb)
{
    memset(a->q, 0, nb * NQ * sizeof *a->q);
    a->n_frames = 0;
    a->sum_jump = 0;
}

void sf_bin_config_defaults(struct sf_bin_config *c)
{
    c->block_width = 1.0;
    c->n_blocks = 0;
    c->max_batches = 32;
    c->viscosity = NAN;
    c->drag_small = -1;
    c->scene = NULL;
    c->centreline = NAN;
    c->assign = SF_BIN_ASSIGN_CENTRE;
    c->kernel = SF_BIN_KERNEL_LUCY;
    c->kernel_width = NAN;
    c->velocity_weight = SF_BIN_WEIGHT_NUMBER;
    c->errors = SF_BIN_ERRORS_AUTO;
}

enum sf_err sf_bin_create(struct sf_bin **out, const struct sf_bin_config *c)
{
    *out = NULL;
    if (c->n_blocks <= 0 && (!(c->block_width > 0) || !isfinite(c->block_width)))
        return sf_err_set(SF_ERR_USAGE, "block width %g: expected a positive number", c->block_width);
    if (c->max_batches < 4 || c->max_batches % 2)
        return sf_err_set(SF_ERR_USAGE, "batches %d: expected an even number >= 4", c->max_batches);
    if (!isnan(c->kernel_width) && (!(c->kernel_width > 0) || !isfinite(c->kernel_width)))
        return sf_err_set(SF_ERR_USAGE, "kernel width %g: expected a positive number", c->kernel_width);
    if ((unsigned)c->assign > SF_BIN_ASSIGN_KERNEL || (unsigned)c->kernel > SF_BIN_KERNEL_GAUSS ||
        (unsigned)c->velocity_weight > SF_BIN_WEIGHT_VOLUME || (unsigned)c->errors > SF_BIN_ERRORS_BATCH)
        return sf_err_set(SF_ERR_USAGE, "an assignment, kernel, weight or error method out of range");
    struct sf_bin *b = calloc(1, sizeof *b);
    if (!b) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    b->cfg = *c;
    b->cfg.scene = NULL;
    snprintf(b->flow_name, sizeof b->flow_name, "unknown");
    b->forcing = NAN;
    if (c->scene) {
        enum sf_err e = sf_scene_parse(c->scene, "scene", &b->scene);
        if (e) {
            for (size_t i = 0; i < b->scene.n_errors; i++) sf_log_error("%s", b->scene.errors[i]);
            sf_scene_free(&b->scene);
            free(b);
            return sf_err_set(SF_ERR_USAGE, "the scene does not parse (%s)", sf_err_message());
        }
        b->scene_ok = 1;
    }
    *out = b;
    return SF_OK;
}

static double find_centreline(const struct sf_bin *b);

/* Append level n_lev of the blocking hierarchy; 0 when out of memory. */
static int level_add(struct sf_bin *b)
{
    size_t nb = b->n_blocks, m = NCOL * nb;
    struct level *l = realloc(b->lev, (b->n_lev + 1) * sizeof *l);
    if (!l) return 0;
    b->lev = l;
    struct level *L = &b->lev[b->n_lev];
    memset(L, 0, sizeof *L);
    L->mean = calloc(m, sizeof *L->mean);
    L->m2 = calloc(m, sizeof *L->m2);
    L->cnt = calloc(m, sizeof *L->cnt);
    int ok = L->mean && L->m2 && L->cnt && acc_init(&L->pend, nb);
    b->n_lev++; /* counted even when incomplete, so that sf_bin_free frees it */
    return ok;
}

static enum sf_err bin_start(struct sf_bin *b, const struct sf_frame *f, const char *what)
{
    memcpy(b->box, f->box, sizeof b->box);
    double Ly = f->box[1];
    if (b->cfg.n_blocks > 0) b->cfg.block_width = Ly / (double)b->cfg.n_blocks;
    double w = b->cfg.block_width;
    double nbd = Ly / w, nbr = b->cfg.n_blocks > 0 ? (double)b->cfg.n_blocks : floor(nbd + 0.5);
    if (nbr < 1 || fabs(nbr * w - Ly) > 1e-9 * Ly)
        return sf_err_set(SF_ERR_USAGE, "%s: block width %g does not divide Ly = %g", what, w, Ly);
    if (!(nbr <= SF_BIN_MAX_BLOCKS))
        return sf_err_set(SF_ERR_USAGE, "%s: Ly / block width = %g / %g = %g blocks, more than %g", what, Ly, w, nbr,
                          (double)SF_BIN_MAX_BLOCKS);
    b->n_blocks = (size_t)nbr;
    b->Vb = f->box[0] * w * f->box[2];
    if (b->cfg.assign == SF_BIN_ASSIGN_KERNEL) {
        b->kernel_width = isnan(b->cfg.kernel_width) ? w : b->cfg.kernel_width;
        b->kernel_support = sf_bin_kernel_support(b->cfg.kernel, b->kernel_width);
        /* the kernel must reach the nearest block centre, or a small sphere could miss every block */
        if (b->kernel_support < 0.5 * w)
            return sf_err_set(SF_ERR_USAGE,
                              "%s: kernel width %g: its half-support %g is below half the block width %g "
                              "(expected a kernel width >= %.4g)",
                              what, b->kernel_width, b->kernel_support, w,
                              0.5 * w * b->kernel_width / b->kernel_support);
    } else {
        b->kernel_width = NAN;
        b->kernel_support = 0;
    }
    b->has_stress = sf_frame_f64(f, SF_FIELD_STRESS, 9) != NULL;
    b->has_du = sf_frame_field(f, SF_FIELD_DELTA_U) != NULL;
    b->boundary = (int)f->boundary;
    /* the scene: the caller's, else the frame's */
    if (!b->scene_ok && f->scene) {
        if (sf_scene_parse(f->scene, what, &b->scene) == SF_OK) b->scene_ok = 1;
        else {
            sf_log_warn("%s: the frame's scene does not parse; flow unknown", what);
            sf_scene_free(&b->scene);
        }
    }
    b->viscosity = isfinite(b->cfg.viscosity) ? b->cfg.viscosity : 1.0;
    b->drag_small = b->cfg.drag_small >= 0 ? b->cfg.drag_small : 0;
    if (b->scene_ok) {
        if (!isfinite(b->cfg.viscosity)) {
            double v = sf_scene_number(&b->scene.globals, "viscosity");
            if (isfinite(v)) b->viscosity = v;
        }
        const struct sf_scene_component *drag = sf_scene_effect(&b->scene, "drag");
        const char *r = drag ? sf_scene_text(drag, "radius") : NULL;
        if (b->cfg.drag_small < 0 && r && !strcmp(r, "small")) b->drag_small = 1;
        b->drag_off = !drag;
        if (b->drag_off) sf_log_info("%s: the scene has no drag effect: drag and sigma_xy_drag are NaN", what);
        enum sf_err e = sf_flow_from_scene(&b->flow, &b->scene, Ly);
        if (e) return sf_err_wrap(e, "%s", what);
        b->has_flow = 1;
        snprintf(b->flow_name, sizeof b->flow_name, "%s", b->scene.flow.desc ? b->scene.flow.desc->name : "unknown");
        if (b->scene.flow.desc && b->scene.flow.desc->n_params) {
            snprintf(b->forcing_key, sizeof b->forcing_key, "%s", b->scene.flow.desc->params[0].name);
            b->forcing = sf_scene_number(&b->scene.flow, b->forcing_key);
        }
    } else if (f->boundary == SF_BOUNDARY_LEES_EDWARDS) {
        sf_flow_init(&b->flow, &sf_flow_shear, f->shear_rate, Ly);
        b->has_flow = 1;
        snprintf(b->flow_name, sizeof b->flow_name, "%s", sf_flow_shear.about.name);
        snprintf(b->forcing_key, sizeof b->forcing_key, "%s", sf_flow_shear.rate_param);
        b->forcing = f->shear_rate;
    } else {
        sf_log_warn("%s: no scene: the flow is unknown, so drag and sigma_xy_drag are undefined (give --scene)", what);
    }
    const char *fe = sf_frame_meta_get(f, "sf.fluct.epsilon"), *fs = sf_frame_meta_get(f, "sf.fluct.self");
    snprintf(b->fluct_eps, sizeof b->fluct_eps, "%s", fe ? fe : "-");
    snprintf(b->fluct_self, sizeof b->fluct_self, "%s", fs ? fs : "-");
    b->centreline = find_centreline(b);
    size_t nb = b->n_blocks;
    b->frame_q = calloc(nb * NQ, sizeof *b->frame_q);
    b->dv = malloc(NCOL * nb * sizeof *b->dv);
    b->cum = malloc((nb + 1) * sizeof *b->cum);
    if (!b->frame_q || !b->dv || !b->cum || !acc_init(&b->total, nb) || !level_add(b) || !level_add(b))
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    b->started = 1;
    return SF_OK;
}

/* The weights of a sphere (centre y in [0, Ly), radius a) over the unwrapped
 * blocks; b->w must hold enough entries (see weights_capacity). Returns the count. */
static size_t particle_weights(const struct sf_bin *b, double y, double a, struct wgt *out)
{
    double w = b->cfg.block_width;
    if (b->cfg.assign == SF_BIN_ASSIGN_CENTRE) {
        size_t k = (size_t)(y / w);
        if (k >= b->n_blocks) k = b->n_blocks - 1;
        out[0].j = (long)k;
        out[0].f = 1.0;
        return 1;
    }
    size_t n = 0;
    if (b->cfg.assign == SF_BIN_ASSIGN_VOLUME) {
        long j0 = (long)floor((y - a) / w), j1 = (long)floor((y + a) / w);
        for (long j = j0; j <= j1; j++) {
            double f = sf_bin_slab_fraction(a, (double)j * w - y, (double)(j + 1) * w - y);
            if (f > 0) { out[n].j = j; out[n].f = f; n++; }
        }
        return n;
    }
    double c = b->kernel_support, sum = 0;
    long j0 = (long)ceil((y - a - c) / w - 0.5), j1 = (long)floor((y + a + c) / w - 0.5);
    for (long j = j0; j <= j1; j++) {
        double v = sf_bin_kernel_profile(b->cfg.kernel, b->kernel_width, a, ((double)j + 0.5) * w - y);
        if (v > 0) { out[n].j = j; out[n].f = v; n++; sum += v; }
    }
    for (size_t m = 0; m < n; m++) out[m].f /= sum; /* sum > 0: the support reaches the nearest centre */
    return n;
}

static size_t weights_capacity(const struct sf_bin *b, double a_max)
{
    double w = b->cfg.block_width;
    if (b->cfg.assign == SF_BIN_ASSIGN_CENTRE) return 1;
    if (b->cfg.assign == SF_BIN_ASSIGN_VOLUME) return (size_t)(2 * a_max / w) + 3;
    return (size_t)(2 * (a_max + b->kernel_support) / w) + 3;
}

static void derive(const struct sf_bin *b, const struct acc *a, double *v, double *cum);

/* Welford update of a level's statistics with one block's derived columns */
static void level_update(struct level *L, const double *v, size_t m)
{
    for (size_t i = 0; i < m; i++) {
        double x = v[i];
        if (!isfinite(x)) continue;
        double n = ++L->cnt[i], d = x - L->mean[i];
        L->mean[i] += d / n;
        L->m2[i] += d * (x - L->mean[i]);
    }
    L->n_done++;
}

/* Feed one frame (an accumulator of one frame) to the blocking hierarchy:
 * level 0 takes the frame, level l >= 1 completes a block every 2^l frames
 * and hands it on to level l + 1. */
static enum sf_err blocking_push(struct sf_bin *b, const struct acc *frame)
{
    size_t nb = b->n_blocks, m = NCOL * nb;
    derive(b, frame, b->dv, b->cum);
    level_update(&b->lev[0], b->dv, m);
    acc_add(&b->lev[1].pend, frame->q, nb, 1, frame->sum_jump);
    for (size_t l = 1; l < 63 && b->lev[l].pend.n_frames == (size_t)1 << l; l++) {
        derive(b, &b->lev[l].pend, b->dv, b->cum);
        level_update(&b->lev[l], b->dv, m);
        if (l + 1 == b->n_lev && !level_add(b)) return sf_err_set(SF_ERR_NOMEM, "out of memory");
        const struct acc *p = &b->lev[l].pend;
        acc_add(&b->lev[l + 1].pend, p->q, nb, p->n_frames, p->sum_jump);
        acc_clear(&b->lev[l].pend, nb);
    }
    return SF_OK;
}

enum sf_err sf_bin_add(struct sf_bin *b, const struct sf_frame *f, size_t realization, const char *what)
{
    const double *pos = sf_frame_f64(f, SF_FIELD_POSITION, 3);
    const double *vel = sf_frame_f64(f, SF_FIELD_VELOCITY, 3);
    const double *rad = sf_frame_f64(f, SF_FIELD_RADIUS, 1);
    if (!pos) return sf_err_set(SF_ERR_FORMAT, "%s: no '%s' field (f64 x3)", what, SF_FIELD_POSITION);
    if (!vel) return sf_err_set(SF_ERR_FORMAT, "%s: no '%s' field (f64 x3)", what, SF_FIELD_VELOCITY);
    if (!rad) return sf_err_set(SF_ERR_FORMAT, "%s: no '%s' field (f64 x1)", what, SF_FIELD_RADIUS);
    if (!b->started) {
        enum sf_err e = bin_start(b, f, what);
        if (e) return e;
    }
    for (int d = 0; d < 3; d++)
        if (fabs(f->box[d] - b->box[d]) > 1e-9 * b->box[d])
            return sf_err_set(SF_ERR_FORMAT, "%s: box edge %d is %.17g, the first frame had %.17g", what, d,
                              f->box[d], b->box[d]);
    if ((int)f->boundary != b->boundary)
        return sf_err_set(SF_ERR_FORMAT, "%s: the boundary kind differs from the first frame's", what);
    const double *st = sf_frame_f64(f, SF_FIELD_STRESS, 9);
    if (b->has_stress && !st)
        return sf_err_set(SF_ERR_FORMAT, "%s: no '%s' field (f64 x9), the first frame had one", what, SF_FIELD_STRESS);
    const struct sf_field *fdu = sf_frame_field(f, SF_FIELD_DELTA_U);
    if (b->has_du && (!fdu || fdu->dtype != SF_DTYPE_F64))
        return sf_err_set(SF_ERR_FORMAT, "%s: no f64 '%s' field, the first frame had one", what, SF_FIELD_DELTA_U);
    const double *du = b->has_du ? fdu->data : NULL;
    int du_stride = b->has_du ? fdu->n_components : 0;
    const struct sf_field *fwc = sf_frame_field(f, SF_FIELD_WINDOW_N);
    const int32_t *wc = fwc && fwc->dtype == SF_DTYPE_I32 && fwc->n_components == 1 ? fwc->data : NULL;
    if (realization + 1 < b->n_real || realization > b->n_real)
        return sf_err_set(SF_ERR_USAGE, "%s: realization %zu out of order", what, realization);
    double a_max = 0;
    for (size_t i = 0; i < f->n_particles && b->cfg.assign != SF_BIN_ASSIGN_CENTRE; i++) {
        if (!(rad[i] > 0) || !isfinite(rad[i]))
            return sf_err_set(SF_ERR_FORMAT, "%s: particle %zu has radius %g: the %s assignment needs positive radii",
                              what, i, rad[i], b->cfg.assign == SF_BIN_ASSIGN_VOLUME ? "volume" : "kernel");
        if (rad[i] > a_max) a_max = rad[i];
    }
    if (a_max > b->box[1]) /* its blocks would not be counted in a size_t, nor its weights held */
        return sf_err_set(SF_ERR_FORMAT, "%s: a particle has radius %g, more than Ly = %g: the %s assignment needs "
                                         "spheres that fit the box", what, a_max, b->box[1],
                          b->cfg.assign == SF_BIN_ASSIGN_VOLUME ? "volume" : "kernel");
    size_t need = weights_capacity(b, a_max);
    if (need > b->w_cap) {
        struct wgt *nw = realloc(b->w, need * sizeof *nw);
        if (!nw) return sf_err_set(SF_ERR_NOMEM, "out of memory");
        b->w = nw;
        b->w_cap = need;
    }
    if (realization == b->n_real) {
        struct acc *r = realloc(b->real, (b->n_real + 1) * sizeof *r);
        if (!r) return sf_err_set(SF_ERR_NOMEM, "out of memory");
        b->real = r;
        if (!acc_init(&b->real[b->n_real], b->n_blocks)) return sf_err_set(SF_ERR_NOMEM, "out of memory");
        b->n_real++;
    }

    size_t nb = b->n_blocks;
    long nbl = (long)nb;
    double Ly = b->box[1], jump = le_jump(f);
    double *q = b->frame_q;
    memset(q, 0, nb * NQ * sizeof *q);
    double eta = b->viscosity;
    int vw = b->cfg.velocity_weight == SF_BIN_WEIGHT_VOLUME;
    /* the drag's "small" radius is the smallest particle's, as the drag
     * effect takes it (sf_engine's a_small): not a constant 1 [a] */
    double a_small = HUGE_VAL;
    for (size_t i = 0; i < f->n_particles && b->drag_small; i++)
        if (rad[i] < a_small) a_small = rad[i];
    for (size_t i = 0; i < f->n_particles; i++) {
        double periods, y = wrap_y(pos[3 * i + 1], Ly, &periods);
        double ux = vel[3 * i] - periods * jump, a = rad[i];
        double vol = 4.0 / 3.0 * M_PI * a * a * a;
        double s6[6] = {0};
        if (st) {
            const double *s = st + 9 * i;
            s6[0] = s[0];
            s6[1] = s[4];
            s6[2] = s[8];
            s6[3] = 0.5 * (s[1] + s[3]);
            s6[4] = 0.5 * (s[2] + s[6]);
            s6[5] = 0.5 * (s[5] + s[7]);
        }
        int has_du = du && (!wc || wc[i] > 0);
        double dui = has_du ? du[(size_t)du_stride * i] : 0;
        double drag = 0;
        if (b->has_flow) {
            double ad = b->drag_small ? a_small : a;
            drag = -6.0 * M_PI * eta * ad * (ux - sf_flow_velocity(&b->flow, y));
        }
        size_t n_w = particle_weights(b, y, a, b->w);
        for (size_t m = 0; m < n_w; m++) {
            long j = b->w[m].j, k = (j % nbl + nbl) % nbl;
            /* a part of the sphere beyond the box is its periodic (LE) image's: u_x shifts by the jump */
            double img = (double)((j - k) / nbl);
            double f1 = b->w[m].f, fv = vw ? f1 * vol : f1;
            double uxi = img != 0 ? ux - img * jump : ux;
            double *qk = q + (size_t)k * NQ;
            qk[Q_N] += f1;
            qk[Q_VOL] += f1 * vol;
            qk[Q_UX] += fv * uxi;
            qk[Q_UY] += fv * vel[3 * i + 1];
            qk[Q_UZ] += fv * vel[3 * i + 2];
            if (st)
                for (int c = 0; c < 6; c++) qk[Q_PXX + c] += f1 * s6[c];
            if (has_du) {
                qk[Q_DU] += fv * dui;
                qk[Q_DUN] += fv;
            }
            if (b->has_flow && !b->drag_off) qk[Q_DRAG] += f1 * drag;
        }
    }
    acc_add(&b->total, q, nb, 1, jump);
    acc_add(&b->real[realization], q, nb, 1, jump);
    /* a new realization: the pending blocks of the last one are dropped (no block spans two files) */
    if (realization != b->lev_real) {
        for (size_t l = 1; l < b->n_lev; l++) acc_clear(&b->lev[l].pend, nb);
        b->lev_real = realization;
        if (b->real_frames > 1) {
            b->time_span += b->t_last - b->t_first;
            b->n_intervals += b->real_frames - 1;
        }
        b->real_frames = 0;
    }
    if (!b->real_frames) b->t_first = f->time;
    b->t_last = f->time;
    b->real_frames++;
    struct acc one = {q, 1, jump};
    return blocking_push(b, &one);
}

size_t sf_bin_frames(const struct sf_bin *b) { return b->total.n_frames; }

/* u_x of block k with periodic/LE continuation, from block means u[] */
static double ux_at(const double *u, long k, long nb, double jump)
{
    if (k < 0) return u[k + nb] - jump;
    if (k >= nb) return u[k - nb] + jump;
    return u[k];
}

/* Derive every column from one accumulator; v is NCOL * nb (column-major). */
static void derive(const struct sf_bin *b, const struct acc *a, double *v, double *cum)
{
    size_t nb = b->n_blocks;
    double Vb = b->Vb, w = b->cfg.block_width, eta = b->viscosity;
    int vw = b->cfg.velocity_weight == SF_BIN_WEIGHT_VOLUME;
    for (size_t m = 0; m < NCOL * nb; m++) v[m] = NAN;
    if (!a->n_frames) return;
    double nf = (double)a->n_frames, jump = a->sum_jump / nf;
    double *ux = v + C_UX * nb;
    for (size_t k = 0; k < nb; k++) {
        const double *q = a->q + k * NQ;
        double n = q[Q_N], nu = vw ? q[Q_VOL] : n;
        v[C_N * nb + k] = n / nf;
        v[C_PHI * nb + k] = q[Q_VOL] / (nf * Vb);
        v[C_PHIMONO * nb + k] = 4.0 / 3.0 * M_PI * n / (nf * Vb);
        if (n <= 0) continue;
        v[C_UX * nb + k] = q[Q_UX] / nu;
        v[C_UY * nb + k] = q[Q_UY] / nu;
        v[C_UZ * nb + k] = q[Q_UZ] / nu;
        if (b->has_stress) {
            double p[6];
            for (int c = 0; c < 6; c++) p[c] = q[Q_PXX + c] / (nf * Vb);
            for (int c = 0; c < 6; c++) v[(C_PXX + (size_t)c) * nb + k] = p[c];
            double P = (p[0] + p[1] + p[2]) / 3;
            v[C_P * nb + k] = P;
            v[C_SXY * nb + k] = 0.0 - p[3];
            if (P > 0) {
                double sxx = p[0] - P, syy = p[1] - P, szz = p[2] - P;
                double ss = sxx * sxx + syy * syy + szz * szz + 2 * (p[3] * p[3] + p[4] * p[4] + p[5] * p[5]);
                v[C_MU * nb + k] = fabs(p[3]) / P;
                v[C_MUINV * nb + k] = sqrt(0.5 * ss) / P;
            }
        }
        if (b->has_du && q[Q_DUN] > 0) v[C_DU * nb + k] = q[Q_DU] / q[Q_DUN];
        if (b->has_flow && !b->drag_off) v[C_DRAG * nb + k] = q[Q_DRAG] / (nf * Vb);
    }
    long nbl = (long)nb;
    for (long k = 0; k < nbl; k++) {
        if (!isfinite(ux[k])) continue;
        double up = ux_at(ux, k + 1, nbl, jump), um = ux_at(ux, k - 1, nbl, jump);
        double g = (up - um) / (2 * w);
        if (!isfinite(g)) continue;
        v[C_GD * nb + (size_t)k] = g;
        v[C_SIGN * nb + (size_t)k] = g > 0 ? 1 : g < 0 ? -1 : 0;
        double P = v[C_P * nb + (size_t)k];
        if (P > 0) {
            v[C_J * nb + (size_t)k] = eta * fabs(g) / P;
            double d = v[C_DU * nb + (size_t)k];
            if (isfinite(d)) v[C_THETA * nb + (size_t)k] = eta * d / P; /* a = 1 */
        }
    }
    /* sigma_xy from the drag integrated from the centreline y0 (sigma = 0 there):
     * d sigma/dy = -drag, drag piecewise constant per block (empty blocks: 0) */
    double y0 = b->centreline;
    if (b->has_flow && !b->drag_off && isfinite(y0)) {
        cum[0] = 0;
        for (size_t k = 0; k < nb; k++) {
            double d = a->q[k * NQ + Q_DRAG] / (nf * Vb);
            cum[k + 1] = cum[k] + d * w;
        }
#define DINT(y) (cum[(size_t)fmin(floor((y) / w), (double)nb - 1)] + \
                 (a->q[(size_t)fmin(floor((y) / w), (double)nb - 1) * NQ + Q_DRAG] / (nf * Vb)) * \
                     ((y) - w * fmin(floor((y) / w), (double)nb - 1)))
        double D0 = DINT(y0);
        for (size_t k = 0; k < nb; k++) {
            double yk = (k + 0.5) * w, Dk = DINT(yk);
            if (yk < y0) Dk += cum[nb];
            v[C_SDRAG * nb + k] = D0 - Dk; /* not -(Dk - D0): no "-0" */
        }
#undef DINT
    }
}

static double find_centreline(const struct sf_bin *b)
{
    if (isfinite(b->cfg.centreline)) {
        double p;
        return wrap_y(b->cfg.centreline, b->box[1], &p);
    }
    if (!b->has_flow) return NAN;
    double Ly = b->box[1];
    size_t M = 64 * b->n_blocks;
    double g0 = sf_flow_gradient(&b->flow, 0);
    for (size_t j = 0; j < M; j++) {
        double y1 = Ly * (double)(j + 1) / (double)M, g1 = sf_flow_gradient(&b->flow, y1);
        if ((g0 > 0 && g1 <= 0) || (g0 < 0 && g1 >= 0)) {
            double lo = Ly * (double)j / (double)M, hi = y1, glo = g0;
            if (g1 == 0) {
                /* a zero on the grid: a sign change only if the next point continues it */
                double g2 = sf_flow_gradient(&b->flow, y1 + Ly / (double)M);
                if ((g0 > 0) == (g2 > 0) || g2 == 0) { g0 = g1; continue; }
                return y1;
            }
            for (int it = 0; it < 100; it++) {
                double mid = 0.5 * (lo + hi), gm = sf_flow_gradient(&b->flow, mid);
                if ((gm > 0) == (glo > 0) && gm != 0) { lo = mid; glo = gm; }
                else hi = mid;
            }
            return 0.5 * (lo + hi);
        }
        if (g1 != 0) g0 = g1;
    }
    return NAN;
}

static double level_se(const struct level *L, size_t m)
{
    double n = L->cnt[m];
    return n >= 2 ? sqrt(L->m2[m] / (n - 1) / n) : NAN;
}

/* The blocking analysis of series m (column-major index c * nb + k). The
 * standard error SE_l of blocks of B = 2^l frames rises with l while B is
 * shorter than the correlation time and levels off beyond it. The plateau is
 * the smallest level with at least MIN_BLOCKS blocks where
 *   B^3 > 2 n (SE_l / SE_0)^4
 * (Lee, Conduit, Nemec, Lopez Rios, Drummond, PRE 83, 066706 (2011), Eq. 14;
 * Wolff, CPC 156, 143 (2004)): there the bias of the blocked estimate, of
 * order tau/B, is below its statistical error. No such level: no plateau;
 * the error is then the largest SE_l seen, a lower bound. */
static void blocking_analyse(const struct sf_bin *b, size_t m, struct sf_bin_error_info *o)
{
    o->error = o->n_eff = o->tau_int = o->se_naive = NAN;
    o->level = -1;
    o->n_blocks = 0;
    o->plateau = 0;
    double n0 = b->lev[0].cnt[m];
    if (n0 < 2) return;
    double se0 = level_se(&b->lev[0], m);
    o->se_naive = se0;
    int found = -1, top_l = -1;
    double top = 0;
    for (size_t l = 0; l < b->n_lev && found < 0; l++) {
        if (b->lev[l].cnt[m] < MIN_BLOCKS) break; /* fewer blocks at every higher level */
        double se = level_se(&b->lev[l], m);
        if (top_l < 0 || se > top) { top = se; top_l = (int)l; }
        double B = ldexp(1.0, (int)l);
        if (se0 > 0 ? B * B * B > 2 * n0 * pow(se / se0, 4) : se == 0) found = (int)l;
    }
    if (found >= 0) {
        o->level = found;
        o->error = level_se(&b->lev[found], m);
        o->plateau = 1;
    } else if (top_l >= 0) {
        o->level = top_l;
        o->error = top;
    } else {
        o->level = 0;
        o->error = se0;
    }
    o->n_blocks = (size_t)b->lev[o->level].cnt[m];
    /* statistical inefficiency g = n SE^2 / var = 2 tau_int; a series without
     * fluctuations has no correlation time, and every frame counts */
    double g = se0 > 0 ? (o->error / se0) * (o->error / se0) : NAN;
    o->tau_int = 0.5 * g;
    o->n_eff = g > 0 ? n0 / g : n0;
}

static int cmp_double(const void *x, const void *y)
{
    double a = *(const double *)x, c = *(const double *)y;
    return (a > c) - (a < c);
}

/* median of the finite values of v[0..n) (reorders a copy); NAN if none */
static double median_finite(const double *v, size_t n, double *scratch)
{
    size_t m = 0;
    for (size_t i = 0; i < n; i++)
        if (isfinite(v[i])) scratch[m++] = v[i];
    if (!m) return NAN;
    qsort(scratch, m, sizeof *scratch, cmp_double);
    return m % 2 ? scratch[m / 2] : 0.5 * (scratch[m / 2 - 1] + scratch[m / 2]);
}

enum sf_err sf_bin_error_info(const struct sf_bin *b, const char *column, size_t block, struct sf_bin_error_info *out)
{
    if (!b->info) return sf_err_set(SF_ERR_USAGE, "no error analysis before sf_bin_finish");
    if (block >= b->n_blocks) return sf_err_set(SF_ERR_USAGE, "block %zu: expected < %zu", block, b->n_blocks);
    for (size_t c = 0; c < NCOL; c++)
        if (!strcmp(columns[c].name, column)) {
            *out = b->info[c * b->n_blocks + block];
            return SF_OK;
        }
    return sf_err_set(SF_ERR_USAGE, "no column '%s'", column);
}

static const char *errors_name(enum sf_bin_errors e)
{
    return e == SF_BIN_ERRORS_REALIZATIONS ? "realizations" : e == SF_BIN_ERRORS_BATCH ? "batch_means" : "blocking";
}

enum sf_err sf_bin_finish(struct sf_bin *b, struct sf_table *t)
{
    memset(t, 0, sizeof *t);
    if (!b->started || !b->total.n_frames) return sf_err_set(SF_ERR_FORMAT, "no frames to bin");
    size_t nb = b->n_blocks, nm = NCOL * nb;
    b->summary.centreline = b->centreline;
    enum sf_bin_errors method = b->cfg.errors;
    if (method == SF_BIN_ERRORS_AUTO) method = b->n_real >= 2 ? SF_BIN_ERRORS_REALIZATIONS : SF_BIN_ERRORS_BLOCKING;
    if (method == SF_BIN_ERRORS_REALIZATIONS && b->n_real < 2)
        return sf_err_set(SF_ERR_USAGE, "errors from realizations need two or more inputs, got %zu", b->n_real);
    double *central = malloc(nm * sizeof *central);
    double *se = malloc(nm * sizeof *se);
    double *sum = calloc(nm, sizeof *sum), *sum2 = calloc(nm, sizeof *sum2);
    size_t *cnt = calloc(nm, sizeof *cnt);
    double *tmp = malloc(nm * sizeof *tmp);
    double *extra = malloc(NEXTRA * nb * sizeof *extra);
    double *scratch = malloc(2 * nm * sizeof *scratch); /* values, then room to sort them */
    free(b->info);
    b->info = malloc(nm * sizeof *b->info);
    if (!central || !se || !sum || !sum2 || !cnt || !tmp || !extra || !scratch || !b->info) {
        free(central); free(se); free(sum); free(sum2); free(cnt); free(tmp); free(extra); free(scratch);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    derive(b, &b->total, central, b->cum);
    /* the blocking analysis of every series, whatever the error method: it
     * gives the integrated autocorrelation time and the plateau verdict */
    for (size_t m = 0; m < nm; m++) blocking_analyse(b, m, &b->info[m]);
    size_t batch_level = 0, n_samples = 0;
    if (method == SF_BIN_ERRORS_REALIZATIONS) {
        /* Two-pass for accuracy: mean then squared deviations. */
        for (size_t s = 0; s < b->n_real; s++) {
            derive(b, &b->real[s], tmp, b->cum);
            for (size_t m = 0; m < nm; m++)
                if (isfinite(tmp[m])) { sum[m] += tmp[m]; cnt[m]++; }
        }
        for (size_t m = 0; m < nm; m++) sum[m] = cnt[m] ? sum[m] / (double)cnt[m] : 0;
        for (size_t s = 0; s < b->n_real; s++) {
            derive(b, &b->real[s], tmp, b->cum);
            for (size_t m = 0; m < nm; m++)
                if (isfinite(tmp[m])) sum2[m] += (tmp[m] - sum[m]) * (tmp[m] - sum[m]);
        }
        for (size_t m = 0; m < nm; m++)
            se[m] = cnt[m] >= 2 ? sqrt(sum2[m] / (double)(cnt[m] - 1) / (double)cnt[m]) : NAN;
        n_samples = b->n_real;
    } else if (method == SF_BIN_ERRORS_BATCH) {
        /* batch means: at most max_batches complete batches of 2^l frames */
        size_t n = b->total.n_frames;
        while (batch_level + 1 < b->n_lev && ((size_t)b->cfg.max_batches << batch_level) < n) batch_level++;
        const struct level *L = &b->lev[batch_level];
        for (size_t m = 0; m < nm; m++) {
            cnt[m] = (size_t)L->cnt[m];
            se[m] = level_se(L, m);
        }
        n_samples = L->n_done;
    } else {
        for (size_t m = 0; m < nm; m++) se[m] = b->info[m].error;
    }
    for (size_t k = 0; k < nb; k++) {
        se[C_SIGN * nb + k] = NAN;
        double g = central[C_GD * nb + k], gse = se[C_GD * nb + k];
        double thr = isfinite(gse) ? gse : 0.0;
        if (!(fabs(g) > thr)) {
            /* |gamma_dot| not distinguishable from zero: J, mu, Theta undefined */
            int cols[] = {C_J, C_MU, C_THETA};
            for (int c = 0; c < 3; c++) central[(size_t)cols[c] * nb + k] = NAN;
            if (isfinite(g)) central[C_SIGN * nb + k] = 0;
        }
        for (size_t c = 0; c < NCOL; c++)
            if (!isfinite(central[c * nb + k])) se[c * nb + k] = NAN;
    }
    /* effective samples: realizations or batches with a defined value, or the
     * blocking analysis's n / (2 tau_int); per block the fewest over its columns */
    double *neff = tmp; /* reuse: NCOL * nb */
    struct sf_bin_summary *S = &b->summary;
    S->errors = method;
    S->n_series = S->n_no_plateau = S->n_few = 0;
    S->n_eff_min = NAN;
    S->tau_int_max = NAN;
    S->first_no_plateau[0] = '\0';
    size_t dof_min = SIZE_MAX, samples_min = SIZE_MAX;
    for (size_t k = 0; k < nb; k++) {
        double bn = NAN, bt = NAN, bp = NAN;
        for (size_t c = 0; c < NCOL; c++) {
            size_t m = c * nb + k;
            neff[m] = NAN;
            if (!isfinite(se[m])) continue;
            const struct sf_bin_error_info *in = &b->info[m];
            size_t samples;
            if (method == SF_BIN_ERRORS_BLOCKING) {
                neff[m] = in->n_eff;
                samples = in->n_blocks;
                if (!in->plateau) {
                    if (!S->n_no_plateau)
                        snprintf(S->first_no_plateau, sizeof S->first_no_plateau, "%s in block %zu", columns[c].name, k);
                    S->n_no_plateau++;
                }
            } else {
                neff[m] = (double)cnt[m];
                samples = cnt[m];
            }
            S->n_series++;
            if (neff[m] < SF_BIN_FEW_SAMPLES || samples < SF_BIN_FEW_SAMPLES) S->n_few++;
            if (samples - 1 < dof_min) dof_min = samples - 1;
            if (samples < samples_min) samples_min = samples;
            if (!(neff[m] >= S->n_eff_min)) S->n_eff_min = neff[m];
            if (!(neff[m] >= bn)) bn = neff[m];
            if (isfinite(in->tau_int)) {
                if (!(in->tau_int <= bt)) bt = in->tau_int;
                if (!(in->tau_int <= S->tau_int_max)) S->tau_int_max = in->tau_int;
            }
            if (isfinite(in->error)) bp = isnan(bp) ? in->plateau : fmin(bp, in->plateau);
        }
        extra[E_NEFF * nb + k] = bn;
        extra[E_TAU * nb + k] = bt;
        extra[E_PLATEAU * nb + k] = bp;
        /* the imposed flow at the block centre (for plots against the measured u_x, gamma_dot) */
        double yc = (k + 0.5) * b->cfg.block_width;
        extra[E_UINF * nb + k] = b->has_flow ? sf_flow_velocity(&b->flow, yc) : NAN;
        extra[E_GINF * nb + k] = b->has_flow ? sf_flow_gradient(&b->flow, yc) : NAN;
    }
    S->t_factor = dof_min != SIZE_MAX && dof_min >= 1 ? gsl_cdf_tdist_Pinv(0.5 + 0.5 * erf(1 / M_SQRT2), (double)dof_min) : NAN;
    /* summary */
    double ps = 0, ps2 = 0, ms = 0, ms2 = 0, rs = 0;
    size_t pn = 0, mn = 0, rn = 0, empty = 0;
    for (size_t k = 0; k < nb; k++) {
        if (central[C_N * nb + k] <= 0) empty++;
        double P = central[C_P * nb + k];
        if (isfinite(P)) { ps += P; ps2 += P * P; pn++; }
        double s1 = central[C_SXY * nb + k], s2 = central[C_SDRAG * nb + k];
        if (isfinite(s1) && isfinite(s2)) { ms += (s1 - s2) * (s1 - s2); ms2 += s1 * s1; mn++; }
        if (nb >= 3) {
            double r = (central[C_PHI * nb + (k + 1) % nb] - 2 * central[C_PHI * nb + k] +
                        central[C_PHI * nb + (k + nb - 1) % nb]) / 4;
            if (isfinite(r)) { rs += r * r; rn++; }
        }
    }
    S->n_blocks = nb;
    S->n_empty = empty;
    S->P_mean = pn ? ps / (double)pn : NAN;
    double var = pn ? ps2 / (double)pn - S->P_mean * S->P_mean : NAN;
    S->P_cv = pn && S->P_mean != 0 ? sqrt(fmax(var, 0)) / fabs(S->P_mean) : NAN;
    S->momentum_rel_rms = mn && ms2 > 0 ? sqrt(ms / ms2) : NAN;
    S->phi_roughness = rn ? sqrt(rs / (double)rn) : NAN;

    /* the table */
    enum sf_err e = SF_OK;
    t->n_columns = 1 + 2 * NCOL + NEXTRA;
    t->names = calloc(t->n_columns, sizeof *t->names);
    t->units = calloc(t->n_columns, sizeof *t->units);
    t->data = malloc(nb * t->n_columns * sizeof *t->data);
    if (!t->names || !t->units || !t->data) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto out; }
    t->names[0] = strdup("y");
    t->units[0] = strdup("a");
    for (size_t c = 0; c < NCOL; c++) {
        char buf[64];
        t->names[1 + 2 * c] = strdup(columns[c].name);
        snprintf(buf, sizeof buf, "%s_err", columns[c].name);
        t->names[2 + 2 * c] = strdup(buf);
        t->units[1 + 2 * c] = strdup(columns[c].unit);
        t->units[2 + 2 * c] = strdup(columns[c].unit);
    }
    for (size_t c = 0; c < NEXTRA; c++) {
        t->names[1 + 2 * NCOL + c] = strdup(extra_columns[c].name);
        t->units[1 + 2 * NCOL + c] = strdup(extra_columns[c].unit);
    }
    for (size_t c = 0; c < t->n_columns; c++)
        if (!t->names[c] || !t->units[c]) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto out; }
    t->n_rows = nb;
    for (size_t k = 0; k < nb; k++) {
        double *row = t->data + k * t->n_columns;
        row[0] = (k + 0.5) * b->cfg.block_width;
        for (size_t c = 0; c < NCOL; c++) {
            row[1 + 2 * c] = central[c * nb + k];
            row[2 + 2 * c] = se[c * nb + k];
        }
        for (size_t c = 0; c < NEXTRA; c++) row[1 + 2 * NCOL + c] = extra[c * nb + k];
    }
    {
        const struct sf_flow_desc *fd = sf_flow_find(b->flow_name);
        const char *kind = !fd ? "unknown" : fd->homogeneous ? "homogeneous" : "inhomogeneous";
        double vol = 0;
        for (size_t k = 0; k < nb; k++) vol += b->total.q[k * NQ + Q_VOL];
        double phi_mean = vol / ((double)b->total.n_frames * b->box[0] * b->box[1] * b->box[2]);
        char buf[64];
        e = sf_table_add_meta(t, "kind", kind);
        if (!e) e = sf_table_add_meta(t, "flow", b->flow_name);
        if (!e && b->forcing_key[0]) e = sf_table_add_number(t, b->forcing_key, b->forcing);
        /* a shape given as data (modes), not as a file, travels with the table */
        const struct sf_scene_value *shape = b->has_flow && fd && fd->shape_param && b->scene.flow.desc
                                             ? sf_scene_get(&b->scene.flow, fd->shape_param) : NULL;
        if (!e && shape && shape->desc->type == SF_PARAM_HARMONICS) e = sf_table_add_meta(t, fd->shape_param, shape->text);
        if (!e) e = sf_table_add_number(t, "phi_mean", phi_mean);
        if (!e) e = sf_table_add_number(t, "Lx", b->box[0]);
        if (!e) e = sf_table_add_number(t, "Ly", b->box[1]);
        if (!e) e = sf_table_add_number(t, "Lz", b->box[2]);
        if (!e) e = sf_table_add_meta(t, "boundary", b->boundary == SF_BOUNDARY_LEES_EDWARDS ? "lees_edwards" : "periodic");
        snprintf(buf, sizeof buf, "%zu", b->n_real);
        if (!e) e = sf_table_add_meta(t, "realizations", buf);
        snprintf(buf, sizeof buf, "%zu", b->total.n_frames);
        if (!e) e = sf_table_add_meta(t, "frames", buf);
        if (!e) e = sf_table_add_number(t, "block_width", b->cfg.block_width);
        snprintf(buf, sizeof buf, "%zu", nb);
        if (!e) e = sf_table_add_meta(t, "blocks", buf);
        if (!e) e = sf_table_add_meta(t, "block_centres", "(k+1/2) block_width, k = 0 .. blocks-1");
        static const char *const assign_name[] = {"centre", "volume", "kernel"};
        if (!e) e = sf_table_add_meta(t, "assign", assign_name[b->cfg.assign]);
        int kern = b->cfg.assign == SF_BIN_ASSIGN_KERNEL;
        if (!e) e = sf_table_add_meta(t, "kernel", !kern ? "none" : b->cfg.kernel == SF_BIN_KERNEL_GAUSS ? "gauss" : "lucy");
        if (!e) e = sf_table_add_number(t, "kernel_width", kern ? b->kernel_width : NAN);
        if (!e) e = sf_table_add_number(t, "kernel_support", kern ? b->kernel_support : NAN);
        if (!e) e = sf_table_add_meta(t, "velocity_weight",
                                      b->cfg.velocity_weight == SF_BIN_WEIGHT_VOLUME ? "volume" : "number");
        if (!e) e = sf_table_add_number(t, "viscosity", b->viscosity);
        if (!e) e = sf_table_add_meta(t, "drag_radius", b->drag_off ? "none" : b->drag_small ? "small" : "own");
        if (!e) e = sf_table_add_meta(t, "fluct_epsilon", b->fluct_eps);
        if (!e) e = sf_table_add_meta(t, "fluct_self", b->fluct_self);
        if (!e) e = sf_table_add_number(t, "centreline", b->summary.centreline);
        if (!e) e = sf_table_add_meta(t, "error_method", errors_name(method));
        if (method == SF_BIN_ERRORS_BLOCKING) n_samples = samples_min != SIZE_MAX ? samples_min : 0;
        snprintf(buf, sizeof buf, "%zu", n_samples);
        if (!e) e = sf_table_add_meta(t, "error_samples", buf);
        if (!e && method == SF_BIN_ERRORS_BATCH) {
            snprintf(buf, sizeof buf, "%zu", (size_t)1 << batch_level);
            e = sf_table_add_meta(t, "batch_frames", buf);
        }
        if (!e) e = sf_table_add_number(t, "n_eff_min", S->n_eff_min);
        if (!e) e = sf_table_add_number(t, "n_eff_median", median_finite(neff, nm, scratch + nm));
        if (!e) e = sf_table_add_number(t, "error_dof_min", dof_min != SIZE_MAX ? (double)dof_min : NAN);
        if (!e) e = sf_table_add_number(t, "t_factor_68", S->t_factor);
        if (!e) {
            /* the fewest effective samples of each column over the blocks */
            char line[2048];
            size_t len = 0;
            line[0] = '\0';
            for (size_t c = 0; c < NCOL && len < sizeof line; c++) {
                double mn_c = NAN;
                for (size_t k = 0; k < nb; k++)
                    if (!(neff[c * nb + k] >= mn_c)) mn_c = neff[c * nb + k];
                if (isfinite(mn_c))
                    len += (size_t)snprintf(line + len, sizeof line - len, "%s%s=%.4g", len ? " " : "", columns[c].name, mn_c);
            }
            e = sf_table_add_meta(t, "n_eff_columns", len ? line : "-");
        }
        size_t n_bseries = 0, n_bno = 0;
        for (size_t m = 0; m < nm; m++)
            if (isfinite(se[m]) && isfinite(b->info[m].error)) { n_bseries++; n_bno += !b->info[m].plateau; }
        if (!n_bno) snprintf(buf, sizeof buf, n_bseries ? "yes" : "-");
        else snprintf(buf, sizeof buf, "no (%zu of %zu series)", n_bno, n_bseries);
        if (!e) e = sf_table_add_meta(t, "blocking_plateau", buf);
        for (size_t m = 0; m < nm; m++) scratch[m] = isfinite(se[m]) ? b->info[m].tau_int : NAN;
        if (!e) e = sf_table_add_number(t, "tau_int_max", S->tau_int_max);
        if (!e) e = sf_table_add_number(t, "tau_int_median", median_finite(scratch, nm, scratch + nm));
        double span = b->time_span, ni = (double)b->n_intervals;
        if (b->real_frames > 1) { span += b->t_last - b->t_first; ni += (double)(b->real_frames - 1); }
        double dt = ni > 0 ? span / ni : NAN;
        if (!e) e = sf_table_add_number(t, "frame_interval", dt);
        if (!e) e = sf_table_add_number(t, "frame_strain", b->has_flow ? dt * sf_flow_max_gradient(&b->flow) : NAN);
        if (!e) e = sf_table_add_number(t, "P_mean", S->P_mean);
        if (!e) e = sf_table_add_number(t, "P_cv", S->P_cv);
        if (!e) e = sf_table_add_number(t, "momentum_balance", S->momentum_rel_rms);
        if (!e) e = sf_table_add_number(t, "phi_roughness", S->phi_roughness);
    }
out:
    free(central); free(se); free(sum); free(sum2); free(cnt); free(tmp); free(extra); free(scratch);
    if (e) sf_table_free(t);
    return e;
}

void sf_bin_summary(const struct sf_bin *b, struct sf_bin_summary *s) { *s = b->summary; }

void sf_bin_free(struct sf_bin *b)
{
    if (!b) return;
    free(b->total.q);
    for (size_t i = 0; i < b->n_real; i++) free(b->real[i].q);
    free(b->real);
    for (size_t l = 0; l < b->n_lev; l++) {
        free(b->lev[l].pend.q);
        free(b->lev[l].mean);
        free(b->lev[l].m2);
        free(b->lev[l].cnt);
    }
    free(b->lev);
    free(b->frame_q);
    free(b->dv);
    free(b->cum);
    free(b->w);
    free(b->info);
    if (b->has_flow) sf_flow_free(&b->flow);
    sf_scene_free(&b->scene);
    free(b);
}
