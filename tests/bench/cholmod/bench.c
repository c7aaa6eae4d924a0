/* CHOLMOD (SuiteSparse) against sf's IC(0)-preconditioned CG, on the
 * resistance matrices the overdamped integrator assembled and dumped
 * (common/integrators/overdamped.c, built with -DSF_DUMP_SOLVES: one file per
 * solve, its format in the comment there). Driver: tests/bench/cholmod.sh.
 *
 *   bench [-r REPEAT] [-k KMAX] [-b BASE,BASE,...] [-s STRIDE] [-p] DUMP_DIR
 *
 * Per solve (solve-NNNNNN.bin in DUMP_DIR, in name order) it converts the
 * block sparse rows (both triangles) to CHOLMOD's lower triangle (CSC), then
 * times, as the median of REPEAT runs, cholmod_analyze (default ordering
 * choice: AMD, METIS only if AMD's fill is poor), cholmod_factorize and
 * cholmod_solve, once with a supernodal and once with a simplicial analysis,
 * and checks the direct solution: |b - R x| / |b| and |x - x_sf| / |x_sf|; also
 * sf's own residual recomputed from the dump (sf_res_check, against the dumped
 * sf_res) and the asymmetry max |R_kc - R_ck^T| / max |R|.
 * Lines "solve\t..." (one per solve, columns in the header line "#solve\t...").
 * -s STRIDE: only every STRIDE-th solve so (the others: "pattern\tIDX\tSAME"),
 * -p: the supernodal analysis only (the simplicial columns nan).
 * For solve 0 also lines "order\t...": nnz(L) and factor CPU with AMD and METIS
 * forced.
 *
 * Reused factor: for each BASE j, R_j's supernodal factor is the
 * preconditioner of PCG on R_{j+K}, K = 1 .. KMAX, from that solve's own warm
 * start x0 to its own tolerance (the stopping rule of sf's cg_assembled:
 * |b - R x| <= tol |b| on the recursive residual, then re-checked on the true
 * one and restarted if it is not met). The solver order of the two solves can
 * differ (s->perm is recomputed at every solve, and the engine re-sorts its
 * particles every sort_every steps): vectors are mapped by particle identity
 * (the dumped frame index of each solver position), r in the order of j+K ->
 * order of j -> L_j solve -> back. Lines "reuse\t...".
 *
 * CPU: CLOCK_PROCESS_CPUTIME_ID (run with OMP_NUM_THREADS=1; the BLAS is
 * whatever libblas.so.3 resolves to). */
#define _POSIX_C_SOURCE 200809L
#include <cholmod.h>
#include <dirent.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

struct dump {
    int64_t n, w, nb, it, step;
    double tol, res, cpu_build, cpu_ic, cpu_cg;
    int64_t *row;
    int32_t *col, *id, *pos; /* pos: frame index -> solver position */
    double *val, *b, *x0, *x;
    size_t m;
};

static void die(const char *what)
{
    fprintf(stderr, "bench: %s\n", what);
    exit(1);
}

static double cpu(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void *xmalloc(size_t n)
{
    void *p = malloc(n ? n : 1);
    if (!p) die("out of memory");
    return p;
}

static void rd(FILE *f, void *p, size_t size, size_t count)
{
    if (fread(p, size, count, f) != count) die("short dump file");
}

static struct dump *load(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) die(path);
    char magic[8];
    rd(f, magic, 8, 1);
    if (memcmp(magic, "SFDUMP1", 8)) die("not an SFDUMP1 file");
    struct dump *d = xmalloc(sizeof *d);
    int64_t h[5];
    double v[5];
    rd(f, h, sizeof h, 1);
    rd(f, v, sizeof v, 1);
    d->n = h[0], d->w = h[1], d->nb = h[2], d->it = h[3], d->step = h[4];
    d->tol = v[0], d->res = v[1], d->cpu_build = v[2], d->cpu_ic = v[3], d->cpu_cg = v[4];
    const size_t n = (size_t)d->n, nb = (size_t)d->nb, ww = (size_t)(d->w * d->w);
    d->m = n * (size_t)d->w;
    d->row = xmalloc((n + 1) * sizeof *d->row);
    d->col = xmalloc(nb * sizeof *d->col);
    d->val = xmalloc(ww * nb * sizeof *d->val);
    d->id = xmalloc(n * sizeof *d->id);
    d->pos = xmalloc(n * sizeof *d->pos);
    d->b = xmalloc(d->m * sizeof *d->b);
    d->x0 = xmalloc(d->m * sizeof *d->x0);
    d->x = xmalloc(d->m * sizeof *d->x);
    rd(f, d->row, sizeof *d->row, n + 1);
    rd(f, d->col, sizeof *d->col, nb);
    rd(f, d->val, sizeof *d->val, ww * nb);
    rd(f, d->id, sizeof *d->id, n);
    rd(f, d->b, sizeof *d->b, d->m);
    rd(f, d->x0, sizeof *d->x0, d->m);
    rd(f, d->x, sizeof *d->x, d->m);
    fclose(f);
    for (size_t k = 0; k < n; k++) d->pos[d->id[k]] = (int32_t)k;
    return d;
}

