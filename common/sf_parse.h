/* sf_parse: checked conversion of text to numbers (end pointer, range, finite). */
#ifndef SF_PARSE_H
#define SF_PARSE_H

#include <stdint.h>
#include "sf_err.h"

/* Parse a finite double in [min, max]. `what` names the option or key for the
 * message, e.g. "--dt" gives "--dt: expected a number in [0, 1], got 'x'". */
enum sf_err sf_parse_double(const char *text, double min, double max, const char *what, double *out);
/* A finite double > 0. */
enum sf_err sf_parse_positive(const char *text, const char *what, double *out);
enum sf_err sf_parse_long(const char *text, long min, long max, const char *what, long *out);
enum sf_err sf_parse_u64(const char *text, const char *what, uint64_t *out);
/* on/off, yes/no, true/false, 1/0 */
enum sf_err sf_parse_bool(const char *text, const char *what, int *out);

/* A harmonic forcing f(y) = sum_m amplitude_m sin(2 pi n_m y / L + phase_m),
 * written "N:A[:P],N:A[:P],..." with N a whole number in [1, SF_MAX_HARMONICS]
 * (each at most once), A a finite amplitude and P an optional phase in degrees
 * (default 0: a sine), e.g. "1:1,2:0.3" or "1:1,3:0.2:90". At least one
 * amplitude must be non-zero. */
#define SF_MAX_HARMONICS 32
struct sf_harmonic {
    int n;              /* wavenumber in units of 2 pi / L */
    double amplitude;
    double phase;       /* [rad] */
};
enum sf_err sf_parse_harmonics(const char *text, const char *what, struct sf_harmonic *out, int *count);

#endif
