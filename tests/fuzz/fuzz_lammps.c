/* libFuzzer harness: the LAMMPS text-dump reader over every frame, then the
 * LAMMPS data-file reader (and its detection) over the same bytes. */
#include "fuzz_io.h"
#include "sf_io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    struct sf_reader *r;
    if (sf_reader_open(&r, fuzz_path(data, size))) return 0;
    struct sf_frame f;
    sf_frame_init(&f);
    for (size_t k = 0; k < 64 && sf_lammps_read(r, &f, k) == SF_OK; k++) {
        unsigned char *b;
        size_t len;
        if (sf_stream_encode(&f, &b, &len) == SF_OK) free(b);
    }
    sf_frame_free(&f);
    sf_reader_close(r);
    (void)sf_lammps_data_detect(data, size);
    if (sf_reader_open(&r, fuzz_path(data, size))) return 0;
    if (sf_lammps_data_read(r, &f, 0) == SF_OK) {
        unsigned char *b;
        size_t len;
        if (sf_stream_encode(&f, &b, &len) == SF_OK) free(b);
    }
    sf_frame_free(&f);
    sf_reader_close(r);
    return 0;
}
