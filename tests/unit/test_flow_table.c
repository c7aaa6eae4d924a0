/* sf_flow_read_table (common/flows/table.c), the strict 'y u' reader of
 * sf-run's table flow and sf-predict --forcing: what it takes (comments,
 * blank lines, CRLF, the row at Ly dropped when it agrees with the one at 0)
 * and every case it refuses, each with its message naming the file and line. */
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "sf_flow.h"

static char path[64];

/* write text to a fresh file and read it as a table over a period Ly */
static enum sf_err read_text(const char *text, double Ly, struct sf_flow *f)
{
    FILE *fp = fopen(path, "w");
    if (!fp) return SF_ERR_IO;
    fputs(text, fp);
    fclose(fp);
    sf_flow_init(f, &sf_flow_table, 1.0, Ly);
    return sf_flow_read_table(f, path);
}

/* refused with `code` and the message path + `tail` */
static void refused(const char *text, enum sf_err code, const char *tail, int line)
{
    struct sf_flow f;
    enum sf_err e = read_text(text, 10, &f);
    char want[512];
    snprintf(want, sizeof want, "%s%s", path, tail);
    check_count++;
    if (e != code || strcmp(sf_err_message(), want)) {
        check_failures++;
        fprintf(stderr, "%s:%d: table %s: error %d '%s', expected %d '%s'\n", __FILE__, line, text, (int)e,
                e ? sf_err_message() : "", (int)code, want);
    }
    sf_flow_free(&f);
}
#define REFUSED(text, tail) refused(text, SF_ERR_FORMAT, tail, __LINE__)
/* a value that is not a number: sf_parse_double's SF_ERR_USAGE, with path:line */
#define NOT_A_NUMBER(text, tail) refused(text, SF_ERR_USAGE, tail, __LINE__)

int main(void)
{
    snprintf(path, sizeof path, "/tmp/test_flow_table.%ld.txt", (long)getpid());
    struct sf_flow f;

    /* comments, blank lines, indentation and CRLF are skipped; the row at Ly
     * agrees with the one at 0 and is dropped (one point of the period) */
    CHECK(read_text("# y u\n\n0 0\r\n  2.5\t1\n# middle\n5 0\n7.5 -1\n10 0\n", 10, &f) == SF_OK);
    CHECK(f.n_table == 4);
    if (f.n_table == 4) {
        CHECK(f.table_y[0] == 0 && f.table_y[3] == 7.5);
        CHECK(f.table_u[1] == 1 && f.table_u[3] == -1);
    }
    CHECK_CLOSE(sf_flow_velocity(&f, 1.25), 0.5, 1e-12, 1e-12);
    CHECK_CLOSE(sf_flow_velocity(&f, 8.75), -0.5, 1e-12, 1e-12); /* the interval across the period's end */
    sf_flow_free(&f);
    /* without the row at Ly, and not starting at 0 */
    CHECK(read_text("1 2\n6 3\n", 10, &f) == SF_OK);
    CHECK(f.n_table == 2);
    sf_flow_free(&f);

    /* refused, each with its message */
    REFUSED("0 1\n5\n", ":2: expected two columns y u");
    REFUSED("0 1 2\n", ":1: expected two columns y u");
    NOT_A_NUMBER("# c\n0 x\n", ":2: u: expected a number, got 'x'");
    NOT_A_NUMBER("zero 1\n", ":1: y: expected a number, got 'zero'");
    NOT_A_NUMBER("0 nan\n", ":1: u: expected a number, got 'nan'");
    REFUSED("0 1\n11 1\n", ":2: y = 11 is outside the period [0, Ly = 10]");
    REFUSED("-1 1\n5 1\n", ":1: y = -1 is outside the period [0, Ly = 10]");
    REFUSED("0 1\n5 1\n5 2\n", ":3: y = 5 does not increase (after 5)");
    REFUSED("0 1\n6 1\n\n3 2\n", ":4: y = 3 does not increase (after 6)");
    REFUSED("0 1\n5 2\n10 3\n", ": the ends are not periodic: u(0) = 1 but u(Ly = 10) = 3");
    REFUSED("4 1\n", ": a forcing table needs at least 2 rows in [0, Ly)");
    REFUSED("0 1\n10 1\n", ": a forcing table needs at least 2 rows in [0, Ly)"); /* one point once the end is dropped */
    REFUSED("# nothing\n\n", ": a forcing table needs at least 2 rows in [0, Ly)");

    /* a file that cannot be opened: SF_ERR_IO naming it */
    unlink(path);
    sf_flow_init(&f, &sf_flow_table, 1.0, 10);
    CHECK(sf_flow_read_table(&f, path) == SF_ERR_IO);
    CHECK(strstr(sf_err_message(), path) == sf_err_message());
    sf_flow_free(&f);
    CHECK_DONE();
}