static void unload(struct dump *d)
{
    free(d->row), free(d->col), free(d->val), free(d->id), free(d->pos), free(d->b), free(d->x0), free(d->x);
    free(d);
}

/* the lower triangle in CSC = the upper triangle of the (symmetric) block rows */
static cholmod_sparse *to_cholmod(const struct dump *d, cholmod_common *c)
{
    const size_t n = (size_t)d->n, w = (size_t)d->w, ww = w * w;
    size_t nz = 0;
    for (size_t k = 0; k < n; k++)
        for (int64_t q = d->row[k]; q < d->row[k + 1]; q++)
            if ((size_t)d->col[q] > k) nz += ww;
            else if ((size_t)d->col[q] == k) nz += w * (w + 1) / 2;
    cholmod_sparse *A = cholmod_allocate_sparse(d->m, d->m, nz, 1, 1, -1, CHOLMOD_REAL, c);
    if (!A) die("cholmod_allocate_sparse");
    int *Ap = A->p, *Ai = A->i;
    double *Ax = A->x;
    size_t at = 0;
    for (size_t k = 0; k < n; k++)
        for (size_t a = 0; a < w; a++) {
            const size_t j = w * k + a;
            Ap[j] = (int)at;
            for (int64_t q = d->row[k]; q < d->row[k + 1]; q++) {
                const size_t cb = (size_t)d->col[q];
                if (cb < k) continue;
                const double *V = d->val + ww * (size_t)q;
                for (size_t b = cb == k ? a : 0; b < w; b++) {
                    Ai[at] = (int)(w * cb + b);
                    Ax[at++] = V[w * a + b];
                }
            }
        }
    Ap[d->m] = (int)at;
    return A;
}

/* out = R in (the full block rows) */
static void matvec(const struct dump *d, const double *in, double *out)
{
    const size_t n = (size_t)d->n, w = (size_t)d->w, ww = w * w;
    for (size_t k = 0; k < n; k++) {
        double acc[6] = {0, 0, 0, 0, 0, 0};
        for (int64_t q = d->row[k]; q < d->row[k + 1]; q++) {
            const double *V = d->val + ww * (size_t)q, *x = in + w * (size_t)d->col[q];
            for (size_t a = 0; a < w; a++)
                for (size_t b = 0; b < w; b++) acc[a] += V[w * a + b] * x[b];
        }
        for (size_t a = 0; a < w; a++) out[w * k + a] = acc[a];
    }
}

static double dotp(const double *a, const double *b, size_t m)
{
    double s = 0;
    for (size_t k = 0; k < m; k++) s += a[k] * b[k];
    return s;
}

static double relres(const struct dump *d, const double *x, double *tmp)
{
    matvec(d, x, tmp);
    double s = 0;
    for (size_t k = 0; k < d->m; k++) s += (d->b[k] - tmp[k]) * (d->b[k] - tmp[k]);
    return sqrt(s / dotp(d->b, d->b, d->m));
}

static int cmpd(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int k)
{
    qsort(v, (size_t)k, sizeof *v, cmpd);
    return k % 2 ? v[k / 2] : 0.5 * (v[k / 2 - 1] + v[k / 2]);
}

