/* The flow registry: every flow is one descriptor and one line of
 * common/flows/list.h. This test builds the registry (common/sf_flow_registry.c) from
 * that list plus one line for a test-only flow (tests/unit/flows/test_cosine.c)
 * and checks that, with no other file touched, the flow is in the catalogue,
 * parses from a scene, and is the flow the engine's drag relaxes particles to;
 * and that the registry is unique and complete. */
#define SF_FLOW_LIST "flow_list.h"
#include "../../common/sf_flow_registry.c"
#include "flows/test_cosine.c"

#include "check.h"
#include "engine_util.h"

static const double BOX[3] = {20, 20, 20};

static int has_param(const struct sf_component_desc *c, const char *name)
{
    int found = 0;
    for (size_t p = 0; p < c->n_params; p++) found += !strcmp(c->params[p].name, name);
    return found;
}

/* names unique; catalogue entries of kind flow, found by name and listed;
 * the rate and shape parameters are in the table; forcing names unique */
static void test_unique_complete(void)
{
    CHECK(sf_flow_count() == 7);
    CHECK(sf_flow_find("test_cosine") == &sf_flow_test_cosine);
    for (size_t i = 0; i < sf_flow_count(); i++) {
        const struct sf_flow_desc *d = sf_flow_get(i);
        CHECK(!strcmp(d->about.kind, "flow"));
        CHECK(d->about.purpose && d->about.purpose[0]);
        CHECK(d->velocity && d->gradient && d->max_gradient);
        CHECK(sf_catalogue_find("flow", d->about.name) == &d->about);
        int listed = 0;
        for (size_t c = 0; c < sf_catalogue_count(); c++) listed += sf_catalogue_get(c) == &d->about;
        CHECK(listed == 1);
        if (d->rate_param) CHECK(has_param(&d->about, d->rate_param) == 1);
        if (d->shape_param) CHECK(has_param(&d->about, d->shape_param) == 1);
        if (d->forcing) CHECK(sf_flow_forcing(d->forcing) == d);
        for (size_t j = 0; j < i; j++) CHECK(strcmp(sf_flow_get(j)->about.name, d->about.name));
    }
    char names[256];
    CHECK(!strcmp(sf_flow_names(names, sizeof names, NULL, " or "),
                  "shear, kolmogorov, sin3, harmonics, table, rest or test_cosine"));
}

static void test_added_flow(void)
{
    /* a scene without a flow lists it */
    struct sf_scene sc;
    CHECK(sf_scene_parse("integrator verlet\n", "t", &sc) == SF_ERR_USAGE);
    CHECK(sc.n_errors == 1 && strstr(sc.errors[0], "rest, test_cosine)") != NULL);
    sf_scene_free(&sc);

    /* drag relaxes an isolated particle to u_inf(y0) = kappa cos(2 pi y0/Ly) */
    const char *scene = "flow test_cosine\n  amplitude 0.1\nintegrator verlet\n  dt 0.01\neffect drag\n";
    double r[1] = {1}, x[3] = {3, 4.1, 7}, v[3] = {-0.2, 0, 0};
    struct sys s;
    CHECK(sys_open(&s, scene, 1, BOX, r, x, v, 0, 0) == 0);
    double k = 2 * M_PI / 20, U = 0.1 * cos(k * 4.1);
    CHECK(s.e->flow.desc == &sf_flow_test_cosine);
    CHECK(sf_engine_u_inf(s.e, 0) == U);
    CHECK(sf_flow_gradient(&s.e->flow, 4.1) == -0.1 * k * sin(k * 4.1));
    CHECK(sf_flow_max_gradient(&s.e->flow) == 0.1 * 2 * M_PI / 20);
    for (int n = 0; n < 400; n++) CHECK(sf_engine_step(s.e) == SF_OK);
    CHECK(s.e->x[1] == 4.1);
    CHECK(fabs(s.e->v[0] - U) < 1e-6);
    sys_close(&s);
}

int main(void)
{
    (void)urand;
    test_unique_complete();
    test_added_flow();
    CHECK_DONE();
}
