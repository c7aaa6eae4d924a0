/* sf_meta: typed frame metadata. A component (the engine, an integrator)
 * declares the keys it writes into a frame, and reads back on a restart, in a
 * table of struct sf_meta_desc: key, type, unit. Every value goes through
 * the writer and reader of its type here, so a key is always written the
 * same way (numbers %.17g, integers in decimal) and read back checked: a
 * value that is not of its key's type is an SF_ERR_FORMAT naming the key, the
 * value and what was expected, never a silent 0. */
#ifndef SF_META_H
#define SF_META_H

#include <stddef.h>
#include "sf_err.h"
#include "sf_frame.h"

enum sf_meta_type {
    SF_META_NUMBER = 0, /* a finite double (or the `none` word: no value, read as HUGE_VAL) */
    SF_META_INTEGER,    /* a decimal integer */
    SF_META_TEXT,       /* free text on one line */
    SF_META_CHOICE      /* one of `choices` */
};

struct sf_meta_desc {
    const char *key;     /* "sf.run.dt" */
    enum sf_meta_type type;
    const char *unit;    /* NUMBER: "time", "a", "" (dimensionless) */
    const char *choices; /* CHOICE: "euler|heun"; NUMBER: the word written for a non-finite value, or NULL */
    const char *doc;     /* one line */
};

/* Write (replacing the key's value, or appending the key). A call of the
 * wrong type for the descriptor, a choice not in the list, or a non-finite
 * number without a `none` word is refused (SF_ERR_NUMERIC / SF_ERR_USAGE). */
enum sf_err sf_meta_set_number(struct sf_frame *f, const struct sf_meta_desc *d, double value);
enum sf_err sf_meta_set_integer(struct sf_frame *f, const struct sf_meta_desc *d, long long value);
enum sf_err sf_meta_set_text(struct sf_frame *f, const struct sf_meta_desc *d, const char *value);

/* Read back: SF_OK with the value, SF_EOF when the key is absent,
 * SF_ERR_FORMAT ("metadata KEY: expected ..., got 'VALUE'") when it is not of
 * the key's type (an integer outside [min, max]; a choice not in the list).
 * A text value points into the frame. */
enum sf_err sf_meta_get_number(const struct sf_frame *f, const struct sf_meta_desc *d, double *value);
enum sf_err sf_meta_get_integer(const struct sf_frame *f, const struct sf_meta_desc *d, long long min, long long max,
                                long long *value);
enum sf_err sf_meta_get_text(const struct sf_frame *f, const struct sf_meta_desc *d, const char **value);

/* The descriptor of `key` in a table, or NULL. */
const struct sf_meta_desc *sf_meta_find(const struct sf_meta_desc *table, size_t n, const char *key);
/* Remove a metadata key from a frame (nothing when absent). */
void sf_meta_remove(struct sf_frame *f, const char *key);

#endif
