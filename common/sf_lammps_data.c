/* LAMMPS data file reader, atom_style sphere (man sf-frame.5, "LAMMPS DATA
 * FILES"): what read_data takes and write_data writes.
 *
 *   title line
 *   N atoms / T atom types / xlo xhi / ylo yhi / zlo zhi / [xy xz yz]   header
 *   Atoms # sphere      id type diameter density x y z [ix iy iz]
 *   Velocities          id vx vy vz wx wy wz                         (optional)
 *   any other section (Masses, Pair Coeffs, ...) is skipped
 *
 * One frame (step 0, time 0, or TIMESTEP from a "timestep = S" note in the
 * title as write_data puts it): id, species = type - 1, radius = diameter/2,
 * position shifted to start at 0 and wrapped (an xy tilt becomes a
 * Lees–Edwards offset, as for dumps), velocity (zero without a Velocities
 * section) and angular_velocity when the section gives it. Atoms are sorted
 * by id. The density column is not used: sf's particles are density-matched
 * (rho = 1). */
#include "sf_io.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static char *strip(char *s) /* comment and blanks off */
{
    char *h = strchr(s, '#');
    if (h) *h = '\0';
    while (isspace((unsigned char)*s)) s++;
    size_t n = strlen(s);
    while (n && isspace((unsigned char)s[n - 1])) s[--n] = '\0';
    return s;
}

int sf_lammps_data_detect(const unsigned char *p, size_t n)
{
    /* after the title line, a header line "N atoms" among the first few */
    size_t pos = 0, line = 0;
    while (pos < n && line < 40) {
        const unsigned char *nl = memchr(p + pos, '\n', n - pos);
        size_t len = nl ? (size_t)(nl - (p + pos)) : n - pos;
        if (line > 0 && len < 200) {
            char buf[256];
            memcpy(buf, p + pos, len);
            buf[len] = '\0';
            char *s = strip(buf), *end;
            long long v = strtoll(s, &end, 10);
            if (end != s && v >= 0 && isspace((unsigned char)*end)) {
                while (isspace((unsigned char)*end)) end++;
                if (!strcmp(end, "atoms")) return 1;
            }
        }
        if (!nl) break;
        pos += len + 1;
        line++;
    }
    return 0;
}

struct atom { int64_t id; int32_t type; double d, x[3], v[3], w[3]; int has_v, has_w; };

static int by_id(const void *a, const void *b)
{
    const struct atom *x = a, *y = b;
    return (x->id > y->id) - (x->id < y->id);
}

static double wrap(double x, double L)
{
    double w = x - L * floor(x / L);
    if (w >= L || w < 0) w = 0;
    return w;
}

/* split in place on blanks, at most max tokens; returns the count (max + 1 if more) */
static size_t split(char *s, char **tok, size_t max)
{
    size_t n = 0;
    for (char *p = strtok(s, " \t"); p; p = strtok(NULL, " \t")) {
        if (n == max) return max + 1;
        tok[n++] = p;
    }
    return n;
}

static int num(const char *s, double *v)
{
    char *end;
    *v = strtod(s, &end);
    return end != s && !*end && isfinite(*v);
}

static int integer(const char *s, int64_t *v)
{
    char *end;
    errno = 0;
    long long x = strtoll(s, &end, 10);
    if (end == s || *end || errno) return 0;
    *v = x;
    return 1;
}

enum sf_err sf_lammps_data_read(struct sf_reader *r, struct sf_frame *f, size_t index)
{
    sf_frame_free(f);
    if (index > 0) return SF_EOF; /* a data file is one frame */
    const char *name = sf_reader_name(r);
    char *line = NULL;
    size_t cap = 0;
    long len;
    enum sf_err e = SF_OK;
    struct atom *atoms = NULL;
    int64_t n_atoms = -1;
    size_t n = 0, n_cap = 0;
    int in_atoms = 0; /* the Atoms section has started */
    double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0}, tilt[3] = {0, 0, 0};
    int have_box[3] = {0, 0, 0}, triclinic = 0, have_vel = 0, have_omega = 0;
    int64_t step = 0;
