/* checkpoint.c — HDF5 checkpoints (HDF5 1.10 C API): write to `<path>.tmp`, commit by
 * fsync + rename; read back with name, length and type checks.
 *
 * Each non-empty dataset is chunked (at most 2^20 elements, 8 MiB of doubles, per
 * chunk) with the Fletcher-32 filter, so HDF5 verifies a checksum of every chunk it
 * reads and a flipped byte fails the read instead of restarting from wrong data.
 * The file is closed with H5F_CLOSE_STRONG so that closing really releases it before
 * the fsync and rename. HDF5 failures are turned into SF_ERR_IO with the innermost
 * message of HDF5's error stack; its default printing to stderr is switched off.
 *
 * A checkpoint is built in memory (HDF5's core driver, no backing store) and its image is
 * written to `<path>.tmp` by sf_atomic_file at the commit: HDF5 itself never writes to
 * disk, so a full disk or any other write failure is met by our own write, close and fsync
 * (SF_ERR_IO) and never by H5Fclose. An HDF5 file whose close failed stays open inside
 * HDF5, whose clean-up at exit then crashed on it (SIGSEGV after the error message). */
#define _POSIX_C_SOURCE 200809L
#include "siloflow/checkpoint.h"

#include <errno.h>
#include <hdf5.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "io/io_util.h"

#define CHUNK_MAX_ELEMENTS ((hsize_t)1 << 20)

struct sf_checkpoint_writer {
  hid_t file;         /* in memory (core driver) */
  sf_atomic_file out; /* <path>.tmp, renamed onto <path> at the commit */
  char path[SF_PATH_MAX];
};

/* The in-memory file grows by this much at a time. */
#define CORE_INCREMENT ((size_t)1 << 20)

struct sf_checkpoint_reader {
  hid_t file;
  char path[SF_PATH_MAX];
  size_t count, capacity;
  char **names;
};

/* HDF5 prints its error stack on stderr by default; library code never prints. */
static void h5_quiet(void) {
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
}

typedef struct h5_message {
  char text[256];
} h5_message;

static herr_t keep_innermost(unsigned n, const H5E_error2_t *e, void *data) {
  h5_message *m = data;
  if (n == 0 && e->desc) snprintf(m->text, sizeof m->text, "%s", e->desc);
  return 0;
}

/* sf_error_set with ": <HDF5's innermost message>" appended when there is one. */
static sf_status h5_fail(sf_error *err, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static sf_status h5_fail(sf_error *err, const char *fmt, ...) {
  h5_message m = {{0}};
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, keep_innermost, &m);
  H5Eclear2(H5E_DEFAULT);
  char what[768];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(what, sizeof what, fmt, ap);
  va_end(ap);
  if (m.text[0]) return sf_error_set(err, SF_ERR_IO, "%s: %s", what, m.text);
  return sf_error_set(err, SF_ERR_IO, "%s", what);
}

static hid_t strong_close_fapl(void) {
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (fapl >= 0) H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG);
  return fapl;
}

