/* sf_run: the run loop of sf-run, its checkpoints and the NaN replay (see
 * sf_run.h). Moved here from tools/sf-run.c, which parses options and calls
 * sf_run. */
#include "sf_run.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sf_io.h"
#include "sf_meta.h"
#include "sf_tool.h"

void sf_run_options_init(struct sf_run_options *o)
{
    memset(o, 0, sizeof *o);
    o->steps = -1;
    o->strain = -1;
    o->time = -1;
    o->checkpoint = 5.0;
}

/* The last frame of the input into *frame; its source's name into name. */
static enum sf_err read_last(const char *input, struct sf_frame *frame, char *name, size_t size)
{
    struct sf_source *src = NULL;
    enum sf_err err = sf_source_open(&src, input);
    if (err) return err;
    int have = 0;
    for (;;) {
        struct sf_frame next;
        sf_frame_init(&next);
        err = sf_source_next(src, &next);
        if (err == SF_EOF) { sf_frame_free(&next); err = SF_OK; break; }
        if (err) { sf_frame_free(&next); sf_source_close(src); return err; }
        sf_frame_free(frame);
        *frame = next;
        have = 1;
    }
    snprintf(name, size, "%s", sf_source_name(src));
    sf_source_close(src);
    if (!have) return sf_err_set(SF_ERR_FORMAT, "%s: no frame in the input", name);
    return SF_OK;
}

/* Append ", WHAT NAME" (the first without the comma) to list. */
static void note(char *list, size_t size, const char *what, const char *name)
{
    size_t len = strlen(list);
    if (len + 1 < size) snprintf(list + len, size - len, "%s%s %s", len ? ", " : "", what, name);
}

/* Whether metadata `key` describes what another tool computed from the
 * positions or velocities this run changes: sf-fluct's delta_u and
 * window_count (sf.fluct.*). */
static int derived_key(const char *key) { return !strncmp(key, "sf.fluct.", 9); }

/* Drop from the input frame what the run's frames must not carry: fields the
 * engine does not write or keep (another tool's delta_u, window_count, a
 * former integrator's checkpoint), sf.run.* keys this run's components do not
 * write (a former integrator's), and keys of quantities the run makes stale
 * (derived_key). Called after sf_engine_start, which has read the frame. */
static void drop_stale(const struct sf_engine *eng, struct sf_frame *f)
{
    char list[1024] = "";
    size_t n = 0;
    for (size_t k = 0; k < f->n_fields;) {
        if (sf_engine_writes_field(eng, f->fields[k].name)) { k++; continue; }
        char name[SF_NAME_MAX];
        snprintf(name, sizeof name, "%s", f->fields[k].name);
        note(list, sizeof list, "field", name);
        sf_frame_remove_field(f, name);
        n++;
    }
    for (size_t k = 0; k < f->n_meta;) {
        const char *key = f->meta[k].key;
        int stale = (!strncmp(key, "sf.run.", 7) && !sf_engine_writes_meta(eng, key)) || derived_key(key);
        if (!stale) { k++; continue; }
        note(list, sizeof list, "metadata", key);
        sf_meta_remove(f, key);
        n++;
    }
    if (n) sf_log_verbose("the input frame's %s: dropped (this run does not compute %s, or changes what %s computed from)",
                          list, n > 1 ? "them" : "it", n > 1 ? "they were" : "it was");
}

/* The state before the failed step, replayed from the checkpoint snap
 * (bitwise like a restart), written to the sink. */
static void replay(const struct sf_run_options *o, const struct sf_scene *scene, struct sf_frame *snap,
                   struct sf_sink *sink, long long good, long long *written, int *sink_failed)
{
    struct sf_engine *re = NULL;
    struct sf_engine_info ri;
    enum sf_err e2 = good == *written ? SF_OK : sf_engine_create(&re, scene, snap, o->force, o->dt);
    if (re && !(e2 = sf_engine_start(re, snap)))
        for (sf_engine_info(re, &ri); ri.step < good; sf_engine_info(re, &ri)) {
            sf_engine_want_stress(re, ri.step + 1 == good);
            if ((e2 = sf_engine_step(re))) break;
        }
    if (re && !e2 && (sf_engine_info(re, &ri), ri.step == good) && !(e2 = sf_engine_to_frame(re, snap))) {
        if (!(e2 = sf_sink_write(sink, snap))) *written = good;
        else *sink_failed = 1;
    }
    if (e2) sf_log_fail(e2);
    sf_engine_destroy(re);
    if (*written == good) sf_log_error("wrote the last good frame (step %lld)", good);
}

enum sf_err sf_run(const struct sf_run_options *o, struct sf_run_result *r)
{
    r->interrupted = 0;
    r->written = -1;
    r->steps = 0;

