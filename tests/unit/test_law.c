/* test_law: law file read/write round trip and rejection of bad input. */
#include "check.h"
#include "sf_law.h"

#include <string.h>
#include <unistd.h>

static const char *write_text(const char *name, const char *text)
{
    static char path[256];
    snprintf(path, sizeof path, "/tmp/test_law_%ld_%s", (long)getpid(), name);
    FILE *fp = fopen(path, "w");
    fputs(text, fp);
    fclose(fp);
    return path;
}

static int read_fails(const char *name, const char *text, const char *expect)
{
    struct sf_law law;
    sf_law_init(&law);
    const char *path = write_text(name, text);
    enum sf_err e = sf_law_read(path, &law);
    int ok = e != SF_OK && strstr(sf_err_message(), expect) != NULL;
    if (!ok)
        fprintf(stderr, "expected failure containing '%s', got %d '%s'\n", expect, (int)e, sf_err_message());
    sf_law_free(&law);
    unlink(path);
    return ok;
}

static const char *paper_body =
    "alpha = 4.1\nphi_J = 0.6555\nbeta = 3\nvartheta = 0.06\na = 1.44\nb = 2.5\nn1 = 2\nn2 = 1.33\n"
    "J_switch = 1e-3\nepsilon = -10.98\nphi_m = 0.618\nzeta = 0.0004\nlambda = 1.533\np = 0.8\n";

