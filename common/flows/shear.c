/* shear: simple shear u = shear_rate (y - Ly/2) x (mean zero), imposed by
 * Lees–Edwards boundaries. */
#include "sf_flow.h"

#include <math.h>

static double velocity(const struct sf_flow *f, double y) { return f->rate * (y - 0.5 * f->Ly); }
static double gradient(const struct sf_flow *f, double y) { (void)y; return f->rate; }
static double max_gradient(const struct sf_flow *f) { return fabs(f->rate); }

static const struct sf_param_desc params[] = {
    {"shear_rate", SF_PARAM_NUMBER, "1/time", NULL, 1, -HUGE_VAL, HUGE_VAL, NULL, "imposed shear rate; u_inf = shear_rate (y - Ly/2) x"},
};

const struct sf_flow_desc sf_flow_shear = {
    .about = {"flow", "shear", NULL, NULL, "simple shear with Lees-Edwards boundaries", params, sizeof params / sizeof *params},
    .rate_param = "shear_rate", .lees_edwards = 1, .homogeneous = 1, .direct = 1,
    .velocity = velocity, .gradient = gradient, .max_gradient = max_gradient,
};
