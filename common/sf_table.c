/* sf_table: text tables read, parsed and written, and the dispatch to HDF5
 * (sf_table_h5.c) by content and by name; the table in memory and its
 * header are sf_table_core.c. */
#include "sf_table.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sf_io.h"

void sf_table_write_header(FILE *fp, const struct sf_table *t)
{
    for (size_t i = 0; i < t->n_meta; i++) sf_table_write_meta(fp, t->meta[i].key, t->meta[i].value);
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

/* One line of a table at a time (sf_table_read and sf_table_parse). */
struct parse { struct sf_table *t; const char *name; int lineno, magic; size_t rows_cap; };

static enum sf_err set_names(struct parse *ps, const char *text)
{
    struct sf_table *t = ps->t;
    size_t n;
    char **cols = split_tabs(text, &n);
    if (!cols) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    if (t->names) {
        free_strings(cols, n);
        return sf_err_set(SF_ERR_FORMAT, "%s:%d: second column names line", ps->name, ps->lineno);
    }
    t->names = cols;
    t->n_columns = n;
    return SF_OK;
}

static enum sf_err table_line(struct parse *ps, char *line, size_t len)
{
    struct sf_table *t = ps->t;
    ps->lineno++;
    if (line[0] == '#') {
        const char *body = line + 1;
        if (*body == ' ') body++;
        if (!strncmp(body, "sf-table ", 9)) { ps->magic = 1; return SF_OK; }
        if (!strncmp(body, "columns\t", 8)) return set_names(ps, body + 8);
        if (!strncmp(body, "units\t", 6)) {
            size_t n;
            char **cols = split_tabs(body + 6, &n);
            if (!cols) return sf_err_set(SF_ERR_NOMEM, "out of memory");
            if (!t->names || n != t->n_columns) {
                free_strings(cols, n);
                return sf_err_set(SF_ERR_FORMAT, "%s:%d: units line does not match the column names", ps->name, ps->lineno);
            }
            free_strings(t->units, t->n_columns);
            t->units = cols;
            return SF_OK;
        }
        const char *sp = strchr(body, ' ');
        struct sf_meta *m = realloc(t->meta, (t->n_meta + 1) * sizeof *m);
        if (!m) return sf_err_set(SF_ERR_NOMEM, "out of memory");
        t->meta = m;
        m[t->n_meta].key = sp ? strndup(body, (size_t)(sp - body)) : strdup(body);
        m[t->n_meta].value = strdup(sp ? sp + 1 : "");
        t->n_meta++;
        return SF_OK;
    }
    if (len == 0) return SF_OK;
    /* version 2: the first line that is not a comment names the columns */
    if (!t->names) return set_names(ps, line);
    if (t->n_rows == ps->rows_cap) {
        ps->rows_cap = ps->rows_cap ? ps->rows_cap * 2 : 64;
        double *d = realloc(t->data, ps->rows_cap * t->n_columns * sizeof *d);
        if (!d) return sf_err_set(SF_ERR_NOMEM, "out of memory");
        t->data = d;
    }
    double *row = t->data + t->n_rows * t->n_columns;
    char *p = line;
    for (size_t c = 0; c < t->n_columns; c++) {
        char *tab = strchr(p, '\t');
        if (tab) *tab = '\0';
        else if (c + 1 < t->n_columns)
            return sf_err_set(SF_ERR_FORMAT, "%s:%d: %zu values, expected %zu", ps->name, ps->lineno, c + 1, t->n_columns);
        if (!strcmp(p, "nan") || !strcmp(p, "NaN") || !strcmp(p, "-")) row[c] = NAN;
        else {
            char *end;
            row[c] = strtod(p, &end);
            if (end == p || *end || !isfinite(row[c]))
                return sf_err_set(SF_ERR_FORMAT, "%s:%d: column '%s': expected a number or 'nan', got '%s'", ps->name,
                                  ps->lineno, t->names[c], p);
        }
        p = tab ? tab + 1 : p + strlen(p);
        if (c + 1 == t->n_columns && tab)
            return sf_err_set(SF_ERR_FORMAT, "%s:%d: more values than the %zu columns", ps->name, ps->lineno, t->n_columns);
    }
    t->n_rows++;
    return SF_OK;
}

static enum sf_err parse_end(struct parse *ps)
{
    if (!ps->t->names)
        return sf_err_set(SF_ERR_FORMAT, ps->magic ? "%s: no column names line" : "%s: not an sf table (no column names)",
                          ps->name);
    return SF_OK;
}

enum sf_err sf_table_read(const char *path, struct sf_table *t)
{
    static const unsigned char hdf5_magic[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
    memset(t, 0, sizeof *t);
    struct sf_reader *r;
    enum sf_err e = sf_reader_open(&r, path);
    if (e) return e;
    const unsigned char *head;
    if (sf_reader_peek(r, &head, 8) == 8 && !memcmp(head, hdf5_magic, 8)) {
        int is_stdin = sf_reader_is_stdin(r);
        sf_reader_close(r);
        if (is_stdin) return sf_err_set(SF_ERR_USAGE, "<stdin>: an HDF5 table must be a named file, not a pipe");
        return sf_table_read_h5(path, t);
    }
    struct parse ps = {t, sf_reader_name(r), 0, 0, 0};
    char *line = NULL;
    size_t cap = 0;
    long len;
    while (!e && (len = sf_reader_getline(r, &line, &cap)) >= 0) e = table_line(&ps, line, (size_t)len);
    if (!e && len == -2) e = SF_ERR_IO;
    if (!e) e = parse_end(&ps);
    free(line);
    sf_reader_close(r);
    if (e) sf_table_free(t);
    return e;
}

enum sf_err sf_table_parse(const char *text, size_t len, const char *name, struct sf_table *t)
{
    memset(t, 0, sizeof *t);
    struct parse ps = {t, name, 0, 0, 0};
    char *line = malloc(len + 1);
    if (!line) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    enum sf_err e = SF_OK;
    for (size_t pos = 0; !e && pos < len;) {
        const char *nl = memchr(text + pos, '\n', len - pos);
        size_t l = nl ? (size_t)(nl - (text + pos)) : len - pos;
        memcpy(line, text + pos, l);
        line[l] = '\0';
        e = table_line(&ps, line, l);
        pos += l + 1;
    }
    if (!e) e = parse_end(&ps);
    free(line);
    if (e) sf_table_free(t);
    return e;
}

static void write_value(FILE *fp, double v)
{
    if (isfinite(v)) fprintf(fp, "%.17g", v);
    else fputs("nan", fp);
}

void sf_table_print(FILE *fp, const struct sf_table *t)
{
    for (size_t i = 0; i < t->n_columns; i++) fprintf(fp, "%s%s", i ? "\t" : "", t->names[i]);
    fputs("\n# sf-table 2\n", fp);
    sf_table_write_header(fp, t);
    fputs("# units", fp);
    for (size_t i = 0; i < t->n_columns; i++)
        fprintf(fp, "\t%s", t->units && t->units[i] && t->units[i][0] ? t->units[i] : "-");
    fputc('\n', fp);
    for (size_t r = 0; r < t->n_rows; r++) sf_table_write_row(fp, t->n_columns, t->data + r * t->n_columns);
}

int sf_table_path_is_h5(const char *path)
{
    if (!path) return 0;
    size_t n = strlen(path);
    return (n > 3 && !strcmp(path + n - 3, ".h5")) || (n > 5 && !strcmp(path + n - 5, ".hdf5"));
}

enum sf_err sf_table_save(const char *path, const char *group, const struct sf_table *t)
{
    if (sf_table_path_is_h5(path)) return sf_table_write_h5(path, group, t);
    struct sf_outfile out;
    enum sf_err e = sf_outfile_open(&out, path);
    if (e) return e;
    sf_table_print(out.fp, t);
    return sf_outfile_commit(&out);
}

enum sf_err sf_table_out_open(struct sf_table_out *o, const char *path, const char *group)
{
    memset(o, 0, sizeof *o);
    o->path = path ? strdup(path) : NULL;
    o->group = strdup(group);
    o->fp = open_memstream(&o->buf, &o->len);
    if ((path && !o->path) || !o->group || !o->fp) {
        sf_table_out_abort(o);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    return SF_OK;
}

enum sf_err sf_table_out_commit(struct sf_table_out *o)
{
    int bad = ferror(o->fp);
    fclose(o->fp);
    o->fp = NULL;
    struct sf_table t;
    enum sf_err e = bad ? sf_err_set(SF_ERR_NOMEM, "out of memory writing the table")
                        : sf_table_parse(o->buf, o->len, o->path ? o->path : "<stdout>", &t);
    if (!e) {
        e = sf_table_save(o->path, o->group, &t);
        sf_table_free(&t);
    }
    sf_table_out_abort(o);
    return e;
}

void sf_table_out_abort(struct sf_table_out *o)
{
    if (o->fp) fclose(o->fp);
    free(o->buf);
    free(o->path);
    free(o->group);
    memset(o, 0, sizeof *o);
}

void sf_table_write_magic(FILE *fp) { fputs("# sf-table 2\n", fp); }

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

/* the tagged form: an sf_table_out puts the names first when it saves */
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
        write_value(fp, v[i]);
    }
    fputc('\n', fp);
}