sf_status sf_checkpoint_create(sf_checkpoint_writer **out, const char *path, sf_error *err) {
  h5_quiet();
  *out = NULL;
  sf_checkpoint_writer *w = calloc(1, sizeof *w);
  if (!w) return sf_error_set(err, SF_ERR_NOMEM, "out of memory creating checkpoint '%s'", path);
  if (snprintf(w->path, sizeof w->path, "%s", path) >= (int)sizeof w->path) {
    free(w);
    return sf_error_set(err, SF_ERR_IO, "checkpoint path too long: '%s'", path);
  }
  sf_status s = sf_atomic_open(&w->out, path, err);
  if (s != SF_OK) {
    free(w);
    return s;
  }
  hid_t fapl = strong_close_fapl();
  if (fapl >= 0 && H5Pset_fapl_core(fapl, CORE_INCREMENT, 0) < 0) {
    H5Pclose(fapl);
    fapl = -1;
  }
  w->file = fapl < 0 ? -1 : H5Fcreate(w->out.tmp, H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  if (fapl >= 0) H5Pclose(fapl);
  if (w->file < 0) {
    s = h5_fail(err, "cannot create checkpoint '%s' in memory", w->path);
    sf_atomic_abort(&w->out);
    free(w);
    return s;
  }
  *out = w;
  return SF_OK;
}

static sf_status write_dataset(sf_checkpoint_writer *w, const char *name, hid_t file_type,
                               hid_t mem_type, const void *values, size_t n, sf_error *err) {
  h5_quiet();
  if (!name || !*name)
    return sf_error_set(err, SF_ERR_IO, "checkpoint '%s': empty dataset name", w->path);
  hsize_t dims = (hsize_t)n;
  hid_t space = H5Screate_simple(1, &dims, NULL);
  hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  sf_status s = SF_OK;
  if (space < 0 || lcpl < 0 || dcpl < 0 || H5Pset_create_intermediate_group(lcpl, 1) < 0) {
    s = h5_fail(err, "checkpoint '%s': cannot prepare dataset '%s'", w->path, name);
  } else if (n > 0) {
    hsize_t chunk = dims < CHUNK_MAX_ELEMENTS ? dims : CHUNK_MAX_ELEMENTS;
    if (H5Pset_chunk(dcpl, 1, &chunk) < 0 || H5Pset_fletcher32(dcpl) < 0)
      s = h5_fail(err, "checkpoint '%s': cannot set up dataset '%s'", w->path, name);
  }
  hid_t ds = -1;
  if (s == SF_OK) {
    ds = H5Dcreate2(w->file, name, file_type, space, lcpl, dcpl, H5P_DEFAULT);
    if (ds < 0) s = h5_fail(err, "checkpoint '%s': cannot create dataset '%s'", w->path, name);
  }
  if (s == SF_OK && n > 0 && H5Dwrite(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values) < 0)
    s = h5_fail(err, "checkpoint '%s': cannot write dataset '%s'", w->path, name);
  if (ds >= 0) H5Dclose(ds);
  if (dcpl >= 0) H5Pclose(dcpl);
  if (lcpl >= 0) H5Pclose(lcpl);
  if (space >= 0) H5Sclose(space);
  return s;
}

sf_status sf_checkpoint_write_double(sf_checkpoint_writer *w, const char *name,
                                     const double *values, size_t n, sf_error *err) {
  return write_dataset(w, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values, n, err);
}

sf_status sf_checkpoint_write_int32(sf_checkpoint_writer *w, const char *name,
                                    const int32_t *values, size_t n, sf_error *err) {
  return write_dataset(w, name, H5T_STD_I32LE, H5T_NATIVE_INT32, values, n, err);
}

sf_status sf_checkpoint_write_int64(sf_checkpoint_writer *w, const char *name,
                                    const int64_t *values, size_t n, sf_error *err) {
  return write_dataset(w, name, H5T_STD_I64LE, H5T_NATIVE_INT64, values, n, err);
}

sf_status sf_checkpoint_write_bytes(sf_checkpoint_writer *w, const char *name, const void *bytes,
                                    size_t n, sf_error *err) {
  return write_dataset(w, name, H5T_STD_U8LE, H5T_NATIVE_UINT8, bytes, n, err);
}

static sf_status write_attribute(sf_checkpoint_writer *w, const char *name, hid_t file_type,
                                 hid_t mem_type, const void *value, sf_error *err) {
  h5_quiet();
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t attr =
      space < 0 ? -1 : H5Acreate2(w->file, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT);
  sf_status s = SF_OK;
  if (attr < 0)
    s = h5_fail(err, "checkpoint '%s': cannot create attribute '%s'", w->path, name);
  else if (H5Awrite(attr, mem_type, value) < 0)
    s = h5_fail(err, "checkpoint '%s': cannot write attribute '%s'", w->path, name);
  if (attr >= 0) H5Aclose(attr);
  if (space >= 0) H5Sclose(space);
  return s;
}

sf_status sf_checkpoint_set_double(sf_checkpoint_writer *w, const char *name, double value,
                                   sf_error *err) {
  return write_attribute(w, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value, err);
}

sf_status sf_checkpoint_set_int64(sf_checkpoint_writer *w, const char *name, int64_t value,
                                  sf_error *err) {
  return write_attribute(w, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value, err);
}

sf_status sf_checkpoint_set_string(sf_checkpoint_writer *w, const char *name, const char *value,
                                   sf_error *err) {
  h5_quiet();
  hid_t type = H5Tcopy(H5T_C_S1);
  if (type < 0 || H5Tset_size(type, strlen(value) + 1) < 0 ||
      H5Tset_strpad(type, H5T_STR_NULLTERM) < 0) {
    if (type >= 0) H5Tclose(type);
    return h5_fail(err, "checkpoint '%s': cannot create string attribute '%s'", w->path, name);
  }
  sf_status s = write_attribute(w, name, type, type, value, err);
  H5Tclose(type);
  return s;
}

/* The image of the in-memory file; caller owns *image (free()). */
static sf_status file_image(sf_checkpoint_writer *w, void **image, size_t *size, sf_error *err) {
  *image = NULL;
  *size = 0;
  if (H5Fflush(w->file, H5F_SCOPE_GLOBAL) < 0)
    return h5_fail(err, "checkpoint '%s': cannot flush", w->path);
  ssize_t n = H5Fget_file_image(w->file, NULL, 0);
  if (n < 0) return h5_fail(err, "checkpoint '%s': cannot take the file image", w->path);
  void *buf = malloc(n > 0 ? (size_t)n : 1);
  if (!buf)
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory writing checkpoint '%s' (%zd bytes)",
                        w->path, n);
  if (H5Fget_file_image(w->file, buf, (size_t)n) != n) {
    free(buf);
    return h5_fail(err, "checkpoint '%s': cannot take the file image", w->path);
  }
  *image = buf;
  *size = (size_t)n;
  return SF_OK;
}

