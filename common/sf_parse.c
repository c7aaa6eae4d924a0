#include "sf_parse.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

enum sf_err sf_parse_double(const char *text, double min, double max, const char *what, double *out)
{
    char *end;
    errno = 0;
    double v = text ? strtod(text, &end) : 0.0;
    if (!text || end == text || *end != '\0' || errno == ERANGE || !isfinite(v))
        return sf_err_set(SF_ERR_USAGE, "%s: expected a number, got '%s'", what, text ? text : "");
    if (v < min || v > max)
        return sf_err_set(SF_ERR_USAGE, "%s: expected a number in [%g, %g], got '%s'", what, min, max, text);
    *out = v;
    return SF_OK;
}

enum sf_err sf_parse_positive(const char *text, const char *what, double *out)
{
    double v = 0;
    enum sf_err e = sf_parse_double(text, -HUGE_VAL, HUGE_VAL, what, &v);
    if (e) return e;
    if (!(v > 0))
        return sf_err_set(SF_ERR_USAGE, "%s: expected a positive number, got '%s'", what, text);
    *out = v;
    return SF_OK;
}

enum sf_err sf_parse_long(const char *text, long min, long max, const char *what, long *out)
{
    char *end;
    errno = 0;
    long v = text ? strtol(text, &end, 10) : 0;
    if (!text || end == text || *end != '\0' || errno == ERANGE)
        return sf_err_set(SF_ERR_USAGE, "%s: expected an integer, got '%s'", what, text ? text : "");
    if (v < min || v > max)
        return sf_err_set(SF_ERR_USAGE, "%s: expected an integer in [%ld, %ld], got '%s'", what, min, max, text);
    *out = v;
    return SF_OK;
}

enum sf_err sf_parse_u64(const char *text, const char *what, uint64_t *out)
{
    char *end;
    errno = 0;
    if (!text || text[0] == '-' || text[0] == '\0')
        return sf_err_set(SF_ERR_USAGE, "%s: expected a non-negative integer, got '%s'", what, text ? text : "");
    unsigned long long v = strtoull(text, &end, 10);
    if (end == text || *end != '\0' || errno == ERANGE)
        return sf_err_set(SF_ERR_USAGE, "%s: expected a non-negative integer, got '%s'", what, text);
    *out = (uint64_t)v;
    return SF_OK;
}

enum sf_err sf_parse_bool(const char *text, const char *what, int *out)
{
    static const char *yes[] = {"on", "yes", "true", "1"}, *no[] = {"off", "no", "false", "0"};
    for (int i = 0; text && i < 4; i++) {
        if (!strcasecmp(text, yes[i])) { *out = 1; return SF_OK; }
        if (!strcasecmp(text, no[i])) { *out = 0; return SF_OK; }
    }
    return sf_err_set(SF_ERR_USAGE, "%s: expected on or off, got '%s'", what, text ? text : "");
}

enum sf_err sf_parse_harmonics(const char *text, const char *what, struct sf_harmonic *out, int *count)
{
    static const char *form = "expected N:AMPLITUDE[:PHASE_DEGREES],... with N in [1, 32]";
    char buf[1024];
    size_t len = text ? strlen(text) : 0;
    if (!len || len >= sizeof buf || text[0] == ',' || text[len - 1] == ',' || strstr(text, ",,"))
        return sf_err_set(SF_ERR_USAGE, "%s: %s, got '%s'", what, form, text ? text : "");
    snprintf(buf, sizeof buf, "%s", text);
    int m = 0, nonzero = 0;
    char *save = NULL;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        char *f[4];
        int nf = 0;
        char *p = tok;
        while (nf < 4) {
            f[nf++] = p;
            char *c = strchr(p, ':');
            if (!c) break;
            *c = '\0';
            p = c + 1;
        }
        if (nf < 2 || nf > 3 || m == SF_MAX_HARMONICS)
            return sf_err_set(SF_ERR_USAGE, "%s: %s, got '%s'", what, form, text);
        long n;
        double a, ph = 0;
        if (sf_parse_long(f[0], 1, SF_MAX_HARMONICS, "N", &n) || sf_parse_double(f[1], -HUGE_VAL, HUGE_VAL, "A", &a) ||
            (nf == 3 && sf_parse_double(f[2], -HUGE_VAL, HUGE_VAL, "P", &ph)))
            return sf_err_set(SF_ERR_USAGE, "%s: %s, got '%s'", what, form, text);
        for (int i = 0; i < m; i++)
            if (out[i].n == n) return sf_err_set(SF_ERR_USAGE, "%s: harmonic %ld given twice in '%s'", what, n, text);
        out[m].n = (int)n;
        out[m].amplitude = a;
        out[m].phase = ph * (M_PI / 180.0);
        nonzero |= a != 0;
        m++;
    }
    if (!m) return sf_err_set(SF_ERR_USAGE, "%s: %s, got '%s'", what, form, text);
    if (!nonzero) return sf_err_set(SF_ERR_USAGE, "%s: every amplitude is zero in '%s'", what, text);
    *count = m;
    return SF_OK;
}
