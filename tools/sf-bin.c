/* sf-bin: frames -> coarse-grained profile table with standard errors (SPEC §4). */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sf_bin.h"
#include "sf_flow.h"
#include "sf_io.h"
#include "sf_parse.h"
#include "sf_scene.h"
#include "sf_tool.h"

static void usage(FILE *fp)
{
    fprintf(fp,
            "usage: sf-bin [options] [FILE...]\n"
            "Average frames into blocks of width w along y and write a profile table:\n"
            "N, phi, velocity, stress, P, sigma_xy, gamma_dot, J, mu, mu_inv, Theta, delta_u,\n"
            "drag and sigma_xy_drag, each with a standard error and the effective samples\n"
            "it rests on. Several FILEs are realizations (errors between them); one FILE\n"
            "gets errors from a blocking analysis of its frames. No FILE or '-' reads stdin.\n"
            "  -w, --block-width W    block width [a] (default 1); must divide Ly\n"
            "  -n, --blocks N         N blocks of width Ly/N instead of --block-width\n"
            "      --assign A         how a particle is split over blocks: centre (or paper:\n"
            "                         the block of its centre; default), volume (its exact\n"
            "                         sphere-slab volumes) or kernel (its volume smoothed)\n"
            "      --kernel K         lucy (default) or gauss, with --assign kernel\n"
            "      --kernel-width W   kernel width [a], the width of a block of equal\n"
            "                         variance (default: the block width)\n"
            "      --velocity-weight V  number (default) or volume: weights of the velocity\n"
            "                         and delta_u means\n"
            "      --errors E         auto (default: realizations with >= 2 FILEs, else\n"
            "                         blocking), realizations, blocking or batch\n"
            "  -s, --skip N           drop the first N frames of every input (default 0)\n"
            "  -S, --skip-strain G    drop frames whose strain time*gamma_dot_max < G\n"
            "      --until-strain G   drop frames whose strain is above G (a sampling window\n"
            "                         [--skip-strain, --until-strain] of the same runs)\n"
            "  -o, --output FILE      write the table to FILE instead of stdout (.h5: HDF5)\n"
            "      --h5 FILE          also write the profile as HDF5 in FILE\n"
            "      --scene FILE       scene to use instead of the one the frames carry\n"
            "      --dt DT            LAMMPS dumps without ITEM: TIME: time = step x DT (needed\n"
            "                         with --skip-strain)\n"
            "      --viscosity ETA    eta for J and Theta (default: the scene's, else 1)\n"
            "      --drag-radius R    own|small: radius in the drag sum (default: the scene's)\n"
            "      --centreline Y     where sigma_xy_drag = 0 [a] (default: first sign\n"
            "                         change of du_inf/dy)\n"
            "      --batches N        largest number of batch means with --errors batch\n"
            "                         (even, >= 4; default 32); alone it implies batch\n"
            SF_TOOL_COMMON_HELP);
}

/* Reference shear rate for --skip-strain: |LE rate|, else max |du_inf/dy| of the scene. */
static double strain_rate(const struct sf_frame *f, const char *scene_text)
{
    if (f->boundary == SF_BOUNDARY_LEES_EDWARDS) return fabs(f->shear_rate);
    const char *text = scene_text ? scene_text : f->scene;
    if (!text) return NAN;
    struct sf_scene sc;
    struct sf_flow fl;
    double r = NAN;
    if (sf_scene_parse(text, "scene", &sc) == SF_OK && sf_flow_from_scene(&fl, &sc, f->box[1]) == SF_OK) {
        r = sf_flow_max_gradient(&fl);
        sf_flow_free(&fl);
    }
    sf_scene_free(&sc);
    return r;
}

static void fmt_num(char *buf, size_t n, double v)
{
    if (isfinite(v)) snprintf(buf, n, "%.4g", v);
    else snprintf(buf, n, "-");
}

enum { O_H5 = 0x2001, O_SCENE, O_VISC, O_DRAG, O_CENTRE, O_BATCHES, O_DT, O_ASSIGN, O_KERNEL, O_KWIDTH, O_VWEIGHT,
       O_ERRORS, O_UNTIL };
static const struct option longopts[] = {
    {"block-width", required_argument, 0, 'w'},
    {"blocks", required_argument, 0, 'n'},
    {"skip", required_argument, 0, 's'},
    {"skip-strain", required_argument, 0, 'S'},
    {"until-strain", required_argument, 0, O_UNTIL},
    {"output", required_argument, 0, 'o'},
    {"h5", required_argument, 0, O_H5},
    {"scene", required_argument, 0, O_SCENE},
    {"viscosity", required_argument, 0, O_VISC},
    {"drag-radius", required_argument, 0, O_DRAG},
    {"centreline", required_argument, 0, O_CENTRE},
    {"batches", required_argument, 0, O_BATCHES},
    {"dt", required_argument, 0, O_DT},
    {"assign", required_argument, 0, O_ASSIGN},
    {"kernel", required_argument, 0, O_KERNEL},
    {"kernel-width", required_argument, 0, O_KWIDTH},
    {"velocity-weight", required_argument, 0, O_VWEIGHT},
    {"errors", required_argument, 0, O_ERRORS},
    SF_TOOL_LONG_OPTIONS,
    {0, 0, 0, 0}};

