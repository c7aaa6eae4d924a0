#include "sf_parse.h"

#include <errno.h>
#include <math.h>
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
