/* rest: quiescent fluid, u = 0. */
#include "sf_flow.h"

static double zero(const struct sf_flow *f, double y) { (void)f; (void)y; return 0; }
static double max_zero(const struct sf_flow *f) { (void)f; return 0; }

const struct sf_flow_desc sf_flow_rest = {
    .about = {"flow", "rest", NULL, NULL, "quiescent fluid, u_inf = 0", NULL, 0},
    .at_rest = 1, .direct = 1,
    .velocity = zero, .gradient = zero, .max_gradient = max_zero,
};
