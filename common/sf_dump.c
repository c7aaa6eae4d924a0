/* Text frame writers for viewers and other codes (man sf-frame.5, "TEXT
 * OUTPUT"): the LAMMPS text dump and extended XYZ.
 *
 * LAMMPS dump, one frame:
 *   ITEM: TIMESTEP / step
 *   ITEM: NUMBER OF ATOMS / N
 *   ITEM: BOX BOUNDS pp pp pp / 0 Lx / 0 Ly / 0 Lz
 *     (Lees–Edwards: "xy xz yz pp pp pp" bounding-box lines with the offset
 *      as the xy tilt, the convention sf's reader takes back)
 *   ITEM: ATOMS id type radius x y z [vx vy vz] [omegax omegay omegaz]
 *               [c_stress[1..6]] [other scalar fields by name]
 * id = sf id + 1 (LAMMPS ids are positive), type = species + 1; c_stress = -Pi in LAMMPS order xx yy zz xy xz yz (the
 * sign of compute stress/atom). No "ITEM: TIME": MDAnalysis reads only
 * frames that start with ITEM: TIMESTEP.
 *
 * Extended XYZ, one frame:
 *   N
 *   Lattice="Lx 0 0 0 Ly 0 0 0 Lz" Properties=species:S:1:pos:R:3:... Time=t Step=s pbc="T T T" ...
 *   X x y z radius ...
 * species is "X" (ASE's dummy element: sf's particles are no element) and
 * the size class is sf_species (0 small, 1 large); every other field follows
 * under its own name (velocity:R:3, stress:R:9 row-major Pi, ...). */
#include "sf_dump.h"

#include <ctype.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct text { char *p; size_t len, cap; int failed; };

__attribute__((format(printf, 2, 3))) static void put(struct text *t, const char *fmt, ...)
{
    if (t->failed) return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int n = vsnprintf(t->p ? t->p + t->len : NULL, t->p ? t->cap - t->len : 0, fmt, ap);
        va_end(ap);
        if (n < 0) { t->failed = 1; return; }
        if (t->p && t->len + (size_t)n < t->cap) { t->len += (size_t)n; return; }
        size_t cap = t->cap ? t->cap : 65536;
        while (cap < t->len + (size_t)n + 1) cap *= 2;
        char *q = realloc(t->p, cap);
        if (!q) { t->failed = 1; return; }
        t->p = q;
        t->cap = cap;
    }
}

static double value(const struct sf_field *fl, size_t i, int c)
{
    size_t k = i * (size_t)fl->n_components + (size_t)c;
    switch (fl->dtype) {
    case SF_DTYPE_F64: return ((const double *)fl->data)[k];
    case SF_DTYPE_I32: return ((const int32_t *)fl->data)[k];
    case SF_DTYPE_I64: return (double)((const int64_t *)fl->data)[k];
    }
    return NAN;
}

static void put_value(struct text *t, const struct sf_field *fl, size_t i, int c)
{
    size_t k = i * (size_t)fl->n_components + (size_t)c;
    if (fl->dtype == SF_DTYPE_F64) put(t, " %.17g", ((const double *)fl->data)[k]);
    else if (fl->dtype == SF_DTYPE_I32) put(t, " %" PRId32, ((const int32_t *)fl->data)[k]);
    else put(t, " %" PRId64, ((const int64_t *)fl->data)[k]);
}

static int is_standard(const char *name)
{
    static const char *const std[] = {SF_FIELD_ID, SF_FIELD_SPECIES, SF_FIELD_RADIUS, SF_FIELD_POSITION,
                                      SF_FIELD_VELOCITY, SF_FIELD_OMEGA, SF_FIELD_STRESS};
    for (size_t i = 0; i < sizeof std / sizeof *std; i++)
        if (!strcmp(name, std[i])) return 1;
    return 0;
}

