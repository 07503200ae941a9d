/* rundir.c — default run-directory names and the NEW / FORCE / RESUME policy of
 * docs/outputs.md ("an existing non-empty DIR is never overwritten silently").
 *
 * Every run leaves the marker file SF_RUNDIR_MARKER in its directory and holds an flock(2)
 * on it for its whole life, so two runs never write into one directory. FORCE empties a
 * directory only when it carries that marker (or is empty), and then removes only the names
 * a run writes, so a mistyped `-o ~` cannot wipe a home directory and a user's file beside a
 * run survives. Removal walks the tree with lstat(2) and never follows symbolic links. */
#define _POSIX_C_SOURCE 200809L
#include "io/rundir.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "io/io_util.h"

sf_status sf_path_join(char *out, size_t size, const char *dir, const char *name, sf_error *err) {
  size_t n = strlen(dir);
  const char *sep = (n > 0 && dir[n - 1] == '/') ? "" : "/";
  int len = snprintf(out, size, "%s%s%s", dir, sep, name);
  if (len < 0 || (size_t)len >= size)
    return sf_error_set(err, SF_ERR_IO, "path too long: '%s%s%s'", dir, sep, name);
  return SF_OK;
}

sf_status sf_rundir_name_at(const char *case_name, int64_t unix_seconds, char *buffer, size_t size,
                            sf_error *err) {
  const char *base = strrchr(case_name, '/');
  base = base ? base + 1 : case_name;
  size_t n = strlen(base);
  if (n > 4 && strcmp(base + n - 4, ".ini") == 0) n -= 4;
  if (n == 0)
    return sf_error_set(err, SF_ERR_INPUT, "cannot name a run directory after case '%s'",
                        case_name);
  char clean[256];
  if (n >= sizeof clean) n = sizeof clean - 1;
  for (size_t i = 0; i < n; i++) {
    char c = base[i];
    bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
              c == '.' || c == '_' || c == '-';
    clean[i] = ok ? c : '_';
  }
  clean[n] = '\0';
  time_t t = (time_t)unix_seconds;
  struct tm tm_utc;
  if (!gmtime_r(&t, &tm_utc))
    return sf_error_set(err, SF_ERR_INPUT, "time %lld out of range", (long long)unix_seconds);
  char stamp[32];
  strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &tm_utc);
  int len = snprintf(buffer, size, "runs/%s-%s", clean, stamp);
  if (len < 0 || (size_t)len >= size)
    return sf_error_set(err, SF_ERR_INPUT, "run directory name for case '%s' too long", case_name);
  return SF_OK;
}

sf_status sf_rundir_default_name(const char *case_name, char *buffer, size_t size, sf_error *err) {
  return sf_rundir_name_at(case_name, (int64_t)time(NULL), buffer, size, err);
}

/* 1 if the directory has no entries besides . and .., 0 if it has, -1 on error. */
static int dir_is_empty(const char *path) {
  DIR *d = opendir(path);
  if (!d) return -1;
  int empty = 1;
  struct dirent *e;
  while ((e = readdir(d)) != NULL) {
    if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0 &&
        strcmp(e->d_name, SF_RUNDIR_MARKER) != 0) {
      empty = 0;
      break;
    }
  }
  closedir(d);
  return empty;
}

static bool has_entry(const char *dir, const char *name) {
  char p[SF_PATH_MAX];
  struct stat st;
  return sf_path_join(p, sizeof p, dir, name, NULL) == SF_OK && lstat(p, &st) == 0;
}

/* The names a run writes at the top of its directory (docs/outputs.md, "Files in the run
 * directory"); FORCE removes these (and their `.tmp` files) and nothing else. */
static const char *const run_files[] = {
    "case.ini",     "summary.json", "flow.csv",      "outlet.csv",       "surface.csv",
    "stagnant.csv", "fields.pvd",   "particles.pvd", "force_chains.pvd", "checkpoint.h5",
    "log.txt",      "fields",       "particles",     "figures"};

static bool is_run_file(const char *name) {
  size_t n = strlen(name);
  if (n > 4 && strcmp(name + n - 4, ".tmp") == 0) n -= 4;
  for (size_t k = 0; k < sizeof run_files / sizeof run_files[0]; k++)
    if (strlen(run_files[k]) == n && strncmp(run_files[k], name, n) == 0) return true;
  return false;
}

