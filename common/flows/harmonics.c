/* harmonics: u = amplitude sum_m A_m sin(2 pi n_m y / Ly + P_m) x, periodic;
 * the modes "N:A[:P],..." (sf_parse_harmonics) are sf-predict's forcing. */
#include "sf_flow.h"

#include <math.h>

/* sum_m A_m sin(k n_m y + P_m) (deriv 0) or its y-derivative (deriv 1) */
static double harmonic_sum(const struct sf_flow *f, double y, int deriv)
{
    double k = 2 * M_PI / f->Ly, s = 0;
    for (int m = 0; m < f->n_modes; m++) {
        const struct sf_harmonic *h = &f->modes[m];
        double arg = k * h->n * y + h->phase;
        s += deriv ? h->amplitude * k * h->n * cos(arg) : h->amplitude * sin(arg);
    }
    return s;
}

static double velocity(const struct sf_flow *f, double y) { return f->rate * harmonic_sum(f, y, 0); }
static double gradient(const struct sf_flow *f, double y) { return f->rate * harmonic_sum(f, y, 1); }

/* sample 64 points per period of the highest mode, then refine the best
 * sample by golden-section search on its bracket */
static double max_gradient(const struct sf_flow *f)
{
    double m = 0;
    int nmax = 1;
    for (int i = 0; i < f->n_modes; i++) nmax = f->modes[i].n > nmax ? f->modes[i].n : nmax;
    int ns = 64 * nmax;
    double h = f->Ly / ns, ybest = 0;
    for (int i = 0; i < ns; i++) {
        double g = fabs(harmonic_sum(f, i * h, 1));
        if (g > m) { m = g; ybest = i * h; }
    }
    double lo = ybest - h, hi = ybest + h, r = 0.5 * (sqrt(5.0) - 1);
    for (int it = 0; it < 60; it++) {
        double c = hi - r * (hi - lo), d = lo + r * (hi - lo);
        if (fabs(harmonic_sum(f, c, 1)) > fabs(harmonic_sum(f, d, 1))) hi = d; else lo = c;
    }
    double g = fabs(harmonic_sum(f, 0.5 * (lo + hi), 1));
    return fabs(f->rate) * (g > m ? g : m);
}

static enum sf_err setup(struct sf_flow *f, const struct sf_scene_component *c)
{
    return sf_flow_set_harmonics(f, sf_scene_text(c, "modes"), "modes");
}

static const struct sf_param_desc params[] = {
    {"amplitude", SF_PARAM_NUMBER, "a/time", NULL, 1, -HUGE_VAL, HUGE_VAL, NULL, "kappa in u_inf = kappa sum_m A_m sin(2 pi n_m y / Ly + P_m) x"},
    {"modes", SF_PARAM_HARMONICS, "", NULL, 1, 0, 0, NULL, "the harmonics as N:A[:P],... (wavenumber N in 1-32, amplitude A, phase P in degrees, default 0), e.g. 1:1,2:0.3"},
};

const struct sf_flow_desc sf_flow_harmonics = {
    .about = {"flow", "harmonics", NULL, NULL, "a sum of harmonics kappa sum_m A_m sin(2 pi n_m y/Ly + P_m), periodic",
              params, sizeof params / sizeof *params},
    .rate_param = "amplitude", .shape_param = "modes",
    .setup = setup, .velocity = velocity, .gradient = gradient, .max_gradient = max_gradient,
};