#define BAD(...) do { e = sf_err_set(SF_ERR_FORMAT, __VA_ARGS__); goto done; } while (0)
    if ((len = sf_reader_getline(r, &line, &cap)) < 0) BAD("%s: empty LAMMPS data file", name);
    {
        char *ts = strstr(line, "timestep = "), *tok = ts ? strtok(ts + 11, " ,\t") : NULL;
        if (tok && !integer(tok, &step)) step = 0;
    }
    /* header */
    enum { NONE, ATOMS, VELOCITIES, SKIP } section = NONE;
    while ((len = sf_reader_getline(r, &line, &cap)) >= 0) {
        size_t lineno = sf_reader_lines(r);
        char raw[128];
        snprintf(raw, sizeof raw, "%s", line);
        char *style = strchr(raw, '#');
        char *s = strip(line);
        if (!*s) continue;
        char *tok[16];
        if (!isdigit((unsigned char)s[0]) && s[0] != '-' && s[0] != '+' && s[0] != '.') { /* a section */
            if (section == ATOMS && n != (size_t)n_atoms)
                BAD("%s: the header says %lld atoms, the Atoms section has %zu", name, (long long)n_atoms, n);
            if (!strcmp(s, "Atoms")) {
                if (n_atoms < 0) BAD("%s:%zu: Atoms before the 'N atoms' header line", name, lineno);
                if (style && !strstr(style, "sphere"))
                    BAD("%s:%zu: Atoms section of style '%s': sf reads atom_style sphere only", name, lineno,
                        strip(style + 1));
                section = ATOMS;
                in_atoms = 1;
            } else if (!strcmp(s, "Velocities")) {
                if (!in_atoms) BAD("%s:%zu: Velocities before the Atoms section", name, lineno);
                section = VELOCITIES;
                if (n) qsort(atoms, n, sizeof *atoms, by_id);
            } else {
                section = SKIP;
            }
            continue;
        }
        size_t nt = split(s, tok, 15);
        if (section == NONE) { /* header keywords */
            int64_t v;
            if (nt == 2 && !strcmp(tok[1], "atoms") && integer(tok[0], &v) && v >= 0 && v <= 1000000000) n_atoms = v;
            else if (nt == 4 && !strcmp(tok[2] + 1, "lo") && strchr("xyz", tok[2][0]) && tok[2][0] == tok[3][0] &&
                     !strcmp(tok[3] + 1, "hi")) {
                int d = tok[2][0] - 'x';
                if (!num(tok[0], &lo[d]) || !num(tok[1], &hi[d])) BAD("%s:%zu: expected 'lo hi %clo %chi'", name, lineno, tok[2][0], tok[2][0]);
                have_box[d] = 1;
            } else if (nt == 6 && !strcmp(tok[3], "xy") && !strcmp(tok[4], "xz") && !strcmp(tok[5], "yz")) {
                for (int d = 0; d < 3; d++)
                    if (!num(tok[d], &tilt[d])) BAD("%s:%zu: expected 'xy xz yz' tilts", name, lineno);
                if (tilt[1] != 0 || tilt[2] != 0) BAD("%s:%zu: xz or yz tilt is not supported (only xy, as a Lees–Edwards offset)", name, lineno);
                triclinic = 1;
            }
            continue; /* atom types, bonds, ... are not sf's business */
        }
        if (section == SKIP) continue;
        if (section == ATOMS) {
            if (nt != 7 && nt != 10) BAD("%s:%zu: expected 'id type diameter density x y z [ix iy iz]' (atom_style sphere), got %zu values", name, lineno, nt);
            if (n == (size_t)n_atoms) BAD("%s:%zu: more atoms than the %lld of the header", name, lineno, (long long)n_atoms);
            if (n == n_cap) { /* grown as the lines come: a count the file does not hold allocates nothing */
                size_t c = n_cap ? 2 * n_cap : 1024;
                struct atom *g = realloc(atoms, c * sizeof *atoms);
                if (!g) BAD("%s: out of memory for %zu atoms", name, c);
                memset(g + n_cap, 0, (c - n_cap) * sizeof *g);
                atoms = g;
                n_cap = c;
            }
            struct atom *a = &atoms[n];
            int64_t type;
            double rho;
            if (!integer(tok[0], &a->id) || !integer(tok[1], &type) || type < 1 || type > INT32_MAX || !num(tok[2], &a->d) ||
                !num(tok[3], &rho) || !num(tok[4], &a->x[0]) || !num(tok[5], &a->x[1]) || !num(tok[6], &a->x[2]))
                BAD("%s:%zu: expected integers id type >= 1 and numbers diameter density x y z", name, lineno);
            a->type = (int32_t)type;
            n++;
        } else { /* VELOCITIES */
            if (nt != 4 && nt != 7) BAD("%s:%zu: expected 'id vx vy vz [wx wy wz]', got %zu values", name, lineno, nt);
            int64_t id;
            if (!integer(tok[0], &id)) BAD("%s:%zu: expected an atom id, got '%s'", name, lineno, tok[0]);
            struct atom key = {.id = id}, *a = n ? bsearch(&key, atoms, n, sizeof *atoms, by_id) : NULL;
            if (!a) BAD("%s:%zu: velocity of atom %lld, which the Atoms section does not have", name, lineno, (long long)id);
            for (int d = 0; d < 3; d++)
                if (!num(tok[1 + d], &a->v[d]) || (nt == 7 && !num(tok[4 + d], &a->w[d])))
                    BAD("%s:%zu: expected finite velocities", name, lineno);
            a->has_v = 1;
            a->has_w = nt == 7;
            have_vel = 1;
            have_omega |= nt == 7;
        }
    }
    if (len == -2) { e = SF_ERR_IO; goto done; }
    if (n_atoms < 0) BAD("%s: no 'N atoms' header line", name);
    for (int d = 0; d < 3; d++)
        if (!have_box[d] || !(hi[d] > lo[d])) BAD("%s: no positive %clo %chi box line", name, "xyz"[d], "xyz"[d]);
    if (n != (size_t)n_atoms) BAD("%s: the header says %lld atoms, the Atoms section has %zu", name, (long long)n_atoms, n);
    if (!have_vel && n) qsort(atoms, n, sizeof *atoms, by_id);
    for (size_t i = 1; i < n; i++)
        if (atoms[i].id == atoms[i - 1].id) BAD("%s: atom id %lld appears twice", name, (long long)atoms[i].id);
    if ((e = sf_frame_resize(f, n)) || (e = sf_frame_add_standard(f))) goto done;
    if (have_omega && (e = sf_frame_add_field(f, SF_FIELD_OMEGA, SF_DTYPE_F64, 3, "1/time", NULL))) goto done;
    f->step = step;
    f->time = 0;
    for (int d = 0; d < 3; d++) f->box[d] = hi[d] - lo[d];
    if (triclinic) {
        f->boundary = SF_BOUNDARY_LEES_EDWARDS;
        f->le_offset = wrap(tilt[0], f->box[0]);
    }
    int64_t *id = sf_frame_field(f, SF_FIELD_ID)->data;
    int32_t *sp = sf_frame_field(f, SF_FIELD_SPECIES)->data;
    double *rad = sf_frame_f64(f, SF_FIELD_RADIUS, 1), *pos = sf_frame_f64(f, SF_FIELD_POSITION, 3),
           *vel = sf_frame_f64(f, SF_FIELD_VELOCITY, 3), *om = sf_frame_f64(f, SF_FIELD_OMEGA, 3);
    for (size_t i = 0; i < n; i++) {
        const struct atom *a = &atoms[i];
        id[i] = a->id;
        sp[i] = a->type - 1;
        rad[i] = a->d / 2;
        double rel[3];
        for (int d = 0; d < 3; d++) rel[d] = a->x[d] - lo[d];
        double ny = floor(rel[1] / f->box[1]);
        if (ny != 0) rel[0] -= ny * tilt[0];
        for (int d = 0; d < 3; d++) {
            pos[3 * i + (size_t)d] = wrap(rel[d], f->box[d]);
            vel[3 * i + (size_t)d] = a->v[d];
            if (om) om[3 * i + (size_t)d] = a->w[d];
        }
    }
    e = sf_frame_meta_set(f, "sf.lammps_data", "atom_style sphere");
done:
#undef BAD
    free(line);
    free(atoms);
    if (e) sf_frame_free(f);
    return e;
}
