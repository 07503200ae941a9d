/* test_io_checkpoint.c — HDF5 checkpoints: bit-exact round trips, name/size/type
 * checks, missing/truncated/corrupted files, and the write-to-temp-then-rename rule
 * (including a writer process killed before its commit). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fcntl.h>
#include <float.h>
#include <signal.h>
#include <stdint.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "sf_test.h"
#include "siloflow/checkpoint.h"
#include "siloflow/rng.h"
#include "test_io_util.h"

static char scratch[1024];

enum { NV = 1000 };

static void fill_values(double *v, double seed) {
  for (int i = 0; i < NV; i++) v[i] = seed + i / 7.0;
  v[1] = NAN;
  v[2] = -0.0;
  v[3] = DBL_MIN / 1024; /* subnormal */
  v[4] = -INFINITY;
  v[5] = DBL_MAX;
}

static sf_status write_example(const char *path, double seed, sf_error *err) {
  double v[NV];
  fill_values(v, seed);
  sf_checkpoint_writer *w = NULL;
  sf_status s = sf_checkpoint_create(&w, path, err);
  if (s != SF_OK) return s;
  s = sf_checkpoint_write_double(w, "fluid/u", v, NV, err);
  if (s == SF_OK) s = sf_checkpoint_set_double(w, "time", seed, err);
  if (s != SF_OK) {
    sf_checkpoint_abort(&w);
    return s;
  }
  return sf_checkpoint_commit(&w, err);
}

static double read_time(const char *path) {
  sf_checkpoint_reader *r = NULL;
  double t = NAN;
  if (sf_checkpoint_open(&r, path, NULL) == SF_OK) sf_checkpoint_get_double(r, "time", &t, NULL);
  sf_checkpoint_close(&r);
  return t;
}

