/* The integrator registry: every integrator is one descriptor and one line
 * of common/integrators/list.h. This test builds the registry
 * (common/sf_integrator.c) from that list plus one line for a test-only
 * integrator (tests/unit/integrators/test_euler.c) and checks that, with no
 * other file touched, the integrator is in the catalogue, parses from a scene
 * (its parameter table: defaults, ranges, unknown keys), runs, and stamps its
 * frame metadata (sf.run.integrator and its own key, which it reads back on a
 * restart and which sf-run would keep); and that the registry is unique and
 * complete. */
#define SF_INTEGRATOR_LIST "integrator_list.h"
#include "../../common/sf_integrator.c"
#include "integrators/test_euler.c"

#include "check.h"
#include "engine_util.h"

static const double BOX[3] = {20, 20, 20};

/* names unique; catalogue entries of kind integrator, found by name and
 * listed once; hooks present; metadata keys unique and not the engine's */
static void test_unique_complete(void)
{
    CHECK(sf_integrator_count() == 3);
    CHECK(sf_integrator_find("test_euler") == &sf_integrator_test_euler);
    CHECK(sf_integrator_find("verlet") == sf_integrator_get(0)); /* the default comes first */
    CHECK(sf_integrator_find("nope") == NULL && sf_integrator_get(3) == NULL);
    for (size_t i = 0; i < sf_integrator_count(); i++) {
        const struct sf_integrator_desc *d = sf_integrator_get(i);
        CHECK(!strcmp(d->about.kind, "integrator"));
        CHECK(d->about.purpose && d->about.purpose[0]);
        CHECK(d->init && d->start && d->step);
        CHECK(sf_catalogue_find("integrator", d->about.name) == &d->about);
        int listed = 0;
        for (size_t c = 0; c < sf_catalogue_count(); c++) listed += sf_catalogue_get(c) == &d->about;
        CHECK(listed == 1);
        int skin = 0;
        for (size_t p = 0; p < d->about.n_params; p++) skin += !strcmp(d->about.params[p].name, "skin");
        CHECK(skin == 1); /* the engine reads the skin from the integrator's section */
        for (size_t j = 0; j < i; j++) CHECK(strcmp(sf_integrator_get(j)->about.name, d->about.name));
        for (size_t m = 0; m < d->n_meta; m++) {
            CHECK(!sf_meta_find(sf_engine_meta, SF_ENGINE_META_COUNT, d->meta[m].key));
            CHECK(sf_meta_find(d->meta, d->n_meta, d->meta[m].key) == &d->meta[m]);
        }
    }
}

static void test_added_integrator(void)
{
    /* the scene parser knows its table: a default, a range, an unknown key */
    struct sf_scene sc;
    CHECK(sf_scene_parse("flow rest\nintegrator test_euler\neffect drag\n", "t", &sc) == SF_OK);
    CHECK(sc.integrator.desc == &sf_integrator_test_euler.about && sf_scene_number(&sc.integrator, "dt") == 0.01);
    sf_scene_free(&sc);
    CHECK(sf_scene_parse("flow rest\nintegrator test_euler\n  dt 5\n  stepz 3\neffect drag\n", "t", &sc) == SF_ERR_USAGE);
    CHECK(sc.n_errors == 2);
    sf_scene_free(&sc);

    /* drag on a lone particle: v_{k+1} = v_k (1 - dt c/m) exactly as Euler steps it */
    const char *scene = "flow rest\nintegrator test_euler\n  dt 0.01\neffect drag\n";
    double r[1] = {1}, x[3] = {3, 4, 5}, v[3] = {0.5, 0, 0};
    struct sys s;
    CHECK(sys_open(&s, scene, 1, BOX, r, x, v, 0, 0) == 0);
    double m = 4.0 / 3.0 * M_PI, c = 6 * M_PI, u = 0.5;
    for (int k = 0; k < 7; k++) {
        CHECK(sf_engine_step(s.e) == SF_OK);
        u += 0.01 * (1 / m) * (-c * u);
    }
    CHECK(s.e->v[0] == u);
    struct sf_engine_info in;
    sf_engine_info(s.e, &in);
    CHECK(in.step == 7 && !strcmp(in.integrator, "test_euler"));
    CHECK(sf_engine_to_frame(s.e, &s.frame) == SF_OK);
    const char *val = sf_frame_meta_get(&s.frame, "sf.run.integrator");
    CHECK(val && !strcmp(val, "test_euler"));
    val = sf_frame_meta_get(&s.frame, "sf.run.test_euler_steps");
    CHECK(val && !strcmp(val, "7"));
    CHECK(sf_engine_writes_meta(s.e, "sf.run.test_euler_steps") && !sf_engine_writes_meta(s.e, "sf.run.solver_solves"));

    /* a restart from that frame reads its key back; a bad value is an error naming it */
    struct sf_engine *re = NULL;
    CHECK(sf_engine_create(&re, &s.scene, &s.frame, 0, 0) == SF_OK && sf_engine_start(re, &s.frame) == SF_OK);
    CHECK(((struct test_euler *)re->integrator_state)->steps == 7);
    sf_engine_destroy(re);
    sf_frame_meta_set(&s.frame, "sf.run.test_euler_steps", "seven");
    re = NULL;
    CHECK(sf_engine_create(&re, &s.scene, &s.frame, 0, 0) == SF_OK && sf_engine_start(re, &s.frame) == SF_ERR_FORMAT);
    CHECK(strstr(sf_err_message(), "sf.run.test_euler_steps") && strstr(sf_err_message(), "'seven'"));
    sf_engine_destroy(re);
    sys_close(&s);
}

int main(void)
{
    (void)urand;
    test_unique_complete();
    test_added_integrator();
    CHECK_DONE();
}
