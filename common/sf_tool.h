/* sf_tool: what every sf executable shares — the skeleton of a tool and its
 * option handling, the common options (-q, -v, -vv, --help, --version), the
 * version line with library versions, the history line, signal handling for
 * clean interruption, and progress. */
#ifndef SF_TOOL_H
#define SF_TOOL_H

#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include "sf_err.h"

/* ---- The skeleton of a tool (issue 12) --------------------------------------
 *
 * Every tool is written the same way:
 *
 *   struct options { ... };      what the command line says: defaults set in main
 *   static enum sf_err option(void *opts, int code, const char *arg);
 *                                one option (code: the getopt_long `val`); a
 *                                returned error is one problem, and parsing goes on
 *   static void check(void *opts, int n_operands, char **operands);
 *                                the operands and what needs all options together;
 *                                each problem through sf_tool_problem()
 *   static int run(void *opts);  the work: returns the exit status
 *   int main(int argc, char **argv)
 *   {
 *       struct options o = {defaults};
 *       return sf_tool_main(&tool, &o, argc, argv);
 *   }
 *
 * sf_tool_main does what every tool did by hand, the same way for all:
 * sf_tool_init (and first the OpenMP re-exec when the tool threads), the
 * getopt_long loop over the tool's table, the common options (--help prints
 * usage() to stdout and exits 0; --version), and the bad-option behaviour:
 * every problem reported at once, one line each, "PROG: error: --opt: what
 * was wrong" (an unknown or ambiguous option with the nearest long option,
 * sf_tool_option_error), then exit 2 before run() opens or writes anything. */
struct sf_tool_desc {
    const char *name;                   /* "sf-bin" */
    const char *short_options;          /* getopt's string, without SF_TOOL_SHORT_OPTIONS */
    const struct option *long_options;  /* with SF_TOOL_LONG_OPTIONS, ending {0, 0, 0, 0} */
    void (*usage)(FILE *fp);
    enum sf_err (*option)(void *opts, int code, const char *arg);
    void (*check)(void *opts, int n_operands, char **operands); /* may be NULL: no operands allowed */
    int (*run)(void *opts);
    int openmp; /* 1: sf_tool_openmp_passive first */
};
int sf_tool_main(const struct sf_tool_desc *tool, void *opts, int argc, char **argv);
/* During option() or check(): report the current sf_err message as one
 * problem (when e != SF_OK) and go on; returns e. */
enum sf_err sf_tool_problem(enum sf_err e);
/* The problems reported so far (check() can skip what needs valid options). */
int sf_tool_problems(void);

/* Call first in main() (sf_tool_main does). */
void sf_tool_init(const char *program, int argc, char **argv);
/* A tool that threads calls this first in main(), before sf_tool_init:
 * libgomp reads OMP_WAIT_POLICY when it loads, so unless the user set a
 * policy the tool runs itself again (Linux: /proc/self/exe) with
 * OMP_WAIT_POLICY=passive. Spinning threads on a machine whose cores are
 * busy made sf-run -j 2 13x slower than -j 1 (load 4 on 2 cores); passive,
 * 1-2.6x. When at least two cores are idle (as sf_tool_threads counts) it also sets
 * GOMP_SPINCOUNT=SF_TOOL_SPINCOUNT (unless set): a bounded spin before each
 * sleep, so that the short parallel regions of a step need no futex wake-up. */
void sf_tool_openmp_passive(char **argv);
/* The OpenMP threads to use: `requested` when > 0, else OMP_NUM_THREADS
 * when set, else the cores other processes leave idle (at least 1, at most
 * all): the fewest runnable tasks besides this one in a few samples of
 * /proc/stat over 15 ms (the load average, which carries the last minute,
 * where there is no /proc). */
int sf_tool_threads(long requested);
/* With the count from the load (no -j, no OMP_NUM_THREADS): at most every
 * SF_TOOL_RECHECK seconds, the cores other processes left idle over that
 * window (all CPU time in /proc/stat less this process's own); sets and
 * returns that count (the results do not depend on it). Otherwise returns
 * `current`. */
