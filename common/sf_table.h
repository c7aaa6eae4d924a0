/* sf_table: the tab-separated tables sf tools exchange (profiles, collapse
 * data, predictions).
 *
 *   # sf-table 1
 *   # KEY VALUE                metadata, one per line (history repeats "history")
 *   # columns<TAB>y<TAB>N ...  column names
 *   # units<TAB>a<TAB>- ...    units ("-" = dimensionless)
 *   0.5<TAB>31<TAB>...         rows; "-" marks an undefined value (never NaN)
 *
 * Numbers are written with %.17g so a table round-trips exactly. */
#ifndef SF_TABLE_H
#define SF_TABLE_H

#include <stdio.h>
#include <stddef.h>
#include "sf_err.h"
#include "sf_frame.h"

struct sf_table {
    size_t n_meta;
    struct sf_meta *meta;
    size_t n_columns;
    char **names;
    char **units;
    size_t n_rows;
    double *data; /* n_rows * n_columns, row-major; NAN = undefined */
};

enum sf_err sf_table_read(const char *path, struct sf_table *t); /* "-" = stdin */
void sf_table_free(struct sf_table *t);
int sf_table_column(const struct sf_table *t, const char *name); /* index, or -1 */
double sf_table_get(const struct sf_table *t, size_t row, int column); /* NAN if column < 0 */
const char *sf_table_meta(const struct sf_table *t, const char *key); /* first match or NULL */

/* Writing: the header, then rows. */
void sf_table_write_magic(FILE *fp);
void sf_table_write_meta(FILE *fp, const char *key, const char *value); /* value may hold newlines: one line each */
void sf_table_write_columns(FILE *fp, size_t n, const char *const *names, const char *const *units);
void sf_table_write_row(FILE *fp, size_t n, const double *values); /* NAN/Inf written as "-" */

#endif
