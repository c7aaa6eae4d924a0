/* Shared by the libFuzzer harnesses: hand the input to a reader through a
 * memfd, so the code under test opens a path exactly as tools do. */
#ifndef SF_FUZZ_IO_H
#define SF_FUZZ_IO_H

#define _GNU_SOURCE
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>
#include "sf_err.h"

static const char *fuzz_path(const uint8_t *data, size_t size)
{
    static int fd = -1;
    static char path[64];
    if (fd < 0) {
        fd = memfd_create("sf-fuzz", 0);
        if (fd < 0) { perror("memfd_create"); abort(); }
        snprintf(path, sizeof path, "/proc/self/fd/%d", fd);
        sf_log_init("fuzz");
        sf_log_set_level(SF_LOG_QUIET);
    }
    if (ftruncate(fd, 0) || pwrite(fd, data, size, 0) != (ssize_t)size) abort();
    return path;
}

#endif