struct options {
    struct sf_bin_config cfg;
    const char *output, *h5, *scene_path;
    long skip, batches;
    double skip_strain, until_strain, lammps_dt; /* [strain], [strain], [time] */
    int kernel_given, batches_given;
    int n_inputs;
    char **inputs;
};

static enum sf_err option(void *opts, int c, const char *optarg)
{
    struct options *o = opts;
    struct sf_bin_config *cfg = &o->cfg;
    enum sf_err pe = SF_OK;
    switch (c) {
    case 'w': pe = sf_parse_positive(optarg, "--block-width", &cfg->block_width); break;
    case 'n': pe = sf_parse_long(optarg, 1, SF_BIN_MAX_BLOCKS, "--blocks", &cfg->n_blocks); break;
    case 's': pe = sf_parse_long(optarg, 0, 1000000000L, "--skip", &o->skip); break;
    case 'S': pe = sf_parse_double(optarg, 0, HUGE_VAL, "--skip-strain", &o->skip_strain); break;
    case O_UNTIL: pe = sf_parse_positive(optarg, "--until-strain", &o->until_strain); break;
    case 'o': o->output = optarg; break;
    case O_H5: o->h5 = optarg; break;
    case O_SCENE: o->scene_path = optarg; break;
    case O_DT: pe = sf_parse_positive(optarg, "--dt", &o->lammps_dt); if (!pe) sf_lammps_set_timestep(o->lammps_dt); break;
    case O_VISC: pe = sf_parse_positive(optarg, "--viscosity", &cfg->viscosity); break;
    case O_DRAG:
        if (!strcmp(optarg, "own")) cfg->drag_small = 0;
        else if (!strcmp(optarg, "small")) cfg->drag_small = 1;
        else pe = sf_err_set(SF_ERR_USAGE, "--drag-radius: expected own or small, got '%s'", optarg);
        break;
    case O_CENTRE: pe = sf_parse_double(optarg, -HUGE_VAL, HUGE_VAL, "--centreline", &cfg->centreline); break;
    case O_BATCHES:
        pe = sf_parse_long(optarg, 4, 1000000, "--batches", &o->batches);
        if (!pe && o->batches % 2) pe = sf_err_set(SF_ERR_USAGE, "--batches: expected an even number, got '%s'", optarg);
        o->batches_given = 1;
        break;
    case O_ASSIGN:
        if (!strcmp(optarg, "centre") || !strcmp(optarg, "paper")) cfg->assign = SF_BIN_ASSIGN_CENTRE;
        else if (!strcmp(optarg, "volume")) cfg->assign = SF_BIN_ASSIGN_VOLUME;
        else if (!strcmp(optarg, "kernel")) cfg->assign = SF_BIN_ASSIGN_KERNEL;
        else pe = sf_err_set(SF_ERR_USAGE, "--assign: expected centre, paper, volume or kernel, got '%s'", optarg);
        break;
    case O_KERNEL:
        o->kernel_given = 1;
        if (!strcmp(optarg, "lucy")) cfg->kernel = SF_BIN_KERNEL_LUCY;
        else if (!strcmp(optarg, "gauss")) cfg->kernel = SF_BIN_KERNEL_GAUSS;
        else pe = sf_err_set(SF_ERR_USAGE, "--kernel: expected lucy or gauss, got '%s'", optarg);
        break;
    case O_KWIDTH:
        o->kernel_given = 1;
        pe = sf_parse_positive(optarg, "--kernel-width", &cfg->kernel_width);
        break;
    case O_VWEIGHT:
        if (!strcmp(optarg, "number")) cfg->velocity_weight = SF_BIN_WEIGHT_NUMBER;
        else if (!strcmp(optarg, "volume")) cfg->velocity_weight = SF_BIN_WEIGHT_VOLUME;
        else pe = sf_err_set(SF_ERR_USAGE, "--velocity-weight: expected number or volume, got '%s'", optarg);
        break;
    case O_ERRORS:
        if (!strcmp(optarg, "auto")) cfg->errors = SF_BIN_ERRORS_AUTO;
        else if (!strcmp(optarg, "realizations")) cfg->errors = SF_BIN_ERRORS_REALIZATIONS;
        else if (!strcmp(optarg, "blocking")) cfg->errors = SF_BIN_ERRORS_BLOCKING;
        else if (!strcmp(optarg, "batch")) cfg->errors = SF_BIN_ERRORS_BATCH;
        else pe = sf_err_set(SF_ERR_USAGE, "--errors: expected auto, realizations, blocking or batch, got '%s'", optarg);
        break;
    }
    return pe;
}

