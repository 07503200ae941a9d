/* io_util.c — atomic file replacement, mkdir -p, durable rename and exact double
 * formatting shared by every writer of src/io.
 *
 * Durability follows the usual POSIX recipe: write a temporary file in the same
 * directory, fsync(2) it, rename(2) it over the target (atomic within one file system),
 * then fsync the directory so the rename itself survives a crash. Doubles are written
 * with the shortest %.{15,16,17}g that round-trips: 17 significant digits always do
 * for IEEE 754 binary64 (Goldberg 1991, theorem 15), fewer often do and read better. */
#define _POSIX_C_SOURCE 200809L
#include "io/io_util.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/text.h"
#include "siloflow/assert.h"

int sf_io_format_double(char *buf, double v) {
  if (isnan(v)) return snprintf(buf, SF_DOUBLE_CHARS, "nan");
  if (isinf(v)) return snprintf(buf, SF_DOUBLE_CHARS, v > 0 ? "inf" : "-inf");
  int len = 0;
  for (int precision = 15; precision <= 17; precision++) {
    len = snprintf(buf, SF_DOUBLE_CHARS, "%.*g", precision, v);
    if (sf_strtod(buf, NULL) == v) break; /* near DBL_MAX a shorter text overflows */
  }
  /* A program that called setlocale may have a decimal comma: files always use '.'. */
  for (char *c = buf; *c; c++)
    if (*c == ',') *c = '.';
  return len;
}

sf_status sf_io_mkdir_p(const char *path, sf_error *err) {
  char buf[SF_PATH_MAX];
  size_t n = strlen(path);
  if (n == 0 || n >= sizeof buf)
    return sf_error_set(err, SF_ERR_IO, "cannot create directory '%s': path empty or too long",
                        path);
  memcpy(buf, path, n + 1);
  for (size_t i = 1; i <= n; i++) {
    if (buf[i] != '/' && buf[i] != '\0') continue;
    char saved = buf[i];
    buf[i] = '\0';
    if (mkdir(buf, 0777) != 0 && errno != EEXIST)
      return sf_error_set(err, SF_ERR_IO, "cannot create directory '%s': %s", buf, strerror(errno));
    buf[i] = saved;
  }
  struct stat st;
  if (stat(path, &st) != 0)
    return sf_error_set(err, SF_ERR_IO, "cannot create directory '%s': %s", path, strerror(errno));
  if (!S_ISDIR(st.st_mode))
    return sf_error_set(err, SF_ERR_IO, "cannot create directory '%s': %s", path,
                        strerror(ENOTDIR));
  return SF_OK;
}

sf_status sf_io_dirname(const char *path, char *out, size_t size, sf_error *err) {
  const char *slash = strrchr(path, '/');
  if (!slash) {
    if (size < 2) return sf_error_set(err, SF_ERR_IO, "path too long: '%s'", path);
    memcpy(out, ".", 2);
    return SF_OK;
  }
  size_t n = (slash == path) ? 1 : (size_t)(slash - path);
  if (n >= size) return sf_error_set(err, SF_ERR_IO, "path too long: '%s'", path);
  memcpy(out, path, n);
  out[n] = '\0';
  return SF_OK;
}

static const char *file_kind(mode_t m) {
  return S_ISLNK(m)                 ? "a symbolic link"
         : S_ISCHR(m) || S_ISBLK(m) ? "a device node"
         : S_ISFIFO(m)              ? "a FIFO"
         : S_ISSOCK(m)              ? "a socket"
         : S_ISDIR(m)               ? "a directory"
                                    : "not a regular file";
}

sf_status sf_io_check_own_file(const char *path, const char *signature, const char *what,
                               sf_error *err) {
  struct stat st;
  if (lstat(path, &st) != 0) {
    if (errno != ENOENT)
      return sf_error_set(err, SF_ERR_IO, "%s %s: %s", what, path, strerror(errno));
    char dir[SF_PATH_MAX];
    sf_status s = sf_io_dirname(path, dir, sizeof dir, err);
    if (s != SF_OK) return s;
    if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode))
      return sf_error_set(err, SF_ERR_IO, "%s %s: the directory '%s' does not exist", what, path,
                          dir);
    return SF_OK;
  }
  if (!S_ISREG(st.st_mode))
    return sf_error_set(err, SF_ERR_INPUT,
                        "%s %s is %s: siloflow writes only regular files it created; "
                        "give a new file's path",
                        what, path, file_kind(st.st_mode));
  if (!signature || st.st_size == 0) return SF_OK;
  const size_t n = strlen(signature);
  char head[64];
  SF_ASSERT(n <= sizeof head);
  int fd = open(path, O_RDONLY | O_NOFOLLOW | O_NONBLOCK);
  if (fd < 0) return sf_error_set(err, SF_ERR_IO, "%s %s: %s", what, path, strerror(errno));
  ssize_t got = read(fd, head, n);
  close(fd);
  if (got != (ssize_t)n || memcmp(head, signature, n) != 0)
    return sf_error_set(err, SF_ERR_EXISTS,
                        "%s %s exists and is not a file siloflow wrote: not replaced; "
                        "give a new file's path or remove it",
                        what, path);
  return SF_OK;
}