static const char *ordering_name(int o)
{
    switch (o) {
    case CHOLMOD_NATURAL: return "natural";
    case CHOLMOD_GIVEN: return "given";
    case CHOLMOD_AMD: return "AMD";
    case CHOLMOD_METIS: return "METIS";
    case CHOLMOD_NESDIS: return "NESDIS";
    case CHOLMOD_COLAMD: return "COLAMD";
    case CHOLMOD_POSTORDERED: return "postordered";
    case -1: return "-";
    default: return "?";
    }
}

static cholmod_dense *wrap(double *x, size_t m)
{
    static cholmod_dense D;
    D = (cholmod_dense){.nrow = m, .ncol = 1, .nzmax = m, .d = m, .x = x, .xtype = CHOLMOD_REAL, .dtype = CHOLMOD_DOUBLE};
    return &D;
}

static int cmpi64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* the pattern of R by particle identity (sorted pair keys): is it that of the previous solve? */
static int64_t *pattern(const struct dump *d, size_t *len)
{
    int64_t *k = xmalloc((size_t)d->nb * sizeof *k);
    size_t at = 0;
    for (int64_t i = 0; i < d->n; i++)
        for (int64_t q = d->row[i]; q < d->row[i + 1]; q++) k[at++] = (int64_t)d->id[i] * d->n + d->id[d->col[q]];
    qsort(k, at, sizeof *k, cmpi64);
    *len = at;
    return k;
}

/* max |R_kc - R_ck^T| / max |R|: how symmetric the dumped block rows are (CHOLMOD reads one triangle) */
static double asymmetry(const struct dump *d)
{
    const size_t w = (size_t)d->w, ww = w * w;
    double amax = 0, dmax = 0;
    for (int64_t k = 0; k < d->n; k++)
        for (int64_t q = d->row[k]; q < d->row[k + 1]; q++) {
            const int64_t cb = d->col[q];
            int64_t lo = d->row[cb], hi = d->row[cb + 1];
            while (lo < hi) {
                int64_t mid = lo + (hi - lo) / 2;
                if (d->col[mid] < k) lo = mid + 1;
                else hi = mid;
            }
            if (lo == d->row[cb + 1] || d->col[lo] != k) return INFINITY; /* the pattern is not symmetric */
            const double *V = d->val + ww * (size_t)q, *T = d->val + ww * (size_t)lo;
            for (size_t a = 0; a < w; a++)
                for (size_t b = 0; b < w; b++) {
                    amax = fmax(amax, fabs(V[w * a + b]));
                    dmax = fmax(dmax, fabs(V[w * a + b] - T[w * b + a]));
                }
        }
    return dmax / amax;
}

