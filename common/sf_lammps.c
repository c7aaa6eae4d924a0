/* LAMMPS text dump reader: placeholder until the reader lands (same session). */
#include "sf_io.h"
enum sf_err sf_lammps_read(struct sf_reader *r, struct sf_frame *f, size_t index)
{
    (void)f;
    return sf_err_set(SF_ERR_FORMAT, "%s: frame %zu: LAMMPS dump reader not built yet", sf_reader_name(r), index);
}
