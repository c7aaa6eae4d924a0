#include "sf_frame.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

void sf_frame_init(struct sf_frame *f)
{
    memset(f, 0, sizeof *f);
}

void sf_frame_free(struct sf_frame *f)
{
    for (size_t i = 0; i < f->n_fields; i++) free(f->fields[i].data);
    for (size_t i = 0; i < f->n_meta; i++) { free(f->meta[i].key); free(f->meta[i].value); }
    free(f->fields);
    free(f->meta);
    free(f->scene);
    free(f->history);
    sf_frame_init(f);
}

static char *dup_or_null(const char *s)
{
    return s ? strdup(s) : NULL;
}

size_t sf_dtype_size(enum sf_dtype t)
{
    return t == SF_DTYPE_I32 ? 4 : 8;
}

const char *sf_dtype_name(enum sf_dtype t)
{
    switch (t) {
    case SF_DTYPE_F64: return "f64";
    case SF_DTYPE_I32: return "i32";
    case SF_DTYPE_I64: return "i64";
    }
    return "?";
}

enum sf_err sf_dtype_parse(const char *name, enum sf_dtype *t)
{
    static const enum sf_dtype all[] = {SF_DTYPE_F64, SF_DTYPE_I32, SF_DTYPE_I64};
    for (int i = 0; i < 3; i++)
        if (!strcmp(name, sf_dtype_name(all[i]))) { *t = all[i]; return SF_OK; }
    return sf_err_set(SF_ERR_FORMAT, "unknown field type '%s' (expected f64, i32 or i64)", name);
}

static size_t field_bytes(const struct sf_field *fl, size_t n)
{
    return n * (size_t)fl->n_components * sf_dtype_size(fl->dtype);
}

enum sf_err sf_frame_copy(struct sf_frame *dst, const struct sf_frame *src)
{
    struct sf_frame f = *src;
    f.scene = dup_or_null(src->scene);
    f.history = dup_or_null(src->history);
    f.fields = calloc(src->n_fields ? src->n_fields : 1, sizeof *f.fields);
    f.meta = calloc(src->n_meta ? src->n_meta : 1, sizeof *f.meta);
    if (!f.fields || !f.meta) goto nomem;
    f.n_fields = 0;
    f.n_meta = 0;
    for (size_t i = 0; i < src->n_fields; i++) {
        struct sf_field *d = &f.fields[i];
        *d = src->fields[i];
        size_t b = field_bytes(d, src->n_particles);
        d->data = malloc(b ? b : 1);
        if (!d->data) goto nomem;
        if (b) memcpy(d->data, src->fields[i].data, b);
        f.n_fields++;
    }
    for (size_t i = 0; i < src->n_meta; i++) {
        f.meta[i].key = strdup(src->meta[i].key);
        f.meta[i].value = strdup(src->meta[i].value);
        f.n_meta++;
        if (!f.meta[i].key || !f.meta[i].value) goto nomem;
    }
    *dst = f;
    return SF_OK;
nomem:
    sf_frame_free(&f);
    return sf_err_set(SF_ERR_NOMEM, "out of memory copying a frame");
}

enum sf_err sf_frame_resize(struct sf_frame *f, size_t n)
{
    for (size_t i = 0; i < f->n_fields; i++) {
        struct sf_field *fl = &f->fields[i];
        size_t b = field_bytes(fl, n), old = field_bytes(fl, f->n_particles);
        void *p = realloc(fl->data, b ? b : 1);
        if (!p) return sf_err_set(SF_ERR_NOMEM, "out of memory for %zu particles", n);
        if (b > old) memset((char *)p + old, 0, b - old);
        fl->data = p;
    }
    f->n_particles = n;
    return SF_OK;
}

struct sf_field *sf_frame_field(const struct sf_frame *f, const char *name)
{
    for (size_t i = 0; i < f->n_fields; i++)
        if (!strcmp(f->fields[i].name, name)) return &f->fields[i];
    return NULL;
}