static bool same_dir(const char *a, const char *b) {
  struct stat sa, sb;
  return stat(a, &sa) == 0 && stat(b, &sb) == 0 && S_ISDIR(sa.st_mode) && sa.st_dev == sb.st_dev &&
         sa.st_ino == sb.st_ino;
}

bool sf_rundir_is_run_path(const char *run_dir, const char *path) {
  char dir[SF_PATH_MAX], parent[SF_PATH_MAX];
  if (sf_io_dirname(path, dir, sizeof dir, NULL) != SF_OK) return false;
  const char *slash = strrchr(path, '/');
  const char *base = slash ? slash + 1 : path;
  if (same_dir(dir, run_dir)) return is_run_file(base) || strcmp(base, SF_RUNDIR_MARKER) == 0;
  /* inside a sub-folder the run fills */
  const char *dslash = strrchr(dir, '/');
  const char *dbase = dslash ? dslash + 1 : dir;
  if (strcmp(dbase, "fields") != 0 && strcmp(dbase, "particles") != 0 &&
      strcmp(dbase, "figures") != 0)
    return false;
  if (sf_io_dirname(dir, parent, sizeof parent, NULL) != SF_OK) return false;
  return same_dir(parent, run_dir);
}

static bool any_entry(const char *name) {
  return strcmp(name, ".") != 0 && strcmp(name, "..") != 0;
}

/* Removes the entries of dir that `selected` names (whole trees for directories, depth first,
 * without following links); dir itself stays. */
static sf_status remove_entries(const char *dir, int depth, bool (*selected)(const char *name),
                                sf_error *err) {
  if (depth > 64)
    return sf_error_set(err, SF_ERR_IO, "cannot empty '%s': directory tree too deep", dir);
  DIR *d = opendir(dir);
  if (!d)
    return sf_error_set(err, SF_ERR_IO, "cannot open directory '%s': %s", dir, strerror(errno));
  sf_status s = SF_OK;
  struct dirent *e;
  char child[SF_PATH_MAX];
  while (s == SF_OK && (e = readdir(d)) != NULL) {
    if (!selected(e->d_name)) continue;
    s = sf_path_join(child, sizeof child, dir, e->d_name, err);
    if (s != SF_OK) break;
    struct stat st;
    if (lstat(child, &st) != 0) {
      s = sf_error_set(err, SF_ERR_IO, "cannot inspect '%s': %s", child, strerror(errno));
    } else if (S_ISDIR(st.st_mode)) {
      s = remove_entries(child, depth + 1, any_entry, err);
      if (s == SF_OK && rmdir(child) != 0)
        s = sf_error_set(err, SF_ERR_IO, "cannot remove directory '%s': %s", child,
                         strerror(errno));
    } else if (unlink(child) != 0) {
      s = sf_error_set(err, SF_ERR_IO, "cannot remove '%s': %s", child, strerror(errno));
    }
  }
  closedir(d);
  return s;
}

/* Creates (if needed) and locks the marker of run directory path; the descriptor in *fd. */
static sf_status lock_marker(const char *path, int *fd, sf_error *err) {
  char marker[SF_PATH_MAX];
  sf_status s = sf_path_join(marker, sizeof marker, path, SF_RUNDIR_MARKER, err);
  if (s != SF_OK) return s;
  int f = open(marker, O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0666);
  if (f < 0) return sf_error_set(err, SF_ERR_IO, "cannot create '%s': %s", marker, strerror(errno));
  struct stat st;
  if (fstat(f, &st) != 0 || !S_ISREG(st.st_mode)) {
    close(f);
    return sf_error_set(err, SF_ERR_IO, "'%s' is not a regular file", marker);
  }
  if (flock(f, LOCK_EX | LOCK_NB) != 0) {
    int saved = errno;
    close(f);
    if (saved == EWOULDBLOCK)
      return sf_error_set(
          err, SF_ERR_IO,
          "run directory '%s' is in use by another siloflow run (it holds the lock on %s); "
          "wait for it to end or choose another directory with -o",
          path, marker);
    return sf_error_set(err, SF_ERR_IO, "cannot lock '%s': %s", marker, strerror(saved));
  }
  if (st.st_size == 0) {
    static const char text[] =
        "siloflow run directory: the running siloflow holds an flock on this file\n";
    if (write(f, text, sizeof text - 1) != (ssize_t)(sizeof text - 1)) {
      int saved = errno;
      close(f);
      return sf_error_set(err, SF_ERR_IO, "cannot write '%s': %s", marker,
                          strerror(saved ? saved : EIO));
    }
  }
  *fd = f;
  return SF_OK;
}

