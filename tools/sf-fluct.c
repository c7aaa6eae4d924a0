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

int main(int argc, char **argv)
{
    sf_tool_init("sf-fluct", argc, argv);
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
    struct sf_fluct_options opt = {0.1, 1, 1};
    const char *output = NULL;
    int flags = 0, bad = 0, c;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "e:xc:o:z" SF_TOOL_SHORT_OPTIONS, longopts, NULL)) != -1) {
        int finished;
        if (sf_tool_common_option(c, &finished)) {
            if (finished) {
                if (c == SF_OPT_HELP) usage(stdout);
                return sf_tool_exit_stdout();
            }
            continue;
        }
        long n;
        switch (c) {
        case 'e':
            if (sf_parse_positive(optarg, "--epsilon", &opt.epsilon)) { sf_log_fail(SF_ERR_USAGE); bad = 1; }
            break;
        case 'x': opt.include_self = 0; break;
        case 'I': opt.include_self = 1; break;
        case 'c':
            if (sf_parse_long(optarg, 1, 3, "--components", &n) || (n != 1 && n != 3)) {
                sf_log_error("--components: expected 1 or 3, got '%s'", optarg);
                bad = 1;
            } else opt.n_components = (int)n;
            break;
        case 'o': output = optarg; break;
        case 'z': flags |= SF_SINK_GZIP; break;
        case 'T': {
            double dt;
            if (sf_parse_positive(optarg, "--dt", &dt)) { sf_log_fail(SF_ERR_USAGE); bad = 1; }
            else sf_lammps_set_timestep(dt);
            break;
        }
        default:
            sf_tool_option_error(c, argv, longopts);
            bad = 1;
            break;
        }
    }
    if (argc - optind > 1) { sf_log_error("%s: only one input file", argv[optind + 1]); bad = 1; }
    if (bad) {
        fprintf(stderr, "Try 'sf-fluct --help'.\n");
        return 2;
    }
    const char *input = optind < argc ? argv[optind] : NULL;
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