sf_status sf_checkpoint_commit(sf_checkpoint_writer **wp, sf_error *err) {
  h5_quiet();
  sf_checkpoint_writer *w = *wp;
  *wp = NULL;
  void *image = NULL;
  size_t size = 0;
  sf_status s = file_image(w, &image, &size, err);
  /* in memory: the close frees the file and cannot meet a write failure */
  if (H5Fclose(w->file) < 0 && s == SF_OK)
    s = h5_fail(err, "cannot close checkpoint '%s'", w->path);
  if (s == SF_OK && size > 0 && fwrite(image, 1, size, w->out.f) != size) {
    int saved = errno;
    s = sf_error_set(err, SF_ERR_IO, "cannot write checkpoint '%s': %s", w->out.tmp,
                     strerror(saved ? saved : EIO));
  }
  free(image);
  if (s == SF_OK)
    s = sf_atomic_commit(&w->out, err);
  else
    sf_atomic_abort(&w->out);
  free(w);
  return s;
}

void sf_checkpoint_abort(sf_checkpoint_writer **wp) {
  if (!wp || !*wp) return;
  h5_quiet();
  sf_checkpoint_writer *w = *wp;
  *wp = NULL;
  H5Fclose(w->file);
  sf_atomic_abort(&w->out);
  free(w);
}

/* ---- reading ---- */

static herr_t collect_dataset(hid_t group, const char *name, const H5L_info_t *info, void *data) {
  sf_checkpoint_reader *r = data;
  if (info->type != H5L_TYPE_HARD) return 0;
  hid_t obj = H5Oopen(group, name, H5P_DEFAULT);
  if (obj < 0) return -1;
  H5I_type_t kind = H5Iget_type(obj);
  H5Oclose(obj);
  if (kind != H5I_DATASET) return 0;
  if (r->count == r->capacity) {
    size_t capacity = r->capacity ? 2 * r->capacity : 16;
    char **bigger = realloc(r->names, capacity * sizeof *bigger);
    if (!bigger) return -1;
    r->names = bigger;
    r->capacity = capacity;
  }
  size_t len = strlen(name);
  r->names[r->count] = malloc(len + 1);
  if (!r->names[r->count]) return -1;
  memcpy(r->names[r->count], name, len + 1);
  r->count++;
  return 0;
}

sf_status sf_checkpoint_open(sf_checkpoint_reader **out, const char *path, sf_error *err) {
  h5_quiet();
  *out = NULL;
  struct stat st;
  if (stat(path, &st) != 0)
    return sf_error_set(err, SF_ERR_IO, "cannot open checkpoint '%s': %s", path, strerror(errno));
  if (!S_ISREG(st.st_mode))
    return sf_error_set(err, SF_ERR_IO, "checkpoint '%s' is not a regular file", path);
  sf_checkpoint_reader *r = calloc(1, sizeof *r);
  if (!r) return sf_error_set(err, SF_ERR_NOMEM, "out of memory opening checkpoint '%s'", path);
  snprintf(r->path, sizeof r->path, "%s", path);
  hid_t fapl = strong_close_fapl();
  r->file = H5Fopen(path, H5F_ACC_RDONLY, fapl);
  H5Pclose(fapl);
  if (r->file < 0) {
    sf_status s =
        h5_fail(err, "'%s' is not a readable checkpoint (truncated, corrupt or not HDF5)", path);
    free(r);
    return s;
  }
  if (H5Lvisit(r->file, H5_INDEX_NAME, H5_ITER_INC, collect_dataset, r) < 0) {
    sf_status s = h5_fail(err, "cannot list the datasets of checkpoint '%s'", path);
    sf_checkpoint_close(&r);
    return s;
  }
  *out = r;
  return SF_OK;
}

