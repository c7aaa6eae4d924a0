/* sf_table: the tab-separated tables sf tools exchange (profiles, collapse
 * data, predictions), man sf.7 "TABLES".
 *
 *   y<TAB>N<TAB>...            column names: the first line, no '#'
 *   # sf-table 2
 *   # KEY VALUE                metadata, one per line (history repeats "history")
 *   # units<TAB>a<TAB>- ...    units in column order ("-" = dimensionless)
 *   0.5<TAB>31<TAB>...         rows; "nan" marks an undefined value
 *
 * so that pandas.read_csv(f, sep="\t", comment="#") and
 * numpy.genfromtxt(f, delimiter="\t", names=True) load a table as it is.
 * Numbers are written with %.17g so a table round-trips exactly. The reader
 * also takes version 1 ("# columns<TAB>y<TAB>..." among the '#' lines, '-'
 * for undefined) and HDF5 tables (sf_table_h5.c), detected by content. */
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
/* A number in the header, checked: the first word of KEY's value (a unit or
 * note may follow it). SF_OK with *v ("nan", which tables write for an
 * undefined value, gives NAN); SF_EOF with *v = NAN when the key is absent
 * (the caller says whether that is allowed); SF_ERR_FORMAT "NAME: header
 * 'KEY': expected a number, got 'VALUE'" for anything else. NAME is the
 * table's file, for the message. */
enum sf_err sf_table_meta_number(const struct sf_table *t, const char *name, const char *key, double *v);

/* A table's header, collected in order into t->meta before the table is
 * written (sf-bin, sf-fit's collapse table, sf-predict): one set of
 * functions, so every tool writes a key the same way. A value may hold
 * newlines (a scene, earlier history lines): written, one line each. */
enum sf_err sf_table_add_meta(struct sf_table *t, const char *key, const char *value);
enum sf_err sf_table_add_metaf(struct sf_table *t, const char *key, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* %.17g (round-trips), "nan" when not finite */
enum sf_err sf_table_add_number(struct sf_table *t, const char *key, double v);
/* "history" lines: `previous` (NULL: none; the input's history), then, when
 * argc > 0, this command's line (sf_frame_history_command). */
enum sf_err sf_table_add_history(struct sf_table *t, const char *previous, int argc, char **argv);
/* Every value of `key`, in order, one line each ('\n' after each); NULL when
 * the header has none (or out of memory). The caller frees it. */
char *sf_table_meta_lines(const struct sf_table *t, const char *key);
/* Write t's header lines "# KEY VALUE", in order (sf_table_write_meta). */
void sf_table_write_header(FILE *fp, const struct sf_table *t);

/* Parse a table held in memory (the same rules as sf_table_read). */
enum sf_err sf_table_parse(const char *text, size_t len, const char *name, struct sf_table *t);
/* Write t as a version-2 text table. */
void sf_table_print(FILE *fp, const struct sf_table *t);
/* Write t to path atomically: .h5/.hdf5 as HDF5 under /GROUP, anything else
 * (NULL or "-": stdout) as text. */
enum sf_err sf_table_save(const char *path, const char *group, const struct sf_table *t);
int sf_table_path_is_h5(const char *path);

/* HDF5 tables (sf_table_h5.c): /GROUP/<column> f64 datasets with a unit
 * attribute, the column order and metadata as attributes of /GROUP. */
enum sf_err sf_table_write_h5(const char *path, const char *group, const struct sf_table *t);
enum sf_err sf_table_read_h5(const char *path, struct sf_table *t);

/* Writing piece by piece, in any order: open an sf_table_out, write the
 * magic, metadata, columns and rows to its fp with the functions below; the
 * commit parses what was written and saves it as sf_table_save does (so the
 * names line comes first, and -o x.h5 gives HDF5). */
struct sf_table_out { FILE *fp; char *buf; size_t len; char *path; char *group; };
enum sf_err sf_table_out_open(struct sf_table_out *o, const char *path, const char *group);
enum sf_err sf_table_out_commit(struct sf_table_out *o);
void sf_table_out_abort(struct sf_table_out *o);
void sf_table_write_magic(FILE *fp);
void sf_table_write_meta(FILE *fp, const char *key, const char *value); /* value may hold newlines: one line each */
void sf_table_write_columns(FILE *fp, size_t n, const char *const *names, const char *const *units);
void sf_table_write_row(FILE *fp, size_t n, const double *values); /* NAN/Inf written as "nan" */

#endif
