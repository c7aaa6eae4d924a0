/* sf-run: integrate a particle frame under a scene (man sf-run.1). The tool
 * is written on the shared skeleton (sf_tool_main, common/sf_tool.h): its
 * options go into struct sf_run_options, and run() calls sf_run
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
    long threads;       /* -j: 0 = choose (sf_tool_threads) */
    long steps, every;  /* -n, -e as parsed (long) */
    int n_len, n_every; /* how many of the length and of the frame options were given */
    int checkpoint_set; /* --checkpoint given: SF_RUN_CHECKPOINT_SECONDS does not apply */
    int list;           /* --list-effects */
};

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

static enum sf_err option(void *opts, int c, const char *arg)
{
    struct options *o = opts;
    struct sf_run_options *r = &o->run;
    switch (c) {
    case 'n': o->n_len++; return sf_parse_long(arg, 0, 1L << 62, "--steps", &o->steps);
    case OPT_STRAIN: o->n_len++; return sf_parse_double(arg, 0, HUGE_VAL, "--strain", &r->strain);
    case OPT_TIME: o->n_len++; return sf_parse_double(arg, 0, HUGE_VAL, "--time", &r->time);
    case 'e': o->n_every++; return sf_parse_long(arg, 0, 1L << 62, "--every", &o->every);
    case OPT_EVERY_TIME: o->n_every++; return sf_parse_positive(arg, "--every-time", &r->every_time);
    case OPT_EVERY_STRAIN: o->n_every++; return sf_parse_positive(arg, "--every-strain", &r->every_strain);
    case OPT_INITIAL: r->initial = 1; return SF_OK;
    case 'i': r->input = arg; return SF_OK;
    case 'o': r->output = arg; return SF_OK;
    case OPT_DT: return sf_parse_positive(arg, "--dt", &r->dt);
    case OPT_FORCE: r->force = 1; return SF_OK;
    case OPT_CHECKPOINT: o->checkpoint_set = 1; return sf_parse_double(arg, 0, 1e9, "--checkpoint", &r->checkpoint);
    case 'j': return sf_parse_long(arg, 1, 4096, "--threads", &o->threads);
    case OPT_LIST: o->list = 1; return SF_OK;
    }
    return SF_OK;
}

static void check(void *opts, int n_operands, char **operands)
{
    struct options *o = opts;
    struct sf_run_options *r = &o->run;
    if (o->list) return; /* --list-effects needs nothing else */
    /* [s] wall time between checkpoints: --checkpoint, else SF_RUN_CHECKPOINT_SECONDS, else 5 */
    const char *snap_env = getenv("SF_RUN_CHECKPOINT_SECONDS");
    double snap;
    if (snap_env && sf_parse_double(snap_env, 0, 1e9, "SF_RUN_CHECKPOINT_SECONDS", &snap))
        sf_log_warn("%s; using 5", sf_err_message());
    else if (snap_env && !o->checkpoint_set) r->checkpoint = snap;
    if (o->n_len > 1) sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--steps, --strain and --time: give only one"));
    if (o->n_every > 1)
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--every, --every-time and --every-strain: give only one"));
    if (o->n_len == 0)
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--steps: give the run length (--steps, --strain or --time)"));
    if (n_operands > 1)
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "%s: only one scene operand is allowed", operands[1]));
    r->steps = o->steps;
    r->every = o->every;
    r->scene = n_operands ? operands[0] : NULL;
    r->argc = sf_tool_argc();
    r->argv = sf_tool_argv();
    r->progress = progress;
}

static int run(void *opts)
{
    struct options *o = opts;
    if (o->list) {
        list_effects();
        return sf_tool_exit_stdout();
    }
#ifdef _OPENMP
    omp_set_num_threads(sf_tool_threads(o->threads));
#endif
    sf_tool_catch_signals();
    struct sf_run_result result;
    enum sf_err err = sf_run(&o->run, &result); /* reports its own errors */
    if (err) return sf_err_exit_status(err);
    if (result.interrupted) return 130;
    return sf_tool_exit_stdout();
}

int main(int argc, char **argv)
{
    static const struct sf_tool_desc tool = {"sf-run", "n:e:i:o:j:", longopts, usage, option, check, run, 1};
    struct options o = {.steps = -1};
    sf_run_options_init(&o.run);
    return sf_tool_main(&tool, &o, argc, argv);
}
