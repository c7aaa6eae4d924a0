/* LAMMPS text dump reader (man sf-frame.5, "LAMMPS DUMPS").
 *
 *   [ITEM: UNITS / unit style]  [ITEM: TIME / t]
 *   ITEM: TIMESTEP / step
 *   ITEM: NUMBER OF ATOMS / N
 *   ITEM: BOX BOUNDS [xy xz yz] pp pp pp / three lines "lo hi [tilt]"
 *   ITEM: ATOMS col col ... / N lines
 *
 * Columns in any order: id type radius|diameter, one coordinate set of
 * x y z | xu yu zu | xs ys zs | xsu ysu zsu, vx vy vz, omegax omegay omegaz,
 * fx fy fz, and a per-atom stress compute c_NAME[1..6] (S = -Pi, order xx yy
 * zz xy xz yz). Any other column becomes a one-component f64 field of the
 * same name. Positions are shifted so the box starts at 0 and wrapped into
 * [0, L); a triclinic box with an xy tilt becomes a Lees–Edwards box whose
 * image offset is the tilt. Atoms are sorted by id. */
#include "sf_io.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define LAMMPS_MAX_COLUMNS 4096

static double lammps_dt = 1; /* [time] per step when the dump has no TIME item */

void sf_lammps_set_timestep(double dt)
{
    lammps_dt = dt;
}

struct ctx {
    struct sf_reader *r;
    size_t index;
    char *line;
    size_t cap;
    long len;
};

/* The input ends inside frame c->index (a writer killed inside it): the
 * frame is skipped with a warning and the input reads as ended. */
static enum sf_err torn(struct ctx *c, const char *what)
{
    if (sf_reader_failed(c->r)) return sf_reader_failed(c->r);
    sf_log_warn("%s: frame %zu is incomplete (%s: the writer stopped inside it): ignored, %zu complete frame%s read",
                sf_reader_name(c->r), c->index, what, c->index, c->index == 1 ? "" : "s");
    return SF_EOF;
}

__attribute__((format(printf, 2, 3))) static enum sf_err bad(struct ctx *c, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    /* a line without its newline is the last of the input, cut short */
    if (sf_reader_unterminated(c->r)) return torn(c, "its last line is cut short");
    return sf_err_set(SF_ERR_FORMAT, "%s: frame %zu: line %zu: %s", sf_reader_name(c->r), c->index,
                      sf_reader_lines(c->r), msg);
}

/* Next line; SF_EOF at end of input. */
static enum sf_err next_line(struct ctx *c)
{
    c->len = sf_reader_getline(c->r, &c->line, &c->cap);
    if (c->len == -2) return SF_ERR_IO;
    if (c->len == -1) return SF_EOF;
    return SF_OK;
}

static enum sf_err need_line(struct ctx *c, const char *what)
{
    enum sf_err e = next_line(c);
    if (e == SF_EOF) {
        char msg[160];
        snprintf(msg, sizeof msg, "the input ends at line %zu, before %s", sf_reader_lines(c->r) + 1, what);
        return torn(c, msg);
    }
    if (e == SF_ERR_IO && sf_reader_failed(c->r)) return sf_reader_failed(c->r);
    return e;
}

static char *trim(char *s)
{
    while (isspace((unsigned char)*s)) s++;
    size_t n = strlen(s);
    while (n && isspace((unsigned char)s[n - 1])) s[--n] = '\0';
    return s;
}

/* "ITEM: WORDS" -> WORDS (trimmed), or NULL. */
static char *item(char *line)
{
    line = trim(line);
    if (strncmp(line, "ITEM:", 5)) return NULL;
    return trim(line + 5);
}

static int parse_i64(const char *s, int64_t *out)
{
    char *end;
    errno = 0;
    long long v = strtoll(s, &end, 10);
    if (end == s || errno) return 0;
    while (isspace((unsigned char)*end)) end++;
    if (*end) return 0;
    *out = v;
    return 1;
}

static int parse_f64(const char *s, double *out)
{
    char *end;
    double v = strtod(s, &end);
    if (end == s || !isfinite(v)) return 0;
    while (isspace((unsigned char)*end)) end++;
    if (*end) return 0;
    *out = v;
    return 1;
}

