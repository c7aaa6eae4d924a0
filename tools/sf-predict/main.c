/* sf-predict: steady profiles phi, J, mu, Theta, u and the forcing amplitude
 * Lambda of a periodic forcing from a scaling law alone. The options and
 * their checks; the work is the library's (common/sf_predict_session.h). */
#include "sf_predict_session.h"
#include "sf_err.h"
#include "sf_parse.h"
#include "sf_tool.h"

#include <getopt.h>
#include <gsl/gsl_errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "sf-predict"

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
            sf_predict_forcing_names(names, sizeof names, "|"));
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
    struct sf_predict_request *o = opts;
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
        if (!strcmp(optarg, "flow")) o->formulation = SF_PREDICT_FORM_FLOW;
        else if (!strcmp(optarg, "paper")) o->formulation = SF_PREDICT_FORM_PAPER;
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
        e = sf_predict_parse_model_error(optarg, o->model_err);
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
    struct sf_predict_request *o = opts;
    if (n_operands) sf_tool_problem(sf_err_set(SF_ERR_USAGE, "%s: unexpected operand", operands[0]));
    if (!o->have_tol) o->tol = 1e-9;
    if (o->formulation == SF_PREDICT_FORM_PAPER) {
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

static int run(void *opts)
{
    struct sf_predict_request o = *(struct sf_predict_request *)opts;
    gsl_set_error_handler_off();
    sf_tool_catch_signals();
    o.argc = sf_tool_argc();
    o.argv = sf_tool_argv();
    struct sf_predict_session s;
    enum sf_err e = sf_predict_session_run(&o, &s);
    /* every solution is written as soon as the solve has found them, whatever follows */
    if (o.all_solutions && s.all.phi && sf_predict_session_write_all(&s, o.all_solutions)) sf_log_fail(SF_ERR_IO);
    if (!e && o.derive) e = sf_predict_session_write_forcing(&s, o.output);
    else if (!e) {
        if (o.comparison) e = sf_predict_session_write_comparison(&s, o.comparison);
        if (!e) e = sf_predict_session_write(&s, o.output);
    }
    sf_predict_session_free(&s);
    if (e) return sf_log_fail(e);
    return o.derive ? 0 : sf_tool_exit_stdout();
}

int main(int argc, char **argv)
{
    static const struct sf_tool_desc tool = {PROG, "l:f:L:p:w:d:c:s:t:o:", longopts, usage, option, check, run, 0};
    struct sf_predict_request o;
    sf_predict_request_default(&o);
    return sf_tool_main(&tool, &o, argc, argv);
}
