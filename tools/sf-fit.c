/* sf-fit: fit the Bhowmik–Ness scaling relations (SPEC §5.1) and the
 * homogeneous laws to sf-bin profile tables; write a law file (man sf-law.5)
 * with uncertainties and collapse scores, and a collapse table. */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sf_err.h"
#include "sf_fit.h"
#include "sf_fit_session.h"
#include "sf_frame.h"
#include "sf_io.h"
#include "sf_law.h"
#include "sf_parse.h"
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


struct options {
    const char *output, *collapse;
    int law_paper;
    const char *law_file; /* --law FILE: read, validate, write back */
    int fit_given, objective_given; /* --fit, --objective seen */
    struct sf_fit_request q; /* the rest: what sf_fit_session_run is asked */
};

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
    if (!strcmp(item, "none")) { memset(o->q.fit, 0, sizeof o->q.fit); return 0; }
    if (!strcmp(item, "hom")) {
        for (int r = SF_FIT_MU_POWER; r < SF_FIT_N_RELATIONS; r++) o->q.fit[r] = 1;
        return 0;
    }
    for (int r = 0; r < SF_FIT_N_RELATIONS; r++)
        if (!strcmp(item, sf_fit_relation_name(r))) { o->q.fit[r] = 1; return 0; }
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
            o->q.co.free_param[law_index(item)] = 1;
            if (!strcmp(item, "J_switch")) o->q.fo.free_J_switch = 1;
            else if (!find_rel_param(item, &r, &k)) o->q.fo.free_param[r][k] = 1;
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
            o->q.fo.free_param[r][k] = 0;
            o->q.co.free_param[law_index(item)] = 0;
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
    sf_fit_request_default(&o->q);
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
        if (!o->fit_given) { /* the first --fit replaces the default */
            memset(o->q.fit, 0, sizeof o->q.fit);
            o->q.fit_text[0] = '\0';
            o->fit_given = 1;
        }
        each_item(optarg, "--fit", add_fit, o);
        cat_list(o->q.fit_text, sizeof o->q.fit_text, optarg);
        break;
    case OPT_FREE:
        each_item(optarg, "--free", add_free, o);
        cat_list(o->q.free_text, sizeof o->q.free_text, optarg);
        break;
    case OPT_FIX:
        each_item(optarg, "--fix", add_fix, o);
        cat_list(o->q.fix_text, sizeof o->q.fix_text, optarg);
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
        if (!e) { o->q.set_value[idx] = v; o->q.set_given[idx] = 1; }
        break;
    }
    case OPT_CONTINUOUS: o->q.fo.continuous = 1; break;
    case OPT_MU:
        if (strcmp(optarg, "mu") && strcmp(optarg, "mu_inv")) {
            sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--mu: expected mu or mu_inv, got '%s'", optarg));
        } else o->q.mu_column = optarg;
        break;
    case OPT_USE: {
        int k = -1;
        for (int i = 0; i < 3; i++) if (!strcmp(optarg, sf_fit_use_name((enum sf_fit_use)i))) k = i;
        if (k < 0) sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--use: expected all, homogeneous or inhomogeneous, got '%s'", optarg));
        else o->q.use = (enum sf_fit_use)k;
        break;
    }
    case OPT_SHEAR_SNR: sf_tool_problem(sf_parse_double(optarg, 0, 1e6, "--shear-snr", &o->q.shear_snr)); break;
    case OPT_UNWEIGHTED: o->q.fo.unit_weights = 1; break;
    case OPT_SCALE: o->q.fo.scale_covariance = 1; break;
    case 'b': sf_tool_problem(sf_parse_long(optarg, 0, 1000000, "--bootstrap", &o->q.n_boot)); break;
    case OPT_BOOT_UNIT:
        if (!strcmp(optarg, "auto")) o->q.boot_unit = SF_FIT_BOOT_AUTO;
        else if (!strcmp(optarg, "realization")) o->q.boot_unit = SF_FIT_BOOT_REALIZATION;
        else if (!strcmp(optarg, "block")) o->q.boot_unit = SF_FIT_BOOT_BLOCK;
        else sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--bootstrap-unit: expected auto, realization or block, got '%s'", optarg));
        break;
    case 's': sf_tool_problem(sf_parse_u64(optarg, "--seed", &o->q.seed)); break;
    case OPT_SIGMA:
        if (!strcmp(optarg, "jacobian")) o->q.sigma_bootstrap = 0;
        else if (!strcmp(optarg, "bootstrap")) o->q.sigma_bootstrap = 1;
        else sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--sigma: expected jacobian or bootstrap, got '%s'", optarg));
        break;
    case OPT_OBJECTIVE:
        o->objective_given = 1;
        if (!strcmp(optarg, "closure")) o->q.objective = SF_FIT_OBJ_CLOSURE;
        else if (!strcmp(optarg, "relations")) o->q.objective = SF_FIT_OBJ_RELATIONS;
        else sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--objective: expected closure or relations, got '%s'", optarg));
        break;
    case OPT_ERROR_FLOOR: sf_tool_problem(sf_parse_double(optarg, 0, 10, "--error-floor", &o->q.co.rel_floor)); break;
    case OPT_PHI_FLOOR: sf_tool_problem(sf_parse_double(optarg, 0, 1, "--phi-floor", &o->q.phi_floor)); break;
    }
    return SF_OK;
}

