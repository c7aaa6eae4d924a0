/* sf_scene: scene files (man sf-scene.5) — which flow, which integrator and
 * which effects a run uses, with their parameters.
 *
 *   # comment
 *   viscosity 1                 global keys come first
 *   flow kolmogorov             "flow NAME", "integrator NAME" and
 *     amplitude 0.1             "effect NAME" open a section; the key/value
 *   integrator verlet           lines after it belong to it (indentation is
 *   effect contact              only for the reader)
 *     stiffness 1e4
 *
 * Parsing checks every line against the catalogue (below) and
 * collects *all* problems, each as "file:line: message", before failing. The
 * resolved scene has every parameter, defaults filled in; sf_scene_format
 * writes it back as text that parses to the same scene. */
#ifndef SF_SCENE_H
#define SF_SCENE_H

#include <stddef.h>
#include "sf_err.h"

enum sf_param_type { SF_PARAM_NUMBER = 0, SF_PARAM_INTEGER, SF_PARAM_BOOL, SF_PARAM_CHOICE, SF_PARAM_PATH, SF_PARAM_HARMONICS };

struct sf_param_desc {
    const char *name;
    enum sf_param_type type;
    const char *unit;           /* e.g. "a", "1/time", "" */
    const char *default_value;  /* text; NULL = no default */
    int required;               /* 1: must be given (default_value is then NULL) */
    double min, max;            /* inclusive range for NUMBER/INTEGER */
    const char *choices;        /* CHOICE: "own|small" */
    const char *doc;            /* one line */
};

struct sf_component_desc {
    const char *kind;     /* "scene" (globals), "flow", "integrator" or "effect" */
    const char *name;
    const char *slot;     /* effects: contact, lubrication, lubrication_tangential, drag ... */
    const char *requires; /* effects: another effect that must be on, or NULL */
    const char *purpose;  /* one line */
    const struct sf_param_desc *params;
    size_t n_params;
};

struct sf_scene_value {
    const struct sf_param_desc *desc;
    char *text;       /* NULL when an optional parameter is unset */
    double number;    /* NUMBER, INTEGER, BOOL (0/1); CHOICE: index of the choice */
    int line;         /* 0 when it came from the default */
};

struct sf_scene_component {
    const struct sf_component_desc *desc;
    struct sf_scene_value *values;   /* desc->n_params entries, in desc order */
    int line;
};

struct sf_scene {
    struct sf_scene_component globals;
    struct sf_scene_component flow;
    struct sf_scene_component integrator;
    size_t n_effects;
    struct sf_scene_component *effects;
    /* every problem found by sf_scene_parse, "source:line: message" */
    size_t n_errors;
    char **errors;
};

/* Parse scene text. On failure returns SF_ERR_USAGE with scene->errors
 * filled (all of them) and the sf_err message "SOURCE: N problems". The
 * scene must be freed with sf_scene_free in every case. */
enum sf_err sf_scene_parse(const char *text, const char *source, struct sf_scene *scene);
/* Reads the scene file found by sf_scene_find. */
enum sf_err sf_scene_parse_file(const char *path, struct sf_scene *scene);
/* Where a scene named on the command line is: the path itself when it
 * exists; else, for a bare name (no '/'), NAME or NAME.scene in each
 * directory of $SF_PATH (colon-separated), then in the installed scenes
 * (BINDIR/../share/sf/scenes beside the running executable, else
 * SF_DATADIR/scenes) and a source tree's pipelines/scenes. Returns a malloc'd
 * path, or NULL with a message naming where it looked. */
char *sf_scene_find(const char *name);
void sf_scene_free(struct sf_scene *scene);
/* Canonical text with every parameter (malloc'd). */
char *sf_scene_format(const struct sf_scene *scene);

/* ---- a parsed scene's values (sf_scene_value.c: what components read) ---- */
/* The component named `name` among the effects, or NULL when it is off. */
const struct sf_scene_component *sf_scene_effect(const struct sf_scene *scene, const char *name);
const struct sf_scene_value *sf_scene_get(const struct sf_scene_component *c, const char *param);
double sf_scene_number(const struct sf_scene_component *c, const char *param);  /* NAN if unset */
const char *sf_scene_text(const struct sf_scene_component *c, const char *param); /* NULL if unset */
int sf_scene_is_set(const struct sf_scene_component *c, const char *param);

/* ---- the catalogue (sf_scene.c): every component a scene may name — the
 * global keys (sf_scene_globals.c), then the flows, integrators and effects
 * of common/{flows,integrators,effects}/list.h ---- */
extern const struct sf_component_desc sf_scene_globals;
size_t sf_catalogue_count(void);
const struct sf_component_desc *sf_catalogue_get(size_t i);
const struct sf_component_desc *sf_catalogue_find(const char *kind, const char *name);

#endif