int main(void)
{
    struct sf_law law, back, copy;
    sf_law_init(&law);
    sf_law_init(&back);
    sf_law_init(&copy);

    CHECK(strcmp(sf_law_param_name(SF_LAW_PHI_J), "phi_J") == 0);
    CHECK(strcmp(sf_law_param_name(SF_LAW_J_SWITCH), "J_switch") == 0);
    CHECK(strcmp(sf_law_param_name(SF_LAW_Q), "q") == 0);

    sf_law_paper(&law);
    CHECK(law.value[SF_LAW_ALPHA] == 4.1 && law.value[SF_LAW_PHI_J] == 0.6555);
    CHECK(law.value[SF_LAW_EPSILON] == -10.98 && law.value[SF_LAW_LAMBDA] == 1.533);
    CHECK(law.value[SF_LAW_N2] == 1.33 && law.value[SF_LAW_Q] == 1.2 && law.sigma[SF_LAW_ALPHA] == 0);

    /* round trip with awkward values, covariance, extras and history */
    law.value[SF_LAW_ALPHA] = 4.1 + 1e-15;
    law.value[SF_LAW_PHI_J] = 0.1 + 0.2;
    law.sigma[SF_LAW_ALPHA] = 0.123456789012345678;
    law.covariance[SF_LAW_ALPHA][SF_LAW_PHI_J] = law.covariance[SF_LAW_PHI_J][SF_LAW_ALPHA] = -1.5e-7;
    law.covariance[SF_LAW_ALPHA][SF_LAW_ALPHA] = law.sigma[SF_LAW_ALPHA] * law.sigma[SF_LAW_ALPHA];
    law.continuous = 1;
    CHECK(sf_law_set_extra(&law, "collapse_score", "0.93 (relation 1)") == SF_OK);
    CHECK(sf_law_set_extra(&law, "homogeneous.alpha", "  4.2  ") == SF_OK);
    CHECK(sf_law_set_extra(&law, "Alpha", "1") != SF_OK);   /* a parameter name in other case */
    CHECK(sf_law_set_extra(&law, "two words", "1") != SF_OK);
    law.history = strdup("2024-01-01T00:00:00Z sf-fit a b\n2024-01-02T00:00:00Z sf-fit c");

    char path[256];
    snprintf(path, sizeof path, "/tmp/test_law_%ld_rt", (long)getpid());
    FILE *fp = fopen(path, "w");
    CHECK(sf_law_write(fp, &law) == SF_OK);
    fclose(fp);
    CHECK(sf_law_read(path, &back) == SF_OK);
    for (int i = 0; i < SF_LAW_N_PARAMS; i++) {
        CHECK(back.value[i] == law.value[i]);
        CHECK(back.sigma[i] == law.sigma[i]);
        for (int j = 0; j < SF_LAW_N_PARAMS; j++)
            CHECK(back.covariance[i][j] == law.covariance[i][j]);
    }
    CHECK(back.continuous == 1);
    CHECK(back.n_extra == 2);
    CHECK(sf_law_get_extra(&back, "collapse_score") && strcmp(sf_law_get_extra(&back, "collapse_score"), "0.93 (relation 1)") == 0);
    CHECK(sf_law_get_extra(&back, "homogeneous.alpha") && strcmp(sf_law_get_extra(&back, "homogeneous.alpha"), "4.2") == 0);
    CHECK(sf_law_get_extra(&back, "nope") == NULL);
    CHECK(back.history && strcmp(back.history, law.history) == 0);
    CHECK(sf_law_copy(&copy, &back) == SF_OK);
    CHECK(copy.value[SF_LAW_PHI_J] == law.value[SF_LAW_PHI_J] && copy.n_extra == 2 && copy.continuous == 1);
    CHECK(strcmp(copy.history, law.history) == 0);
    unlink(path);

    /* a minimal valid file: sigma optional, continuous optional */
    char good[1024];
    snprintf(good, sizeof good, "# sf-law 1\n%sq = 1.2 +- 0.01\n", paper_body);
    const char *gp = write_text("good", good);
    sf_law_free(&back);
    CHECK(sf_law_read(gp, &back) == SF_OK);
    CHECK(back.value[SF_LAW_Q] == 1.2 && back.sigma[SF_LAW_Q] == 0.01 && back.continuous == 0);
    unlink(gp);

    /* rejections, each naming file:line */
    char bad[1024];
    CHECK(read_fails("magic", "# sf-table 1\n", ":1: expected '# sf-law 1'"));
    CHECK(read_fails("empty", "", "empty file"));
    snprintf(bad, sizeof bad, "# sf-law 1\n%s", paper_body);
    CHECK(read_fails("missing", bad, "missing required parameter 'q'"));
    snprintf(bad, sizeof bad, "# sf-law 1\n%sq = 1.2x\n", paper_body);
    CHECK(read_fails("malformed", bad, ":16: q"));
    snprintf(bad, sizeof bad, "# sf-law 1\n%sq = 1.2 +- -1\n", paper_body);
    CHECK(read_fails("negsigma", bad, ":16:"));
    snprintf(bad, sizeof bad, "# sf-law 1\n%sq = 1.2\nkappa = 3 +- 1\n", paper_body);
    CHECK(read_fails("unknown", bad, ":17: unknown parameter 'kappa'"));
    snprintf(bad, sizeof bad, "# sf-law 1\n%sq = 1.2\nphi_j = 0.6\n", paper_body);
    CHECK(read_fails("case", bad, "did you mean 'phi_J'"));
    snprintf(bad, sizeof bad, "# sf-law 1\n%sq = 1.2\nalpha = 4\n", paper_body);
    CHECK(read_fails("twice", bad, ":17: parameter 'alpha' given twice"));
    snprintf(bad, sizeof bad, "# sf-law 1\n%sq = 1.2\ncovariance alpha kappa = 1\n", paper_body);
    CHECK(read_fails("cov", bad, "unknown parameter 'kappa'"));
    snprintf(bad, sizeof bad, "# sf-law 1\n%sq = 1.2\ncontinuous = 2\n", paper_body);
    CHECK(read_fails("cont", bad, ":17: continuous"));
    snprintf(bad, sizeof bad, "# sf-law 1\n%sq = 1.2\njust words\n", paper_body);
    CHECK(read_fails("noeq", bad, ":17: expected 'name = value'"));
    snprintf(bad, sizeof bad, "# sf-law 1\n%sq = inf\n", paper_body);
    CHECK(read_fails("inf", bad, ":16:"));
    CHECK(read_fails("nothing", "# sf-law 1\n", "missing required parameter 'alpha'"));
    CHECK(sf_law_read("/nonexistent/dir/law", &back) == SF_ERR_IO);

    sf_law_free(&law);
    sf_law_free(&back);
    sf_law_free(&copy);
    CHECK_DONE();
}
