/* sf_tool: what every sf executable shares — the common options (-q, -v,
 * -vv, --help, --version), the version line with library versions, the
 * history line, signal handling for clean interruption, and progress. */
#ifndef SF_TOOL_H
#define SF_TOOL_H

#include <signal.h>
#include <stdio.h>
#include "sf_err.h"

/* Call first in main(). */
void sf_tool_init(const char *program, int argc, char **argv);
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

/* SIGINT/SIGTERM set a flag instead of killing the process; long loops poll
 * sf_tool_interrupted() at step boundaries and then finish cleanly (exit 130). */
void sf_tool_catch_signals(void);
int sf_tool_interrupted(void);

/* Progress on stderr at most once a second (and only at default level or
 * above, and only when... always: stderr is for talk). `force` prints now. */
int sf_tool_progress_due(void);
void sf_tool_progress(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/* Close stdout before a successful exit: 0, or 1 after printing why the
 * data could not be written (a full disk, a closed pipe). */
int sf_tool_exit_stdout(void);

/* Monotonic wall clock in seconds. */
double sf_tool_now(void);

#endif