sf_status sf_io_fsync_path(const char *path, sf_error *err) {
  int fd = open(path, O_RDONLY);
  if (fd < 0)
    return sf_error_set(err, SF_ERR_IO, "cannot open '%s' to sync it: %s", path, strerror(errno));
  int rc = fsync(fd);
  int saved = errno;
  close(fd);
  /* Some file systems cannot fsync a directory (EINVAL): the data is as safe as they allow. */
  if (rc != 0 && saved != EINVAL)
    return sf_error_set(err, SF_ERR_IO, "cannot sync '%s' to disk: %s", path, strerror(saved));
  return SF_OK;
}

sf_status sf_io_commit_rename(const char *tmp, const char *path, sf_error *err) {
  sf_status s = sf_io_fsync_path(tmp, err);
  if (s != SF_OK) {
    unlink(tmp);
    return s;
  }
  if (rename(tmp, path) != 0) {
    int saved = errno;
    unlink(tmp);
    return sf_error_set(err, SF_ERR_IO, "cannot rename '%s' to '%s': %s", tmp, path,
                        strerror(saved));
  }
  char dir[SF_PATH_MAX];
  s = sf_io_dirname(path, dir, sizeof dir, err);
  if (s != SF_OK) return s;
  return sf_io_fsync_path(dir, err);
}

sf_status sf_io_read_file(const char *path, char **data, size_t *size, sf_error *err) {
  *data = NULL;
  *size = 0;
  FILE *f = fopen(path, "rb");
  if (!f) return sf_error_set(err, SF_ERR_IO, "cannot open '%s': %s", path, strerror(errno));
  size_t cap = 1 << 16, n = 0;
  char *buf = malloc(cap + 1);
  if (!buf) {
    fclose(f);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory reading '%s'", path);
  }
  for (;;) {
    if (n == cap) {
      char *bigger = realloc(buf, 2 * cap + 1);
      if (!bigger) {
        free(buf);
        fclose(f);
        return sf_error_set(err, SF_ERR_NOMEM, "out of memory reading '%s'", path);
      }
      buf = bigger;
      cap *= 2;
    }
    size_t got = fread(buf + n, 1, cap - n, f);
    n += got;
    if (got == 0) break;
  }
  int failed = ferror(f);
  fclose(f);
  if (failed) {
    free(buf);
    return sf_error_set(err, SF_ERR_IO, "cannot read '%s': %s", path, strerror(EIO));
  }
  buf[n] = '\0';
  *data = buf;
  *size = n;
  return SF_OK;
}

sf_status sf_atomic_open(sf_atomic_file *af, const char *path, sf_error *err) {
  af->f = NULL;
  if (snprintf(af->path, sizeof af->path, "%s", path) >= (int)sizeof af->path ||
      snprintf(af->tmp, sizeof af->tmp, "%s.tmp", path) >= (int)sizeof af->tmp)
    return sf_error_set(err, SF_ERR_IO, "path too long: '%s'", path);
  af->f = fopen(af->tmp, "wb");
  if (!af->f)
    return sf_error_set(err, SF_ERR_IO, "cannot create '%s': %s", af->tmp, strerror(errno));
  return SF_OK;
}

sf_status sf_atomic_commit(sf_atomic_file *af, sf_error *err) {
  if (!af->f) return sf_error_set(err, SF_ERR_IO, "'%s' was not opened", af->tmp);
  int failed = (fflush(af->f) != 0) || ferror(af->f);
  int saved = errno;
  if (fclose(af->f) != 0 && !failed) {
    failed = 1;
    saved = errno;
  }
  af->f = NULL;
  if (failed) {
    unlink(af->tmp);
    return sf_error_set(err, SF_ERR_IO, "cannot write '%s': %s", af->tmp,
                        strerror(saved ? saved : EIO));
  }
  return sf_io_commit_rename(af->tmp, af->path, err);
}

void sf_atomic_abort(sf_atomic_file *af) {
  if (af->f) {
    fclose(af->f);
    af->f = NULL;
    unlink(af->tmp);
  }
}

void sf_io_xml_escape(FILE *f, const char *text) {
  for (const char *c = text; *c; c++) {
    switch (*c) {
      case '&':
        fputs("&amp;", f);
        break;
      case '<':
        fputs("&lt;", f);
        break;
      case '>':
        fputs("&gt;", f);
        break;
      case '"':
        fputs("&quot;", f);
        break;
      case '\'':
        fputs("&apos;", f);
        break;
      default:
        fputc(*c, f);
    }
  }
}
