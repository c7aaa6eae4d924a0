/* sf-run: integrate a particle frame under a scene (man sf-run.1). */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "sf_engine.h"
#include "sf_io.h"
#include "sf_parse.h"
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

int main(int argc, char **argv)
{
    sf_tool_openmp_passive(argv);
    sf_tool_init("sf-run", argc, argv);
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
    long steps = -1, every = 0, threads = 0;
    double strain = -1, run_time = -1, dt = 0, every_time = 0, every_strain = 0;
    double snap_every = 5.0; /* [s] wall time between checkpoints (--checkpoint, SF_RUN_CHECKPOINT_SECONDS) */
    const char *snap_env = getenv("SF_RUN_CHECKPOINT_SECONDS");
    if (snap_env && sf_parse_double(snap_env, 0, 1e9, "SF_RUN_CHECKPOINT_SECONDS", &snap_every))
        sf_log_warn("%s; using 5", sf_err_message()), snap_every = 5.0;
    int force = 0, initial = 0, bad = 0, n_len = 0, n_every = 0;
    const char *input = NULL, *output = NULL;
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
        case OPT_STRAIN: e = sf_parse_double(optarg, 0, HUGE_VAL, "--strain", &strain); n_len++; break;
        case OPT_TIME: e = sf_parse_double(optarg, 0, HUGE_VAL, "--time", &run_time); n_len++; break;
        case 'e': e = sf_parse_long(optarg, 0, 1L << 62, "--every", &every); n_every++; break;
        case OPT_EVERY_TIME: e = sf_parse_positive(optarg, "--every-time", &every_time); n_every++; break;
        case OPT_EVERY_STRAIN: e = sf_parse_positive(optarg, "--every-strain", &every_strain); n_every++; break;
        case OPT_INITIAL: initial = 1; break;
        case 'i': input = optarg; break;
        case 'o': output = optarg; break;
        case OPT_DT: e = sf_parse_positive(optarg, "--dt", &dt); break;
        case OPT_FORCE: force = 1; break;
        case OPT_CHECKPOINT: e = sf_parse_double(optarg, 0, 1e9, "--checkpoint", &snap_every); break;
        case 'j': e = sf_parse_long(optarg, 1, 4096, "--threads", &threads); break;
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
    const char *scene_path = optind < argc ? argv[optind] : NULL;
#ifdef _OPENMP
    omp_set_num_threads(sf_tool_threads(threads));
#endif
    sf_tool_catch_signals();

    /* input: the last frame */
    struct sf_frame frame;
    sf_frame_init(&frame);
    struct sf_source *src = NULL;
    enum sf_err err = sf_source_open(&src, input);
    if (err) return sf_log_fail(err);
    int have = 0;
    for (;;) {
        struct sf_frame next;
        sf_frame_init(&next);
        err = sf_source_next(src, &next);
        if (err == SF_EOF) { sf_frame_free(&next); err = SF_OK; break; }
        if (err) { sf_frame_free(&next); sf_source_close(src); sf_frame_free(&frame); return sf_log_fail(err); }
        sf_frame_free(&frame);
        frame = next;
        have = 1;
    }
    char src_name[256];
    snprintf(src_name, sizeof src_name, "%s", sf_source_name(src));
    sf_source_close(src);
    if (!have) {
        sf_log_error("%s: no frame in the input", src_name);
        return 1;
    }

    /* scene: the operand, or the one the frame carries */
    struct sf_scene scene;
    if (scene_path) err = sf_scene_parse_file(scene_path, &scene);
    else if (frame.scene) err = sf_scene_parse(frame.scene, src_name, &scene);
    else {
        sf_log_error("%s: the frame carries no scene; give a scene file", src_name);
        sf_frame_free(&frame);
        return 2;
    }
    if (err) {
        for (size_t k = 0; k < scene.n_errors; k++) sf_log_error("%s", scene.errors[k]);
        int st = sf_log_fail(err);
        sf_scene_free(&scene);
        sf_frame_free(&frame);
        return st;
    }

    struct sf_engine *eng = NULL;
    if ((err = sf_engine_create(&eng, &scene, &frame, force, dt))) goto fail_early;
    if (eng->dt > eng->dt_limit)
        sf_log_warn("dt = %g is above the stability limit %g (%s), dt/tau_lub = %.3g: running because of --force",
                    eng->dt, eng->dt_limit, eng->limit_name, eng->dt / eng->tau_lub);
    if ((err = sf_engine_start(eng, &frame))) goto fail_early;
    if ((err = sf_frame_history_command(&frame, argc, argv))) goto fail_early;
    sf_log_verbose("N = %zu, dt = %g (dt/tau_lub = %.3g, limit %g by %s), threads %d (wait policy %s%s%s), rotation %s",
                   eng->n, eng->dt, eng->dt / eng->tau_lub, eng->dt_limit, eng->limit_name, eng->threads,
                   getenv("OMP_WAIT_POLICY") ? getenv("OMP_WAIT_POLICY") : "libgomp's default",
                   getenv("GOMP_SPINCOUNT") ? ", GOMP_SPINCOUNT " : "", getenv("GOMP_SPINCOUNT") ? getenv("GOMP_SPINCOUNT") : "",
                   eng->rotation ? "on" : "off");

    long long total = steps;
    double t_end = HUGE_VAL; /* adaptive-dt integrators run by time */
    if (n_len && steps < 0) {
        double t = run_time;
        if (strain >= 0) {
            double g = sf_flow_max_gradient(&eng->flow);
            if (!(g > 0)) {
                err = sf_err_set(SF_ERR_USAGE, "--strain: the flow has no shear rate; use --steps or --time");
                goto fail_early;
            }
            t = strain / g;
        }
        /* adaptive: dt <= dt_max = eng->dt, so this is the fewest steps the run takes */
        double n_steps = ceil(t / eng->dt * (1 - 1e-12));
        if (!(n_steps <= (double)(1LL << 62))) {
            err = sf_err_set(SF_ERR_USAGE, "%s: %g / dt = %g steps (dt = %g), more than 2^62", strain >= 0 ? "--strain" : "--time",
                             strain >= 0 ? strain : run_time, n_steps, eng->dt);
            goto fail_early;
        }
        total = (long long)n_steps;
        if (eng->adaptive_dt) {
            t_end = eng->time + t;
            total = 1LL << 62;
        }
    }

    if (!eng->adaptive_dt && total > INT64_MAX - eng->step) {
        err = sf_err_set(SF_ERR_USAGE, "%s: step %lld + %lld steps overflows the step counter", src_name, (long long)eng->step,
                         total);
        goto fail_early;
    }

    double every_t = every_time; /* [time] frames when the time crosses a multiple (0: off) */
    if (every_strain > 0) {
        double g = sf_flow_max_gradient(&eng->flow);
        if (!(g > 0)) {
            err = sf_err_set(SF_ERR_USAGE, "--every-strain: the flow has no shear rate; use --every or --every-time");
            goto fail_early;
        }
        every_t = every_strain / g;
    }

    struct sf_sink *sink = NULL;
    if ((err = sf_sink_open(&sink, output, 0))) goto fail_early;
    sf_sink_set_checkpoint(sink, snap_every);
    if (initial) {
        if ((err = sf_engine_to_frame(eng, &frame)) || (err = sf_sink_write(sink, &frame))) goto fail_sink;
    }
    int sink_failed = 0;
    /* a checkpoint every few seconds: on NaN/Inf the run is replayed from it
     * (bitwise, like a restart) to write the last good frame */
    struct sf_frame snap;
    sf_frame_init(&snap);
    if ((err = sf_frame_copy(&snap, &frame)) || (err = sf_engine_to_frame(eng, &snap))) goto fail_snap;
    double t0 = sf_tool_now(), t_snap = t0, time0 = eng->time;
    double gmax = sf_flow_max_gradient(&eng->flow);
    int warned = 0, stopped = 0, nonfinite = 0;
    long long done = 0, written = initial ? (long long)eng->step : -1;
    for (long long s = 1; s <= total; s++) {
        int stop = sf_tool_interrupted();
        int last = s == total || (t_end < HUGE_VAL && eng->time + eng->dt >= t_end * (1 - 1e-12));
        double tb = eng->time;
        /* stress when a time multiple may be crossed in this step (2 dt: adaptive dt may grow) */
        int near = every_t > 0 && floor((tb + 2 * eng->dt) / every_t) > floor(tb / every_t);
        int out = last || stop || (every > 0 && s % every == 0);
        eng->want_stress = out || near;
        if ((err = sf_engine_step(eng))) break;
        if ((err = sf_engine_check_finite(eng))) { nonfinite = 1; break; }
        done = s;
        eng->threads = sf_tool_threads_recheck(eng->threads); /* follow the load (results do not depend on it) */
        if (every_t > 0 && floor(eng->time / every_t) > floor(tb / every_t)) out = 1;
        if (!warned && eng->max_overlap > eng->overlap_warn * eng->a_small) {
            sf_log_warn("step %lld: largest overlap %.4g a exceeds overlap_warn %g a", (long long)eng->step,
                        eng->max_overlap / eng->a_small, eng->overlap_warn);
            warned = 1;
        }
        if (out) {
            if ((err = sf_engine_to_frame(eng, &frame))) break;
            if ((err = sf_sink_write(sink, &frame))) { sink_failed = 1; break; }
            written = (long long)eng->step;
        }
        if (stop) { stopped = 1; break; }
        if (last) break;
        if (sf_tool_progress_due()) {
            double now = sf_tool_now(), el = now - t0, rate = (double)s / (el > 0 ? el : 1e-9);
            double run = eng->time - time0; /* engine time: right for adaptive dt too */
            double eta = t_end < HUGE_VAL ? (run > 0 ? (t_end - eng->time) / run * el : 0.0) : (double)(total - s) / rate;
            double done_frac = t_end < HUGE_VAL ? run / (t_end - time0) : (double)s / (double)total;
            char of[48] = "", etab[32];
            /* the frame's step counter runs on from the input; the count is this run's */
            if (t_end == HUGE_VAL) snprintf(of, sizeof of, " (%lld/%lld)", s, total);
            sf_tool_progress("%.0f%%, strain %.4g, %s, %.3g steps/s (%.3g particle-steps/s), step %lld%s, max "
                             "overlap %.3g a%s%s",
                             100 * done_frac, gmax * run, sf_tool_eta(eta, etab), rate, rate * (double)eng->n,
                             (long long)eng->step, of, eng->max_overlap / eng->a_small,
                             eng->integrator_status[0] ? ", " : "", eng->integrator_status);
        }
        if ((s & 63) == 0) {
            double now = sf_tool_now();
            if (now - t_snap >= snap_every && !sf_engine_to_frame(eng, &snap)) t_snap = now;
        }
    }
    if (err) {
        int st = sf_log_fail(err);
        if (nonfinite) {
            /* the state before this step: replay from the checkpoint */
            long long good = (long long)eng->step - 1;
            struct sf_engine *re = NULL;
            enum sf_err e2 = good == written ? SF_OK : sf_engine_create(&re, &scene, &snap, force, dt);
            if (re && !(e2 = sf_engine_start(re, &snap)))
                while (re->step < good) {
                    re->want_stress = re->step + 1 == good;
                    if ((e2 = sf_engine_step(re))) break;
                }
            if (re && !e2 && re->step == good && !(e2 = sf_engine_to_frame(re, &snap))) {
                if (!(e2 = sf_sink_write(sink, &snap))) written = good;
                else sink_failed = 1;
            }
            if (e2) sf_log_fail(e2);
            sf_engine_destroy(re);
            if (written == good) sf_log_error("wrote the last good frame (step %lld)", good);
        }
        int64_t kept;
        if (sink_failed) {
            /* the output may end in a torn frame: it stays under its part name */
            if (sf_sink_kept(sink, &kept) && output && strcmp(output, "-"))
                sf_log_error("%s keeps the frames up to step %lld (sf-run -i %s resumes from the last one)",
                             sf_sink_file(sink), (long long)kept, sf_sink_file(sink));
            sf_sink_keep(sink);
        } else {
            enum sf_err ce = sf_sink_close(sink);
            if (ce) sf_log_fail(ce);
            else if (written >= 0) sf_log_error("the frames written up to step %lld are complete", written);
        }
        sf_frame_free(&snap);
        sf_engine_destroy(eng);
        sf_scene_free(&scene);
        sf_frame_free(&frame);
        return st;
    }
    sf_frame_free(&snap);
    double el = sf_tool_now() - t0;
    sf_log_verbose("%lld steps in %.3f s: %.4g particle-steps/s, %ld neighbour builds", done, el,
                   el > 0 ? (double)done * (double)eng->n / el : 0.0, eng->n_builds);
    err = sf_sink_close(sink);
    sf_engine_destroy(eng);
    sf_scene_free(&scene);
    sf_frame_free(&frame);
    if (err) return sf_log_fail(err);
    if (stopped) {
        sf_log_info("interrupted: the last frame (step %lld) is complete", (long long)written);
        return 130;
    }
    return sf_tool_exit_stdout();

fail_snap:
    sf_frame_free(&snap);
fail_sink:
    sf_sink_abort(sink);
fail_early: {
    int st = sf_log_fail(err);
    sf_engine_destroy(eng);
    sf_scene_free(&scene);
    sf_frame_free(&frame);
    return st;
}
}
