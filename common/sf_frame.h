/* sf_frame: one snapshot of a particle system.
 *
 * A frame holds the box, the boundary (periodic or Lees–Edwards), step and
 * time, the resolved scene text, the history of commands that made it, and a
 * list of named per-particle fields. Every per-particle quantity is a field;
 * the standard names (SF_FIELD_*) are those of H5MD where H5MD has one. */
#ifndef SF_FRAME_H
#define SF_FRAME_H

#include <stddef.h>
#include <stdint.h>
#include "sf_err.h"

enum sf_dtype { SF_DTYPE_F64 = 0, SF_DTYPE_I32, SF_DTYPE_I64 };

/* Standard field names, dtypes and components. */
#define SF_FIELD_ID        "id"               /* i64 x1 */
#define SF_FIELD_SPECIES   "species"          /* i32 x1: 0 small, 1 large */
#define SF_FIELD_RADIUS    "radius"           /* f64 x1 [a] */
#define SF_FIELD_POSITION  "position"         /* f64 x3 [a], wrapped into [0, L) */
#define SF_FIELD_VELOCITY  "velocity"         /* f64 x3 [a/time] */
#define SF_FIELD_OMEGA     "angular_velocity" /* f64 x3 [1/time] */
#define SF_FIELD_STRESS    "stress"           /* f64 x9 [eta*a^3/time] Pi_i = 1/2 sum r_ij (x) F_ij, row-major */
#define SF_FIELD_DELTA_U   "delta_u"          /* f64 x1..3 [a/time] */
#define SF_FIELD_WINDOW_N  "window_count"     /* i32 x1 */

#define SF_NAME_MAX 64
#define SF_UNIT_MAX 64
#define SF_MAX_COMPONENTS 64 /* per-particle components of one field */
#define SF_PHI_MAX 1.0       /* a volume fraction above this is refused as implausible */

struct sf_field {
    char name[SF_NAME_MAX];
    enum sf_dtype dtype;
    int n_components;       /* per particle: 1, 3, 9 ... */
    char unit[SF_UNIT_MAX]; /* free text, e.g. "a", "a/time" */
    void *data;             /* n_particles * n_components elements */
};

enum sf_boundary { SF_BOUNDARY_PERIODIC = 0, SF_BOUNDARY_LEES_EDWARDS };

struct sf_meta { char *key, *value; }; /* header lines sf does not know: passed through */

struct sf_frame {
    size_t n_particles;
    int64_t step;
    double time;                  /* [time] */
    double box[3];                /* edges Lx Ly Lz [a]; the box is [0,L) in each axis */
    enum sf_boundary boundary;
    double le_offset;             /* [a] x-shift of the image above, in [0, Lx) */
    double shear_rate;            /* [1/time] Lees–Edwards shear rate */
    char *scene;                  /* resolved scene text, or NULL */
    char *history;                /* newline-separated command lines, or NULL */
    size_t n_fields;
    struct sf_field *fields;
    size_t n_meta;
    struct sf_meta *meta;
};

void sf_frame_init(struct sf_frame *f);
void sf_frame_free(struct sf_frame *f);            /* frees and re-initialises */
enum sf_err sf_frame_copy(struct sf_frame *dst, const struct sf_frame *src);
/* Resize to n particles (existing field data kept up to min(old, n), rest zero). */
enum sf_err sf_frame_resize(struct sf_frame *f, size_t n);

size_t sf_dtype_size(enum sf_dtype t);
const char *sf_dtype_name(enum sf_dtype t);
enum sf_err sf_dtype_parse(const char *name, enum sf_dtype *t);

struct sf_field *sf_frame_field(const struct sf_frame *f, const char *name);
/* Add (or return the existing, if its dtype and shape match) a zeroed field. */
enum sf_err sf_frame_add_field(struct sf_frame *f, const char *name, enum sf_dtype dtype,
                               int n_components, const char *unit, struct sf_field **out);
void sf_frame_remove_field(struct sf_frame *f, const char *name);
/* Convenience: data of an f64 field with n_components comps, or NULL. */
double *sf_frame_f64(const struct sf_frame *f, const char *name, int n_components);

/* Adds the standard fields id, species, radius, position, velocity. */
enum sf_err sf_frame_add_standard(struct sf_frame *f);

/* Metadata pass-through and typed header keys sf tools add (e.g. "seed"). */
const char *sf_frame_meta_get(const struct sf_frame *f, const char *key);
enum sf_err sf_frame_meta_set(struct sf_frame *f, const char *key, const char *value);
/* sf_frame_meta_set with a printf-formatted value (at most 255 characters) */
enum sf_err sf_frame_meta_setf(struct sf_frame *f, const char *key, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* A metadata value as a number: SF_OK with *out set, SF_EOF when the key is
 * absent, SF_ERR_FORMAT (message naming the key) when it is not a number
 * (in [min, max]). */
enum sf_err sf_frame_meta_i64(const struct sf_frame *f, const char *key, int64_t min, int64_t max, int64_t *out);
enum sf_err sf_frame_meta_f64(const struct sf_frame *f, const char *key, double *out);

/* Append "line" to the history (a timestamped command line, see
 * sf_frame_history_command). */
enum sf_err sf_frame_history_append(struct sf_frame *f, const char *line);
/* Append "YYYY-MM-DDTHH:MM:SSZ argv0 argv1 ..." */
enum sf_err sf_frame_history_command(struct sf_frame *f, int argc, char **argv);
enum sf_err sf_frame_set_scene(struct sf_frame *f, const char *scene_text);

/* The one validation of every frame a tool reads (sf_source_next) or is
 * given: a finite positive box, finite time, offset and shear rate, every
 * f64 value finite, radius > 0, a plausible volume fraction (<= SF_PHI_MAX),
 * unique ids, field names, units and metadata keys the stream can carry,
 * 1 to SF_MAX_COMPONENTS components. `what` names the frame ("FILE: frame K");
 * the message adds the particle. */
enum sf_err sf_frame_validate(const struct sf_frame *f, const char *what);
/* Non-empty, no blanks or control characters, shorter than max. */
int sf_frame_is_word(const char *s, size_t max);
/* A header/metadata key: letters, digits and _ . - */
int sf_frame_is_key(const char *k);

/* Volume fraction sum (4/3) pi r^3 / V (needs radius). */
double sf_frame_volume_fraction(const struct sf_frame *f);

#endif