    /* input: the last frame */
    struct sf_frame frame;
    sf_frame_init(&frame);
    char src_name[256];
    enum sf_err err = read_last(o->input, &frame, src_name, sizeof src_name);
    if (err) {
        sf_log_fail(err);
        sf_frame_free(&frame);
        return err;
    }

    /* scene: the operand, or the one the frame carries */
    struct sf_scene scene;
    if (o->scene) err = sf_scene_parse_file(o->scene, &scene);
    else if (frame.scene) err = sf_scene_parse(frame.scene, src_name, &scene);
    else {
        err = sf_err_set(SF_ERR_USAGE, "%s: the frame carries no scene; give a scene file", src_name);
        sf_log_fail(err);
        sf_frame_free(&frame);
        return err;
    }
    if (err) {
        for (size_t k = 0; k < scene.n_errors; k++) sf_log_error("%s", scene.errors[k]);
        sf_log_fail(err);
        sf_scene_free(&scene);
        sf_frame_free(&frame);
        return err;
    }

    struct sf_engine *eng = NULL;
    struct sf_engine_info I;
    struct sf_sink *sink = NULL;
    struct sf_frame snap;
    sf_frame_init(&snap);
    if ((err = sf_engine_create(&eng, &scene, &frame, o->force, o->dt))) goto fail_early;
    sf_engine_info(eng, &I);
    if (I.dt > I.dt_limit)
        sf_log_warn("dt = %g is above the stability limit %g (%s), dt/tau_lub = %.3g: running because of --force",
                    I.dt, I.dt_limit, I.dt_limit_by, I.dt / I.tau_lub);
    if ((err = sf_engine_start(eng, &frame))) goto fail_early;
    sf_engine_info(eng, &I);
    drop_stale(eng, &frame);
    if ((err = sf_frame_history_command(&frame, o->argc, o->argv))) goto fail_early;
    sf_log_verbose("N = %zu, dt = %g (dt/tau_lub = %.3g, limit %g by %s), threads %d (wait policy %s%s%s), rotation %s",
                   I.n_particles, I.dt, I.dt / I.tau_lub, I.dt_limit, I.dt_limit_by, I.threads,
                   getenv("OMP_WAIT_POLICY") ? getenv("OMP_WAIT_POLICY") : "libgomp's default",
                   getenv("GOMP_SPINCOUNT") ? ", GOMP_SPINCOUNT " : "", getenv("GOMP_SPINCOUNT") ? getenv("GOMP_SPINCOUNT") : "",
                   I.rotation ? "on" : "off");

    long long total = o->steps;
    double t_end = HUGE_VAL; /* adaptive-dt integrators run by time */
    if (o->steps < 0) {
        double t = o->time;
        if (o->strain >= 0) {
            double g = I.max_gradient;
            if (!(g > 0)) {
                err = sf_err_set(SF_ERR_USAGE, "--strain: the flow has no shear rate; use --steps or --time");
                goto fail_early;
            }
            t = o->strain / g;
        }
        /* adaptive: dt <= dt_max = I.dt, so this is the fewest steps the run takes */
        double n_steps = ceil(t / I.dt * (1 - 1e-12));
        if (!(n_steps <= (double)(1LL << 62))) {
            err = sf_err_set(SF_ERR_USAGE, "%s: %g / dt = %g steps (dt = %g), more than 2^62",
                             o->strain >= 0 ? "--strain" : "--time", o->strain >= 0 ? o->strain : o->time, n_steps,
                             I.dt);
            goto fail_early;
        }
        total = (long long)n_steps;
        if (I.adaptive_dt) {
            t_end = I.time + t;
            total = 1LL << 62;
        }
    }

    if (!I.adaptive_dt && total > INT64_MAX - I.step) {
        err = sf_err_set(SF_ERR_USAGE, "%s: step %lld + %lld steps overflows the step counter", src_name,
                         (long long)I.step, total);
        goto fail_early;
    }

    double every_t = o->every_time; /* [time] frames when the time crosses a multiple (0: off) */
    if (o->every_strain > 0) {
        double g = I.max_gradient;
        if (!(g > 0)) {
            err = sf_err_set(SF_ERR_USAGE, "--every-strain: the flow has no shear rate; use --every or --every-time");
            goto fail_early;
        }
        every_t = o->every_strain / g;
    }
    const long long every = o->every;