/* one solve: direct CHOLMOD, supernodal and simplicial */
static void direct(const struct dump *d, int idx, int repeat, cholmod_common *c, int same_pattern, int first, int modes)
{
    double *t = xmalloc((size_t)repeat * sizeof *t), tconv, tan[2], tfac[2], tsol[2], lnz[2], fl[2], res[2], diff[2];
    int ord[2] = {-1, -1}, super[2] = {-1, -1};
    for (int mode = modes; mode < 2; mode++) tan[mode] = tfac[mode] = tsol[mode] = lnz[mode] = fl[mode] = res[mode] = diff[mode] = NAN;
    for (int r = 0; r < repeat; r++) {
        double t0 = cpu();
        cholmod_sparse *A = to_cholmod(d, c);
        t[r] = cpu() - t0;
        cholmod_free_sparse(&A, c);
    }
    tconv = median(t, repeat);
    cholmod_sparse *A = to_cholmod(d, c);
    double *tmp = xmalloc(d->m * sizeof *tmp);
    for (int mode = 0; mode < modes; mode++) {
        c->supernodal = mode == 0 ? CHOLMOD_SUPERNODAL : CHOLMOD_SIMPLICIAL;
        cholmod_factor *L = NULL;
        for (int r = 0; r < repeat; r++) {
            if (L) cholmod_free_factor(&L, c);
            double t0 = cpu();
            L = cholmod_analyze(A, c);
            t[r] = cpu() - t0;
            if (!L) die("cholmod_analyze");
        }
        tan[mode] = median(t, repeat);
        lnz[mode] = c->lnz, fl[mode] = c->fl, ord[mode] = L->ordering;
        for (int r = 0; r < repeat; r++) {
            double t0 = cpu();
            if (!cholmod_factorize(A, L, c)) die("cholmod_factorize");
            t[r] = cpu() - t0;
            if (c->status != CHOLMOD_OK) die("cholmod_factorize: not positive definite");
        }
        tfac[mode] = median(t, repeat);
        super[mode] = L->is_super;
        cholmod_dense *X = NULL, *Y = NULL, *E = NULL;
        for (int r = 0; r < repeat; r++) {
            double t0 = cpu();
            if (!cholmod_solve2(CHOLMOD_A, L, wrap(d->b, d->m), NULL, &X, NULL, &Y, &E, c)) die("cholmod_solve2");
            t[r] = cpu() - t0;
        }
        tsol[mode] = median(t, repeat);
        const double *x = X->x;
        res[mode] = relres(d, x, tmp);
        double s = 0;
        for (size_t k = 0; k < d->m; k++) s += (x[k] - d->x[k]) * (x[k] - d->x[k]);
        diff[mode] = sqrt(s / dotp(d->x, d->x, d->m));
        cholmod_free_dense(&X, c), cholmod_free_dense(&Y, c), cholmod_free_dense(&E, c);
        cholmod_free_factor(&L, c);
    }
    const double anz = (double)A->nzmax; /* the lower triangle */
    const double sf_res = relres(d, d->x, tmp), asym = asymmetry(d);
    if (first)
        printf("#solve\tidx\tstep\tn\tm\tblocks\tnnzR\tnnzRlow\tsame_pattern\tsf_it\tsf_res\tsf_build_ms\tsf_ic_ms\tsf_cg_ms"
               "\tconv_ms\tsup_order\tsup_lnz\tsup_fl\tsup_fill\tsup_analyze_ms\tsup_factor_ms\tsup_solve_ms\tsup_res\tsup_diff"
               "\tsim_order\tsim_lnz\tsim_analyze_ms\tsim_factor_ms\tsim_solve_ms\tsim_res\tsim_diff\tsim_is_super"
               "\tsf_res_check\tasym\n");
    printf("solve\t%d\t%lld\t%lld\t%zu\t%lld\t%.0f\t%.0f\t%d\t%lld\t%.3g\t%.4g\t%.4g\t%.4g"
           "\t%.4g\t%s\t%.0f\t%.4g\t%.3f\t%.4g\t%.4g\t%.4g\t%.3g\t%.3g"
           "\t%s\t%.0f\t%.4g\t%.4g\t%.4g\t%.3g\t%.3g\t%d\t%.3g\t%.3g\n",
           idx, (long long)d->step, (long long)d->n, d->m, (long long)d->nb, (double)d->nb * (double)(d->w * d->w), anz,
           same_pattern, (long long)d->it, d->res, 1e3 * d->cpu_build, 1e3 * d->cpu_ic, 1e3 * d->cpu_cg, 1e3 * tconv,
           ordering_name(ord[0]), lnz[0], fl[0], lnz[0] / anz, 1e3 * tan[0], 1e3 * tfac[0], 1e3 * tsol[0], res[0], diff[0],
           ordering_name(ord[1]), lnz[1], 1e3 * tan[1], 1e3 * tfac[1], 1e3 * tsol[1], res[1], diff[1], super[1], sf_res, asym);
    fflush(stdout);
    if (first) { /* the orderings forced, supernodal */
        static const int ords[] = {CHOLMOD_AMD, CHOLMOD_METIS, CHOLMOD_NESDIS};
        printf("#order\tordering\tlnz\tfl\tfill\tanalyze_ms\tfactor_ms\tsolve_ms\n");
        c->supernodal = CHOLMOD_SUPERNODAL;
        for (size_t o = 0; o < sizeof ords / sizeof *ords; o++) {
            c->nmethods = 1;
            c->method[0].ordering = ords[o];
            double t0 = cpu();
            cholmod_factor *L = cholmod_analyze(A, c);
            double ta = cpu() - t0;
            if (!L) {
                printf("order\t%s\tfailed (status %d)\n", ordering_name(ords[o]), c->status);
                continue;
            }
            double l = c->lnz, f = c->fl;
            t0 = cpu();
            cholmod_factorize(A, L, c);
            double tf = cpu() - t0;
            cholmod_dense *X = NULL, *Y = NULL, *E = NULL;
            t0 = cpu();
            cholmod_solve2(CHOLMOD_A, L, wrap(d->b, d->m), NULL, &X, NULL, &Y, &E, c);
            double ts = cpu() - t0;
            printf("order\t%s\t%.0f\t%.4g\t%.3f\t%.4g\t%.4g\t%.4g\n", ordering_name(ords[o]), l, f, l / anz, 1e3 * ta,
                   1e3 * tf, 1e3 * ts);
            cholmod_free_dense(&X, c), cholmod_free_dense(&Y, c), cholmod_free_dense(&E, c);
            cholmod_free_factor(&L, c);
        }
        c->nmethods = 0; /* back to the default choice */
        fflush(stdout);
    }
    free(tmp), free(t);
    cholmod_free_sparse(&A, c);
}

