/* test_cosine: u = amplitude cos(2 pi y / Ly) x, periodic — a test-only
 * flow, written as a file in common/flows/ would be. test_flow_registry.c
 * registers it with one line (flow_list.h) and nothing else. */
#include "sf_flow.h"

#include <math.h>

static double velocity(const struct sf_flow *f, double y)
{
    double k = 2 * M_PI / f->Ly;
    return f->rate * cos(k * y);
}

static double gradient(const struct sf_flow *f, double y)
{
    double k = 2 * M_PI / f->Ly;
    return -f->rate * k * sin(k * y);
}

static double max_gradient(const struct sf_flow *f) { return fabs(f->rate) * 2 * M_PI / f->Ly; }

static const struct sf_param_desc params[] = {
    {"amplitude", SF_PARAM_NUMBER, "a/time", NULL, 1, -HUGE_VAL, HUGE_VAL, NULL, "kappa in u_inf = kappa cos(2 pi y / Ly) x"},
};

const struct sf_flow_desc sf_flow_test_cosine = {
    .about = {"flow", "test_cosine", NULL, NULL, "kappa cos(2 pi y/Ly), periodic (test only)", params,
              sizeof params / sizeof *params},
    .rate_param = "amplitude",
    .velocity = velocity, .gradient = gradient, .max_gradient = max_gradient,
};
