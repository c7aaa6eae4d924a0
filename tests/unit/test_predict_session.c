/* sf_predict_session: a whole sf-predict run without the command line:
 * - flow formulation, the homogeneous closure of the production law
 *   (pipelines/results/production/law.txt), sin3 at phi 0.57: converges,
 *   admissible, the mean phi is the requested one to the tolerance, the
 *   header says so; with --bands 20 the bands bracket the central profiles;
 * - paper formulation with the paper's law, sin3 at phi 0.57: converges,
 *   conserves the mean phi to its mass tolerance;
 * - the table is written (to a temporary name, then renamed) and reads back;
 * - refused: the paper's law under sin at phi 0.55 (flow, no least squares)
 *   has no admissible solution: SF_ERR_NUMERIC and its message; --model-error
 *   without --bands: SF_ERR_USAGE; a law that is no file: SF_ERR_USAGE. */
#include "check.h"
#include "sf_predict_session.h"
#include "sf_table.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char *top_path(const char *rel)
{
    static char buf[512];
    const char *top = getenv("SF_TOP");
    snprintf(buf, sizeof buf, "%s/%s", top ? top : ".", rel);
    return buf;
}

static double mean(const double *x, int n)
{
    double s = 0;
    for (int k = 0; k < n; k++) s += x[k];
    return s / n;
}

static const char *meta(const struct sf_predict_session *s, const char *key)
{
    return sf_table_meta(&s->meta, key);
}

static void hom_request(struct sf_predict_request *r, const char *law)
{
    sf_predict_request_default(r);
    r->law = law;
    r->hom_form = 1;
    r->forcing = "sin3";
    r->have_forcing = 1;
    r->phibar = 0.57;
    r->have_phi = 1;
    r->dy = 4;
    r->have_dy = 1;
}

static void test_flow_homogeneous(void)
{
    char law[512];
    snprintf(law, sizeof law, "%s", top_path("pipelines/results/production/law.txt"));
    struct sf_predict_request r;
    hom_request(&r, law);
    struct sf_predict_session s;
    enum sf_err e = sf_predict_session_run(&r, &s);
    CHECK(e == SF_OK);
    if (e) fprintf(stderr, "%s\n", sf_err_message());
    if (!e) {
        CHECK(s.out.n == 25);
        CHECK(s.out.converged);
        CHECK(!strcmp(s.out.status, "converged"));
        CHECK_CLOSE(mean(s.out.phi, s.out.n), 0.57, 0, r.tol);
        CHECK(s.out.Lambda > 0 && isfinite(s.out.Lambda));
        CHECK(!s.out.have_bands && !s.have_cmp);
        const char *adm = meta(&s, "admissible"), *form = meta(&s, "closure_form");
        CHECK(adm && !strcmp(adm, "yes"));
        CHECK(form && !strncmp(form, "homogeneous", 11));
        /* the table, written and read back */
        char path[] = "/tmp/test_predict_session_XXXXXX";
        int fd = mkstemp(path);
        CHECK(fd >= 0);
        if (fd >= 0) {
            close(fd);
            CHECK(sf_predict_session_write(&s, path) == SF_OK);
            struct sf_table t;
            memset(&t, 0, sizeof t);
            CHECK(sf_table_read(path, &t) == SF_OK);
            CHECK(t.n_rows == 25);
            int c = sf_table_column(&t, "phi");
            CHECK(c >= 0);
            if (c >= 0 && t.n_rows == 25) CHECK(sf_table_get(&t, 3, c) == s.out.phi[3]);
            const char *st = sf_table_meta(&t, "status");
            CHECK(st && !strcmp(st, "converged"));
            sf_table_free(&t);
            unlink(path);
        }
    }
    double Lambda = s.out.Lambda, *phi = malloc(25 * sizeof *phi);
    if (!e && phi) memcpy(phi, s.out.phi, 25 * sizeof *phi);
    sf_predict_session_free(&s);

    /* bands: samples of the homogeneous laws' covariance bracket the central prediction */
    r.bands = 20;
    e = sf_predict_session_run(&r, &s);
    CHECK(e == SF_OK);
    if (e) fprintf(stderr, "%s\n", sf_err_message());
    if (!e && phi) {
        CHECK(s.out.have_bands);
        CHECK(s.out.Lambda == Lambda);
        const char *solved = meta(&s, "bands_solved");
        CHECK(solved && atoi(solved) >= 2);
        int inside = 0;
        for (int k = 0; k < s.out.n; k++) {
            CHECK(s.out.phi[k] == phi[k]); /* the central prediction does not depend on the bands */
            CHECK(s.out.lo[0][k] <= s.out.hi[0][k]);
            inside += s.out.lo[0][k] <= s.out.phi[k] && s.out.phi[k] <= s.out.hi[0][k];
        }
        CHECK(inside >= s.out.n - 2);
        CHECK(s.out.n_band >= 2 && s.out.band_u);
    }
    sf_predict_session_free(&s);
    free(phi);

    /* --model-error widens the bands: without bands it is refused */
    r.bands = 0;
    r.have_model_err = 1;
    r.model_err[0] = 0.005;
    e = sf_predict_session_run(&r, &s);
    CHECK(e == SF_ERR_USAGE);
    CHECK(strstr(sf_err_message(), "--model-error widens the bands") != NULL);
    sf_predict_session_free(&s);
}

static void test_paper(void)
{
    struct sf_predict_request r;
    sf_predict_request_default(&r);
    r.formulation = SF_PREDICT_FORM_PAPER;
    r.forcing = "sin3";
    r.phibar = 0.57;
    struct sf_predict_session s;
    enum sf_err e = sf_predict_session_run(&r, &s);
    CHECK(e == SF_OK);
    if (e) fprintf(stderr, "%s\n", sf_err_message());
    if (!e) {
        CHECK(s.out.converged && !strcmp(s.out.status, "converged"));
        CHECK(s.out.n == 100);
        CHECK_CLOSE(mean(s.out.phi, s.out.n), 0.57, 0, r.mass_tol);
        CHECK(s.req.phi_lo == 0.47 && s.req.phi_hi == 0.6104); /* the paper formulation's defaults */
        const char *f = meta(&s, "formulation");
        CHECK(f && !strncmp(f, "paper", 5));
    }
    sf_predict_session_free(&s);
}

static void test_refused(void)
{
    struct sf_predict_request r;
    sf_predict_request_default(&r); /* the paper's law, sin, phi 0.55, Ly 100, flow */
    struct sf_predict_session s;
    enum sf_err e = sf_predict_session_run(&r, &s);
    CHECK(e == SF_ERR_NUMERIC);
    CHECK(!strncmp(sf_err_message(), "no admissible solution for sin at phi = 0.55, Ly = 100:", 55));
    CHECK(strstr(sf_err_message(), "--least-squares writes the best fit") != NULL);
    sf_predict_session_free(&s);

    sf_predict_request_default(&r);
    r.law = "no-such-law.txt";
    e = sf_predict_session_run(&r, &s);
    CHECK(e == SF_ERR_USAGE);
    CHECK(strstr(sf_err_message(), "--law: expected paper or a law file") != NULL);
    sf_predict_session_free(&s);
}

int main(void)
{
    sf_log_set_level(SF_LOG_QUIET);
    test_flow_homogeneous();
    test_paper();
    test_refused();
    CHECK_DONE();
}
