/* libFuzzer harness: what sf-fluct and sf-bin do with decoded frames
 * (frames_pipeline.h). Built against a libsf whose stream reader skips the
 * CRC-32 and length check (SF_FUZZ_NO_CRC, tests/fuzz/run), so that
 * mutations get past the trailer to the frames. */
#include "fuzz_io.h"
#include "frames_pipeline.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    frames_pipeline(fuzz_path(data, size));
    return 0;
}
