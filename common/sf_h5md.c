/* H5MD reader/writer: placeholder until the module lands (same session). */
#include "sf_io.h"
enum sf_err sf_h5md_open_read(struct sf_h5md_reader **r, const char *path) { (void)r; return sf_err_set(SF_ERR_FORMAT, "%s: H5MD not built yet", path); }
enum sf_err sf_h5md_read_next(struct sf_h5md_reader *r, struct sf_frame *f) { (void)r; (void)f; return SF_ERR_FORMAT; }
void sf_h5md_close_read(struct sf_h5md_reader *r) { (void)r; }
enum sf_err sf_h5md_create(struct sf_h5md_writer **w, const char *path) { (void)w; return sf_err_set(SF_ERR_FORMAT, "%s: H5MD not built yet", path); }
enum sf_err sf_h5md_write(struct sf_h5md_writer *w, const struct sf_frame *f) { (void)w; (void)f; return SF_ERR_FORMAT; }
enum sf_err sf_h5md_flush(struct sf_h5md_writer *w) { (void)w; return SF_OK; }
enum sf_err sf_h5md_close(struct sf_h5md_writer *w) { (void)w; return SF_OK; }
