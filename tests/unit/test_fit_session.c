/* sf_fit_session: a whole sf-fit run without the command line, on the exact
 * fixtures (tests/fixtures/fit/make-fixtures.py: blocks exactly on the
 * paper's law, 1% errors):
 * - exact-hom.tsv + exact-inhom.tsv with the defaults (fit 1,2,3,hom, closure
 *   objective): the closure's free constants come back as the paper's; the
 *   relation fits and the homogeneous laws are done; inhom's six bad blocks
 *   are excluded one of each kind; the groups carry the header's kind,
 *   flow, phi_mean and Ly; the law's history and extras say so;
 * - the collapse table: one row per used block, lhs = rhs on exact data;
 * - --objective relations: each relation's constants are the paper's;
 * - refused: --fit hom with no homogeneous table (SF_ERR_USAGE, its
 *   message), a table without a mu column (SF_ERR_FORMAT). */
#include "check.h"
#include "sf_fit_session.h"
#include "sf_law.h"
#include "sf_table.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char *fixture(const char *name)
{
    static char bufs[4][512];
    static int k;
    char *buf = bufs[k = (k + 1) % 4];
    const char *top = getenv("SF_TOP");
    snprintf(buf, sizeof bufs[0], "%s/tests/fixtures/fit/%s", top ? top : ".", name);
    return buf;
}

static char *cmdline[] = {"sf-fit", "exact-hom.tsv", "exact-inhom.tsv"};

static void request(struct sf_fit_request *r, char **inputs, int n)
{
    sf_fit_request_default(r);
    r->inputs = inputs;
    r->n_inputs = n;
    r->argc = 3;
    r->argv = cmdline;
}

/* the paper's value of each law parameter the closure fits by default */
static void check_paper_constants(const struct sf_law *law, double rtol)
{
    struct sf_law paper;
    sf_law_paper(&paper);
    static const int fitted[] = {SF_LAW_ALPHA, SF_LAW_PHI_J, SF_LAW_BETA, SF_LAW_VARTHETA, SF_LAW_EPSILON, SF_LAW_PHI_M,
                                 SF_LAW_LAMBDA};
    for (size_t i = 0; i < sizeof fitted / sizeof *fitted; i++)
        CHECK_CLOSE(law->value[fitted[i]], paper.value[fitted[i]], rtol, 1e-9);
    /* fixed: exactly the start */
    CHECK(law->value[SF_LAW_A] == paper.value[SF_LAW_A]);
    CHECK(law->value[SF_LAW_N1] == paper.value[SF_LAW_N1]);
    CHECK(law->value[SF_LAW_Q] == paper.value[SF_LAW_Q]);
    CHECK(law->value[SF_LAW_J_SWITCH] == paper.value[SF_LAW_J_SWITCH]);
    sf_law_free(&paper);
}

static void test_closure_default(void)
{
    char *in[] = {fixture("exact-hom.tsv"), fixture("exact-inhom.tsv")};
    struct sf_fit_request r;
    request(&r, in, 2);
    struct sf_fit_session s;
    struct sf_law law;
    sf_law_paper(&law);
    enum sf_err e = sf_fit_session_run(&r, &s, &law);
    CHECK(e == SF_OK);
    if (e) fprintf(stderr, "%s\n", sf_err_message());
    CHECK(s.n_groups == 2);
    CHECK(s.groups[0].homogeneous == 1 && s.groups[1].homogeneous == 0);
    CHECK(!strcmp(s.groups[0].flow, "shear") && !strcmp(s.groups[1].flow, "kolmogorov"));
    CHECK(isnan(s.groups[0].phi_mean) && isnan(s.groups[0].Ly));
    CHECK(s.groups[1].phi_mean == 0.58 && s.groups[1].Ly == 50);
    CHECK(s.groups[0].n_used == 26 && s.groups[1].n_used == 23);
    CHECK(s.all.n == 49 && s.rel_set.n == 49 && s.hom_set.n == 26);
    static const enum sf_fit_exclusion one_each[] = {SF_FIT_EX_UNDEFINED, SF_FIT_EX_J, SF_FIT_EX_MU, SF_FIT_EX_THETA,
                                                     SF_FIT_EX_P, SF_FIT_EX_SHEAR};
    for (size_t k = 0; k < sizeof one_each / sizeof *one_each; k++) CHECK(s.excluded[one_each[k]] == 1);
    CHECK(s.excluded[SF_FIT_EX_PHI] == 0 && s.excluded[SF_FIT_EX_ERROR] == 0);
    CHECK(!s.unit && !s.by_real);
    for (int rel = 0; rel < SF_FIT_N_RELATIONS; rel++) CHECK(s.fr[rel].done);
    CHECK(s.cf.done); /* from the paper or the relations: both are the law here */
    CHECK(s.cf.r.chi2 < 1e-10);
    check_paper_constants(&law, 1e-6);
    /* the relation fits on exact data: the paper's constants too */
    CHECK_CLOSE(s.fr[SF_FIT_REL1].r.value[0], 4.1, 1e-6, 0);
    CHECK_CLOSE(s.fr[SF_FIT_REL1].r.value[1], 0.6555, 1e-6, 0);
    /* extras and history */
    const char *v = sf_law_get_extra(&law, "objective");
    CHECK(v && !strcmp(v, "closure"));
    v = sf_law_get_extra(&law, "blocks.used");
    CHECK(v && !strcmp(v, "49"));
    v = sf_law_get_extra(&law, "excluded.low_shear");
    CHECK(v && !strcmp(v, "1"));
    v = sf_law_get_extra(&law, "group.2.flow");
    CHECK(v && !strcmp(v, "kolmogorov"));
    v = sf_law_get_extra(&law, "option.fit");
    CHECK(v && !strcmp(v, "1,2,3,hom"));
    CHECK(sf_law_get_extra(&law, "fit.mu_power.chi2") != NULL);
    CHECK(law.history && strstr(law.history, "make-fixtures.py exact-hom.tsv") &&
          strstr(law.history, "make-fixtures.py exact-inhom.tsv") &&
          strstr(law.history, " sf-fit exact-hom.tsv exact-inhom.tsv"));

    /* the collapse table: every used block, both sides equal on exact data */
    char path[64];
    snprintf(path, sizeof path, "/tmp/test_fit_session.%ld.tsv", (long)getpid());
    CHECK(sf_fit_session_write_collapse(&s, &law, path) == SF_OK);
    struct sf_table t;
    CHECK(sf_table_read(path, &t) == SF_OK);
    CHECK(t.n_rows == 49);
    const char *kind = sf_table_meta(&t, "kind");
    CHECK(kind && !strcmp(kind, "collapse"));
    static const char *const sides[3][2] = {{"lhs1", "rhs1"}, {"lhs2", "rhs2"}, {"lhs3", "rhs3"}};
    for (int k = 0; k < 3; k++) {
        int cl = sf_table_column(&t, sides[k][0]), cr = sf_table_column(&t, sides[k][1]);
        CHECK(cl >= 0 && cr >= 0);
        for (size_t i = 0; i < t.n_rows; i++) CHECK_CLOSE(sf_table_get(&t, i, cl), sf_table_get(&t, i, cr), 1e-5, 0);
    }
    int cg = sf_table_column(&t, "group");
    CHECK(sf_table_get(&t, 0, cg) == 1 && sf_table_get(&t, t.n_rows - 1, cg) == 2);
    sf_table_free(&t);
    remove(path);
    sf_fit_session_free(&s);
    sf_law_free(&law);
}