enum sf_err sf_frame_add_field(struct sf_frame *f, const char *name, enum sf_dtype dtype,
                               int n_components, const char *unit, struct sf_field **out)
{
    struct sf_field *fl = sf_frame_field(f, name);
    if (fl) {
        if (fl->dtype != dtype || fl->n_components != n_components)
            return sf_err_set(SF_ERR_FORMAT, "field '%s' exists as %s x%d, wanted %s x%d", name,
                              sf_dtype_name(fl->dtype), fl->n_components, sf_dtype_name(dtype), n_components);
        if (out) *out = fl;
        return SF_OK;
    }
    if (strlen(name) >= SF_NAME_MAX || strlen(unit ? unit : "") >= SF_UNIT_MAX || n_components < 1)
        return sf_err_set(SF_ERR_FORMAT, "field '%.80s': name or unit too long, or no components", name);
    struct sf_field *grown = realloc(f->fields, (f->n_fields + 1) * sizeof *grown);
    if (!grown) return sf_err_set(SF_ERR_NOMEM, "out of memory adding field '%s'", name);
    f->fields = grown;
    fl = &f->fields[f->n_fields];
    memset(fl, 0, sizeof *fl);
    snprintf(fl->name, sizeof fl->name, "%s", name);
    snprintf(fl->unit, sizeof fl->unit, "%s", unit ? unit : "");
    fl->dtype = dtype;
    fl->n_components = n_components;
    size_t b = field_bytes(fl, f->n_particles);
    fl->data = calloc(b ? b : 1, 1);
    if (!fl->data) return sf_err_set(SF_ERR_NOMEM, "out of memory adding field '%s'", name);
    f->n_fields++;
    if (out) *out = fl;
    return SF_OK;
}

void sf_frame_remove_field(struct sf_frame *f, const char *name)
{
    struct sf_field *fl = sf_frame_field(f, name);
    if (!fl) return;
    free(fl->data);
    size_t i = (size_t)(fl - f->fields);
    memmove(fl, fl + 1, (f->n_fields - i - 1) * sizeof *fl);
    f->n_fields--;
}

double *sf_frame_f64(const struct sf_frame *f, const char *name, int n_components)
{
    struct sf_field *fl = sf_frame_field(f, name);
    if (!fl || fl->dtype != SF_DTYPE_F64 || fl->n_components != n_components) return NULL;
    return fl->data;
}

enum sf_err sf_frame_add_standard(struct sf_frame *f)
{
    enum sf_err e;
    if ((e = sf_frame_add_field(f, SF_FIELD_ID, SF_DTYPE_I64, 1, "", NULL))) return e;
    if ((e = sf_frame_add_field(f, SF_FIELD_SPECIES, SF_DTYPE_I32, 1, "", NULL))) return e;
    if ((e = sf_frame_add_field(f, SF_FIELD_RADIUS, SF_DTYPE_F64, 1, "a", NULL))) return e;
    if ((e = sf_frame_add_field(f, SF_FIELD_POSITION, SF_DTYPE_F64, 3, "a", NULL))) return e;
    return sf_frame_add_field(f, SF_FIELD_VELOCITY, SF_DTYPE_F64, 3, "a/time", NULL);
}

const char *sf_frame_meta_get(const struct sf_frame *f, const char *key)
{
    for (size_t i = 0; i < f->n_meta; i++)
        if (!strcmp(f->meta[i].key, key)) return f->meta[i].value;
    return NULL;
}

enum sf_err sf_frame_meta_set(struct sf_frame *f, const char *key, const char *value)
{
    for (size_t i = 0; i < f->n_meta; i++)
        if (!strcmp(f->meta[i].key, key)) {
            char *v = strdup(value);
            if (!v) return sf_err_set(SF_ERR_NOMEM, "out of memory");
            free(f->meta[i].value);
            f->meta[i].value = v;
            return SF_OK;
        }
    struct sf_meta *m = realloc(f->meta, (f->n_meta + 1) * sizeof *m);
    if (!m) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    f->meta = m;
    m[f->n_meta].key = strdup(key);
    m[f->n_meta].value = strdup(value);
    if (!m[f->n_meta].key || !m[f->n_meta].value) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    f->n_meta++;
    return SF_OK;
}

/* Whether a word of s reads as a non-finite number (nan, -inf, ...). */
static int nonfinite_word(const char *s)
{
    while (*s) {
        while (*s == ' ' || *s == '\t') s++;
        const char *w = s;
        while (*s && *s != ' ' && *s != '\t') s++;
        if (s > w) {
            char word[32], *end;
            snprintf(word, sizeof word, "%.*s", (int)(s - w < 31 ? s - w : 31), w);
            double v = strtod(word, &end);
            if (end != word && !*end && !isfinite(v) && (strchr(word, 'n') || strchr(word, 'N'))) return 1;
        }
    }
    return 0;
}

