/* sf-predict: steady profiles phi, J, mu, Theta, u and the forcing amplitude
 * Lambda of a periodic forcing from a scaling law alone. */
#include "predict.h"
#include "sf_compare.h"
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
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define PROG "sf-predict"

/* the forcing names of the registered flows, "sin, sin3" (sep ", ") or "sin|sin3" */
static const char *forcing_names(char *buf, size_t size, const char *sep)
{
    size_t len = 0;
    buf[0] = '\0';
    for (size_t i = 0; i < sf_flow_count() && len < size; i++) {
        const char *name = sf_flow_get(i)->forcing;
        if (!name) continue;
        int w = snprintf(buf + len, size - len, "%s%s", len ? sep : "", name);
        if (w > 0) len += (size_t)w;
    }
    return buf;
}

static void usage(FILE *fp)
{
    char names[128];
    fprintf(fp,
            "usage: " PROG " [options] [-o FILE]\n"
            "Predict steady profiles phi, J, mu, Theta, u and the forcing amplitude Lambda\n"
            "of a periodic forcing from a scaling law and the momentum balance.\n"
            "  -l, --law paper|FILE     law constants (default paper; man sf-law.5)\n"
            "  -f, --forcing %s|N:A[:P],...|FILE  forcing shape: sin(2 pi y/Ly), sin^3,\n"
            "                           harmonics sum A sin(2 pi N y/Ly + P degrees), or a\n"
            "                           periodic two-column table y u (default sin)\n"
            "  -L, --Ly LENGTH          box height [a] (default 100)\n"
            "  -p, --phi MEAN           mean volume fraction (default 0.55)\n"
            "  -w, --block-width D      block width [a] (default 1; Ly/D must be an integer)\n"
            "      --formulation flow|paper  flow: the momentum balance sets the stress and its\n"
            "                           zeros (default); paper: the paper's discrete problem\n"
            "      --domain full|quarter  flow: the whole period (default) or [0, Ly/4] with the\n"
            "                           mirror conditions of an odd, quarter-even forcing\n"
            "      --centring half|integer  paper: block centres at (k+1/2)D (default) or kD\n"
            "  -d, --drag literal|bidisperse|FACTOR  drag factor: 1 (9/2 phi, the paper's text),\n"
            "                           0.641 (radii 1 and 1.4 in equal numbers, each with its own\n"
            "                           drag, as sf-run by default) or a number (default bidisperse)\n"
            "  -c, --closure paper|continuous|law  relation (2) switch rule (default law: the law file's)\n"
            "      --closure-form relations|homogeneous  flow: the local state phi -> (J, mu, Theta) from\n"
            "                           relations (1)-(3) (default) or from the law file's homogeneous\n"
            "                           laws phi(J), mu(J), Theta(J) (sf-fit --fit hom)\n"
            "  -s, --solver fv|lorentzian  paper: finite volume (default) or the Lorentzian ansatz\n"
            "      --phi-lo X, --phi-hi X  the monotone branch of mu(phi) (flow: found from the law;\n"
            "                           paper: the transform's bounds, default 0.47, 0.6104)\n"
            "  -t, --tolerance X        on the residual norm ||R||_2 (default 1e-9)\n"
            "      --mass-tolerance X   paper: on |mean phi - MEAN| (default 1e-10)\n"
            "      --max-iter N         iterations per solve (default 500)\n"
            "      --starts N           flow: first guesses tried for other solutions (default 3)\n"
            "      --no-continuation    do not continue in MEAN (or the forcing's shape) when a direct solve fails\n"
            "      --least-squares      accept a best fit when there is no solution (labelled)\n"
            "      --all-solutions FILE flow: every distinct solution found, as a table\n"
            "      --conditioning       flow: always report the Jacobian's singular values (default:\n"
            "                           when it has at most 401 unknowns)\n"
            "      --bands N            N samples of the law's parameters (covariance) -> _lo/_hi columns\n"
            "      --seed S             random seed for --bands (default 1)\n"
            "      --band-level P       central probability of the bands (default 0.6827: one sigma)\n"
            "      --model-error LIST   the law's discrepancy, one sigma, added to the bands in\n"
            "                           quadrature: phi=X (absolute), J=Y, mu=Z (in ln J, ln mu)\n"
            "      --compare TABLE      errors against an sf-bin profile, on its blocks; Ly, MEAN, the\n"
            "                           forcing, the drag and the block width come from its header\n"
            "      --comparison FILE    with --compare: the block-by-block comparison as a table\n"
            "      --derive-forcing TABLE  paper: write the forcing y u that balances the profile\n"
            "                           phi(y) of TABLE (manufactured solutions), then exit\n"
            "  -o, --output FILE        output table (default stdout; .h5: HDF5)\n" SF_TOOL_COMMON_HELP,
            forcing_names(names, sizeof names, "|"));
}

/* ---- small shared pieces ------------------------------------------------------ */

