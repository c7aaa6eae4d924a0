#include "sf_err.h"

#include <stdio.h>
#include <string.h>

static _Thread_local char message[1024];
static const char *program = "sf";
static enum sf_log_level level = SF_LOG_DEFAULT;
static void (*hook)(void);

int sf_err_exit_status(enum sf_err err)
{
    switch (err) {
    case SF_OK: case SF_EOF: return 0;
    case SF_ERR_USAGE: return 2;
    case SF_ERR_INTERRUPTED: return 130;
    default: return 1;
    }
}

enum sf_err sf_err_set(enum sf_err err, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(message, sizeof message, fmt, ap);
    va_end(ap);
    return err;
}

enum sf_err sf_err_wrap(enum sf_err err, const char *fmt, ...)
{
    char prefix[512], old[sizeof message];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(prefix, sizeof prefix, fmt, ap);
    va_end(ap);
    memcpy(old, message, sizeof old);
    snprintf(message, sizeof message, "%.500s: %.500s", prefix, old);
    return err;
}

const char *sf_err_message(void) { return message; }

void sf_log_init(const char *program_name)
{
    const char *slash = strrchr(program_name, '/');
    program = slash ? slash + 1 : program_name;
}
const char *sf_log_program(void) { return program; }
void sf_log_set_level(enum sf_log_level l) { level = l; }
void sf_log_set_hook(void (*before_message)(void)) { hook = before_message; }
enum sf_log_level sf_log_get_level(void) { return level; }

static void vlog(const char *severity, const char *fmt, va_list ap)
{
    char line[2048];
    vsnprintf(line, sizeof line, fmt, ap);
    if (hook) hook();
    if (severity)
        fprintf(stderr, "%s: %s: %s\n", program, severity, line);
    else
        fprintf(stderr, "%s: %s\n", program, line);
}

#define SF_LOG_FN(fn, min_level, severity)              \
    void fn(const char *fmt, ...)                       \
    {                                                   \
        if (level < (min_level)) return;                \
        va_list ap;                                     \
        va_start(ap, fmt);                              \
        vlog(severity, fmt, ap);                        \
        va_end(ap);                                     \
    }
SF_LOG_FN(sf_log_warn, SF_LOG_DEFAULT, "warning")
SF_LOG_FN(sf_log_info, SF_LOG_DEFAULT, NULL)
SF_LOG_FN(sf_log_verbose, SF_LOG_VERBOSE, NULL)
SF_LOG_FN(sf_log_debug, SF_LOG_DEBUG, "debug")

void sf_log_error(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog("error", fmt, ap);
    va_end(ap);
}

int sf_log_fail(enum sf_err err)
{
    sf_log_error("%s", message[0] ? message : "unknown failure");
    return sf_err_exit_status(err);
}
