/* sf-fit: fit the Bhowmik–Ness scaling relations (SPEC §5.1) and the
 * homogeneous laws to sf-bin profile tables; write a law file (man sf-law.5)
 * with uncertainties and collapse scores, and a collapse table. */
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sf_closure.h"
#include "sf_err.h"
#include "sf_fit.h"
#include "sf_flow.h"
#include "sf_frame.h"
#include "sf_io.h"
#include "sf_law.h"
#include "sf_parse.h"
#include "sf_table.h"
#include "sf_tool.h"

static void usage(FILE *fp)
{
    fprintf(fp,
            "usage: sf-fit [options] [TABLE ...]\n"
            "Fit the scaling relations (1) J/mu = alpha (phi_J - phi)^2,\n"
            "(2) Theta^a mu^b = beta J^n1 (J > J_switch), vartheta J^n2 (J <= J_switch) and\n"
            "(3) J/(Theta^p mu^q) = F2(phi), and the homogeneous laws, to the blocks of\n"
            "sf-bin profile tables (stdin when none or '-'); each table is one group.\n"
            "Writes a law file (man sf-law.5) to stdout or -o FILE.\n"
            "  -o, --output FILE        law file (default stdout)\n"
            "  -c, --collapse FILE      also write the collapse table (both sides of each relation per\n"
            "                           block; .h5: HDF5)\n"
            "      --law paper|FILE     write the paper's published constants (or the law read from\n"
            "                           FILE, validated) and exit\n"
            "  -f, --fit LIST           what to fit, comma-separated: 1, 2, 3, mu_power, mu_J, phi_power,\n"
            "                           Theta_power, hom (the four homogeneous laws), none\n"
            "                           (default 1,2,3,hom; hom only when a homogeneous table is given)\n"
            "      --objective O        what the law's constants minimise: closure (the closure's error,\n"
            "                           ln J, ln mu, ln Theta against J_c, mu_c, Theta_c(phi); the default\n"
            "                           when --fit includes 1, 2 and 3) or relations (each relation's own\n"
            "                           residual, one by one)\n"
            "      --error-floor F      relative error floor added in quadrature to the errors of J, mu\n"
            "                           and Theta: in the closure objective and in the homogeneous laws\n"
            "                           mu(J), Theta(J) (default 0.05; 0: none)\n"
            "      --phi-floor F        the homogeneous law phi(J): absolute error floor of phi, in\n"
            "                           quadrature (default 0.002; 0: none)\n"
            "      --free LIST          also fit these (fixed by default): a, b, n1, n2, J_switch, p, q,\n"
            "                           zeta (closure objective; the relation fit frees zeta anyway)\n"
            "      --fix LIST           hold these at their starting value: alpha, phi_J, beta, vartheta,\n"
            "                           epsilon, phi_m, zeta, lambda\n"
            "      --set NAME=VALUE     starting (or fixed) value of a law parameter (repeatable;\n"
            "                           default the paper's)\n"
            "      --continuous         relation (2) as max(beta J^n1, vartheta J^n2): no jump\n"
            "      --mu COLUMN          friction column: mu (|sigma_xy|/P, default) or mu_inv\n"
            "      --use KIND           blocks for relations 1-3: all (default), homogeneous or\n"
            "                           inhomogeneous\n"
            "      --shear-snr X        exclude blocks with |gamma_dot| < X gamma_dot_err (default 1;\n"
            "                           0 keeps them)\n"
            "      --unweighted         ignore the _err columns: unit weights, covariance scaled\n"
            "                           by chi2/dof\n"
            "      --scale-covariance   multiply the covariance by chi2/dof\n"
            "  -b, --bootstrap N        N bootstrap replicates (default 0: none)\n"
            "      --bootstrap-unit U   resample realizations (column 'realization'), blocks, or auto\n"
            "                           (default: realizations when the column exists)\n"
            "  -s, --seed S             bootstrap seed, unsigned integer (default 1)\n"
            "      --sigma FROM         sigma written for each parameter: jacobian (default) or\n"
            "                           bootstrap (its standard deviation)\n" SF_TOOL_COMMON_HELP);
}

enum {
    OPT_LAW = 0x2000, OPT_FREE, OPT_FIX, OPT_SET, OPT_CONTINUOUS, OPT_MU, OPT_USE, OPT_SHEAR_SNR,
    OPT_UNWEIGHTED, OPT_SCALE, OPT_BOOT_UNIT, OPT_SIGMA, OPT_OBJECTIVE, OPT_ERROR_FLOOR, OPT_PHI_FLOOR
};

enum objective { OBJ_CLOSURE = 0, OBJ_RELATIONS };
static const char *const objective_names[] = {"closure", "relations"};

enum use_kind { USE_ALL = 0, USE_HOMOGENEOUS, USE_INHOMOGENEOUS };
enum boot_unit { BOOT_AUTO = 0, BOOT_REALIZATION, BOOT_BLOCK };

struct options {
    const char *output, *collapse;
    int law_paper;
    const char *law_file; /* --law FILE: read, validate, write back */
    int fit[SF_FIT_N_RELATIONS]; /* 1 requested, 2 = hom by default (only with homogeneous data) */
    char fit_text[256], free_text[256], fix_text[256];
    struct sf_fit_options fo;
    enum objective objective;
    struct sf_fit_closure_options co; /* closure objective: free parameters, floor */
    double phi_floor;                 /* phi(J): absolute phi error floor */
    double set_value[SF_LAW_N_PARAMS];
    int set_given[SF_LAW_N_PARAMS];
    const char *mu_column;
    enum use_kind use;
    double shear_snr;
    long n_boot;
    enum boot_unit boot_unit;
    uint64_t seed;
    int sigma_bootstrap;
    int fit_given, objective_given; /* --fit, --objective seen */
    char **inputs;
    int n_inputs;
};

static const char *const use_names[] = {"all", "homogeneous", "inhomogeneous"};

/* (relation, parameter) of a law parameter name, or -1 */
static int find_rel_param(const char *name, int *rel, int *k)
{
    for (int r = SF_FIT_REL1; r <= SF_FIT_REL3; r++)
        for (int j = 0; j < sf_fit_relation_n_params(r); j++)
            if (!strcmp(sf_fit_param_name(r, j), name)) { *rel = r; *k = j; return 0; }
    return -1;
}

/* apply fn to each comma-separated item; counts errors */
static void each_item(const char *list, const char *what, int (*fn)(const char *item, struct options *o),
                      struct options *o)
{
    char buf[256];
    if (strlen(list) >= sizeof buf) { sf_tool_problem(sf_err_set(SF_ERR_USAGE, "%s: list too long", what)); return; }
    strcpy(buf, list);
    for (char *save = NULL, *t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save))
        fn(t, o); /* each bad item is a problem of its own */
}

static int add_fit(const char *item, struct options *o)
{
    if (!strcmp(item, "none")) { memset(o->fit, 0, sizeof o->fit); return 0; }
    if (!strcmp(item, "hom")) {
        for (int r = SF_FIT_MU_POWER; r < SF_FIT_N_RELATIONS; r++) o->fit[r] = 1;
        return 0;
    }
    for (int r = 0; r < SF_FIT_N_RELATIONS; r++)
        if (!strcmp(item, sf_fit_relation_name(r))) { o->fit[r] = 1; return 0; }
    sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--fit: expected 1, 2, 3, mu_power, mu_J, phi_power, Theta_power, hom or none, got '%s'", item));
    return 1;
}

static int law_index(const char *name)
{
    for (int i = 0; i < SF_LAW_N_PARAMS; i++)
        if (!strcmp(name, sf_law_param_name(i))) return i;
    return -1;
}

static int add_free(const char *item, struct options *o)
{
    static const char *const freeable[] = {"a", "b", "n1", "n2", "p", "q", "zeta", "J_switch"};
    for (size_t i = 0; i < sizeof freeable / sizeof *freeable; i++)
        if (!strcmp(item, freeable[i])) {
            int r = 0, k = 0;
            o->co.free_param[law_index(item)] = 1;
            if (!strcmp(item, "J_switch")) o->fo.free_J_switch = 1;
            else if (!find_rel_param(item, &r, &k)) o->fo.free_param[r][k] = 1;
            return 0;
        }
    sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--free: expected a, b, n1, n2, J_switch, p, q or zeta, got '%s'", item));
    return 1;
}

