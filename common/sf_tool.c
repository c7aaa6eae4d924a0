#include "sf_tool.h"

#include "sf_io.h"
#include <gsl/gsl_version.h>
#include <hdf5.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <unistd.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <time.h>
#include <zlib.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#ifndef SF_VERSION
#define SF_VERSION "0.0.0"
#endif

static int saved_argc;
static char **saved_argv;
static volatile sig_atomic_t interrupted;
static double last_progress = -1e30;
static int progress_mode = -1;     /* -1 unknown, 0 off, 1 terminal, 2 log */
static double progress_every = 1;  /* [s] */
static int progress_pending;       /* a terminal line without its newline */

static void progress_clear(void)
{
    if (progress_pending) {
        fputs("\r\033[K", stderr);
        progress_pending = 0;
    }
}

static void progress_end(void)
{
    if (progress_pending) {
        fputc('\n', stderr);
        progress_pending = 0;
    }
}

static void progress_setup(void)
{
    if (progress_mode >= 0) return;
    const char *env = getenv("SF_PROGRESS");
    double every = 60;
    if (env && *env) {
        char *end;
        double v = strtod(env, &end);
        if (end != env && !*end && v >= 0 && isfinite(v)) every = v;
    }
    const char *tty = getenv("SF_PROGRESS_TERMINAL"); /* 0: log lines even on a terminal (several tools share it) */
    if (isatty(2) && !(tty && !strcmp(tty, "0"))) { /* presentation only: redrawing needs a terminal */
        progress_mode = 1;
        progress_every = env && *env && every < 1 ? every : 1;
        if (!(progress_every > 0)) progress_mode = 0;
    }
    else if (every > 0) { progress_mode = 2; progress_every = every; }
    else progress_mode = 0;
    if (progress_mode == 1) atexit(progress_end);
}

void sf_tool_progress_upstream(const char *input)
{
    struct stat st;
    if ((!input || !strcmp(input, "-")) && fstat(0, &st) == 0 && S_ISFIFO(st.st_mode)) progress_mode = 0;
}

const char *sf_tool_eta(double s, char buf[32])
{
    if (!isfinite(s) || s < 0) snprintf(buf, 32, "ETA ?");
    else if (s < 100) snprintf(buf, 32, "ETA %.0f s", s);
    else if (s < 6000) snprintf(buf, 32, "ETA %.0f min", s / 60);
    else snprintf(buf, 32, "ETA %.0f h %.0f min", floor(s / 3600), fmod(s, 3600) / 60);
    return buf;
}

void sf_tool_init(const char *program, int argc, char **argv)
{
    /* files are closed by the tool, or left as they are after a failure: an
     * HDF5 close at exit of a file whose writes failed crashes (HDF5 1.10) */
    H5dont_atexit();
    sf_log_init(program);
    sf_log_set_hook(progress_clear);
    saved_argc = argc;
    saved_argv = argv;
}

/* How busy the other cores are, without the 1-minute load average: that
 * average carries the last minute, so a tool started right after another
 * sf run saw its predecessor's load and took one thread on an idle machine.
 * At start: the fewest runnable tasks besides this one (procs_running in
 * /proc/stat, which counts the reader) over a few samples 5 ms apart, so a
 * task that only woke up for a moment is not counted while a CPU-bound one,
 * always runnable, is. */
static int procs_running(void)
{
    FILE *f = fopen("/proc/stat", "r");
    if (!f) return -1;
    char line[256];
    int n = -1;
    while (fgets(line, sizeof line, f))
        if (sscanf(line, "procs_running %d", &n) == 1) break;
    fclose(f);
    return n;
}

/* cores that are idle besides this process's (at least 1, at most n), with
 * `others` the number of cores other processes keep busy */
static int idle_of(int n, double others)
{
    int idle = n - (int)floor((others > 0 ? others : 0) + 0.5);
    return idle < 1 ? 1 : idle < n ? idle : n;
}

static int idle_cores_now(int n)
{
    if (n < 2) return n;
    int fewest = -1;
    for (int i = 0; i < 4; i++) {
        int r = procs_running();
        if (r < 0) break;
        if (fewest < 0 || r < fewest) fewest = r;
        if (fewest <= 1) break;
        nanosleep(&(struct timespec){0, 5000000}, NULL);
    }
    if (fewest >= 1) return idle_of(n, fewest - 1);
    double load[1]; /* no /proc: the load average */
    return getloadavg(load, 1) == 1 ? idle_of(n, load[0]) : n;
}

