/* check_answer.c — runs a built-in case and compares its summary.json with a stored answer.
 *
 *   check_answer SILOFLOW ANSWER.json WORKDIR BUILD_TAG [--record]
 *
 * The answer file (tests/answers/<case>.json) holds
 *   case       the built-in case,
 *   set        the --set overrides of the run (thread count, a shortened run),
 *   rtol       the relative tolerance of every number in `numbers`,
 *   numbers    summary.json values (null stands for a JSON null, which must stay null),
 *   near_zero  round-off quantities (balance drift) and the bound that each must stay under,
 *   state_hash per build tag (compiler-buildtype[-sanitize][-nan-arena]), the exact final state.
 * A number passes when |run - answer| <= rtol |answer| (a near_zero key when |run| <= its bound).
 * The hash is compared when the answer stores one for BUILD_TAG; a tag without one is reported
 * (with the value to store) and does not fail, so a new build type is added in its own commit.
 * --record prints the run's values in the answer format and compares nothing.
 *
 * The run gets a fresh packing cache (SILOFLOW_CACHE=WORKDIR/cache, emptied first), so a
 * discrete answer covers the deposition as well. Exit 0 on agreement, 1 otherwise. */
#define _POSIX_C_SOURCE 200809L
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "io/summary.h"
#include "siloflow/init.h"

enum { MAX_ARGS = 64 };

