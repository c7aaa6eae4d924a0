/* sf-run: integrate a particle frame under a scene (man sf-run.1). The tool
 * parses its options into struct sf_run_options and calls sf_run
 * (common/sf_run.c), which runs, writes, checkpoints and replays. */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "sf_parse.h"
#include "sf_run.h"
#include "sf_scene.h"
#include "sf_tool.h"

static void usage(FILE *fp)
{
    fprintf(fp,
            "usage: sf-run [options] [scene] < frame > trajectory\n"
            "Integrate the last frame of the input under a scene (or the scene stored in the frame)\n"
            "and write frames with positions, velocities and per-particle stress.\n"
            "  -n, --steps N      run N steps\n"
            "      --strain S     run until the strain max|du_inf/dy| t reaches S (rounded up to a step)\n"
            "      --time T       run for a time T (rounded up to a step)\n"
            "  -e, --every N      write a frame every N steps (default 0: only the last frame)\n"
            "      --every-time T write a frame whenever the time crosses a multiple of T\n"
            "      --every-strain S  write a frame whenever the strain max|du_inf/dy| t crosses a multiple of S\n"
            "      --initial      also write the starting frame\n"
            "  -i, --input FILE   read frames from FILE instead of stdin (needed for H5MD)\n"
            "  -o, --output FILE  write to FILE instead of stdout (.h5: H5MD; .lammpstrj, .xyz:\n"
            "                     LAMMPS dump, extended XYZ for viewers, man sf-frame.5)\n"
            "      --checkpoint S seconds between checkpoints: output synced to disk (default 5)\n"
            "      --dt DT        timestep (overrides the scene's dt and dt_over_tau_lub)\n"
            "      --force        run even when dt is above the stability limit\n"
            "  -j, --threads N    OpenMP threads (default: OMP_NUM_THREADS, else the cores the\n"
            "                     load average leaves idle, at least 1)\n"
            "      --list-effects print the catalogue of flows, integrators and effects, then exit\n" SF_TOOL_COMMON_HELP);
}

static void list_effects(void)
{
    static const char *kinds[] = {"scene", "flow", "integrator", "effect"};
    for (size_t k = 0; k < 4; k++)
        for (size_t i = 0; i < sf_catalogue_count(); i++) {
            const struct sf_component_desc *d = sf_catalogue_get(i);
            if (strcmp(d->kind, kinds[k])) continue;
            printf("%s %s: %s", d->kind, d->name, d->purpose);
            if (d->requires) printf(" (requires %s)", d->requires);
            printf("\n");
            for (size_t p = 0; p < d->n_params; p++) {
                const struct sf_param_desc *q = &d->params[p];
                static const char *types[] = {"number", "integer", "bool", "choice", "path", "harmonics"};
                printf("  %s\t%s", q->name, q->type == SF_PARAM_CHOICE ? q->choices : types[q->type]);
                printf("\t%s", q->required ? "required" : q->default_value ? q->default_value : "unset");
                printf("\t[%s]\t%s\n", q->unit && q->unit[0] ? q->unit : "-", q->doc);
            }
        }
}

/* Progress line: the run's fraction, strain, ETA and pace. */
static void progress(void *context, const struct sf_run_progress *p)
{
    (void)context;
    const struct sf_engine_info *I = p->info;
    char of[48] = "", etab[32];
    /* the frame's step counter runs on from the input; the count is this run's */
    if (p->steps_total > 0) snprintf(of, sizeof of, " (%lld/%lld)", p->steps_done, p->steps_total);
    sf_tool_progress("%.0f%%, strain %.4g, %s, %.3g steps/s (%.3g particle-steps/s), step %lld%s, max "
                     "overlap %.3g a%s%s",
                     100 * p->fraction, p->strain, sf_tool_eta(p->eta, etab), p->steps_per_second,
                     p->steps_per_second * (double)I->n_particles, (long long)I->step, of, I->max_overlap / I->a_small,
                     I->status[0] ? ", " : "", I->status);
}

struct options {
    struct sf_run_options run;
    long threads;  /* -j: 0 = choose (sf_tool_threads) */
};

/* Parse argv into o: -1 to go on, else the exit status (0 after --help,
 * --version, --list-effects; 2 after bad options, all of them reported). */