void sf_checkpoint_close(sf_checkpoint_reader **rp) {
  if (!rp || !*rp) return;
  sf_checkpoint_reader *r = *rp;
  *rp = NULL;
  h5_quiet();
  if (r->file >= 0) H5Fclose(r->file);
  for (size_t i = 0; i < r->count; i++) free(r->names[i]);
  free(r->names);
  free(r);
}

size_t sf_checkpoint_count(const sf_checkpoint_reader *r) {
  return r->count;
}

const char *sf_checkpoint_file(const sf_checkpoint_reader *r) {
  return r->path;
}

const char *sf_checkpoint_name(const sf_checkpoint_reader *r, size_t i) {
  return i < r->count ? r->names[i] : NULL;
}

bool sf_checkpoint_has(const sf_checkpoint_reader *r, const char *name) {
  for (size_t i = 0; i < r->count; i++)
    if (strcmp(r->names[i], name) == 0) return true;
  return false;
}

sf_status sf_checkpoint_length(const sf_checkpoint_reader *r, const char *name, size_t *n,
                               sf_error *err) {
  h5_quiet();
  *n = 0;
  if (!sf_checkpoint_has(r, name))
    return sf_error_set(err, SF_ERR_IO, "checkpoint '%s' has no dataset '%s'", r->path, name);
  hid_t ds = H5Dopen2(r->file, name, H5P_DEFAULT);
  if (ds < 0) return h5_fail(err, "checkpoint '%s': cannot open dataset '%s'", r->path, name);
  hid_t space = H5Dget_space(ds);
  hssize_t points = space < 0 ? -1 : H5Sget_simple_extent_npoints(space);
  if (space >= 0) H5Sclose(space);
  H5Dclose(ds);
  if (points < 0) return h5_fail(err, "checkpoint '%s': cannot size dataset '%s'", r->path, name);
  *n = (size_t)points;
  return SF_OK;
}

/* True if the stored type is of class cls, size bytes and (for integers) signedness sign. */
static bool type_matches(hid_t type, H5T_class_t cls, size_t size, H5T_sign_t sign) {
  if (H5Tget_class(type) != cls || H5Tget_size(type) != size) return false;
  return cls != H5T_INTEGER || H5Tget_sign(type) == sign;
}

static sf_status read_dataset(sf_checkpoint_reader *r, const char *name, H5T_class_t cls,
                              size_t size, H5T_sign_t sign, const char *type_name, hid_t mem_type,
                              void *values, size_t n, sf_error *err) {
  size_t stored;
  sf_status s = sf_checkpoint_length(r, name, &stored, err);
  if (s != SF_OK) return s;
  if (stored != n)
    return sf_error_set(err, SF_ERR_IO,
                        "checkpoint '%s': dataset '%s' has %zu elements, expected %zu", r->path,
                        name, stored, n);
  hid_t ds = H5Dopen2(r->file, name, H5P_DEFAULT);
  if (ds < 0) return h5_fail(err, "checkpoint '%s': cannot open dataset '%s'", r->path, name);
  hid_t type = H5Dget_type(ds);
  if (type < 0 || !type_matches(type, cls, size, sign)) {
    s = sf_error_set(err, SF_ERR_IO, "checkpoint '%s': dataset '%s' is not of type %s", r->path,
                     name, type_name);
  } else if (n > 0 && H5Dread(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values) < 0) {
    s = h5_fail(err, "checkpoint '%s': cannot read dataset '%s' (corrupt file?)", r->path, name);
  }
  if (type >= 0) H5Tclose(type);
  H5Dclose(ds);
  return s;
}

sf_status sf_checkpoint_read_double(sf_checkpoint_reader *r, const char *name, double *values,
                                    size_t n, sf_error *err) {
  return read_dataset(r, name, H5T_FLOAT, 8, H5T_SGN_ERROR, "double", H5T_NATIVE_DOUBLE, values, n,
                      err);
}

sf_status sf_checkpoint_read_int32(sf_checkpoint_reader *r, const char *name, int32_t *values,
                                   size_t n, sf_error *err) {
  return read_dataset(r, name, H5T_INTEGER, 4, H5T_SGN_2, "int32", H5T_NATIVE_INT32, values, n,
                      err);
}

