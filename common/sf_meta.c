/* sf_meta: typed frame metadata (see sf_meta.h). */
#include "sf_meta.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char *const type_names[] = {"number", "integer", "text", "choice"};

/* A call of type t for descriptor d: 0 when they agree. */
static enum sf_err check_type(const struct sf_meta_desc *d, enum sf_meta_type t)
{
    int ok = d->type == t || (t == SF_META_TEXT && d->type == SF_META_CHOICE);
    if (ok) return SF_OK;
    return sf_err_set(SF_ERR_USAGE, "internal error: metadata %s is a %s, written or read as a %s", d->key,
                      type_names[d->type], type_names[t]);
}

/* Whether word is one of the '|'-separated choices. */
static int is_choice(const char *choices, const char *word)
{
    size_t len = strlen(word);
    for (const char *c = choices; c && *c;) {
        const char *bar = strchr(c, '|');
        size_t n = bar ? (size_t)(bar - c) : strlen(c);
        if (n == len && !strncmp(c, word, n)) return 1;
        if (!bar) break;
        c = bar + 1;
    }
    return 0;
}

enum sf_err sf_meta_set_number(struct sf_frame *f, const struct sf_meta_desc *d, double value)
{
    enum sf_err e = check_type(d, SF_META_NUMBER);
    if (e) return e;
    /* (no header carries a non-finite number: a missing value has its word) */
    if (!isfinite(value) && d->choices) return sf_frame_meta_set(f, d->key, d->choices);
    return sf_frame_meta_setf(f, d->key, "%.17g", value);
}

enum sf_err sf_meta_set_integer(struct sf_frame *f, const struct sf_meta_desc *d, long long value)
{
    enum sf_err e = check_type(d, SF_META_INTEGER);
    return e ? e : sf_frame_meta_setf(f, d->key, "%lld", value);
}

enum sf_err sf_meta_set_text(struct sf_frame *f, const struct sf_meta_desc *d, const char *value)
{
    enum sf_err e = check_type(d, SF_META_TEXT);
    if (e) return e;
    if (d->type == SF_META_CHOICE && !is_choice(d->choices, value))
        return sf_err_set(SF_ERR_USAGE, "internal error: metadata %s: '%s' is not one of %s", d->key, value, d->choices);
    if (strchr(value, '\n')) return sf_err_set(SF_ERR_USAGE, "internal error: metadata %s: a value on more than one line", d->key);
    return sf_frame_meta_set(f, d->key, value);
}

enum sf_err sf_meta_get_number(const struct sf_frame *f, const struct sf_meta_desc *d, double *value)
{
    enum sf_err e = check_type(d, SF_META_NUMBER);
    if (e) return e;
    const char *v = sf_frame_meta_get(f, d->key);
    if (!v) return SF_EOF;
    if (d->choices && !strcmp(v, d->choices)) {
        *value = HUGE_VAL;
        return SF_OK;
    }
    char *end;
    errno = 0;
    double x = strtod(v, &end);
    if (end == v || *end || !isfinite(x))
        return sf_err_set(SF_ERR_FORMAT, "metadata %s: expected a finite number%s%s%s%s%s, got '%.40s'", d->key,
                          d->unit && d->unit[0] ? " [" : "", d->unit && d->unit[0] ? d->unit : "",
                          d->unit && d->unit[0] ? "]" : "", d->choices ? " or " : "", d->choices ? d->choices : "", v);
    *value = x;
    return SF_OK;
}

enum sf_err sf_meta_get_integer(const struct sf_frame *f, const struct sf_meta_desc *d, long long min, long long max,
                                long long *value)
{
    enum sf_err e = check_type(d, SF_META_INTEGER);
    if (e) return e;
    const char *v = sf_frame_meta_get(f, d->key);
    if (!v) return SF_EOF;
    char *end;
    errno = 0;
    long long x = strtoll(v, &end, 10);
    if (end == v || *end || errno == ERANGE || x < min || x > max)
        return sf_err_set(SF_ERR_FORMAT, "metadata %s: expected an integer in [%lld, %lld], got '%.40s'", d->key, min, max,
                          v);
    *value = x;
    return SF_OK;
}

enum sf_err sf_meta_get_text(const struct sf_frame *f, const struct sf_meta_desc *d, const char **value)
{
    enum sf_err e = check_type(d, SF_META_TEXT);
    if (e) return e;
    const char *v = sf_frame_meta_get(f, d->key);
    if (!v) return SF_EOF;
    if (d->type == SF_META_CHOICE && !is_choice(d->choices, v))
        return sf_err_set(SF_ERR_FORMAT, "metadata %s: expected one of %s, got '%.40s'", d->key, d->choices, v);
    *value = v;
    return SF_OK;
}

const struct sf_meta_desc *sf_meta_find(const struct sf_meta_desc *table, size_t n, const char *key)
{
    for (size_t i = 0; i < n; i++)
        if (!strcmp(table[i].key, key)) return &table[i];
    return NULL;
}

void sf_meta_remove(struct sf_frame *f, const char *key)
{
    for (size_t i = 0; i < f->n_meta; i++)
        if (!strcmp(f->meta[i].key, key)) {
            free(f->meta[i].key);
            free(f->meta[i].value);
            memmove(f->meta + i, f->meta + i + 1, (f->n_meta - i - 1) * sizeof *f->meta);
            f->n_meta--;
            return;
        }
}