/* During a run: over the window since the last call, the CPU time all
 * processes used (/proc/stat's cpu line) minus this process's own
 * (/proc/self/stat, all its threads), per wall-clock tick: the cores the
 * others keep busy, measured, whatever this process's threads did. */
struct cpu_window {
    double busy, own, wall; /* clock ticks */
    int ok;
};

static int cpu_sample(struct cpu_window *w)
{
    FILE *f = fopen("/proc/stat", "r");
    if (!f) return 0;
    unsigned long long v[8] = {0};
    int k = fscanf(f, "cpu %llu %llu %llu %llu %llu %llu %llu %llu", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6], &v[7]);
    fclose(f);
    if (k < 4) return 0;
    f = fopen("/proc/self/stat", "r");
    if (!f) return 0;
    char buf[1024];
    size_t len = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[len] = '\0';
    const char *p = strrchr(buf, ')'); /* the command name may hold spaces */
    unsigned long long ut = 0, st = 0;
    if (!p || sscanf(p + 1, " %*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %llu %llu", &ut, &st) != 2) return 0;
    /* user nice system idle iowait irq softirq steal: busy leaves out idle and iowait */
    w->busy = (double)(v[0] + v[1] + v[2] + v[5] + v[6] + v[7]);
    w->own = (double)(ut + st);
    w->wall = sf_tool_now() * (double)sysconf(_SC_CLK_TCK);
    w->ok = 1;
    return 1;
}

void sf_tool_openmp_passive(char **argv)
{
#if defined(_OPENMP) && defined(__linux__)
    if (getenv("OMP_WAIT_POLICY") || getenv("SF_OMP_REEXEC")) return;
    if (setenv("OMP_WAIT_POLICY", "passive", 1) || setenv("SF_OMP_REEXEC", "1", 1)) return;
    /* cores left idle: a bounded spin before sleeping (libgomp's GOMP_SPINCOUNT,
     * honoured with the passive policy too), so that the many short parallel
     * regions of a step do not each wait for a futex wake-up; with busy cores
     * none (a spinning thread then takes the core its partner needs) */
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    if (!getenv("GOMP_SPINCOUNT") && cores > 1 && idle_cores_now((int)cores) > 1)
        setenv("GOMP_SPINCOUNT", SF_TOOL_SPINCOUNT, 1);
    execv("/proc/self/exe", argv);
    /* exec failed: go on with the policy libgomp already read */
    unsetenv("OMP_WAIT_POLICY");
#else
    (void)argv;
#endif
}

static int threads_follow_load; /* neither -j nor OMP_NUM_THREADS: the count follows the load */

int sf_tool_threads(long requested)
{
#ifdef _OPENMP
    if (requested > 0) return requested > 4096 ? 4096 : (int)requested;
    if (getenv("OMP_NUM_THREADS")) return omp_get_max_threads();
    threads_follow_load = 1;
    return idle_cores_now(omp_get_num_procs());
#else
    (void)requested;
    return 1;
#endif
}

int sf_tool_threads_recheck(int current)
{
#ifdef _OPENMP
    static double last = -1;
    static struct cpu_window prev;
    if (!threads_follow_load) return current;
    double now = sf_tool_now();
    if (last < 0) {
        last = now;
        cpu_sample(&prev);
    }
    if (now - last < SF_TOOL_RECHECK) return current;
    last = now;
    struct cpu_window w = {0};
    int n;
    if (prev.ok && cpu_sample(&w) && w.wall > prev.wall) {
        double others = ((w.busy - prev.busy) - (w.own - prev.own)) / (w.wall - prev.wall);
        n = idle_of(omp_get_num_procs(), others);
    } else {
        n = idle_cores_now(omp_get_num_procs());
    }
    prev = w;
    if (n != current) omp_set_num_threads(n);
    return n;
#else
    return current;
#endif
}

int sf_tool_argc(void) { return saved_argc; }
char **sf_tool_argv(void) { return saved_argv; }

