/* Helpers for the engine tests: build a frame from arrays and an engine from
 * scene text. */
#ifndef SF_ENGINE_UTIL_H
#define SF_ENGINE_UTIL_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sf_engine_impl.h"

struct sys {
    struct sf_scene scene;
    struct sf_frame frame;
    struct sf_engine *e;
};

static void sys_frame(struct sf_frame *f, size_t n, const double box[3], const double *radius, const double *x,
                      const double *v)
{
    sf_frame_init(f);
    sf_frame_resize(f, n);
    sf_frame_add_standard(f);
    memcpy(f->box, box, 3 * sizeof(double));
    memcpy(sf_frame_f64(f, SF_FIELD_RADIUS, 1), radius, n * sizeof(double));
    memcpy(sf_frame_f64(f, SF_FIELD_POSITION, 3), x, 3 * n * sizeof(double));
    if (v) memcpy(sf_frame_f64(f, SF_FIELD_VELOCITY, 3), v, 3 * n * sizeof(double));
}

/* The engine, not started (a test may set external forces first). Returns 0
 * on success; prints the error otherwise. */
static inline int sys_create(struct sys *s, const char *scene_text, size_t n, const double box[3],
                             const double *radius, const double *x, const double *v, int force, double dt)
{
    memset(s, 0, sizeof *s);
    sys_frame(&s->frame, n, box, radius, x, v);
    if (sf_scene_parse(scene_text, "test", &s->scene)) {
        for (size_t k = 0; k < s->scene.n_errors; k++) fprintf(stderr, "%s\n", s->scene.errors[k]);
        return 1;
    }
    if (sf_engine_create(&s->e, &s->scene, &s->frame, force, dt)) {
        fprintf(stderr, "engine: %s\n", sf_err_message());
        return 1;
    }
    return 0;
}

/* sys_create, then started. Returns 0 on success; prints the error otherwise. */
static int sys_open(struct sys *s, const char *scene_text, size_t n, const double box[3], const double *radius,
                    const double *x, const double *v, int force, double dt)
{
    if (sys_create(s, scene_text, n, box, radius, x, v, force, dt)) return 1;
    if (sf_engine_start(s->e, &s->frame)) {
        fprintf(stderr, "start: %s\n", sf_err_message());
        return 1;
    }
    return 0;
}

/* The engine's index of the frame's particle i (the engine reorders its
 * particles every sort_every steps: sf_engine_sort). */
static inline size_t sys_index(const struct sys *s, size_t i)
{
    if (!s->e->order) return i;
    for (size_t k = 0; k < s->e->n; k++)
        if ((size_t)s->e->order[k] == i) return k;
    return SIZE_MAX;
}

/* The engine's state written into a checkpoint frame fr (a copy of s->frame
 * with the engine's fields): 0 on success. */
static inline int sys_checkpoint(struct sys *s, struct sf_frame *fr)
{
    sf_frame_init(fr);
    if (sf_frame_copy(fr, &s->frame) || sf_engine_to_frame(s->e, fr)) {
        fprintf(stderr, "checkpoint: %s\n", sf_err_message());
        return 1;
    }
    return 0;
}

/* Restart s from the checkpoint fr (which s then owns as its frame): a new
 * engine created and started from it, as sf-run does. 0 on success. */
static inline int sys_restart(struct sys *s, struct sf_frame *fr)
{
    sf_engine_destroy(s->e);
    s->e = NULL;
    sf_frame_free(&s->frame);
    s->frame = *fr;
    if (sf_engine_create(&s->e, &s->scene, &s->frame, 0, 0) || sf_engine_start(s->e, &s->frame)) {
        fprintf(stderr, "restart: %s\n", sf_err_message());
        return 1;
    }
    return 0;
}

static void sys_close(struct sys *s)
{
    sf_engine_destroy(s->e);
    sf_scene_free(&s->scene);
    sf_frame_free(&s->frame);
}

/* Deterministic uniform numbers in [0, 1). */
static double urand(unsigned long long *state)
{
    *state = *state * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(*state >> 11) * (1.0 / 9007199254740992.0);
}

#endif
