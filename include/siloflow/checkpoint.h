/* checkpoint.h — checkpoint.h5: named arrays and root attributes in an HDF5 file.
 *
 * Writing is all-or-nothing: sf_checkpoint_create makes `<path>.tmp`; datasets and
 * attributes go there; sf_checkpoint_commit closes it, fsyncs it and renames it onto
 * `<path>` atomically. Until the commit succeeds the previous `<path>` (if any) is
 * untouched, so a crash or a failure while writing never leaves a partial checkpoint
 * at the final path. sf_checkpoint_abort discards the temporary file.
 *
 * Datasets are one-dimensional arrays of double, int32, int64 or uint8 (byte blobs
 * such as an RNG state, sf_rng_state_save). Multi-dimensional fields are stored
 * flattened, their shape in attributes. Names may contain '/' ("fluid/u"): the groups
 * are created as needed. Each non-empty dataset is stored in chunks with a Fletcher-32
 * checksum, so a corrupted file is detected when read (SF_ERR_IO), not silently used.
 * Attributes (double, int64, string) hang on the root group.
 *
 * Errors: every failure is SF_ERR_IO with the file and the dataset or attribute name
 * (and HDF5's own explanation); HDF5's automatic error printing on stderr is switched
 * off by these functions. */
#ifndef SILOFLOW_CHECKPOINT_H
#define SILOFLOW_CHECKPOINT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "siloflow/status.h"

typedef struct sf_checkpoint_writer sf_checkpoint_writer;
typedef struct sf_checkpoint_reader sf_checkpoint_reader;

/* Starts a checkpoint that will be committed to path (the directory must exist). */
sf_status sf_checkpoint_create(sf_checkpoint_writer **out, const char *path, sf_error *err);
/* Writes a dataset of n values (n may be 0); a name already written is an error. */
sf_status sf_checkpoint_write_double(sf_checkpoint_writer *w, const char *name,
                                     const double *values, size_t n, sf_error *err);
sf_status sf_checkpoint_write_int32(sf_checkpoint_writer *w, const char *name,
                                    const int32_t *values, size_t n, sf_error *err);
sf_status sf_checkpoint_write_int64(sf_checkpoint_writer *w, const char *name,
                                    const int64_t *values, size_t n, sf_error *err);
sf_status sf_checkpoint_write_bytes(sf_checkpoint_writer *w, const char *name, const void *bytes,
                                    size_t n, sf_error *err);
/* Root attributes (a name already written is an error). */
sf_status sf_checkpoint_set_double(sf_checkpoint_writer *w, const char *name, double value,
                                   sf_error *err);
sf_status sf_checkpoint_set_int64(sf_checkpoint_writer *w, const char *name, int64_t value,
                                  sf_error *err);
sf_status sf_checkpoint_set_string(sf_checkpoint_writer *w, const char *name, const char *value,
                                   sf_error *err);
/* Closes, fsyncs and renames `<path>.tmp` onto `<path>`; frees *w (NULL afterwards)
 * whether or not it succeeds. On failure `<path>.tmp` is removed and `<path>` is as before. */
sf_status sf_checkpoint_commit(sf_checkpoint_writer **w, sf_error *err);
/* Discards the checkpoint being written (removes `<path>.tmp`); frees *w. Safe with NULL. */
void sf_checkpoint_abort(sf_checkpoint_writer **w);

/* Opens a checkpoint for reading. SF_ERR_IO if missing, truncated or not HDF5. */
sf_status sf_checkpoint_open(sf_checkpoint_reader **out, const char *path, sf_error *err);
void sf_checkpoint_close(sf_checkpoint_reader **r);
/* The path the checkpoint was opened from (for messages). */
const char *sf_checkpoint_file(const sf_checkpoint_reader *r);
/* The datasets in the file (full names, e.g. "fluid/u"), in HDF5's name order. */
size_t sf_checkpoint_count(const sf_checkpoint_reader *r);
const char *sf_checkpoint_name(const sf_checkpoint_reader *r, size_t i);
bool sf_checkpoint_has(const sf_checkpoint_reader *r, const char *name);
/* Number of elements of dataset name (SF_ERR_IO if there is none). */
sf_status sf_checkpoint_length(const sf_checkpoint_reader *r, const char *name, size_t *n,
                               sf_error *err);
/* Read dataset name into values, which has room for exactly n elements: a missing
 * name, another length or another element type is SF_ERR_IO naming the dataset. */
sf_status sf_checkpoint_read_double(sf_checkpoint_reader *r, const char *name, double *values,
                                    size_t n, sf_error *err);
sf_status sf_checkpoint_read_int32(sf_checkpoint_reader *r, const char *name, int32_t *values,
                                   size_t n, sf_error *err);
sf_status sf_checkpoint_read_int64(sf_checkpoint_reader *r, const char *name, int64_t *values,
                                   size_t n, sf_error *err);
sf_status sf_checkpoint_read_bytes(sf_checkpoint_reader *r, const char *name, void *bytes, size_t n,
                                   sf_error *err);
/* Root attributes; a missing name or another type is SF_ERR_IO. The string is copied
 * into buffer (size bytes, NUL included; too small is SF_ERR_IO). */
sf_status sf_checkpoint_get_double(sf_checkpoint_reader *r, const char *name, double *value,
                                   sf_error *err);
sf_status sf_checkpoint_get_int64(sf_checkpoint_reader *r, const char *name, int64_t *value,
                                  sf_error *err);
sf_status sf_checkpoint_get_string(sf_checkpoint_reader *r, const char *name, char *buffer,
                                   size_t size, sf_error *err);

#endif