/* Split in place on blanks; returns count (at most max). */
static size_t split(char *s, char **tok, size_t max)
{
    size_t n = 0;
    for (char *p = strtok(s, " \t"); p; p = strtok(NULL, " \t")) {
        if (n == max) return max + 1;
        tok[n++] = p;
    }
    return n;
}

/* What each ATOMS column is used for. */
enum role { R_OTHER, R_ID, R_TYPE, R_RADIUS, R_DIAMETER, R_POS, R_VEL, R_OMEGA, R_FORCE, R_STRESS };
enum coords { C_NONE, C_WRAPPED, C_UNWRAPPED, C_SCALED, C_SCALED_UNWRAPPED };

struct column { char name[SF_NAME_MAX]; enum role role; int comp; };

static int xyz(const char *name, const char *prefix, const char *suffix)
{
    size_t p = strlen(prefix);
    if (strncmp(name, prefix, p) || !name[p] || strchr("xyz", name[p]) == NULL) return -1;
    if (strcmp(name + p + 1, suffix)) return -1;
    return name[p] - 'x';
}

/* c_NAME[k] -> k and NAME (length), else 0. */
static int compute_index(const char *name, size_t *stem)
{
    if (strncmp(name, "c_", 2)) return 0;
    const char *br = strchr(name, '[');
    if (!br || br == name + 2) return 0;
    char *end;
    long k = strtol(br + 1, &end, 10);
    if (end == br + 1 || strcmp(end, "]") || k < 1 || k > 1000000) return 0;
    *stem = (size_t)(br - name);
    return (int)k;
}

static enum sf_err classify(struct ctx *c, char **tok, size_t n, struct column *col, enum coords *coords)
{
    static const char *const pos_suffix[] = {"", "", "u", "s", "su"};
    /* the coordinate set: the first kind with all three columns */
    *coords = C_NONE;
    for (int k = C_WRAPPED; k <= C_SCALED_UNWRAPPED && *coords == C_NONE; k++) {
        int seen = 0;
        for (size_t i = 0; i < n; i++) {
            int d = xyz(tok[i], "", pos_suffix[k]);
            if (d >= 0 && strlen(tok[i]) == 1 + strlen(pos_suffix[k])) seen |= 1 << d;
        }
        if (seen == 7) *coords = (enum coords)k;
    }
    if (*coords == C_NONE) return bad(c, "ATOMS lacks coordinates (x y z, xu yu zu, xs ys zs or xsu ysu zsu)");
    /* the stress compute: c_NAME[1..6], preferring a name containing "stress" */
    size_t best_stem = 0;
    const char *best = NULL;
    for (size_t i = 0; i < n; i++) {
        size_t stem;
        if (compute_index(tok[i], &stem) != 1) continue;
        int have = 0, extra = 0;
        for (size_t j = 0; j < n; j++) {
            size_t s2;
            int k = compute_index(tok[j], &s2);
            if (!k || s2 != stem || strncmp(tok[j], tok[i], stem)) continue;
            if (k <= 6) have |= 1 << (k - 1);
            else extra = 1;
        }
        if (have != 63 || extra) continue;
        int named = 0;
        for (size_t q = 2; q + 6 <= stem; q++)
            if (!strncmp(tok[i] + q, "stress", 6)) named = 1;
        if (!best || named) {
            int best_named = 0;
            for (size_t q = 2; best && q + 6 <= best_stem; q++)
                if (!strncmp(best + q, "stress", 6)) best_named = 1;
            if (!best || (named && !best_named)) { best = tok[i]; best_stem = stem; }
        }
    }
    for (size_t i = 0; i < n; i++) {
        const char *t = tok[i];
        struct column *cl = &col[i];
        if (strlen(t) >= SF_NAME_MAX) return bad(c, "ATOMS column name '%.80s' too long", t);
        snprintf(cl->name, sizeof cl->name, "%s", t);
        cl->role = R_OTHER;
        cl->comp = 0;
        int d;
        size_t stem;
        int k = compute_index(t, &stem);
        if (!strcmp(t, "id")) cl->role = R_ID;
        else if (!strcmp(t, "type")) cl->role = R_TYPE;
        else if (!strcmp(t, "radius")) cl->role = R_RADIUS;
        else if (!strcmp(t, "diameter")) cl->role = R_DIAMETER;
        else if ((d = xyz(t, "", pos_suffix[*coords])) >= 0 && strlen(t) == 1 + strlen(pos_suffix[*coords])) { cl->role = R_POS; cl->comp = d; }
        else if ((d = xyz(t, "v", "")) >= 0) { cl->role = R_VEL; cl->comp = d; }
        else if ((d = xyz(t, "omega", "")) >= 0) { cl->role = R_OMEGA; cl->comp = d; }
        else if ((d = xyz(t, "f", "")) >= 0) { cl->role = R_FORCE; cl->comp = d; }
        else if (best && k && stem == best_stem && !strncmp(t, best, stem)) { cl->role = R_STRESS; cl->comp = k - 1; }
        for (size_t j = 0; j < i; j++)
            if (!strcmp(col[j].name, t)) return bad(c, "ATOMS column '%s' appears twice", t);
    }
    return SF_OK;
}

