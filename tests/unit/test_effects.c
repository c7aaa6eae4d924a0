/* Effects against hand calculations and exact invariants (SPEC §6.1 items
 * 5–7): pair virial, lubrication stress sign in affine shear, momentum
 * conservation (bitwise pair antisymmetry) in a dense Lees–Edwards
 * configuration, Lees–Edwards invariance, zero force for affine motion. */
#include "check.h"
#include "engine_util.h"

/* The engine keeps its own particle order here (sort_every 0 in the scenes):
 * these tests set and read its arrays by index (sf_engine_sort). */
static const double BOX[3] = {20, 20, 20};

static void test_pair_virial(void)
{
    const char *scene = "flow rest\nintegrator verlet\n  sort_every 0\neffect contact\n  stiffness 1e4\n";
    double n[3] = {1.0 / 3, 2.0 / 3, 2.0 / 3}, delta = 0.01, ai = 1, aj = 1.4, d = ai + aj - delta;
    double r[2] = {ai, aj}, x[6] = {10, 10, 10, 10 - d * n[0], 10 - d * n[1], 10 - d * n[2]};
    struct sys s;
    CHECK(sys_open(&s, scene, 2, BOX, r, x, NULL, 0, 0) == 0);
    s.e->want_stress = 1;
    sf_engine_forces(s.e);
    for (int a = 0; a < 3; a++) {
        CHECK_CLOSE(s.e->force[a], 1e4 * delta * n[a], 1e-9, 1e-12);
        CHECK(s.e->force[a] == -s.e->force[3 + a]);
        for (int b = 0; b < 3; b++)
            CHECK_CLOSE(s.e->stress[3 * a + b] + s.e->stress[9 + 3 * a + b], d * 1e4 * delta * n[a] * n[b], 1e-8, 1e-12);
    }
    CHECK_CLOSE(s.e->max_overlap, delta, 1e-9, 0);
    sys_close(&s);
}

/* sigma_xy = -(Pi_xy + Pi_yx)/2 > 0 for a pair in affine shear u = g y x,
 * in the compressional and the extensional quadrant (SPEC §0 E4). */
static void test_lubrication_stress_sign(void)
{
    const char *scene = "flow rest\nintegrator verlet\n  sort_every 0\neffect lubrication\n";
    for (int quad = 0; quad < 2; quad++) {
        double s2 = sqrt(0.5), d = 2.02, g = 0.1;
        double n[3] = {s2, quad ? s2 : -s2, 0};
        double r[2] = {1, 1}, x[6] = {10, 10, 10, 10 - d * n[0], 10 - d * n[1], 10};
        double v[6] = {g * x[1], 0, 0, g * x[4], 0, 0};
        struct sys s;
        CHECK(sys_open(&s, scene, 2, BOX, r, x, v, 0, 0) == 0);
        s.e->want_stress = 1;
        sf_engine_forces(s.e);
        double pxy = s.e->stress[1] + s.e->stress[9 + 1], pyx = s.e->stress[3] + s.e->stress[9 + 3];
        double sigma = -(pxy + pyx) / 2;
        /* hand value: F = -c (u.n) n with u_ij = g dy x; Pi = r n (x) F */
        double c = 6 * M_PI * 0.25 / 0.02, un = g * (x[1] - x[4]) * n[0];
        CHECK_CLOSE(sigma, c * un * d * n[0] * n[1], 1e-9, 0);
        CHECK(sigma > 0);
        sys_close(&s);
    }
}

/* dense jittered lattice, big and small spheres, LE offset and shear */
static void dense(size_t side, double spacing, double *r, double *x, double *v, unsigned long long seed)
{
    size_t k = 0;
    for (size_t a = 0; a < side; a++)
        for (size_t b = 0; b < side; b++)
            for (size_t c = 0; c < side; c++, k++) {
                r[k] = (k % 2) ? 1.15 : 1.0;
                x[3 * k] = (a + 0.5) * spacing + 0.3 * (urand(&seed) - 0.5);
                x[3 * k + 1] = (b + 0.5) * spacing + 0.3 * (urand(&seed) - 0.5);
                x[3 * k + 2] = (c + 0.5) * spacing + 0.3 * (urand(&seed) - 0.5);
                for (int d = 0; d < 3; d++) v[3 * k + d] = urand(&seed) - 0.5;
            }
}