static void check(void *opts, int n_operands, char **operands)
{
    struct options *o = opts;
    struct sf_bin_config *cfg = &o->cfg;
    if (o->kernel_given && cfg->assign != SF_BIN_ASSIGN_KERNEL)
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--kernel, --kernel-width: only with --assign kernel"));
    /* --batches alone asks for batch means, as it did when they were the default */
    if (o->batches_given && cfg->errors == SF_BIN_ERRORS_AUTO) cfg->errors = SF_BIN_ERRORS_BATCH;
    if (o->batches_given && cfg->errors != SF_BIN_ERRORS_BATCH)
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--batches: only with --errors batch"));
    if (cfg->errors == SF_BIN_ERRORS_REALIZATIONS && n_operands < 2)
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--errors realizations: needs two or more input files, got %d",
                                   n_operands));
    o->n_inputs = n_operands;
    o->inputs = operands;
}

static int run(void *opts)
{
    struct options *o = opts;
    struct sf_bin_config cfg = o->cfg;
    const char *output = o->output, *h5 = o->h5, *scene_path = o->scene_path;
    long skip = o->skip, batches = o->batches;
    double skip_strain = o->skip_strain, until_strain = o->until_strain, lammps_dt = o->lammps_dt;
    cfg.max_batches = (int)batches;
    char *scene_text = NULL;
    if (scene_path) {
        char *found = sf_scene_find(scene_path);
        if (!found) return sf_log_fail(SF_ERR_USAGE);
        enum sf_err re = sf_read_file(found, "scene", &scene_text, NULL);
        free(found);
        if (re) return sf_log_fail(re);
        struct sf_scene sc;
        if (sf_scene_parse(scene_text, scene_path, &sc)) {
            for (size_t i = 0; i < sc.n_errors; i++) sf_log_error("%s", sc.errors[i]);
            sf_scene_free(&sc);
            free(scene_text);
            return 2;
        }
        sf_scene_free(&sc);
        cfg.scene = scene_text;
    }
    sf_tool_catch_signals();

    int n_inputs = o->n_inputs;
    sf_tool_progress_upstream(n_inputs ? o->inputs[0] : NULL);
    const char *stdin_name = "-";
    const char **inputs = n_inputs ? (const char **)o->inputs : &stdin_name;
    if (!n_inputs) n_inputs = 1;

    struct sf_bin *bin = NULL;
    enum sf_err e = sf_bin_create(&bin, &cfg);
    if (e) { free(scene_text); return sf_log_fail(e); }
    struct sf_frame f;
    sf_frame_init(&f);
    char *history = NULL, *frame_scene = NULL;
    size_t realization = 0, total = 0;
    int interrupted = 0; /* 1 + the input being read when interrupted */
    double rate = NAN, t_start = sf_tool_now();
    for (int in = 0; in < n_inputs && !e && !interrupted; in++) {
        struct sf_source *src = NULL;
        e = sf_source_open(&src, inputs[in]);
        if (e) break;
        size_t index = 0, used = 0;
        for (;;) {
            if (sf_tool_interrupted()) { interrupted = in + 1; break; }
            e = sf_source_next(src, &f);
            if (e == SF_EOF) { e = SF_OK; break; }
            if (e == SF_ERR_INTERRUPTED) { e = SF_OK; interrupted = in + 1; break; } /* inside a read */
            if (e) break;
            char what[512];
            snprintf(what, sizeof what, "%s: frame %zu", sf_source_name(src), index);
            index++;
            if ((long)index <= skip) continue;
            if (skip_strain > 0 || until_strain < HUGE_VAL) {
                const char *opt = skip_strain > 0 ? "--skip-strain" : "--until-strain";
                if (!(lammps_dt > 0) && sf_frame_meta_get(&f, "sf.lammps_dt")) {
                    e = sf_err_set(SF_ERR_USAGE, "%s: %s: a LAMMPS dump without ITEM: TIME; give --dt (the "
                                   "LAMMPS timestep) so that time = step x dt", opt, what);
                    break;
                }
                if (!isfinite(rate)) rate = strain_rate(&f, scene_text);
                if (!isfinite(rate)) {
                    e = sf_err_set(SF_ERR_USAGE, "%s: %s: no shear rate or scene to measure strain", opt, what);
                    break;
                }
                if (f.time * rate < skip_strain) continue;
                if (f.time * rate > until_strain * (1 + 1e-12)) continue;
            }
            if (!history && f.history) history = strdup(f.history);
            if (!frame_scene && f.scene) frame_scene = strdup(f.scene);
            e = sf_bin_add(bin, &f, realization, what);
            if (e) break;
            used++;
            total++;
            if (sf_tool_progress_due())
                sf_tool_progress("%zu frames, %.3g frames/s, input %d/%d", total,
                                 (double)total / (sf_tool_now() - t_start + 1e-9), in + 1, n_inputs);
        }
        if (!e && !used && !interrupted)
            sf_log_warn("%s: no frames left after --skip/--skip-strain/--until-strain", sf_source_name(src));
        sf_source_close(src);
        if (used) realization++;
    }
    sf_frame_free(&f);
    if (!e && !total) e = sf_err_set(SF_ERR_FORMAT, "no frames to bin (%d input%s)", n_inputs, n_inputs > 1 ? "s" : "");
    struct sf_table t;
    memset(&t, 0, sizeof t);
    if (!e) e = sf_bin_finish(bin, &t);
    char buf[64];
    if (!e) {
        snprintf(buf, sizeof buf, "%ld", skip);
        e = sf_table_add_meta(&t, "skip", buf);
        snprintf(buf, sizeof buf, "%.17g", skip_strain);
        if (!e) e = sf_table_add_meta(&t, "skip_strain", buf);
        if (!e && until_strain < HUGE_VAL) {
            snprintf(buf, sizeof buf, "%.17g", until_strain);
            e = sf_table_add_meta(&t, "until_strain", buf);
        }
        if (!e && interrupted) {
            /* a table from part of the frames must say so */
            char why[600];
            snprintf(why, sizeof why, "interrupted after %zu frames, in input %d of %d (%.400s): averages over those frames only",
                     total, interrupted, n_inputs, inputs[interrupted - 1]);
            e = sf_table_add_meta(&t, "partial", why);
            if (!e) sf_log_warn("%s", why);
        }
        for (int in = 0; !e && in < n_inputs; in++) e = sf_table_add_meta(&t, "input", inputs[in]);
        const char *sc = scene_text ? scene_text : frame_scene;
        if (!e && sc) e = sf_table_add_meta(&t, "scene", sc);
        if (!e) e = sf_table_add_history(&t, history, sf_tool_argc(), sf_tool_argv());
    }
    struct sf_bin_summary sum;
    sf_bin_summary(bin, &sum);
    sf_bin_free(bin);
    free(history);
    free(frame_scene);
    free(scene_text);
    if (e) { sf_table_free(&t); return sf_log_fail(e); }

    e = sf_table_save(output, "profile", &t);
    if (!e && h5) e = sf_table_write_h5(h5, "profile", &t);
    sf_table_free(&t);
    if (e) return sf_log_fail(e);
    char pm[32], pcv[32], mb[32], cl[32];
    fmt_num(pm, sizeof pm, sum.P_mean);
    fmt_num(pcv, sizeof pcv, sum.P_cv);
    fmt_num(mb, sizeof mb, sum.momentum_rel_rms);
    fmt_num(cl, sizeof cl, sum.centreline);
    sf_log_info("steady state: P mean %s, coefficient of variation %s over %zu blocks (%zu empty); "
                "momentum balance rms(sigma_xy - sigma_xy_drag)/rms(sigma_xy) = %s (centreline y = %s)",
                pm, pcv, sum.n_blocks - sum.n_empty, sum.n_empty, mb, cl);
    /* one line per problem with the errors, never one per block */
    if (sum.n_no_plateau)
        sf_log_warn("blocking analysis: no plateau for %zu of %zu series (first: %s): their errors are lower "
                    "bounds; run longer or give several realizations",
                    sum.n_no_plateau, sum.n_series, sum.first_no_plateau);
    if (sum.n_few) {
        char ne[32], tf[32];
        fmt_num(ne, sizeof ne, sum.n_eff_min);
        fmt_num(tf, sizeof tf, sum.t_factor);
        sf_log_warn("the errors of %zu of %zu series rest on fewer than %d effective samples (fewest %s; "
                    "68%% t-factor %s): scale them or add realizations",
                    sum.n_few, sum.n_series, SF_BIN_FEW_SAMPLES, ne, tf);
    }
    if (interrupted) return 130;
    return sf_tool_exit_stdout();
}

int main(int argc, char **argv)
{
    static const struct sf_tool_desc tool = {"sf-bin", "w:n:s:S:o:", longopts, usage, option, check, run, 0};
    struct options o = {.batches = 32, .until_strain = HUGE_VAL};
    sf_bin_config_defaults(&o.cfg);
    return sf_tool_main(&tool, &o, argc, argv);
}
