/* sin3: u = amplitude sin^3(2 pi y / Ly) x, periodic (sf-predict's forcing
 * "sin3"). */
#include "sf_flow.h"

#include <math.h>

static double velocity(const struct sf_flow *f, double y)
{
    double k = 2 * M_PI / f->Ly, s = sin(k * y);
    return f->rate * s * s * s;
}

static double gradient(const struct sf_flow *f, double y)
{
    double k = 2 * M_PI / f->Ly, s = sin(k * y);
    return 3 * f->rate * k * s * s * cos(k * y);
}

/* at sin^2 = 2/3 */
static double max_gradient(const struct sf_flow *f)
{
    double k = 2 * M_PI / f->Ly;
    return fabs(f->rate) * k * 2 / sqrt(3.0);
}

static const struct sf_param_desc params[] = {
    {"amplitude", SF_PARAM_NUMBER, "a/time", NULL, 1, -HUGE_VAL, HUGE_VAL, NULL, "kappa in u_inf = kappa sin^3(2 pi y / Ly) x"},
};

const struct sf_flow_desc sf_flow_sin3 = {
    .about = {"flow", "sin3", NULL, NULL, "Kolmogorov-type flow kappa sin^3(2 pi y/Ly), periodic", params,
              sizeof params / sizeof *params},
    .rate_param = "amplitude", .forcing = "sin3",
    .velocity = velocity, .gradient = gradient, .max_gradient = max_gradient,
};
