/* libFuzzer harness: the scene parser, and formatting what it accepts. */
#include "fuzz_io.h"
#include "sf_scene.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    (void)fuzz_path;
    char *text = malloc(size + 1);
    if (!text) return 0;
    memcpy(text, data, size);
    text[size] = '\0';
    sf_log_init("fuzz");
    sf_log_set_level(SF_LOG_QUIET);
    struct sf_scene s;
    if (sf_scene_parse(text, "fuzz", &s) == SF_OK) {
        char *out = sf_scene_format(&s);
        free(out);
    }
    sf_scene_free(&s);
    free(text);
    return 0;
}
