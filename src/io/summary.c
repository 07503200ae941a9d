/* summary.c — JSON files (summary.json) with exact numbers and atomic replacement.
 *
 * cJSON prints numbers with "%1.15g" and keeps that text when it re-reads within a
 * relative DBL_EPSILON of the value, which is not always the same double. To make
 * write -> read exact, the writer prints a copy of the tree in which every number has
 * been replaced by a raw token formatted by sf_io_format_double (shortest %.15g to
 * %.17g that strtod maps back to the same bits; glibc's strtod rounds correctly), and
 * every non-finite number by `null` (JSON has no NaN). */
#define _POSIX_C_SOURCE 200809L
#include "io/summary.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "io/io_util.h"

/* Replaces, in place, every number below node by a raw token with its exact text. */
static bool numbers_to_raw(cJSON *node) {
  cJSON *child = node->child;
  while (child) {
    cJSON *next = child->next;
    if (cJSON_IsNumber(child)) {
      char text[SF_DOUBLE_CHARS];
      if (isfinite(child->valuedouble))
        sf_io_format_double(text, child->valuedouble);
      else
        memcpy(text, "null", 5);
      cJSON *raw = cJSON_CreateRaw(text);
      if (!raw) return false;
      /* Move the member name over (cJSON_ReplaceItemViaPointer keeps the replacement's). */
      raw->string = child->string;
      raw->type |= child->type & cJSON_StringIsConst;
      child->string = NULL;
      child->type &= ~cJSON_StringIsConst;
      cJSON_ReplaceItemViaPointer(node, child, raw);
    } else if (cJSON_IsArray(child) || cJSON_IsObject(child)) {
      if (!numbers_to_raw(child)) return false;
    }
    child = next;
  }
  return true;
}

sf_status sf_json_write_file(const cJSON *json, const char *path, sf_error *err) {
  char *text = NULL;
  if (cJSON_IsNumber(json)) {
    char number[SF_DOUBLE_CHARS];
    if (isfinite(json->valuedouble))
      sf_io_format_double(number, json->valuedouble);
    else
      memcpy(number, "null", 5);
    text = malloc(strlen(number) + 1);
    if (text) memcpy(text, number, strlen(number) + 1);
  } else {
    cJSON *copy = cJSON_Duplicate(json, 1);
    if (copy && numbers_to_raw(copy)) text = cJSON_Print(copy);
    cJSON_Delete(copy);
  }
  if (!text) return sf_error_set(err, SF_ERR_NOMEM, "out of memory formatting '%s'", path);
  sf_atomic_file af;
  sf_status s = sf_atomic_open(&af, path, err);
  if (s == SF_OK) {
    fputs(text, af.f);
    fputc('\n', af.f);
    s = sf_atomic_commit(&af, err);
  }
  free(text);
  return s;
}

sf_status sf_json_read_file(const char *path, cJSON **out, sf_error *err) {
  *out = NULL;
  char *data;
  size_t size;
  sf_status s = sf_io_read_file(path, &data, &size, err);
  if (s != SF_OK) return s;
  const char *end = NULL;
  cJSON *json = cJSON_ParseWithLengthOpts(data, size, &end, 0);
  if (!json) {
    int line = 1, column = 1;
    for (const char *c = data; end && c < end && c < data + size; c++) {
      if (*c == '\n') {
        line++;
        column = 1;
      } else {
        column++;
      }
    }
    free(data);
    return sf_error_set(err, SF_ERR_IO, "'%s' is not valid JSON (line %d, column %d)", path, line,
                        column);
  }
  /* Only white space may follow the value. */
  for (const char *c = end; c && c < data + size; c++) {
    if (*c != ' ' && *c != '\n' && *c != '\r' && *c != '\t') {
      cJSON_Delete(json);
      free(data);
      return sf_error_set(err, SF_ERR_IO, "'%s' is not valid JSON: text after the value", path);
    }
  }
  free(data);
  *out = json;
  return SF_OK;
}

static sf_status set_item(cJSON *obj, const char *key, cJSON *item) {
  if (!item) return SF_ERR_NOMEM;
  bool ok = cJSON_GetObjectItemCaseSensitive(obj, key)
                ? cJSON_ReplaceItemInObjectCaseSensitive(obj, key, item)
                : cJSON_AddItemToObject(obj, key, item);
  if (!ok) {
    cJSON_Delete(item);
    return SF_ERR_NOMEM;
  }
  return SF_OK;
}

sf_status sf_json_set_number(cJSON *obj, const char *key, double value) {
  return set_item(obj, key, isfinite(value) ? cJSON_CreateNumber(value) : cJSON_CreateNull());
}

sf_status sf_json_set_int(cJSON *obj, const char *key, int64_t value) {
  return set_item(obj, key, cJSON_CreateNumber((double)value));
}

sf_status sf_json_set_string(cJSON *obj, const char *key, const char *value) {
  return set_item(obj, key, value ? cJSON_CreateString(value) : cJSON_CreateNull());
}

sf_status sf_json_set_bool(cJSON *obj, const char *key, bool value) {
  return set_item(obj, key, cJSON_CreateBool(value));
}

sf_status sf_json_set_null(cJSON *obj, const char *key) {
  return set_item(obj, key, cJSON_CreateNull());
}

sf_status sf_json_set_numbers(cJSON *obj, const char *key, const double *values, size_t n) {
  cJSON *array = cJSON_CreateArray();
  if (!array) return SF_ERR_NOMEM;
  for (size_t i = 0; i < n; i++) {
    cJSON *item = isfinite(values[i]) ? cJSON_CreateNumber(values[i]) : cJSON_CreateNull();
    if (!item || !cJSON_AddItemToArray(array, item)) {
      cJSON_Delete(item);
      cJSON_Delete(array);
      return SF_ERR_NOMEM;
    }
  }
  return set_item(obj, key, array);
}

double sf_json_number(const cJSON *obj, const char *key) {
  const cJSON *item = cJSON_GetObjectItemCaseSensitive(obj, key);
  return cJSON_IsNumber(item) ? item->valuedouble : NAN;
}

const char *sf_json_string(const cJSON *obj, const char *key) {
  const cJSON *item = cJSON_GetObjectItemCaseSensitive(obj, key);
  return cJSON_IsString(item) ? item->valuestring : NULL;
}
