/* sf-predict: steady Kolmogorov-flow profiles phi, J, mu, Theta, u and the
 * forcing amplitude Lambda from the scaling law alone (SPEC §5.2-§5.4). */
#include "predict.h"
#include "sf_frame.h"
#include "sf_io.h"
#include "sf_law.h"
#include "sf_parse.h"
#include "sf_table.h"
#include "sf_tool.h"

#include <errno.h>
#include <getopt.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "sf-predict"

static void usage(FILE *fp)
{
    fprintf(fp,
            "usage: " PROG " [options] [-o FILE]\n"
            "Predict steady profiles phi, J, mu, Theta, u and the forcing amplitude Lambda\n"
            "of a Kolmogorov flow from a scaling law (SPEC 5.2-5.4).\n"
            "  -l, --law paper|FILE     law constants (default paper; man sf-law.5)\n"
            "  -f, --forcing sin|sin3|FILE  forcing shape; FILE: two columns y u, periodic (default sin)\n"
            "  -L, --Ly LENGTH          box height [a] (default 100)\n"
            "  -p, --phi MEAN           mean volume fraction (default 0.55)\n"
            "  -w, --block-width D      block width [a] (default 1; Ly/D must be an integer)\n"
            "      --centring half|integer  block centres at (k+1/2)D (default) or kD\n"
            "  -d, --drag literal|bidisperse|FACTOR  drag factor: 1 (paper, 9/2 phi), 0.641\n"
            "                           (50:50 radii 1 and 1.4, SPEC 5.3) or a number (default literal)\n"
            "  -c, --closure paper|continuous|law  relation (2) switch rule (default law: the law file's)\n"
            "  -s, --solver fv|lorentzian  finite volume (default) or the paper's Lorentzian ansatz\n"
            "      --phi-lo X, --phi-hi X  bounds of the transform (default 0.47, 0.6104)\n"
            "  -t, --tolerance X        on the residual norm ||R||_2 (default 1e-9)\n"
            "      --mass-tolerance X   on |mean phi - MEAN| (default 1e-10)\n"
            "      --max-iter N         iterations per solve (default 500)\n"
            "      --no-continuation    do not continue in MEAN when a direct solve fails\n"
            "      --least-squares      accept a best fit when there is no solution (labelled)\n"
            "      --bands N            N samples of the law's parameters (covariance) -> _lo/_hi columns\n"
            "      --seed S             random seed for --bands (default 1)\n"
            "      --compare TABLE      RMS and max error against an sf-bin profile (y phi J mu Theta)\n"
            "      --derive-forcing TABLE  write the forcing y u that balances the profile phi(y)\n"
            "                           of TABLE (manufactured solutions), then exit\n"
            "  -o, --output FILE        output table (default stdout; .h5: HDF5)\n" SF_TOOL_COMMON_HELP);
}

struct opts {
    const char *law, *forcing, *compare, *derive, *output;
    double Ly, phibar, dy, drag, phi_lo, phi_hi, tol, mass_tol;
    const char *drag_name;
    int centring, closure, solver, max_iter, continuation, least_squares, bands;
    unsigned long seed;
};

