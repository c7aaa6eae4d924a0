/* libFuzzer harness: the sf stream reader (with gzip detection) over every
 * frame of the input. */
#include "fuzz_io.h"
#include "sf_io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    struct sf_reader *r;
    if (sf_reader_open(&r, fuzz_path(data, size))) return 0;
    const unsigned char *p;
    size_t n = sf_reader_peek(r, &p, 2);
    if (n == 2 && p[0] == 0x1f && p[1] == 0x8b && sf_reader_enable_gzip(r)) { sf_reader_close(r); return 0; }
    struct sf_frame f;
    sf_frame_init(&f);
    for (size_t k = 0; k < 64 && sf_stream_read(r, &f, k) == SF_OK; k++) {
        unsigned char *b;
        size_t len;
        if (sf_stream_encode(&f, &b, &len) == SF_OK) free(b);
        sf_frame_validate(&f, "fuzz");
    }
    sf_frame_free(&f);
    sf_reader_close(r);
    return 0;
}