static int add_fix(const char *item, struct options *o)
{
    static const char *const fixable[] = {"alpha", "phi_J", "beta", "vartheta", "epsilon", "phi_m", "zeta", "lambda"};
    for (size_t i = 0; i < sizeof fixable / sizeof *fixable; i++)
        if (!strcmp(item, fixable[i])) {
            int r = 0, k = 0;
            if (find_rel_param(item, &r, &k)) break; /* cannot happen: every name in the list is a parameter */
            o->fo.free_param[r][k] = 0;
            o->co.free_param[law_index(item)] = 0;
            return 0;
        }
    sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--fix: expected alpha, phi_J, beta, vartheta, epsilon, phi_m, zeta or lambda, got '%s'", item));
    return 1;
}

static void cat_list(char *dst, size_t cap, const char *item)
{
    size_t l = strlen(dst);
    if (l + strlen(item) + 2 < cap) snprintf(dst + l, cap - l, "%s%s", l ? "," : "", item);
}

static const struct option longopts[] = {
    {"output", required_argument, 0, 'o'},
    {"collapse", required_argument, 0, 'c'},
    {"law", required_argument, 0, OPT_LAW},
    {"fit", required_argument, 0, 'f'},
    {"free", required_argument, 0, OPT_FREE},
    {"fix", required_argument, 0, OPT_FIX},
    {"set", required_argument, 0, OPT_SET},
    {"continuous", no_argument, 0, OPT_CONTINUOUS},
    {"mu", required_argument, 0, OPT_MU},
    {"use", required_argument, 0, OPT_USE},
    {"shear-snr", required_argument, 0, OPT_SHEAR_SNR},
    {"unweighted", no_argument, 0, OPT_UNWEIGHTED},
    {"scale-covariance", no_argument, 0, OPT_SCALE},
    {"bootstrap", required_argument, 0, 'b'},
    {"bootstrap-unit", required_argument, 0, OPT_BOOT_UNIT},
    {"seed", required_argument, 0, 's'},
    {"sigma", required_argument, 0, OPT_SIGMA},
    {"objective", required_argument, 0, OPT_OBJECTIVE},
    {"error-floor", required_argument, 0, OPT_ERROR_FLOOR},
    {"phi-floor", required_argument, 0, OPT_PHI_FLOOR},
    SF_TOOL_LONG_OPTIONS,
    {0, 0, 0, 0}};

static void set_defaults(struct options *o)
{
    memset(o, 0, sizeof *o);
    sf_fit_options_default(&o->fo);
    sf_fit_closure_options_default(&o->co);
    o->co.rel_floor = 0.05;
    o->phi_floor = 0.002;
    o->mu_column = "mu";
    o->shear_snr = 1.0;
    o->seed = 1;
}

static enum sf_err option(void *opts, int opt, const char *optarg)
{
    struct options *o = opts;
    switch (opt) {
    case 'o': o->output = optarg; break;
    case 'c': o->collapse = optarg; break;
    case OPT_LAW:
        if (!strcmp(optarg, "paper")) o->law_paper = 1;
        else {
            o->law_file = optarg;
            sf_tool_problem(sf_tool_check_choice_file("--law", optarg, "paper or a law file (man sf-law.5)"));
        }
        break;
    case 'f':
        if (!o->fit_given) { memset(o->fit, 0, sizeof o->fit); o->fit_given = 1; }
        each_item(optarg, "--fit", add_fit, o);
        cat_list(o->fit_text, sizeof o->fit_text, optarg);
        break;
    case OPT_FREE:
        each_item(optarg, "--free", add_free, o);
        cat_list(o->free_text, sizeof o->free_text, optarg);
        break;
    case OPT_FIX:
        each_item(optarg, "--fix", add_fix, o);
        cat_list(o->fix_text, sizeof o->fix_text, optarg);
        break;
    case OPT_SET: {
        const char *eq = strchr(optarg, '=');
        char name[64];
        int idx = -1;
        if (eq && (size_t)(eq - optarg) < sizeof name) {
            memcpy(name, optarg, (size_t)(eq - optarg));
            name[eq - optarg] = '\0';
            for (int i = 0; i < SF_LAW_N_PARAMS; i++)
                if (!strcmp(name, sf_law_param_name(i))) idx = i;
        }
        if (idx < 0) {
            sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--set: expected NAME=VALUE with NAME a law parameter (alpha, phi_J, beta, vartheta, a, b, "
                         "n1, n2, J_switch, epsilon, phi_m, zeta, lambda, p, q), got '%s'", optarg));
            break;
        }
        double v;
        enum sf_err e = idx == SF_LAW_J_SWITCH || idx == SF_LAW_ALPHA || idx == SF_LAW_BETA || idx == SF_LAW_VARTHETA
                            ? sf_parse_positive(eq + 1, "--set", &v)
                            : sf_parse_double(eq + 1, -HUGE_VAL, HUGE_VAL, "--set", &v);
        sf_tool_problem(e);
        if (!e) { o->set_value[idx] = v; o->set_given[idx] = 1; }
        break;
    }
    case OPT_CONTINUOUS: o->fo.continuous = 1; break;
    case OPT_MU:
        if (strcmp(optarg, "mu") && strcmp(optarg, "mu_inv")) {
            sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--mu: expected mu or mu_inv, got '%s'", optarg));
        } else o->mu_column = optarg;
        break;
    case OPT_USE: {
        int k = -1;
        for (int i = 0; i < 3; i++) if (!strcmp(optarg, use_names[i])) k = i;
        if (k < 0) sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--use: expected all, homogeneous or inhomogeneous, got '%s'", optarg));
        else o->use = (enum use_kind)k;
        break;
    }
    case OPT_SHEAR_SNR: sf_tool_problem(sf_parse_double(optarg, 0, 1e6, "--shear-snr", &o->shear_snr)); break;
    case OPT_UNWEIGHTED: o->fo.unit_weights = 1; break;
    case OPT_SCALE: o->fo.scale_covariance = 1; break;
    case 'b': sf_tool_problem(sf_parse_long(optarg, 0, 1000000, "--bootstrap", &o->n_boot)); break;
    case OPT_BOOT_UNIT:
        if (!strcmp(optarg, "auto")) o->boot_unit = BOOT_AUTO;
        else if (!strcmp(optarg, "realization")) o->boot_unit = BOOT_REALIZATION;
        else if (!strcmp(optarg, "block")) o->boot_unit = BOOT_BLOCK;
        else sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--bootstrap-unit: expected auto, realization or block, got '%s'", optarg));
        break;
    case 's': sf_tool_problem(sf_parse_u64(optarg, "--seed", &o->seed)); break;
    case OPT_SIGMA:
        if (!strcmp(optarg, "jacobian")) o->sigma_bootstrap = 0;
        else if (!strcmp(optarg, "bootstrap")) o->sigma_bootstrap = 1;
        else sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--sigma: expected jacobian or bootstrap, got '%s'", optarg));
        break;
    case OPT_OBJECTIVE:
        o->objective_given = 1;
        if (!strcmp(optarg, "closure")) o->objective = OBJ_CLOSURE;
        else if (!strcmp(optarg, "relations")) o->objective = OBJ_RELATIONS;
        else sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--objective: expected closure or relations, got '%s'", optarg));
        break;
    case OPT_ERROR_FLOOR: sf_tool_problem(sf_parse_double(optarg, 0, 10, "--error-floor", &o->co.rel_floor)); break;
    case OPT_PHI_FLOOR: sf_tool_problem(sf_parse_double(optarg, 0, 1, "--phi-floor", &o->phi_floor)); break;
    }
    return SF_OK;
}