enum sf_err sf_frame_meta_setf(struct sf_frame *f, const char *key, const char *fmt, ...)
{
    char buf[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    /* a header never carries a non-finite number */
    if (nonfinite_word(buf)) return sf_err_set(SF_ERR_NUMERIC, "metadata %s: '%s' is not a finite number: not written", key, buf);
    return sf_frame_meta_set(f, key, buf);
}

enum sf_err sf_frame_meta_i64(const struct sf_frame *f, const char *key, int64_t min, int64_t max, int64_t *out)
{
    const char *v = sf_frame_meta_get(f, key);
    if (!v) return SF_EOF;
    char *end;
    errno = 0;
    long long x = strtoll(v, &end, 10);
    if (end == v || *end || errno == ERANGE || x < min || x > max)
        return sf_err_set(SF_ERR_FORMAT, "metadata %s: expected an integer in [%lld, %lld], got '%.40s'", key, (long long)min,
                          (long long)max, v);
    *out = x;
    return SF_OK;
}

enum sf_err sf_frame_meta_f64(const struct sf_frame *f, const char *key, double *out)
{
    const char *v = sf_frame_meta_get(f, key);
    if (!v) return SF_EOF;
    char *end;
    double x = strtod(v, &end);
    if (end == v || *end || !isfinite(x))
        return sf_err_set(SF_ERR_FORMAT, "metadata %s: expected a finite number, got '%.40s'", key, v);
    *out = x;
    return SF_OK;
}

enum sf_err sf_frame_history_append(struct sf_frame *f, const char *line)
{
    size_t old = f->history ? strlen(f->history) : 0, add = strlen(line);
    char *h = realloc(f->history, old + add + 2);
    if (!h) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    if (old && h[old - 1] != '\n') h[old++] = '\n';
    memcpy(h + old, line, add);
    h[old + add] = '\0';
    f->history = h;
    return SF_OK;
}

enum sf_err sf_frame_history_command(struct sf_frame *f, int argc, char **argv)
{
    char line[4096];
    time_t now = time(NULL);
    struct tm tm;
    gmtime_r(&now, &tm);
    size_t len = strftime(line, sizeof line, "%Y-%m-%dT%H:%M:%SZ", &tm);
    /* SOURCE_DATE_EPOCH-like reproducibility: SF_HISTORY_TIME overrides the stamp. */
    const char *fixed = getenv("SF_HISTORY_TIME");
    if (fixed) len = (size_t)snprintf(line, sizeof line, "%s", fixed);
    for (int i = 0; i < argc && len + 2 < sizeof line; i++) {
        int w = snprintf(line + len, sizeof line - len, " %s", argv[i]);
        if (w < 0) break;
        len += (size_t)w;
        if (len >= sizeof line) { len = sizeof line - 1; break; }
    }
    for (size_t i = 0; i < len; i++)
        if (line[i] == '\n') line[i] = ' ';
    return sf_frame_history_append(f, line);
}

enum sf_err sf_frame_set_scene(struct sf_frame *f, const char *scene_text)
{
    char *s = dup_or_null(scene_text);
    if (scene_text && !s) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    free(f->scene);
    f->scene = s;
    return SF_OK;
}

int sf_frame_is_word(const char *s, size_t max)
{
    size_t n = 0;
    for (; s[n]; n++) {
        unsigned char c = (unsigned char)s[n];
        if (c <= ' ' || c == 0x7f) return 0;
    }
    return n > 0 && n < max;
}

int sf_frame_is_key(const char *k)
{
    if (!*k) return 0;
    for (; *k; k++)
        if (!((*k >= 'a' && *k <= 'z') || (*k >= 'A' && *k <= 'Z') || (*k >= '0' && *k <= '9') || *k == '_' || *k == '.' ||
              *k == '-'))
            return 0;
    return 1;
}

static int cmp_id(const void *a, const void *b)
{
    const int64_t *x = a, *y = b;
    return (x[0] > y[0]) - (x[0] < y[0]);
}

/* Particles with the same id: 1 and the two indices, or 0 (-1 out of memory). */
static int duplicate_id(const struct sf_frame *f, const struct sf_field *fl, size_t *first, size_t *second, int64_t *id)
{
    size_t n = f->n_particles;
    if (n < 2) return 0;
    int64_t *pairs = malloc(2 * n * sizeof *pairs); /* (id, index) */
    if (!pairs) return -1;
    for (size_t i = 0; i < n; i++) {
        pairs[2 * i] = fl->dtype == SF_DTYPE_I32 ? ((const int32_t *)fl->data)[i] : ((const int64_t *)fl->data)[i];
        pairs[2 * i + 1] = (int64_t)i;
    }
    qsort(pairs, n, 2 * sizeof *pairs, cmp_id);
    int found = 0;
    for (size_t i = 1; i < n && !found; i++)
        if (pairs[2 * i] == pairs[2 * i - 2]) {
            size_t a = (size_t)pairs[2 * i - 1], b = (size_t)pairs[2 * i + 1];
            *first = a < b ? a : b;
            *second = a < b ? b : a;
            *id = pairs[2 * i];
            found = 1;
        }
    free(pairs);
    return found;
}

enum sf_err sf_frame_validate(const struct sf_frame *f, const char *what)
{
    for (int d = 0; d < 3; d++)
        if (!(f->box[d] > 0) || !isfinite(f->box[d]))
            return sf_err_set(SF_ERR_FORMAT, "%s: box edge %d is %g, expected a finite positive number", what, d, f->box[d]);
    double volume = f->box[0] * f->box[1] * f->box[2];
    if (!(volume > 0) || !isfinite(volume))
        return sf_err_set(SF_ERR_FORMAT, "%s: the box volume %g x %g x %g is not a finite positive number", what, f->box[0],
                          f->box[1], f->box[2]);
    if (!isfinite(f->time) || !isfinite(f->le_offset) || !isfinite(f->shear_rate))
        return sf_err_set(SF_ERR_FORMAT, "%s: time, offset or shear rate is not finite", what);
    for (size_t k = 0; k < f->n_meta; k++)
        if (!sf_frame_is_key(f->meta[k].key))
            return sf_err_set(SF_ERR_FORMAT, "%s: metadata key '%.80s' is not a word (letters, digits, _ . -)", what,
                              f->meta[k].key);
    const struct sf_field *ids = NULL;
    for (size_t k = 0; k < f->n_fields; k++) {
        const struct sf_field *fl = &f->fields[k];
        if (!sf_frame_is_word(fl->name, SF_NAME_MAX) || (fl->unit[0] && !sf_frame_is_word(fl->unit, SF_UNIT_MAX)))
            return sf_err_set(SF_ERR_FORMAT, "%s: field name '%.80s' or its unit '%.80s' is not one word of at most %d characters",
                              what, fl->name, fl->unit, SF_NAME_MAX - 1);
        if (fl->n_components < 1 || fl->n_components > SF_MAX_COMPONENTS)
            return sf_err_set(SF_ERR_FORMAT, "%s: field '%s' has %d components, expected 1 to %d", what, fl->name,
                              fl->n_components, SF_MAX_COMPONENTS);
        for (size_t j = 0; j < k; j++)
            if (!strcmp(f->fields[j].name, fl->name))
                return sf_err_set(SF_ERR_FORMAT, "%s: field '%s' appears twice", what, fl->name);
        if (!strcmp(fl->name, SF_FIELD_ID) && fl->n_components == 1 && fl->dtype != SF_DTYPE_F64) ids = fl;
        if (fl->dtype != SF_DTYPE_F64) continue;
        const double *v = fl->data;
        size_t m = f->n_particles * (size_t)fl->n_components;
        for (size_t i = 0; i < m; i++)
            if (!isfinite(v[i]))
                return sf_err_set(SF_ERR_NUMERIC, "%s: particle %zu: field '%s' component %zu is %g, expected a finite number",
                                  what, i / (size_t)fl->n_components, fl->name, i % (size_t)fl->n_components, v[i]);
    }
    const double *r = sf_frame_f64(f, SF_FIELD_RADIUS, 1);
    double sum = 0;
    for (size_t i = 0; r && i < f->n_particles; i++) {
        if (!(r[i] > 0))
            return sf_err_set(SF_ERR_FORMAT, "%s: particle %zu has radius %g, expected > 0", what, i, r[i]);
        sum += r[i] * r[i] * r[i];
    }
    double phi = 4.0 / 3.0 * M_PI * sum / volume;
    if (r && f->n_particles > 0 && !(phi <= SF_PHI_MAX))
        return sf_err_set(SF_ERR_FORMAT,
                          "%s: volume fraction %g is not plausible (expected at most %g: radii or box in other units?)", what,
                          phi, SF_PHI_MAX);
    size_t a, b;
    int64_t id;
    int dup = ids ? duplicate_id(f, ids, &a, &b, &id) : 0;
    if (dup < 0) return sf_err_set(SF_ERR_NOMEM, "%s: out of memory checking ids", what);
    if (dup) return sf_err_set(SF_ERR_FORMAT, "%s: particles %zu and %zu have the same id %lld", what, a, b, (long long)id);
    return SF_OK;
}

double sf_frame_volume_fraction(const struct sf_frame *f)
{
    const double *r = sf_frame_f64(f, SF_FIELD_RADIUS, 1);
    if (!r) return 0;
    double v = 0;
    for (size_t i = 0; i < f->n_particles; i++) v += r[i] * r[i] * r[i];
    return 4.0 / 3.0 * M_PI * v / (f->box[0] * f->box[1] * f->box[2]);
}