void sf_tool_version(void)
{
    unsigned maj, min, rel;
    H5get_libversion(&maj, &min, &rel);
    printf("%s (sf) %s\nGSL %s, HDF5 %u.%u.%u, zlib %s\n", sf_log_program(), SF_VERSION, GSL_VERSION, maj, min, rel,
           zlibVersion());
}

int sf_tool_common_option(int opt, int *finished)
{
    *finished = 0;
    switch (opt) {
    case SF_OPT_HELP: *finished = 1; return 1;
    case SF_OPT_VERSION: sf_tool_version(); *finished = 1; return 1;
    case SF_OPT_QUIET: sf_log_set_level(SF_LOG_QUIET); return 1;
    case SF_OPT_VERBOSE:
        sf_log_set_level(sf_log_get_level() < SF_LOG_VERBOSE ? SF_LOG_VERBOSE : SF_LOG_DEBUG);
        return 1;
    }
    return 0;
}

/* optimal string alignment distance (Levenshtein with adjacent transpositions) */
static size_t edit_distance(const char *a, const char *b)
{
    size_t n = strlen(a), m = strlen(b);
    if (n > 63 || m > 63) return 64;
    size_t d[64][64];
    for (size_t i = 0; i <= n; i++) d[i][0] = i;
    for (size_t j = 0; j <= m; j++) d[0][j] = j;
    for (size_t i = 1; i <= n; i++)
        for (size_t j = 1; j <= m; j++) {
            size_t cost = a[i - 1] != b[j - 1], v = d[i - 1][j - 1] + cost;
            if (d[i - 1][j] + 1 < v) v = d[i - 1][j] + 1;
            if (d[i][j - 1] + 1 < v) v = d[i][j - 1] + 1;
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] && d[i - 2][j - 2] + 1 < v)
                v = d[i - 2][j - 2] + 1;
            d[i][j] = v;
        }
    return d[n][m];
}

static void append_choice(char *buf, size_t size, const char *name, size_t k, size_t n)
{
    size_t l = strlen(buf);
    snprintf(buf + l, size - l, "%s--%s%s", k == 0 ? " did you mean " : k + 1 == n ? " or " : ", ", name,
             k + 1 == n ? "?" : "");
}

void sf_tool_suggest_option(const char *typed, const struct option *longopts, char *buf, size_t size)
{
    char name[64];
    size_t len = strcspn(typed, "=");
    if (len >= sizeof name) len = sizeof name - 1;
    memcpy(name, typed, len);
    name[len] = '\0';
    buf[0] = '\0';
    if (!len) return;
    size_t best = (size_t)-1, n_best = 0, n_prefix = 0;
    size_t near = len <= 3 ? 1 : len / 3 + 1; /* how far a typo may be */
    for (const struct option *o = longopts; o->name; o++) {
        size_t d = edit_distance(name, o->name);
        if (d < best) { best = d; n_best = 0; }
        if (d == best) n_best++;
        n_prefix += !strncmp(o->name, name, len);
    }
    int by_distance = best <= near;
    size_t n = by_distance ? n_best : n_prefix;
    if (!n || n > 4) return;
    size_t k = 0;
    for (const struct option *o = longopts; o->name; o++)
        if (by_distance ? edit_distance(name, o->name) == best : !strncmp(o->name, name, len))
            append_choice(buf, size, o->name, k++, n);
}

void sf_tool_option_error(int c, char **argv, const struct option *longopts)
{
    const char *arg = optind > 0 ? argv[optind - 1] : "";
    if (!arg || strncmp(arg, "--", 2) || !arg[2]) { /* a short option: its long form tells if it takes a value */
        int takes_value = 0;
        for (const struct option *o = longopts; o->name; o++)
            if (o->val == optopt && o->has_arg == required_argument) takes_value = 1;
        if (c == ':' || takes_value) sf_log_error("-%c: missing value", optopt);
        else sf_log_error("-%c: unknown option", optopt ? optopt : '?');
        return;
    }
    size_t len = strcspn(arg + 2, "=");
    int exact = 0, prefix = 0;
    for (const struct option *o = longopts; o->name; o++) {
        if (strlen(o->name) == len && !strncmp(o->name, arg + 2, len)) exact = 1;
        else if (!strncmp(o->name, arg + 2, len)) prefix++;
    }
    if (c == ':' || (exact && !arg[2 + len])) {
        sf_log_error("%.*s: missing value", (int)len + 2, arg);
        return;
    }
    if (exact) { /* --flag=value for an option that takes none */
        sf_log_error("%.*s: takes no value, got '%s'", (int)len + 2, arg, arg + 3 + len);
        return;
    }
    char hint[512];
    sf_tool_suggest_option(arg + 2, longopts, hint, sizeof hint);
    sf_log_error("%.*s: %s option;%s", (int)len + 2, arg, prefix > 1 ? "ambiguous" : "unknown",
                 hint[0] ? hint : " see --help");
}