static void checkpoint_round_trip_is_bit_exact(sf_test *t) {
  char path[2048];
  sf_error err;
  tio_path(path, sizeof path, scratch, "checkpoint.h5");
  double u[NV];
  fill_values(u, 0.1 + 0.2);
  int32_t ids[5] = {INT32_MIN, -1, 0, 1, INT32_MAX};
  int64_t steps[4] = {INT64_MIN, -3, ((int64_t)1 << 53) + 1, INT64_MAX};
  sf_rng *rng = sf_rng_create(2024);
  for (int i = 0; i < 17; i++) sf_rng_uniform(rng);
  size_t state_size = sf_rng_state_size(rng);
  unsigned char *state = malloc(state_size);
  sf_rng_state_save(rng, state);
  double expected_draws[5];
  for (int i = 0; i < 5; i++) expected_draws[i] = sf_rng_uniform(rng);

  sf_checkpoint_writer *w = NULL;
  SF_CHECK_INT(t, sf_checkpoint_create(&w, path, &err), SF_OK);
  if (!w) return;
  SF_CHECK_INT(t, sf_checkpoint_write_double(w, "fluid/u", u, NV, &err), SF_OK);
  SF_CHECK_INT(t, sf_checkpoint_write_double(w, "empty", NULL, 0, &err), SF_OK);
  SF_CHECK_INT(t, sf_checkpoint_write_int32(w, "ids", ids, 5, &err), SF_OK);
  SF_CHECK_INT(t, sf_checkpoint_write_int64(w, "steps", steps, 4, &err), SF_OK);
  SF_CHECK_INT(t, sf_checkpoint_write_bytes(w, "rng", state, state_size, &err), SF_OK);
  SF_CHECK_INT(t, sf_checkpoint_set_double(w, "time", 0.1 + 0.2, &err), SF_OK);
  SF_CHECK_INT(t, sf_checkpoint_set_int64(w, "step", ((int64_t)1 << 40) + 1, &err), SF_OK);
  SF_CHECK_INT(t, sf_checkpoint_set_string(w, "case", "continuum-2d", &err), SF_OK);
  SF_CHECK_INT(t, sf_checkpoint_write_double(w, "fluid/u", u, NV, &err),
               SF_ERR_IO); /* written twice */
  SF_CHECK(t, strstr(err.message, "fluid/u") != NULL);
  SF_CHECK_INT(t, sf_checkpoint_commit(&w, &err), SF_OK);
  SF_CHECK(t, w == NULL);

  sf_checkpoint_reader *r = NULL;
  SF_CHECK_INT(t, sf_checkpoint_open(&r, path, &err), SF_OK);
  if (!r) return;
  SF_CHECK_INT(t, sf_checkpoint_count(r), 5);
  const char *names[] = {"empty", "fluid/u", "ids", "rng", "steps"};
  for (size_t i = 0; i < 5; i++) SF_CHECK(t, sf_checkpoint_has(r, names[i]));
  SF_CHECK(t, !sf_checkpoint_has(r, "fluid"));
  size_t n = 0;
  SF_CHECK_INT(t, sf_checkpoint_length(r, "fluid/u", &n, &err), SF_OK);
  SF_CHECK_INT(t, n, NV);
  SF_CHECK_INT(t, sf_checkpoint_length(r, "empty", &n, &err), SF_OK);
  SF_CHECK_INT(t, n, 0);
  double u_back[NV];
  int32_t ids_back[5];
  int64_t steps_back[4];
  unsigned char *state_back = malloc(state_size);
  SF_CHECK_INT(t, sf_checkpoint_read_double(r, "fluid/u", u_back, NV, &err), SF_OK);
  SF_CHECK(t, tio_same_bits(u_back, u, NV));
  SF_CHECK_INT(t, sf_checkpoint_read_double(r, "empty", NULL, 0, &err), SF_OK);
  SF_CHECK_INT(t, sf_checkpoint_read_int32(r, "ids", ids_back, 5, &err), SF_OK);
  SF_CHECK(t, memcmp(ids_back, ids, sizeof ids) == 0);
  SF_CHECK_INT(t, sf_checkpoint_read_int64(r, "steps", steps_back, 4, &err), SF_OK);
  SF_CHECK(t, memcmp(steps_back, steps, sizeof steps) == 0);
  SF_CHECK_INT(t, sf_checkpoint_read_bytes(r, "rng", state_back, state_size, &err), SF_OK);
  SF_CHECK(t, memcmp(state_back, state, state_size) == 0);
  /* The restored generator continues the same sequence. */
  sf_rng *restored = sf_rng_create(1);
  SF_CHECK_INT(t, sf_rng_state_load(restored, state_back, state_size, &err), SF_OK);
  for (int i = 0; i < 5; i++) SF_CHECK(t, sf_rng_uniform(restored) == expected_draws[i]);
  double time = 0;
  int64_t step = 0;
  char text[64];
  double want = 0.1 + 0.2;
  SF_CHECK_INT(t, sf_checkpoint_get_double(r, "time", &time, &err), SF_OK);
  SF_CHECK(t, tio_same_bits(&time, &want, 1));
  SF_CHECK_INT(t, sf_checkpoint_get_int64(r, "step", &step, &err), SF_OK);
  SF_CHECK(t, step == ((int64_t)1 << 40) + 1);
  SF_CHECK_INT(t, sf_checkpoint_get_string(r, "case", text, sizeof text, &err), SF_OK);
  SF_CHECK(t, strcmp(text, "continuum-2d") == 0);
  sf_checkpoint_close(&r);
  SF_CHECK(t, r == NULL);
  free(state);
  free(state_back);
  sf_rng_destroy(&rng);
  sf_rng_destroy(&restored);
}