sf_status sf_checkpoint_read_int64(sf_checkpoint_reader *r, const char *name, int64_t *values,
                                   size_t n, sf_error *err) {
  return read_dataset(r, name, H5T_INTEGER, 8, H5T_SGN_2, "int64", H5T_NATIVE_INT64, values, n,
                      err);
}

sf_status sf_checkpoint_read_bytes(sf_checkpoint_reader *r, const char *name, void *bytes, size_t n,
                                   sf_error *err) {
  return read_dataset(r, name, H5T_INTEGER, 1, H5T_SGN_NONE, "uint8", H5T_NATIVE_UINT8, bytes, n,
                      err);
}

/* Opens root attribute name and checks its class; SF_ERR_IO if missing or of another class. */
static sf_status open_attribute(sf_checkpoint_reader *r, const char *name, H5T_class_t cls,
                                const char *type_name, hid_t *attr, hid_t *type, sf_error *err) {
  h5_quiet();
  htri_t exists = H5Aexists(r->file, name);
  if (exists <= 0)
    return sf_error_set(err, SF_ERR_IO, "checkpoint '%s' has no attribute '%s'", r->path, name);
  *attr = H5Aopen(r->file, name, H5P_DEFAULT);
  if (*attr < 0) return h5_fail(err, "checkpoint '%s': cannot open attribute '%s'", r->path, name);
  *type = H5Aget_type(*attr);
  if (*type < 0 || H5Tget_class(*type) != cls) {
    if (*type >= 0) H5Tclose(*type);
    H5Aclose(*attr);
    return sf_error_set(err, SF_ERR_IO, "checkpoint '%s': attribute '%s' is not of type %s",
                        r->path, name, type_name);
  }
  return SF_OK;
}

static sf_status read_number_attribute(sf_checkpoint_reader *r, const char *name, H5T_class_t cls,
                                       size_t size, const char *type_name, hid_t mem_type,
                                       void *value, sf_error *err) {
  hid_t attr = -1, type = -1;
  sf_status s = open_attribute(r, name, cls, type_name, &attr, &type, err);
  if (s != SF_OK) return s;
  if (!type_matches(type, cls, size, H5T_SGN_2))
    s = sf_error_set(err, SF_ERR_IO, "checkpoint '%s': attribute '%s' is not of type %s", r->path,
                     name, type_name);
  else if (H5Aread(attr, mem_type, value) < 0)
    s = h5_fail(err, "checkpoint '%s': cannot read attribute '%s'", r->path, name);
  H5Tclose(type);
  H5Aclose(attr);
  return s;
}

sf_status sf_checkpoint_get_double(sf_checkpoint_reader *r, const char *name, double *value,
                                   sf_error *err) {
  return read_number_attribute(r, name, H5T_FLOAT, 8, "double", H5T_NATIVE_DOUBLE, value, err);
}

sf_status sf_checkpoint_get_int64(sf_checkpoint_reader *r, const char *name, int64_t *value,
                                  sf_error *err) {
  return read_number_attribute(r, name, H5T_INTEGER, 8, "int64", H5T_NATIVE_INT64, value, err);
}

sf_status sf_checkpoint_get_string(sf_checkpoint_reader *r, const char *name, char *buffer,
                                   size_t size, sf_error *err) {
  hid_t attr = -1, type = -1;
  sf_status s = open_attribute(r, name, H5T_STRING, "string", &attr, &type, err);
  if (s != SF_OK) return s;
  if (H5Tis_variable_str(type) > 0) {
    s = sf_error_set(err, SF_ERR_IO, "checkpoint '%s': attribute '%s' is a variable-length string",
                     r->path, name);
  } else {
    size_t len = H5Tget_size(type);
    char *text = malloc(len + 1);
    if (!text) {
      s = sf_error_set(err, SF_ERR_NOMEM, "out of memory reading attribute '%s'", name);
    } else if (H5Aread(attr, type, text) < 0) {
      s = h5_fail(err, "checkpoint '%s': cannot read attribute '%s'", r->path, name);
    } else {
      text[len] = '\0';
      size_t used = strlen(text);
      if (used + 1 > size)
        s = sf_error_set(
            err, SF_ERR_IO,
            "checkpoint '%s': attribute '%s' (%zu characters) does not fit in %zu bytes", r->path,
            name, used, size);
      else
        memcpy(buffer, text, used + 1);
    }
    free(text);
  }
  H5Tclose(type);
  H5Aclose(attr);
  return s;
}