static int n_problems;

enum sf_err sf_tool_problem(enum sf_err e)
{
    if (e) {
        sf_log_error("%s", sf_err_message());
        n_problems++;
    }
    return e;
}

int sf_tool_problems(void) { return n_problems; }

int sf_tool_main(const struct sf_tool_desc *tool, void *opts, int argc, char **argv)
{
    if (tool->openmp) sf_tool_openmp_passive(argv);
    sf_tool_init(tool->name, argc, argv);
    char shorts[128];
    /* ':' first: a missing value is reported as such, whatever the tool */
    snprintf(shorts, sizeof shorts, ":%s" SF_TOOL_SHORT_OPTIONS, tool->short_options);
    n_problems = 0;
    opterr = 0;
    int c, finished;
    while ((c = getopt_long(argc, argv, shorts, tool->long_options, NULL)) != -1) {
        if (sf_tool_common_option(c, &finished)) {
            if (!finished) continue;
            if (c == SF_OPT_HELP) tool->usage(stdout);
            return sf_tool_exit_stdout();
        }
        if (c == '?' || c == ':') {
            sf_tool_option_error(c, argv, tool->long_options);
            n_problems++;
            continue;
        }
        sf_tool_problem(tool->option(opts, c, optarg));
    }
    if (tool->check) tool->check(opts, argc - optind, argv + optind);
    else if (optind < argc)
        sf_tool_problem(sf_err_set(SF_ERR_USAGE, "%s: unexpected operand (%s reads no input)", argv[optind], tool->name));
    if (n_problems) return 2;
    return tool->run(opts);
}

enum sf_err sf_tool_check_choice_file(const char *option, const char *value, const char *expected)
{
    struct stat st;
    if (!strcmp(value, "-") || stat(value, &st) == 0) return SF_OK;
    return sf_err_set(SF_ERR_USAGE, "%s: expected %s, got '%s' (no such name or file)", option, expected, value);
}

/* The first SIGINT/SIGTERM asks the tool to stop at the next frame and
 * close its outputs cleanly; a second one kills it at once (the default
 * action), for a tool stuck where it cannot look at the flag, such as inside
 * a library call on a damaged file. Its output is then the .part file a kill
 * leaves, which the tools read and sf-run resumes. */
static void on_signal(int sig)
{
    if (interrupted) {
        signal(sig, SIG_DFL);
        raise(sig);
        return;
    }
    interrupted = 1;
}

void sf_tool_catch_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

int sf_tool_interrupted(void) { return interrupted != 0; }

int sf_tool_exit_stdout(void)
{
    enum sf_err e = sf_io_close_stdout();
    return e ? sf_log_fail(e) : 0;
}

double sf_tool_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int sf_tool_progress_due(void)
{
    progress_setup();
    if (last_progress < -1e29) last_progress = sf_tool_now(); /* the first line after one interval */
    return progress_mode > 0 && sf_log_get_level() >= SF_LOG_DEFAULT && sf_tool_now() - last_progress >= progress_every;
}

void sf_tool_progress(const char *fmt, ...)
{
    progress_setup();
    if (sf_log_get_level() < SF_LOG_DEFAULT || progress_mode <= 0) return;
    last_progress = sf_tool_now();
    char line[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    if (progress_mode == 1) { /* cut to the terminal's width: a wrapped line cannot be redrawn */
        struct winsize ws;
        size_t room = ioctl(2, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0 ? ws.ws_col : 80;
        size_t used = strlen(sf_log_program()) + 2;
        if (room > used + 1 && strlen(line) > room - used - 1) line[room - used - 1] = '\0';
        fprintf(stderr, "\r%s: %s\033[K", sf_log_program(), line);
        progress_pending = 1;
    } else {
        fprintf(stderr, "%s: %s\n", sf_log_program(), line);
    }
    fflush(stderr);
}
