#include "sf_tool.h"

#include "sf_io.h"
#include <gsl/gsl_version.h>
#include <hdf5.h>
#include <stdarg.h>
#include <string.h>
#include <time.h>
#include <zlib.h>

#ifndef SF_VERSION
#define SF_VERSION "0.0.0"
#endif

static int saved_argc;
static char **saved_argv;
static volatile sig_atomic_t interrupted;
static double last_progress = -1e30;

void sf_tool_init(const char *program, int argc, char **argv)
{
    /* files are closed by the tool, or left as they are after a failure: an
     * HDF5 close at exit of a file whose writes failed crashes (HDF5 1.10) */
    H5dont_atexit();
    sf_log_init(program);
    saved_argc = argc;
    saved_argv = argv;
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

static void on_signal(int sig)
{
    (void)sig;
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
    return sf_log_get_level() >= SF_LOG_DEFAULT && sf_tool_now() - last_progress >= 1.0;
}

void sf_tool_progress(const char *fmt, ...)
{
    if (sf_log_get_level() < SF_LOG_DEFAULT) return;
    last_progress = sf_tool_now();
    char line[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    fprintf(stderr, "%s: %s\n", sf_log_program(), line);
}