static void checkpoint_reader_checks_names_sizes_types(sf_test *t) {
  char path[2048];
  sf_error err;
  tio_path(path, sizeof path, scratch, "checks.h5");
  SF_CHECK_INT(t, write_example(path, 1.0, &err), SF_OK);
  sf_checkpoint_reader *r = NULL;
  SF_CHECK_INT(t, sf_checkpoint_open(&r, path, &err), SF_OK);
  if (!r) return;
  double v[NV + 1];
  int32_t iv[NV];
  char small[4];
  SF_CHECK_INT(t, sf_checkpoint_read_double(r, "fluid/u", v, NV + 1, &err), SF_ERR_IO);
  SF_CHECK(t, strstr(err.message, "fluid/u") && strstr(err.message, "1000") &&
                  strstr(err.message, "1001"));
  SF_CHECK_INT(t, sf_checkpoint_read_double(r, "fluid/v", v, NV, &err), SF_ERR_IO);
  SF_CHECK(t, strstr(err.message, "fluid/v") != NULL);
  SF_CHECK_INT(t, sf_checkpoint_read_int32(r, "fluid/u", iv, NV, &err), SF_ERR_IO);
  SF_CHECK(t, strstr(err.message, "int32") != NULL);
  SF_CHECK_INT(t, sf_checkpoint_get_double(r, "missing", v, &err), SF_ERR_IO);
  SF_CHECK(t, strstr(err.message, "missing") != NULL);
  int64_t step;
  SF_CHECK_INT(t, sf_checkpoint_get_int64(r, "time", &step, &err), SF_ERR_IO); /* a double */
  SF_CHECK_INT(t, sf_checkpoint_get_string(r, "time", small, sizeof small, &err), SF_ERR_IO);
  sf_checkpoint_close(&r);
}

/* Runs fn with stderr sent to a file; returns how many bytes were printed on it. */
static long stderr_bytes_during(sf_status (*fn)(const char *), const char *arg, sf_status *result) {
  char capture[2048];
  tio_path(capture, sizeof capture, scratch, "stderr.txt");
  fflush(stderr);
  int saved = dup(STDERR_FILENO);
  int fd = open(capture, O_WRONLY | O_CREAT | O_TRUNC, 0666);
  dup2(fd, STDERR_FILENO);
  close(fd);
  *result = fn(arg);
  fflush(stderr);
  dup2(saved, STDERR_FILENO);
  close(saved);
  return tio_file_size(capture);
}

static sf_status open_and_read(const char *path) {
  sf_checkpoint_reader *r = NULL;
  sf_error err;
  sf_status s = sf_checkpoint_open(&r, path, &err);
  if (s != SF_OK) return s;
  double v[NV];
  s = sf_checkpoint_read_double(r, "fluid/u", v, NV, &err);
  sf_checkpoint_close(&r);
  return s;
}

static void checkpoint_bad_files_are_io_errors(sf_test *t) {
  char path[2048];
  sf_error err;
  sf_checkpoint_reader *r = NULL;
  tio_path(path, sizeof path, scratch, "absent.h5");
  SF_CHECK_INT(t, sf_checkpoint_open(&r, path, &err), SF_ERR_IO);
  SF_CHECK(t, r == NULL && strstr(err.message, path) && strstr(err.message, strerror(ENOENT)));
  tio_path(path, sizeof path, scratch, "garbage.h5");
  SF_CHECK(t, tio_write(path, "this is not an HDF5 file at all, just text\n", 43));
  sf_status s;
  long printed = stderr_bytes_during(open_and_read, path, &s);
  SF_CHECK_INT(t, s, SF_ERR_IO);
  SF_CHECK_INT(t, printed, 0); /* HDF5's own error printing is off */

  /* Truncated to half: refused at open (HDF5 checks the end-of-file address) or read. */
  tio_path(path, sizeof path, scratch, "truncated.h5");
  SF_CHECK_INT(t, write_example(path, 2.0, &err), SF_OK);
  size_t size = 0;
  char *bytes = tio_read(path, &size);
  SF_CHECK(t, bytes && size > NV * 8);
  if (!bytes) return;
  SF_CHECK(t, tio_write(path, bytes, size / 2));
  printed = stderr_bytes_during(open_and_read, path, &s);
  SF_CHECK_INT(t, s, SF_ERR_IO);
  SF_CHECK_INT(t, printed, 0);

  /* One flipped byte inside the data: the Fletcher-32 checksum catches it. Locate the
   * data by the bytes of v[10] (= 2 + 10/7, unique in the file). */
  double probe = 2.0 + 10 / 7.0;
  size_t at = size;
  for (size_t i = 0; i + 8 <= size; i++)
    if (memcmp(bytes + i, &probe, 8) == 0) at = i;
  SF_CHECK(t, at < size);
  if (at < size) {
    bytes[at + 3] ^= 0x10;
    tio_path(path, sizeof path, scratch, "flipped.h5");
    SF_CHECK(t, tio_write(path, bytes, size));
    SF_CHECK_INT(t, sf_checkpoint_open(&r, path, &err), SF_OK);
    double v[NV];
    if (r) SF_CHECK_INT(t, sf_checkpoint_read_double(r, "fluid/u", v, NV, &err), SF_ERR_IO);
    SF_CHECK(t, strstr(err.message, "fluid/u") != NULL);
    sf_checkpoint_close(&r);
  }
  free(bytes);
}

