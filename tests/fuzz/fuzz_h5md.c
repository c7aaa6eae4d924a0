/* libFuzzer harness: the H5MD reader, through the generic frame source (as
 * tools open a file: format detection, the declared-size checks, torn-tail
 * handling, the shared validation), over every frame, re-encoded. */
#include "fuzz_io.h"
#include "sf_io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    struct sf_source *s;
    if (sf_source_open(&s, fuzz_path(data, size))) return 0;
    struct sf_frame f;
    sf_frame_init(&f);
    for (size_t k = 0; k < 64 && sf_source_next(s, &f) == SF_OK; k++) {
        unsigned char *b;
        size_t len;
        if (sf_stream_encode(&f, &b, &len) == SF_OK) free(b);
    }
    sf_frame_free(&f);
    sf_source_close(s);
    return 0;
}
