/* sf_dump: frames as text for viewers and other codes (OVITO, VMD, ParaView,
 * ASE, MDAnalysis, LAMMPS): the LAMMPS text dump and extended XYZ
 * (sf_dump.c; man sf-frame.5 "TEXT OUTPUT"). A sink whose file name ends in
 * .lammpstrj or .dump, or .xyz or .extxyz (each optionally .gz), writes them. */
#ifndef SF_DUMP_H
#define SF_DUMP_H

#include <stddef.h>
#include "sf_frame.h"

enum sf_dump_kind { SF_DUMP_NONE = 0, SF_DUMP_LAMMPS, SF_DUMP_XYZ };

/* The text format a file name asks for; *gzip = 1 for a trailing .gz. */
enum sf_dump_kind sf_dump_kind_of(const char *path, int *gzip);
/* One frame as text in a malloc'd buffer. */
enum sf_err sf_dump_encode(enum sf_dump_kind kind, const struct sf_frame *f, unsigned char **buf, size_t *len);

#endif
