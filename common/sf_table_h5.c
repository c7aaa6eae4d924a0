/* Tables as HDF5 (sf_table.h): one group per table, named by the writer
 * ("profile", "prediction", "collapse"):
 *
 *   /GROUP                 attributes (in creation order): sf_table = "2",
 *                          columns = the column names in order (string
 *                          array), one string attribute per metadata key in
 *                          the order keys first appear (repeated keys joined
 *                          with newlines), undefined = how NaN is meant
 *   /GROUP/NAME            f64 [n_rows] per column, NaN = undefined,
 *                          attribute unit
 *
 * h5py: g = h5py.File(p)["profile"]; phi = g["phi"][:]; g.attrs["history"].
 * Reading takes the first root group with a 'columns' attribute (or, for files
 * written before the attribute existed, the first group, columns in name order). */
#include "sf_table.h"

#include <hdf5.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sf_io.h"

static hid_t vlen_string(void)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8);
    return t;
}

static int put_string(hid_t obj, const char *name, const char *value)
{
    hid_t t = vlen_string(), s = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(obj, name, t, s, H5P_DEFAULT, H5P_DEFAULT);
    int ok = a >= 0 && H5Awrite(a, t, &value) >= 0;
    if (a >= 0) H5Aclose(a);
    H5Sclose(s);
    H5Tclose(t);
    return ok;
}

static int put_strings(hid_t obj, const char *name, size_t n, char *const *values)
{
    hsize_t dims[1] = {n};
    hid_t t = vlen_string(), s = H5Screate_simple(1, dims, NULL);
    hid_t a = H5Acreate2(obj, name, t, s, H5P_DEFAULT, H5P_DEFAULT);
    int ok = a >= 0 && H5Awrite(a, t, values) >= 0;
    if (a >= 0) H5Aclose(a);
    H5Sclose(s);
    H5Tclose(t);
    return ok;
}

/* A string attribute (fixed or variable length, scalar or array) as malloc'd
 * strings; *n set to their count. NULL on failure. */
static char **get_strings(hid_t obj, const char *name, size_t *n)
{
    *n = 0;
    hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
    if (a < 0) return NULL;
    hid_t t = H5Aget_type(a), s = H5Aget_space(a);
    hssize_t count = H5Sget_simple_extent_npoints(s);
    char **out = NULL;
    if (H5Tget_class(t) == H5T_STRING && count > 0 && (out = calloc((size_t)count, sizeof *out))) {
        int ok = 1;
        if (H5Tis_variable_str(t) > 0) {
            char **v = calloc((size_t)count, sizeof *v);
            hid_t mt = vlen_string();
            ok = v && H5Aread(a, mt, v) >= 0;
            for (hssize_t i = 0; ok && i < count; i++) ok = (out[i] = strdup(v[i] ? v[i] : "")) != NULL;
            if (v) H5Dvlen_reclaim(mt, s, H5P_DEFAULT, v);
            free(v);
            H5Tclose(mt);
        } else {
            size_t size = H5Tget_size(t);
            char *v = calloc((size_t)count, size + 1);
            hid_t mt = H5Tcopy(t);
            ok = v && H5Aread(a, mt, v) >= 0;
            for (hssize_t i = 0; ok && i < count; i++) ok = (out[i] = strndup(v + (size_t)i * size, size)) != NULL;
            H5Tclose(mt);
            free(v);
        }
        if (ok) *n = (size_t)count;
        else {
            for (hssize_t i = 0; i < count; i++) free(out[i]);
            free(out);
            out = NULL;
        }
    }
    H5Tclose(t);
    H5Sclose(s);
    H5Aclose(a);
    return out;
}

static void free_strings(char **s, size_t n)
{
    for (size_t i = 0; s && i < n; i++) free(s[i]);
    free(s);
}

