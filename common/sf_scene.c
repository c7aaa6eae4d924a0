#include "sf_scene.h"

#include "sf_io.h"

#include "sf_engine_impl.h" /* the effect and integrator registries */
#include "sf_flow.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include "sf_parse.h"

__attribute__((format(printf, 4, 5)))
static void problem(struct sf_scene *s, const char *source, int line, const char *fmt, ...)
{
    char msg[768], full[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (line > 0) snprintf(full, sizeof full, "%s:%d: %s", source, line, msg);
    else snprintf(full, sizeof full, "%s: %s", source, msg);
    char **e = realloc(s->errors, (s->n_errors + 1) * sizeof *e);
    if (!e) return;
    s->errors = e;
    s->errors[s->n_errors] = strdup(full);
    if (s->errors[s->n_errors]) s->n_errors++;
}

static int component_start(struct sf_scene_component *c, const struct sf_component_desc *d, int line)
{
    c->desc = d;
    c->line = line;
    c->values = calloc(d->n_params ? d->n_params : 1, sizeof *c->values);
    if (!c->values) return -1;
    for (size_t i = 0; i < d->n_params; i++) c->values[i].desc = &d->params[i];
    return 0;
}

static void component_free(struct sf_scene_component *c)
{
    if (c->values && c->desc)
        for (size_t i = 0; i < c->desc->n_params; i++) free(c->values[i].text);
    free(c->values);
    memset(c, 0, sizeof *c);
}

void sf_scene_free(struct sf_scene *s)
{
    component_free(&s->globals);
    component_free(&s->flow);
    component_free(&s->integrator);
    for (size_t i = 0; i < s->n_effects; i++) component_free(&s->effects[i]);
    free(s->effects);
    for (size_t i = 0; i < s->n_errors; i++) free(s->errors[i]);
    free(s->errors);
    memset(s, 0, sizeof *s);
}

/* Validate `text` for parameter p; on success fill v. Returns 0 or -1 with msg. */
static int convert(const struct sf_param_desc *p, const char *text, struct sf_scene_value *v, char *msg, size_t msglen)
{
    double x = 0;
    switch (p->type) {
    case SF_PARAM_NUMBER:
    case SF_PARAM_INTEGER: {
        if (sf_parse_double(text, p->min, p->max, p->name, &x)) { snprintf(msg, msglen, "%s", sf_err_message()); return -1; }
        if (p->type == SF_PARAM_INTEGER && x != floor(x)) { snprintf(msg, msglen, "%s: expected an integer, got '%s'", p->name, text); return -1; }
        break;
    }
    case SF_PARAM_BOOL: {
        int b;
        if (sf_parse_bool(text, p->name, &b)) { snprintf(msg, msglen, "%s", sf_err_message()); return -1; }
        x = b;
        break;
    }
    case SF_PARAM_CHOICE: {
        const char *c = p->choices;
        int idx = 0, found = 0;
        size_t tl = strlen(text);
        while (c && *c) {
            const char *bar = strchr(c, '|');
            size_t l = bar ? (size_t)(bar - c) : strlen(c);
            if (l == tl && !strncmp(c, text, l)) { found = 1; break; }
            idx++;
            c = bar ? bar + 1 : c + l;
        }
        if (!found) { snprintf(msg, msglen, "%s: expected one of %s, got '%s'", p->name, p->choices, text); return -1; }
        x = idx;
        break;
    }
    case SF_PARAM_PATH:
        if (!*text) { snprintf(msg, msglen, "%s: expected a file name", p->name); return -1; }
        break;
    case SF_PARAM_HARMONICS: {
        struct sf_harmonic h[SF_MAX_HARMONICS];
        int nh;
        if (sf_parse_harmonics(text, p->name, h, &nh)) { snprintf(msg, msglen, "%s", sf_err_message()); return -1; }
        break;
    }
    }
    char *copy = strdup(text);
    if (!copy) { snprintf(msg, msglen, "out of memory"); return -1; }
    free(v->text);
    v->text = copy;
    v->number = x;
    return 0;
}

/* Fill defaults and report missing required parameters. */
static void finish_component(struct sf_scene *s, const char *source, struct sf_scene_component *c)
{
    char msg[512];
    if (!c->desc) return;
    for (size_t i = 0; i < c->desc->n_params; i++) {
        struct sf_scene_value *v = &c->values[i];
        if (v->text) continue;
        const struct sf_param_desc *p = v->desc;
        if (p->required) {
            problem(s, source, c->line, "%s %s: missing required parameter '%s' (%s)", c->desc->kind, c->desc->name,
                    p->name, p->doc);
        } else if (p->default_value) {
            if (convert(p, p->default_value, v, msg, sizeof msg))
                problem(s, source, c->line, "internal: bad default for %s: %s", p->name, msg);
            v->line = 0;
        }
    }
}

static char *trim(char *s)
{
    while (isspace((unsigned char)*s)) s++;
    char *e = s + strlen(s);
    while (e > s && isspace((unsigned char)e[-1])) *--e = '\0';
    return s;
}

enum sf_err sf_scene_parse(const char *text, const char *source, struct sf_scene *s)
{
    memset(s, 0, sizeof *s);
    const struct sf_component_desc *gd = sf_catalogue_find("scene", "scene");
    if (!gd || component_start(&s->globals, gd, 0)) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    struct sf_scene_component *cur = &s->globals;
    char *copy = strdup(text ? text : "");
    if (!copy) return sf_err_set(SF_ERR_NOMEM, "out of memory");
    char msg[512];
    int lineno = 0;
    for (char *line = copy, *next; line; line = next) {
        next = strchr(line, '\n');
        if (next) *next++ = '\0';
        lineno++;
        char *hash = strchr(line, '#');
        if (hash) *hash = '\0';
        char *t = trim(line);
        if (!*t) continue;
        char *key = t, *val = t;
        while (*val && !isspace((unsigned char)*val)) val++;
        if (*val) { *val++ = '\0'; val = trim(val); }
        if (!strcmp(key, "flow") || !strcmp(key, "integrator") || !strcmp(key, "effect")) {
            if (!*val || strchr(val, ' ') || strchr(val, '\t')) {
                problem(s, source, lineno, "'%s' expects one name", key);
                cur = NULL;
                continue;
            }
            const struct sf_component_desc *d = sf_catalogue_find(key, val);
            if (!d) {
                char names[512] = "";
                for (size_t i = 0; i < sf_catalogue_count(); i++) {
                    const struct sf_component_desc *c = sf_catalogue_get(i);
                    if (strcmp(c->kind, key)) continue;
                    if (names[0]) strncat(names, ", ", sizeof names - strlen(names) - 1);
                    strncat(names, c->name, sizeof names - strlen(names) - 1);
                }
                problem(s, source, lineno, "unknown %s '%s' (known: %s)", key, val, names);
                cur = NULL;
                continue;
            }
            struct sf_scene_component *slot = NULL;
            if (key[0] == 'f' || key[0] == 'i') {
                slot = key[0] == 'f' ? &s->flow : &s->integrator;
                if (slot->desc) {
                    problem(s, source, lineno, "a second %s (the first is '%s' on line %d)", key, slot->desc->name, slot->line);
                    cur = NULL;
                    continue;
                }
            } else {
                int clash = 0;
                for (size_t i = 0; i < s->n_effects; i++) {
                    if (!strcmp(s->effects[i].desc->name, d->name)) {
                        problem(s, source, lineno, "effect '%s' named twice (also line %d)", d->name, s->effects[i].line);
                        clash = 1;
                    } else if (d->slot && s->effects[i].desc->slot && !strcmp(s->effects[i].desc->slot, d->slot)) {
                        problem(s, source, lineno, "effect '%s' fills slot '%s', already taken by '%s' (line %d)", d->name,
                                d->slot, s->effects[i].desc->name, s->effects[i].line);
                        clash = 1;
                    }
                }
                if (clash) { cur = NULL; continue; }
                struct sf_scene_component *e = realloc(s->effects, (s->n_effects + 1) * sizeof *e);
                if (!e) break;
                s->effects = e;
                slot = &s->effects[s->n_effects++];
                memset(slot, 0, sizeof *slot);
            }
            if (component_start(slot, d, lineno)) break;
            cur = slot;
            continue;
        }
        if (!cur) continue; /* inside a section already reported as bad */
        const struct sf_param_desc *p = NULL;
        size_t pi = 0;
        for (; pi < cur->desc->n_params; pi++)
            if (!strcmp(cur->desc->params[pi].name, key)) { p = &cur->desc->params[pi]; break; }
        if (!p) {
            char names[512] = "";
            for (size_t i = 0; i < cur->desc->n_params; i++) {
                if (names[0]) strncat(names, ", ", sizeof names - strlen(names) - 1);
                strncat(names, cur->desc->params[i].name, sizeof names - strlen(names) - 1);
            }
            if (cur == &s->globals)
                problem(s, source, lineno, "unknown key '%s' (global keys: %s; sections start with flow, integrator or effect)", key, names);
            else
                problem(s, source, lineno, "unknown key '%s' for %s %s (known: %s)", key, cur->desc->kind, cur->desc->name,
                        names[0] ? names : "none");
            continue;
        }
        struct sf_scene_value *v = &cur->values[pi];
        if (v->text) {
            problem(s, source, lineno, "'%s' given twice (also line %d)", key, v->line);
            continue;
        }
        if (!*val) { problem(s, source, lineno, "'%s' has no value", key); continue; }
        if (convert(p, val, v, msg, sizeof msg)) { problem(s, source, lineno, "%s", msg); continue; }
        v->line = lineno;
    }
    free(copy);
    if (!s->flow.desc) {
        char names[512];
        problem(s, source, 0, "no 'flow' section (one of: %s)", sf_flow_names(names, sizeof names, NULL, ", "));
    }
    if (!s->integrator.desc) {
        const struct sf_component_desc *d = &sf_integrator_get(0)->about; /* the first registered */
        if (d && !component_start(&s->integrator, d, 0)) {}
    }
    finish_component(s, source, &s->globals);
    finish_component(s, source, &s->flow);
    finish_component(s, source, &s->integrator);
    for (size_t i = 0; i < s->n_effects; i++) {
        finish_component(s, source, &s->effects[i]);
        const char *req = s->effects[i].desc->requires;
        if (req && !sf_scene_effect(s, req))
            problem(s, source, s->effects[i].line, "effect '%s' needs effect '%s' to be on too", s->effects[i].desc->name, req);
    }
    if (s->n_errors)
        return sf_err_set(SF_ERR_USAGE, "%s: %zu problem%s in the scene", source, s->n_errors, s->n_errors > 1 ? "s" : "");
    return SF_OK;
}

#ifndef SF_DATADIR
#define SF_DATADIR "/usr/local/share/sf"
#endif

static char *try_scene(const char *dir, size_t dir_len, const char *name)
{
    static const char *const suffixes[] = {"", ".scene"};
    for (int k = 0; k < 2; k++) {
        size_t n = dir_len + strlen(name) + 16;
        char *p = malloc(n);
        if (!p) return NULL;
        snprintf(p, n, "%.*s/%s%s", (int)dir_len, dir, name, suffixes[k]);
        struct stat st;
        if (stat(p, &st) == 0 && S_ISREG(st.st_mode)) return p;
        free(p);
    }
    return NULL;
}

char *sf_scene_find(const char *name)
{
    struct stat st;
    if (stat(name, &st) == 0 || strchr(name, '/')) return strdup(name);
    char *found = NULL;
    const char *env = getenv("SF_PATH");
    for (const char *p = env; p && *p && !found;) {
        size_t l = strcspn(p, ":");
        if (l) found = try_scene(p, l, name);
        p += l + (p[l] == ':');
    }
    char exe[4096], dir[4096];
    ssize_t k = readlink("/proc/self/exe", exe, sizeof exe - 1);
    const char *bindir_rel[] = {"/../share/sf/scenes", "/../pipelines/scenes"};
    if (k > 0) {
        exe[k] = '\0';
        char *slash = strrchr(exe, '/');
        if (slash) *slash = '\0';
        for (int i = 0; i < 2 && !found; i++) {
            snprintf(dir, sizeof dir, "%s%s", exe, bindir_rel[i]);
            found = try_scene(dir, strlen(dir), name);
        }
    }
    if (!found) found = try_scene(SF_DATADIR "/scenes", strlen(SF_DATADIR "/scenes"), name);
    if (!found)
        sf_err_set(SF_ERR_USAGE, "%s: no such scene file (looked in the working directory, SF_PATH=%s, the installed "
                   "scenes beside the executable and " SF_DATADIR "/scenes)", name, env ? env : "");
    return found;
}

enum sf_err sf_scene_parse_file(const char *name, struct sf_scene *s)
{
    memset(s, 0, sizeof *s);
    char *path = sf_scene_find(name);
    if (!path) return SF_ERR_USAGE;
    char *buf;
    size_t len;
    enum sf_err e = sf_read_file(path, "scene", &buf, &len);
    if (e) {
        free(path);
        return e;
    }
    if (memchr(buf, '\0', len)) e = sf_err_set(SF_ERR_USAGE, "%s: not a text file", path);
    else e = sf_scene_parse(buf, path, s);
    free(buf);
    free(path);
    return e;
}

static void format_component(char **out, size_t *len, size_t *cap, const struct sf_scene_component *c, const char *indent)
{
    if (!c->desc) return;
    char line[1024];
    int n = 0;
    if (strcmp(c->desc->kind, "scene")) n = snprintf(line, sizeof line, "%s %s\n", c->desc->kind, c->desc->name);
    for (size_t pass = 0; pass <= c->desc->n_params; pass++) {
        if (pass > 0) {
            const struct sf_scene_value *v = &c->values[pass - 1];
            if (!v->text) continue;
            n = snprintf(line, sizeof line, "%s%s %s\n", indent, v->desc->name, v->text);
        }
        if (n <= 0) continue;
        if (*len + (size_t)n + 1 > *cap) {
            while (*len + (size_t)n + 1 > *cap) *cap *= 2;
            char *o = realloc(*out, *cap);
            if (!o) return;
            *out = o;
        }
        memcpy(*out + *len, line, (size_t)n + 1);
        *len += (size_t)n;
        n = 0;
    }
}

char *sf_scene_format(const struct sf_scene *s)
{
    size_t cap = 1024, len = 0;
    char *out = malloc(cap);
    if (!out) return NULL;
    out[0] = '\0';
    format_component(&out, &len, &cap, &s->globals, "");
    format_component(&out, &len, &cap, &s->flow, "  ");
    format_component(&out, &len, &cap, &s->integrator, "  ");
    for (size_t i = 0; i < s->n_effects; i++) format_component(&out, &len, &cap, &s->effects[i], "  ");
    return out;
}

/* ---- the catalogue: the global keys, then the registered flows,
 * integrators and effects (each from its list.h), in that order ---- */

size_t sf_catalogue_count(void) { return 1 + sf_flow_count() + sf_integrator_count() + sf_effect_count(); }

const struct sf_component_desc *sf_catalogue_get(size_t i)
{
    if (i == 0) return &sf_scene_globals;
    i--;
    if (i < sf_flow_count()) return &sf_flow_get(i)->about;
    i -= sf_flow_count();
    if (i < sf_integrator_count()) return &sf_integrator_get(i)->about;
    i -= sf_integrator_count();
    const struct sf_effect_desc *d = sf_effect_get(i);
    return d ? &d->about : NULL;
}

const struct sf_component_desc *sf_catalogue_find(const char *kind, const char *name)
{
    if (!strcmp(kind, "scene")) return !strcmp(name, "scene") ? &sf_scene_globals : NULL;
    if (!strcmp(kind, "flow")) {
        const struct sf_flow_desc *f = sf_flow_find(name);
        return f ? &f->about : NULL;
    }
    if (!strcmp(kind, "integrator")) {
        const struct sf_integrator_desc *d = sf_integrator_find(name);
        return d ? &d->about : NULL;
    }
    if (!strcmp(kind, "effect")) {
        const struct sf_effect_desc *d = sf_effect_find(name);
        return d ? &d->about : NULL;
    }
    return NULL;
}
