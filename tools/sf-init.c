/* sf-init: build a periodic box of bidisperse spheres at a target volume
 * fraction (radius growth + FIRE overlap relaxation, common/sf_pack.c) and
 * write it as one frame. */
#ifdef _OPENMP
#include <omp.h>
#endif
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sf_err.h"
#include "sf_flow.h"
#include "sf_frame.h"
#include "sf_io.h"
#include "sf_pack.h"
#include "sf_parse.h"
#include "sf_tool.h"

#define PHI_LIMIT 0.74

/* The flows sf-init can start: every required parameter is one of its
 * options (--shear-rate, --amplitude, --modes). */
static int has_param(const struct sf_flow_desc *d, const char *name)
{
    for (size_t p = 0; p < d->about.n_params; p++)
        if (!strcmp(d->about.params[p].name, name)) return 1;
    return 0;
}
static int takes_shear_rate(const struct sf_flow_desc *d) { return has_param(d, "shear_rate"); }
static int takes_amplitude(const struct sf_flow_desc *d) { return has_param(d, "amplitude"); }
static int takes_modes(const struct sf_flow_desc *d) { return has_param(d, "modes"); }
static int startable(const struct sf_flow_desc *d)
{
    for (size_t p = 0; p < d->about.n_params; p++) {
        const char *name = d->about.params[p].name;
        if (d->about.params[p].required && strcmp(name, "shear_rate") && strcmp(name, "amplitude") && strcmp(name, "modes"))
            return 0;
    }
    return 1;
}

static void usage(FILE *fp)
{
    char flows[256];
    fprintf(fp,
            "usage: sf-init [options] [-o FILE]\n"
            "Build a periodic box of bidisperse spheres (radii 1 and R, in units of the\n"
            "small radius a) at volume fraction PHI, relaxed to overlaps below TOL, and\n"
            "write it as one frame to stdout (sf stream) or FILE (.h5: H5MD).\n"
            "  -b, --box LX,LY,LZ       box edges [a] (default 20,50,20)\n"
            "  -p, --phi PHI            target volume fraction in (0, 0.74) (default 0.60)\n"
            "  -n, --count N            number of particles; the box is scaled (aspect kept)\n"
            "                           so that N particles give PHI (also the default PHI);\n"
            "                           with --box and no --phi the box stays and phi follows\n"
            "  -r, --ratio R            large/small radius ratio >= 1 (default 1.4)\n"
            "  -f, --large-fraction F   number fraction of large spheres (default 0.5)\n"
            "  -s, --seed S             random seed, unsigned integer (default 1)\n"
            "      --max-overlap TOL    largest pair overlap allowed [a] (default 0.01)\n"
            "      --phi-start PHI0     volume fraction of the random start (default 0.30)\n"
            "      --growth-step DPHI   volume fraction added per growth stage (default 0.01)\n"
            "      --max-steps M        relaxation iterations allowed per stage (default 100000)\n"
            "      --flow NAME          initial velocities: %s\n"
            "                           (default rest, or shear when --shear-rate is given)\n"
            "      --shear-rate G       u_x = G (y - Ly/2); Lees-Edwards boundary, offset 0\n"
            "      --amplitude K        kolmogorov: u_x = K sin(2 pi y/Ly); sin3: K sin^3; harmonics:\n"
            "                           K sum_m A_m sin(2 pi n_m y/Ly + P_m)\n"
            "      --modes N:A[:P],...  harmonics: the modes (e.g. 1:1,2:0.3; phase P in degrees)\n"
            "  -o, --output FILE        output file (default stdout; .h5: H5MD; .lammpstrj, .xyz:\n"
            "                           LAMMPS dump, extended XYZ)\n"
            "  -z, --gzip               gzip the stream\n" SF_TOOL_COMMON_HELP,
            sf_flow_names(flows, sizeof flows, startable, " or "));
}

enum {
    OPT_MAX_OVERLAP = 0x2000,
    OPT_PHI_START,
    OPT_GROWTH_STEP,
    OPT_MAX_STEPS,
    OPT_FLOW,
    OPT_SHEAR_RATE,
    OPT_AMPLITUDE,
    OPT_MODES
};

struct options {
    struct sf_pack_params pack;
    int have_phi;
    int have_box;
    long count;               /* 0: from phi */
    const char *flow_name;    /* NULL: rest or shear */
    double shear_rate;        /* [1/time] */
    int have_shear_rate;
    double amplitude;         /* [a/time] */
    int have_amplitude;
    const char *modes;        /* harmonics: "N:A[:P],..." */
    const char *output;
    int gzip;
};