    if ((err = sf_sink_open(&sink, o->output, 0))) goto fail_early;
    sf_sink_set_checkpoint(sink, o->checkpoint);
    if (o->initial) {
        if ((err = sf_engine_to_frame(eng, &frame)) || (err = sf_sink_write(sink, &frame))) goto fail_sink;
    }
    int sink_failed = 0;
    /* a checkpoint every few seconds: on NaN/Inf the run is replayed from it
     * (bitwise, like a restart) to write the last good frame */
    if ((err = sf_frame_copy(&snap, &frame)) || (err = sf_engine_to_frame(eng, &snap))) goto fail_sink;
    double t0 = sf_tool_now(), t_snap = t0, time0 = I.time;
    double gmax = I.max_gradient;
    int warned = 0, stopped = 0, nonfinite = 0;
    long long done = 0, written = o->initial ? (long long)I.step : -1;
    for (long long s = 1; s <= total; s++) {
        int stop = sf_tool_interrupted();
        int last = s == total || (t_end < HUGE_VAL && I.time + I.dt >= t_end * (1 - 1e-12));
        double tb = I.time;
        /* stress when a time multiple may be crossed in this step (2 dt: adaptive dt may grow) */
        int near = every_t > 0 && floor((tb + 2 * I.dt) / every_t) > floor(tb / every_t);
        int out = last || stop || (every > 0 && s % every == 0);
        sf_engine_want_stress(eng, out || near);
        err = sf_engine_step(eng);
        sf_engine_info(eng, &I);
        if (err) break;
        if ((err = sf_engine_check_finite(eng))) { nonfinite = 1; break; }
        done = s;
        /* follow the load when the thread count was chosen from it (results do not depend on it) */
        sf_engine_set_threads(eng, sf_tool_threads_recheck(I.threads));
        if (every_t > 0 && floor(I.time / every_t) > floor(tb / every_t)) out = 1;
        if (!warned && I.max_overlap > I.overlap_warn * I.a_small) {
            sf_log_warn("step %lld: largest overlap %.4g a exceeds overlap_warn %g a", (long long)I.step,
                        I.max_overlap / I.a_small, I.overlap_warn);
            warned = 1;
        }
        if (out) {
            if ((err = sf_engine_to_frame(eng, &frame))) break;
            if ((err = sf_sink_write(sink, &frame))) { sink_failed = 1; break; }
            written = (long long)I.step;
        }
        if (stop) { stopped = 1; break; }
        if (last) break;
        if (o->progress && sf_tool_progress_due()) {
            double now = sf_tool_now(), el = now - t0, rate = (double)s / (el > 0 ? el : 1e-9);
            double run = I.time - time0; /* engine time: right for adaptive dt too */
            struct sf_run_progress p = {
                .steps_done = s,
                .steps_total = t_end == HUGE_VAL ? total : 0,
                .fraction = t_end < HUGE_VAL ? run / (t_end - time0) : (double)s / (double)total,
                .strain = gmax * run,
                .eta = t_end < HUGE_VAL ? (run > 0 ? (t_end - I.time) / run * el : 0.0) : (double)(total - s) / rate,
                .steps_per_second = rate,
                .info = &I,
            };
            o->progress(o->progress_context, &p);
        }
        if ((s & 63) == 0) {
            double now = sf_tool_now();
            if (now - t_snap >= o->checkpoint && !sf_engine_to_frame(eng, &snap)) t_snap = now;
        }
    }
    r->steps = done;
    if (err) {
        sf_log_fail(err);
        if (nonfinite) replay(o, &scene, &snap, sink, (long long)I.step - 1, &written, &sink_failed);
        int64_t kept;
        if (sink_failed) {
            /* the output may end in a torn frame: it stays under its part name */
            if (sf_sink_kept(sink, &kept) && o->output && strcmp(o->output, "-"))
                sf_log_error("%s keeps the frames up to step %lld (sf-run -i %s resumes from the last one)",
                             sf_sink_file(sink), (long long)kept, sf_sink_file(sink));
            sf_sink_keep(sink);
        } else {
            enum sf_err ce = sf_sink_close(sink);
            if (ce) sf_log_fail(ce);
            else if (written >= 0) sf_log_error("the frames written up to step %lld are complete", written);
        }
        r->written = written;
        sf_frame_free(&snap);
        sf_engine_destroy(eng);
        sf_scene_free(&scene);
        sf_frame_free(&frame);
        return err;
    }
    sf_frame_free(&snap);
    double el = sf_tool_now() - t0;
    sf_log_verbose("%lld steps in %.3f s: %.4g particle-steps/s, %ld neighbour builds", done, el,
                   el > 0 ? (double)done * (double)I.n_particles / el : 0.0, I.n_builds);
    err = sf_sink_close(sink);
    sf_engine_destroy(eng);
    sf_scene_free(&scene);
    sf_frame_free(&frame);
    r->written = written;
    if (err) {
        sf_log_fail(err);
        return err;
    }
    if (stopped) {
        r->interrupted = 1;
        sf_log_info("interrupted: the last frame (step %lld) is complete", (long long)written);
    }
    return SF_OK;

fail_sink:
    sf_sink_abort(sink);
fail_early:
    sf_log_fail(err);
    sf_frame_free(&snap);
    sf_engine_destroy(eng);
    sf_scene_free(&scene);
    sf_frame_free(&frame);
    return err;
}