enum sf_err sf_table_write_h5(const char *path, const char *group, const struct sf_table *t)
{
    for (size_t c = 0; c < t->n_columns; c++)
        if (strchr(t->names[c], '/') || !strcmp(t->names[c], "."))
            return sf_err_set(SF_ERR_USAGE, "%s: column '%s' cannot be an HDF5 dataset name", path, t->names[c]);
    struct sf_output out; /* PATH.part, locked, renamed into place (sf_output.c) */
    enum sf_err e = sf_output_open(&out, path, SF_OUTPUT_SEEKABLE);
    if (e) return e;
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    hid_t file = H5Fcreate(out.part, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (file < 0) {
        sf_output_abort(&out);
        return sf_err_set(SF_ERR_IO, "%s: cannot create the HDF5 file", path);
    }
    hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE); /* attributes in creation order: the header's order */
    H5Pset_attr_creation_order(gcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
    hid_t g = H5Gcreate2(file, group, H5P_DEFAULT, gcpl, H5P_DEFAULT);
    H5Pclose(gcpl);
    int ok = g >= 0 && put_string(g, "sf_table", "2") && put_strings(g, "columns", t->n_columns, t->names);
    double *col = malloc((t->n_rows ? t->n_rows : 1) * sizeof *col);
    ok = ok && col;
    hsize_t dims[1] = {t->n_rows}, chunk[1] = {t->n_rows};
    /* chunked, for the Fletcher32 checksum (a table without rows has no chunk) */
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    if (dcpl < 0 || (t->n_rows && (H5Pset_chunk(dcpl, 1, chunk) < 0 || H5Pset_fletcher32(dcpl) < 0))) ok = 0;
    for (size_t c = 0; ok && c < t->n_columns; c++) {
        for (size_t r = 0; r < t->n_rows; r++) col[r] = t->data[r * t->n_columns + c];
        hid_t space = H5Screate_simple(1, dims, NULL);
        hid_t d = H5Dcreate2(g, t->names[c], H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
        ok = d >= 0 && H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, col) >= 0 &&
             put_string(d, "unit", t->units && t->units[c] ? t->units[c] : "-");
        if (d >= 0) H5Dclose(d);
        H5Sclose(space);
    }
    free(col);
    if (dcpl >= 0) H5Pclose(dcpl);
    for (size_t i = 0; ok && i < t->n_meta; i++) {
        const char *key = t->meta[i].key;
        int seen = !strcmp(key, "sf_table") || !strcmp(key, "columns") || !strcmp(key, "undefined") || !key[0];
        for (size_t j = 0; j < i && !seen; j++) seen = !strcmp(t->meta[j].key, key);
        if (seen) continue;
        size_t len = 1;
        for (size_t j = i; j < t->n_meta; j++)
            if (!strcmp(t->meta[j].key, key)) len += strlen(t->meta[j].value) + 1;
        char *v = calloc(len, 1);
        if (!v) { ok = 0; break; }
        for (size_t j = i; j < t->n_meta; j++)
            if (!strcmp(t->meta[j].key, key)) {
                if (j > i) strcat(v, "\n");
                strcat(v, t->meta[j].value);
            }
        ok = put_string(g, key, v);
        free(v);
    }
    if (ok) ok = put_string(g, "undefined", "NaN marks an undefined value ('nan' in the text table)");
    if (g >= 0) H5Gclose(g);
    if (H5Fclose(file) < 0) ok = 0;
    if (!ok) {
        sf_output_abort(&out);
        return sf_err_set(SF_ERR_IO, "%s: cannot write the HDF5 table", path);
    }
    return sf_output_commit(&out);
}

struct names { char **v; size_t n, cap; };

static herr_t add_name(hid_t loc, const char *name, const H5L_info_t *info, void *data)
{
    (void)info;
    struct names *nm = data;
    H5O_info_t oi;
    if (H5Oget_info_by_name(loc, name, &oi, H5P_DEFAULT) < 0) return 0;
    if (oi.type != H5O_TYPE_DATASET && oi.type != H5O_TYPE_GROUP) return 0;
    if (nm->n == nm->cap) {
        size_t c = nm->cap ? 2 * nm->cap : 16;
        char **v = realloc(nm->v, c * sizeof *v);
        if (!v) return -1;
        nm->v = v;
        nm->cap = c;
    }
    /* groups are listed at the root, datasets inside the table's group */
    nm->v[nm->n] = strdup(name);
    if (!nm->v[nm->n]) return -1;
    nm->n++;
    return 0;
}

struct meta_ctx { struct sf_table *t; enum sf_err e; };

static herr_t read_meta(hid_t loc, const char *name, const H5A_info_t *info, void *data)
{
    (void)info;
    struct meta_ctx *mc = data;
    if (!strcmp(name, "sf_table") || !strcmp(name, "columns") || !strcmp(name, "undefined")) return 0;
    size_t n;
    char **v = get_strings(loc, name, &n);
    if (!v || n != 1) { free_strings(v, n); return 0; } /* not a string: not ours */
    for (char *p = v[0];;) { /* one metadata line per line of the value */
        char *nl = strchr(p, '\n');
        if (nl) *nl = '\0';
        if ((mc->e = sf_table_add_meta(mc->t, name, p))) break;
        if (!nl) break;
        p = nl + 1;
    }
    free_strings(v, n);
    return mc->e ? -1 : 0;
}

enum sf_err sf_table_read_h5(const char *path, struct sf_table *t)
{
    memset(t, 0, sizeof *t);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    hid_t file = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file < 0) return sf_err_set(SF_ERR_IO, "%s: cannot open as HDF5", path);
    enum sf_err e = SF_OK;
    struct names groups = {0}, cols = {0};
    hid_t g = -1;
    double *col = NULL;
    H5Literate(file, H5_INDEX_NAME, H5_ITER_NATIVE, NULL, add_name, &groups);
    for (size_t i = 0; i < groups.n && g < 0; i++) {
        hid_t c = H5Gopen2(file, groups.v[i], H5P_DEFAULT);
        if (c >= 0 && H5Aexists(c, "columns") > 0) g = c;
        else if (c >= 0) H5Gclose(c);
    }
    if (g < 0 && groups.n && !H5Lexists(file, "particles", H5P_DEFAULT)) g = H5Gopen2(file, groups.v[0], H5P_DEFAULT);
    if (g < 0) { e = sf_err_set(SF_ERR_FORMAT, "%s: no table in this HDF5 file (a group with a 'columns' attribute)", path); goto done; }
    if (H5Aexists(g, "columns") > 0) {
        cols.v = get_strings(g, "columns", &cols.n);
        if (!cols.v) { e = sf_err_set(SF_ERR_FORMAT, "%s: unreadable 'columns' attribute", path); goto done; }
    } else {
        H5Literate(g, H5_INDEX_NAME, H5_ITER_INC, NULL, add_name, &cols);
    }
    if (!cols.n) { e = sf_err_set(SF_ERR_FORMAT, "%s: the table has no columns", path); goto done; }
    t->n_columns = cols.n;
    t->names = cols.v;
    cols.v = NULL;
    t->units = calloc(t->n_columns, sizeof *t->units);
    if (!t->units) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
    for (size_t c = 0; c < t->n_columns; c++) {
        hid_t d = H5Dopen2(g, t->names[c], H5P_DEFAULT);
        if (d < 0) { e = sf_err_set(SF_ERR_FORMAT, "%s: column '%s' has no dataset", path, t->names[c]); goto done; }
        hid_t s = H5Dget_space(d);
        hssize_t n = H5Sget_simple_extent_npoints(s);
        int rank = H5Sget_simple_extent_ndims(s);
        H5Sclose(s);
        if (rank != 1 || n < 0 || (c > 0 && (size_t)n != t->n_rows)) {
            H5Dclose(d);
            e = sf_err_set(SF_ERR_FORMAT, "%s: column '%s': expected %zu values in one dimension", path, t->names[c],
                           t->n_rows);
            goto done;
        }
        if (c == 0) {
            t->n_rows = (size_t)n;
            t->data = malloc((t->n_rows ? t->n_rows : 1) * t->n_columns * sizeof *t->data);
            col = malloc((t->n_rows ? t->n_rows : 1) * sizeof *col);
            if (!t->data || !col) { H5Dclose(d); e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
        }
        if (t->n_rows && H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, col) < 0) {
            H5Dclose(d);
            e = sf_err_set(SF_ERR_FORMAT, "%s: column '%s': cannot read as numbers", path, t->names[c]);
            goto done;
        }
        for (size_t r = 0; r < t->n_rows; r++) t->data[r * t->n_columns + c] = isfinite(col[r]) ? col[r] : NAN;
        size_t nu = 0;
        char **u = H5Aexists(d, "unit") > 0 ? get_strings(d, "unit", &nu) : NULL;
        t->units[c] = strdup(u && nu == 1 ? u[0] : "-");
        free_strings(u, nu);
        H5Dclose(d);
        if (!t->units[c]) { e = sf_err_set(SF_ERR_NOMEM, "out of memory"); goto done; }
    }
    struct meta_ctx mc = {t, SF_OK};
    hsize_t idx = 0;
    if (H5Aiterate2(g, H5_INDEX_CRT_ORDER, H5_ITER_INC, &idx, read_meta, &mc) < 0 && !mc.e) {
        idx = 0; /* a group that does not track the order: by name */
        H5Aiterate2(g, H5_INDEX_NAME, H5_ITER_INC, &idx, read_meta, &mc);
    }
    e = mc.e;
done:
    free(col);
    free_strings(groups.v, groups.n);
    free_strings(cols.v, cols.n);
    if (g >= 0) H5Gclose(g);
    H5Fclose(file);
    if (e) sf_table_free(t);
    return e;
}
