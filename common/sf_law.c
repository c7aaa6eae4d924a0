/* sf_law: the constitutive law file (man sf-law.5): read, write, copy. */
#include "sf_law.h"
#include "sf_parse.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static const char *const param_names[SF_LAW_N_PARAMS] = {
    "alpha", "phi_J", "beta", "vartheta", "a", "b", "n1", "n2", "J_switch",
    "epsilon", "phi_m", "zeta", "lambda", "p", "q"
};

const char *sf_law_param_name(enum sf_law_param p)
{
    if ((int)p < 0 || p >= SF_LAW_N_PARAMS)
        return "?";
    return param_names[p];
}

/* Index of a parameter name, or -1. */
static int param_index(const char *name)
{
    for (int i = 0; i < SF_LAW_N_PARAMS; i++)
        if (strcmp(name, param_names[i]) == 0)
            return i;
    return -1;
}

static int param_index_nocase(const char *name)
{
    for (int i = 0; i < SF_LAW_N_PARAMS; i++)
        if (strcasecmp(name, param_names[i]) == 0)
            return i;
    return -1;
}

void sf_law_init(struct sf_law *law)
{
    memset(law, 0, sizeof *law);
}

void sf_law_paper(struct sf_law *law)
{
    sf_law_init(law); /* like init: does not free (call sf_law_free first if needed) */
    static const double v[SF_LAW_N_PARAMS] = {
        [SF_LAW_ALPHA] = 4.1, [SF_LAW_PHI_J] = 0.6555,
        [SF_LAW_BETA] = 3.0, [SF_LAW_VARTHETA] = 0.06,
        [SF_LAW_A] = 1.44, [SF_LAW_B] = 2.5, [SF_LAW_N1] = 2.0, [SF_LAW_N2] = 1.33,
        [SF_LAW_J_SWITCH] = 1e-3,
        [SF_LAW_EPSILON] = -10.98, [SF_LAW_PHI_M] = 0.618, [SF_LAW_ZETA] = 0.0004,
        [SF_LAW_LAMBDA] = 1.533, [SF_LAW_P] = 0.8, [SF_LAW_Q] = 1.2,
    };
    memcpy(law->value, v, sizeof v);
}

void sf_law_free(struct sf_law *law)
{
    for (size_t i = 0; i < law->n_extra; i++) {
        free(law->extra[i].key);
        free(law->extra[i].value);
    }
    free(law->extra);
    free(law->history);
    sf_law_init(law);
}

enum sf_err sf_law_copy(struct sf_law *dst, const struct sf_law *src)
{
    struct sf_law tmp;
    sf_law_init(&tmp);
    memcpy(tmp.value, src->value, sizeof tmp.value);
    memcpy(tmp.sigma, src->sigma, sizeof tmp.sigma);
    memcpy(tmp.covariance, src->covariance, sizeof tmp.covariance);
    tmp.continuous = src->continuous;
    if (src->history && !(tmp.history = strdup(src->history)))
        return sf_err_set(SF_ERR_NOMEM, "out of memory copying a law");
    for (size_t i = 0; i < src->n_extra; i++) {
        enum sf_err e = sf_law_set_extra(&tmp, src->extra[i].key, src->extra[i].value);
        if (e) {
            sf_law_free(&tmp);
            return e;
        }
    }
    if (dst != src)
        sf_law_free(dst);
    *dst = tmp;
    return SF_OK;
}

/* Keys of extra lines: one token of printable non-space characters, not a
 * reserved word, not a parameter name (in any letter case). */
static enum sf_err check_extra_key(const char *key)
{
    if (!key || !*key)
        return sf_err_set(SF_ERR_USAGE, "law: empty extra key");
    for (const char *c = key; *c; c++)
        if (!isgraph((unsigned char)*c) || *c == '=' || *c == '#')
            return sf_err_set(SF_ERR_USAGE, "law: extra key '%s': expected one word without '=' or '#'", key);
    if (strcmp(key, "continuous") == 0 || strcmp(key, "covariance") == 0 || param_index_nocase(key) >= 0)
        return sf_err_set(SF_ERR_USAGE, "law: extra key '%s' is reserved", key);
    return SF_OK;
}

