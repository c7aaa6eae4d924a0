/* Frame model, checked parsing, tables and flows. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "sf_flow.h"
#include "sf_frame.h"
#include "sf_io.h"
#include "sf_parse.h"
#include "sf_table.h"

static void test_frame(void)
{
    struct sf_frame f, g;
    sf_frame_init(&f);
    CHECK(sf_frame_resize(&f, 3) == SF_OK);
    CHECK(sf_frame_add_standard(&f) == SF_OK);
    f.box[0] = f.box[1] = f.box[2] = 10;
    double *r = sf_frame_f64(&f, SF_FIELD_RADIUS, 1);
    CHECK(r != NULL);
    r[0] = r[1] = 1;
    r[2] = 1.4;
    CHECK_CLOSE(sf_frame_volume_fraction(&f), 4.0 / 3.0 * M_PI * (2 + 1.4 * 1.4 * 1.4) / 1000, 1e-15, 0);
    CHECK(sf_frame_f64(&f, SF_FIELD_POSITION, 1) == NULL); /* wrong shape */
    CHECK(sf_frame_add_field(&f, SF_FIELD_POSITION, SF_DTYPE_I32, 3, "a", NULL) != SF_OK);
    int64_t *id = sf_frame_field(&f, SF_FIELD_ID)->data;
    id[0] = 1, id[1] = 2, id[2] = 3;
    CHECK(sf_frame_validate(&f, "t") == SF_OK);
    r[1] = 0;
    CHECK(sf_frame_validate(&f, "t") == SF_ERR_FORMAT);
    r[1] = -1;
    CHECK(sf_frame_validate(&f, "t") == SF_ERR_FORMAT);
    CHECK(!strcmp(sf_err_message(), "t: particle 1 has radius -1, expected > 0"));
    r[1] = 1;
    /* the shared validation: unique ids, a plausible phi, what the stream can carry */
    id[2] = 1;
    CHECK(sf_frame_validate(&f, "t") == SF_ERR_FORMAT);
    CHECK(!strcmp(sf_err_message(), "t: particles 0 and 2 have the same id 1"));
    id[2] = 3;
    f.box[1] = 1e-300;
    CHECK(sf_frame_validate(&f, "t") == SF_ERR_FORMAT);
    CHECK(strstr(sf_err_message(), "volume fraction") != NULL);
    f.box[1] = INFINITY;
    CHECK(sf_frame_validate(&f, "t") == SF_ERR_FORMAT);
    f.box[1] = 10;
    f.le_offset = NAN;
    CHECK(sf_frame_validate(&f, "t") == SF_ERR_FORMAT);
    f.le_offset = 0;
    struct sf_field *blank;
    CHECK(sf_frame_add_field(&f, "two words", SF_DTYPE_F64, 1, "", &blank) == SF_OK);
    CHECK(sf_frame_validate(&f, "t") == SF_ERR_FORMAT);
    CHECK(strstr(sf_err_message(), "'two words'") != NULL);
    sf_frame_remove_field(&f, "two words");
    CHECK(sf_frame_add_field(&f, "wide", SF_DTYPE_F64, SF_MAX_COMPONENTS + 1, "", NULL) == SF_OK);
    CHECK(sf_frame_validate(&f, "t") == SF_ERR_FORMAT);
    sf_frame_remove_field(&f, "wide");
    CHECK(sf_frame_meta_set(&f, "a key", "v") == SF_OK);
    CHECK(sf_frame_validate(&f, "t") == SF_ERR_FORMAT);
    free(f.meta[0].key), free(f.meta[0].value), f.n_meta = 0;
    CHECK(sf_frame_validate(&f, "t") == SF_OK);
    sf_frame_f64(&f, SF_FIELD_VELOCITY, 3)[4] = NAN;
    CHECK(sf_frame_validate(&f, "t") == SF_ERR_NUMERIC);
    CHECK(!strcmp(sf_err_message(), "t: particle 1: field 'velocity' component 1 is nan, expected a finite number"));
    sf_frame_f64(&f, SF_FIELD_VELOCITY, 3)[4] = 0;
    CHECK(sf_frame_meta_set(&f, "seed", "7") == SF_OK);
    CHECK(sf_frame_meta_set(&f, "seed", "8") == SF_OK);
    CHECK(f.n_meta == 1 && !strcmp(sf_frame_meta_get(&f, "seed"), "8"));
    CHECK(sf_frame_history_append(&f, "one") == SF_OK);
    CHECK(sf_frame_history_append(&f, "two") == SF_OK);
    CHECK(!strcmp(f.history, "one\ntwo"));
    CHECK(sf_frame_copy(&g, &f) == SF_OK);
    CHECK(g.n_fields == f.n_fields && !strcmp(g.history, f.history));
    CHECK(sf_frame_f64(&g, SF_FIELD_RADIUS, 1)[2] == 1.4);
    CHECK(sf_frame_resize(&g, 5) == SF_OK);
    CHECK(sf_frame_f64(&g, SF_FIELD_RADIUS, 1)[4] == 0 && sf_frame_f64(&g, SF_FIELD_RADIUS, 1)[2] == 1.4);
    sf_frame_remove_field(&g, SF_FIELD_SPECIES);
    CHECK(sf_frame_field(&g, SF_FIELD_SPECIES) == NULL && g.n_fields == 4);
    sf_frame_free(&g);
    sf_frame_free(&f);
}

