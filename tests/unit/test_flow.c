/* sf_flow: every flow's velocity and gradient against closed forms, the
 * gradient against a centred difference of the velocity, the largest
 * gradient, and the harmonics parser's errors. */
#include "check.h"
#include "sf_err.h"
#include "sf_flow.h"
#include "sf_parse.h"
#include "sf_scene.h"

#include <string.h>

static void check_gradient_consistent(const struct sf_flow *f)
{
    /* d/dy of the velocity by a centred difference, h = 1e-5 Ly: error O(h^2 f''') */
    double h = 1e-5 * f->Ly;
    for (int i = 0; i < 97; i++) {
        double y = (i + 0.37) * f->Ly / 97;
        double fd = (sf_flow_velocity(f, y + h) - sf_flow_velocity(f, y - h)) / (2 * h);
        CHECK_CLOSE(sf_flow_gradient(f, y), fd, 1e-6, 1e-8 * sf_flow_max_gradient(f));
    }
}

static double sampled_max_gradient(const struct sf_flow *f)
{
    double m = 0;
    for (int i = 0; i < 200000; i++) {
        double g = fabs(sf_flow_gradient(f, i * f->Ly / 200000));
        if (g > m) m = g;
    }
    return m;
}

static void test_closed_forms(void)
{
    struct sf_flow f;
    const double L = 100, k = 2 * M_PI / L;
    sf_flow_init(&f, &sf_flow_kolmogorov, 0.2, L);
    CHECK_CLOSE(sf_flow_velocity(&f, 25), 0.2, 1e-15, 0);
    CHECK_CLOSE(sf_flow_max_gradient(&f), 0.2 * k, 1e-15, 0);
    check_gradient_consistent(&f);
    sf_flow_init(&f, &sf_flow_sin3, 0.2, L);
    CHECK_CLOSE(sf_flow_velocity(&f, 75), -0.2, 1e-15, 0);
    CHECK_CLOSE(sf_flow_max_gradient(&f), 0.2 * k * 2 / sqrt(3.0), 1e-15, 0);
    CHECK_CLOSE(sf_flow_max_gradient(&f), sampled_max_gradient(&f), 1e-8, 0);
    check_gradient_consistent(&f);
    sf_flow_init(&f, &sf_flow_shear, 0.01, L);
    CHECK_CLOSE(sf_flow_velocity(&f, 0), -0.5, 1e-15, 0);
    CHECK_CLOSE(sf_flow_gradient(&f, 3), 0.01, 0, 0);
}

static void test_harmonics(void)
{
    struct sf_flow f;
    const double L = 100, k = 2 * M_PI / L, kappa = 0.3;
    sf_flow_init(&f, &sf_flow_harmonics, kappa, L);
    CHECK(sf_flow_set_harmonics(&f, "1:1,2:0.3", "modes") == SF_OK);
    CHECK(f.n_modes == 2);
    CHECK(!strcmp(f.desc->about.name, "harmonics"));
    for (int i = 0; i < 10; i++) {
        double y = 7.3 * i;
        CHECK_CLOSE(sf_flow_velocity(&f, y), kappa * (sin(k * y) + 0.3 * sin(2 * k * y)), 1e-14, 1e-16);
        CHECK_CLOSE(sf_flow_gradient(&f, y), kappa * k * (cos(k * y) + 0.6 * cos(2 * k * y)), 1e-14, 1e-16);
    }
    /* the largest |f'| is at y = 0: kappa k (1 + 0.6) */
    CHECK_CLOSE(sf_flow_max_gradient(&f), kappa * k * 1.6, 1e-12, 0);
    check_gradient_consistent(&f);
    /* a phase of 90 degrees is a cosine; the maximum is found off the samples */
    CHECK(sf_flow_set_harmonics(&f, "1:1,3:0.2:90", "modes") == SF_OK);
    CHECK_CLOSE(sf_flow_velocity(&f, 0), kappa * 0.2, 1e-14, 0);
    CHECK_CLOSE(sf_flow_max_gradient(&f), sampled_max_gradient(&f), 1e-8, 0);
    check_gradient_consistent(&f);
    sf_flow_free(&f);
}

static void test_harmonics_errors(void)
{
    struct sf_harmonic h[SF_MAX_HARMONICS];
    int n;
    static const char *bad[] = {"", "1", "1:", "0:1", "33:1", "1:1,1:2", "1:x", "1:1:2:3", "1:0,2:0", "1:nan",
                                "1:1,,2:1", "a:1"};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        enum sf_err e = sf_parse_harmonics(bad[i], "--forcing", h, &n);
        CHECK(e == SF_ERR_USAGE);
        CHECK(strstr(sf_err_message(), "--forcing") != NULL);
    }
    CHECK(sf_parse_harmonics("2:-0.5:45", "m", h, &n) == SF_OK && n == 1 && h[0].n == 2);
    CHECK_CLOSE(h[0].phase, M_PI / 4, 1e-15, 0);
    CHECK_CLOSE(h[0].amplitude, -0.5, 0, 0);
}

static void test_scene(void)
{
    struct sf_scene s;
    CHECK(sf_scene_parse("flow harmonics\n  amplitude 0.5\n  modes 1:1,2:0.3\n", "h.scene", &s) == SF_OK);
    struct sf_flow f;
    CHECK(sf_flow_from_scene(&f, &s, 50) == SF_OK);
    CHECK(f.desc == &sf_flow_harmonics && f.n_modes == 2);
    CHECK_CLOSE(sf_flow_velocity(&f, 12.5), 0.5 * (1 + 0.3 * sin(M_PI)), 1e-14, 0);
    sf_flow_free(&f);
    sf_scene_free(&s);
    /* a bad mode list is a scene error with its line */
    CHECK(sf_scene_parse("flow harmonics\n  amplitude 0.5\n  modes 1:1,40:1\n", "h.scene", &s) == SF_ERR_USAGE);
    int found = 0;
    for (size_t i = 0; i < s.n_errors; i++) found |= strstr(s.errors[i], "h.scene:3: modes") != NULL;
    CHECK(found);
    sf_scene_free(&s);
}

int main(void)
{
    test_closed_forms();
    test_harmonics();
    test_harmonics_errors();
    test_scene();
    CHECK_DONE();
}