/* PCG on t preconditioned by the factor L of base (mapped by identity); returns the iterations */
static long pcg(const struct dump *t, const struct dump *base, cholmod_factor *L, cholmod_common *c, double *true_res,
                double *cpu_s)
{
    const size_t m = t->m, n = (size_t)t->n, w = (size_t)t->w;
    double *x = xmalloc(m * sizeof *x), *r = xmalloc(m * sizeof *r), *z = xmalloc(m * sizeof *z),
           *p = xmalloc(m * sizeof *p), *q = xmalloc(m * sizeof *q), *rb = xmalloc(m * sizeof *rb);
    cholmod_dense *X = NULL, *Y = NULL, *E = NULL;
    size_t *map = xmalloc(n * sizeof *map); /* solver position in t -> position in base */
    double t0 = cpu();
    for (size_t k = 0; k < n; k++) map[k] = (size_t)base->pos[t->id[k]];
    memcpy(x, t->x0, m * sizeof *x);
    const double goal = t->tol * sqrt(dotp(t->b, t->b, m));
    long it = 0, max_it = 2000;
    double res = 0;
#define PRECOND()                                                                          \
    do {                                                                                   \
        for (size_t k = 0; k < n; k++) memcpy(rb + w * map[k], r + w * k, w * sizeof *r);  \
        cholmod_solve2(CHOLMOD_A, L, wrap(rb, m), NULL, &X, NULL, &Y, &E, c);              \
        const double *xs = X->x;                                                           \
        for (size_t k = 0; k < n; k++) memcpy(z + w * k, xs + w * map[k], w * sizeof *z);  \
    } while (0)
    for (;;) {
        matvec(t, x, q);
        for (size_t k = 0; k < m; k++) r[k] = t->b[k] - q[k];
        res = sqrt(dotp(r, r, m));
        if (res <= goal || !isfinite(res) || it >= max_it) break;
        PRECOND();
        double rz = dotp(r, z, m);
        memcpy(p, z, m * sizeof *p);
        while (it < max_it) {
            matvec(t, p, q);
            double pq = dotp(p, q, m), alpha = rz / pq;
            for (size_t k = 0; k < m; k++) x[k] += alpha * p[k], r[k] -= alpha * q[k];
            it++;
            if (!(sqrt(dotp(r, r, m)) > goal)) break;
            PRECOND();
            double rz_new = dotp(r, z, m), beta = rz_new / rz;
            rz = rz_new;
            for (size_t k = 0; k < m; k++) p[k] = z[k] + beta * p[k];
        }
    }
#undef PRECOND
    *cpu_s = cpu() - t0;
    *true_res = res / sqrt(dotp(t->b, t->b, m));
    cholmod_free_dense(&X, c), cholmod_free_dense(&Y, c), cholmod_free_dense(&E, c);
    free(x), free(r), free(z), free(p), free(q), free(rb), free(map);
    return it;
}

