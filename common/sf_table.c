#include "sf_table.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sf_io.h"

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

/* split s on tabs into a malloc'd array of malloc'd strings */
static char **split_tabs(const char *s, size_t *n)
{
    size_t count = 1;
    for (const char *p = s; *p; p++) count += *p == '\t';
    char **out = calloc(count, sizeof *out);
    if (!out) return NULL;
    size_t k = 0;
    for (const char *p = s;;) {
        const char *tab = strchr(p, '\t');
        size_t l = tab ? (size_t)(tab - p) : strlen(p);
        out[k] = strndup(p, l);
        if (!out[k]) { for (size_t i = 0; i < k; i++) free(out[i]); free(out); return NULL; }
        k++;
        if (!tab) break;
        p = tab + 1;
    }
    *n = k;
    return out;
}

static void free_strings(char **s, size_t n)
{
    for (size_t i = 0; s && i < n; i++) free(s[i]);
    free(s);
}

enum sf_err sf_table_read(const char *path, struct sf_table *t)
{
    memset(t, 0, sizeof *t);
    struct sf_reader *r;
    enum sf_err e = sf_reader_open(&r, path);
    if (e) return e;
    const char *name = sf_reader_name(r);
    char *line = NULL;
    size_t cap = 0, rows_cap = 0;
    long len;
    int lineno = 0, magic = 0;
    while ((len = sf_reader_getline(r, &line, &cap)) >= 0) {
        lineno++;
        if (line[0] == '#') {
            const char *body = line + 1;
            if (*body == ' ') body++;
            if (!strncmp(body, "sf-table ", 9)) { magic = 1; continue; }
            if (!strncmp(body, "columns\t", 8) || !strncmp(body, "units\t", 6)) {
                int is_units = body[0] == 'u';
                size_t n;
                char **cols = split_tabs(strchr(body, '\t') + 1, &n);
                if (!cols) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
                if (is_units) {
                    if (!t->names || n != t->n_columns) {
                        free_strings(cols, n);
                        e = sf_err_set(SF_ERR_FORMAT, "%s:%d: units line does not match the columns line", name, lineno);
                        goto done;
                    }
                    free_strings(t->units, t->n_columns);
                    t->units = cols;
                } else {
                    if (t->names) { free_strings(cols, n); e = sf_err_set(SF_ERR_FORMAT, "%s:%d: second columns line", name, lineno); goto done; }
                    t->names = cols;
                    t->n_columns = n;
                }
                continue;
            }
            const char *sp = strchr(body, ' ');
            struct sf_meta *m = realloc(t->meta, (t->n_meta + 1) * sizeof *m);
            if (!m) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
            t->meta = m;
            m[t->n_meta].key = sp ? strndup(body, (size_t)(sp - body)) : strdup(body);
            m[t->n_meta].value = strdup(sp ? sp + 1 : "");
            t->n_meta++;
            continue;
        }
        if (len == 0) continue;
        if (!t->names) { e = sf_err_set(SF_ERR_FORMAT, "%s:%d: data before the '# columns' line (not an sf table?)", name, lineno); goto done; }
        if (t->n_rows == rows_cap) {
            rows_cap = rows_cap ? rows_cap * 2 : 64;
            double *d = realloc(t->data, rows_cap * t->n_columns * sizeof *d);
            if (!d) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
            t->data = d;
        }
        double *row = t->data + t->n_rows * t->n_columns;
        char *p = line;
        for (size_t c = 0; c < t->n_columns; c++) {
            char *tab = strchr(p, '\t');
            if (tab) *tab = '\0';
            else if (c + 1 < t->n_columns) {
                e = sf_err_set(SF_ERR_FORMAT, "%s:%d: %zu values, expected %zu", name, lineno, c + 1, t->n_columns);
                goto done;
            }
            if (!strcmp(p, "-")) row[c] = NAN;
            else {
                char *end;
                row[c] = strtod(p, &end);
                if (end == p || *end || !isfinite(row[c])) {
                    e = sf_err_set(SF_ERR_FORMAT, "%s:%d: column '%s': expected a number or '-', got '%s'", name, lineno, t->names[c], p);
                    goto done;
                }
            }
            p = tab ? tab + 1 : p + strlen(p);
            if (c + 1 == t->n_columns && tab) {
                e = sf_err_set(SF_ERR_FORMAT, "%s:%d: more values than the %zu columns", name, lineno, t->n_columns);
                goto done;
            }
        }
        t->n_rows++;
    }
    if (len == -2) { e = SF_ERR_IO; goto done; }
    if (!magic && !t->names) { e = sf_err_set(SF_ERR_FORMAT, "%s: not an sf table (no '# sf-table' or '# columns' line)", name); goto done; }
    if (!t->names) { e = sf_err_set(SF_ERR_FORMAT, "%s: no '# columns' line", name); goto done; }
done:
    free(line);
    sf_reader_close(r);
    if (e) sf_table_free(t);
    return e;
}

void sf_table_write_magic(FILE *fp) { fputs("# sf-table 1\n", fp); }

void sf_table_write_meta(FILE *fp, const char *key, const char *value)
{
    const char *p = value ? value : "";
    do {
        const char *nl = strchr(p, '\n');
        int l = nl ? (int)(nl - p) : (int)strlen(p);
        if (l > 0 || !nl) fprintf(fp, "# %s %.*s\n", key, l, p);
        p = nl ? nl + 1 : NULL;
    } while (p && *p);
}

void sf_table_write_columns(FILE *fp, size_t n, const char *const *names, const char *const *units)
{
    fputs("# columns", fp);
    for (size_t i = 0; i < n; i++) fprintf(fp, "\t%s", names[i]);
    fputs("\n# units", fp);
    for (size_t i = 0; i < n; i++) fprintf(fp, "\t%s", units && units[i] && units[i][0] ? units[i] : "-");
    fputc('\n', fp);
}

void sf_table_write_row(FILE *fp, size_t n, const double *v)
{
    for (size_t i = 0; i < n; i++) {
        if (i) fputc('\t', fp);
        if (isfinite(v[i])) fprintf(fp, "%.17g", v[i]);
        else fputc('-', fp);
    }
    fputc('\n', fp);
}
