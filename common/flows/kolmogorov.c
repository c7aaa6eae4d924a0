/* kolmogorov: u = amplitude sin(2 pi y / Ly) x, periodic (sf-predict's
 * forcing "sin"). */
#include "sf_flow.h"

#include <math.h>

static double velocity(const struct sf_flow *f, double y)
{
    double k = 2 * M_PI / f->Ly;
    return f->rate * sin(k * y);
}

static double gradient(const struct sf_flow *f, double y)
{
    double k = 2 * M_PI / f->Ly;
    return f->rate * k * cos(k * y);
}

static double max_gradient(const struct sf_flow *f)
{
    double k = 2 * M_PI / f->Ly;
    return fabs(f->rate) * k;
}

static const struct sf_param_desc params[] = {
    {"amplitude", SF_PARAM_NUMBER, "a/time", NULL, 1, -HUGE_VAL, HUGE_VAL, NULL, "kappa in u_inf = kappa sin(2 pi y / Ly) x"},
};

const struct sf_flow_desc sf_flow_kolmogorov = {
    .about = {"flow", "kolmogorov", NULL, NULL, "Kolmogorov flow kappa sin(2 pi y/Ly), periodic", params,
              sizeof params / sizeof *params},
    .rate_param = "amplitude", .forcing = "sin",
    .velocity = velocity, .gradient = gradient, .max_gradient = max_gradient,
};