static enum sf_err parse_box(const char *text, double box[3])
{
    char buf[256];
    if (strlen(text) >= sizeof buf)
        return sf_err_set(SF_ERR_USAGE, "--box: expected LX,LY,LZ, got a too long value");
    strcpy(buf, text);
    char *parts[4] = {0};
    int k = 0;
    char *p = buf;
    for (;;) {
        if (k == 4) break;
        parts[k++] = p;
        char *comma = strchr(p, ',');
        if (!comma) break;
        *comma = '\0';
        p = comma + 1;
    }
    if (k != 3) return sf_err_set(SF_ERR_USAGE, "--box: expected three edges LX,LY,LZ, got '%s'", text);
    for (int d = 0; d < 3; d++) {
        enum sf_err e = sf_parse_positive(parts[d], "--box", &box[d]);
        if (e) return e;
    }
    return SF_OK;
}

static const struct option longopts[] = {
    {"box", required_argument, 0, 'b'},
    {"phi", required_argument, 0, 'p'},
    {"count", required_argument, 0, 'n'},
    {"ratio", required_argument, 0, 'r'},
    {"large-fraction", required_argument, 0, 'f'},
    {"seed", required_argument, 0, 's'},
    {"max-overlap", required_argument, 0, OPT_MAX_OVERLAP},
    {"phi-start", required_argument, 0, OPT_PHI_START},
    {"growth-step", required_argument, 0, OPT_GROWTH_STEP},
    {"max-steps", required_argument, 0, OPT_MAX_STEPS},
    {"flow", required_argument, 0, OPT_FLOW},
    {"shear-rate", required_argument, 0, OPT_SHEAR_RATE},
    {"amplitude", required_argument, 0, OPT_AMPLITUDE},
    {"modes", required_argument, 0, OPT_MODES},
    {"output", required_argument, 0, 'o'},
    {"gzip", no_argument, 0, 'z'},
    SF_TOOL_LONG_OPTIONS,
    {0, 0, 0, 0}};

static enum sf_err option(void *opts, int opt, const char *optarg)
{
    struct options *o = opts;
    char names[256];
    double x;
    enum sf_err e = SF_OK;
    switch (opt) {
    case 'b': o->have_box = 1; return parse_box(optarg, o->pack.box);
    case 'p':
        e = sf_parse_double(optarg, -INFINITY, INFINITY, "--phi", &x);
        if (!e && !(x > 0 && x < PHI_LIMIT))
            e = sf_err_set(SF_ERR_USAGE, "--phi: expected a volume fraction in (0, %g), got '%s'", PHI_LIMIT, optarg);
        if (!e) { o->pack.phi = x; o->have_phi = 1; }
        return e;
    case 'n': return sf_parse_long(optarg, 1, 100000000, "--count", &o->count);
    case 'r': return sf_parse_double(optarg, 1, 100, "--ratio", &o->pack.ratio);
    case 'f': return sf_parse_double(optarg, 0, 1, "--large-fraction", &o->pack.large_fraction);
    case 's': return sf_parse_u64(optarg, "--seed", &o->pack.seed);
    case OPT_MAX_OVERLAP: return sf_parse_positive(optarg, "--max-overlap", &o->pack.max_overlap);
    case OPT_PHI_START:
        e = sf_parse_double(optarg, -INFINITY, INFINITY, "--phi-start", &x);
        if (!e && !(x > 0 && x < PHI_LIMIT))
            e = sf_err_set(SF_ERR_USAGE, "--phi-start: expected a volume fraction in (0, %g), got '%s'", PHI_LIMIT, optarg);
        if (!e) o->pack.phi_start = x;
        return e;
    case OPT_GROWTH_STEP: return sf_parse_double(optarg, 1e-6, 1, "--growth-step", &o->pack.growth_step);
    case OPT_MAX_STEPS: return sf_parse_long(optarg, 1, 1000000000, "--max-steps", &o->pack.max_steps);
    case OPT_FLOW: {
        const struct sf_flow_desc *d = sf_flow_find(optarg);
        if (!d || !startable(d))
            return sf_err_set(SF_ERR_USAGE, "--flow: expected %s, got '%s'",
                              sf_flow_names(names, sizeof names, startable, " or "), optarg);
        o->flow_name = optarg;
        return SF_OK;
    }
    case OPT_SHEAR_RATE:
        o->have_shear_rate = 1;
        return sf_parse_double(optarg, -INFINITY, INFINITY, "--shear-rate", &o->shear_rate);
    case OPT_AMPLITUDE:
        o->have_amplitude = 1;
        return sf_parse_double(optarg, -INFINITY, INFINITY, "--amplitude", &o->amplitude);
    case OPT_MODES: {
        struct sf_harmonic h[SF_MAX_HARMONICS];
        int nh;
        o->modes = optarg;
        return sf_parse_harmonics(optarg, "--modes", h, &nh);
    }
    case 'o': o->output = optarg; return SF_OK;
    case 'z': o->gzip = 1; return SF_OK;
    }
    return SF_OK;
}

