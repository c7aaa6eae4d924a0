/* sf_engine + Verlet against the analytic oracles of SPEC §6.1 (items 1–4, 8)
 * and the restart invariant. */
#include "check.h"
#include "engine_util.h"

static const double BOX[3] = {20, 20, 20};

/* v_n = (1 - b/2)^2 (1 - b)^(n-1) v_0 for a force -c v under the LAMMPS order
 * (SPEC §2.1: the half-step velocities follow (1 - b)^n exactly). */
static double oracle(double b, int n) { return (1 - b / 2) * (1 - b / 2) * pow(1 - b, n - 1); }

static void test_drag_relaxation(void)
{
    const char *scene = "flow rest\nintegrator verlet\n  dt 0.01\neffect drag\n";
    double r[2] = {1, 1.4}, x[6] = {5, 5, 5, 15, 15, 15}, v[6] = {1, -0.5, 0.25, 0.3, 0, 0};
    struct sys s;
    CHECK(sys_open(&s, scene, 2, BOX, r, x, v, 0, 0) == 0);
    for (int k = 0; k < 100; k++) sf_engine_step(s.e);
    for (int i = 0; i < 2; i++) {
        double tau_d = 2.0 * r[i] * r[i] / 9.0; /* 0.2222 small, 0.4356 large */
        double b = 0.01 / tau_d;
        for (int d = 0; d < 3; d++) CHECK_CLOSE(s.e->v[3 * i + d], oracle(b, 100) * v[3 * i + d], 1e-12, 1e-15);
    }
    sys_close(&s);

    /* Kolmogorov: relaxes to u_inf(y0), y fixed */
    const char *kol = "flow kolmogorov\n  amplitude 0.1\nintegrator verlet\n  dt 0.01\neffect drag\n";
    double x1[3] = {3, 4.1, 7}, v1[3] = {-0.2, 0, 0};
    CHECK(sys_open(&s, kol, 1, BOX, r, x1, v1, 0, 0) == 0);
    double U = 0.1 * sin(2 * M_PI * 4.1 / 20);
    for (int k = 0; k < 400; k++) sf_engine_step(s.e);
    double b = 0.01 / (2.0 / 9.0);
    CHECK_CLOSE(s.e->v[0] - U, oracle(b, 400) * (-0.2 - U), 1e-9, 1e-15);
    CHECK(s.e->x[1] == 4.1);
    CHECK(fabs(s.e->v[0] - U) < 1e-6);
    sys_close(&s);
}

static void test_rotational_relaxation(void)
{
    /* isolated sphere, log terms on: w -> w_inf = -gamma/2 z with tau_r = rho a^2 / (15 eta) */
    const char *scene = "flow shear\n  shear_rate 0.1\nintegrator verlet\n  dt 0.0004\neffect lubrication\n"
                        "effect lubrication_tangential\n";
    double r[1] = {1}, x[3] = {10, 10, 10};
    struct sys s;
    CHECK(sys_open(&s, scene, 1, BOX, r, x, NULL, 0, 0) == 0);
    CHECK(s.e->rotation == 1);
    s.e->omega[0] = 0.3;
    s.e->omega[2] = 0.2;
    sf_engine_forces(s.e);
    for (int k = 0; k < 500; k++) sf_engine_step(s.e);
    double b = 0.0004 / (1.0 / 15.0);
    CHECK_CLOSE(s.e->omega[0], oracle(b, 500) * 0.3, 1e-10, 1e-15);
    CHECK_CLOSE(s.e->omega[2] - (-0.05), oracle(b, 500) * (0.2 + 0.05), 1e-10, 1e-15);
    sys_close(&s);
}

