/* sf_bin: velocity fluctuations and block profiles (see sf_bin.h, SPEC §4). */
#include "sf_bin.h"

#include <math.h>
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
    double n = floor(y / Ly);
    double w = y - n * Ly;
    if (w >= Ly) { w -= Ly; n += 1; }
    if (w < 0) w = 0;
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
/* profiles                                                            */

enum { Q_N, Q_VOL, Q_UX, Q_UY, Q_UZ, Q_PXX, Q_PYY, Q_PZZ, Q_PXY, Q_PXZ, Q_PYZ, Q_DU, Q_DUN, Q_DRAG, NQ };

enum {
    C_N, C_PHI, C_PHIMONO, C_UX, C_UY, C_UZ, C_GD, C_PXX, C_PYY, C_PZZ, C_PXY, C_PXZ, C_PYZ, C_P, C_SXY, C_MU,
    C_MUINV, C_J, C_THETA, C_DU, C_SIGN, C_DRAG, C_SDRAG, NCOL
};
static const char *const col_name[NCOL] = {"N", "phi", "phi_mono", "ux", "uy", "uz", "gamma_dot", "Pxx", "Pyy",
                                           "Pzz", "Pxy", "Pxz", "Pyz", "P", "sigma_xy", "mu", "mu_inv", "J",
                                           "Theta", "delta_u", "sign", "drag", "sigma_xy_drag"};
static const char *const col_unit[NCOL] = {"-", "-", "-", "a/time", "a/time", "a/time", "1/time", "eta/time",
                                           "eta/time", "eta/time", "eta/time", "eta/time", "eta/time", "eta/time",
                                           "eta/time", "-", "-", "-", "-", "a/time", "-", "eta/(a*time)", "eta/time"};

struct acc {
    double *q;        /* n_blocks * NQ */
    size_t n_frames;
    double sum_jump;  /* sum over frames of the LE velocity jump shear_rate*Ly */
};

struct sf_bin {
    struct sf_bin_config cfg;
    int started;
    double box[3];
    size_t n_blocks;
    double Vb;               /* [a^3] */
    int has_stress, has_du, boundary;
    struct sf_scene scene;
    int scene_ok;
    struct sf_flow flow;
    int has_flow;
    double viscosity;
    int drag_small;
    char flow_name[32];
    char forcing_key[32];
    double forcing;
    char fluct_eps[64], fluct_self[32];
    struct acc total;
    struct acc *real;
    size_t n_real;
    struct acc *batch;       /* max_batches */
    size_t n_batch;          /* index of the batch being filled */
    size_t batch_len;        /* frames per batch */
    double *frame_q;         /* scratch, one frame */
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

void sf_bin_config_defaults(struct sf_bin_config *c)
{
    c->block_width = 1.0;
    c->n_blocks = 0;
    c->max_batches = 32;
    c->viscosity = NAN;
    c->drag_small = -1;
    c->scene = NULL;
    c->centreline = NAN;
}

enum sf_err sf_bin_create(struct sf_bin **out, const struct sf_bin_config *c)
{
    *out = NULL;
    if (c->n_blocks <= 0 && (!(c->block_width > 0) || !isfinite(c->block_width)))
        return sf_err_set(SF_ERR_USAGE, "block width %g: expected a positive number", c->block_width);
    if (c->max_batches < 4 || c->max_batches % 2)
        return sf_err_set(SF_ERR_USAGE, "batches %d: expected an even number >= 4", c->max_batches);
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
        enum sf_err e = sf_flow_from_scene(&b->flow, &b->scene, Ly);
        if (e) return sf_err_wrap(e, "%s", what);
        b->has_flow = 1;
        snprintf(b->flow_name, sizeof b->flow_name, "%s", b->scene.flow.desc ? b->scene.flow.desc->name : "unknown");
        if (b->scene.flow.desc && b->scene.flow.desc->n_params) {
            snprintf(b->forcing_key, sizeof b->forcing_key, "%s", b->scene.flow.desc->params[0].name);
            b->forcing = sf_scene_number(&b->scene.flow, b->forcing_key);
        }
    } else if (f->boundary == SF_BOUNDARY_LEES_EDWARDS) {
        sf_flow_init(&b->flow, SF_FLOW_SHEAR, f->shear_rate, Ly);
        b->has_flow = 1;
        snprintf(b->flow_name, sizeof b->flow_name, "shear");
        snprintf(b->forcing_key, sizeof b->forcing_key, "shear_rate");
        b->forcing = f->shear_rate;
    } else {
        sf_log_warn("%s: no scene: the flow is unknown, so drag and sigma_xy_drag are undefined (give --scene)", what);
    }
    const char *fe = sf_frame_meta_get(f, "sf.fluct.epsilon"), *fs = sf_frame_meta_get(f, "sf.fluct.self");
    snprintf(b->fluct_eps, sizeof b->fluct_eps, "%s", fe ? fe : "-");
    snprintf(b->fluct_self, sizeof b->fluct_self, "%s", fs ? fs : "-");
    size_t nb = b->n_blocks;
    b->batch = calloc((size_t)b->cfg.max_batches, sizeof *b->batch);
    b->frame_q = calloc(nb * NQ, sizeof *b->frame_q);
    if (!b->batch || !b->frame_q || !acc_init(&b->total, nb)) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    for (int i = 0; i < b->cfg.max_batches; i++)
        if (!acc_init(&b->batch[i], nb)) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    b->batch_len = 1;
    b->started = 1;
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
    if (realization == b->n_real) {
        struct acc *r = realloc(b->real, (b->n_real + 1) * sizeof *r);
        if (!r) return sf_err_set(SF_ERR_NOMEM, "out of memory");
        b->real = r;
        if (!acc_init(&b->real[b->n_real], b->n_blocks)) return sf_err_set(SF_ERR_NOMEM, "out of memory");
        b->n_real++;
    }