static int parse(int argc, char **argv, struct options *o)
{
    enum { OPT_STRAIN = 0x2000, OPT_TIME, OPT_DT, OPT_FORCE, OPT_LIST, OPT_INITIAL, OPT_EVERY_TIME, OPT_EVERY_STRAIN,
           OPT_CHECKPOINT };
    static const struct option longopts[] = {
        {"steps", required_argument, 0, 'n'},   {"strain", required_argument, 0, OPT_STRAIN},
        {"time", required_argument, 0, OPT_TIME}, {"every", required_argument, 0, 'e'},
        {"initial", no_argument, 0, OPT_INITIAL}, {"input", required_argument, 0, 'i'},
        {"output", required_argument, 0, 'o'},  {"dt", required_argument, 0, OPT_DT},
        {"force", no_argument, 0, OPT_FORCE},   {"threads", required_argument, 0, 'j'},
        {"list-effects", no_argument, 0, OPT_LIST}, {"every-time", required_argument, 0, OPT_EVERY_TIME},
        {"every-strain", required_argument, 0, OPT_EVERY_STRAIN}, {"checkpoint", required_argument, 0, OPT_CHECKPOINT},
        SF_TOOL_LONG_OPTIONS, {0, 0, 0, 0}};
    struct sf_run_options *r = &o->run;
    sf_run_options_init(r);
    o->threads = 0;
    r->argc = argc;
    r->argv = argv;
    /* [s] wall time between checkpoints (--checkpoint, SF_RUN_CHECKPOINT_SECONDS) */
    const char *snap_env = getenv("SF_RUN_CHECKPOINT_SECONDS");
    if (snap_env && sf_parse_double(snap_env, 0, 1e9, "SF_RUN_CHECKPOINT_SECONDS", &r->checkpoint))
        sf_log_warn("%s; using 5", sf_err_message()), r->checkpoint = 5.0;
    long steps = -1, every = 0;
    int bad = 0, n_len = 0, n_every = 0;
    int opt;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, "n:e:i:o:j:" SF_TOOL_SHORT_OPTIONS, longopts, NULL)) != -1) {
        int finished;
        if (sf_tool_common_option(opt, &finished)) {
            if (finished) {
                if (opt == SF_OPT_HELP) usage(stdout);
                return sf_tool_exit_stdout();
            }
            continue;
        }
        enum sf_err e = SF_OK;
        switch (opt) {
        case 'n': e = sf_parse_long(optarg, 0, 1L << 62, "--steps", &steps); n_len++; break;
        case OPT_STRAIN: e = sf_parse_double(optarg, 0, HUGE_VAL, "--strain", &r->strain); n_len++; break;
        case OPT_TIME: e = sf_parse_double(optarg, 0, HUGE_VAL, "--time", &r->time); n_len++; break;
        case 'e': e = sf_parse_long(optarg, 0, 1L << 62, "--every", &every); n_every++; break;
        case OPT_EVERY_TIME: e = sf_parse_positive(optarg, "--every-time", &r->every_time); n_every++; break;
        case OPT_EVERY_STRAIN: e = sf_parse_positive(optarg, "--every-strain", &r->every_strain); n_every++; break;
        case OPT_INITIAL: r->initial = 1; break;
        case 'i': r->input = optarg; break;
        case 'o': r->output = optarg; break;
        case OPT_DT: e = sf_parse_positive(optarg, "--dt", &r->dt); break;
        case OPT_FORCE: r->force = 1; break;
        case OPT_CHECKPOINT: e = sf_parse_double(optarg, 0, 1e9, "--checkpoint", &r->checkpoint); break;
        case 'j': e = sf_parse_long(optarg, 1, 4096, "--threads", &o->threads); break;
        case OPT_LIST: list_effects(); return sf_tool_exit_stdout();
        default: sf_tool_option_error(opt, argv, longopts); bad = 1; break;
        }
        if (e) { sf_log_error("%s", sf_err_message()); bad = 1; }
    }
    if (n_len > 1) { sf_log_error("--steps, --strain and --time: give only one"); bad = 1; }
    if (n_every > 1) { sf_log_error("--every, --every-time and --every-strain: give only one"); bad = 1; }
    if (n_len == 0) { sf_log_error("--steps: give the run length (--steps, --strain or --time)"); bad = 1; }
    if (argc - optind > 1) { sf_log_error("%s: only one scene operand is allowed", argv[optind + 1]); bad = 1; }
    if (bad) {
        usage(stderr);
        return 2;
    }
    r->steps = steps;
    r->every = every;
    r->scene = optind < argc ? argv[optind] : NULL;
    r->progress = progress;
    return -1;
}

int main(int argc, char **argv)
{
    sf_tool_openmp_passive(argv);
    sf_tool_init("sf-run", argc, argv);
    struct options o;
    int status = parse(argc, argv, &o);
    if (status >= 0) return status;
#ifdef _OPENMP
    omp_set_num_threads(sf_tool_threads(o.threads));
#endif
    sf_tool_catch_signals();
    struct sf_run_result result;
    enum sf_err err = sf_run(&o.run, &result); /* reports its own errors */
    if (err) return sf_err_exit_status(err);
    if (result.interrupted) return 130;
    return sf_tool_exit_stdout();
}