static void checkpoint_is_replaced_only_by_a_complete_file(sf_test *t) {
  char path[2048], tmp[2100];
  sf_error err;
  tio_path(path, sizeof path, scratch, "atomic.h5");
  snprintf(tmp, sizeof tmp, "%s.tmp", path);
  double v[NV];
  fill_values(v, 9.0);

  /* An aborted first checkpoint leaves nothing at all. */
  sf_checkpoint_writer *w = NULL;
  SF_CHECK_INT(t, sf_checkpoint_create(&w, path, &err), SF_OK);
  SF_CHECK(t, tio_exists(tmp) && !tio_exists(path));
  sf_checkpoint_write_double(w, "fluid/u", v, NV, &err);
  sf_checkpoint_abort(&w);
  SF_CHECK(t, w == NULL && !tio_exists(tmp) && !tio_exists(path));

  /* With a good checkpoint in place, a second one being written does not touch it. */
  SF_CHECK_INT(t, write_example(path, 3.0, &err), SF_OK);
  SF_CHECK_INT(t, sf_checkpoint_create(&w, path, &err), SF_OK);
  sf_checkpoint_write_double(w, "fluid/u", v, NV, &err);
  sf_checkpoint_set_double(w, "time", 4.0, &err);
  SF_CHECK(t, read_time(path) == 3.0);
  sf_checkpoint_abort(&w);
  SF_CHECK(t, read_time(path) == 3.0 && !tio_exists(tmp));

  /* A writer killed before its commit (simulated crash): the old file is intact. */
  fflush(NULL);
  pid_t pid = fork();
  if (pid == 0) {
    sf_checkpoint_writer *child = NULL;
    if (sf_checkpoint_create(&child, path, NULL) == SF_OK) {
      sf_checkpoint_write_double(child, "fluid/u", v, NV, NULL);
      sf_checkpoint_set_double(child, "time", 5.0, NULL);
    }
    _exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  SF_CHECK(t, WIFEXITED(status));
  SF_CHECK(t, read_time(path) == 3.0);
  /* The next checkpoint overwrites the stale temporary file and commits. */
  SF_CHECK_INT(t, write_example(path, 6.0, &err), SF_OK);
  SF_CHECK(t, read_time(path) == 6.0 && !tio_exists(tmp));

  /* A rename that fails (the target is a non-empty directory): SF_ERR_IO, no temporary left. */
  char blocked[2048], inside[2048];
  tio_path(blocked, sizeof blocked, scratch, "blocked.h5");
  SF_CHECK(t, mkdir(blocked, 0777) == 0);
  tio_path(inside, sizeof inside, blocked, "x");
  SF_CHECK(t, tio_write(inside, "x", 1));
  SF_CHECK_INT(t, write_example(blocked, 7.0, &err), SF_ERR_IO);
  SF_CHECK(t, strstr(err.message, "blocked.h5") != NULL);
  snprintf(tmp, sizeof tmp, "%s.tmp", blocked);
  SF_CHECK(t, !tio_exists(tmp));
  /* A directory that does not exist. */
  tio_path(path, sizeof path, scratch, "no/such/checkpoint.h5");
  SF_CHECK_INT(t, sf_checkpoint_create(&w, path, &err), SF_ERR_IO);
  SF_CHECK(t, w == NULL && strstr(err.message, "no/such/checkpoint.h5"));
}

/* Child of full_disk_is_an_io_error_not_a_crash: with the file size limited to limit bytes
 * (RLIMIT_FSIZE, SIGXFSZ ignored: every write past it fails with EFBIG, as one on a full disk
 * fails with ENOSPC), writes n doubles into a checkpoint and commits it, or aborts it if the
 * dataset write already failed; then exits through exit(), so that HDF5's clean-up at exit
 * runs. Exit status 0: SF_ERR_IO was reported. */
static void write_past_the_limit(const char *path, size_t n, rlim_t limit) {
  double *v = calloc(n, sizeof *v);
  signal(SIGXFSZ, SIG_IGN);
  struct rlimit rl = {limit, limit};
  sf_checkpoint_writer *w = NULL;
  sf_error err;
  int rc = 1;
  if (v && setrlimit(RLIMIT_FSIZE, &rl) == 0 && sf_checkpoint_create(&w, path, &err) == SF_OK) {
    sf_status s = sf_checkpoint_write_double(w, "fluid/u", v, n, &err);
    if (s == SF_OK)
      s = sf_checkpoint_commit(&w, &err);
    else
      sf_checkpoint_abort(&w);
    if (s == SF_ERR_IO) rc = 0;
    printf("  %zu values: %s: %s\n", n, sf_status_name(s), err.message);
  }
  free(v);
  fflush(stdout);
  exit(rc);
}

/* A write that fails for lack of space (injected with RLIMIT_FSIZE in a child process: no
 * file system to fill, no hook in the library) is an input/output error, on the dataset
 * write and on the close of the commit, and the process then exits normally: every HDF5
 * object is closed on the error path, so HDF5's clean-up at exit does not meet a half-closed
 * file (it crashed with SIGSEGV). Neither the checkpoint nor its temporary file is left. */
static void full_disk_is_an_io_error_not_a_crash(sf_test *t) {
  const size_t sizes[2] = {64, (size_t)4 << 20}; /* the close fails; the dataset write fails */
  for (int k = 0; k < 2; k++) {
    char path[2048], tmp[2100];
    tio_path(path, sizeof path, scratch, k == 0 ? "full_close.h5" : "full_write.h5");
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    fflush(NULL);
    pid_t pid = fork();
    if (pid == 0) write_past_the_limit(path, sizes[k], 1024);
    int status = 0;
    waitpid(pid, &status, 0);
    if (WIFSIGNALED(status))
      printf("  %zu values: killed by signal %d\n", sizes[k], WTERMSIG(status));
    SF_CHECK(t, WIFEXITED(status) && WEXITSTATUS(status) == 0);
    SF_CHECK(t, !tio_exists(tmp) && !tio_exists(path));
  }
}

int main(int argc, char **argv) {
  if (!tio_scratch("sf_test_io_checkpoint", scratch, sizeof scratch)) return 1;
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(checkpoint_round_trip_is_bit_exact),
      SF_TEST_ENTRY(checkpoint_reader_checks_names_sizes_types),
      SF_TEST_ENTRY(checkpoint_bad_files_are_io_errors),
      SF_TEST_ENTRY(checkpoint_is_replaced_only_by_a_complete_file),
      SF_TEST_ENTRY(full_disk_is_an_io_error_not_a_crash),
  };
  int rc = sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
  tio_remove_tree(scratch);
  return rc;
}
