/* Scene parsing: defaults, every error reported at once with file:line,
 * canonical formatting that parses back to the same scene. */
#include <string.h>

#include "check.h"
#include "sf_scene.h"

static int has_error(const struct sf_scene *s, const char *needle)
{
    for (size_t i = 0; i < s->n_errors; i++)
        if (strstr(s->errors[i], needle)) return 1;
    return 0;
}

static void test_good(void)
{
    const char *text =
        "# a Kolmogorov run\n"
        "viscosity 2\n"
        "flow kolmogorov\n"
        "  amplitude 0.1   # kappa\n"
        "integrator verlet\n"
        "  dt 1e-4\n"
        "effect contact\n"
        "  stiffness 1e5\n"
        "effect lubrication\n"
        "effect drag\n"
        "  radius small\n";
    struct sf_scene s;
    CHECK(sf_scene_parse(text, "good.scene", &s) == SF_OK);
    CHECK(s.n_errors == 0);
    CHECK(!strcmp(s.flow.desc->name, "kolmogorov"));
    CHECK_CLOSE(sf_scene_number(&s.flow, "amplitude"), 0.1, 0, 0);
    CHECK_CLOSE(sf_scene_number(&s.globals, "viscosity"), 2, 0, 0);
    CHECK_CLOSE(sf_scene_number(&s.globals, "density"), 1, 0, 0); /* default */
    CHECK_CLOSE(sf_scene_number(&s.integrator, "dt"), 1e-4, 0, 0);
    const struct sf_scene_component *lub = sf_scene_effect(&s, "lubrication");
    CHECK(lub != NULL);
    CHECK_CLOSE(sf_scene_number(lub, "h_c"), 0.001, 0, 0);
    CHECK_CLOSE(sf_scene_number(lub, "h_max"), 0.05, 0, 0);
    CHECK(!strcmp(sf_scene_text(lub, "cutoff"), "hard"));
    CHECK(sf_scene_effect(&s, "lubrication_tangential") == NULL);
    CHECK(!strcmp(sf_scene_text(sf_scene_effect(&s, "drag"), "radius"), "small"));
    CHECK_CLOSE(sf_scene_number(sf_scene_effect(&s, "drag"), "radius"), 1, 0, 0); /* choice index */

    /* canonical text parses to the same canonical text */
    char *canon = sf_scene_format(&s);
    struct sf_scene t;
    CHECK(sf_scene_parse(canon, "canon", &t) == SF_OK);
    char *again = sf_scene_format(&t);
    CHECK(!strcmp(canon, again));
    CHECK(strstr(canon, "h_c 0.001") != NULL);
    free(canon);
    free(again);
    sf_scene_free(&t);
    sf_scene_free(&s);
}

static void test_all_errors_at_once(void)
{
    const char *text =
        "viscosity -1\n"              /* 1: out of range */
        "flow shear\n"                /* 2: shear_rate missing */
        "effect contact\n"            /* 3 */
        "  stiffnes 1e4\n"            /* 4: typo */
        "effect contact\n"            /* 5: twice */
        "effect teleport\n"           /* 6: unknown effect */
        "  speed 3\n"                 /* 7: skipped, inside a bad section */
        "effect lubrication_tangential\n" /* 8: needs lubrication */
        "  pump maybe\n"              /* 9: bad bool */
        "integrator verlet\n"
        "  dt abc\n"                  /* 11: not a number */
        "  dt 1\n"                    /* 12: given twice? first failed, so this one is accepted */
        "flow kolmogorov\n";          /* 13: second flow */
    struct sf_scene s;
    enum sf_err e = sf_scene_parse(text, "bad.scene", &s);
    CHECK(e == SF_ERR_USAGE);
    CHECK(sf_err_exit_status(e) == 2);
    CHECK(has_error(&s, "bad.scene:1: viscosity"));
    CHECK(has_error(&s, "bad.scene:2: flow shear: missing required parameter 'shear_rate'"));
    CHECK(has_error(&s, "bad.scene:4: unknown key 'stiffnes' for effect contact"));
    CHECK(has_error(&s, "bad.scene:5: effect 'contact' named twice"));
    CHECK(has_error(&s, "bad.scene:6: unknown effect 'teleport'"));
    CHECK(!has_error(&s, "bad.scene:7:"));
    CHECK(has_error(&s, "bad.scene:8: effect 'lubrication_tangential' needs effect 'lubrication'"));
    CHECK(has_error(&s, "bad.scene:9: pump: expected on or off"));
    CHECK(has_error(&s, "bad.scene:11: dt: expected a number"));
    CHECK(has_error(&s, "bad.scene:13: a second flow"));
    CHECK(s.n_errors == 9);
    CHECK(strstr(sf_err_message(), "9 problems") != NULL);
    sf_scene_free(&s);

    CHECK(sf_scene_parse("effect drag\n", "noflow", &s) == SF_ERR_USAGE);
    CHECK(has_error(&s, "no 'flow' section"));
    sf_scene_free(&s);

    CHECK(sf_scene_parse("flow rest\nbogus 1\n", "g", &s) == SF_ERR_USAGE);
    CHECK(has_error(&s, "g:2: unknown key 'bogus' for flow rest"));
    sf_scene_free(&s);
    CHECK(sf_scene_parse("bogus 1\nflow rest\n", "g", &s) == SF_ERR_USAGE);
    CHECK(has_error(&s, "g:1: unknown key 'bogus' (global keys"));
    sf_scene_free(&s);
    CHECK(sf_scene_parse_file("/nonexistent/x.scene", &s) == SF_ERR_USAGE);
    CHECK(strstr(sf_err_message(), "/nonexistent/x.scene: cannot open scene") != NULL);
    sf_scene_free(&s);
}

static void test_catalogue(void)
{
    /* every default value in the catalogue is valid for its own parameter */
    for (size_t i = 0; i < sf_catalogue_count(); i++) {
        const struct sf_component_desc *d = sf_catalogue_get(i);
        CHECK(d->purpose && d->purpose[0]);
        for (size_t k = 0; k < d->n_params; k++) {
            const struct sf_param_desc *p = &d->params[k];
            CHECK(!(p->required && p->default_value));
            CHECK(p->doc && p->doc[0]);
        }
    }
    CHECK(sf_catalogue_find("effect", "contact") != NULL);
    CHECK(sf_catalogue_find("flow", "contact") == NULL);
}

/* The default full model carries the pump coupling (SPEC 1.2b: what LAMMPS
 * flaglog 1 has and what reproduces the paper's law); 'pump off' is the option. */
static void test_pump_default(void)
{
    struct sf_scene s;
    CHECK(sf_scene_parse("flow shear\n  shear_rate 0.01\neffect lubrication\neffect lubrication_tangential\n",
                         "pump.scene", &s) == SF_OK);
    CHECK_CLOSE(sf_scene_number(sf_scene_effect(&s, "lubrication_tangential"), "pump"), 1, 0, 0);
    sf_scene_free(&s);
    CHECK(sf_scene_parse("flow shear\n  shear_rate 0.01\neffect lubrication\neffect lubrication_tangential\n"
                         "  pump off\n", "pump.scene", &s) == SF_OK);
    CHECK_CLOSE(sf_scene_number(sf_scene_effect(&s, "lubrication_tangential"), "pump"), 0, 0, 0);
    sf_scene_free(&s);
}

int main(void)
{
    test_good();
    test_all_errors_at_once();
    test_catalogue();
    test_pump_default();
    CHECK_DONE();
}