static void lammps_frame(struct text *t, const struct sf_frame *f)
{
    size_t n = f->n_particles;
    const struct sf_field *id = sf_frame_field(f, SF_FIELD_ID), *sp = sf_frame_field(f, SF_FIELD_SPECIES),
                          *rad = sf_frame_field(f, SF_FIELD_RADIUS), *pos = sf_frame_field(f, SF_FIELD_POSITION),
                          *vel = sf_frame_field(f, SF_FIELD_VELOCITY), *om = sf_frame_field(f, SF_FIELD_OMEGA),
                          *st = sf_frame_field(f, SF_FIELD_STRESS);
    if (vel && vel->n_components != 3) vel = NULL;
    if (om && om->n_components != 3) om = NULL;
    if (st && st->n_components != 9) st = NULL;
    put(t, "ITEM: TIMESTEP\n%" PRId64 "\nITEM: NUMBER OF ATOMS\n%zu\n", f->step, n);
    if (f->boundary == SF_BOUNDARY_LEES_EDWARDS) {
        double xy = f->le_offset;
        put(t, "ITEM: BOX BOUNDS xy xz yz pp pp pp\n%.17g %.17g %.17g\n0 %.17g 0\n0 %.17g 0\n", fmin(0, xy),
            f->box[0] + fmax(0, xy), xy, f->box[1], f->box[2]);
    } else {
        put(t, "ITEM: BOX BOUNDS pp pp pp\n0 %.17g\n0 %.17g\n0 %.17g\n", f->box[0], f->box[1], f->box[2]);
    }
    put(t, "ITEM: ATOMS id type%s x y z%s%s%s", rad ? " radius" : "", vel ? " vx vy vz" : "",
        om ? " omegax omegay omegaz" : "", st ? " c_stress[1] c_stress[2] c_stress[3] c_stress[4] c_stress[5] c_stress[6]" : "");
    for (size_t k = 0; k < f->n_fields; k++) {
        const struct sf_field *fl = &f->fields[k];
        if (is_standard(fl->name)) continue;
        if (fl->n_components == 1) put(t, " %s", fl->name);
        else for (int c = 0; c < fl->n_components; c++) put(t, " %s[%d]", fl->name, c + 1);
    }
    put(t, "\n");
    static const int voigt[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
    for (size_t i = 0; i < n && !t->failed; i++) {
        if (id) put(t, "%" PRId64, (int64_t)value(id, i, 0) + 1); /* LAMMPS ids start at 1 */
        else put(t, "%zu", i + 1);
        put(t, " %d", sp ? (int)value(sp, i, 0) + 1 : 1);
        if (rad) put_value(t, rad, i, 0);
        for (int c = 0; c < 3; c++) put_value(t, pos, i, c);
        for (int c = 0; vel && c < 3; c++) put_value(t, vel, i, c);
        for (int c = 0; om && c < 3; c++) put_value(t, om, i, c);
        for (int c = 0; st && c < 6; c++) { /* S = -Pi, symmetric part */
            const double *s = (const double *)st->data + 9 * i;
            int a = voigt[c][0], b = voigt[c][1];
            double v = -(s[3 * a + b] + s[3 * b + a]) / 2;
            put(t, " %.17g", v == 0 ? 0.0 : v);
        }
        for (size_t k = 0; k < f->n_fields; k++) {
            const struct sf_field *fl = &f->fields[k];
            if (is_standard(fl->name)) continue;
            for (int c = 0; c < fl->n_components; c++) put_value(t, fl, i, c);
        }
        put(t, "\n");
    }
}

/* an extxyz property name: letters, digits and '_' only */
static void put_name(struct text *t, const char *name)
{
    for (const char *p = name; *p; p++) put(t, "%c", (isalnum((unsigned char)*p) || *p == '_') ? *p : '_');
}

static void xyz_frame(struct text *t, const struct sf_frame *f)
{
    size_t n = f->n_particles;
    const struct sf_field *sp = sf_frame_field(f, SF_FIELD_SPECIES), *pos = sf_frame_field(f, SF_FIELD_POSITION);
    put(t, "%zu\nLattice=\"%.17g 0 0 0 %.17g 0 0 0 %.17g\" Properties=species:S:1:pos:R:3", n, f->box[0], f->box[1],
        f->box[2]);
    if (sp) put(t, ":sf_species:I:1");
    for (size_t k = 0; k < f->n_fields; k++) {
        const struct sf_field *fl = &f->fields[k];
        if (!strcmp(fl->name, SF_FIELD_POSITION) || !strcmp(fl->name, SF_FIELD_SPECIES)) continue;
        put(t, ":");
        put_name(t, fl->name);
        put(t, ":%c:%d", fl->dtype == SF_DTYPE_F64 ? 'R' : 'I', fl->n_components);
    }
    put(t, " Time=%.17g Step=%" PRId64 " pbc=\"T T T\" boundary=%s le_offset=%.17g shear_rate=%.17g\n", f->time, f->step,
        f->boundary == SF_BOUNDARY_LEES_EDWARDS ? "lees-edwards" : "periodic", f->le_offset, f->shear_rate);
    for (size_t i = 0; i < n && !t->failed; i++) {
        put(t, "X");
        for (int c = 0; c < 3; c++) put_value(t, pos, i, c);
        if (sp) put_value(t, sp, i, 0);
        for (size_t k = 0; k < f->n_fields; k++) {
            const struct sf_field *fl = &f->fields[k];
            if (!strcmp(fl->name, SF_FIELD_POSITION) || !strcmp(fl->name, SF_FIELD_SPECIES)) continue;
            for (int c = 0; c < fl->n_components; c++) put_value(t, fl, i, c);
        }
        put(t, "\n");
    }
}

enum sf_dump_kind sf_dump_kind_of(const char *path, int *gzip)
{
    static const struct { const char *suffix; enum sf_dump_kind kind; } map[] = {
        {".lammpstrj", SF_DUMP_LAMMPS}, {".dump", SF_DUMP_LAMMPS}, {".xyz", SF_DUMP_XYZ}, {".extxyz", SF_DUMP_XYZ}};
    *gzip = 0;
    if (!path) return SF_DUMP_NONE;
    size_t len = strlen(path);
    if (len > 3 && !strcmp(path + len - 3, ".gz")) { len -= 3; *gzip = 1; }
    for (size_t i = 0; i < sizeof map / sizeof *map; i++) {
        size_t l = strlen(map[i].suffix);
        if (len > l && !strncmp(path + len - l, map[i].suffix, l)) return map[i].kind;
    }
    *gzip = 0;
    return SF_DUMP_NONE;
}

enum sf_err sf_dump_encode(enum sf_dump_kind kind, const struct sf_frame *f, unsigned char **buf, size_t *len)
{
    if (!sf_frame_f64(f, SF_FIELD_POSITION, 3))
        return sf_err_set(SF_ERR_FORMAT, "frame at step %" PRId64 " has no f64 x3 position field to write", f->step);
    struct text t = {0};
    if (kind == SF_DUMP_LAMMPS) lammps_frame(&t, f);
    else xyz_frame(&t, f);
    if (t.failed) { free(t.p); return sf_err_set(SF_ERR_NOMEM, "out of memory writing a text frame"); }
    *buf = (unsigned char *)t.p;
    *len = t.len;
    return SF_OK;
}