void sf_rundir_unlock(int *lock_fd) {
  if (!lock_fd || *lock_fd < 0) return;
  close(*lock_fd);
  *lock_fd = -1;
}

sf_status sf_rundir_open(const char *path, sf_rundir_mode mode, int *lock_fd, sf_error *err) {
  *lock_fd = -1;
  if (!path || !*path) return sf_error_set(err, SF_ERR_INPUT, "empty run directory name");
  struct stat st;
  bool exists = (stat(path, &st) == 0);
  if (!exists && errno != ENOENT)
    return sf_error_set(err, SF_ERR_IO, "cannot inspect run directory '%s': %s", path,
                        strerror(errno));
  if (exists && !S_ISDIR(st.st_mode))
    return sf_error_set(err, SF_ERR_IO, "run directory '%s': %s", path, strerror(ENOTDIR));

  if (mode == SF_RUNDIR_RESUME) {
    if (!exists)
      return sf_error_set(err, SF_ERR_INPUT, "nothing to resume: run directory '%s' does not exist",
                          path);
    char ck[SF_PATH_MAX];
    sf_status s = sf_path_join(ck, sizeof ck, path, "checkpoint.h5", err);
    if (s != SF_OK) return s;
    if (stat(ck, &st) != 0 || !S_ISREG(st.st_mode)) {
      char summary[SF_PATH_MAX];
      if (sf_path_join(summary, sizeof summary, path, "summary.json", NULL) == SF_OK &&
          stat(summary, &st) == 0)
        return sf_error_set(
            err, SF_ERR_INPUT,
            "nothing to resume: the run in '%s' has finished (summary.json) and its "
            "checkpoint.h5 was removed, as a finished run's is unless "
            "output.keep_checkpoint = true; start a new run (-o another directory, "
            "or --force)",
            path);
      return sf_error_set(err, SF_ERR_INPUT, "nothing to resume: '%s' has no checkpoint.h5", path);
    }
    return lock_marker(path, lock_fd, err);
  }
  if (!exists) {
    sf_status s = sf_io_mkdir_p(path, err);
    return s == SF_OK ? lock_marker(path, lock_fd, err) : s;
  }

  int empty = dir_is_empty(path);
  if (empty < 0)
    return sf_error_set(err, SF_ERR_IO, "cannot read run directory '%s': %s", path,
                        strerror(errno));
  if (!empty && mode == SF_RUNDIR_NEW)
    return sf_error_set(err, SF_ERR_EXISTS,
                        "run directory '%s' exists and is not empty: use --force to overwrite it, "
                        "--resume to continue its run, or -o to choose another directory",
                        path);
  if (!empty && !has_entry(path, SF_RUNDIR_MARKER))
    return sf_error_set(err, SF_ERR_EXISTS,
                        "refusing to empty '%s': it does not look like a siloflow run directory "
                        "(no %s, the marker every run leaves); choose another directory with -o",
                        path, SF_RUNDIR_MARKER);
  sf_status s = lock_marker(path, lock_fd, err);
  /* the run's files at the top; whole trees for fields/, particles/, figures/ */
  if (s == SF_OK && !empty) s = remove_entries(path, 0, is_run_file, err);
  if (s != SF_OK) sf_rundir_unlock(lock_fd);
  return s;
}

sf_status sf_rundir_prepare(const char *path, sf_rundir_mode mode, sf_error *err) {
  int fd = -1;
  sf_status s = sf_rundir_open(path, mode, &fd, err);
  sf_rundir_unlock(&fd);
  return s;
}

sf_status sf_rundir_subdir(const char *run_dir, const char *name, char *out, size_t size,
                           sf_error *err) {
  char p[SF_PATH_MAX];
  sf_status s = sf_path_join(p, sizeof p, run_dir, name, err);
  if (s != SF_OK) return s;
  s = sf_io_mkdir_p(p, err);
  if (s != SF_OK) return s;
  if (out) {
    if (strlen(p) >= size) return sf_error_set(err, SF_ERR_IO, "path too long: '%s'", p);
    memcpy(out, p, strlen(p) + 1);
  }
  return SF_OK;
}

sf_status sf_mkdir_p(const char *path, sf_error *err) {
  return sf_io_mkdir_p(path, err);
}
