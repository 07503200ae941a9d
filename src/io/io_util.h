/* io_util.h — internals shared by the writers of src/io (not installed).
 *
 * Atomic replacement of a file: write `<path>.tmp`, flush, fsync, rename onto `<path>`,
 * fsync the directory (POSIX rename(2) replaces the target atomically, so a reader sees
 * either the old file or the complete new one, never a partial file). Exact formatting
 * of doubles: the shortest of %.15g, %.16g, %.17g that strtod reads back to the same
 * bits (17 significant digits always suffice for IEEE 754 binary64). */
#ifndef SF_IO_UTIL_H
#define SF_IO_UTIL_H

#include <stdbool.h>
#include <stdio.h>

#include "io/rundir.h"
#include "siloflow/status.h"

/* Room for one formatted double ("-1.2345678901234567e-308" and NUL). */
#define SF_DOUBLE_CHARS 32

/* Writes v into buf (SF_DOUBLE_CHARS bytes) so that strtod reads back exactly v; NaN
 * and infinities are written as "nan", "inf", "-inf". Always uses '.' as the decimal
 * point. Returns the length. */
int sf_io_format_double(char *buf, double v);

/* Creates directory path and its missing parents (mode 0777 & ~umask). */
sf_status sf_io_mkdir_p(const char *path, sf_error *err);
/* Writes the directory part of path into out ("." when path has no '/'). */
sf_status sf_io_dirname(const char *path, char *out, size_t size, sf_error *err);
/* fsyncs the file or directory at path (SF_ERR_IO on failure). */
sf_status sf_io_fsync_path(const char *path, sf_error *err);
/* fsyncs tmp, renames it onto path and fsyncs path's directory; on failure tmp is
 * removed and SF_ERR_IO names both paths. */
sf_status sf_io_commit_rename(const char *tmp, const char *path, sf_error *err);
/* Reads a whole file into a NUL-terminated buffer (*data, free() it); *size excludes
 * the NUL. */
sf_status sf_io_read_file(const char *path, char **data, size_t *size, sf_error *err);

/* Whether the program may write (create or replace) the file at path: SF_OK when nothing is
 * there and its directory exists, or when a regular file (not a symbolic link) is there that
 * is empty or begins with `signature` (what siloflow writes into such a file; NULL: any
 * regular file). Otherwise, with `what` (e.g. "--progress-file") in the message:
 * SF_ERR_INPUT for a symbolic link, a device node, a FIFO, a socket or a directory;
 * SF_ERR_EXISTS for another file; SF_ERR_IO for a missing directory or a path that cannot
 * be examined. */
sf_status sf_io_check_own_file(const char *path, const char *signature, const char *what,
                               sf_error *err);

/* A file being written for atomic replacement. */
typedef struct sf_atomic_file {
  FILE *f; /* write through this */
  char path[SF_PATH_MAX];
  char tmp[SF_PATH_MAX + 8];
} sf_atomic_file;

/* Opens `<path>.tmp` for writing (binary mode). */
sf_status sf_atomic_open(sf_atomic_file *af, const char *path, sf_error *err);
/* Checks for write errors, closes, fsyncs and renames onto the final path. On failure
 * the temporary file is removed and the final path is untouched. */
sf_status sf_atomic_commit(sf_atomic_file *af, sf_error *err);
/* Closes and removes the temporary file (the final path is untouched). */
void sf_atomic_abort(sf_atomic_file *af);

/* Appends text to an XML attribute value with &, <, >, " and ' escaped. */
void sf_io_xml_escape(FILE *f, const char *text);

#endif
