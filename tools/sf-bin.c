/* sf-bin: frames -> coarse-grained profile table with standard errors (SPEC §4). */
#include <getopt.h>
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sf_bin.h"
#include "sf_flow.h"
#include "sf_io.h"
#include "sf_parse.h"
#include "sf_scene.h"
#include "sf_tool.h"

static void usage(FILE *fp)
{
    fprintf(fp,
            "usage: sf-bin [options] [FILE...]\n"
            "Average frames into blocks of width w along y and write a profile table:\n"
            "N, phi, velocity, stress, P, sigma_xy, gamma_dot, J, mu, mu_inv, Theta, delta_u,\n"
            "drag and sigma_xy_drag, each with a standard error. Several FILEs are\n"
            "realizations (errors between them); one FILE gets errors from batch means.\n"
            "No FILE or '-' reads stdin.\n"
            "  -w, --block-width W    block width [a] (default 1); must divide Ly\n"
"  -n, --blocks N         N blocks of width Ly/N instead of --block-width\n"
            "  -s, --skip N           drop the first N frames of every input (default 0)\n"
            "  -S, --skip-strain G    drop frames whose strain time*gamma_dot_max < G\n"
            "  -o, --output FILE      write the table to FILE instead of stdout\n"
            "      --h5 FILE          also write the profile as HDF5 datasets in FILE\n"
            "      --scene FILE       scene to use instead of the one the frames carry\n"
            "      --viscosity ETA    eta for J and Theta (default: the scene's, else 1)\n"
            "      --drag-radius R    own|small: radius in the drag sum (default: the scene's)\n"
            "      --centreline Y     where sigma_xy_drag = 0 [a] (default: first sign\n"
            "                         change of du_inf/dy)\n"
            "      --batches N        largest number of batch means (even, >= 4; default 32)\n"
            SF_TOOL_COMMON_HELP);
}

static char *slurp(const char *path)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) return NULL;
    size_t cap = 4096, len = 0;
    char *s = malloc(cap);
    size_t n;
    while (s && (n = fread(s + len, 1, cap - len - 1, fp)) > 0) {
        len += n;
        if (cap - len < 2) {
            char *t = realloc(s, cap * 2);
            if (!t) { free(s); s = NULL; break; }
            s = t;
            cap *= 2;
        }
    }
    if (s) s[len] = '\0';
    fclose(fp);
    return s;
}

/* Reference shear rate for --skip-strain: |LE rate|, else max |du_inf/dy| of the scene. */
static double strain_rate(const struct sf_frame *f, const char *scene_text)
{
    if (f->boundary == SF_BOUNDARY_LEES_EDWARDS) return fabs(f->shear_rate);
    const char *text = scene_text ? scene_text : f->scene;
    if (!text) return NAN;
    struct sf_scene sc;
    struct sf_flow fl;
    double r = NAN;
    if (sf_scene_parse(text, "scene", &sc) == SF_OK && sf_flow_from_scene(&fl, &sc, f->box[1]) == SF_OK) {
        r = sf_flow_max_gradient(&fl);
        sf_flow_free(&fl);
    }
    sf_scene_free(&sc);
    return r;
}

static void fmt_num(char *buf, size_t n, double v)
{
    if (isfinite(v)) snprintf(buf, n, "%.4g", v);
    else snprintf(buf, n, "-");
}

static int h5_string_attr(hid_t obj, const char *name, const char *value)
{
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, strlen(value) + 1);
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    int ok = a >= 0 && H5Awrite(a, type, value) >= 0;
    if (a >= 0) H5Aclose(a);
    H5Sclose(space);
    H5Tclose(type);
    return ok;
}

/* /profile/<column> (f64, NaN = undefined, attribute unit) and /profile
 * attributes for the metadata (repeated keys joined with newlines). */
