/* summary.h — summary.json and other JSON files: build with cJSON, write atomically,
 * read back (the sweep collector reads every run's summary.json).
 *
 * Numbers are written with the shortest of 15, 16 or 17 significant digits that reads
 * back to the same double, so a write -> read round trip is exact; NaN and infinities
 * (undefined results, e.g. Q_A in pure 2D) are written as JSON null and read back as
 * NaN by sf_json_number. Files are replaced atomically (`<path>.tmp`, fsync, rename):
 * a reader never sees a half-written summary. The object model is plain cJSON
 * (<cjson/cJSON.h>): use cJSON_CreateObject / cJSON_Delete and the helpers below. */
#ifndef SILOFLOW_SUMMARY_H
#define SILOFLOW_SUMMARY_H

#include <cjson/cJSON.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "siloflow/status.h"

/* Writes json (any cJSON value; not modified, still owned by the caller) to path,
 * pretty-printed, atomically. SF_ERR_IO with the path on failure. */
sf_status sf_json_write_file(const cJSON *json, const char *path, sf_error *err);

/* Reads and parses path into *out (caller owns it: cJSON_Delete). SF_ERR_IO if the
 * file cannot be read or is not valid JSON (the message gives line and column). */
sf_status sf_json_read_file(const char *path, cJSON **out, sf_error *err);

/* Builders: set obj[key] (replacing an existing member). SF_ERR_NOMEM if cJSON cannot
 * allocate. A non-finite value is stored as null. */
sf_status sf_json_set_number(cJSON *obj, const char *key, double value);
/* Integers up to 2^53 in magnitude are exact in JSON numbers (read as doubles). */
sf_status sf_json_set_int(cJSON *obj, const char *key, int64_t value);
sf_status sf_json_set_string(cJSON *obj, const char *key, const char *value);
sf_status sf_json_set_bool(cJSON *obj, const char *key, bool value);
sf_status sf_json_set_null(cJSON *obj, const char *key);
/* An array of n numbers (non-finite entries become null), e.g. steady_window. */
sf_status sf_json_set_numbers(cJSON *obj, const char *key, const double *values, size_t n);

/* Getters for readers: obj[key] as a double (NaN when missing, null or not a number)
 * and as a string (NULL when missing or not a string; owned by obj). */
double sf_json_number(const cJSON *obj, const char *key);
const char *sf_json_string(const cJSON *obj, const char *key);

#endif
