/* The scene's global keys (before the first section of a scene file): the
 * fluid and particle constants and the run guards the engine reads. Listed
 * first in the catalogue (sf_catalogue_get(0)). */
#include "sf_scene.h"

#include <math.h>

static const struct sf_param_desc params[] = {
    {"viscosity", SF_PARAM_NUMBER, "eta", "1", 0, 1e-300, HUGE_VAL, NULL, "fluid viscosity eta"},
    {"density", SF_PARAM_NUMBER, "rho", "1", 0, 1e-300, HUGE_VAL, NULL, "particle (= fluid) density rho"},
    {"overlap_warn", SF_PARAM_NUMBER, "a", "0.05", 0, 0, HUGE_VAL, NULL, "warn when the largest overlap exceeds this"},
    {"overlap_abort", SF_PARAM_NUMBER, "a", "0.2", 0, 0, HUGE_VAL, NULL, "stop with an error when the largest overlap exceeds this"},
};

const struct sf_component_desc sf_scene_globals = {"scene", "scene", NULL, NULL, "global physical constants and run guards",
                                                   params, sizeof params / sizeof *params};