enum sf_err sf_law_set_extra(struct sf_law *law, const char *key, const char *value)
{
    enum sf_err e = check_extra_key(key);
    if (e)
        return e;
    if (!value)
        value = "";
    if (strchr(value, '\n') || strchr(value, '\r'))
        return sf_err_set(SF_ERR_USAGE, "law: extra '%s': value must be one line", key);
    while (*value == ' ' || *value == '\t')
        value++;
    size_t len = strlen(value);
    while (len > 0 && (value[len - 1] == ' ' || value[len - 1] == '\t'))
        len--;
    char *v = strndup(value, len);
    if (!v)
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    for (size_t i = 0; i < law->n_extra; i++)
        if (strcmp(law->extra[i].key, key) == 0) {
            free(law->extra[i].value);
            law->extra[i].value = v;
            return SF_OK;
        }
    struct sf_meta *m = realloc(law->extra, (law->n_extra + 1) * sizeof *m);
    char *k = strdup(key);
    if (!m || !k) {
        if (m)
            law->extra = m;
        free(k);
        free(v);
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    }
    law->extra = m;
    m[law->n_extra].key = k;
    m[law->n_extra].value = v;
    law->n_extra++;
    return SF_OK;
}

const char *sf_law_get_extra(const struct sf_law *law, const char *key)
{
    for (size_t i = 0; i < law->n_extra; i++)
        if (strcmp(law->extra[i].key, key) == 0)
            return law->extra[i].value;
    return NULL;
}

enum sf_err sf_law_write(FILE *fp, const struct sf_law *law)
{
    fprintf(fp, "# sf-law 1\n");
    if (law->history) {
        const char *s = law->history;
        while (*s) {
            const char *nl = strchr(s, '\n');
            size_t len = nl ? (size_t)(nl - s) : strlen(s);
            if (len > 0)
                fprintf(fp, "# history %.*s\n", (int)len, s);
            s += len;
            if (*s == '\n')
                s++;
        }
    }
    for (int i = 0; i < SF_LAW_N_PARAMS; i++) {
        if (!isfinite(law->value[i]) || !isfinite(law->sigma[i]))
            return sf_err_set(SF_ERR_NUMERIC, "law: parameter %s is not finite", param_names[i]);
        fprintf(fp, "%s = %.17g +- %.17g\n", param_names[i], law->value[i], law->sigma[i]);
    }
    fprintf(fp, "continuous = %d\n", law->continuous ? 1 : 0);
    for (int i = 0; i < SF_LAW_N_PARAMS; i++)
        for (int j = i; j < SF_LAW_N_PARAMS; j++) {
            double c = law->covariance[i][j];
            if (c == 0.0)
                continue;
            if (!isfinite(c))
                return sf_err_set(SF_ERR_NUMERIC, "law: covariance %s %s is not finite",
                                  param_names[i], param_names[j]);
            fprintf(fp, "covariance %s %s = %.17g\n", param_names[i], param_names[j], c);
        }
    for (size_t i = 0; i < law->n_extra; i++)
        fprintf(fp, "%s = %s\n", law->extra[i].key, law->extra[i].value);
    if (ferror(fp))
        return sf_err_set(SF_ERR_IO, "law: write failed: %s", strerror(errno));
    return SF_OK;
}

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\n' || s[n - 1] == '\r'))
        s[--n] = '\0';
    return s;
}

static enum sf_err append_history(struct sf_law *law, const char *line)
{
    size_t old = law->history ? strlen(law->history) : 0;
    char *h = realloc(law->history, old + strlen(line) + 2);
    if (!h)
        return sf_err_set(SF_ERR_NOMEM, "out of memory");
    if (old)
        h[old++] = '\n';
    strcpy(h + old, line);
    law->history = h;
    return SF_OK;
}

/* Parse "NUMBER" or "NUMBER +- NUMBER" into value, sigma; *has_sigma set. */
static enum sf_err parse_value_sigma(char *text, const char *what, double *value, double *sigma)
{
    char *pm = strstr(text, "+-");
    *sigma = 0.0;
    if (pm) {
        *pm = '\0';
        char *s = trim(pm + 2);
        enum sf_err e = sf_parse_double(s, 0.0, HUGE_VAL, what, sigma);
        if (e)
            return e;
    }
    return sf_parse_double(trim(text), -HUGE_VAL, HUGE_VAL, what, value);
}

static enum sf_err read_stream(FILE *fp, const char *path, struct sf_law *law)
{
    char *line = NULL;
    size_t cap = 0;
    long lineno = 0;
    int seen[SF_LAW_N_PARAMS] = {0};
    int seen_continuous = 0;
    enum sf_err err = SF_OK;

