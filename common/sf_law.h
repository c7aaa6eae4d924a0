/* sf_law: the constitutive law of Bhowmik & Ness (SPEC §5.1) with its
 * uncertainties, as written by sf-fit and read by sf-predict (man sf-law.5).
 *
 *   (1) J/mu = alpha (phi_J - phi)^2
 *   (2) Theta^a mu^b = beta J^n1          for J >  J_s
 *                      vartheta J^n2      for J <= J_s     (or the max of both: continuous)
 *   (3) J/(Theta^p mu^q) = F2(phi) = eps[(phi - phi_m) + sqrt((phi - phi_m)^2 + zeta)] + lambda phi
 */
#ifndef SF_LAW_H
#define SF_LAW_H

#include <stdio.h>
#include "sf_err.h"
#include "sf_frame.h"

enum sf_law_param {
    SF_LAW_ALPHA = 0, SF_LAW_PHI_J,                     /* relation (1) */
    SF_LAW_BETA, SF_LAW_VARTHETA,                       /* relation (2) prefactors */
    SF_LAW_A, SF_LAW_B, SF_LAW_N1, SF_LAW_N2, SF_LAW_J_SWITCH, /* relation (2) exponents, switch */
    SF_LAW_EPSILON, SF_LAW_PHI_M, SF_LAW_ZETA, SF_LAW_LAMBDA,  /* relation (3) F2 */
    SF_LAW_P, SF_LAW_Q,                                 /* relation (3) exponents */
    SF_LAW_N_PARAMS
};

struct sf_law {
    double value[SF_LAW_N_PARAMS];
    double sigma[SF_LAW_N_PARAMS];            /* standard error; 0 = fixed or unknown */
    double covariance[SF_LAW_N_PARAMS][SF_LAW_N_PARAMS]; /* 0 where unknown */
    int continuous;                           /* relation (2): max(beta J^n1, vartheta J^n2) */
    /* further key = value lines (homogeneous laws, collapse scores, ...) kept
     * in order and written back verbatim */
    size_t n_extra;
    struct sf_meta *extra;
    char *history;                            /* provenance, newline-separated */
};

/* Parameter names as used in the file: "alpha", "phi_J", "beta", "vartheta",
 * "a", "b", "n1", "n2", "J_switch", "epsilon", "phi_m", "zeta", "lambda", "p", "q". */
const char *sf_law_param_name(enum sf_law_param p);

void sf_law_init(struct sf_law *law);                 /* zero */
void sf_law_paper(struct sf_law *law);                /* the paper's published constants, sigma 0; like init, frees nothing */
void sf_law_free(struct sf_law *law);
enum sf_err sf_law_copy(struct sf_law *dst, const struct sf_law *src);
enum sf_err sf_law_read(const char *path, struct sf_law *law);
enum sf_err sf_law_write(FILE *fp, const struct sf_law *law);
enum sf_err sf_law_set_extra(struct sf_law *law, const char *key, const char *value);
const char *sf_law_get_extra(const struct sf_law *law, const char *key);

#endif