static void check(void *opts, int n_operands, char **operands)
{
    struct options *o = opts;
    if (o->q.fo.continuous && o->q.fo.free_J_switch) {
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--free J_switch: not with --continuous (the branches then meet where they cross)"));
    }
    if (o->q.objective == SF_FIT_OBJ_CLOSURE) {
        /* the closure is a function of the three relations: all of them; by
         * default the objective is the closure only when they are all fitted */
        int all3 = o->q.fit[SF_FIT_REL1] && o->q.fit[SF_FIT_REL2] && o->q.fit[SF_FIT_REL3];
        if (!all3 && !o->objective_given) o->q.objective = SF_FIT_OBJ_RELATIONS;
        else if (!all3) {
            sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--objective closure: fits the law's three relations together; --fit must include 1, 2 and 3 "
                         "(or give --objective relations)"));
        }
    }
    if (o->q.sigma_bootstrap && o->q.n_boot < 2) {
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--sigma bootstrap: needs --bootstrap N with N >= 2"));
    }
    if ((o->law_paper || o->law_file) && n_operands)
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "%s: unexpected operand (--law reads no table)", operands[0]));
    o->q.inputs = operands;
    o->q.n_inputs = n_operands;
    o->q.argc = sf_tool_argc();
    o->q.argv = sf_tool_argv();
}

static enum sf_err write_law(const struct options *o, const struct sf_law *law)
{
    struct sf_outfile of;
    enum sf_err e = sf_outfile_open(&of, o->output);
    if (e) return e;
    e = sf_law_write(of.fp, law);
    if (e) { sf_outfile_abort(&of); return e; }
    return sf_outfile_commit(&of);
}

/* the law's history, then this command (--law paper: this command only) */
static enum sf_err add_command(char **history)
{
    struct sf_frame f;
    sf_frame_init(&f);
    f.history = *history;
    *history = NULL;
    enum sf_err e = sf_frame_history_command(&f, sf_tool_argc(), sf_tool_argv());
    *history = f.history;
    f.history = NULL;
    sf_frame_free(&f);
    return e;
}

static int run(void *opts)
{
    const struct options *o = opts;
    struct sf_law law;
    sf_law_paper(&law);
    enum sf_err e = SF_OK;
    if (o->law_paper || o->law_file) {
        if (o->law_file) {
            sf_law_free(&law);
            e = sf_law_read(o->law_file, &law);
            if (e) return sf_log_fail(e);
        }
        e = add_command(&law.history);
        if (!e && o->law_paper) e = sf_law_set_extra(&law, "source", "Bhowmik & Ness, arXiv 2308.08402, published constants");
        if (!e) e = write_law(o, &law);
    } else {
        struct sf_fit_session s;
        e = sf_fit_session_run(&o->q, &s, &law);
        if (!e) e = write_law(o, &law);
        if (!e && o->collapse) e = sf_fit_session_write_collapse(&s, &law, o->collapse);
        sf_fit_session_free(&s);
    }
    if (!e && !o->output) e = sf_io_close_stdout();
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