/* the flow's options, then (when all is well) the geometry */
static void check(void *opts, int n_operands, char **operands)
{
    struct options *o = opts;
    char names[256];
    if (n_operands)
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "%s: unexpected operand (sf-init reads no input)", operands[0]));
    if (!o->flow_name) o->flow_name = o->have_shear_rate ? "shear" : "rest";
    const struct sf_flow_desc *flow = sf_flow_find(o->flow_name);
    int shear = takes_shear_rate(flow), wave = takes_amplitude(flow), harmonics = takes_modes(flow);
    if (o->have_shear_rate && !shear)
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--shear-rate: only for --flow %s, not --flow %s",
                                   sf_flow_names(names, sizeof names, takes_shear_rate, " or "), o->flow_name));
    if (shear && !o->have_shear_rate)
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--flow: %s needs --shear-rate", o->flow_name));
    if (o->have_amplitude && !wave)
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--amplitude: only for --flow %s, not --flow %s",
                                   sf_flow_names(names, sizeof names, takes_amplitude, " or "), o->flow_name));
    if (wave && !o->have_amplitude)
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--flow: %s needs --amplitude", o->flow_name));
    if (harmonics && !o->modes) sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--flow: %s needs --modes", o->flow_name));
    if (!harmonics && o->modes)
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--modes: only for --flow %s, not --flow %s",
                                   sf_flow_names(names, sizeof names, takes_modes, " or "), o->flow_name));
    if (sf_tool_problems()) return;
    /* geometry: -n scales the box (aspect kept) to give phi, the default phi
     * too; only -n with --box and no --phi keeps the box, and phi follows */
    struct sf_pack_params *p = &o->pack;
    if (o->count > 0) {
        size_t n = (size_t)o->count, n_large = sf_pack_n_large(n, p->large_fraction);
        double V = p->box[0] * p->box[1] * p->box[2];
        if (o->have_phi || !o->have_box) {
            double c = cbrt(sf_pack_phi(n, n_large, p->ratio, V) / p->phi);
            for (int d = 0; d < 3; d++) p->box[d] *= c;
            V = p->box[0] * p->box[1] * p->box[2];
        }
        p->phi = sf_pack_phi(n, n_large, p->ratio, V);
        if (!(p->phi < PHI_LIMIT)) {
            sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--count: %ld particles give volume fraction %.6g in this box, "
                                       "expected below %g", o->count, p->phi, PHI_LIMIT));
            return;
        }
    }
    for (int d = 0; d < 3; d++)
        if (!(p->box[d] >= 4 * p->ratio)) {
            sf_tool_problem(sf_err_set(SF_ERR_USAGE, "--box: edge %c = %g a is below twice the largest diameter (%g a)",
                                       "xyz"[d], p->box[d], 4 * p->ratio));
            return;
        }
}

struct progress_ctx { double start; };

static int on_progress(void *ctx, const struct sf_pack_status *s)
{
    const struct progress_ctx *pc = ctx;
    if (sf_tool_interrupted()) return 1;
    if (s->step == 0)
        sf_log_verbose("stage %d/%d: phi %.6f, largest overlap %.3g a after %ld steps so far", s->stage, s->n_stages,
                       s->phi, s->max_overlap, s->total_steps);
    (void)pc;
    if (sf_tool_progress_due())
        sf_tool_progress("stage %d/%d, phi %.4f, step %ld, largest overlap %.3g a", s->stage, s->n_stages, s->phi, s->step,
                         s->max_overlap);
    return 0;
}

static enum sf_err meta_number(struct sf_frame *f, const char *key, double v)
{
    return sf_frame_meta_setf(f, key, "%.17g", v);
}