/* Two equal spheres pushed together by +-F along x, drag on, fluid at rest. */
static void test_squeeze_approach(void)
{
    const char *scene = "flow rest\nintegrator verlet\n  dt_over_tau_lub 0.9\neffect contact\n  stiffness 1e4\n"
                        "effect lubrication\neffect drag\n";
    double r[2] = {1, 1}, x[6] = {8, 10, 10, 10.05, 10, 10};
    double fext[6] = {1, 0, 0, -1, 0, 0};
    struct sys s;
    CHECK(sys_open(&s, scene, 2, BOX, r, x, NULL, 0, 0) == 0);
    s.e->external_force = fext;
    sf_engine_forces(s.e);
    double t_hc = -1, t_0 = -1, h_prev = 0.05, t_prev = 0;
    while (s.e->time < 29) {
        sf_engine_step(s.e);
        double h = s.e->x[3] - s.e->x[0] - 2;
        if (t_hc < 0 && h <= 1e-3) t_hc = t_prev + (s.e->time - t_prev) * (h_prev - 1e-3) / (h_prev - h);
        if (t_0 < 0 && h <= 0) t_0 = t_prev + (s.e->time - t_prev) * h_prev / (h_prev - h);
        h_prev = h;
        t_prev = s.e->time;
    }
    /* closed form 2Ft = 6 pi a (h0 - h) + 3 pi a^2 ln(h0/h): 18.897; below h_c: 4.722 */
    CHECK_CLOSE(t_hc, 18.897, 2e-3, 0);
    CHECK_CLOSE(t_0 - t_hc, 4.722, 2e-3, 0);
    /* steady overlap F/k */
    CHECK_CLOSE(2 - (s.e->x[3] - s.e->x[0]), 1e-4, 1e-3, 0);
    sys_close(&s);
}

/* Free approach without drag: stop gap h0 exp(-m* w0 / (6 pi a*^2)) */
static double stop_gap(double w0, double c_dt, double t_end)
{
    char scene[200];
    snprintf(scene, sizeof scene, "flow rest\nintegrator verlet\n  dt_over_tau_lub %g\neffect contact\neffect lubrication\n",
             c_dt);
    double r[2] = {1, 1}, x[6] = {8, 10, 10, 10.05, 10, 10}, v[6] = {w0 / 2, 0, 0, -w0 / 2, 0, 0};
    struct sys s;
    if (sys_open(&s, scene, 2, BOX, r, x, v, 0, 0)) return NAN;
    while (s.e->time < t_end) sf_engine_step(s.e);
    double h = s.e->x[3] - s.e->x[0] - 2;
    CHECK(fabs(s.e->v[0]) < 1e-5 * w0);
    sys_close(&s);
    return h;
}

static void test_inertial_stop(void)
{
    /* w0 = 5 stops at 0.05 e^(-2.222) = 5.42e-3 (the scheme's error is O(dt): 0.6% at dt = 0.1 tau_lub) */
    CHECK_CLOSE(stop_gap(5, 0.1, 0.04), 0.05 * exp(-5 / 2.25), 1e-2, 0);
    /* w0 = 10 reaches h_c with w_c = 1.198, stops at h_c - w_c tau_lub = 4.68e-4. The small difference
     * of large numbers makes the O(dt) error larger: extrapolate from dt = 0.02 and 0.01 tau_lub. */
    double h2 = stop_gap(10, 0.02, 0.025), h1 = stop_gap(10, 0.01, 0.025);
    CHECK_CLOSE(2 * h1 - h2, 1e-3 - (10 - 2.25 * log(50)) * 4.0 / 9.0 * 1e-3, 5e-3, 0);
    CHECK(h2 > h1 && h1 > 4.68e-4); /* converging from above */
}

/* Isolated pair at h = h_c/2, drag off: relative velocity decays for dt < 2 tau_lub, grows above. */
static double stability_ratio(double c_dt, int *sign_flips)
{
    const char *scene = "flow rest\nintegrator verlet\neffect lubrication\n";
    double r[2] = {1, 1}, x[6] = {8, 10, 10, 10.0005, 10, 10}, v[6] = {1e-9, 0, 0, -1e-9, 0, 0};
    struct sys s;
    if (sys_open(&s, scene, 2, BOX, r, x, v, 1, c_dt * 4.0 / 9.0 * 1e-3)) return NAN;
    sf_engine_step(s.e); /* the first step also carries the start-up half kick */
    double w0 = s.e->v[0] - s.e->v[3], w = w0;
    *sign_flips = 0;
    for (int k = 0; k < 40; k++) {
        sf_engine_step(s.e);
        double wn = s.e->v[0] - s.e->v[3];
        if (wn * w < 0) (*sign_flips)++;
        w = wn;
    }
    sys_close(&s);
    return fabs(w / w0);
}