static void test_relations(void)
{
    char *in[] = {fixture("exact-inhom.tsv")};
    struct sf_fit_request r;
    request(&r, in, 1);
    r.objective = SF_FIT_OBJ_RELATIONS;
    struct sf_fit_session s;
    struct sf_law law;
    sf_law_paper(&law);
    CHECK(sf_fit_session_run(&r, &s, &law) == SF_OK);
    CHECK(!s.cf.done);
    /* no homogeneous table: the default hom laws are skipped, not refused */
    for (int rel = SF_FIT_MU_POWER; rel < SF_FIT_N_RELATIONS; rel++) CHECK(!s.fr[rel].done);
    check_paper_constants(&law, 1e-6);
    const char *v = sf_law_get_extra(&law, "objective");
    CHECK(v && !strcmp(v, "relations"));
    sf_fit_session_free(&s);
    sf_law_free(&law);
}

static void test_refused(void)
{
    /* --fit hom, only an inhomogeneous table */
    char *in[] = {fixture("exact-inhom.tsv")};
    struct sf_fit_request r;
    request(&r, in, 1);
    memset(r.fit, 0, sizeof r.fit);
    for (int rel = SF_FIT_MU_POWER; rel < SF_FIT_N_RELATIONS; rel++) r.fit[rel] = 1;
    r.objective = SF_FIT_OBJ_RELATIONS;
    struct sf_fit_session s;
    struct sf_law law;
    sf_law_paper(&law);
    CHECK(sf_fit_session_run(&r, &s, &law) == SF_ERR_USAGE);
    CHECK(!strcmp(sf_err_message(), "--fit mu_power: no blocks from a homogeneous table (header 'kind homogeneous')"));
    CHECK(law.history == NULL);
    sf_fit_session_free(&s);
    sf_law_free(&law);

    /* --bootstrap-unit realization: the fixtures have no realization column */
    request(&r, in, 1);
    r.boot_unit = SF_FIT_BOOT_REALIZATION;
    sf_law_paper(&law);
    CHECK(sf_fit_session_run(&r, &s, &law) == SF_ERR_USAGE);
    CHECK(!strcmp(sf_err_message(), "--bootstrap-unit realization: no input table has a 'realization' column"));
    sf_fit_session_free(&s);
    sf_law_free(&law);

    /* a table without the friction column asked for */
    char path[64];
    snprintf(path, sizeof path, "/tmp/test_fit_session.%ld.nomu.tsv", (long)getpid());
    FILE *fp = fopen(path, "w");
    CHECK(fp != NULL);
    if (!fp) return;
    fputs("# sf-table 1\n# kind homogeneous\n# columns\tphi\tJ\tmu\tTheta\n# units\t-\t-\t-\t-\n0.5\t0.1\t0.3\t0.01\n", fp);
    fclose(fp);
    char *in2[] = {path};
    request(&r, in2, 1);
    r.mu_column = "mu_inv";
    sf_law_paper(&law);
    CHECK(sf_fit_session_run(&r, &s, &law) == SF_ERR_FORMAT);
    char want[256];
    snprintf(want, sizeof want, "%s: no column 'mu_inv' (sf-fit needs phi, J, mu_inv and Theta)", path);
    CHECK(!strcmp(sf_err_message(), want));
    sf_fit_session_free(&s);
    sf_law_free(&law);
    remove(path);
}

int main(void)
{
    sf_log_set_level(SF_LOG_QUIET);
    test_closure_default();
    test_relations();
    test_refused();
    CHECK_DONE();
}