int sf_tool_threads_recheck(int current);
#define SF_TOOL_RECHECK 10.0
/* GOMP_SPINCOUNT set by sf_tool_openmp_passive when cores are idle (unless set) */
#define SF_TOOL_SPINCOUNT "20000"
/* Print "PROGRAM sf VERSION (GSL x, HDF5 x.y.z, zlib x)" to stdout. */
void sf_tool_version(void);
/* The argv given to sf_tool_init, for history lines. */
int sf_tool_argc(void);
char **sf_tool_argv(void);

/* Handle a common option; returns 1 if handled (and *exit_now set to 0 or
 * -1), 0 otherwise. Use with getopt_long: the codes below are the `val`s of
 * SF_TOOL_LONG_OPTIONS. */
enum { SF_OPT_HELP = 'h', SF_OPT_VERSION = 0x1001, SF_OPT_QUIET = 'q', SF_OPT_VERBOSE = 'v' };
#define SF_TOOL_SHORT_OPTIONS "hqv"
#define SF_TOOL_LONG_OPTIONS                                   \
    {"help", no_argument, 0, SF_OPT_HELP},                     \
    {"version", no_argument, 0, SF_OPT_VERSION},               \
    {"quiet", no_argument, 0, SF_OPT_QUIET},                   \
    {"verbose", no_argument, 0, SF_OPT_VERBOSE}
/* The help text of the common options, for usage(). */
#define SF_TOOL_COMMON_HELP                                                       \
    "  -q, --quiet     only errors on stderr\n"                                   \
    "  -v, --verbose   more detail on stderr (-vv: debugging)\n"                  \
    "  -h, --help      this help, then exit 0\n"                                  \
    "      --version   version and library versions, then exit 0\n"

/* Returns 1 when `opt` was a common option. For --help the tool prints its
 * usage and exits 0; for --version this prints and the tool exits 0: both
 * are signalled by *finished = 1. */
int sf_tool_common_option(int opt, int *finished);

/* Report an option getopt_long (with opterr = 0) did not accept, as one
 * error line: "--ph: ambiguous option; did you mean --phi?", "--ouptut:
 * unknown option; did you mean --output?", "-X: unknown option", "--phi:
 * missing value". `c` is what getopt_long returned ('?' or ':'), `longopts`
 * the tool's table. The suggestion is the long option nearest in edit
 * distance (transpositions count one), or every option the text abbreviates
 * when it is ambiguous and none is near. */
void sf_tool_option_error(int c, char **argv, const struct option *longopts);
/* The suggestion alone: writes " did you mean --x?" (or "") into buf. */
void sf_tool_suggest_option(const char *typed, const struct option *longopts, char *buf, size_t size);

/* For an option whose value is one of some names or else a file: SF_OK when
 * `value` is "-" or names something that exists, else SF_ERR_USAGE with
 * "OPTION: expected EXPECTED, got 'VALUE' (no such name or file)". */
enum sf_err sf_tool_check_choice_file(const char *option, const char *value, const char *expected);

/* SIGINT/SIGTERM set a flag instead of killing the process; long loops poll
 * sf_tool_interrupted() at step boundaries and then finish cleanly (exit 130). */
void sf_tool_catch_signals(void);
int sf_tool_interrupted(void);

/* Progress on stderr, at the default level or above. On a terminal it is one
 * line redrawn in place at most once a second (other messages clear it
 * first; it is ended with a newline at exit). Into a file or pipe it is one
 * line every SF_PROGRESS seconds (default 60; 0: none; below 1 also the
 * terminal's interval). A tool whose frames
 * come from a pipe prints none (sf_tool_progress_upstream): the tool upstream
 * shows the pace. */
int sf_tool_progress_due(void);
void sf_tool_progress(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/* Turn progress off when `input` (NULL or "-" = stdin) is a pipe. */
void sf_tool_progress_upstream(const char *input);
/* "ETA 1 h 2 min", "ETA 42 s" for a number of seconds (buf of 32 bytes). */
const char *sf_tool_eta(double seconds, char buf[32]);

/* Close stdout before a successful exit: 0, or 1 after printing why the
 * data could not be written (a full disk, a closed pipe). */
int sf_tool_exit_stdout(void);

/* Monotonic wall clock in seconds. */
double sf_tool_now(void);

#endif