static void test_stability(void)
{
    int flips;
    CHECK(stability_ratio(0.9, &flips) < 1e-10);
    CHECK(flips == 0);
    CHECK(stability_ratio(1.9, &flips) < 0.1);
    CHECK(flips > 0);
    CHECK(stability_ratio(2.1, &flips) > 40); /* 1.1^40 = 45 */
    /* the refusal: dt above tau_lub without --force */
    struct sys s;
    memset(&s, 0, sizeof s);
    double r[2] = {1, 1}, x[6] = {8, 10, 10, 10.0005, 10, 10};
    sys_frame(&s.frame, 2, BOX, r, x, NULL);
    CHECK(sf_scene_parse("flow rest\nintegrator verlet\n  dt 1e-3\neffect lubrication\n", "t", &s.scene) == SF_OK);
    CHECK(sf_engine_create(&s.e, &s.scene, &s.frame, 0, 0) == SF_ERR_USAGE);
    CHECK(strstr(sf_err_message(), "dt/tau_lub = 2.25") != NULL);
    CHECK(s.e == NULL);
    sf_scene_free(&s.scene);
    sf_frame_free(&s.frame);
}

/* A jittered lattice, some large spheres, sheared with every effect. */
static void lattice(size_t n_side, double spacing, unsigned long long seed, double *r, double *x, double *v,
                    double gamma, double L)
{
    size_t k = 0;
    for (size_t a = 0; a < n_side; a++)
        for (size_t b = 0; b < n_side; b++)
            for (size_t c = 0; c < n_side; c++, k++) {
                r[k] = (k % 3 == 0) ? 1.2 : 1.0;
                x[3 * k] = (a + 0.5) * spacing + 0.05 * (urand(&seed) - 0.5);
                x[3 * k + 1] = (b + 0.5) * spacing + 0.05 * (urand(&seed) - 0.5);
                x[3 * k + 2] = (c + 0.5) * spacing + 0.05 * (urand(&seed) - 0.5);
                v[3 * k] = gamma * (x[3 * k + 1] - L / 2) + 0.01 * (urand(&seed) - 0.5);
                v[3 * k + 1] = 0.01 * (urand(&seed) - 0.5);
                v[3 * k + 2] = 0.01 * (urand(&seed) - 0.5);
            }
}

static const char *FULL = "flow shear\n  shear_rate 0.05\nintegrator verlet\neffect contact\n  stiffness 1e4\n"
                          "effect lubrication\neffect lubrication_tangential\neffect drag\n";

static void test_restart(void)
{
    enum { S = 6, N = S * S * S };
    double spacing = 2.25, L = S * spacing, box[3] = {L, L, L};
    static double r[N], x[3 * N], v[3 * N];
    lattice(S, spacing, 7, r, x, v, 0.05, L);
    struct sys a, b;
    CHECK(sys_open(&a, FULL, N, box, r, x, v, 0, 0) == 0);
    for (int k = 0; k < 300; k++) sf_engine_step(a.e);
    CHECK(sys_open(&b, FULL, N, box, r, x, v, 0, 0) == 0);
    for (int k = 0; k < 150; k++) sf_engine_step(b.e);
    /* checkpoint through a frame, restart from it */
    struct sf_frame fr;
    sf_frame_init(&fr);
    sf_frame_copy(&fr, &b.frame);
    CHECK(sf_engine_to_frame(b.e, &fr) == SF_OK);
    struct sf_engine *c = NULL;
    CHECK(sf_engine_create(&c, &b.scene, &fr, 0, 0) == SF_OK);
    CHECK(c && sf_engine_start(c, &fr) == SF_OK);
    for (int k = 0; k < 150; k++) sf_engine_step(c);
    CHECK(c->step == a.e->step);
    CHECK(c->time == a.e->time);
    CHECK(c->le_offset == a.e->le_offset);
    CHECK(memcmp(c->x, a.e->x, sizeof x) == 0);
    CHECK(memcmp(c->v, a.e->v, sizeof v) == 0);
    CHECK(memcmp(c->omega, a.e->omega, sizeof v) == 0);
    CHECK(memcmp(c->force, a.e->force, sizeof v) == 0);
    CHECK(a.e->max_overlap > 0); /* the test does exercise contacts */
    sf_engine_destroy(c);
    sf_frame_free(&fr);
    sys_close(&a);
    sys_close(&b);
}

int main(void)
{
    test_drag_relaxation();
    test_rotational_relaxation();
    test_squeeze_approach();
    test_inertial_stop();
    test_stability();
    test_restart();
    CHECK_DONE();
}
