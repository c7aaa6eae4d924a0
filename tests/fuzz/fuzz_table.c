/* libFuzzer harness: the table reader (sf_table.h), and every lookup and
 * writer on what it accepts. */
#include "fuzz_io.h"
#include "sf_table.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    struct sf_table t;
    if (sf_table_read(fuzz_path(data, size), &t) != SF_OK) return 0;
    FILE *out = fopen("/dev/null", "w");
    if (out) {
        sf_table_write_magic(out);
        for (size_t i = 0; i < t.n_meta; i++) sf_table_write_meta(out, t.meta[i].key, t.meta[i].value);
        sf_table_write_columns(out, t.n_columns, (const char *const *)t.names, (const char *const *)t.units);
        for (size_t r = 0; r < t.n_rows; r++) sf_table_write_row(out, t.n_columns, t.data + r * t.n_columns);
        fclose(out);
    }
    volatile double sink = 0;
    for (size_t c = 0; c < t.n_columns; c++)
        sink += sf_table_get(&t, t.n_rows ? t.n_rows - 1 : 0, sf_table_column(&t, t.names[c]));
    (void)sink;
    sf_table_meta(&t, "history");
    sf_table_free(&t);
    return 0;
}