    ssize_t got;
    while ((got = getline(&line, &cap, fp)) >= 0) {
        lineno++;
        if ((size_t)got != strlen(line)) {
            err = sf_err_set(SF_ERR_FORMAT, "%s:%ld: NUL byte in line", path, lineno);
            break;
        }
        char *s = trim(line);
        if (lineno == 1) {
            if (strcmp(s, "# sf-law 1") != 0) {
                err = sf_err_set(SF_ERR_FORMAT, "%s:1: expected '# sf-law 1', got '%.40s'", path, s);
                break;
            }
            continue;
        }
        if (*s == '\0')
            continue;
        if (*s == '#') {
            char *c = trim(s + 1);
            if (strncmp(c, "history", 7) == 0 && (c[7] == ' ' || c[7] == '\t')) {
                if ((err = append_history(law, trim(c + 7))))
                    break;
            }
            continue;
        }
        char *eq = strchr(s, '=');
        if (!eq) {
            err = sf_err_set(SF_ERR_FORMAT, "%s:%ld: expected 'name = value', got '%.40s'", path, lineno, s);
            break;
        }
        *eq = '\0';
        char *key = trim(s), *rhs = trim(eq + 1);
        if (strncmp(key, "covariance", 10) == 0 && (key[10] == ' ' || key[10] == '\t')) {
            char n1[64], n2[64], junk[2];
            if (sscanf(key + 10, "%63s %63s %1s", n1, n2, junk) != 2) {
                err = sf_err_set(SF_ERR_FORMAT, "%s:%ld: expected 'covariance NAME NAME = value'", path, lineno);
                break;
            }
            int i = param_index(n1), j = param_index(n2);
            if (i < 0 || j < 0) {
                err = sf_err_set(SF_ERR_FORMAT, "%s:%ld: covariance: unknown parameter '%s'", path, lineno,
                                 i < 0 ? n1 : n2);
                break;
            }
            double c;
            if ((err = sf_parse_double(rhs, -HUGE_VAL, HUGE_VAL, "covariance", &c))) {
                sf_err_wrap(err, "%s:%ld", path, lineno);
                break;
            }
            if (i == j && c < 0) {
                err = sf_err_set(SF_ERR_FORMAT, "%s:%ld: covariance %s %s: negative variance", path, lineno, n1, n2);
                break;
            }
            law->covariance[i][j] = law->covariance[j][i] = c;
            continue;
        }
        if (strcmp(key, "continuous") == 0) {
            long v;
            if ((err = sf_parse_long(rhs, 0, 1, "continuous", &v))) {
                sf_err_wrap(err, "%s:%ld", path, lineno);
                break;
            }
            if (seen_continuous++) {
                err = sf_err_set(SF_ERR_FORMAT, "%s:%ld: 'continuous' given twice", path, lineno);
                break;
            }
            law->continuous = (int)v;
            continue;
        }
        int p = param_index(key);
        if (p >= 0) {
            if (seen[p]++) {
                err = sf_err_set(SF_ERR_FORMAT, "%s:%ld: parameter '%s' given twice", path, lineno, key);
                break;
            }
            if ((err = parse_value_sigma(rhs, key, &law->value[p], &law->sigma[p]))) {
                sf_err_wrap(err, "%s:%ld", path, lineno);
                break;
            }
            continue;
        }
        int near = param_index_nocase(key);
        if (near >= 0) {
            err = sf_err_set(SF_ERR_FORMAT, "%s:%ld: unknown parameter '%s' (did you mean '%s'?)", path,
                             lineno, key, param_names[near]);
            break;
        }
        if (strstr(rhs, "+-")) {
            err = sf_err_set(SF_ERR_FORMAT, "%s:%ld: unknown parameter '%s'", path, lineno, key);
            break;
        }
        if ((err = check_extra_key(key)) || (err = sf_law_set_extra(law, key, rhs))) {
            sf_err_wrap(err, "%s:%ld", path, lineno);
            break;
        }
    }
    free(line);
    if (err)
        return err;
    if (ferror(fp))
        return sf_err_set(SF_ERR_IO, "%s: read failed: %s", path, strerror(errno));
    if (lineno == 0)
        return sf_err_set(SF_ERR_FORMAT, "%s: empty file, expected '# sf-law 1'", path);
    for (int i = 0; i < SF_LAW_N_PARAMS; i++)
        if (!seen[i])
            return sf_err_set(SF_ERR_FORMAT, "%s:%ld: missing required parameter '%s'", path, lineno,
                              param_names[i]);
    return SF_OK;
}

enum sf_err sf_law_read(const char *path, struct sf_law *law)
{
    FILE *fp = (path && strcmp(path, "-") != 0) ? fopen(path, "r") : stdin;
    const char *name = (path && strcmp(path, "-") != 0) ? path : "<stdin>";
    if (!fp)
        return sf_err_set(SF_ERR_IO, "%s: %s", name, strerror(errno));
    struct sf_law tmp;
    sf_law_init(&tmp);
    enum sf_err e = read_stream(fp, name, &tmp);
    if (fp != stdin)
        fclose(fp);
    if (e) {
        sf_law_free(&tmp);
        return e;
    }
    sf_law_free(law);
    *law = tmp;
    return SF_OK;
}
