/* sf_table_core: what a table is in memory (sf_table.h) — freeing it, its
 * columns and values, and its header: read back checked, and collected
 * before it is written. Both the text tables (sf_table.c) and the HDF5
 * tables (sf_table_h5.c) use it; it uses neither, so the two do not need
 * each other (sf_table -> sf_table_h5 -> sf_table_core). */
#include "sf_table.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

void sf_table_free(struct sf_table *t)
{
    for (size_t i = 0; i < t->n_meta; i++) { free(t->meta[i].key); free(t->meta[i].value); }
    for (size_t i = 0; i < t->n_columns; i++) { free(t->names[i]); if (t->units) free(t->units[i]); }
    free(t->meta);
    free(t->names);
    free(t->units);
    free(t->data);
    memset(t, 0, sizeof *t);
}

int sf_table_column(const struct sf_table *t, const char *name)
{
    for (size_t i = 0; i < t->n_columns; i++)
        if (!strcmp(t->names[i], name)) return (int)i;
    return -1;
}

double sf_table_get(const struct sf_table *t, size_t row, int column)
{
    if (column < 0 || (size_t)column >= t->n_columns || row >= t->n_rows) return NAN;
    return t->data[row * t->n_columns + (size_t)column];
}

const char *sf_table_meta(const struct sf_table *t, const char *key)
{
    for (size_t i = 0; i < t->n_meta; i++)
        if (!strcmp(t->meta[i].key, key)) return t->meta[i].value;
    return NULL;
}

/* ---- a table's header, collected -------------------------------------------- */

enum sf_err sf_table_add_meta(struct sf_table *t, const char *key, const char *value)
{
    struct sf_meta *m = realloc(t->meta, (t->n_meta + 1) * sizeof *m);
    if (!m) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    t->meta = m;
    m[t->n_meta].key = strdup(key);
    m[t->n_meta].value = strdup(value ? value : "");
    if (!m[t->n_meta].key || !m[t->n_meta].value) {
        free(m[t->n_meta].key);
        free(m[t->n_meta].value);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    t->n_meta++;
    return SF_OK;
}

enum sf_err sf_table_add_metaf(struct sf_table *t, const char *key, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int len = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (len < 0) return sf_err_set(SF_ERR_USAGE, "header '%s': the value cannot be formatted", key);
    char *value = malloc((size_t)len + 1);
    if (!value) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    va_start(ap, fmt);
    vsnprintf(value, (size_t)len + 1, fmt, ap);
    va_end(ap);
    enum sf_err e = sf_table_add_meta(t, key, value);
    free(value);
    return e;
}

enum sf_err sf_table_add_number(struct sf_table *t, const char *key, double v)
{
    if (!isfinite(v)) return sf_table_add_meta(t, key, "nan"); /* undefined, as in the table body */
    return sf_table_add_metaf(t, key, "%.17g", v);
}

enum sf_err sf_table_add_history(struct sf_table *t, const char *previous, int argc, char **argv)
{
    enum sf_err e = previous ? sf_table_add_meta(t, "history", previous) : SF_OK;
    if (e || argc <= 0) return e;
    struct sf_frame f;
    sf_frame_init(&f);
    e = sf_frame_history_command(&f, argc, argv);
    if (!e) e = sf_table_add_meta(t, "history", f.history);
    sf_frame_free(&f);
    return e;
}

char *sf_table_meta_lines(const struct sf_table *t, const char *key)
{
    size_t len = 0;
    for (size_t i = 0; i < t->n_meta; i++)
        if (!strcmp(t->meta[i].key, key)) len += strlen(t->meta[i].value) + 1;
    if (!len) return NULL;
    char *s = malloc(len + 1), *q = s;
    if (!s) return NULL;
    for (size_t i = 0; i < t->n_meta; i++)
        if (!strcmp(t->meta[i].key, key)) {
            size_t l = strlen(t->meta[i].value);
            memcpy(q, t->meta[i].value, l);
            q[l] = '\n';
            q += l + 1;
        }
    *q = '\0';
    return s;
}

enum sf_err sf_table_meta_number(const struct sf_table *t, const char *name, const char *key, double *v)
{
    *v = NAN;
    const char *s = sf_table_meta(t, key);
    if (!s) return SF_EOF;
    /* the first word; what follows it (a unit, a note) is not read */
    size_t len = strcspn(s, " \t");
    char word[64];
    if (len > 0 && len < sizeof word) {
        memcpy(word, s, len);
        word[len] = '\0';
        char *end;
        errno = 0;
        double x = strtod(word, &end);
        if (end != word && !*end && errno != ERANGE && !isinf(x)) {
            *v = x; /* "nan": the key is there, its value undefined */
            return SF_OK;
        }
    }
    return sf_err_set(SF_ERR_FORMAT, "%s: header '%s': expected a number, got '%s'", name ? name : "<table>", key, s);
}