/* a two-column periodic table y u */
static enum sf_err read_forcing(const char *path, double Ly, struct sf_flow *flow)
{
    FILE *fp = fopen(path, "r");
    if (!fp)
        return sf_err_set(SF_ERR_IO, "%s: %s", path, strerror(errno));
    size_t n = 0, cap = 0;
    double *y = NULL, *u = NULL;
    char *line = NULL;
    size_t lcap = 0;
    long lineno = 0;
    enum sf_err e = SF_OK;
    while (getline(&line, &lcap, fp) >= 0) {
        lineno++;
        char *p = line;
        while (*p == ' ' || *p == '\t')
            p++;
        if (*p == '#' || *p == '\n' || *p == '\0')
            continue;
        char *tok[3];
        int nt = 0;
        for (char *t = strtok(p, " \t\r\n"); t && nt < 3; t = strtok(NULL, " \t\r\n"))
            tok[nt++] = t;
        if (nt != 2) {
            e = sf_err_set(SF_ERR_FORMAT, "%s:%ld: expected two columns y u", path, lineno);
            break;
        }
        if (n == cap) {
            cap = cap ? 2 * cap : 64;
            double *ny = realloc(y, cap * sizeof *y), *nu = realloc(u, cap * sizeof *u);
            if (ny)
                y = ny;
            if (nu)
                u = nu;
            if (!ny || !nu) {
                e = sf_err_set(SF_ERR_NOMEM, "out of memory");
                break;
            }
        }
        if ((e = sf_parse_double(tok[0], -HUGE_VAL, HUGE_VAL, "y", &y[n])) ||
            (e = sf_parse_double(tok[1], -HUGE_VAL, HUGE_VAL, "u", &u[n]))) {
            sf_err_wrap(e, "%s:%ld", path, lineno);
            break;
        }
        n++;
    }
    free(line);
    fclose(fp);
    if (!e) {
        sf_flow_init(flow, SF_FLOW_TABLE, 1.0, Ly);
        e = sf_flow_set_table(flow, n, y, u, path);
    }
    free(y);
    free(u);
    return e;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* periodic linear interpolation of block values at y */
static double interp(const struct pr_model *m, const double *v, double y)
{
    double t = (y - m->y[0]) / m->dy;
    t = fmod(t, (double)m->n);
    if (t < 0)
        t += m->n;
    int i = (int)floor(t);
    double a = t - i;
    int i0 = i % m->n, i1 = (i + 1) % m->n;
    return (1 - a) * v[i0] + a * v[i1];
}

static enum sf_err parse_args(int argc, char **argv, struct opts *o)
{
    enum { O_CENTRING = 0x2000, O_PHILO, O_PHIHI, O_MASSTOL, O_MAXIT, O_NOCONT, O_LSQ, O_BANDS, O_SEED,
           O_COMPARE, O_DERIVE };
    static const struct option longs[] = {
        {"law", required_argument, 0, 'l'},         {"forcing", required_argument, 0, 'f'},
        {"Ly", required_argument, 0, 'L'},          {"phi", required_argument, 0, 'p'},
        {"block-width", required_argument, 0, 'w'}, {"centring", required_argument, 0, O_CENTRING},
        {"drag", required_argument, 0, 'd'},        {"closure", required_argument, 0, 'c'},
        {"solver", required_argument, 0, 's'},      {"phi-lo", required_argument, 0, O_PHILO},
        {"phi-hi", required_argument, 0, O_PHIHI},  {"tolerance", required_argument, 0, 't'},
        {"mass-tolerance", required_argument, 0, O_MASSTOL},
        {"max-iter", required_argument, 0, O_MAXIT}, {"no-continuation", no_argument, 0, O_NOCONT},
        {"least-squares", no_argument, 0, O_LSQ},   {"bands", required_argument, 0, O_BANDS},
        {"seed", required_argument, 0, O_SEED},     {"compare", required_argument, 0, O_COMPARE},
        {"derive-forcing", required_argument, 0, O_DERIVE},
        {"output", required_argument, 0, 'o'},      SF_TOOL_LONG_OPTIONS,
        {0, 0, 0, 0}};
    int bad = 0, c, fin;
    long lv;
    enum sf_err e;
#define NUM(call)                                                                                        \
    do {                                                                                                 \
        if ((e = (call))) {                                                                              \
            fprintf(stderr, PROG ": error: %s\n", sf_err_message());                                    \
            bad = 1;                                                                                     \
        }                                                                                                \
    } while (0)
    opterr = 0;
    while ((c = getopt_long(argc, argv, "l:f:L:p:w:d:c:s:t:o:" SF_TOOL_SHORT_OPTIONS, longs, NULL)) != -1) {
        if (sf_tool_common_option(c, &fin)) {
            if (fin) {
                if (c == SF_OPT_HELP)
                    usage(stdout);
                exit(sf_io_close_stdout() ? 1 : 0);
            }
            continue;
        }
        switch (c) {
        case 'l':
            o->law = optarg;
            if (strcmp(optarg, "paper"))
                NUM(sf_tool_check_choice_file("--law", optarg, "paper or a law file (man sf-law.5)"));
            break;
        case 'f':
            o->forcing = optarg;
            if (strcmp(optarg, "sin") && strcmp(optarg, "sin3"))
                NUM(sf_tool_check_choice_file("--forcing", optarg, "sin, sin3 or a file of two columns y u"));
            break;
        case 'L': NUM(sf_parse_positive(optarg, "--Ly", &o->Ly)); break;
        case 'p': NUM(sf_parse_double(optarg, 0.0, 1.0, "--phi", &o->phibar)); break;
        case 'w': NUM(sf_parse_positive(optarg, "--block-width", &o->dy)); break;
        case O_CENTRING:
            if (!strcmp(optarg, "half")) o->centring = PR_CENTRE_HALF;
            else if (!strcmp(optarg, "integer")) o->centring = PR_CENTRE_INTEGER;
            else { fprintf(stderr, PROG ": error: --centring: expected half or integer, got '%s'\n", optarg); bad = 1; }
            break;
        case 'd':
            o->drag_name = optarg;
            if (!strcmp(optarg, "literal")) o->drag = 1.0;
            else if (!strcmp(optarg, "bidisperse")) o->drag = 1.2 / 1.872; /* <a> a^2/<a^3>, radii 1, 1.4 */
            else NUM(sf_parse_positive(optarg, "--drag", &o->drag));
            break;
        case 'c':
            if (!strcmp(optarg, "paper")) o->closure = 0;
            else if (!strcmp(optarg, "continuous")) o->closure = 1;
            else if (!strcmp(optarg, "law")) o->closure = -1;
            else { fprintf(stderr, PROG ": error: --closure: expected paper, continuous or law, got '%s'\n", optarg); bad = 1; }
            break;
        case 's':
            if (!strcmp(optarg, "fv")) o->solver = 0;
            else if (!strcmp(optarg, "lorentzian")) o->solver = 1;
            else { fprintf(stderr, PROG ": error: --solver: expected fv or lorentzian, got '%s'\n", optarg); bad = 1; }
            break;
        case O_PHILO: NUM(sf_parse_double(optarg, 0.0, 1.0, "--phi-lo", &o->phi_lo)); break;
        case O_PHIHI: NUM(sf_parse_double(optarg, 0.0, 1.0, "--phi-hi", &o->phi_hi)); break;
        case 't': NUM(sf_parse_positive(optarg, "--tolerance", &o->tol)); break;
        case O_MASSTOL: NUM(sf_parse_positive(optarg, "--mass-tolerance", &o->mass_tol)); break;
        case O_MAXIT: NUM(sf_parse_long(optarg, 1, 1000000, "--max-iter", &lv)); o->max_iter = (int)lv; break;
        case O_NOCONT: o->continuation = 0; break;
        case O_LSQ: o->least_squares = 1; break;
        case O_BANDS: NUM(sf_parse_long(optarg, 2, 100000, "--bands", &lv)); o->bands = (int)lv; break;
        case O_SEED: NUM(sf_parse_long(optarg, 0, 4294967295L, "--seed", &lv)); o->seed = (unsigned long)lv; break;
        case O_COMPARE: o->compare = optarg; break;
        case O_DERIVE: o->derive = optarg; break;
        case 'o': o->output = optarg; break;
        default:
            sf_tool_option_error(c, argv, longs);
            bad = 1;
            break;
        }
    }
#undef NUM
    if (optind < argc) {
        fprintf(stderr, PROG ": error: %s: unexpected operand\n", argv[optind]);
        bad = 1;
    }
    if (!(o->phi_lo < o->phi_hi)) {
        fprintf(stderr, PROG ": error: --phi-lo: %g must be below --phi-hi %g\n", o->phi_lo, o->phi_hi);
        bad = 1;
    } else if (!o->derive && !(o->phibar > o->phi_lo && o->phibar < o->phi_hi)) {
        fprintf(stderr, PROG ": error: --phi: %g is not inside (--phi-lo, --phi-hi) = (%g, %g)\n", o->phibar,
                o->phi_lo, o->phi_hi);
        bad = 1;
    }
    return bad ? SF_ERR_USAGE : SF_OK;
}

static enum sf_err solve_one(struct pr_model *m, const struct opts *o, const struct pr_options *po,
                             const struct pr_result *start, struct pr_result *r, char *path, size_t cap,
                             int *n_peaks)
{
    if (o->solver == 1)
        return pr_solve_lorentzian(m, po, r, n_peaks);
    return pr_solve_fv(m, po, start, r, path, cap);
}

/* --bands: sample the law's parameters with their covariance */
struct bands {
    int n_ok, n_fail;
    double *lo, *hi; /* 5 quantities x n blocks, plus Lambda */
    double Lambda_lo, Lambda_hi;
};

static enum sf_err run_bands(const struct opts *o, const struct sf_law *law, const struct sf_flow *flow,
                             const struct pr_options *po, const struct pr_result *nominal, int n,
                             struct bands *b)
{
    int idx[SF_LAW_N_PARAMS], np = 0;
    int have_cov = 0;
    for (int i = 0; i < SF_LAW_N_PARAMS; i++)
        for (int j = 0; j < SF_LAW_N_PARAMS; j++)
            if (law->covariance[i][j] != 0)
                have_cov = 1;
    for (int i = 0; i < SF_LAW_N_PARAMS; i++)
        if ((have_cov ? law->covariance[i][i] : law->sigma[i] * law->sigma[i]) > 0)
            idx[np++] = i;
    memset(b, 0, sizeof *b);
    if (np == 0)
        return sf_err_set(SF_ERR_USAGE, "--bands: the law has no uncertainties (all sigma 0)");
    gsl_matrix *C = gsl_matrix_alloc(np, np);
    for (int a = 0; a < np; a++)
        for (int c = 0; c < np; c++)
            gsl_matrix_set(C, a, c,
                           have_cov ? law->covariance[idx[a]][idx[c]]
                                    : (a == c ? law->sigma[idx[a]] * law->sigma[idx[a]] : 0));
    if (gsl_linalg_cholesky_decomp1(C)) {
        gsl_matrix_free(C);
        return sf_err_set(SF_ERR_USAGE, "--bands: the law's covariance matrix is not positive definite");
    }
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, o->seed);
    int N = o->bands, nq = 5;
    double *samples = malloc(sizeof(double) * ((size_t)N * (nq * n + 1)));
    b->lo = calloc((size_t)nq * n + 1, sizeof *b->lo);
    b->hi = calloc((size_t)nq * n + 1, sizeof *b->hi);
    struct pr_result r;
    if (!samples || !b->lo || !b->hi || pr_result_alloc(&r, n)) {
        free(samples);
        gsl_matrix_free(C);
        gsl_rng_free(rng);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    char path[256];
    double t_bands = sf_tool_now();
    for (int s = 0; s < N && !sf_tool_interrupted(); s++) {
        double xi[SF_LAW_N_PARAMS];
        for (int a = 0; a < np; a++)
            xi[a] = gsl_ran_gaussian(rng, 1.0);
        struct sf_law sl;
        sf_law_init(&sl);
        memcpy(sl.value, law->value, sizeof sl.value);
        sl.continuous = law->continuous;
        for (int a = 0; a < np; a++) {
            double d = 0;
            for (int c = 0; c <= a; c++)
                d += gsl_matrix_get(C, a, c) * xi[c];
            sl.value[idx[a]] += d;
        }
        struct sf_closure cl;
        struct pr_model m;
        int peaks = 0, ok = 0;
        if (sf_closure_init(&cl, &sl, o->closure) == SF_OK &&
            pr_model_init(&m, &cl, flow, o->Ly, o->dy, o->centring, o->drag, o->phibar, o->phi_lo, o->phi_hi) ==
                SF_OK) {
            if (solve_one(&m, o, po, nominal, &r, path, sizeof path, &peaks) == SF_OK &&
                (r.converged || o->least_squares))
                ok = 1;
            pr_model_free(&m);
        }
        if (!ok) {
            b->n_fail++;
            continue;
        }
        double *row = samples + (size_t)b->n_ok * (nq * n + 1);
        for (int k = 0; k < n; k++) {
            row[k] = r.phi[k];
            row[n + k] = r.J[k];
            row[2 * n + k] = r.mu[k];
            row[3 * n + k] = r.Theta[k];
            row[4 * n + k] = r.u[k];
        }
        row[nq * n] = r.Lambda;
        b->n_ok++;
        if (sf_tool_progress_due()) {
            char eta[32];
            double el = sf_tool_now() - t_bands;
            sf_tool_progress("bands: %d/%d samples (%d failed), %s", s + 1, N, b->n_fail,
                             sf_tool_eta(el / (s + 1) * (N - s - 1), eta));
        }
    }
    if (b->n_ok >= 2) {
        double *col = malloc((size_t)b->n_ok * sizeof *col);
        for (int q = 0; q <= nq * n && col; q++) {
            for (int s = 0; s < b->n_ok; s++)
                col[s] = samples[(size_t)s * (nq * n + 1) + q];
            qsort(col, (size_t)b->n_ok, sizeof *col, cmp_double);
            b->lo[q] = gsl_stats_quantile_from_sorted_data(col, 1, (size_t)b->n_ok, 0.15865525393145707);
            b->hi[q] = gsl_stats_quantile_from_sorted_data(col, 1, (size_t)b->n_ok, 0.84134474606854293);
        }
        free(col);
        b->Lambda_lo = b->lo[nq * n];
        b->Lambda_hi = b->hi[nq * n];
    } else {
        for (int q = 0; q <= nq * n; q++)
            b->lo[q] = b->hi[q] = NAN; /* written as "-" (undefined) */
        b->Lambda_lo = b->Lambda_hi = NAN;
    }
    free(samples);
    pr_result_free(&r);
    gsl_matrix_free(C);
    gsl_rng_free(rng);
    return SF_OK;
}

static void meta_num(FILE *fp, const char *key, double v)
{
    char buf[64];
    if (isfinite(v))
        snprintf(buf, sizeof buf, "%.17g", v);
    else
        snprintf(buf, sizeof buf, "nan");
    sf_table_write_meta(fp, key, buf);
}

static char *history_line(void)
{
    struct sf_frame f;
    sf_frame_init(&f);
    sf_frame_history_command(&f, sf_tool_argc(), sf_tool_argv());
    char *h = f.history ? strdup(f.history) : NULL;
    sf_frame_free(&f);
    return h;
}

static int derive_forcing(const struct opts *o, const struct sf_closure *cl, const struct sf_flow *flow)
{
    struct sf_table t;
    memset(&t, 0, sizeof t);
    enum sf_err e = sf_table_read(o->derive, &t);
    if (e)
        return sf_log_fail(sf_err_wrap(e, "--derive-forcing"));
    int cy = sf_table_column(&t, "y"), cp = sf_table_column(&t, "phi");
    struct pr_model m;
    if (cy < 0 || cp < 0) {
        sf_table_free(&t);
        return sf_log_fail(sf_err_set(SF_ERR_FORMAT, "%s: needs columns y and phi", o->derive));
    }
    if ((e = pr_model_init(&m, cl, flow, o->Ly, o->dy, o->centring, o->drag, 0.5, o->phi_lo, o->phi_hi))) {
        sf_table_free(&t);
        return sf_log_fail(e);
    }
    if (t.n_rows != (size_t)m.n) {
        sf_table_free(&t);
        pr_model_free(&m);
        return sf_log_fail(sf_err_set(SF_ERR_FORMAT, "%s: %zu rows, expected one per block (%d)", o->derive,
                                      t.n_rows, m.n));
    }
    double *phi = malloc(m.n * sizeof *phi), *Lf = malloc(m.n * sizeof *Lf);
    int bad = 0;
    for (int k = 0; k < m.n; k++) {
        phi[k] = sf_table_get(&t, k, cp);
        if (!(fabs(sf_table_get(&t, k, cy) - m.y[k]) < 1e-9 * m.Ly) || !(phi[k] > 0 && phi[k] < 1))
            bad = 1;
    }
    if (bad) {
        free(phi);
        free(Lf);
        sf_table_free(&t);
        pr_model_free(&m);
        return sf_log_fail(sf_err_set(SF_ERR_FORMAT, "%s: rows must be the block centres in order with 0 < phi < 1",
                                      o->derive));
    }
    pr_balancing_forcing(&m, phi, Lf);
    struct sf_outfile out;
    if (sf_table_path_is_h5(o->output))
        e = sf_err_set(SF_ERR_USAGE, "--derive-forcing: writes a two-column text file (y u), not HDF5: '%s'", o->output);
    if (e || (e = sf_outfile_open(&out, o->output)))
        return sf_log_fail(e);
    char *h = history_line();
    fprintf(out.fp, "# forcing that balances the phi(y) of %s (Lambda = 1)\n", o->derive);
    if (h)
        fprintf(out.fp, "# history %s\n", h);
    free(h);
    for (int k = 0; k < m.n; k++)
        fprintf(out.fp, "%.17g\t%.17g\n", m.y[k], Lf[k]);
    free(phi);
    free(Lf);
    sf_table_free(&t);
    pr_model_free(&m);
    if ((e = sf_outfile_commit(&out)))
        return sf_log_fail(e);
    return 0;
}

int main(int argc, char **argv)
{
    sf_tool_init(PROG, argc, argv);
    gsl_set_error_handler_off();
    struct opts o = {.law = "paper", .forcing = "sin", .Ly = 100, .phibar = 0.55, .dy = 1, .drag = 1,
                     .drag_name = "literal", .phi_lo = 0.47, .phi_hi = 0.6104, .tol = 1e-9,
                     .mass_tol = 1e-10, .closure = -1, .max_iter = 500, .continuation = 1, .seed = 1};
    if (parse_args(argc, argv, &o)) {
        fprintf(stderr, "usage: " PROG " [options] (see --help)\n");
        return 2;
    }
    sf_tool_catch_signals();
    struct sf_law law;
    sf_law_init(&law);
    enum sf_err e;
    if (!strcmp(o.law, "paper"))
        sf_law_paper(&law);
    else if ((e = sf_law_read(o.law, &law)))
        return sf_log_fail(sf_err_wrap(e, "--law"));
    struct sf_closure cl;
    if ((e = sf_closure_init(&cl, &law, o.closure)))
        return sf_log_fail(sf_err_wrap(e, "--law %s", o.law));
    struct sf_flow flow;
    if (!strcmp(o.forcing, "sin"))
        sf_flow_init(&flow, SF_FLOW_KOLMOGOROV, 1.0, o.Ly);
    else if (!strcmp(o.forcing, "sin3"))
        sf_flow_init(&flow, SF_FLOW_SIN3, 1.0, o.Ly);
    else if ((e = read_forcing(o.forcing, o.Ly, &flow)))
        return sf_log_fail(sf_err_wrap(e, "--forcing"));

    if (o.derive) {
        int rc = derive_forcing(&o, &cl, &flow);
        sf_flow_free(&flow);
        sf_law_free(&law);
        return rc;
    }

    struct pr_model m;
    if ((e = pr_model_init(&m, &cl, &flow, o.Ly, o.dy, o.centring, o.drag, o.phibar, o.phi_lo, o.phi_hi)))
        return sf_log_fail(e);
    int n = m.n;
    struct pr_options po = {.tol = o.tol, .mass_tol = o.mass_tol, .max_iter = o.max_iter,
                            .continuation = o.continuation};
    struct pr_result r;
    if ((e = pr_result_alloc(&r, n)))
        return sf_log_fail(e);
    char path[512];
    int n_peaks = 0;
    path[0] = '\0';
    if ((e = solve_one(&m, &o, &po, NULL, &r, path, sizeof path, &n_peaks)))
        return sf_log_fail(e);
    int n_gap = 0, n_low = 0, n_clamped = 0, n_zero = 0;
    for (int k = 0; k < n; k++) {
        n_gap += (r.flags[k] & SF_CLOSURE_FLAG_GAP) != 0;
        n_low += (r.flags[k] & SF_CLOSURE_FLAG_LOW) != 0;
        n_clamped += (r.flags[k] & SF_CLOSURE_FLAG_CLAMPED) != 0;
        n_zero += m.s[k] == 0;
    }
    sf_log_verbose("solver: %s; Lambda %.10g, ||R|| %.3g, max |R_k| %.3g, mass error %.3g, %d iterations",
                   path[0] ? path : (o.solver ? "lorentzian" : "fv"), r.Lambda, r.rnorm, r.rmax, r.mass_error,
                   r.iterations);
    if (!r.converged && !o.least_squares) {
        sf_log_error("no solution within tolerance for %s at phi = %g, Ly = %g: ||R|| = %.3g (tolerance %g), "
                     "mass error %.3g, mean phi %.6g; --least-squares gives the best fit",
                     o.forcing, o.phibar, o.Ly, r.rnorm, o.tol, r.mass_error, o.phibar + r.mass_error);
        return 1;
    }
    if (!r.converged)
        sf_log_warn("best fit only (no solution within tolerance): ||R|| = %.3g, mass error %.3g", r.rnorm,
                    r.mass_error);
    if (n_gap)
        sf_log_info("%d blocks in the branch gap (J pinned at J_switch)", n_gap);
    if (n_low)
        sf_log_info("%d blocks below the mu maximum (phi < %.6g): non-monotone side", n_low, cl.phi_mu_max);
    if (n_clamped)
        sf_log_warn("%d blocks outside the admissible set (clamped)", n_clamped);

    struct bands bd;
    memset(&bd, 0, sizeof bd);
    if (o.bands) {
        if ((e = run_bands(&o, &law, &flow, &po, &r, n, &bd)))
            return sf_log_fail(e);
        if (bd.n_ok < 2)
            sf_log_warn("--bands: only %d of %d samples solved; bands undefined", bd.n_ok, o.bands);
    }

    /* --compare */
    static const char *cq[] = {"phi", "J", "mu", "Theta"};
    double crms[4] = {0}, cmax[4] = {0};
    long cn[4] = {0};
    double clog_rms = 0, clog_max = 0;
    long clog_n = 0;
    if (o.compare) {
        struct sf_table t;
        memset(&t, 0, sizeof t);
        if ((e = sf_table_read(o.compare, &t)))
            return sf_log_fail(sf_err_wrap(e, "--compare"));
        int cy = sf_table_column(&t, "y");
        if (cy < 0)
            return sf_log_fail(sf_err_set(SF_ERR_FORMAT, "--compare: %s: no column 'y'", o.compare));
        const double *pv[4] = {r.phi, r.J, r.mu, r.Theta};
        for (int q = 0; q < 4; q++) {
            int col = sf_table_column(&t, cq[q]);
            if (col < 0)
                continue;
            for (size_t i = 0; i < t.n_rows; i++) {
                double ys = sf_table_get(&t, i, cy), vs = sf_table_get(&t, i, col);
                if (!isfinite(ys) || !isfinite(vs))
                    continue;
                double vp = interp(&m, pv[q], ys), d = vs - vp;
                crms[q] += d * d;
                cmax[q] = fmax(cmax[q], fabs(d));
                cn[q]++;
                if (q == 1 && vs > 0) {
                    double dl = log10(vs) - log10(vp);
                    clog_rms += dl * dl;
                    clog_max = fmax(clog_max, fabs(dl));
                    clog_n++;
                }
            }
        }
        for (int q = 0; q < 4; q++) {
            crms[q] = cn[q] ? sqrt(crms[q] / cn[q]) : NAN;
            if (!cn[q])
                cmax[q] = NAN;
            if (cn[q])
                sf_log_info("compare %s: rms %.4g max %.4g (%ld rows)", cq[q], crms[q], cmax[q], cn[q]);
            else
                sf_log_warn("compare %s: no defined values in %s", cq[q], o.compare);
        }
        clog_rms = clog_n ? sqrt(clog_rms / clog_n) : NAN;
        if (clog_n)
            sf_log_info("compare log10 J: rms %.4g max %.4g", clog_rms, clog_max);
        sf_table_free(&t);
    }

    /* never NaN */
    for (int k = 0; k < n; k++)
        if (!isfinite(r.phi[k]) || !isfinite(r.J[k]) || !isfinite(r.mu[k]) || !isfinite(r.Theta[k]) ||
            !isfinite(r.u[k]) || !isfinite(r.Lambda))
            return sf_log_fail(sf_err_set(SF_ERR_NUMERIC, "non-finite value in the prediction at y = %g", m.y[k]));

    struct sf_table_out out;
    if ((e = sf_table_out_open(&out, o.output, "prediction")))
        return sf_log_fail(e);
    FILE *fp = out.fp;
    char buf[1024];
    sf_table_write_magic(fp);
    sf_table_write_meta(fp, "tool", PROG);
    char *h = history_line();
    if (h)
        sf_table_write_meta(fp, "history", h);
    free(h);
    sf_table_write_meta(fp, "status", r.converged ? "converged" : "best-fit (least squares; NOT a solution)");
    sf_table_write_meta(fp, "law", o.law);
    for (int i = 0; i < SF_LAW_N_PARAMS; i++) {
        snprintf(buf, sizeof buf, "law_%s", sf_law_param_name(i));
        meta_num(fp, buf, law.value[i]);
    }
    sf_table_write_meta(fp, "closure", cl.continuous ? "continuous (max of both branches)"
                                                     : "paper (switch at J_switch; gap pinned)");
    meta_num(fp, "gap_lo", cl.gap_lo);
    meta_num(fp, "gap_hi", cl.gap_hi);
    meta_num(fp, "phi_mu_max", cl.phi_mu_max);
    sf_table_write_meta(fp, "solver", o.solver ? "lorentzian (periodic Lorentzian ansatz)"
                                               : "fv (finite volume, Levenberg-Marquardt, logistic bounds)");
    if (o.solver)
        meta_num(fp, "lorentzian_peaks", n_peaks);
    else
        sf_table_write_meta(fp, "solve_path", path);
    sf_table_write_meta(fp, "forcing", o.forcing);
    meta_num(fp, "Ly", o.Ly);
    meta_num(fp, "phi_mean", o.phibar);
    meta_num(fp, "block_width", o.dy);
    meta_num(fp, "n_blocks", n);
    sf_table_write_meta(fp, "centring", o.centring == PR_CENTRE_HALF ? "half ((k+1/2) width)" : "integer (k width)");
    snprintf(buf, sizeof buf, "%s (%.17g x 9/2 phi)", o.drag_name, o.drag);
    sf_table_write_meta(fp, "drag", buf);
    sf_table_write_meta(fp, "velocity", "midpoint cumulative from y = 0");
    meta_num(fp, "phi_lo", o.phi_lo);
    meta_num(fp, "phi_hi", o.phi_hi);
    meta_num(fp, "tolerance", o.tol);
    meta_num(fp, "mass_tolerance", o.mass_tol);
    meta_num(fp, "max_iter", o.max_iter);
    sf_table_write_meta(fp, "continuation", o.continuation ? "on" : "off");
    sf_table_write_meta(fp, "least_squares", o.least_squares ? "on" : "off");
    meta_num(fp, "Lambda", r.Lambda);
    meta_num(fp, "residual_norm", r.rnorm);
    meta_num(fp, "residual_max", r.rmax);
    meta_num(fp, "mass_error", r.mass_error);
    meta_num(fp, "iterations", r.iterations);
    meta_num(fp, "n_gap_blocks", n_gap);
    meta_num(fp, "n_low_blocks", n_low);
    meta_num(fp, "n_clamped_blocks", n_clamped);
    meta_num(fp, "n_zero_sign_blocks", n_zero);
    sf_table_write_meta(fp, "flags", "1 = gap (J pinned), 2 = below the mu maximum, 4 = clamped");
    sf_table_write_meta(fp, "u_unit", "u eta/(a P); u_inf = Lambda f(y)");
    if (o.bands) {
        meta_num(fp, "bands", o.bands);
        meta_num(fp, "bands_seed", (double)o.seed);
        meta_num(fp, "bands_solved", bd.n_ok);
        meta_num(fp, "bands_failed", bd.n_fail);
        sf_table_write_meta(fp, "bands_quantiles", "0.1587 0.8413 (one sigma)");
        meta_num(fp, "Lambda_lo", bd.Lambda_lo);
        meta_num(fp, "Lambda_hi", bd.Lambda_hi);
    }
    if (o.compare) {
        sf_table_write_meta(fp, "compare", o.compare);
        for (int q = 0; q < 4; q++) {
            if (cn[q])
                snprintf(buf, sizeof buf, "rms %.17g max %.17g n %ld", crms[q], cmax[q], cn[q]);
            else
                snprintf(buf, sizeof buf, "- (no data)");
            char key[32];
            snprintf(key, sizeof key, "compare_%s", cq[q]);
            sf_table_write_meta(fp, key, buf);
        }
        if (clog_n) {
            snprintf(buf, sizeof buf, "rms %.17g max %.17g n %ld", clog_rms, clog_max, clog_n);
            sf_table_write_meta(fp, "compare_log10_J", buf);
        }
    }
    const char *names[32] = {"y", "phi", "J", "mu", "Theta", "u", "u_inf", "sign", "branch", "flags"};
    const char *units[32] = {"a", "-", "-", "-", "-", "aP/eta", "aP/eta", "-", "-", "-"};
    int nc = 10;
    static const char *bq[] = {"phi", "J", "mu", "Theta", "u"};
    static char bnames[10][16];
    if (o.bands)
        for (int q = 0; q < 5; q++) {
            snprintf(bnames[2 * q], sizeof bnames[0], "%s_lo", bq[q]);
            snprintf(bnames[2 * q + 1], sizeof bnames[0], "%s_hi", bq[q]);
            names[nc] = bnames[2 * q];
            names[nc + 1] = bnames[2 * q + 1];
            units[nc] = units[nc + 1] = q == 4 ? "aP/eta" : "-";
            nc += 2;
        }
    sf_table_write_columns(fp, (size_t)nc, names, units);
    for (int k = 0; k < n; k++) {
        double row[32] = {m.y[k], r.phi[k], r.J[k], r.mu[k], r.Theta[k], r.u[k], r.uinf[k], m.s[k],
                          r.branch[k], r.flags[k]};
        if (o.bands)
            for (int q = 0; q < 5; q++) {
                row[10 + 2 * q] = bd.lo[q * n + k];
                row[11 + 2 * q] = bd.hi[q * n + k];
            }
        sf_table_write_row(fp, (size_t)nc, row);
    }
    if ((e = sf_table_out_commit(&out)))
        return sf_log_fail(e);
    free(bd.lo);
    free(bd.hi);
    pr_result_free(&r);
    pr_model_free(&m);
    sf_flow_free(&flow);
    sf_law_free(&law);
    return sf_io_close_stdout() ? 1 : 0;
}