static void test_parse(void)
{
    double x;
    long n;
    int b;
    CHECK(sf_parse_double("1e-4", 0, 1, "--dt", &x) == SF_OK && x == 1e-4);
    CHECK(sf_parse_double("1e-4x", 0, 1, "--dt", &x) == SF_ERR_USAGE);
    CHECK(!strcmp(sf_err_message(), "--dt: expected a number, got '1e-4x'"));
    CHECK(sf_parse_double("nan", 0, 1, "--dt", &x) == SF_ERR_USAGE);
    CHECK(sf_parse_double("inf", -INFINITY, INFINITY, "--dt", &x) == SF_ERR_USAGE);
    CHECK(sf_parse_double("2", 0, 1, "--phi", &x) == SF_ERR_USAGE);
    CHECK(sf_parse_positive("-1", "--dt", &x) == SF_ERR_USAGE);
    CHECK(!strcmp(sf_err_message(), "--dt: expected a positive number, got '-1'"));
    CHECK(sf_parse_long("12", 0, 100, "-n", &n) == SF_OK && n == 12);
    CHECK(sf_parse_long("1.5", 0, 100, "-n", &n) == SF_ERR_USAGE);
    CHECK(sf_parse_bool("on", "pump", &b) == SF_OK && b == 1);
    CHECK(sf_parse_bool("OFF", "pump", &b) == SF_OK && b == 0);
}

static void test_table(void)
{
    char path[] = "/tmp/sf_test_table_XXXXXX";
    int fd = mkstemp(path);
    CHECK(fd >= 0);
    close(fd);
    struct sf_outfile o;
    CHECK(sf_outfile_open(&o, path) == SF_OK);
    sf_table_write_magic(o.fp);
    sf_table_write_meta(o.fp, "kind", "inhomogeneous");
    sf_table_write_meta(o.fp, "history", "a\nb");
    const char *names[] = {"y", "phi"}, *units[] = {"a", ""};
    sf_table_write_columns(o.fp, 2, names, units);
    double rows[3][2] = {{0.5, 0.1 + 0.2}, {1.5, NAN}, {2.5, -1e-300}};
    for (int i = 0; i < 3; i++) sf_table_write_row(o.fp, 2, rows[i]);
    CHECK(sf_outfile_commit(&o) == SF_OK);
    struct sf_table t;
    CHECK(sf_table_read(path, &t) == SF_OK);
    CHECK(t.n_rows == 3 && t.n_columns == 2);
    CHECK(sf_table_get(&t, 0, sf_table_column(&t, "phi")) == 0.1 + 0.2); /* exact round trip */
    CHECK(isnan(sf_table_get(&t, 1, 1)));
    CHECK(sf_table_get(&t, 2, 1) == -1e-300);
    CHECK(!strcmp(sf_table_meta(&t, "kind"), "inhomogeneous"));
    CHECK(sf_table_column(&t, "nope") == -1);
    CHECK(!strcmp(t.units[1], "-"));
    sf_table_free(&t);
    /* malformed row */
    FILE *fp = fopen(path, "w");
    fputs("# columns\ty\tphi\n0.5\tx\n", fp);
    fclose(fp);
    CHECK(sf_table_read(path, &t) == SF_ERR_FORMAT);
    CHECK(strstr(sf_err_message(), ":2: column 'phi'") != NULL);
    fp = fopen(path, "w");
    fputs("# columns\ty\tphi\n0.5\n", fp);
    fclose(fp);
    CHECK(sf_table_read(path, &t) == SF_ERR_FORMAT);
    unlink(path);
}

static void test_flow(void)
{
    struct sf_flow f;
    double Ly = 100, k = 2 * M_PI / Ly;
    sf_flow_init(&f, &sf_flow_shear, 0.01, Ly);
    CHECK_CLOSE(sf_flow_velocity(&f, 75), 0.25, 1e-15, 0);
    CHECK_CLOSE(sf_flow_gradient(&f, 3), 0.01, 0, 0);
    sf_flow_init(&f, &sf_flow_sin3, 0.1, Ly);
    CHECK_CLOSE(sf_flow_velocity(&f, 25), 0.1, 1e-15, 0);
    CHECK_CLOSE(sf_flow_max_gradient(&f), 2 / sqrt(3.0) * 0.1 * k, 1e-15, 0);
    double y0 = 12.3, hh = 1e-5;
    CHECK_CLOSE(sf_flow_gradient(&f, y0), (sf_flow_velocity(&f, y0 + hh) - sf_flow_velocity(&f, y0 - hh)) / (2 * hh), 1e-7, 0);
    sf_flow_init(&f, &sf_flow_table, 2, Ly);
    double ty[] = {75, 25}, tu[] = {-1, 1}; /* unsorted on purpose: a triangle wave */
    CHECK(sf_flow_set_table(&f, 2, ty, tu, "tri") == SF_OK);
    CHECK_CLOSE(sf_flow_velocity(&f, 50), 0, 0, 1e-15);
    CHECK_CLOSE(sf_flow_velocity(&f, 25), 2, 1e-15, 0);
    CHECK_CLOSE(sf_flow_velocity(&f, 0), 0, 0, 1e-15);   /* across the periodic wrap */
    CHECK_CLOSE(sf_flow_velocity(&f, 112.5), 1, 1e-15, 0);
    CHECK_CLOSE(sf_flow_gradient(&f, 90), 4.0 / 50, 1e-15, 0);
    sf_flow_free(&f);
}

int main(void)
{
    test_frame();
    test_parse();
    test_table();
    test_flow();
    CHECK_DONE();
}