    size_t nb = b->n_blocks;
    double Ly = b->box[1], w = b->cfg.block_width, jump = le_jump(f);
    double *q = b->frame_q;
    memset(q, 0, nb * NQ * sizeof *q);
    double eta = b->viscosity;
    for (size_t i = 0; i < f->n_particles; i++) {
        double periods, y = wrap_y(pos[3 * i + 1], Ly, &periods);
        size_t k = (size_t)(y / w);
        if (k >= nb) k = nb - 1;
        double *qk = q + k * NQ;
        double ux = vel[3 * i] - periods * jump, a = rad[i];
        qk[Q_N] += 1;
        qk[Q_VOL] += 4.0 / 3.0 * M_PI * a * a * a;
        qk[Q_UX] += ux;
        qk[Q_UY] += vel[3 * i + 1];
        qk[Q_UZ] += vel[3 * i + 2];
        if (st) {
            const double *s = st + 9 * i;
            qk[Q_PXX] += s[0];
            qk[Q_PYY] += s[4];
            qk[Q_PZZ] += s[8];
            qk[Q_PXY] += 0.5 * (s[1] + s[3]);
            qk[Q_PXZ] += 0.5 * (s[2] + s[6]);
            qk[Q_PYZ] += 0.5 * (s[5] + s[7]);
        }
        if (du && (!wc || wc[i] > 0)) {
            qk[Q_DU] += du[(size_t)du_stride * i];
            qk[Q_DUN] += 1;
        }
        if (b->has_flow) {
            double ad = b->drag_small ? 1.0 : a;
            qk[Q_DRAG] += -6.0 * M_PI * eta * ad * (ux - sf_flow_velocity(&b->flow, y));
        }
    }
    acc_add(&b->total, q, nb, 1, jump);
    acc_add(&b->real[realization], q, nb, 1, jump);
    /* dynamic batch means: when every batch is complete and a new one is
     * needed, merge neighbours pairwise and double the batch length */
    if (b->n_batch == (size_t)b->cfg.max_batches) {
        size_t half = b->n_batch / 2;
        for (size_t j = 0; j < half; j++) {
            struct acc *dst = &b->batch[j], *s0 = &b->batch[2 * j], *s1 = &b->batch[2 * j + 1];
            for (size_t m = 0; m < nb * NQ; m++) dst->q[m] = s0->q[m] + s1->q[m]; /* in place: batch j was read already */
            dst->n_frames = s0->n_frames + s1->n_frames;
            dst->sum_jump = s0->sum_jump + s1->sum_jump;
        }
        for (size_t j = half; j < b->n_batch; j++) {
            memset(b->batch[j].q, 0, nb * NQ * sizeof *b->batch[j].q);
            b->batch[j].n_frames = 0;
            b->batch[j].sum_jump = 0;
        }
        b->n_batch = half;
        b->batch_len *= 2;
    }
    struct acc *cur = &b->batch[b->n_batch];
    acc_add(cur, q, nb, 1, jump);
    if (cur->n_frames >= b->batch_len) b->n_batch++;
    return SF_OK;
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
static void derive(const struct sf_bin *b, const struct acc *a, double *v)
{
    size_t nb = b->n_blocks;
    double Vb = b->Vb, w = b->cfg.block_width, eta = b->viscosity;
    for (size_t m = 0; m < NCOL * nb; m++) v[m] = NAN;
    if (!a->n_frames) return;
    double nf = (double)a->n_frames, jump = a->sum_jump / nf;
    double *ux = v + C_UX * nb;
    for (size_t k = 0; k < nb; k++) {
        const double *q = a->q + k * NQ;
        double n = q[Q_N];
        v[C_N * nb + k] = n / nf;
        v[C_PHI * nb + k] = q[Q_VOL] / (nf * Vb);
        v[C_PHIMONO * nb + k] = 4.0 / 3.0 * M_PI * n / (nf * Vb);
        if (n <= 0) continue;
        v[C_UX * nb + k] = q[Q_UX] / n;
        v[C_UY * nb + k] = q[Q_UY] / n;
        v[C_UZ * nb + k] = q[Q_UZ] / n;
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
        if (b->has_flow) v[C_DRAG * nb + k] = q[Q_DRAG] / (nf * Vb);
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
    double y0 = b->summary.centreline;
    if (b->has_flow && isfinite(y0)) {
        double *cum = malloc((nb + 1) * sizeof *cum);
        if (!cum) return;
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
        free(cum);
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

enum sf_err sf_bin_table_meta(struct sf_table *t, const char *key, const char *value)
{
    struct sf_meta *m = realloc(t->meta, (t->n_meta + 1) * sizeof *m);
    if (!m) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    t->meta = m;
    m[t->n_meta].key = strdup(key);
    m[t->n_meta].value = strdup(value ? value : "");
    if (!m[t->n_meta].key || !m[t->n_meta].value) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    t->n_meta++;
    return SF_OK;
}

static enum sf_err meta_num(struct sf_table *t, const char *key, double v)
{
    char buf[64];
    if (isfinite(v)) snprintf(buf, sizeof buf, "%.17g", v);
    else snprintf(buf, sizeof buf, "-");
    return sf_bin_table_meta(t, key, buf);
}

enum sf_err sf_bin_finish(struct sf_bin *b, struct sf_table *t)
{
    memset(t, 0, sizeof *t);
    if (!b->started || !b->total.n_frames) return sf_err_set(SF_ERR_FORMAT, "no frames to bin");
    size_t nb = b->n_blocks;
    b->summary.centreline = find_centreline(b);
    double *central = malloc(NCOL * nb * sizeof *central);
    double *se = malloc(NCOL * nb * sizeof *se);
    double *sum = calloc(NCOL * nb, sizeof *sum), *sum2 = calloc(NCOL * nb, sizeof *sum2);
    size_t *cnt = calloc(NCOL * nb, sizeof *cnt);
    double *tmp = malloc(NCOL * nb * sizeof *tmp);
    if (!central || !se || !sum || !sum2 || !cnt || !tmp) {
        free(central); free(se); free(sum); free(sum2); free(cnt); free(tmp);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    derive(b, &b->total, central);
    /* error samples: realizations, else complete batches */
    const struct acc *samples = b->n_real >= 2 ? b->real : b->batch;
    size_t n_samples = b->n_real >= 2 ? b->n_real : b->n_batch;
    const char *method = b->n_real >= 2 ? "realizations" : "batch_means";
    /* Two-pass for accuracy: mean then squared deviations. */
    for (size_t s = 0; s < n_samples; s++) {
        derive(b, &samples[s], tmp);
        for (size_t m = 0; m < NCOL * nb; m++)
            if (isfinite(tmp[m])) { sum[m] += tmp[m]; cnt[m]++; }
    }
    for (size_t m = 0; m < NCOL * nb; m++) sum[m] = cnt[m] ? sum[m] / (double)cnt[m] : 0;
    for (size_t s = 0; s < n_samples; s++) {
        derive(b, &samples[s], tmp);
        for (size_t m = 0; m < NCOL * nb; m++)
            if (isfinite(tmp[m])) sum2[m] += (tmp[m] - sum[m]) * (tmp[m] - sum[m]);
    }
    for (size_t m = 0; m < NCOL * nb; m++)
        se[m] = cnt[m] >= 2 ? sqrt(sum2[m] / (double)(cnt[m] - 1) / (double)cnt[m]) : NAN;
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
    /* summary */
    double ps = 0, ps2 = 0, ms = 0, ms2 = 0;
    size_t pn = 0, mn = 0, empty = 0;
    for (size_t k = 0; k < nb; k++) {
        if (central[C_N * nb + k] <= 0) empty++;
        double P = central[C_P * nb + k];
        if (isfinite(P)) { ps += P; ps2 += P * P; pn++; }
        double s1 = central[C_SXY * nb + k], s2 = central[C_SDRAG * nb + k];
        if (isfinite(s1) && isfinite(s2)) { ms += (s1 - s2) * (s1 - s2); ms2 += s1 * s1; mn++; }
    }
    b->summary.n_blocks = nb;
    b->summary.n_empty = empty;
    b->summary.P_mean = pn ? ps / (double)pn : NAN;
    double var = pn ? ps2 / (double)pn - b->summary.P_mean * b->summary.P_mean : NAN;
    b->summary.P_cv = pn && b->summary.P_mean != 0 ? sqrt(fmax(var, 0)) / fabs(b->summary.P_mean) : NAN;
    b->summary.momentum_rel_rms = mn && ms2 > 0 ? sqrt(ms / ms2) : NAN;

    /* the table */
    enum sf_err e = SF_OK;
    t->n_columns = 1 + 2 * NCOL;
    t->names = calloc(t->n_columns, sizeof *t->names);
    t->units = calloc(t->n_columns, sizeof *t->units);
    t->data = malloc(nb * t->n_columns * sizeof *t->data);
    if (!t->names || !t->units || !t->data) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto out; }
    t->names[0] = strdup("y");
    t->units[0] = strdup("a");
    for (size_t c = 0; c < NCOL; c++) {
        char buf[64];
        t->names[1 + 2 * c] = strdup(col_name[c]);
        snprintf(buf, sizeof buf, "%s_err", col_name[c]);
        t->names[2 + 2 * c] = strdup(buf);
        t->units[1 + 2 * c] = strdup(col_unit[c]);
        t->units[2 + 2 * c] = strdup(col_unit[c]);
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
    }
    {
        const char *kind = !strcmp(b->flow_name, "shear") ? "homogeneous"
                           : !strcmp(b->flow_name, "unknown") ? "unknown" : "inhomogeneous";
        double vol = 0;
        for (size_t k = 0; k < nb; k++) vol += b->total.q[k * NQ + Q_VOL];
        double phi_mean = vol / ((double)b->total.n_frames * b->box[0] * b->box[1] * b->box[2]);
        char buf[64];
        e = sf_bin_table_meta(t, "kind", kind);
        if (!e) e = sf_bin_table_meta(t, "flow", b->flow_name);
        if (!e && b->forcing_key[0]) e = meta_num(t, b->forcing_key, b->forcing);
        if (!e) e = meta_num(t, "phi_mean", phi_mean);
        if (!e) e = meta_num(t, "Lx", b->box[0]);
        if (!e) e = meta_num(t, "Ly", b->box[1]);
        if (!e) e = meta_num(t, "Lz", b->box[2]);
        if (!e) e = sf_bin_table_meta(t, "boundary", b->boundary == SF_BOUNDARY_LEES_EDWARDS ? "lees_edwards" : "periodic");
        snprintf(buf, sizeof buf, "%zu", b->n_real);
        if (!e) e = sf_bin_table_meta(t, "realizations", buf);
        snprintf(buf, sizeof buf, "%zu", b->total.n_frames);
        if (!e) e = sf_bin_table_meta(t, "frames", buf);
        if (!e) e = meta_num(t, "block_width", b->cfg.block_width);
        snprintf(buf, sizeof buf, "%zu", nb);
        if (!e) e = sf_bin_table_meta(t, "blocks", buf);
        if (!e) e = sf_bin_table_meta(t, "block_centres", "(k+1/2) block_width, k = 0 .. blocks-1");
        if (!e) e = meta_num(t, "viscosity", b->viscosity);
        if (!e) e = sf_bin_table_meta(t, "drag_radius", b->drag_small ? "small" : "own");
        if (!e) e = sf_bin_table_meta(t, "fluct_epsilon", b->fluct_eps);
        if (!e) e = sf_bin_table_meta(t, "fluct_self", b->fluct_self);
        if (!e) e = meta_num(t, "centreline", b->summary.centreline);
        if (!e) e = sf_bin_table_meta(t, "error_method", method);
        snprintf(buf, sizeof buf, "%zu", n_samples);
        if (!e) e = sf_bin_table_meta(t, "error_samples", buf);
        if (!e && b->n_real < 2) {
            snprintf(buf, sizeof buf, "%zu", b->batch_len);
            e = sf_bin_table_meta(t, "batch_frames", buf);
        }
        if (!e) e = meta_num(t, "P_mean", b->summary.P_mean);
        if (!e) e = meta_num(t, "P_cv", b->summary.P_cv);
        if (!e) e = meta_num(t, "momentum_balance", b->summary.momentum_rel_rms);
    }
out:
    free(central); free(se); free(sum); free(sum2); free(cnt); free(tmp);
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
    if (b->batch)
        for (int i = 0; i < b->cfg.max_batches; i++) free(b->batch[i].q);
    free(b->batch);
    free(b->frame_q);
    if (b->has_flow) sf_flow_free(&b->flow);
    sf_scene_free(&b->scene);
    free(b);
}
