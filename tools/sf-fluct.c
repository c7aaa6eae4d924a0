/* sf-fluct: add the local velocity fluctuation delta_u to every frame (SPEC §4). */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sf_bin.h"
#include "sf_io.h"
#include "sf_parse.h"
#include "sf_tool.h"

static void usage(FILE *fp)
{
    fprintf(fp,
            "usage: sf-fluct [options] [FILE]\n"
            "Add delta_u_i = |u_ix - u(y_i)| to every frame, where u is the mean u_x of the\n"
            "particles whose centres lie within +-epsilon of y_i in the same frame\n"
            "(periodic in y, Lees-Edwards aware). Reads FILE (stream, H5MD or LAMMPS dump)\n"
            "or stdin; writes the frames with fields delta_u and window_count.\n"
            "  -e, --epsilon E      window half-width [a] (default 0.1)\n"
            "  -x, --exclude-self   leave particle i out of its own window\n"
            "      --include-self   count particle i in its own window (default, paper-literal)\n"
            "  -c, --components N   1: delta_u is f64 x1 (x); 3: f64 x3 (x, y, z) (default 1)\n"
            "  -o, --output FILE    write FILE instead of stdout (.h5/.h5md: H5MD; .lammpstrj,\n"
            "                       .xyz: LAMMPS dump, extended XYZ)\n"
            "  -z, --gzip           gzip the output stream\n"
            "      --dt DT          LAMMPS dumps without ITEM: TIME: time = step x DT\n"
            SF_TOOL_COMMON_HELP);
}

struct options {
    struct sf_fluct_options fluct;
    const char *output, *input; /* NULL: stdout, stdin */
    int flags;                  /* SF_SINK_* */
};

static const struct option longopts[] = {
    {"epsilon", required_argument, 0, 'e'},
    {"exclude-self", no_argument, 0, 'x'},
    {"include-self", no_argument, 0, 'I'},
    {"components", required_argument, 0, 'c'},
    {"output", required_argument, 0, 'o'},
    {"gzip", no_argument, 0, 'z'},
    {"dt", required_argument, 0, 'T'},
    SF_TOOL_LONG_OPTIONS,
    {0, 0, 0, 0}};

static enum sf_err option(void *opts, int c, const char *arg)
{
    struct options *o = opts;
    long n;
    double dt;
    switch (c) {
    case 'e': return sf_parse_positive(arg, "--epsilon", &o->fluct.epsilon);
    case 'x': o->fluct.include_self = 0; return SF_OK;
    case 'I': o->fluct.include_self = 1; return SF_OK;
    case 'c':
        if (sf_parse_long(arg, 1, 3, "--components", &n) || (n != 1 && n != 3))
            return sf_err_set(SF_ERR_USAGE, "--components: expected 1 or 3, got '%s'", arg);
        o->fluct.n_components = (int)n;
        return SF_OK;
    case 'o': o->output = arg; return SF_OK;
    case 'z': o->flags |= SF_SINK_GZIP; return SF_OK;
    case 'T': {
        enum sf_err e = sf_parse_positive(arg, "--dt", &dt);
        if (!e) sf_lammps_set_timestep(dt);
        return e;
    }
    }
    return SF_OK;
}

static void check(void *opts, int n_operands, char **operands)
{
    struct options *o = opts;
    if (n_operands > 1) sf_tool_problem(sf_err_set(SF_ERR_USAGE, "%s: only one input file", operands[1]));
    o->input = n_operands ? operands[0] : NULL;
}

static int run(void *opts)
{
    const struct options *o = opts;
    const char *input = o->input, *output = o->output;
    const struct sf_fluct_options opt = o->fluct;
    int flags = o->flags;
    sf_tool_catch_signals();
    sf_tool_progress_upstream(input);

    struct sf_source *src = NULL;
    struct sf_sink *sink = NULL;
    struct sf_frame f;
    sf_frame_init(&f);
    enum sf_err e = sf_source_open(&src, input);
    if (e) return sf_log_fail(e);
    e = sf_sink_open(&sink, output, flags);
    if (e) { sf_source_close(src); return sf_log_fail(e); }
    size_t frames = 0, low = 0;
    double sum_n = 0;
    int interrupted = 0;
    double t_start = sf_tool_now();
    for (;;) {
        if (sf_tool_interrupted()) { interrupted = 1; break; }
        e = sf_source_next(src, &f);
        if (e == SF_EOF) { e = SF_OK; break; }
        if (e == SF_ERR_INTERRUPTED) { e = SF_OK; interrupted = 1; break; } /* inside a read */
        if (e) break;
        double mean_n;
        e = sf_bin_fluct(&f, &opt, &mean_n);
        if (e) { e = sf_err_wrap(e, "%s: frame %zu", sf_source_name(src), frames); break; }
        if (mean_n < 3) low++;
        sum_n += mean_n;
        e = sf_frame_history_command(&f, sf_tool_argc(), sf_tool_argv());
        if (!e) e = sf_sink_write(sink, &f);
        if (e) break;
        frames++;
        if (sf_tool_progress_due())
            sf_tool_progress("%zu frames, %.3g frames/s", frames, (double)frames / (sf_tool_now() - t_start + 1e-9));
    }
    sf_frame_free(&f);
    sf_source_close(src);
    if (e) {
        sf_sink_abort(sink);
        return sf_log_fail(e);
    }
    if (!frames && !interrupted) {
        sf_sink_abort(sink);
        sf_log_error("%s: no frames", input ? input : "<stdin>");
        return 1;
    }
    e = sf_sink_close(sink);
    if (e) return sf_log_fail(e);
    if (low) { /* one line for the whole input, saying what to change */
        double n_mean = sum_n / (double)frames, k = opt.include_self ? n_mean - 1 : n_mean;
        char hint[192] = "raise --epsilon (no window held another particle)";
        if (k > 0)
            snprintf(hint, sizeof hint, "--epsilon %.2g would hold about 6, as the paper's 0.1 a does in a 20 a x 20 a "
                     "cross-section", opt.epsilon * (opt.include_self ? 5 : 6) / k);
        sf_log_warn("%zu of %zu frames had a mean delta_u window count below 3 (mean %.3g with epsilon %g a): "
                    "delta_u is biased low by about 1/n; %s", low, frames, n_mean, opt.epsilon, hint);
    }
    sf_log_verbose("%zu frames, epsilon %g, self %s, mean window count %.4g", frames, opt.epsilon,
                   opt.include_self ? "included" : "excluded", frames ? sum_n / (double)frames : 0.0);
    if (interrupted) return 130;
    return sf_tool_exit_stdout();
}

int main(int argc, char **argv)
{
    static const struct sf_tool_desc tool = {"sf-fluct", "e:xc:o:z", longopts, usage, option, check, run, 0};
    struct options o = {.fluct = {0.1, 1, 1}};
    return sf_tool_main(&tool, &o, argc, argv);
}