static void check(void *opts, int n_operands, char **operands)
{
    struct options *o = opts;
    if (!o->fit_given) {
        o->fit[SF_FIT_REL1] = o->fit[SF_FIT_REL2] = o->fit[SF_FIT_REL3] = 1;
        for (int r = SF_FIT_MU_POWER; r < SF_FIT_N_RELATIONS; r++) o->fit[r] = 2;
        strcpy(o->fit_text, "1,2,3,hom");
    }
    if (o->fo.continuous && o->fo.free_J_switch) {
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--free J_switch: not with --continuous (the branches then meet where they cross)"));
    }
    if (o->objective == OBJ_CLOSURE) {
        /* the closure is a function of the three relations: all of them; by
         * default the objective is the closure only when they are all fitted */
        int all3 = o->fit[SF_FIT_REL1] && o->fit[SF_FIT_REL2] && o->fit[SF_FIT_REL3];
        if (!all3 && !o->objective_given) o->objective = OBJ_RELATIONS;
        else if (!all3) {
            sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--objective closure: fits the law's three relations together; --fit must include 1, 2 and 3 "
                         "(or give --objective relations)"));
        }
    }
    o->co.continuous = o->fo.continuous;
    o->co.max_iterations = o->fo.max_iterations;
    if (o->sigma_bootstrap && o->n_boot < 2) {
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--sigma bootstrap: needs --bootstrap N with N >= 2"));
    }
    /* starting values from --set */
    for (int i = 0; i < SF_LAW_N_PARAMS; i++) {
        if (!o->set_given[i]) continue;
        o->co.start[i] = o->set_value[i];
        int r, k;
        if (i == SF_LAW_J_SWITCH) o->fo.J_switch = o->set_value[i];
        else if (!find_rel_param(sf_law_param_name(i), &r, &k)) o->fo.start[r][k] = o->set_value[i];
    }
    if ((o->law_paper || o->law_file) && n_operands)
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "%s: unexpected operand (--law reads no table)", operands[0]));
    o->inputs = operands;
    o->n_inputs = n_operands;
}

/* ---- reading the tables ---- */

enum exclusion { EX_UNDEFINED = 0, EX_PHI, EX_J, EX_MU, EX_THETA, EX_P, EX_SHEAR, EX_ERROR, EX_N };
static const char *const exclusion_names[EX_N] = {"undefined", "phi_nonpositive", "J_nonpositive", "mu_nonpositive",
                                                   "Theta_nonpositive", "P_nonpositive", "low_shear", "no_error"};

struct group {
    const char *file;
    struct sf_table t;
    int homogeneous;
    const char *flow;
    double phi_mean, Ly;
    size_t n_rows, n_used;
    int c_phi, c_J, c_mu, c_Th, c_phi_err, c_J_err, c_mu_err, c_Th_err, c_P, c_gd, c_gd_err, c_real, c_y;
};

/* does column c hold at least one positive finite value? */
static int column_usable(const struct sf_table *t, int c)
{
    if (c < 0) return 0;
    for (size_t i = 0; i < t->n_rows; i++) {
        double v = sf_table_get(t, i, c);
        if (isfinite(v) && v > 0) return 1;
    }
    return 0;
}

static enum sf_err read_group(const char *path, const char *mu_column, struct group *g)
{
    memset(g, 0, sizeof *g);
    g->file = path;
    enum sf_err e = sf_table_read(path, &g->t);
    if (e) return e;
    const struct sf_table *t = &g->t;
    char mu_err[32];
    snprintf(mu_err, sizeof mu_err, "%s_err", mu_column);
    g->c_phi = sf_table_column(t, "phi");
    g->c_J = sf_table_column(t, "J");
    g->c_mu = sf_table_column(t, mu_column);
    g->c_Th = sf_table_column(t, "Theta");
    const char *need[4] = {"phi", "J", mu_column, "Theta"};
    int have[4] = {g->c_phi, g->c_J, g->c_mu, g->c_Th};
    for (int k = 0; k < 4; k++)
        if (have[k] < 0)
            return sf_err_set(SF_ERR_FORMAT, "%s: no column '%s' (sf-fit needs phi, J, %s and Theta)", path, need[k],
                              mu_column);
    g->c_phi_err = sf_table_column(t, "phi_err");
    g->c_J_err = sf_table_column(t, "J_err");
    g->c_mu_err = sf_table_column(t, mu_err);
    g->c_Th_err = sf_table_column(t, "Theta_err");
    g->c_P = sf_table_column(t, "P");
    g->c_gd = sf_table_column(t, "gamma_dot");
    g->c_gd_err = sf_table_column(t, "gamma_dot_err");
    g->c_real = sf_table_column(t, "realization");
    g->c_y = sf_table_column(t, "y");
    const char *kind = sf_table_meta(t, "kind");
    g->flow = sf_table_meta(t, "flow");
    if (kind && !strcmp(kind, "homogeneous")) g->homogeneous = 1;
    else if (kind && !strcmp(kind, "inhomogeneous")) g->homogeneous = 0;
    else if (kind) return sf_err_set(SF_ERR_FORMAT, "%s: kind '%s': expected homogeneous or inhomogeneous", path, kind);
    else g->homogeneous = g->flow && sf_flow_find(g->flow) && sf_flow_find(g->flow)->homogeneous;
    if (!g->flow) g->flow = "-";
    /* optional: absent or nan, the group has none */
    if ((e = sf_table_meta_number(t, path, "phi_mean", &g->phi_mean)) && e != SF_EOF) return e;
    if ((e = sf_table_meta_number(t, path, "Ly", &g->Ly)) && e != SF_EOF) return e;
    g->n_rows = t->n_rows;
    return SF_OK;
}

struct blocks {
    struct sf_fit_block *b;
    size_t *row; /* table row of each block */
    size_t n;
};

/* Collect the usable blocks of every group; count the exclusions. */
static enum sf_err collect(struct group *gs, int ng, const struct options *o, int unit, int boot_by_realization,
                           struct blocks *out, size_t excluded[EX_N])
{
    size_t total = 0;
    for (int k = 0; k < ng; k++) total += gs[k].n_rows;
    out->b = calloc(total ? total : 1, sizeof *out->b);
    out->row = calloc(total ? total : 1, sizeof *out->row);
    out->n = 0;
    if (!out->b || !out->row) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    for (int k = 0; k < ng; k++) {
        struct group *g = &gs[k];
        const struct sf_table *t = &g->t;
        for (size_t i = 0; i < t->n_rows; i++) {
            double phi = sf_table_get(t, i, g->c_phi), J = sf_table_get(t, i, g->c_J);
            double mu = sf_table_get(t, i, g->c_mu), Th = sf_table_get(t, i, g->c_Th);
            double P = sf_table_get(t, i, g->c_P);
            int why = -1;
            if (!isfinite(phi) || !isfinite(J) || !isfinite(mu) || !isfinite(Th) || (g->c_P >= 0 && !isfinite(P)))
                why = EX_UNDEFINED;
            else if (!(phi > 0)) why = EX_PHI;
            else if (!(J > 0)) why = EX_J;
            else if (!(mu > 0)) why = EX_MU;
            else if (!(Th > 0)) why = EX_THETA;
            else if (g->c_P >= 0 && !(P > 0)) why = EX_P;
            else if (o->shear_snr > 0 && g->c_gd >= 0 && g->c_gd_err >= 0) {
                double gd = sf_table_get(t, i, g->c_gd), ge = sf_table_get(t, i, g->c_gd_err);
                if (isfinite(gd) && isfinite(ge) && fabs(gd) < o->shear_snr * ge) why = EX_SHEAR;
            }
            struct sf_fit_block b = {phi, J, mu, Th, 0, 0, 0, 0, k, (long)i};
            if (why < 0 && !unit) {
                b.J_err = sf_table_get(t, i, g->c_J_err);
                b.mu_err = sf_table_get(t, i, g->c_mu_err);
                b.Theta_err = sf_table_get(t, i, g->c_Th_err);
                if (!(b.J_err > 0) || !(b.mu_err > 0) || !(b.Theta_err > 0)) why = EX_ERROR;
            }
            if (why < 0 && g->c_phi_err >= 0) {
                double pe = sf_table_get(t, i, g->c_phi_err);
                b.phi_err = isfinite(pe) && pe > 0 ? pe : 0;
            }
            if (why >= 0) { excluded[why]++; continue; }
            if (boot_by_realization && g->c_real >= 0) {
                double r = sf_table_get(t, i, g->c_real);
                b.cluster = isfinite(r) ? (long)llround(r) : -1;
            }
            out->b[out->n] = b;
            out->row[out->n] = i;
            out->n++;
            g->n_used++;
        }
    }
    return SF_OK;
}

