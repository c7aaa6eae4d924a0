/* The effect registry: every effect is one descriptor and one line of
 * common/effects/list.h. This test builds the registry (common/sf_effect.c)
 * from that list plus one line for a test-only effect
 * (tests/unit/effects/test_repulsion.c) and checks that, with no other file
 * touched, the effect is in the catalogue, parses from a scene, acts, limits
 * the timestep and stamps its frame metadata; and that the registry is unique
 * and complete. */
#define SF_EFFECT_LIST "registry_list.h"
#include "../../common/sf_effect.c"
#include "effects/test_repulsion.c"

#include "check.h"
#include "engine_util.h"

static const double BOX[3] = {20, 20, 20};

/* names unique; catalogue entries of kind effect, found by name and listed;
 * every metadata key names a parameter and is unique */
static void test_unique_complete(void)
{
    CHECK(sf_effect_count() == 5);
    CHECK(sf_effect_find("test_repulsion") == &sf_effect_test_repulsion);
    for (size_t i = 0; i < sf_effect_count(); i++) {
        const struct sf_effect_desc *d = sf_effect_get(i);
        CHECK(!strcmp(d->about.kind, "effect"));
        CHECK(d->about.purpose && d->about.purpose[0]);
        CHECK(d->init && d->compute && d->free);
        CHECK(sf_catalogue_find("effect", d->about.name) == &d->about);
        int listed = 0;
        for (size_t c = 0; c < sf_catalogue_count(); c++) listed += sf_catalogue_get(c) == &d->about;
        CHECK(listed == 1);
        for (size_t j = 0; j < i; j++) CHECK(strcmp(sf_effect_get(j)->about.name, d->about.name));
        for (size_t m = 0; m < d->n_meta; m++) {
            int found = 0;
            for (size_t p = 0; p < d->about.n_params; p++) found += !strcmp(d->about.params[p].name, d->meta[m].param);
            CHECK(found == 1);
            for (size_t j = 0; j <= i; j++)
                for (size_t q = 0; q < sf_effect_get(j)->n_meta; q++)
                    if (j < i || q < m) CHECK(strcmp(sf_effect_get(j)->meta[q].key, d->meta[m].key));
        }
    }
}

static void test_added_effect(void)
{
    double r[2] = {1, 1.4}, x[6] = {5, 5, 5, 15, 15, 15};
    struct sys s;
    /* a strong force sets the limit (below contact's), and dt above it is refused naming it */
    const char *strong = "flow rest\nintegrator verlet\neffect contact\neffect test_repulsion\n  force 1e8\n";
    CHECK(sys_create(&s, strong, 2, BOX, r, x, NULL, 1, 0) == 0);
    double m = 4.0 / 3.0 * M_PI;
    CHECK(s.e->dt_limit == sqrt(2 * 0.01 * m / 1e8));
    CHECK(!strcmp(s.e->limit_name, "test_repulsion"));
    sys_close(&s);
    memset(&s, 0, sizeof s);
    CHECK(sys_create(&s, strong, 2, BOX, r, x, NULL, 0, 0) == 1);
    CHECK(strstr(sf_err_message(), "set by test_repulsion") != NULL);
    sys_close(&s);

    /* a weak one: contact sets the limit, the force acts, the frame carries it */
    const char *weak = "flow rest\nintegrator verlet\n  dt 0.001\neffect contact\neffect test_repulsion\n  force 2.5\n";
    CHECK(sys_open(&s, weak, 2, BOX, r, x, NULL, 0, 0) == 0);
    CHECK(!strcmp(s.e->limit_name, "contact"));
    for (int k = 0; k < 10; k++) CHECK(sf_engine_step(s.e) == SF_OK);
    CHECK_CLOSE(s.e->v[0], 2.5 * 0.01 / m, 1e-12, 0);
    CHECK_CLOSE(s.e->v[3], 2.5 * 0.01 / (m * 1.4 * 1.4 * 1.4), 1e-12, 0);
    CHECK(s.e->v[1] == 0 && s.e->v[4] == 0);
    CHECK(sf_engine_to_frame(s.e, &s.frame) == SF_OK);
    const char *v = sf_frame_meta_get(&s.frame, "sf.run.test_force");
    CHECK(v && !strcmp(v, "2.5"));
    v = sf_frame_meta_get(&s.frame, "sf.run.h_c");
    CHECK(v && !strcmp(v, "0"));
    sys_close(&s);

    /* off: the key is still written, with its `off` text */
    CHECK(sys_open(&s, "flow rest\nintegrator verlet\n  dt 0.001\neffect contact\n", 2, BOX, r, x, NULL, 0, 0) == 0);
    CHECK(sf_engine_to_frame(s.e, &s.frame) == SF_OK);
    v = sf_frame_meta_get(&s.frame, "sf.run.test_force");
    CHECK(v && !strcmp(v, "0"));
    sys_close(&s);
}

int main(void)
{
    (void)urand;
    test_unique_complete();
    test_added_effect();
    CHECK_DONE();
}
