/* libFuzzer harness: the law-file reader (man sf-law.5), writing back what
 * it accepts. */
#include "fuzz_io.h"
#include "sf_law.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    struct sf_law law;
    sf_law_init(&law);
    if (sf_law_read(fuzz_path(data, size), &law) == SF_OK) {
        FILE *out = fopen("/dev/null", "w");
        if (out) {
            sf_law_write(out, &law);
            fclose(out);
        }
    }
    sf_law_free(&law);
    return 0;
}