enum sf_err pr_out_alloc(struct pr_out *o, int n, int bands)
{
    memset(o, 0, sizeof *o);
    o->n = n;
    o->y = calloc((size_t)(9 + (bands ? 10 : 0)) * n, sizeof *o->y);
    o->branch = calloc(2 * (size_t)n, sizeof *o->branch);
    if (!o->y || !o->branch) {
        free(o->y), free(o->branch);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    double *p = o->y + n;
    double **f[] = {&o->phi, &o->J, &o->mu, &o->Theta, &o->u, &o->uinf, &o->sign, &o->tau};
    for (int i = 0; i < 8; i++, p += n) *f[i] = p;
    o->have_bands = bands;
    if (bands)
        for (int q = 0; q < 5; q++) {
            o->lo[q] = p, p += n;
            o->hi[q] = p, p += n;
        }
    o->flags = o->branch + n;
    return SF_OK;
}

void pr_out_free(struct pr_out *o)
{
    free(o->band_u);
    free(o->y);
    free(o->branch);
    memset(o, 0, sizeof *o);
}

struct law_sampler {
    struct sf_law law;
    int idx[SF_LAW_N_PARAMS], np;
    gsl_matrix *C;
    gsl_rng *rng;
};

enum sf_err law_sampler_create(struct law_sampler **out, const struct sf_law *law, unsigned long seed)
{
    struct law_sampler *ls = calloc(1, sizeof *ls);
    if (!ls) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    ls->law = *law;
    int have_cov = 0;
    for (int i = 0; i < SF_LAW_N_PARAMS; i++)
        for (int j = 0; j < SF_LAW_N_PARAMS; j++)
            if (law->covariance[i][j] != 0) have_cov = 1;
    for (int i = 0; i < SF_LAW_N_PARAMS; i++)
        if ((have_cov ? law->covariance[i][i] : law->sigma[i] * law->sigma[i]) > 0) ls->idx[ls->np++] = i;
    if (ls->np == 0) {
        free(ls);
        return sf_err_set(SF_ERR_USAGE, "--bands: the law has no uncertainties (all sigma 0)");
    }
    ls->C = gsl_matrix_alloc(ls->np, ls->np);
    ls->rng = gsl_rng_alloc(gsl_rng_mt19937);
    if (!ls->C || !ls->rng) {
        law_sampler_free(ls);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    for (int a = 0; a < ls->np; a++)
        for (int c = 0; c < ls->np; c++)
            gsl_matrix_set(ls->C, a, c,
                           have_cov ? law->covariance[ls->idx[a]][ls->idx[c]]
                                    : (a == c ? law->sigma[ls->idx[a]] * law->sigma[ls->idx[a]] : 0));
    if (gsl_linalg_cholesky_decomp1(ls->C)) {
        law_sampler_free(ls);
        return sf_err_set(SF_ERR_USAGE, "--bands: the law's covariance matrix is not positive definite");
    }
    gsl_rng_set(ls->rng, seed);
    *out = ls;
    return SF_OK;
}

void law_sampler_next(struct law_sampler *ls, struct sf_law *out)
{
    double xi[SF_LAW_N_PARAMS];
    for (int a = 0; a < ls->np; a++) xi[a] = gsl_ran_gaussian(ls->rng, 1.0);
    sf_law_init(out);
    memcpy(out->value, ls->law.value, sizeof out->value);
    out->continuous = ls->law.continuous;
    for (int a = 0; a < ls->np; a++) {
        double d = 0;
        for (int c = 0; c <= a; c++) d += gsl_matrix_get(ls->C, a, c) * xi[c];
        out->value[ls->idx[a]] += d;
    }
}

void law_sampler_free(struct law_sampler *ls)
{
    if (!ls) return;
    gsl_matrix_free(ls->C);
    gsl_rng_free(ls->rng);
    free(ls);
}

/* --model-error phi=X,J=Y,mu=Z: one sigma of the law's discrepancy, absolute
 * in phi, in ln J and ln mu (each optional; >= 0) */
static enum sf_err parse_model_error(const char *arg, double out[3])
{
    static const char *names[3] = {"phi", "J", "mu"};
    char buf[256];
    if (strlen(arg) >= sizeof buf) {
        return sf_err_set(SF_ERR_USAGE, "--model-error: '%s' is too long", arg);
    }
    strcpy(buf, arg);
    out[0] = out[1] = out[2] = 0;
    for (char *save = NULL, *t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
        char *eq = strchr(t, '=');
        int k = -1;
        if (eq) {
            *eq = '\0';
            for (int i = 0; i < 3; i++)
                if (!strcmp(t, names[i])) k = i;
        }
        if (k < 0) {
            return sf_err_set(SF_ERR_USAGE, "--model-error: expected phi=X, J=Y or mu=Z (comma-separated), got '%s'", t);
        }
        enum sf_err e = sf_parse_double(eq + 1, 0, 10, "--model-error", &out[k]);
        if (e) return e;
    }
    return SF_OK;
}

/* the model error added to the bands in quadrature: absolute in phi, in
 * the logarithm for J and mu (sf_compare_widen_band) */
static void widen_bands(struct pr_out *r, const double err[3], double zq)
{
    double *nom[3] = {r->phi, r->J, r->mu};
    for (int q = 0; q < 3; q++)
        for (int k = 0; k < r->n; k++) sf_compare_widen_band(nom[q][k], zq * err[q], q > 0, &r->lo[q][k], &r->hi[q][k]);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

void band_quantiles(const double *samples, int n_ok, int w, double level, double *lo, double *hi)
{
    double *col = n_ok >= 2 ? malloc((size_t)n_ok * sizeof *col) : NULL;
    for (int q = 0; q < w; q++) {
        if (!col) {
            lo[q] = hi[q] = NAN; /* written as undefined */
            continue;
        }
        for (int s = 0; s < n_ok; s++) col[s] = samples[(size_t)s * w + q];
        qsort(col, (size_t)n_ok, sizeof *col, cmp_double);
        lo[q] = gsl_stats_quantile_from_sorted_data(col, 1, (size_t)n_ok, 0.5 * (1 - level));
        hi[q] = gsl_stats_quantile_from_sorted_data(col, 1, (size_t)n_ok, 0.5 * (1 + level));
    }
    free(col);
}

void bands_store(const struct opts *o, const double *samples, int n_ok, int n_fail, int nq, int n, double *buf,
                 struct pr_out *out, struct sf_table *meta)
{
    double *lo = buf, *hi = buf + nq * n + 1;
    if (n_ok < 2) sf_log_warn("--bands: only %d of %d samples solved; bands undefined", n_ok, o->bands);
    band_quantiles(samples, n_ok, nq * n + 1, o->band_level, lo, hi);
    for (int q = 0; q < nq; q++)
        for (int k = 0; k < n; k++) {
            out->lo[q][k] = lo[q * n + k];
            out->hi[q][k] = hi[q * n + k];
        }
    sf_table_add_number(meta, "bands", o->bands);
    sf_table_add_number(meta, "bands_seed", (double)o->seed);
    sf_table_add_number(meta, "bands_solved", n_ok);
    sf_table_add_number(meta, "bands_failed", n_fail);
    sf_table_add_metaf(meta, "bands_quantiles", "%.4g %.4g (central %.4g)", 0.5 * (1 - o->band_level), 0.5 * (1 + o->band_level),
             o->band_level);
    sf_table_add_number(meta, "Lambda_lo", lo[nq * n]);
    sf_table_add_number(meta, "Lambda_hi", hi[nq * n]);
}

void write_history(FILE *fp)
{
    struct sf_table h = {0};
    if (sf_table_add_history(&h, NULL, sf_tool_argc(), sf_tool_argv()) == SF_OK) sf_table_write_header(fp, &h);
    sf_table_free(&h);
}

/* ---- options ------------------------------------------------------------------- */

enum { O_CENTRING = 0x2000, O_PHILO, O_PHIHI, O_MASSTOL, O_MAXIT, O_NOCONT, O_LSQ, O_BANDS, O_SEED,
       O_COMPARE, O_DERIVE, O_FORMULATION, O_DOMAIN, O_STARTS, O_ALL, O_COND, O_COMPARISON, O_CFORM,
       O_BAND_LEVEL, O_MODEL_ERR };
static const struct option longopts[] = {
    {"law", required_argument, 0, 'l'},         {"forcing", required_argument, 0, 'f'},
    {"Ly", required_argument, 0, 'L'},          {"phi", required_argument, 0, 'p'},
    {"block-width", required_argument, 0, 'w'}, {"centring", required_argument, 0, O_CENTRING},
    {"drag", required_argument, 0, 'd'},        {"closure", required_argument, 0, 'c'},
    {"solver", required_argument, 0, 's'},      {"phi-lo", required_argument, 0, O_PHILO},
    {"phi-hi", required_argument, 0, O_PHIHI},  {"tolerance", required_argument, 0, 't'},
    {"mass-tolerance", required_argument, 0, O_MASSTOL},
    {"max-iter", required_argument, 0, O_MAXIT}, {"no-continuation", no_argument, 0, O_NOCONT},
    {"least-squares", no_argument, 0, O_LSQ},   {"bands", required_argument, 0, O_BANDS},
    {"band-level", required_argument, 0, O_BAND_LEVEL}, {"model-error", required_argument, 0, O_MODEL_ERR},
    {"seed", required_argument, 0, O_SEED},     {"compare", required_argument, 0, O_COMPARE},
    {"derive-forcing", required_argument, 0, O_DERIVE},
    {"formulation", required_argument, 0, O_FORMULATION}, {"domain", required_argument, 0, O_DOMAIN},
    {"starts", required_argument, 0, O_STARTS}, {"all-solutions", required_argument, 0, O_ALL},
    {"conditioning", no_argument, 0, O_COND},   {"comparison", required_argument, 0, O_COMPARISON},
    {"closure-form", required_argument, 0, O_CFORM},
    {"output", required_argument, 0, 'o'},      SF_TOOL_LONG_OPTIONS,
    {0, 0, 0, 0}};

static enum sf_err option(void *opts, int c, const char *optarg)
{
    struct opts *o = opts;
    enum sf_err e = SF_OK;
    long lv;
    switch (c) {
    case 'l': o->law = optarg; break;
    case 'f': o->forcing = optarg; o->have_forcing = 1; break;
    case 'L': e = sf_parse_positive(optarg, "--Ly", &o->Ly); o->have_Ly = 1; break;
    case 'p': e = sf_parse_double(optarg, 0.0, 1.0, "--phi", &o->phibar); o->have_phi = 1; break;
    case 'w': e = sf_parse_positive(optarg, "--block-width", &o->dy); o->have_dy = 1; break;
    case O_CENTRING:
        if (!strcmp(optarg, "half")) o->centring = SF_PAPER_CENTRE_HALF;
        else if (!strcmp(optarg, "integer")) o->centring = SF_PAPER_CENTRE_INTEGER;
        else e = sf_err_set(SF_ERR_USAGE, "--centring: expected half or integer, got '%s'", optarg);
        break;
    case 'd':
        o->drag_name = optarg;
        o->have_drag = 1;
        if (!strcmp(optarg, "literal")) o->drag = 1.0;
        else if (!strcmp(optarg, "bidisperse")) o->drag = 1.2 / 1.872; /* <a> a^2/<a^3>, radii 1, 1.4 */
        else e = sf_parse_positive(optarg, "--drag", &o->drag);
        break;
    case 'c':
        if (!strcmp(optarg, "paper")) o->closure = 0;
        else if (!strcmp(optarg, "continuous")) o->closure = 1;
        else if (!strcmp(optarg, "law")) o->closure = -1;
        else e = sf_err_set(SF_ERR_USAGE, "--closure: expected paper, continuous or law, got '%s'", optarg);
        break;
    case 's':
        if (!strcmp(optarg, "fv")) o->solver = 0;
        else if (!strcmp(optarg, "lorentzian")) o->solver = 1;
        else e = sf_err_set(SF_ERR_USAGE, "--solver: expected fv or lorentzian, got '%s'", optarg);
        break;
    case O_FORMULATION:
        if (!strcmp(optarg, "flow")) o->formulation = FORM_FLOW;
        else if (!strcmp(optarg, "paper")) o->formulation = FORM_PAPER;
        else e = sf_err_set(SF_ERR_USAGE, "--formulation: expected flow or paper, got '%s'", optarg);
        break;
    case O_CFORM:
        if (!strcmp(optarg, "relations")) o->hom_form = 0;
        else if (!strcmp(optarg, "homogeneous")) o->hom_form = 1;
        else e = sf_err_set(SF_ERR_USAGE, "--closure-form: expected relations or homogeneous, got '%s'", optarg);
        break;
    case O_DOMAIN:
        if (!strcmp(optarg, "full")) o->quarter = 0;
        else if (!strcmp(optarg, "quarter")) o->quarter = 1;
        else e = sf_err_set(SF_ERR_USAGE, "--domain: expected full or quarter, got '%s'", optarg);
        break;
    case O_PHILO: e = sf_parse_double(optarg, 0.0, 1.0, "--phi-lo", &o->phi_lo); o->have_phi_lo = 1; break;
    case O_PHIHI: e = sf_parse_double(optarg, 0.0, 1.0, "--phi-hi", &o->phi_hi); o->have_phi_hi = 1; break;
    case 't': e = sf_parse_positive(optarg, "--tolerance", &o->tol); o->have_tol = 1; break;
    case O_MASSTOL: e = sf_parse_positive(optarg, "--mass-tolerance", &o->mass_tol); break;
    case O_MAXIT: e = sf_parse_long(optarg, 1, 1000000, "--max-iter", &lv); o->max_iter = (int)lv; break;
    case O_STARTS: e = sf_parse_long(optarg, 1, 5, "--starts", &lv); o->starts = (int)lv; break;
    case O_NOCONT: o->continuation = 0; break;
    case O_LSQ: o->least_squares = 1; break;
    case O_COND: o->conditioning = 1; break;
    case O_BANDS: e = sf_parse_long(optarg, 2, 100000, "--bands", &lv); o->bands = (int)lv; break;
    case O_SEED: e = sf_parse_long(optarg, 0, 4294967295L, "--seed", &lv); o->seed = (unsigned long)lv; break;
    case O_BAND_LEVEL:
        e = sf_parse_double(optarg, 1e-6, 1 - 1e-6, "--band-level", &o->band_level);
        break;
    case O_MODEL_ERR:
        e = parse_model_error(optarg, o->model_err);
        if (!e) o->have_model_err = 1;
        break;
    case O_COMPARE: o->compare = optarg; break;
    case O_COMPARISON: o->comparison = optarg; break;
    case O_DERIVE: o->derive = optarg; break;
    case O_ALL: o->all_solutions = optarg; break;
    case 'o': o->output = optarg; break;
    }
    return e;
}

static void check(void *opts, int n_operands, char **operands)
{
    struct opts *o = opts;
    if (n_operands) sf_tool_problem(sf_err_set(SF_ERR_USAGE, "%s: unexpected operand", operands[0]));
    if (!o->have_tol) o->tol = 1e-9;
    if (o->formulation == FORM_PAPER) {
        if (!o->have_phi_lo) o->phi_lo = 0.47;
        if (!o->have_phi_hi) o->phi_hi = 0.6104;
        if (!(o->phi_lo < o->phi_hi)) {
            sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--phi-lo: %g must be below --phi-hi %g", o->phi_lo, o->phi_hi));
        } else if (!o->derive && !o->compare && !(o->phibar > o->phi_lo && o->phibar < o->phi_hi)) {
            sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--phi: %g is not inside (--phi-lo, --phi-hi) = (%g, %g)", o->phibar,
                    o->phi_lo, o->phi_hi));
        }
        if (o->quarter) {
            sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--domain quarter: only with --formulation flow"));
        }
        if (o->hom_form) {
            sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--closure-form homogeneous: only with --formulation flow"));
        }
    } else {
        if (o->derive) {
            sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--derive-forcing: only with --formulation paper"));
        }
        if (o->have_phi_lo && o->have_phi_hi && !(o->phi_lo < o->phi_hi)) {
            sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--phi-lo: %g must be below --phi-hi %g", o->phi_lo, o->phi_hi));
        }
    }
    if (o->comparison && !o->compare) {
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--comparison: needs --compare"));
    }
    if (o->compare && o->centring == SF_PAPER_CENTRE_INTEGER) {
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--compare: needs the block centres of sf-bin, (k+1/2) width (--centring half)"));
    }
}

/* sin | sin3 | N:A[:P],... | a table file (two columns y u: sf_flow_read_table) */
static enum sf_err make_forcing(const char *spec, double Ly, struct sf_flow *flow)
{
    const struct sf_flow_desc *d = sf_flow_forcing(spec);
    if (d) {
        sf_flow_init(flow, d, 1.0, Ly);
        return SF_OK;
    }
    if (strchr(spec, ':') && access(spec, F_OK) != 0) {
        sf_flow_init(flow, &sf_flow_harmonics, 1.0, Ly);
        return sf_flow_set_harmonics(flow, spec, "--forcing");
    }
    char names[128];
    if (access(spec, F_OK) != 0)
        return sf_err_set(SF_ERR_USAGE, "--forcing: expected %s, harmonics N:A[:P],... or a file of two columns "
                                        "y u, got '%s' (no such name or file)", forcing_names(names, sizeof names, ", "), spec);
    sf_flow_init(flow, &sf_flow_table, 1.0, Ly);
    return sf_err_wrap(sf_flow_read_table(flow, spec), "--forcing");
}

/* --compare: the case comes from the profile's header; explicit options must agree */
static enum sf_err case_from_profile(struct opts *o, const struct sf_profile *pr, struct sf_flow *flow,
                                     int *have_flow)
{
    if (o->have_Ly && fabs(o->Ly - pr->Ly) > 1e-9 * pr->Ly)
        return sf_err_set(SF_ERR_USAGE, "--compare: %s is for Ly = %g, not --Ly %g", pr->path, pr->Ly, o->Ly);
    o->Ly = pr->Ly;
    /* a box of N spheres reaches a nominal phi only to within one sphere:
     * allow the volume fraction of one large sphere (radius 1.4 a) */
    double Lx = NAN, Lz = NAN, tol_phi = 1e-3;
    enum sf_err e = sf_table_meta_number(&pr->t, pr->path, "Lx", &Lx); /* optional: absent, the default */
    if (e && e != SF_EOF) return sf_err_wrap(e, "--compare");
    e = sf_table_meta_number(&pr->t, pr->path, "Lz", &Lz);
    if (e && e != SF_EOF) return sf_err_wrap(e, "--compare");
    if (Lx > 0 && Lz > 0)
        tol_phi = 4.0 / 3.0 * M_PI * 1.4 * 1.4 * 1.4 / (Lx * pr->Ly * Lz);
    if (o->have_phi && fabs(o->phibar - pr->phibar) > tol_phi)
        return sf_err_set(SF_ERR_USAGE, "--compare: %s has mean phi %.6g, not --phi %g (omit --phi to take the "
                                        "profile's)", pr->path, pr->phibar, o->phibar);
    if (!o->have_phi) o->phibar = pr->phibar;
    if (o->have_dy) {
        double r = pr->width / o->dy;
        if (fabs(r - floor(r + 0.5)) > 1e-9 * r || r < 0.5)
            return sf_err_set(SF_ERR_USAGE, "--compare: %s has blocks of %g a; --block-width %g must divide it",
                              pr->path, pr->width, o->dy);
    } else {
        o->dy = pr->width;
    }
    if (isfinite(pr->drag_factor)) {
        if (o->have_drag && fabs(o->drag - pr->drag_factor) > 1e-12 * pr->drag_factor)
            return sf_err_set(SF_ERR_USAGE, "--compare: %s was simulated with drag factor %.6g (%s), not --drag %s",
                              pr->path, pr->drag_factor, pr->drag_name, o->drag_name);
        o->drag = pr->drag_factor;
        o->drag_name = pr->drag_name;
    }
    if (!pr->have_flow)
        return sf_err_set(SF_ERR_USAGE, "--compare: %s has no periodic forcing in its header (flow %s)", pr->path,
                          pr->forcing[0] ? pr->forcing : "unknown");
    if (o->have_forcing) {
        e = make_forcing(o->forcing, o->Ly, flow);
        if (e) return e;
        *have_flow = 1;
        if (!sf_flow_same_shape(flow, &pr->flow, o->Ly))
            return sf_err_set(SF_ERR_USAGE, "--compare: %s was driven by '%s', not --forcing %s", pr->path, pr->forcing,
                              o->forcing);
    } else {
        *flow = pr->flow; /* shallow: the profile owns a table flow's arrays */
        *have_flow = 2;
        o->forcing = pr->forcing;
    }
    return SF_OK;
}

static void write_comparison_meta(struct sf_table *meta, const struct sf_profile *pr, const struct sf_compare_result *c)
{
    sf_table_add_metaf(meta, "compare", "%s", pr->path);
    sf_table_add_number(meta, "compare_blocks", c->n_blocks);
    sf_table_add_number(meta, "compare_block_width", pr->width);
    for (int q = 0; q < SF_COMPARE_NQ; q++) {
        char key[48];
        snprintf(key, sizeof key, "compare_%s", sf_compare_name(q));
        if (c->n[q])
            sf_table_add_metaf(meta, key, "rms %.17g max %.17g n %ld nrms %.17g%s", c->rms[q], c->max[q], c->n[q], c->nrms[q],
                     q == SF_COMPARE_U ? " (u/kappa against u/Lambda, A = 1)" : "");
        else
            sf_table_add_metaf(meta, key, "nan (no data)");
        if (isfinite(c->rel_rms[q])) {
            snprintf(key, sizeof key, "compare_%s_relative", sf_compare_name(q));
            sf_table_add_metaf(meta, key, "rms %.17g max %.17g", c->rel_rms[q], c->rel_max[q]);
        }
        if (isfinite(c->inside[q])) {
            snprintf(key, sizeof key, "compare_%s_in_band", sf_compare_name(q));
            sf_table_add_metaf(meta, key, "%.17g (with its error bar: %.17g)", c->inside[q], c->overlap[q]);
        }
    }
    if (c->n_logJ) sf_table_add_metaf(meta, "compare_log10_J", "rms %.17g max %.17g n %ld", c->logJ_rms, c->logJ_max, c->n_logJ);
    sf_table_add_number(meta, "compare_P_predicted", c->P_pred);
    sf_table_add_number(meta, "compare_P_measured", c->P_meas);
}

static enum sf_err write_comparison(const char *path, const struct sf_profile *pr, const struct sf_compare_result *c)
{
    struct sf_table_out out;
    enum sf_err e = sf_table_out_open(&out, path, "comparison");
    if (e) return e;
    sf_table_write_magic(out.fp);
    sf_table_write_meta(out.fp, "tool", PROG);
    sf_table_write_meta(out.fp, "kind", "comparison");
    sf_table_write_meta(out.fp, "profile", pr->path);
    write_history(out.fp);
    static const char *cols[] = {"phi", "J", "mu", "Theta", "ux"};
    const char *names[32] = {"y"}, *units[32] = {"a"};
    static char nm[32][24];
    int nc = 1;
    for (int q = 0; q < SF_COMPARE_NQ; q++) {
        const char *b = sf_compare_name(q);
        snprintf(nm[nc], sizeof nm[0], "%s_sim", b), names[nc] = nm[nc], units[nc] = q == 4 ? "kappa" : "-", nc++;
        snprintf(nm[nc], sizeof nm[0], "%s_sim_err", b), names[nc] = nm[nc], units[nc] = q == 4 ? "kappa" : "-", nc++;
        snprintf(nm[nc], sizeof nm[0], "%s_pred", b), names[nc] = nm[nc], units[nc] = q == 4 ? "kappa" : "-", nc++;
        if (q < 4 && c->lo[q]) {
            snprintf(nm[nc], sizeof nm[0], "%s_pred_lo", b), names[nc] = nm[nc], units[nc] = "-", nc++;
            snprintf(nm[nc], sizeof nm[0], "%s_pred_hi", b), names[nc] = nm[nc], units[nc] = "-", nc++;
        }
    }
    sf_table_write_columns(out.fp, (size_t)nc, names, units);
    const double *pred[] = {c->phi, c->J, c->mu, c->Theta, c->u};
    for (int j = 0; j < c->n_blocks; j++) {
        double row[32];
        int k = 0;
        row[k++] = (j + 0.5) * pr->width;
        for (int q = 0; q < SF_COMPARE_NQ; q++) {
            int col = sf_table_column(&pr->t, cols[q]);
            char en[32];
            snprintf(en, sizeof en, "%s_err", cols[q]);
            int ce = sf_table_column(&pr->t, en);
            double scale = q == 4 ? pr->amplitude : 1.0;
            row[k++] = col >= 0 ? sf_table_get(&pr->t, j, col) / scale : NAN;
            row[k++] = ce >= 0 ? sf_table_get(&pr->t, j, ce) / fabs(scale) : NAN;
            row[k++] = pred[q][j];
            if (q < 4 && c->lo[q]) {
                row[k++] = c->lo[q][j];
                row[k++] = c->hi[q][j];
            }
        }
        sf_table_write_row(out.fp, (size_t)k, row);
    }
    return sf_table_out_commit(&out);
}

static enum sf_err write_table(const struct opts *o, const struct sf_law *law, const struct sf_closure *cl,
                               const struct pr_out *r, const struct sf_table *meta)
{
    struct sf_table_out out;
    enum sf_err e = sf_table_out_open(&out, o->output, "prediction");
    if (e) return e;
    FILE *fp = out.fp;
    char buf[128];
    sf_table_write_magic(fp);
    struct sf_table head = {0}; /* the header, collected, then written before the formulation's lines */
    sf_table_add_meta(&head, "tool", PROG);
    sf_table_add_history(&head, NULL, sf_tool_argc(), sf_tool_argv());
    sf_table_add_meta(&head, "status", r->status);
    sf_table_add_meta(&head, "law", o->law);
    /* where the law comes from: the paper's constants, or a fit (its source line) */
    const char *src = sf_law_get_extra(law, "source"), *used = sf_law_get_extra(law, "blocks.used");
    char fitted[128];
    snprintf(fitted, sizeof fitted, "fitted by sf-fit to %s blocks", used ? used : "?");
    sf_table_add_meta(&head, "law_source", !strcmp(o->law, "paper") ? "Bhowmik & Ness, published constants"
                                           : src ? src : fitted);
    /* the constants of relations (1)-(3) and their closure, unless the
     * homogeneous laws predict (closure_form then gives those, and nothing
     * here may suggest relations the prediction never used) */
    for (int i = 0; i < SF_LAW_N_PARAMS && !o->hom_form; i++) {
        snprintf(buf, sizeof buf, "law_%s", sf_law_param_name(i));
        sf_table_add_number(&head, buf, law->value[i]);
    }
    if (!o->hom_form) {
        sf_table_add_meta(&head, "closure", cl->continuous ? "continuous (max of both branches)"
                                                           : "paper (switch at J_switch; gap pinned)");
        sf_table_add_number(&head, "gap_lo", cl->gap_lo);
        sf_table_add_number(&head, "gap_hi", cl->gap_hi);
        sf_table_add_number(&head, "phi_mu_max", cl->phi_mu_max);
    }
    sf_table_add_metaf(&head, "forcing", "%s", o->forcing);
    sf_table_add_number(&head, "Ly", o->Ly);
    sf_table_add_number(&head, "phi_mean", o->phibar);
    sf_table_add_number(&head, "block_width", r->dy);
    sf_table_add_number(&head, "n_blocks", r->n);
    sf_table_add_metaf(&head, "drag", "%s (%.17g x 9/2 phi)", o->drag_name, o->drag);
    sf_table_add_metaf(&head, "u_unit", "u eta/(a P); u_inf = Lambda f(y)");
    sf_table_write_header(fp, &head);
    sf_table_free(&head);
    sf_table_write_header(fp, meta);
    const char *names[32] = {"y", "phi", "J", "mu", "Theta", "u", "u_inf", "sign", "branch", "flags"};
    const char *units[32] = {"a", "-", "-", "-", "-", "aP/eta", "aP/eta", "-", "-", "-"};
    int nc = 10;
    static const char *bq[] = {"phi", "J", "mu", "Theta", "u"};
    static char bnames[10][16];
    if (r->have_bands)
        for (int q = 0; q < 5; q++) {
            snprintf(bnames[2 * q], sizeof bnames[0], "%s_lo", bq[q]);
            snprintf(bnames[2 * q + 1], sizeof bnames[0], "%s_hi", bq[q]);
            names[nc] = bnames[2 * q];
            names[nc + 1] = bnames[2 * q + 1];
            units[nc] = units[nc + 1] = q == 4 ? "aP/eta" : "-";
            nc += 2;
        }
    sf_table_write_columns(fp, (size_t)nc, names, units);
    for (int k = 0; k < r->n; k++) {
        double row[32] = {r->y[k], r->phi[k], r->J[k], r->mu[k], r->Theta[k], r->u[k], r->uinf[k], r->sign[k],
                          r->branch[k], r->flags[k]};
        if (r->have_bands)
            for (int q = 0; q < 5; q++) {
                row[10 + 2 * q] = r->lo[q][k];
                row[11 + 2 * q] = r->hi[q][k];
            }
        sf_table_write_row(fp, (size_t)nc, row);
    }
    return sf_table_out_commit(&out);
}

static int run(void *opts)
{
    struct opts o = *(struct opts *)opts;
    gsl_set_error_handler_off();
    sf_tool_catch_signals();
    struct sf_law law;
    sf_law_init(&law);
    enum sf_err e;
    if (!strcmp(o.law, "paper")) sf_law_paper(&law);
    else if (access(o.law, F_OK) != 0)
        return sf_log_fail(sf_err_set(SF_ERR_USAGE, "--law: expected paper or a law file (man sf-law.5), got '%s' (no such "
                                                    "name or file)", o.law));
    else if ((e = sf_law_read(o.law, &law)))
        return sf_log_fail(sf_err_wrap(e, "--law"));
    struct sf_closure cl;
    if ((e = sf_closure_init(&cl, &law, o.closure))) return sf_log_fail(sf_err_wrap(e, "--law %s", o.law));

    struct sf_profile prof;
    struct sf_flow flow;
    int have_flow = 0;
    if (o.compare) {
        if ((e = sf_profile_read(o.compare, &prof))) return sf_log_fail(sf_err_wrap(e, "--compare"));
        if ((e = case_from_profile(&o, &prof, &flow, &have_flow))) return sf_log_fail(e);
        if (o.formulation == FORM_PAPER && !(o.phibar > o.phi_lo && o.phibar < o.phi_hi))
            return sf_log_fail(sf_err_set(SF_ERR_USAGE, "--phi: %g (from %s) is not inside (--phi-lo, --phi-hi)",
                                          o.phibar, o.compare));
    } else {
        if ((e = make_forcing(o.forcing, o.Ly, &flow))) return sf_log_fail(e);
        have_flow = 1;
    }
    if (o.derive) {
        int rc = derive_forcing(&o, &cl, &flow);
        sf_flow_free(&flow);
        return rc;
    }
    struct pr_out r;
    struct sf_table meta = {0};
    int rc = o.formulation == FORM_PAPER ? run_paper(&o, &law, &cl, &flow, &r, &meta)
                                         : run_flow(&o, &law, &cl, &flow, &r, &meta);
    if (rc) return rc;
    for (int k = 0; k < r.n; k++)
        if (!isfinite(r.phi[k]) || !isfinite(r.J[k]) || !isfinite(r.mu[k]) || !isfinite(r.Theta[k]) ||
            !isfinite(r.u[k]) || !isfinite(r.Lambda))
            return sf_log_fail(sf_err_set(SF_ERR_NUMERIC, "non-finite value in the prediction at y = %g", r.y[k]));
    double zq = gsl_cdf_ugaussian_Pinv(0.5 * (1 + o.band_level));
    if (o.have_model_err) {
        if (!r.have_bands)
            return sf_log_fail(sf_err_set(SF_ERR_USAGE, "--model-error widens the bands: give --bands N too"));
        widen_bands(&r, o.model_err, zq);
        sf_table_add_metaf(&meta, "model_error", "phi %.6g, ln J %.6g, ln mu %.6g (one sigma; added to the bands in quadrature, "
                                       "times %.4g)", o.model_err[0], o.model_err[1], o.model_err[2], zq);
    }
    sf_table_add_number(&meta, "band_level", o.band_level);
    if (o.compare) {
        struct sf_prediction_view v = {.n = r.n, .dy = r.dy, .Lambda = r.Lambda, .phi = r.phi, .tau = r.tau,
                                       .Theta = r.Theta, .u = r.u};
        if (r.have_bands) {
            v.phi_lo = r.lo[0], v.phi_hi = r.hi[0], v.J_lo = r.lo[1], v.J_hi = r.hi[1];
            v.mu_lo = r.lo[2], v.mu_hi = r.hi[2], v.Theta_lo = r.lo[3], v.Theta_hi = r.hi[3];
            v.u_samples = r.band_u, v.n_samples = r.n_band;
            v.band_level = o.band_level, v.J_widen = o.have_model_err ? zq * o.model_err[1] : 0;
        }
        struct sf_compare_result c;
        if ((e = sf_compare(&prof, &v, &c))) return sf_log_fail(e);
        for (int q = 0; q < SF_COMPARE_NQ; q++) {
            if (!c.n[q]) {
                sf_log_warn("compare %s: no defined values in %s", sf_compare_name(q), o.compare);
                continue;
            }
            sf_log_info("compare %s: rms %.4g max %.4g (%ld blocks)%s", sf_compare_name(q), c.rms[q], c.max[q], c.n[q],
                        q == SF_COMPARE_U ? ", u/kappa" : "");
        }
        if (c.n_logJ) sf_log_info("compare log10 J: rms %.4g max %.4g", c.logJ_rms, c.logJ_max);
        if (!isfinite(c.P_pred) || !isfinite(c.P_meas))
            sf_log_verbose("compare P: not available (the profile lacks the amplitude or P_mean)");
        else
            sf_log_info("compare P: predicted %.4g, measured %.4g (eta kappa/a units)", c.P_pred, c.P_meas);
        write_comparison_meta(&meta, &prof, &c);
        if (o.comparison && (e = write_comparison(o.comparison, &prof, &c))) return sf_log_fail(e);
        sf_compare_free(&c);
    }
    if ((e = write_table(&o, &law, &cl, &r, &meta))) return sf_log_fail(e);
    sf_table_free(&meta);
    pr_out_free(&r);
    if (have_flow == 1) sf_flow_free(&flow);
    if (o.compare) sf_profile_free(&prof);
    sf_law_free(&law);
    return sf_tool_exit_stdout();
}

int main(int argc, char **argv)
{
    static const struct sf_tool_desc tool = {PROG, "l:f:L:p:w:d:c:s:t:o:", longopts, usage, option, check, run, 0};
    struct opts o = {.law = "paper", .forcing = "sin", .Ly = 100, .phibar = 0.55, .dy = 1, .drag = 1.2 / 1.872,
                     .drag_name = "bidisperse", .mass_tol = 1e-10, .closure = -1, .max_iter = 500, .continuation = 1,
                     .seed = 1, .band_level = 0.68268949213708585, .starts = 3, .conditioning = -1};
    return sf_tool_main(&tool, &o, argc, argv);
}
