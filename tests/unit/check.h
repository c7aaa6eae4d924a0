/* Minimal test harness for sf unit tests: each test program is a set of
 * checks; a failed check prints file:line and both values, and the program
 * exits 1 at the end (see CHECK_DONE). */
#ifndef SF_CHECK_H
#define SF_CHECK_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static int check_failures = 0, check_count = 0;

#define CHECK(cond)                                                                  \
    do {                                                                             \
        check_count++;                                                               \
        if (!(cond)) {                                                               \
            check_failures++;                                                        \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
        }                                                                            \
    } while (0)

/* |a - b| <= atol + rtol |b| */
#define CHECK_CLOSE(a, b, rtol, atol)                                                          \
    do {                                                                                       \
        double ca_ = (double)(a), cb_ = (double)(b);                                           \
        check_count++;                                                                         \
        if (!(fabs(ca_ - cb_) <= (atol) + (rtol) * fabs(cb_))) {                               \
            check_failures++;                                                                  \
            fprintf(stderr, "%s:%d: CHECK_CLOSE failed: %s = %.17g, %s = %.17g (rtol %g atol %g)\n", \
                    __FILE__, __LINE__, #a, ca_, #b, cb_, (double)(rtol), (double)(atol));     \
        }                                                                                      \
    } while (0)

#define CHECK_DONE()                                                              \
    do {                                                                          \
        fprintf(stderr, "%d checks, %d failed\n", check_count, check_failures);  \
        return check_failures ? 1 : 0;                                            \
    } while (0)

#endif