static int cmpstr(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

int main(int argc, char **argv)
{
    int repeat = 3, kmax = 20, stride = 1, modes = 2;
    const char *bases = "0,10,20", *dir = NULL;
    for (int a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "-r") && a + 1 < argc) repeat = atoi(argv[++a]);
        else if (!strcmp(argv[a], "-k") && a + 1 < argc) kmax = atoi(argv[++a]);
        else if (!strcmp(argv[a], "-b") && a + 1 < argc) bases = argv[++a];
        else if (!strcmp(argv[a], "-s") && a + 1 < argc) stride = atoi(argv[++a]);
        else if (!strcmp(argv[a], "-p")) modes = 1;
        else dir = argv[a];
    }
    if (!dir || repeat < 1 || stride < 1) die("usage: bench [-r REPEAT] [-k KMAX] [-b BASE,...] [-s STRIDE] [-p] DUMP_DIR");
    DIR *dd = opendir(dir);
    if (!dd) die(dir);
    char **names = NULL;
    int nf = 0;
    for (struct dirent *de; (de = readdir(dd));) {
        if (strncmp(de->d_name, "solve-", 6)) continue;
        names = realloc(names, (size_t)(nf + 1) * sizeof *names);
        size_t len = strlen(dir) + strlen(de->d_name) + 2;
        names[nf] = xmalloc(len);
        snprintf(names[nf++], len, "%s/%s", dir, de->d_name);
    }
    closedir(dd);
    if (!nf) die("no solve-*.bin in the dump directory");
    qsort(names, (size_t)nf, sizeof *names, cmpstr);
    cholmod_common c;
    cholmod_start(&c);
    c.print = 0;
    printf("#cholmod %d.%d.%d, %d solves, repeat %d\n", CHOLMOD_MAIN_VERSION, CHOLMOD_SUB_VERSION,
           CHOLMOD_SUBSUB_VERSION, nf, repeat);
    /* direct, every solve */
    int64_t *prev = NULL;
    size_t prev_len = 0;
    for (int j = 0; j < nf; j++) {
        struct dump *d = load(names[j]);
        size_t len;
        int64_t *pat = pattern(d, &len);
        int same = prev && len == prev_len && !memcmp(pat, prev, len * sizeof *pat);
        free(prev);
        prev = pat, prev_len = len;
        if (j % stride == 0) direct(d, j, repeat, &c, same, j == 0, modes);
        else printf("pattern\t%d\t%d\n", j, same);
        unload(d);
    }
    free(prev);
    /* reused factor */
    printf("#reuse\tbase\tK\tit\tcpu_ms\ttrue_res\tsf_it\tsf_ic_ms\tsf_cg_ms\tbase_factor_ms\n");
    c.supernodal = CHOLMOD_SUPERNODAL;
    for (const char *s = bases; *s;) {
        int j = atoi(s);
        const char *comma = strchr(s, ',');
        s = comma ? comma + 1 : s + strlen(s);
        if (j < 0 || j >= nf) continue;
        struct dump *b = load(names[j]);
        cholmod_sparse *A = to_cholmod(b, &c);
        double t0 = cpu();
        cholmod_factor *L = cholmod_analyze(A, &c);
        if (!L || !cholmod_factorize(A, L, &c)) die("cholmod factor of the base");
        double tf = cpu() - t0;
        cholmod_free_sparse(&A, &c);
        for (int k = 1; k <= kmax && j + k < nf; k++) {
            struct dump *t = load(names[j + k]);
            if (t->n != b->n || t->w != b->w) die("the particle count changed between solves");
            double res, tc;
            long it = pcg(t, b, L, &c, &res, &tc);
            printf("reuse\t%d\t%d\t%ld\t%.4g\t%.3g\t%lld\t%.4g\t%.4g\t%.4g\n", j, k, it, 1e3 * tc, res, (long long)t->it,
                   1e3 * t->cpu_ic, 1e3 * t->cpu_cg, 1e3 * tf);
            fflush(stdout);
            unload(t);
        }
        cholmod_free_factor(&L, &c);
        unload(b);
    }
    cholmod_finish(&c);
    for (int j = 0; j < nf; j++) free(names[j]);
    free(names);
    return 0;
}
