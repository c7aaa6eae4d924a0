/* sf_table: the text form (names on the first line, 'nan') round-trips
 * exactly; version 1 ('# columns', '-') reads the same; sf_table_out puts the
 * names first whatever order the writer used; HDF5 round-trips columns,
 * units, values (NaN included) and metadata; bad tables are errors naming
 * the line. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "sf_table.h"
#include "testio.h"

static const char *const v2 =
    "y\tphi\tJ\n"
    "# sf-table 2\n"
    "# kind inhomogeneous\n"
    "# history one\n"
    "# history two\n"
    "# units\ta\t-\t-\n"
    "0.5\t0.10000000000000001\tnan\n"
    "1.5\t0.59999999999999998\t1e-300\n";

static const char *const v1 =
    "# sf-table 1\n"
    "# kind inhomogeneous\n"
    "# history one\n"
    "# history two\n"
    "# columns\ty\tphi\tJ\n"
    "# units\ta\t-\t-\n"
    "0.5\t0.10000000000000001\t-\n"
    "1.5\t0.59999999999999998\t1e-300\n";

static void same(const struct sf_table *a, const struct sf_table *b)
{
    CHECK(a->n_columns == b->n_columns && a->n_rows == b->n_rows && a->n_meta == b->n_meta);
    for (size_t c = 0; c < a->n_columns && c < b->n_columns; c++) {
        CHECK(!strcmp(a->names[c], b->names[c]));
        CHECK(!strcmp(a->units[c], b->units[c]));
    }
    for (size_t i = 0; i < a->n_rows * a->n_columns && a->n_rows == b->n_rows && a->n_columns == b->n_columns; i++)
        CHECK((isnan(a->data[i]) && isnan(b->data[i])) || a->data[i] == b->data[i]);
    for (size_t i = 0; i < a->n_meta && i < b->n_meta; i++)
        CHECK(!strcmp(a->meta[i].key, b->meta[i].key) && !strcmp(a->meta[i].value, b->meta[i].value));
}

static char *slurp(const char *path, size_t *len)
{
    FILE *fp = fopen(path, "rb");
    char *s = calloc(1, 1 << 16);
    *len = fp ? fread(s, 1, (1 << 16) - 1, fp) : 0;
    if (fp) fclose(fp);
    return s;
}

int main(void)
{
    struct sf_table a, b, c;
    CHECK(sf_table_parse(v2, strlen(v2), "v2", &a) == SF_OK);
    CHECK(a.n_columns == 3 && a.n_rows == 2 && !strcmp(a.names[2], "J") && !strcmp(a.units[0], "a"));
    CHECK(isnan(sf_table_get(&a, 0, 2)) && sf_table_get(&a, 1, 2) == 1e-300 && sf_table_get(&a, 0, 1) == 0.1);
    CHECK(!strcmp(sf_table_meta(&a, "history"), "one") && a.n_meta == 3);
    CHECK(sf_table_parse(v1, strlen(v1), "v1", &b) == SF_OK);
    same(&a, &b);
    sf_table_free(&b);

    /* print: exactly the version-2 text */
    const char *p = testio_path("t.tsv");
    FILE *fp = fopen(p, "w");
    sf_table_print(fp, &a);
    fclose(fp);
    size_t len;
    char *text = slurp(p, &len);
    CHECK(len == strlen(v2) && !memcmp(text, v2, len));
    free(text);
    CHECK(sf_table_read(p, &b) == SF_OK);
    same(&a, &b);
    sf_table_free(&b);

    /* sf_table_out: metadata first, columns later -> names on the first line */
    struct sf_table_out o;
    CHECK(sf_table_out_open(&o, p, "profile") == SF_OK);
    sf_table_write_magic(o.fp);
    sf_table_write_meta(o.fp, "kind", "inhomogeneous");
    sf_table_write_meta(o.fp, "history", "one\ntwo");
    const char *names[] = {"y", "phi", "J"}, *units[] = {"a", "", "-"};
    sf_table_write_columns(o.fp, 3, names, units);
    double r0[] = {0.5, 0.1, NAN}, r1[] = {1.5, 0.6, 1e-300};
    sf_table_write_row(o.fp, 3, r0);
    sf_table_write_row(o.fp, 3, r1);
    CHECK(sf_table_out_commit(&o) == SF_OK);
    text = slurp(p, &len);
    CHECK(len == strlen(v2) && !memcmp(text, v2, len));
    free(text);

    /* HDF5 */
    const char *h = testio_path("t.h5");
    CHECK(sf_table_save(h, "profile", &a) == SF_OK);
    CHECK(sf_table_read(h, &c) == SF_OK);
    same(&a, &c);
    sf_table_free(&c);
    CHECK(sf_table_out_open(&o, h, "profile") == SF_OK);
    sf_table_print(o.fp, &a);
    CHECK(sf_table_out_commit(&o) == SF_OK);
    CHECK(sf_table_read(h, &c) == SF_OK);
    same(&a, &c);
    sf_table_free(&c);
    sf_table_free(&a);

    /* errors name the line */
    static const char *const bad[] = {"y\tphi\n0.5\n", "y\tphi\n0.5\t1\t2\n", "y\tphi\n0.5\tx\n", "y\tphi\n0.5\tinf\n",
                                      "# units\ta\n", "# sf-table 2\n", "y\tphi\n# units\ta\n"};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        CHECK(sf_table_parse(bad[i], strlen(bad[i]), "bad", &a) == SF_ERR_FORMAT);
        CHECK(strstr(sf_err_message(), "bad") != NULL);
    }
    CHECK(sf_table_parse(bad[2], strlen(bad[2]), "bad", &a) == SF_ERR_FORMAT &&
          strstr(sf_err_message(), "bad:2: column 'phi': expected a number or 'nan', got 'x'"));
    testio_cleanup();
    CHECK_DONE();
}