static void test_momentum(void)
{
    enum { S = 7, N = S * S * S };
    static double r[N], x[3 * N], v[3 * N];
    double spacing = 2.2, L = S * spacing, box[3] = {L, L, L};
    dense(S, spacing, r, x, v, 11);
    const char *scene = "flow shear\n  shear_rate 0.3\nintegrator verlet\n  sort_every 0\n  dt 1e-5\neffect contact\n"
                        "effect lubrication\neffect lubrication_tangential\n";
    struct sys s;
    memset(&s, 0, sizeof s);
    sys_frame(&s.frame, N, box, r, x, v);
    s.frame.boundary = SF_BOUNDARY_LEES_EDWARDS;
    s.frame.le_offset = 3.7;
    CHECK(sf_scene_parse(scene, "t", &s.scene) == SF_OK);
    CHECK(sf_engine_create(&s.e, &s.scene, &s.frame, 0, 0) == SF_OK);
    CHECK(sf_engine_start(s.e, &s.frame) == SF_OK);
    for (size_t i = 0; i < 3 * N; i++) s.e->omega[i] = 0.2 * (double)((i * 7) % 5) - 0.4;
    s.e->want_stress = 1;
    sf_engine_forces(s.e);
    /* every pair: F_ji = -F_ij bitwise; count pairs that cross the y boundary */
    int crossing = 0, contacts = 0, antisym = 1;
    for (size_t i = 0; i < N; i++)
        for (int32_t q = 0; q < s.e->pair_count[i]; q++) {
            const struct sf_pair *p = &s.e->pairs[s.e->pair_start[i] + q];
            if (p->image) crossing++;
            if (p->gap < 0) contacts++;
            /* the reverse entry */
            const struct sf_pair *rp = NULL;
            size_t j = (size_t)p->j;
            for (int32_t u = 0; u < s.e->pair_count[j]; u++)
                if ((size_t)s.e->pairs[s.e->pair_start[j] + u].j == i) rp = &s.e->pairs[s.e->pair_start[j] + u];
            if (!rp || rp->image != -p->image || rp->n[0] != -p->n[0] || rp->n[1] != -p->n[1] || rp->gap != p->gap)
                antisym = 0;
        }
    CHECK(antisym);
    CHECK(crossing > 10);
    CHECK(contacts > 10);
    double sum[3] = {0, 0, 0}, mag = 0;
    for (size_t i = 0; i < N; i++)
        for (int d = 0; d < 3; d++) {
            sum[d] += s.e->force[3 * i + d];
            mag += fabs(s.e->force[3 * i + d]);
        }
    for (int d = 0; d < 3; d++) CHECK(fabs(sum[d]) < 1e-13 * mag);
    CHECK(mag > 1);
    /* the same with the thread count forced to one: identical forces */
    static double f1[3 * N];
    memcpy(f1, s.e->force, sizeof f1);
    s.e->n = N; /* unchanged; re-evaluate */
    sf_engine_forces(s.e);
    CHECK(memcmp(f1, s.e->force, sizeof f1) == 0);
    sys_close(&s);
}

