/* What sf-fluct and sf-bin do with decoded frames, for the "frames" fuzz
 * target (fuzz_frames.c) and its regression replay (tests/unit/test_stream.c):
 * the input read as a tool reads it (any format, validated); every frame
 * gets delta_u (sf_bin_fluct, epsilon Ly/8, 1 or 3 components, self in or
 * out, by the frame index), is re-encoded, and is binned (4 blocks, the
 * frame's own scene), and the table finished. */
#ifndef SF_FRAMES_PIPELINE_H
#define SF_FRAMES_PIPELINE_H

#include <stdlib.h>
#include <string.h>
#include "sf_bin.h"
#include "sf_io.h"

static void frames_pipeline(const char *path)
{
    struct sf_source *s;
    if (sf_source_open(&s, path)) return;
    struct sf_bin_config cfg;
    sf_bin_config_defaults(&cfg);
    cfg.n_blocks = 4;
    cfg.max_batches = 4;
    struct sf_bin *bin = NULL;
    if (sf_bin_create(&bin, &cfg)) { sf_source_close(s); return; }
    struct sf_frame f;
    sf_frame_init(&f);
    size_t added = 0;
    for (size_t k = 0; k < 16 && sf_source_next(s, &f) == SF_OK; k++) {
        struct sf_fluct_options opt = {f.box[1] / 8, (int)(k & 1), k & 2 ? 3 : 1};
        double mean_n;
        if (sf_bin_fluct(&f, &opt, &mean_n) == SF_OK) {
            unsigned char *b;
            size_t len;
            if (sf_stream_encode(&f, &b, &len) == SF_OK) free(b);
        }
        if (sf_bin_add(bin, &f, k / 4, "fuzz") == SF_OK) added++;
    }
    if (added) {
        struct sf_table t;
        memset(&t, 0, sizeof t);
        if (sf_bin_finish(bin, &t) == SF_OK) {
            struct sf_bin_summary sum;
            sf_bin_summary(bin, &sum);
        }
        sf_table_free(&t);
    }
    sf_bin_free(bin);
    sf_frame_free(&f);
    sf_source_close(s);
}

#endif
