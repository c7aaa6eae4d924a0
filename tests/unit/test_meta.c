/* Typed frame metadata (sf_meta): every type written as sf writes it and
 * read back exactly; a value not of its key's type is an error naming the
 * key, the value and what was expected; calls of the wrong type refused. */
#include <string.h>

#include "check.h"
#include "sf_meta.h"

static const struct sf_meta_desc num = {"sf.test.dt", SF_META_NUMBER, "time", NULL, "a number"};
static const struct sf_meta_desc lim = {"sf.test.limit", SF_META_NUMBER, "time", "none", "a number or none"};
static const struct sf_meta_desc cnt = {"sf.test.count", SF_META_INTEGER, "", NULL, "an integer"};
static const struct sf_meta_desc txt = {"sf.test.by", SF_META_TEXT, "", NULL, "text"};
static const struct sf_meta_desc chc = {"sf.test.method", SF_META_CHOICE, "", "euler|heun", "a choice"};

int main(void)
{
    struct sf_frame f;
    sf_frame_init(&f);
    double x;
    long long k;
    const char *t;
    /* round trips, in the formats sf writes */
    CHECK(sf_meta_set_number(&f, &num, 0.1) == SF_OK);
    CHECK(!strcmp(sf_frame_meta_get(&f, "sf.test.dt"), "0.10000000000000001"));
    CHECK(sf_meta_get_number(&f, &num, &x) == SF_OK && x == 0.1);
    CHECK(sf_meta_set_number(&f, &lim, HUGE_VAL) == SF_OK && !strcmp(sf_frame_meta_get(&f, "sf.test.limit"), "none"));
    CHECK(sf_meta_get_number(&f, &lim, &x) == SF_OK && x == HUGE_VAL);
    CHECK(sf_meta_set_number(&f, &num, NAN) == SF_ERR_NUMERIC); /* no `none` word: never a non-finite header */
    CHECK(sf_meta_set_integer(&f, &cnt, -42) == SF_OK && !strcmp(sf_frame_meta_get(&f, "sf.test.count"), "-42"));
    CHECK(sf_meta_get_integer(&f, &cnt, -100, 100, &k) == SF_OK && k == -42);
    CHECK(sf_meta_set_text(&f, &txt, "contact relaxation") == SF_OK);
    CHECK(sf_meta_get_text(&f, &txt, &t) == SF_OK && !strcmp(t, "contact relaxation"));
    CHECK(sf_meta_set_text(&f, &chc, "heun") == SF_OK);
    CHECK(sf_meta_get_text(&f, &chc, &t) == SF_OK && !strcmp(t, "heun"));
    CHECK(sf_meta_set_text(&f, &chc, "rk4") == SF_ERR_USAGE);
    /* absent */
    sf_meta_remove(&f, "sf.test.dt");
    CHECK(sf_frame_meta_get(&f, "sf.test.dt") == NULL && f.n_meta == 4);
    CHECK(sf_meta_get_number(&f, &num, &x) == SF_EOF);
    /* bad values: the key, the value, what was expected */
    sf_frame_meta_set(&f, "sf.test.dt", "0.1x");
    CHECK(sf_meta_get_number(&f, &num, &x) == SF_ERR_FORMAT);
    CHECK(strstr(sf_err_message(), "metadata sf.test.dt: expected a finite number [time], got '0.1x'") != NULL);
    sf_frame_meta_set(&f, "sf.test.count", "1e3");
    CHECK(sf_meta_get_integer(&f, &cnt, 0, 100, &k) == SF_ERR_FORMAT);
    CHECK(strstr(sf_err_message(), "sf.test.count") && strstr(sf_err_message(), "'1e3'"));
    sf_frame_meta_set(&f, "sf.test.count", "101");
    CHECK(sf_meta_get_integer(&f, &cnt, 0, 100, &k) == SF_ERR_FORMAT);
    sf_frame_meta_set(&f, "sf.test.method", "rk4");
    CHECK(sf_meta_get_text(&f, &chc, &t) == SF_ERR_FORMAT);
    CHECK(strstr(sf_err_message(), "metadata sf.test.method: expected one of euler|heun, got 'rk4'") != NULL);
    /* a call of the wrong type is refused */
    CHECK(sf_meta_set_integer(&f, &num, 1) == SF_ERR_USAGE);
    CHECK(sf_meta_get_number(&f, &cnt, &x) == SF_ERR_USAGE);
    /* lookup */
    const struct sf_meta_desc table[] = {num, cnt};
    CHECK(sf_meta_find(table, 2, "sf.test.count") == &table[1] && !sf_meta_find(table, 2, "sf.test.by"));
    sf_frame_free(&f);
    CHECK_DONE();
}