static int run_case(const char *exe, const cJSON *answer, const char *workdir, const char *rundir) {
  const cJSON *name = cJSON_GetObjectItemCaseSensitive(answer, "case");
  const cJSON *sets = cJSON_GetObjectItemCaseSensitive(answer, "set");
  if (!cJSON_IsString(name)) {
    fprintf(stderr, "check_answer: the answer has no \"case\" string\n");
    return 1;
  }
  const char *argv[MAX_ARGS];
  int n = 0;
  argv[n++] = exe;
  argv[n++] = "run";
  argv[n++] = name->valuestring;
  argv[n++] = "-o";
  argv[n++] = rundir;
  argv[n++] = "--force";
  argv[n++] = "--quiet";
  const cJSON *item;
  cJSON_ArrayForEach(item, sets) {
    if (!cJSON_IsString(item) || n + 3 >= MAX_ARGS) {
      fprintf(stderr, "check_answer: \"set\" must be a short list of strings\n");
      return 1;
    }
    argv[n++] = "--set";
    argv[n++] = item->valuestring;
  }
  argv[n] = NULL;
  char cache[4096];
  snprintf(cache, sizeof cache, "%s/cache", workdir);
  pid_t pid = fork();
  if (pid < 0) return 1;
  if (pid == 0) {
    /* a fresh cache: the deposition is part of the answer */
    char rm[4200];
    snprintf(rm, sizeof rm, "rm -rf '%s'", cache);
    if (system(rm) != 0) _exit(127);
    setenv("SILOFLOW_CACHE", cache, 1);
    execv(exe, (char *const *)argv);
    _exit(127);
  }
  int status = 0;
  if (waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    fprintf(stderr, "check_answer: siloflow run %s failed (status %d)\n", name->valuestring,
            WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    return 1;
  }
  return 0;
}

/* Compares one key; returns the number of failures (0 or 1). */
static int compare(const char *key, const cJSON *want, const cJSON *got, double tol,
                   bool relative) {
  if (cJSON_IsArray(want)) { /* element by element (steady_window) */
    int n = cJSON_GetArraySize(want);
    if (!cJSON_IsArray(got) || cJSON_GetArraySize(got) != n) {
      fprintf(stderr, "  %s: expected an array of %d values\n", key, n);
      return 1;
    }
    int failures = 0;
    for (int k = 0; k < n; k++)
      failures +=
          compare(key, cJSON_GetArrayItem(want, k), cJSON_GetArrayItem(got, k), tol, relative);
    return failures > 0;
  }
  if (cJSON_IsNull(want)) {
    if (got && cJSON_IsNull(got)) return 0;
    fprintf(stderr, "  %s: expected null, got %s\n", key, got ? "a value" : "nothing");
    return 1;
  }
  if (!cJSON_IsNumber(got)) {
    fprintf(stderr, "  %s: expected %.17g, got %s\n", key, want->valuedouble,
            got ? "a non-number" : "nothing");
    return 1;
  }
  double a = got->valuedouble, b = want->valuedouble;
  double bound = relative ? tol * fabs(b) : tol;
  if (fabs(a - b) <= bound) return 0;
  fprintf(stderr, "  %s: %.17g, answer %.17g: |diff| %.3g > %.3g (%s)\n", key, a, b, fabs(a - b),
          bound, relative ? "rtol" : "atol");
  return 1;
}

static void record(const cJSON *answer, const cJSON *summary, const char *tag) {
  cJSON *out = cJSON_Duplicate(answer, 1);
  cJSON *numbers = cJSON_GetObjectItemCaseSensitive(out, "numbers");
  const cJSON *item;
  cJSON_ArrayForEach(item, cJSON_GetObjectItemCaseSensitive(answer, "numbers")) {
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(summary, item->string);
    cJSON_ReplaceItemInObjectCaseSensitive(numbers, item->string,
                                           v ? cJSON_Duplicate(v, 1) : cJSON_CreateNull());
  }
  cJSON_ArrayForEach(item, cJSON_GetObjectItemCaseSensitive(answer, "near_zero")) {
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(summary, item->string);
    printf("near_zero %s: run %.17g (tolerance %g)\n", item->string, v ? v->valuedouble : NAN,
           item->valuedouble);
  }
  cJSON *hashes = cJSON_GetObjectItemCaseSensitive(out, "state_hash");
  const cJSON *h = cJSON_GetObjectItemCaseSensitive(summary, "state_hash");
  if (hashes && cJSON_IsString(h)) {
    cJSON_DeleteItemFromObjectCaseSensitive(hashes, tag);
    cJSON_AddStringToObject(hashes, tag, h->valuestring);
  }
  char *text = cJSON_Print(out);
  printf("%s\n", text);
  free(text);
  cJSON_Delete(out);
}

int main(int argc, char **argv) {
  if (argc < 5) {
    fprintf(stderr, "usage: check_answer SILOFLOW ANSWER.json WORKDIR BUILD_TAG [--record]\n");
    return 2;
  }
  sf_init();
  const char *exe = argv[1], *answer_path = argv[2], *workdir = argv[3], *tag = argv[4];
  bool recording = argc > 5 && strcmp(argv[5], "--record") == 0;
  sf_error err = {0};
  cJSON *answer = NULL, *summary = NULL;
  if (sf_json_read_file(answer_path, &answer, &err) != SF_OK) {
    fprintf(stderr, "check_answer: %s\n", err.message);
    return 1;
  }
  mkdir(workdir, 0755);
  char rundir[4096], summary_path[4200];
  snprintf(rundir, sizeof rundir, "%s/run", workdir);
  snprintf(summary_path, sizeof summary_path, "%s/summary.json", rundir);
  if (run_case(exe, answer, workdir, rundir) != 0 ||
      sf_json_read_file(summary_path, &summary, &err) != SF_OK) {
    if (err.message[0]) fprintf(stderr, "check_answer: %s\n", err.message);
    cJSON_Delete(answer);
    return 1;
  }
  if (recording) {
    record(answer, summary, tag);
    cJSON_Delete(answer);
    cJSON_Delete(summary);
    return 0;
  }
  int failures = 0, compared = 0;
  const cJSON *rtol = cJSON_GetObjectItemCaseSensitive(answer, "rtol");
  if (!cJSON_IsNumber(rtol) || !(rtol->valuedouble > 0 && rtol->valuedouble < 1e-3)) {
    fprintf(stderr, "check_answer: %s: \"rtol\" must be a number in (0, 1e-3)\n", answer_path);
    failures++;
  }
  const cJSON *item;
  cJSON_ArrayForEach(item, cJSON_GetObjectItemCaseSensitive(answer, "numbers")) {
    failures += compare(item->string, item, cJSON_GetObjectItemCaseSensitive(summary, item->string),
                        cJSON_IsNumber(rtol) ? rtol->valuedouble : 0, true);
    compared++;
  }
  cJSON_ArrayForEach(item, cJSON_GetObjectItemCaseSensitive(answer, "near_zero")) {
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(summary, item->string);
    cJSON zero = {.type = cJSON_Number, .valuedouble = 0};
    failures += compare(item->string, &zero, v, item->valuedouble, false);
    compared++;
  }
  const cJSON *hash = cJSON_GetObjectItemCaseSensitive(summary, "state_hash");
  const cJSON *want =
      cJSON_GetObjectItemCaseSensitive(cJSON_GetObjectItemCaseSensitive(answer, "state_hash"), tag);
  if (!cJSON_IsString(hash)) {
    fprintf(stderr, "  state_hash: missing from summary.json\n");
    failures++;
  } else if (!cJSON_IsString(want)) {
    printf("state_hash: no stored hash for build %s (this build gives \"%s\")\n", tag,
           hash->valuestring);
  } else if (strcmp(want->valuestring, hash->valuestring) != 0) {
    fprintf(stderr, "  state_hash (%s): %s, answer %s\n", tag, hash->valuestring,
            want->valuestring);
    failures++;
  } else {
    compared++;
  }
  printf("%s: %d compared, %d differ\n", answer_path, compared, failures);
  cJSON_Delete(answer);
  cJSON_Delete(summary);
  return failures == 0 && compared > 0 ? 0 : 1;
}