/* Which roles are complete (all components present). */
static int complete(const struct column *col, size_t n, enum role role, int ncomp)
{
    int mask = 0;
    for (size_t i = 0; i < n; i++)
        if (col[i].role == role) mask |= 1 << col[i].comp;
    return mask == (1 << ncomp) - 1;
}

struct atom_sort { int64_t id; size_t row; };

static int by_id(const void *a, const void *b)
{
    const struct atom_sort *x = a, *y = b;
    if (x->id != y->id) return x->id < y->id ? -1 : 1;
    return x->row < y->row ? -1 : x->row > y->row;
}

static double wrap(double x, double L)
{
    double w = x - L * floor(x / L);
    if (w >= L || w < 0) w = 0; /* rounding at the edge */
    return w;
}

enum sf_err sf_lammps_read(struct sf_reader *r, struct sf_frame *f, size_t index)
{
    struct ctx c = {r, index, NULL, 0, 0};
    enum sf_err e;
    double *rows = NULL;       /* n_atoms x n_cols values */
    int64_t *ids = NULL;
    struct column *col = NULL;
    struct atom_sort *order = NULL;
    char **tok = NULL;
    sf_frame_free(f);
    /* the frame starts at the first non-blank line */
    do {
        e = next_line(&c);
        if (e) goto done;
    } while (!trim(c.line)[0]);
    int have_time = 0;
    double time = 0;
    char *it;
    for (;;) {
        it = item(c.line);
        if (!it) { e = bad(&c, "expected 'ITEM: TIMESTEP', got '%.60s'", trim(c.line)); goto done; }
        if (!strcmp(it, "TIMESTEP")) break;
        if (!strcmp(it, "UNITS")) {
            if ((e = need_line(&c, "the unit style"))) goto done;
            if ((e = sf_frame_meta_set(f, "sf.lammps_units", trim(c.line)))) goto done;
        } else if (!strcmp(it, "TIME")) {
            if ((e = need_line(&c, "the time"))) goto done;
            if (!parse_f64(c.line, &time)) { e = bad(&c, "expected a finite time, got '%.60s'", trim(c.line)); goto done; }
            have_time = 1;
        } else {
            e = bad(&c, "expected 'ITEM: TIMESTEP', got 'ITEM: %.60s'", it);
            goto done;
        }
        if ((e = need_line(&c, "ITEM: TIMESTEP"))) goto done;
    }
    if ((e = need_line(&c, "the timestep"))) goto done;
    if (!parse_i64(c.line, &f->step)) { e = bad(&c, "expected an integer timestep, got '%.60s'", trim(c.line)); goto done; }
    if (have_time) {
        f->time = time;
    } else {
        f->time = (double)f->step * lammps_dt;
        if ((e = sf_frame_meta_setf(f, "sf.lammps_dt", "%.17g", lammps_dt))) goto done;
    }
    if ((e = need_line(&c, "ITEM: NUMBER OF ATOMS"))) goto done;
    it = item(c.line);
    if (!it || strcmp(it, "NUMBER OF ATOMS")) { e = bad(&c, "expected 'ITEM: NUMBER OF ATOMS'"); goto done; }
    if ((e = need_line(&c, "the number of atoms"))) goto done;
    int64_t n_atoms;
    if (!parse_i64(c.line, &n_atoms) || n_atoms < 0 || n_atoms > 1000000000)
        { e = bad(&c, "expected a number of atoms in [0, 1e9], got '%.60s'", trim(c.line)); goto done; }
    if ((e = need_line(&c, "ITEM: BOX BOUNDS"))) goto done;
    it = item(c.line);
    if (!it || strncmp(it, "BOX BOUNDS", 10) || (it[10] && it[10] != ' ' && it[10] != '\t'))
        { e = bad(&c, "expected 'ITEM: BOX BOUNDS'"); goto done; }
    int triclinic = 0, periodic = 1;
    {
        char *flags[8];
        size_t nf = split(it + 10, flags, 7);
        size_t first = 0;
        if (nf >= 3 && !strcmp(flags[0], "xy") && !strcmp(flags[1], "xz") && !strcmp(flags[2], "yz")) { triclinic = 1; first = 3; }
        if (nf > first + 3 || (nf != first && nf != first + 3)) { e = bad(&c, "unsupported BOX BOUNDS (expected [xy xz yz] and three boundary flags)"); goto done; }
        for (size_t i = first; i < nf; i++) {
            const char *b = flags[i];
            if (strlen(b) != 2 || !strchr("pfsm", b[0]) || !strchr("pfsm", b[1])) { e = bad(&c, "bad boundary flag '%.20s'", b); goto done; }
            if (strcmp(b, "pp")) periodic = 0;
        }
    }
    double lo[3], hi[3], tilt[3] = {0, 0, 0};
    for (int d = 0; d < 3; d++) {
        if ((e = need_line(&c, "a box bounds line"))) goto done;
        char *t[4];
        size_t nt = split(c.line, t, 3);
        if (nt != (size_t)(triclinic ? 3 : 2) || !parse_f64(t[0], &lo[d]) || !parse_f64(t[1], &hi[d]) ||
            (triclinic && !parse_f64(t[2], &tilt[d])))
            { e = bad(&c, "expected '%s'", triclinic ? "lo hi tilt" : "lo hi"); goto done; }
    }
    if (triclinic) { /* bounding box -> box: LAMMPS dump convention */
        double xy = tilt[0], xz = tilt[1], yz = tilt[2];
        lo[0] -= fmin(fmin(0, xy), fmin(xz, xy + xz));
        hi[0] -= fmax(fmax(0, xy), fmax(xz, xy + xz));
        lo[1] -= fmin(0, yz);
        hi[1] -= fmax(0, yz);
        if (xz != 0 || yz != 0) { e = bad(&c, "xz or yz tilt is not supported (only xy, as a Lees–Edwards offset)"); goto done; }
    }
    for (int d = 0; d < 3; d++) {
        f->box[d] = hi[d] - lo[d];
        if (!(f->box[d] > 0) || !isfinite(f->box[d])) { e = bad(&c, "box edge %d is not positive", d); goto done; }
    }
    if (!periodic && index == 0)
        sf_log_warn("%s: frame 0: the box is not periodic in every direction; sf treats it as periodic", sf_reader_name(r));
    if (triclinic) {
        f->boundary = SF_BOUNDARY_LEES_EDWARDS;
        f->le_offset = wrap(tilt[0], f->box[0]);
    }
    if ((e = need_line(&c, "ITEM: ATOMS"))) goto done;
    it = item(c.line);
    if (!it || strncmp(it, "ATOMS", 5) || (it[5] && it[5] != ' ' && it[5] != '\t')) { e = bad(&c, "expected 'ITEM: ATOMS'"); goto done; }
    tok = malloc((LAMMPS_MAX_COLUMNS + 1) * sizeof *tok);
    if (!tok) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
    size_t n_cols = split(it + 5, tok, LAMMPS_MAX_COLUMNS);
    if (n_cols == 0 || n_cols > LAMMPS_MAX_COLUMNS) { e = bad(&c, "ATOMS names no columns (or too many)"); goto done; }
    col = calloc(n_cols, sizeof *col);
    if (!col) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
    enum coords coords;
    if ((e = classify(&c, tok, n_cols, col, &coords))) goto done;
    int has_vel = complete(col, n_cols, R_VEL, 3), has_omega = complete(col, n_cols, R_OMEGA, 3),
        has_force = complete(col, n_cols, R_FORCE, 3);
    for (size_t i = 0; i < n_cols; i++) /* incomplete vectors pass through as columns */
        if ((col[i].role == R_VEL && !has_vel) || (col[i].role == R_OMEGA && !has_omega) || (col[i].role == R_FORCE && !has_force))
            col[i].role = R_OTHER;
    int has_id = 0, has_type = 0, has_radius = 0;
    for (size_t i = 0; i < n_cols; i++) {
        has_id |= col[i].role == R_ID;
        has_type |= col[i].role == R_TYPE;
        has_radius |= col[i].role == R_RADIUS || col[i].role == R_DIAMETER;
    }
    /* the atom lines, grown as they come (a bad count cannot make us allocate) */
    size_t n = 0, cap_rows = 0;
    for (int64_t a = 0; a < n_atoms; a++) {
        if ((e = need_line(&c, "an atom line"))) goto done;
        if (n == cap_rows) {
            size_t nc = cap_rows ? 2 * cap_rows : 64;
            double *g = realloc(rows, nc * n_cols * sizeof *g);
            int64_t *gi = g ? realloc(ids, nc * sizeof *gi) : NULL;
            if (g) rows = g;
            if (!g || !gi) { e = sf_err_set(SF_ERR_NOMEM, "out of memory reading %s", sf_reader_name(r)); goto done; }
            ids = gi;
            cap_rows = nc;
        }
        size_t nt = split(c.line, tok, n_cols);
        if (nt != n_cols) { e = bad(&c, "expected %zu columns, got %s%zu", n_cols, nt > n_cols ? "more than " : "", nt > n_cols ? n_cols : nt); goto done; }
        double *row = rows + n * n_cols;
        ids[n] = (int64_t)n + 1;
        for (size_t i = 0; i < n_cols; i++) {
            if (col[i].role == R_ID || col[i].role == R_TYPE) {
                int64_t v;
                if (!parse_i64(tok[i], &v)) { e = bad(&c, "column '%s': expected an integer, got '%.40s'", col[i].name, tok[i]); goto done; }
                if (col[i].role == R_ID) ids[n] = v;
                else if (v < 1 || v > INT32_MAX) { e = bad(&c, "column 'type': expected a type >= 1, got '%.40s'", tok[i]); goto done; }
                row[i] = (double)v;
            } else if (!parse_f64(tok[i], &row[i])) {
                e = bad(&c, "column '%s': expected a finite number, got '%.40s'", col[i].name, tok[i]);
                goto done;
            }
        }
        n++;
    }
    /* sorted by id (stable) */
    order = malloc((n ? n : 1) * sizeof *order);
    if (!order) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
    for (size_t i = 0; i < n; i++) order[i] = (struct atom_sort){ids[i], i};
    if (has_id) qsort(order, n, sizeof *order, by_id);
    if ((e = sf_frame_resize(f, n))) goto done;
    if ((e = sf_frame_add_field(f, SF_FIELD_ID, SF_DTYPE_I64, 1, "", NULL))) goto done;
    if ((e = sf_frame_add_field(f, SF_FIELD_SPECIES, SF_DTYPE_I32, 1, "", NULL))) goto done;
    if (has_radius && (e = sf_frame_add_field(f, SF_FIELD_RADIUS, SF_DTYPE_F64, 1, "a", NULL))) goto done;
    if ((e = sf_frame_add_field(f, SF_FIELD_POSITION, SF_DTYPE_F64, 3, "a", NULL))) goto done;
    if (has_vel && (e = sf_frame_add_field(f, SF_FIELD_VELOCITY, SF_DTYPE_F64, 3, "a/time", NULL))) goto done;
    if (has_omega && (e = sf_frame_add_field(f, SF_FIELD_OMEGA, SF_DTYPE_F64, 3, "1/time", NULL))) goto done;
    if (has_force && (e = sf_frame_add_field(f, "force", SF_DTYPE_F64, 3, "", NULL))) goto done;
    int has_stress = 0;
    for (size_t i = 0; i < n_cols; i++) has_stress |= col[i].role == R_STRESS;
    if (has_stress && (e = sf_frame_add_field(f, SF_FIELD_STRESS, SF_DTYPE_F64, 9, "eta*a^3/time", NULL))) goto done;
    for (size_t i = 0; i < n_cols; i++)
        if (col[i].role == R_OTHER) {
            if (sf_frame_field(f, col[i].name)) { e = bad(&c, "column '%s' clashes with an sf field", col[i].name); goto done; }
            if ((e = sf_frame_add_field(f, col[i].name, SF_DTYPE_F64, 1, "", NULL))) goto done;
        }
    int64_t *id = sf_frame_field(f, SF_FIELD_ID)->data;
    int32_t *species = sf_frame_field(f, SF_FIELD_SPECIES)->data;
    double *radius = sf_frame_f64(f, SF_FIELD_RADIUS, 1), *pos = sf_frame_f64(f, SF_FIELD_POSITION, 3),
           *vel = sf_frame_f64(f, SF_FIELD_VELOCITY, 3), *omega = sf_frame_f64(f, SF_FIELD_OMEGA, 3),
           *force = sf_frame_f64(f, "force", 3), *stress = sf_frame_f64(f, SF_FIELD_STRESS, 9);
    static const int sym[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}}; /* LAMMPS order */
    for (size_t k = 0; k < n; k++) {
        const double *row = rows + order[k].row * n_cols;
        double x[3] = {0, 0, 0};
        id[k] = order[k].id;
        species[k] = 0;
        for (size_t i = 0; i < n_cols; i++) {
            double v = row[i];
            int d = col[i].comp;
            switch (col[i].role) {
            case R_TYPE: species[k] = (int32_t)(v - 1); break;
            case R_RADIUS: radius[k] = v; break;
            case R_DIAMETER: radius[k] = v / 2; break;
            case R_POS: x[d] = v; break;
            case R_VEL: vel[3 * k + (size_t)d] = v; break;
            case R_OMEGA: omega[3 * k + (size_t)d] = v; break;
            case R_FORCE: force[3 * k + (size_t)d] = v; break;
            case R_STRESS: /* Pi = -S, symmetric */
                stress[9 * k + (size_t)(3 * sym[d][0] + sym[d][1])] = -v;
                stress[9 * k + (size_t)(3 * sym[d][1] + sym[d][0])] = -v;
                break;
            case R_OTHER: sf_frame_f64(f, col[i].name, 1)[k] = v; break;
            case R_ID: break;
            }
        }
        double rel[3];
        if (coords == C_SCALED || coords == C_SCALED_UNWRAPPED) { /* fractions of the (tilted) box vectors */
            rel[0] = x[0] * f->box[0] + x[1] * tilt[0];
            rel[1] = x[1] * f->box[1];
            rel[2] = x[2] * f->box[2];
        } else {
            for (int d = 0; d < 3; d++) rel[d] = x[d] - lo[d];
        }
        /* across y the image is shifted by the tilt in x (Lees–Edwards) */
        double ny = floor(rel[1] / f->box[1]);
        if (ny != 0) rel[0] -= ny * tilt[0];
        for (int d = 0; d < 3; d++)
            if (!isfinite(rel[d])) {
                e = sf_err_set(SF_ERR_FORMAT, "%s: frame %zu: atom id %lld: its coordinates give a non-finite position",
                               sf_reader_name(r), index, (long long)order[k].id);
                goto done;
            }
        for (int d = 0; d < 3; d++) pos[3 * k + (size_t)d] = wrap(rel[d], f->box[d]);
    }
done:
    free(c.line);
    free(rows);
    free(ids);
    free(col);
    free(order);
    free(tok);
    if (e) sf_frame_free(f);
    return e;
}