/* ---- output ---- */

static enum sf_err extra_num(struct sf_law *law, const char *key, double v)
{
    char buf[64];
    if (isfinite(v)) snprintf(buf, sizeof buf, "%.17g", v);
    else snprintf(buf, sizeof buf, "-");
    return sf_law_set_extra(law, key, buf);
}

static enum sf_err extra_fmt(struct sf_law *law, const char *value, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static enum sf_err extra_fmt(struct sf_law *law, const char *value, const char *fmt, ...)
{
    char key[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(key, sizeof key, fmt, ap);
    va_end(ap);
    return sf_law_set_extra(law, key, value);
}

static enum sf_err extra_numf(struct sf_law *law, double v, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static enum sf_err extra_numf(struct sf_law *law, double v, const char *fmt, ...)
{
    char key[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(key, sizeof key, fmt, ap);
    va_end(ap);
    return extra_num(law, key, v);
}

/* history: the inputs' history lines, then this command */
static enum sf_err build_history(struct group *gs, int ng, char **out)
{
    struct sf_frame f;
    sf_frame_init(&f);
    enum sf_err e = SF_OK;
    for (int k = 0; k < ng && !e; k++)
        for (size_t i = 0; i < gs[k].t.n_meta && !e; i++)
            if (!strcmp(gs[k].t.meta[i].key, "history")) e = sf_frame_history_append(&f, gs[k].t.meta[i].value);
    if (!e) e = sf_frame_history_command(&f, sf_tool_argc(), sf_tool_argv());
    *out = f.history;
    f.history = NULL;
    sf_frame_free(&f);
    return e;
}

struct fitted {
    int done;
    struct sf_fit_result r;
    struct sf_fit_bootstrap bs;
    int have_bs;
    struct blocks *set; /* the blocks it was fitted to */
};

struct closure_fit {
    int done, have_bs, start_relations; /* start_relations: the relation fits' constants were a start */
    struct sf_fit_closure_result r;
    struct sf_fit_closure_bootstrap bs;
    size_t n_residuals;
};

static void list_free(char *buf, size_t cap, const int *is_free)
{
    buf[0] = '\0';
    for (int i = 0; i < SF_LAW_N_PARAMS; i++)
        if (is_free[i]) cat_list(buf, cap, sf_law_param_name(i));
}

/* The closure objective: start from the paper's (or --set) values and from
 * the relation fits' constants when all three were fitted; report. */
static enum sf_err run_closure_fit(const struct options *o, const struct fitted *fr, const struct blocks *set, int ng,
                                   int by_real, struct closure_fit *cf)
{
    double extra[1][SF_LAW_N_PARAMS];
    size_t n_extra = 0;
    if (fr[SF_FIT_REL1].done && fr[SF_FIT_REL2].done && fr[SF_FIT_REL3].done) {
        memcpy(extra[0], o->co.start, sizeof extra[0]);
        for (int rel = SF_FIT_REL1; rel <= SF_FIT_REL3; rel++)
            for (int k = 0; k < fr[rel].r.n_params; k++) extra[0][sf_fit_param_law_index(rel, k)] = fr[rel].r.value[k];
        n_extra = 1;
    }
    enum sf_err e = sf_fit_closure_fit(set->b, set->n, &o->co, n_extra, (const double(*)[SF_LAW_N_PARAMS])extra, &cf->r);
    if (e) return e;
    cf->done = 1;
    cf->start_relations = cf->r.start == 1;
    cf->n_residuals = 3 * set->n;
    if (o->n_boot > 0) {
        e = sf_fit_closure_bootstrap_run(set->b, set->n, &o->co, &cf->r, (size_t)o->n_boot, o->seed + 100, &cf->bs);
        if (e) return e;
        cf->have_bs = 1;
        if (cf->bs.pooled)
            sf_log_info("closure bootstrap: every group holds one unit: the %zu units are resampled across groups",
                        cf->bs.n_clusters);
        else if (cf->bs.n_clusters < 10 * (size_t)ng)
            sf_log_warn("closure fit: only %zu bootstrap units (%s) in %d group%s: the bootstrap spread is coarse "
                        "(try --bootstrap-unit block)", cf->bs.n_clusters, by_real ? "realizations" : "blocks", ng,
                        ng == 1 ? "" : "s");
        if (cf->bs.n_failed)
            sf_log_warn("closure fit: %zu of %ld bootstrap replicates failed to fit and were dropped", cf->bs.n_failed,
                        o->n_boot);
    }
    char line[2048];
    size_t len = (size_t)snprintf(line, sizeof line, "closure fit (%zu blocks, phi %.4g-%.4g, error floor %g):",
                                  cf->r.n_blocks, cf->r.phi_min, cf->r.phi_max, o->co.rel_floor);
    for (int i = 0; i < SF_LAW_N_PARAMS && len < sizeof line; i++)
        if (cf->r.is_free[i])
            len += (size_t)snprintf(line + len, sizeof line - len, " %s = %.6g +- %.2g", sf_law_param_name(i),
                                    cf->r.value[i], cf->have_bs && o->sigma_bootstrap ? cf->bs.sd[i] : cf->r.sigma[i]);
    if (len < sizeof line)
        snprintf(line + len, sizeof line - len, "; chi2/dof %.4g (%d dof), start %s",
                 cf->r.dof > 0 ? cf->r.chi2 / cf->r.dof : NAN, cf->r.dof, cf->start_relations ? "relations" : "paper/--set");
    sf_log_info("%s", line);
    return SF_OK;
}

static enum sf_err closure_fit_extras(const struct options *o, const struct closure_fit *cf, struct sf_law *law)
{
    char buf[512];
    enum sf_err e = extra_num(law, "fit.closure.chi2", cf->r.chi2);
    if (!e) e = extra_num(law, "fit.closure.dof", cf->r.dof);
    if (!e) e = extra_num(law, "fit.closure.chi2_dof", cf->r.dof > 0 ? cf->r.chi2 / cf->r.dof : NAN);
    if (!e) e = extra_num(law, "fit.closure.blocks", (double)cf->r.n_blocks);
    if (!e) e = extra_num(law, "fit.closure.residuals", (double)cf->n_residuals);
    if (!e) e = extra_num(law, "fit.closure.phi_min", cf->r.phi_min);
    if (!e) e = extra_num(law, "fit.closure.phi_max", cf->r.phi_max);
    if (!e) e = extra_num(law, "fit.closure.error_floor", o->co.rel_floor);
    if (!e) e = extra_num(law, "fit.closure.iterations", (double)cf->r.iterations);
    if (!e) e = sf_law_set_extra(law, "fit.closure.start", cf->start_relations ? "relations" : "paper/--set");
    list_free(buf, sizeof buf, cf->r.is_free);
    if (!e) e = sf_law_set_extra(law, "fit.closure.free", buf[0] ? buf : "-");
    for (int i = 0; i < SF_LAW_N_PARAMS && !e; i++)
        for (int j = i + 1; j < SF_LAW_N_PARAMS && !e; j++)
            if (cf->r.is_free[i] && cf->r.is_free[j] && cf->r.sigma[i] > 0 && cf->r.sigma[j] > 0)
                e = extra_numf(law, cf->r.covariance[i][j] / (cf->r.sigma[i] * cf->r.sigma[j]), "correlation.closure.%s.%s",
                               sf_law_param_name(i), sf_law_param_name(j));
    if (cf->have_bs && !e) {
        e = extra_num(law, "bootstrap.closure.replicates", (double)cf->bs.n_ok);
        if (!e) e = extra_num(law, "bootstrap.closure.failed", (double)cf->bs.n_failed);
        if (!e) e = extra_num(law, "bootstrap.closure.units", (double)cf->bs.n_clusters);
        if (!e) e = sf_law_set_extra(law, "bootstrap.closure.strata", cf->bs.pooled ? "pooled" : "group");
        for (int i = 0; i < SF_LAW_N_PARAMS && !e; i++) {
            if (!cf->r.is_free[i]) continue;
            const char *pn = sf_law_param_name(i);
            e = extra_numf(law, cf->bs.median[i], "bootstrap.closure.%s.median", pn);
            if (!e) e = extra_numf(law, cf->bs.sd[i], "bootstrap.closure.%s.sd", pn);
            if (!e) e = extra_numf(law, cf->bs.p16[i], "bootstrap.closure.%s.p16", pn);
            if (!e) e = extra_numf(law, cf->bs.p84[i], "bootstrap.closure.%s.p84", pn);
        }
    }
    return e;
}

static enum sf_err closure_error_extras(struct sf_law *law, const struct sf_fit_closure_error *ce, const char *prefix)
{
    static const char *const q[3] = {"J", "mu", "Theta"};
    enum sf_err e = extra_numf(law, (double)ce->n, "%s.blocks", prefix);
    if (!e) e = extra_numf(law, ce->phi_min, "%s.phi_min", prefix);
    if (!e) e = extra_numf(law, ce->phi_max, "%s.phi_max", prefix);
    for (int k = 0; k < 3 && !e; k++) {
        e = extra_numf(law, ce->rms[k], "%s.rms_log10_%s", prefix, q[k]);
        if (!e) e = extra_numf(law, ce->max[k], "%s.max_log10_%s", prefix, q[k]);
        if (!e) e = extra_numf(law, ce->mean[k], "%s.mean_log10_%s", prefix, q[k]);
    }
    if (!e) e = extra_numf(law, (double)ce->n_clamped, "%s.clamped", prefix);
    if (!e) e = extra_numf(law, (double)ce->n_gap, "%s.gap", prefix);
    return e;
}

static void closure_error_line(const char *what, const struct sf_fit_closure_error *ce)
{
    sf_log_info("%s: closure error on %zu blocks (phi %.4g-%.4g): rms log10 J %.3g (max %.3g at phi %.4g), mu %.3g (max "
                "%.3g at %.4g), Theta %.3g (max %.3g at %.4g)%s%s", what, ce->n, ce->phi_min, ce->phi_max, ce->rms[0],
                ce->max[0], ce->phi_at_max[0], ce->rms[1], ce->max[1], ce->phi_at_max[1], ce->rms[2], ce->max[2],
                ce->phi_at_max[2], ce->n_clamped ? "; clamped (phi >= phi_J - 1e-4 or F2 <= 0): " : "",
                ce->n_clamped ? "yes" : "");
}

/* Whatever the objective: the written law's closure error (overall and per
 * group), each relation's own residual under the written law, and the shape
 * of the closure's mu(phi) over the data window; to the law file and stderr. */
static enum sf_err closure_report(const struct options *o, const struct group *gs, int ng, const struct fitted *fr,
                                  const struct blocks *set, int unit, struct sf_law *law)
{
    (void)fr;
    struct sf_fit_closure_error ce;
    enum sf_err e = sf_fit_closure_error_eval(law, set->b, set->n, -1, &ce);
    if (e) {
        sf_log_warn("the written law has no closure (%s): no closure error reported", sf_err_message());
        return sf_law_set_extra(law, "closure_error", "undefined: the law has no closure");
    }
    if (!ce.n) return SF_OK;
    e = closure_error_extras(law, &ce, "closure_error");
    closure_error_line("law", &ce);
    if (ce.n_clamped)
        sf_log_warn("%zu block%s at or above the law's phi_J - 1e-4 = %.6g (or where F2 <= 0): the closure is evaluated "
                    "at its clamp there; their error is finite and counted", ce.n_clamped, ce.n_clamped == 1 ? "" : "s",
                    law->value[SF_LAW_PHI_J] - 1e-4);
    for (int g = 0; g < ng && !e; g++) {
        struct sf_fit_closure_error cg;
        e = sf_fit_closure_error_eval(law, set->b, set->n, g, &cg);
        if (e || !cg.n) continue;
        char prefix[64], what[512];
        snprintf(prefix, sizeof prefix, "closure_error.group.%d", g + 1);
        e = closure_error_extras(law, &cg, prefix);
        snprintf(what, sizeof what, "group %d (%s)", g + 1, gs[g].file);
        if (ng > 1) closure_error_line(what, &cg);
    }
    /* each relation's own residual under the written law */
    for (int rel = SF_FIT_REL1; rel <= SF_FIT_REL3 && !e; rel++) {
        double v[SF_FIT_MAX_PARAMS];
        for (int k = 0; k < sf_fit_relation_n_params(rel); k++) v[k] = law->value[sf_fit_param_law_index(rel, k)];
        size_t cnt = 0;
        double Js = law->value[SF_LAW_J_SWITCH];
        double chi2 = sf_fit_relation_chi2(rel, v, Js, law->continuous, set->b, set->n, unit, &cnt);
        double sc = sf_fit_score(rel, v, Js, law->continuous, set->b, set->n, -1, unit, NULL);
        const char *rn = sf_fit_relation_name(rel);
        e = extra_numf(law, cnt ? chi2 / (double)cnt : NAN, "residual.%s.chi2_per_block", rn);
        if (!e) e = extra_numf(law, sc, "residual.%s.collapse", rn);
        sf_log_verbose("law: relation (%s)'s own residual: chi2/block %.4g, collapse %.4g", rn, cnt ? chi2 / (double)cnt : NAN, sc);
    }
    /* mu(phi) of the closure over the data window */
    struct sf_closure c;
    if (!e && sf_closure_init(&c, law, law->continuous) == SF_OK) {
        double ephi[16], emu[16];
        int emax[16];
        int ne = sf_closure_mu_extrema(&c, ce.phi_min, ce.phi_max, 16, ephi, emu, emax);
        char buf[512] = "";
        size_t len = 0;
        for (int i = 0; i < ne && len < sizeof buf; i++)
            len += (size_t)snprintf(buf + len, sizeof buf - len, "%s%s %.6g %.6g", i ? "," : "", emax[i] ? "max" : "min",
                                    ephi[i], emu[i]);
        e = sf_law_set_extra(law, "closure.mu_monotone_on_data", ne ? "0" : "1");
        if (!e) e = sf_law_set_extra(law, "closure.mu_extrema_on_data", ne ? buf : "-");
        if (ne) sf_log_info("law: the closure's mu(phi) is not monotone on the data's phi %.4g-%.4g: %s", ce.phi_min, ce.phi_max, buf);
        else sf_log_info("law: the closure's mu(phi) is monotone on the data's phi %.4g-%.4g", ce.phi_min, ce.phi_max);
    }
    (void)o;
    return e;
}

static enum sf_err write_law(const struct options *o, struct sf_law *law)
{
    struct sf_outfile of;
    enum sf_err e = sf_outfile_open(&of, o->output);
    if (e) return e;
    e = sf_law_write(of.fp, law);
    if (e) { sf_outfile_abort(&of); return e; }
    return sf_outfile_commit(&of);
}

static const char *space_name(enum sf_fit_relation r) { return sf_fit_relation_space(r); }

static enum sf_err fill_law(const struct options *o, struct group *gs, int ng, const struct fitted *fr,
                            const struct closure_fit *cf, const size_t excluded[EX_N], size_t n_used, int unit,
                            const char *boot_unit, struct sf_law *law)
{
    enum sf_err e = SF_OK;
    /* parameter values: paper, then --set, then the fits */
    for (int i = 0; i < SF_LAW_N_PARAMS; i++)
        if (o->set_given[i]) law->value[i] = o->set_value[i];
    law->value[SF_LAW_J_SWITCH] = o->fo.J_switch;
    law->continuous = o->fo.continuous;
    for (int rel = SF_FIT_REL1; rel <= SF_FIT_REL3 && !cf->done; rel++) {
        const struct fitted *f = &fr[rel];
        if (!f->done) continue;
        int np = f->r.n_params;
        for (int k = 0; k < np; k++) {
            int li = sf_fit_param_law_index(rel, k);
            law->value[li] = f->r.value[k];
            law->sigma[li] = o->sigma_bootstrap && f->have_bs && f->r.is_free[k] ? f->bs.sd[k] : f->r.sigma[k];
            for (int j = 0; j < np; j++) {
                int lj = sf_fit_param_law_index(rel, j);
                double c = f->r.covariance[k][j];
                if (o->sigma_bootstrap && f->have_bs && f->r.sigma[k] > 0 && f->r.sigma[j] > 0)
                    c *= f->bs.sd[k] * f->bs.sd[j] / (f->r.sigma[k] * f->r.sigma[j]);
                law->covariance[li][lj] = c;
            }
        }
        if (rel == SF_FIT_REL2) {
            law->value[SF_LAW_J_SWITCH] = f->r.J_switch;
            if (f->r.J_switch_fitted && f->have_bs) law->sigma[SF_LAW_J_SWITCH] = f->bs.sd[np];
        }
    }
    if (cf->done) {
        /* the closure fit's constants, with its (or its bootstrap's) covariance */
        int bs = o->sigma_bootstrap && cf->have_bs;
        for (int i = 0; i < SF_LAW_N_PARAMS; i++) {
            law->value[i] = cf->r.value[i];
            law->sigma[i] = cf->r.is_free[i] ? (bs ? cf->bs.sd[i] : cf->r.sigma[i]) : 0.0;
            for (int j = 0; j < SF_LAW_N_PARAMS; j++)
                law->covariance[i][j] = cf->r.is_free[i] && cf->r.is_free[j] ? (bs ? cf->bs.covariance[i][j]
                                                                                  : cf->r.covariance[i][j]) : 0.0;
        }
    }
    /* knobs */
    char buf[512];
    if (!e) e = sf_law_set_extra(law, "objective", objective_names[o->objective]);
    if (!e && o->objective == OBJ_CLOSURE) e = extra_num(law, "option.error_floor", o->co.rel_floor);
    if (!e) e = extra_num(law, "option.hom_error_floor", o->co.rel_floor);
    if (!e) e = extra_num(law, "option.phi_floor", o->phi_floor);
    if (!e) e = sf_law_set_extra(law, "option.fit", o->fit_text);
    if (!e) e = sf_law_set_extra(law, "option.free", o->free_text[0] ? o->free_text : "-");
    if (!e) e = sf_law_set_extra(law, "option.fix", o->fix_text[0] ? o->fix_text : "-");
    if (!e) e = sf_law_set_extra(law, "option.continuous", o->fo.continuous ? "1" : "0");
    if (!e) e = sf_law_set_extra(law, "option.mu", o->mu_column);
    if (!e) e = sf_law_set_extra(law, "option.use", use_names[o->use]);
    if (!e) e = extra_num(law, "option.shear_snr", o->shear_snr);
    if (!e) e = sf_law_set_extra(law, "option.weights", unit ? "unit" : "errors (effective variance)");
    if (!e) e = sf_law_set_extra(law, "option.covariance",
                                 unit || o->fo.scale_covariance ? "jacobian, scaled by chi2/dof" : "jacobian");
    if (!e) e = sf_law_set_extra(law, "option.sigma", o->sigma_bootstrap ? "bootstrap" : "jacobian");
    snprintf(buf, sizeof buf, "%ld", o->n_boot);
    if (!e) e = sf_law_set_extra(law, "option.bootstrap", buf);
    snprintf(buf, sizeof buf, "%" PRIu64, o->seed);
    if (!e) e = sf_law_set_extra(law, "option.seed", buf);
    if (!e) e = sf_law_set_extra(law, "option.bootstrap_unit", boot_unit);
    if (!e) e = sf_law_set_extra(law, "solver", "gsl_multifit_nlinear trust region (levenberg-marquardt), central differences");
    /* blocks */
    size_t n_ex = 0;
    for (int k = 0; k < EX_N; k++) n_ex += excluded[k];
    snprintf(buf, sizeof buf, "%zu", n_used);
    if (!e) e = sf_law_set_extra(law, "blocks.used", buf);
    snprintf(buf, sizeof buf, "%zu", n_ex);
    if (!e) e = sf_law_set_extra(law, "blocks.excluded", buf);
    for (int k = 0; k < EX_N && !e; k++) {
        snprintf(buf, sizeof buf, "%zu", excluded[k]);
        e = extra_fmt(law, buf, "excluded.%s", exclusion_names[k]);
    }
    /* groups */
    for (int g = 0; g < ng && !e; g++) {
        e = extra_fmt(law, gs[g].file, "group.%d.file", g + 1);
        if (!e) e = extra_fmt(law, gs[g].homogeneous ? "homogeneous" : "inhomogeneous", "group.%d.kind", g + 1);
        if (!e) e = extra_fmt(law, gs[g].flow, "group.%d.flow", g + 1);
        if (!e) e = extra_numf(law, gs[g].phi_mean, "group.%d.phi_mean", g + 1);
        if (!e) e = extra_numf(law, gs[g].Ly, "group.%d.Ly", g + 1);
        if (!e) e = extra_numf(law, (double)gs[g].n_used, "group.%d.blocks", g + 1);
    }
    if (cf->done && !e) e = closure_fit_extras(o, cf, law);
    /* per relation */
    for (int rel = 0; rel < SF_FIT_N_RELATIONS && !e; rel++) {
        const struct fitted *f = &fr[rel];
        const char *rn = sf_fit_relation_name(rel);
        if (!f->done) continue;
        int np = f->r.n_params;
        e = extra_fmt(law, space_name(rel), "fit.%s.space", rn);
        if (!e) e = extra_numf(law, f->r.chi2, "fit.%s.chi2", rn);
        if (!e) e = extra_numf(law, f->r.dof, "fit.%s.dof", rn);
        if (!e) e = extra_numf(law, f->r.dof > 0 ? f->r.chi2 / f->r.dof : NAN, "fit.%s.chi2_dof", rn);
        if (!e) e = extra_numf(law, f->r.phi_min, "fit.%s.phi_min", rn);
        if (!e) e = extra_numf(law, f->r.phi_max, "fit.%s.phi_max", rn);
        if (!e && f->r.n_undefined) e = extra_numf(law, (double)f->r.n_undefined, "fit.%s.blocks_rhs_undefined", rn);
        if (!e) e = extra_numf(law, (double)f->r.n_blocks, "fit.%s.blocks", rn);
        if (!e) e = extra_numf(law, (double)f->r.iterations, "fit.%s.iterations", rn);
        buf[0] = '\0';
        for (int k = 0; k < np; k++)
            if (f->r.is_free[k]) cat_list(buf, sizeof buf, sf_fit_param_name(rel, k));
        if (f->r.J_switch_fitted) cat_list(buf, sizeof buf, "J_switch");
        if (!e) e = extra_fmt(law, buf[0] ? buf : "-", "fit.%s.free", rn);
        if (rel >= SF_FIT_MU_POWER)
            for (int k = 0; k < np && !e; k++) {
                e = extra_numf(law, f->r.value[k], "%s.%s", rn, sf_fit_param_name(rel, k));
                if (!e) e = extra_numf(law, o->sigma_bootstrap && f->have_bs ? f->bs.sd[k] : f->r.sigma[k], "%s.%s.sigma", rn,
                                       sf_fit_param_name(rel, k));
            }
        for (int k = 0; k < np && !e; k++)
            for (int j = k + 1; j < np && !e; j++)
                if (f->r.is_free[k] && f->r.is_free[j] && f->r.sigma[k] > 0 && f->r.sigma[j] > 0)
                    e = extra_numf(law, f->r.covariance[k][j] / (f->r.sigma[k] * f->r.sigma[j]), "correlation.%s.%s.%s", rn,
                                   sf_fit_param_name(rel, k), sf_fit_param_name(rel, j));
        if (rel >= SF_FIT_MU_POWER && !e)
            for (int k = 0; k < np && !e; k++)
                for (int j = k + 1; j < np && !e; j++)
                    if (f->r.is_free[k] && f->r.is_free[j])
                        e = extra_numf(law, o->sigma_bootstrap && f->have_bs ? f->bs.covariance[k][j] : f->r.covariance[k][j],
                                       "%s.covariance.%s.%s", rn, sf_fit_param_name(rel, k), sf_fit_param_name(rel, j));
        if (!e) e = extra_numf(law, f->r.score, "collapse.%s", rn);
        for (int g = 0; g < ng && !e; g++) {
            size_t cnt;
            double s = sf_fit_score(rel, f->r.value, f->r.J_switch, o->fo.continuous, f->set->b, f->set->n, g, unit, &cnt);
            if (cnt) e = extra_numf(law, s, "collapse.%s.group.%d", rn, g + 1);
        }
        if (f->have_bs && !e) {
            e = extra_numf(law, (double)f->bs.n_ok, "bootstrap.%s.replicates", rn);
            if (!e) e = extra_numf(law, (double)f->bs.n_failed, "bootstrap.%s.failed", rn);
            if (!e) e = extra_numf(law, (double)f->bs.n_clusters, "bootstrap.%s.units", rn);
            if (!e) e = extra_fmt(law, f->bs.pooled ? "pooled" : "group", "bootstrap.%s.strata", rn);
            for (int k = 0; k < f->bs.n_stats && !e; k++) {
                const char *pn = k < np ? sf_fit_param_name(rel, k) : "J_switch";
                if (k < np && !f->r.is_free[k]) continue;
                e = extra_numf(law, f->bs.median[k], "bootstrap.%s.%s.median", rn, pn);
                if (!e) e = extra_numf(law, f->bs.sd[k], "bootstrap.%s.%s.sd", rn, pn);
                if (!e) e = extra_numf(law, f->bs.p16[k], "bootstrap.%s.%s.p16", rn, pn);
                if (!e) e = extra_numf(law, f->bs.p84[k], "bootstrap.%s.%s.p84", rn, pn);
            }
        }
    }
    return e;
}

/* collapse table: per block, both sides of relations (1)-(3) under the law */
static enum sf_err write_collapse(const struct options *o, struct group *gs, int ng, const struct blocks *all,
                                  const struct sf_law *law, int unit)
{
    struct sf_table_out of;
    enum sf_err e = sf_table_out_open(&of, o->collapse, "collapse");
    if (e) return e;
    FILE *fp = of.fp;
    sf_table_write_magic(fp);
    struct sf_table head = {0}; /* the header, collected, then written */
    e = sf_table_add_meta(&head, "kind", "collapse");
    if (!e) e = sf_table_add_history(&head, law->history, 0, NULL); /* the law's history ends with this fit */
    for (int i = 0; !e && i < SF_LAW_N_PARAMS; i++)
        e = sf_table_add_metaf(&head, "law", "%s %.17g +- %.17g", sf_law_param_name(i), law->value[i], law->sigma[i]);
    if (!e) e = sf_table_add_meta(&head, "continuous", law->continuous ? "1" : "0");
    if (!e) e = sf_table_add_meta(&head, "mu_column", o->mu_column);
    if (!e) e = sf_table_add_meta(&head, "relation.1", "lhs1 = J/mu, rhs1 = alpha (phi_J - phi)^2 (plot against phi)");
    if (!e) e = sf_table_add_meta(&head, "relation.2", "lhs2 = Theta^a mu^b, rhs2 = beta J^n1 or vartheta J^n2 (plot against J)");
    if (!e) e = sf_table_add_meta(&head, "relation.3", "lhs3 = J/(Theta^p mu^q), rhs3 = F2(phi) (plot against phi)");
    for (int g = 0; !e && g < ng; g++) {
        char pm[32] = "-", ly[32] = "-";
        if (isfinite(gs[g].phi_mean)) snprintf(pm, sizeof pm, "%.17g", gs[g].phi_mean);
        if (isfinite(gs[g].Ly)) snprintf(ly, sizeof ly, "%.17g", gs[g].Ly);
        e = sf_table_add_metaf(&head, "group", "%d file %s kind %s flow %s phi_mean %s Ly %s blocks %zu", g + 1,
                               gs[g].file, gs[g].homogeneous ? "homogeneous" : "inhomogeneous", gs[g].flow, pm, ly,
                               gs[g].n_used);
    }
    if (!e) sf_table_write_header(fp, &head);
    sf_table_free(&head);
    if (e) {
        sf_table_out_abort(&of);
        return e;
    }
    static const char *const names[] = {"group", "homogeneous", "group_phi_mean", "group_Ly", "y", "phi", "J", "mu",
                                        "Theta", "lhs1", "rhs1", "lhs2", "rhs2", "branch2", "lhs3", "rhs3"};
    static const char *const units[] = {"-", "-", "-", "a", "a", "-", "-", "-", "-", "-", "-", "-", "-", "-", "-", "-"};
    enum { NC = sizeof names / sizeof *names };
    sf_table_write_columns(fp, NC, names, units);
    double v[3][SF_FIT_MAX_PARAMS];
    for (int rel = 0; rel < 3; rel++)
        for (int k = 0; k < sf_fit_relation_n_params(rel); k++) v[rel][k] = law->value[sf_fit_param_law_index(rel, k)];
    double Js = law->value[SF_LAW_J_SWITCH];
    for (size_t i = 0; i < all->n; i++) {
        const struct sf_fit_block *b = &all->b[i];
        const struct group *g = &gs[b->group];
        double row[NC], ll, lr, s;
        row[0] = b->group + 1;
        row[1] = g->homogeneous;
        row[2] = g->phi_mean;
        row[3] = g->Ly;
        row[4] = sf_table_get(&g->t, all->row[i], g->c_y);
        row[5] = b->phi; row[6] = b->J; row[7] = b->mu; row[8] = b->Theta;
        for (int rel = 0; rel < 3; rel++) {
            int col = rel == 0 ? 9 : rel == 1 ? 11 : 14;
            sf_fit_sides(rel, v[rel], Js, law->continuous, b, unit, &ll, &lr, &s);
            row[col] = exp(ll);
            row[col + 1] = exp(lr);
        }
        double r1 = log(v[1][0]) + v[1][4] * log(b->J), r2 = log(v[1][1]) + v[1][5] * log(b->J);
        row[13] = law->continuous ? (r1 >= r2 ? 1 : 2) : (b->J > Js ? 1 : 2);
        sf_table_write_row(fp, NC, row);
    }
    return sf_table_out_commit(&of);
}

static void report(const struct fitted *f, enum sf_fit_relation rel)
{
    char line[1024];
    size_t len = (size_t)snprintf(line, sizeof line, "%s %s (%s space, %zu blocks, phi %.4g-%.4g):",
                                  rel < SF_FIT_MU_POWER ? "relation" : "law", sf_fit_relation_name(rel), space_name(rel),
                                  f->r.n_blocks, f->r.phi_min, f->r.phi_max);
    for (int k = 0; k < f->r.n_params && len < sizeof line; k++)
        if (f->r.is_free[k])
            len += (size_t)snprintf(line + len, sizeof line - len, " %s = %.6g +- %.2g", sf_fit_param_name(rel, k),
                                    f->r.value[k], f->r.sigma[k]);
    if (f->r.J_switch_fitted && len < sizeof line)
        len += (size_t)snprintf(line + len, sizeof line - len, " J_switch = %.4g", f->r.J_switch);
    if (len < sizeof line)
        snprintf(line + len, sizeof line - len, "; chi2/dof %.4g, collapse %.4g", f->r.dof > 0 ? f->r.chi2 / f->r.dof : NAN,
                 f->r.score);
    sf_log_info("%s", line);
}

static int run(void *opts)
{
    struct options o = *(const struct options *)opts;

    struct sf_law law;
    sf_law_paper(&law);
    enum sf_err e = SF_OK;
    if (o.law_paper || o.law_file) {
        if (o.law_file) {
            sf_law_free(&law);
            e = sf_law_read(o.law_file, &law);
            if (e) return sf_log_fail(e);
            struct sf_frame f;
            sf_frame_init(&f);
            f.history = law.history;
            law.history = NULL;
            e = sf_frame_history_command(&f, sf_tool_argc(), sf_tool_argv());
            law.history = f.history;
            f.history = NULL;
            sf_frame_free(&f);
        } else {
            e = build_history(NULL, 0, &law.history);
            if (!e) e = sf_law_set_extra(&law, "source", "Bhowmik & Ness, arXiv 2308.08402, published constants");
        }
        if (!e) e = write_law(&o, &law);
        if (!e && !o.output) e = sf_io_close_stdout();
        sf_law_free(&law);
        return e ? sf_log_fail(e) : 0;
    }

    char *stdin_name[] = {"-"};
    char **inputs = o.n_inputs ? o.inputs : stdin_name;
    int ng = o.n_inputs ? o.n_inputs : 1;
    struct group *gs = calloc((size_t)ng, sizeof *gs);
    struct blocks all = {0}, rel_set = {0}, hom_set = {0};
    struct fitted fr[SF_FIT_N_RELATIONS];
    memset(fr, 0, sizeof fr);
    size_t excluded[EX_N] = {0};
    int n_read = 0;
    if (!gs) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto out; }
    for (int k = 0; k < ng && !e; k++) {
        e = read_group(inputs[k], o.mu_column, &gs[k]);
        n_read = k + 1;
    }
    if (e) goto out;

    /* weights: unit when asked, or when some table has no usable errors */
    int unit = o.fo.unit_weights, any_real = 0;
    for (int k = 0; k < ng && !unit; k++) {
        const struct sf_table *t = &gs[k].t;
        const char *missing = !column_usable(t, gs[k].c_J_err)    ? "J_err"
                              : !column_usable(t, gs[k].c_mu_err) ? "mu_err"
                              : !column_usable(t, gs[k].c_Th_err) ? "Theta_err"
                                                                  : NULL;
        if (missing) {
            sf_log_warn("%s: no usable '%s' column: fitting with unit weights (covariance scaled by chi2/dof)", gs[k].file,
                        missing);
            unit = 1;
        }
    }
    for (int k = 0; k < ng; k++) any_real |= gs[k].c_real >= 0;
    int by_real = o.boot_unit == BOOT_REALIZATION || (o.boot_unit == BOOT_AUTO && any_real);
    if (o.boot_unit == BOOT_REALIZATION && !any_real) {
        e = sf_err_set(SF_ERR_USAGE, "--bootstrap-unit realization: no input table has a 'realization' column");
        goto out;
    }
    o.fo.unit_weights = unit;
    o.fo.hom_floor = o.co.rel_floor;
    o.fo.phi_floor = o.phi_floor;
    o.co.unit_weights = unit;
    o.co.scale_covariance = o.fo.scale_covariance;
    e = collect(gs, ng, &o, unit, by_real, &all, excluded);
    if (e) goto out;
    size_t n_ex = 0;
    for (int k = 0; k < EX_N; k++) n_ex += excluded[k];
    if (n_ex) {
        char detail[512] = "";
        size_t len = 0;
        for (int k = 0; k < EX_N; k++)
            if (excluded[k] && len < sizeof detail)
                len += (size_t)snprintf(detail + len, sizeof detail - len, "%s%s %zu", len ? ", " : "", exclusion_names[k],
                                        excluded[k]);
        sf_log_info("%zu of %zu blocks excluded (%s)", n_ex, n_ex + all.n, detail);
    }
    /* block sets: relations 1-3 (by --use) and the homogeneous laws */
    rel_set.b = calloc(all.n ? all.n : 1, sizeof *rel_set.b);
    hom_set.b = calloc(all.n ? all.n : 1, sizeof *hom_set.b);
    if (!rel_set.b || !hom_set.b) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto out; }
    int any_hom = 0;
    for (size_t i = 0; i < all.n; i++) {
        int h = gs[all.b[i].group].homogeneous;
        any_hom |= h;
        if (o.use == USE_ALL || (o.use == USE_HOMOGENEOUS) == (h != 0)) rel_set.b[rel_set.n++] = all.b[i];
        if (h) hom_set.b[hom_set.n++] = all.b[i];
    }
    for (int rel = SF_FIT_MU_POWER; rel < SF_FIT_N_RELATIONS; rel++) {
        if (o.fit[rel] == 2 && !hom_set.n) o.fit[rel] = 0;
        if (o.fit[rel] == 1 && !hom_set.n) {
            e = sf_err_set(SF_ERR_USAGE, "--fit %s: no blocks from a homogeneous table (header 'kind homogeneous')",
                           sf_fit_relation_name(rel));
            goto out;
        }
    }
    if (!any_hom) sf_log_verbose("no homogeneous table: homogeneous laws not fitted");

    const char *boot_unit = by_real ? "realization" : "block";
    for (int rel = 0; rel < SF_FIT_N_RELATIONS && !e; rel++) {
        if (!o.fit[rel]) continue;
        struct blocks *set = rel >= SF_FIT_MU_POWER ? &hom_set : &rel_set;
        fr[rel].set = set;
        e = sf_fit_relation_fit(rel, set->b, set->n, &o.fo, &fr[rel].r);
        if (e && o.objective == OBJ_CLOSURE && rel <= SF_FIT_REL3 && e != SF_ERR_NOMEM) {
            /* the closure fit does not need it: it then starts from the paper's (or --set) values only */
            sf_log_warn("%s (the closure fit goes on without this relation's constants as a start)", sf_err_message());
            e = SF_OK;
            continue;
        }
        if (e) break;
        fr[rel].done = 1;
        if (o.n_boot > 0) {
            e = sf_fit_bootstrap_run(rel, set->b, set->n, &o.fo, &fr[rel].r, (size_t)o.n_boot, o.seed + (uint64_t)rel,
                                     &fr[rel].bs);
            if (e) break;
            fr[rel].have_bs = 1;
            if (fr[rel].bs.pooled)
                sf_log_info("%s bootstrap: every table holds one unit: the %zu units are resampled across tables",
                            sf_fit_relation_name(rel), fr[rel].bs.n_clusters);
            else if (fr[rel].bs.n_clusters < 10 * (size_t)ng)
                sf_log_warn("relation %s: only %zu bootstrap units (%s) in %d group%s: the bootstrap spread is coarse "
                            "(try --bootstrap-unit block)", sf_fit_relation_name(rel), fr[rel].bs.n_clusters,
                            by_real ? "realizations" : "blocks", ng, ng == 1 ? "" : "s");
            if (fr[rel].bs.n_failed)
                sf_log_warn("relation %s: %zu of %ld bootstrap replicates failed to fit and were dropped",
                            sf_fit_relation_name(rel), fr[rel].bs.n_failed, o.n_boot);
        }
        report(&fr[rel], rel);
        if (rel == SF_FIT_REL1 && fr[rel].r.n_undefined)
            sf_log_warn("relation (1): %zu block%s at or above the fitted phi_J = %.6g (densest phi = %.6g): fitted in the "
                        "sqrt form, they only add residual; left out of the collapse score",
                        fr[rel].r.n_undefined, fr[rel].r.n_undefined == 1 ? "" : "s", fr[rel].r.value[1], fr[rel].r.phi_max);
    }
    if (e) goto out;
    struct closure_fit cf;
    memset(&cf, 0, sizeof cf);
    if (o.objective == OBJ_CLOSURE) {
        e = run_closure_fit(&o, fr, &rel_set, ng, by_real, &cf);
        if (e) goto out;
    }
    e = build_history(gs, ng, &law.history);
    if (!e) e = fill_law(&o, gs, ng, fr, &cf, excluded, all.n, unit, boot_unit, &law);
    if (!e) e = closure_report(&o, gs, ng, fr, &rel_set, unit, &law);
    if (!e) e = write_law(&o, &law);
    if (!e && o.collapse) e = write_collapse(&o, gs, ng, &all, &law, unit);
    if (!e && !o.output) e = sf_io_close_stdout();
out:
    for (int k = 0; k < n_read; k++) sf_table_free(&gs[k].t);
    free(gs);
    free(all.b);
    free(all.row);
    free(rel_set.b);
    free(hom_set.b);
    sf_law_free(&law);
    return e ? sf_log_fail(e) : 0;
}

int main(int argc, char **argv)
{
    static const struct sf_tool_desc tool = {"sf-fit", "o:c:f:b:s:", longopts, usage, option, check, run, 0};
    struct options o;
    set_defaults(&o);
    return sf_tool_main(&tool, &o, argc, argv);
}
