/* sf_run: what sf-run does, as a library call — read the last frame of the
 * input, resolve the scene (the named one, or the one the frame carries),
 * run the engine for a length, write frames through a frame sink
 * (sf_sink_*), keep a checkpoint in memory every few seconds and, when a step
 * goes NaN/Inf, replay from it (bitwise, like a restart) to write the last
 * good frame.
 *
 * The output frames carry what the run computes and what it does not change
 * (the particles' id, species, radius; the input's other metadata and
 * history); fields and metadata the run does not compute, or whose inputs it
 * changed (another tool's delta_u and window_count and their sf.fluct.*
 * keys; sf.run.* keys of components this run does not use), are dropped,
 * and -v says which.
 *
 *   struct sf_run_options o;
 *   sf_run_options_init(&o);
 *   o.steps = 100; o.input = "init.sf"; ...
 *   struct sf_run_result r;
 *   enum sf_err err = sf_run(&o, &r);
 *
 * Messages go to stderr through sf_log_* as the run goes, in the order a
 * reader needs them (an error, then what the output keeps), so sf_run reports
 * its own failure: the caller only turns the result into an exit status
 * (sf_err_exit_status; 130 when r.interrupted). */
#ifndef SF_RUN_H
#define SF_RUN_H

#include <stdint.h>
#include "sf_engine.h"
#include "sf_err.h"

/* Passed to the progress callback at most once per sf_tool_progress_due(). */
struct sf_run_progress {
    long long steps_done;            /* steps of this run */
    long long steps_total;           /* planned steps (0 when run by time: adaptive dt) */
    double fraction;                 /* of the run done */
    double strain;                   /* [1] max|du_inf/dy| times the time run */
    double eta;                      /* [s] wall time left (estimate) */
    double steps_per_second;
    const struct sf_engine_info *info;
};

struct sf_run_options {
    const char *input;   /* NULL or "-": stdin */
    const char *output;  /* NULL or "-": stdout (.h5: H5MD, .lammpstrj, .xyz: dumps) */
    const char *scene;   /* a scene file or name; NULL: the one the frame carries */
    /* the length: exactly one of these >= 0 */
    long long steps;
    double strain;       /* [1] max|du_inf/dy| t */
    double time;         /* [time] */
    /* frames: at most one of these > 0 (none: only the last frame) */
    long long every;     /* steps */
    double every_time;   /* [time] */
    double every_strain; /* [1] */
    int initial;         /* also write the starting frame */
    double dt;           /* [time] > 0: overrides the scene's */
    int force;           /* run even when dt is above the stability limit */
    double checkpoint;   /* [s] wall time between checkpoints (in memory and of the output) */
    int argc;            /* the command line, for the frames' history */
    char **argv;
    void (*progress)(void *context, const struct sf_run_progress *p); /* or NULL */
    void *progress_context;
};

struct sf_run_result {
    int interrupted;         /* a signal stopped the run; the last frame is complete */
    long long written;       /* step of the last complete frame written, -1 when none */
    long long steps;         /* steps run */
};

/* Defaults: no length (steps, strain, time -1), frames only at the end,
 * checkpoints every 5 s. */
void sf_run_options_init(struct sf_run_options *o);
enum sf_err sf_run(const struct sf_run_options *o, struct sf_run_result *r);

#endif
