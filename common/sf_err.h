/* sf_err: error codes, the last error's message, and logging levels.
 *
 * common/ never exits: functions return an enum sf_err and record a one-line
 * message with sf_err_set(); the tool prints it as "prog: error: message". */
#ifndef SF_ERR_H
#define SF_ERR_H

#include <stdarg.h>

enum sf_err {
    SF_OK = 0,
    SF_EOF,          /* clean end of input between frames (not an error) */
    SF_ERR_IO,       /* read/write/open failure */
    SF_ERR_FORMAT,   /* corrupt or unexpected input */
    SF_ERR_USAGE,    /* invalid option, scene or argument (tools exit 2) */
    SF_ERR_NUMERIC,  /* NaN, blow-up, non-convergence */
    SF_ERR_NOMEM,
    SF_ERR_INTERRUPTED
};

/* Exit status a tool should use for err: 0, 1 (runtime) or 2 (usage). */
int sf_err_exit_status(enum sf_err err);

/* Record the message for the current error (printf-style); returns err so
 * that callers can write `return sf_err_set(SF_ERR_IO, "...")`. */
enum sf_err sf_err_set(enum sf_err err, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
/* Prefix the current message with "context: " (e.g. a file name). */
enum sf_err sf_err_wrap(enum sf_err err, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
const char *sf_err_message(void);

/* Logging: everything goes to stderr, prefixed by the program name. */
enum sf_log_level { SF_LOG_QUIET = 0, SF_LOG_DEFAULT = 1, SF_LOG_VERBOSE = 2, SF_LOG_DEBUG = 3 };
void sf_log_init(const char *program_name);
const char *sf_log_program(void);
void sf_log_set_level(enum sf_log_level level);
/* Called before every message (the tool's progress line clears itself). */
void sf_log_set_hook(void (*before_message)(void));
enum sf_log_level sf_log_get_level(void);
void sf_log_error(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
void sf_log_warn(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
void sf_log_info(const char *fmt, ...) __attribute__((format(printf, 1, 2)));   /* default level */
void sf_log_verbose(const char *fmt, ...) __attribute__((format(printf, 1, 2))); /* -v */
void sf_log_debug(const char *fmt, ...) __attribute__((format(printf, 1, 2)));   /* -vv */
/* Print the current sf_err message as an error and return the exit status. */
int sf_log_fail(enum sf_err err);

#endif