static enum sf_err write_h5(const char *path, const struct sf_table *t)
{
    struct sf_output out;
    enum sf_err e = sf_output_open(&out, path, SF_OUTPUT_SEEKABLE);
    if (e) return e;
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    hid_t file = H5Fcreate(out.part, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (file < 0) { sf_output_abort(&out); return sf_err_set(SF_ERR_IO, "%s: cannot create the HDF5 file", path); }
    int ok = 1;
    hid_t g = H5Gcreate2(file, "/profile", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ok = g >= 0;
    double *col = malloc((t->n_rows ? t->n_rows : 1) * sizeof *col);
    if (!col) ok = 0;
    hsize_t dims[1] = {t->n_rows}, chunk[1] = {t->n_rows ? t->n_rows : 1};
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE); /* chunked, for the Fletcher32 checksum */
    if (dcpl < 0 || H5Pset_chunk(dcpl, 1, chunk) < 0 || H5Pset_fletcher32(dcpl) < 0) ok = 0;
    for (size_t c = 0; ok && c < t->n_columns; c++) {
        for (size_t r = 0; r < t->n_rows; r++) col[r] = t->data[r * t->n_columns + c];
        hid_t space = H5Screate_simple(1, dims, NULL);
        hid_t d = H5Dcreate2(g, t->names[c], H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
        ok = d >= 0 && H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, col) >= 0 &&
             h5_string_attr(d, "unit", t->units[c]);
        if (d >= 0) H5Dclose(d);
        H5Sclose(space);
    }
    free(col);
    if (dcpl >= 0) H5Pclose(dcpl);
    for (size_t i = 0; ok && i < t->n_meta; i++) {
        const char *key = t->meta[i].key;
        int seen = 0;
        for (size_t j = 0; j < i; j++) seen |= !strcmp(t->meta[j].key, key);
        if (seen) continue;
        size_t len = 1;
        for (size_t j = i; j < t->n_meta; j++)
            if (!strcmp(t->meta[j].key, key)) len += strlen(t->meta[j].value) + 1;
        char *v = calloc(len, 1);
        if (!v) { ok = 0; break; }
        for (size_t j = i; j < t->n_meta; j++)
            if (!strcmp(t->meta[j].key, key)) {
                if (*v) strcat(v, "\n");
                strcat(v, t->meta[j].value);
            }
        ok = h5_string_attr(g, key, v);
        free(v);
    }
    if (ok) ok = h5_string_attr(g, "undefined", "NaN marks an undefined value ('-' in the table)");
    if (g >= 0) H5Gclose(g);
    if (H5Fclose(file) < 0) ok = 0;
    if (!ok) {
        sf_output_abort(&out);
        return sf_err_set(SF_ERR_IO, "%s: cannot write the HDF5 profile", path);
    }
    return sf_output_commit(&out);
}

int main(int argc, char **argv)
{
    sf_tool_init("sf-bin", argc, argv);
    enum { O_H5 = 0x2001, O_SCENE, O_VISC, O_DRAG, O_CENTRE, O_BATCHES };
    static const struct option longopts[] = {
        {"block-width", required_argument, 0, 'w'},
        {"blocks", required_argument, 0, 'n'},
        {"skip", required_argument, 0, 's'},
        {"skip-strain", required_argument, 0, 'S'},
        {"output", required_argument, 0, 'o'},
        {"h5", required_argument, 0, O_H5},
        {"scene", required_argument, 0, O_SCENE},
        {"viscosity", required_argument, 0, O_VISC},
        {"drag-radius", required_argument, 0, O_DRAG},
        {"centreline", required_argument, 0, O_CENTRE},
        {"batches", required_argument, 0, O_BATCHES},
        SF_TOOL_LONG_OPTIONS,
        {0, 0, 0, 0}};
    struct sf_bin_config cfg;
    sf_bin_config_defaults(&cfg);
    const char *output = NULL, *h5 = NULL, *scene_path = NULL;
    long skip = 0, batches = 32;
    double skip_strain = 0;
    int bad = 0, c;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "w:n:s:S:o:" SF_TOOL_SHORT_OPTIONS, longopts, NULL)) != -1) {
        int finished;
        if (sf_tool_common_option(c, &finished)) {
            if (finished) {
                if (c == SF_OPT_HELP) usage(stdout);
                return sf_tool_exit_stdout();
            }
            continue;
        }
        enum sf_err pe = SF_OK;
        switch (c) {
        case 'w': pe = sf_parse_positive(optarg, "--block-width", &cfg.block_width); break;
        case 'n': pe = sf_parse_long(optarg, 1, SF_BIN_MAX_BLOCKS, "--blocks", &cfg.n_blocks); break;
        case 's': pe = sf_parse_long(optarg, 0, 1000000000L, "--skip", &skip); break;
        case 'S': pe = sf_parse_double(optarg, 0, HUGE_VAL, "--skip-strain", &skip_strain); break;
        case 'o': output = optarg; break;
        case O_H5: h5 = optarg; break;
        case O_SCENE: scene_path = optarg; break;
        case O_VISC: pe = sf_parse_positive(optarg, "--viscosity", &cfg.viscosity); break;
        case O_DRAG:
            if (!strcmp(optarg, "own")) cfg.drag_small = 0;
            else if (!strcmp(optarg, "small")) cfg.drag_small = 1;
            else pe = sf_err_set(SF_ERR_USAGE, "--drag-radius: expected own or small, got '%s'", optarg);
            break;
        case O_CENTRE: pe = sf_parse_double(optarg, -HUGE_VAL, HUGE_VAL, "--centreline", &cfg.centreline); break;
        case O_BATCHES:
            pe = sf_parse_long(optarg, 4, 1000000, "--batches", &batches);
            if (!pe && batches % 2) pe = sf_err_set(SF_ERR_USAGE, "--batches: expected an even number, got '%s'", optarg);
            break;
        default:
            sf_log_error("%s: unknown option or missing argument", argv[optind - 1]);
            bad = 1;
            break;
        }
        if (pe) { sf_log_fail(pe); bad = 1; }
    }
    if (bad) {
        fprintf(stderr, "Try 'sf-bin --help'.\n");
        return 2;
    }
    cfg.max_batches = (int)batches;
    char *scene_text = NULL;
    if (scene_path) {
        scene_text = slurp(scene_path);
        if (!scene_text) {
            sf_log_error("%s: cannot read the scene file", scene_path);
            return 2;
        }
        struct sf_scene sc;
        if (sf_scene_parse(scene_text, scene_path, &sc)) {
            for (size_t i = 0; i < sc.n_errors; i++) sf_log_error("%s", sc.errors[i]);
            sf_scene_free(&sc);
            free(scene_text);
            return 2;
        }
        sf_scene_free(&sc);
        cfg.scene = scene_text;
    }
    sf_tool_catch_signals();

    int n_inputs = argc - optind;
    const char *stdin_name = "-";
    const char **inputs = n_inputs ? (const char **)(argv + optind) : &stdin_name;
    if (!n_inputs) n_inputs = 1;

    struct sf_bin *bin = NULL;
    enum sf_err e = sf_bin_create(&bin, &cfg);
    if (e) { free(scene_text); return sf_log_fail(e); }
    struct sf_frame f;
    sf_frame_init(&f);
    char *history = NULL, *frame_scene = NULL;
    size_t realization = 0, total = 0;
    int interrupted = 0; /* 1 + the input being read when interrupted */
    double rate = NAN, t_start = sf_tool_now();
    for (int in = 0; in < n_inputs && !e && !interrupted; in++) {
        struct sf_source *src = NULL;
        e = sf_source_open(&src, inputs[in]);
        if (e) break;
        size_t index = 0, used = 0;
        for (;;) {
            if (sf_tool_interrupted()) { interrupted = in + 1; break; }
            e = sf_source_next(src, &f);
            if (e == SF_EOF) { e = SF_OK; break; }
            if (e == SF_ERR_INTERRUPTED) { e = SF_OK; interrupted = in + 1; break; } /* inside a read */
            if (e) break;
            char what[512];
            snprintf(what, sizeof what, "%s: frame %zu", sf_source_name(src), index);
            index++;
            if ((long)index <= skip) continue;
            if (skip_strain > 0) {
                if (!isfinite(rate)) rate = strain_rate(&f, scene_text);
                if (!isfinite(rate)) {
                    e = sf_err_set(SF_ERR_USAGE, "--skip-strain: %s: no shear rate or scene to measure strain", what);
                    break;
                }
                if (f.time * rate < skip_strain) continue;
            }
            if (!history && f.history) history = strdup(f.history);
            if (!frame_scene && f.scene) frame_scene = strdup(f.scene);
            e = sf_bin_add(bin, &f, realization, what);
            if (e) break;
            used++;
            total++;
            if (sf_tool_now() - t_start > 1 && sf_tool_progress_due()) sf_tool_progress("%zu frames", total);
        }
        if (!e && !used && !interrupted)
            sf_log_warn("%s: no frames left after --skip/--skip-strain", sf_source_name(src));
        sf_source_close(src);
        if (used) realization++;
    }
    sf_frame_free(&f);
    if (!e && !total) e = sf_err_set(SF_ERR_FORMAT, "no frames to bin (%d input%s)", n_inputs, n_inputs > 1 ? "s" : "");
    struct sf_table t;
    memset(&t, 0, sizeof t);
    if (!e) e = sf_bin_finish(bin, &t);
    char buf[64];
    if (!e) {
        snprintf(buf, sizeof buf, "%ld", skip);
        e = sf_bin_table_meta(&t, "skip", buf);
        snprintf(buf, sizeof buf, "%.17g", skip_strain);
        if (!e) e = sf_bin_table_meta(&t, "skip_strain", buf);
        if (!e && interrupted) {
            /* a table from part of the frames must say so */
            char why[600];
            snprintf(why, sizeof why, "interrupted after %zu frames, in input %d of %d (%.400s): averages over those frames only",
                     total, interrupted, n_inputs, inputs[interrupted - 1]);
            e = sf_bin_table_meta(&t, "partial", why);
            if (!e) sf_log_warn("%s", why);
        }
        for (int in = 0; !e && in < n_inputs; in++) e = sf_bin_table_meta(&t, "input", inputs[in]);
        const char *sc = scene_text ? scene_text : frame_scene;
        if (!e && sc) e = sf_bin_table_meta(&t, "scene", sc);
        if (!e && history) e = sf_bin_table_meta(&t, "history", history);
        struct sf_frame hf;
        sf_frame_init(&hf);
        if (!e) e = sf_frame_history_command(&hf, sf_tool_argc(), sf_tool_argv());
        if (!e) e = sf_bin_table_meta(&t, "history", hf.history);
        sf_frame_free(&hf);
    }
    struct sf_bin_summary sum;
    sf_bin_summary(bin, &sum);
    sf_bin_free(bin);
    free(history);
    free(frame_scene);
    free(scene_text);
    if (e) { sf_table_free(&t); return sf_log_fail(e); }

    struct sf_outfile out;
    e = sf_outfile_open(&out, output);
    if (e) { sf_table_free(&t); return sf_log_fail(e); }
    sf_table_write_magic(out.fp);
    /* a history made of several lines: one metadata line each */
    for (size_t i = 0; i < t.n_meta; i++) sf_table_write_meta(out.fp, t.meta[i].key, t.meta[i].value);
    sf_table_write_columns(out.fp, t.n_columns, (const char *const *)t.names, (const char *const *)t.units);
    for (size_t r = 0; r < t.n_rows; r++) sf_table_write_row(out.fp, t.n_columns, t.data + r * t.n_columns);
    e = sf_outfile_commit(&out);
    if (!e && h5) e = write_h5(h5, &t);
    sf_table_free(&t);
    if (e) return sf_log_fail(e);
    char pm[32], pcv[32], mb[32], cl[32];
    fmt_num(pm, sizeof pm, sum.P_mean);
    fmt_num(pcv, sizeof pcv, sum.P_cv);
    fmt_num(mb, sizeof mb, sum.momentum_rel_rms);
    fmt_num(cl, sizeof cl, sum.centreline);
    sf_log_info("steady state: P mean %s, coefficient of variation %s over %zu blocks (%zu empty); "
                "momentum balance rms(sigma_xy - sigma_xy_drag)/rms(sigma_xy) = %s (centreline y = %s)",
                pm, pcv, sum.n_blocks - sum.n_empty, sum.n_empty, mb, cl);
    if (interrupted) return 130;
    return sf_tool_exit_stdout();
}