static enum sf_err set_metadata(struct sf_frame *f, const struct options *o, const struct sf_pack_result *r)
{
    const struct sf_pack_params *p = &o->pack;
    enum sf_err e = sf_frame_meta_setf(f, "seed", "%" PRIu64, p->seed);
    if (!e) e = sf_frame_meta_set(f, "sf.init.rng", "gsl mt19937");
    if (!e) e = meta_number(f, "sf.init.phi", r->phi);
    if (!e) e = meta_number(f, "sf.init.max_overlap", r->max_overlap);
    if (!e) e = meta_number(f, "sf.init.phi_target", p->phi);
    if (!e) e = sf_frame_meta_setf(f, "sf.init.count", "%zu", f->n_particles);
    if (!e) e = sf_frame_meta_setf(f, "sf.init.n_large", "%zu", r->n_large);
    if (!e) e = meta_number(f, "sf.init.ratio", p->ratio);
    if (!e) e = meta_number(f, "sf.init.large_fraction", p->large_fraction);
    if (!e) e = meta_number(f, "sf.init.max_overlap_limit", p->max_overlap);
    if (!e) e = meta_number(f, "sf.init.phi_start", p->phi_start);
    if (!e) e = meta_number(f, "sf.init.growth_step", p->growth_step);
    if (!e) e = sf_frame_meta_setf(f, "sf.init.max_steps", "%ld", p->max_steps);
    if (!e) e = sf_frame_meta_setf(f, "sf.init.relax_steps", "%ld", r->total_steps);
    if (!e) e = sf_frame_meta_set(f, "sf.init.flow", o->flow_name);
    if (!e) e = meta_number(f, "sf.init.shear_rate", o->have_shear_rate ? o->shear_rate : 0);
    if (!e) e = meta_number(f, "sf.init.amplitude", o->have_amplitude ? o->amplitude : 0);
    if (!e && o->modes) e = sf_frame_meta_set(f, "sf.init.modes", o->modes);
    return e;
}

static void set_velocities(struct sf_frame *f, const struct options *o)
{
    const struct sf_flow_desc *d = sf_flow_find(o->flow_name); /* checked when parsed */
    double rate = takes_shear_rate(d) ? o->shear_rate : takes_amplitude(d) ? o->amplitude : 0;
    struct sf_flow flow;
    sf_flow_init(&flow, d, rate, f->box[1]);
    if (takes_modes(d)) sf_flow_set_harmonics(&flow, o->modes, "--modes"); /* checked when parsed */
    const double *x = sf_frame_f64(f, SF_FIELD_POSITION, 3);
    double *u = sf_frame_f64(f, SF_FIELD_VELOCITY, 3);
    for (size_t i = 0; i < f->n_particles; i++) {
        u[3 * i] = d->at_rest ? 0.0 : sf_flow_velocity(&flow, x[3 * i + 1]);
        u[3 * i + 1] = 0;
        u[3 * i + 2] = 0;
    }
    sf_flow_free(&flow);
    if (d->lees_edwards) {
        f->boundary = SF_BOUNDARY_LEES_EDWARDS;
        f->shear_rate = o->shear_rate;
        f->le_offset = 0;
    }
}

static int run(void *opts)
{
    const struct options *op = opts;
    const struct options o = *op;
#ifdef _OPENMP
    omp_set_num_threads(sf_tool_threads(0));
#endif
    sf_tool_catch_signals();

    struct sf_sink *sink = NULL;
    struct sf_frame f;
    sf_frame_init(&f);
    enum sf_err e = sf_sink_open(&sink, o.output, o.gzip ? SF_SINK_GZIP : 0);
    if (e) return sf_log_fail(e);

    struct progress_ctx pc = {sf_tool_now()};
    struct sf_pack_result r;
    e = sf_pack_frame(&o.pack, (size_t)o.count, &f, on_progress, &pc, &r);
    if (e == SF_ERR_INTERRUPTED) sf_err_set(e, "interrupted before the packing was complete; no frame written");
    if (!e) {
        set_velocities(&f, &o);
        e = set_metadata(&f, &o, &r);
    }
    if (!e) e = sf_frame_history_command(&f, sf_tool_argc(), sf_tool_argv());
    if (!e) e = sf_sink_write(sink, &f);
    if (e) {
        sf_sink_abort(sink);
        sf_frame_free(&f);
        return sf_log_fail(e);
    }
    e = sf_sink_close(sink);
    if (!e && !o.output) e = sf_io_close_stdout();
    if (!e) {
        size_t n_large = r.n_large;
        sf_log_info("%zu particles (%zu small, %zu large) in box %g,%g,%g: phi %.6f (target %.6g), largest overlap "
                    "%.4g a, %ld relaxation steps in %d stages, %.1f s",
                    f.n_particles, f.n_particles - n_large, n_large, f.box[0], f.box[1], f.box[2], r.phi, o.pack.phi,
                    r.max_overlap, r.total_steps, r.n_stages, sf_tool_now() - pc.start);
    }
    sf_frame_free(&f);
    return e ? sf_log_fail(e) : 0;
}

int main(int argc, char **argv)
{
    static const struct sf_tool_desc tool = {"sf-init", "b:p:n:r:f:s:o:z", longopts, usage, option, check, run, 1};
    struct options o;
    memset(&o, 0, sizeof o);
    sf_pack_defaults(&o.pack);
    return sf_tool_main(&tool, &o, argc, argv);
}