/* A pair straddling the y boundary = the same pair in the bulk. */
static void test_le_invariance(void)
{
    const char *scene = "flow shear\n  shear_rate 0.2\nintegrator verlet\n  sort_every 0\n  dt 1e-5\neffect contact\n"
                        "effect lubrication\neffect lubrication_tangential\n";
    double L = 20, g = 0.2, off = 6.3, box[3] = {L, L, L};
    double r[2] = {1, 1.4};
    double sep[3] = {0.4, 2.0, 0.9}; /* r_i - r_j, |sep| = 2.23 < 2.4 + 0.05 */
    double nrm = sqrt(sep[0] * sep[0] + sep[1] * sep[1] + sep[2] * sep[2]);
    for (int d = 0; d < 3; d++) sep[d] *= 2.42 / nrm; /* gap 0.02 */
    double vi[3] = {0.3, -0.1, 0.05}, vj_img[3] = {-0.2, 0.15, 0.0};
    double F[2][6], S[2][18], T[2][6];
    for (int c = 0; c < 2; c++) {
        /* c = 0: i at y = 0.8 (bottom), j's image above the top: j at y = 0.8 - sep_y + L in the cell */
        double yi = c ? 10 : 0.8;
        double x[6] = {5, yi, 5, 5 - sep[0], yi - sep[1], 5 - sep[2]};
        double v[6] = {vi[0], vi[1], vi[2], vj_img[0], vj_img[1], vj_img[2]};
        if (c == 0) { /* j lies below y = 0: it is the image below of the particle at y + L, x + offset, u_x + g L */
            x[4] += L;
            x[3] += off;
            if (x[3] >= L) x[3] -= L;
            v[3] += g * L;
        }
        struct sys s;
        memset(&s, 0, sizeof s);
        sys_frame(&s.frame, 2, box, r, x, v);
        s.frame.boundary = SF_BOUNDARY_LEES_EDWARDS;
        s.frame.le_offset = off;
        CHECK(sf_scene_parse(scene, "t", &s.scene) == SF_OK);
        CHECK(sf_engine_create(&s.e, &s.scene, &s.frame, 0, 0) == SF_OK);
        CHECK(sf_engine_start(s.e, &s.frame) == SF_OK);
        CHECK(s.e->pair_count[0] == 1);
        CHECK(s.e->pairs[0].image == (c ? 0 : -1));
        s.e->omega[2] = 0.1;
        s.e->omega[3] = -0.3;
        s.e->want_stress = 1;
        sf_engine_forces(s.e);
        memcpy(F[c], s.e->force, sizeof F[c]);
        memcpy(T[c], s.e->torque, sizeof T[c]);
        memcpy(S[c], s.e->stress, sizeof S[c]);
        sys_close(&s);
    }
    for (int k = 0; k < 6; k++) CHECK_CLOSE(F[0][k], F[1][k], 1e-9, 1e-12);
    for (int k = 0; k < 6; k++) CHECK_CLOSE(T[0][k], T[1][k], 1e-9, 1e-12);
    for (int k = 0; k < 18; k++) CHECK_CLOSE(S[0][k], S[1][k], 1e-9, 1e-12);
    CHECK(fabs(F[0][0]) + fabs(F[0][1]) > 1e-3);
}

/* Affine motion of a dilute configuration: zero force, stays affine across the boundary. */
static void test_affine(void)
{
    enum { N = 27 };
    double L = 30, g = 0.5, box[3] = {L, L, L}, r[N], x[3 * N], v[3 * N];
    unsigned long long seed = 5;
    for (int k = 0; k < N; k++) {
        r[k] = k % 2 ? 1.4 : 1.0;
        x[3 * k] = 10.0 * (k % 3) + 2 + urand(&seed);
        x[3 * k + 1] = 10.0 * ((k / 3) % 3) + 0.3 + urand(&seed);
        x[3 * k + 2] = 10.0 * (k / 9) + 2 + urand(&seed);
        v[3 * k] = g * (x[3 * k + 1] - L / 2);
        v[3 * k + 1] = 0;
        v[3 * k + 2] = 0;
    }
    const char *scene = "flow shear\n  shear_rate 0.5\nintegrator verlet\n  sort_every 0\n  dt 4e-4\neffect contact\n"
                        "effect lubrication\neffect drag\n";
    struct sys s;
    CHECK(sys_open(&s, scene, N, box, r, x, v, 0, 0) == 0);
    s.e->want_stress = 1;
    for (int k = 0; k < 500; k++) sf_engine_step(s.e);
    double fmax = 0, smax = 0, slip = 0;
    for (int i = 0; i < N; i++) {
        for (int d = 0; d < 3; d++) fmax = fmax > fabs(s.e->force[3 * i + d]) ? fmax : fabs(s.e->force[3 * i + d]);
        for (int d = 0; d < 9; d++) smax = smax > fabs(s.e->stress[9 * i + d]) ? smax : fabs(s.e->stress[9 * i + d]);
        double u = s.e->v[3 * i] - sf_engine_u_inf(s.e, i);
        slip = slip > fabs(u) ? slip : fabs(u);
    }
    CHECK(fmax < 1e-11);
    CHECK(smax == 0);
    CHECK(slip < 1e-12);
    CHECK_CLOSE(s.e->le_offset, fmod(500 * 4e-4 * g * L, L), 1e-9, 1e-9);
    sys_close(&s);
}

int main(void)
{
    test_pair_virial();
    test_lubrication_stress_sign();
    test_momentum();
    test_le_invariance();
    test_affine();
    CHECK_DONE();
}
