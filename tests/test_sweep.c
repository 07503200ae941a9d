/* test_sweep.c — sweep files: parsing, expansion, run names, errors (file/line/key),
 * shell quoting of the emitted commands, run states and results.csv from run
 * directories written by the test, and the built-in sweeps against docs/matrix.md. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdint.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include "campaign/sweep.h"
#include "sf_test.h"
#include "siloflow/csv.h"
#include "siloflow/table.h"

static sf_sweep *load(sf_test *t, const char *text) {
  sf_sweep *s = NULL;
  sf_error err;
  sf_error_clear(&err);
  sf_status st = sf_sweep_load_string(&s, text, "test.ini", NULL, &err);
  if (st != SF_OK) fprintf(stderr, "  unexpected error: %s\n", err.message);
  SF_CHECK(t, st == SF_OK && s != NULL);
  return s;
}

/* Loads text that must fail; checks the status and that the message holds each needle. */
static void expect_error(sf_test *t, const char *text, const char *n1, const char *n2,
                         const char *n3) {
  sf_sweep *s = NULL;
  sf_error err;
  sf_error_clear(&err);
  sf_status st = sf_sweep_load_string(&s, text, "bad.ini", NULL, &err);
  SF_CHECK_INT(t, st, SF_ERR_INPUT);
  SF_CHECK(t, s == NULL);
  const char *needles[] = {n1, n2, n3};
  for (int k = 0; k < 3; k++)
    if (needles[k] && !strstr(err.message, needles[k])) {
      fprintf(stderr, "  message '%s' lacks '%s'\n", err.message, needles[k]);
      SF_CHECK(t, strstr(err.message, needles[k]) != NULL);
    }
}

static const char *find_set(const sf_sweep_run *run, const char *key) {
  size_t n = strlen(key);
  for (size_t k = 0; k < run->nsets; k++)
    if (strncmp(run->sets[k], key, n) == 0 && run->sets[k][n] == '=') return run->sets[k] + n + 1;
  return NULL;
}

static void product_expands_in_file_order(sf_test *t) {
  sf_sweep *s = load(t,
                     "[sweep]\nname = demo\nbase = continuum-2d\n"
                     "[vary]\norifice.D = 0.4375, 0.5 ,0.75\ngeometry.W = 0.1:0.3:3\n"
                     "[set]\nnumerics.cells = 16\n");
  if (!s) return;
  SF_CHECK_INT(t, s->nruns, 9);
  SF_CHECK(t, strcmp(s->output, "runs/sweeps/demo") == 0);
  SF_CHECK(t, strcmp(s->base, "continuum-2d") == 0);
  /* The first axis varies slowest, like nested loops in file order. */
  const char *expect[9] = {"D=0.4375_W=0.1", "D=0.4375_W=0.2", "D=0.4375_W=0.3",
                           "D=0.5_W=0.1",    "D=0.5_W=0.2",    "D=0.5_W=0.3",
                           "D=0.75_W=0.1",   "D=0.75_W=0.2",   "D=0.75_W=0.3"};
  for (size_t r = 0; r < s->nruns && r < 9; r++) {
    if (strcmp(s->runs[r].name, expect[r]) != 0)
      fprintf(stderr, "  run %zu: %s\n", r, s->runs[r].name);
    SF_CHECK(t, strcmp(s->runs[r].name, expect[r]) == 0);
    char dir[512];
    snprintf(dir, sizeof dir, "runs/sweeps/demo/%s", expect[r]);
    SF_CHECK(t, strcmp(s->runs[r].dir, dir) == 0);
    /* Fixed overrides first, then the varied values. */
    SF_CHECK_INT(t, s->runs[r].nsets, 3);
    SF_CHECK(t, strcmp(s->runs[r].sets[0], "numerics.cells=16") == 0);
  }
  SF_CHECK(t, strcmp(find_set(&s->runs[4], "orifice.D"), "0.5") == 0);
  SF_CHECK(t, strcmp(find_set(&s->runs[4], "geometry.W"), "0.2") == 0);
  sf_error err;
  SF_CHECK_INT(t, sf_sweep_set_output(s, "/tmp/elsewhere", &err), SF_OK);
  SF_CHECK(t, strcmp(s->runs[8].dir, "/tmp/elsewhere/D=0.75_W=0.3") == 0);
  sf_sweep_destroy(&s);
  SF_CHECK(t, s == NULL);
}

static void ranges_are_linear_and_keep_units(sf_test *t) {
  sf_sweep *s =
      load(t,
           "[sweep]\nbase = discrete-2d\n[vary]\nnumerics.theta = 0:1:5\norifice.D = 5mm:40mm:8\n"
           "material.d = 2mm:2mm:1\n");
  if (!s) return;
  SF_CHECK_INT(t, s->axes[0].nvalues, 5);
  /* a + (b - a) i/(n - 1), written with 10 significant digits: exact for these values. */
  for (size_t i = 0; i < 5; i++)
    SF_CHECK_CLOSE(t, strtod(s->axes[0].values[i], NULL), 0.25 * (double)i, 1e-12);
  SF_CHECK_INT(t, s->axes[1].nvalues, 8);
  SF_CHECK(t, strcmp(s->axes[1].values[0], "5mm") == 0);
  SF_CHECK(t, strcmp(s->axes[1].values[1], "10mm") == 0);
  SF_CHECK(t, strcmp(s->axes[1].values[7], "40mm") == 0);
  SF_CHECK_INT(t, s->axes[2].nvalues, 1);
  SF_CHECK_INT(t, s->nruns, 40);
  /* The default name is the origin's stem. */
  SF_CHECK(t, strcmp(s->name, "test") == 0);
  sf_sweep_destroy(&s);
}

static void zip_pairs_values_and_name_keys_choose_names(sf_test *t) {
  sf_sweep *s = load(t,
                     "[sweep]\nname = z\nbase = discrete-2d\nmode = zip\nname_keys = d, D\n"
                     "[vary]\nmaterial.d = 2mm, 2mm,\n  6mm\norifice.D = 12mm, 16mm, 36mm\n"
                     "numerics.particles = 100, 200, 300\n");
  if (!s) return;
  SF_CHECK_INT(t, s->nruns, 3);
  SF_CHECK(t, strcmp(s->runs[0].name, "d=2mm_D=12mm") == 0);
  SF_CHECK(t, strcmp(s->runs[2].name, "d=6mm_D=36mm") == 0);
  SF_CHECK(t, strcmp(find_set(&s->runs[1], "numerics.particles"), "200") == 0);
  SF_CHECK(t, strcmp(find_set(&s->runs[2], "material.d"), "6mm") == 0);
  sf_sweep_destroy(&s);
  /* Two keys with the same name after the dot are labelled by their full key. */
  s = load(t, "[sweep]\nbase = x\n[vary]\ngeometry.W = 1, 2\nother.W = 3\n");
  if (!s) return;
  SF_CHECK(t, strcmp(s->runs[1].name, "geometry.W=2_other.W=3") == 0);
  sf_sweep_destroy(&s);
  /* Characters outside [A-Za-z0-9.+-] become '-'. */
  s = load(t, "[sweep]\nbase = x\n[vary]\ncase.description = a b/c\n");
  if (!s) return;
  SF_CHECK(t, strcmp(s->runs[0].name, "description=a-b-c") == 0);
  sf_sweep_destroy(&s);
}

static void errors_name_file_line_and_key(sf_test *t) {
  expect_error(t, "[sweep]\nbase = x\nmodee = zip\n", "bad.ini:3", "modee", "did you mean 'mode'");
  expect_error(t, "[sweep]\nbase = x\nmode = diagonal\n", "bad.ini:3", "mode", "product|zip");
  expect_error(t, "[sweep]\nbase = x\nmode = zip\n[vary]\norifice.D = 1, 2\ngeometry.W = 1, 2, 3\n",
               "bad.ini:6", "geometry.W", "orifice.D");
  expect_error(t, "[sweep]\nbase = x\n[vary]\norifice.D = 1:2\n", "bad.ini:4", "orifice.D",
               "start:stop:count");
  expect_error(t, "[sweep]\nbase = x\n[vary]\norifice.D = 1mm:2m:3\n", "bad.ini:4",
               "different units", NULL);
  expect_error(t, "[sweep]\nbase = x\n[vary]\norifice.D = 1:2:zero\n", "bad.ini:4", "count", NULL);
  expect_error(t, "[sweep]\nbase = x\n[vary]\norifice.D = 1,,2\n", "bad.ini:4", "empty value",
               NULL);
  expect_error(t, "[sweep]\nbase = x\n[vary]\nD = 1, 2\n", "bad.ini:4", "SECTION.KEY", NULL);
  expect_error(t, "[sweep]\nbase = x\n[vary]\norifice.D = 1\n\norifice.D = 2\n", "bad.ini:6",
               "duplicate", "line 4");
  expect_error(t, "[sweep]\nbase = x\n[vayr]\norifice.D = 1\n", "bad.ini:4", "[vayr]", "[vary]");
  expect_error(t, "[sweep]\nname = q\n", "bad.ini", "base", NULL);
  expect_error(t, "[sweep]\nbase = x\n[vary]\norifice.D = 1, 1\n", "both get the name", "D=1",
               NULL);
  /* the first run whose name an earlier one has, and that earlier run */
  expect_error(t, "[sweep]\nbase = x\n[vary]\norifice.D = 1, 2, 3, 2, 1\n", "runs 2 and 4", "'D=2'",
               NULL);
  expect_error(t, "[sweep]\nbase = x\nname_keys = W\n[vary]\norifice.D = 1\n", "bad.ini:3",
               "name_keys", "'W'");
  expect_error(t, "[sweep]\nbase = x\nbase = y\n", "bad.ini:3", "duplicate", NULL);
  expect_error(t, "[sweep]\nbase = no/such/case.ini\n", "bad.ini:2", "no case file", NULL);
  expect_error(t, "[sweep]\nbase = x\n[set]\nnumerics.cells = 1\nnumerics.cells = 2\n", "bad.ini:5",
               "duplicate", NULL);
  sf_sweep *s = NULL;
  sf_error err;
  SF_CHECK_INT(t, sf_sweep_load(&s, "no-such-sweep", &err), SF_ERR_INPUT);
  SF_CHECK(t, strstr(err.message, "table1-continuum-2d") != NULL); /* lists the built-in ones */
}

/* A matrix over SF_SWEEP_MAX_RUNS is refused before it is expanded (fuzz_sweep_load found a
 * 1e6-run product that took over 2 GB to expand); one of exactly the limit loads. */
static void sweep_size_is_bounded(sf_test *t) {
  SF_CHECK_INT(t, SF_SWEEP_MAX_RUNS, 10000);
  sf_sweep *s = load(t, "[sweep]\nbase = x\n[vary]\norifice.D = 1:2:100\ngeometry.W = 1:2:100\n");
  if (s) SF_CHECK(t, s->nruns == 10000);
  sf_sweep_destroy(&s);
  expect_error(t, "[sweep]\nbase = x\n[vary]\norifice.D = 1:2:100\ngeometry.W = 1:2:101\n",
               "bad.ini:5", "geometry.W", "over 10000 runs");
  expect_error(t,
               "[sweep]\nbase = x\n[vary]\norifice.D = 1:2:100\ngeometry.W = 1:2:100\n"
               "geometry.L = 1, 2\n",
               "bad.ini:6", "geometry.L", "over 10000 runs");
  /* a range longer than the limit is refused where it is written (fuzz_sweep_load: a
   * 100000-value range took over 10 s to expand, one realloc per value) */
  expect_error(t, "[sweep]\nbase = x\nmode = zip\n[vary]\norifice.D = 1:2:10001\n", "bad.ini:5",
               "count '10001'", "[1, 10000]");
  /* a zipped list of 10001 values, on continuation lines of 10 values each */
  size_t cap = 200000, len = 0;
  char *text = malloc(cap);
  if (!text) return;
  len += (size_t)snprintf(text, cap, "[sweep]\nbase = x\nmode = zip\n[vary]\norifice.D = 0");
  for (int k = 1; k <= 10000; k++)
    len += (size_t)snprintf(text + len, cap - len, "%s%d", k % 10 == 0 ? ",\n  " : ", ", k);
  snprintf(text + len, cap - len, "\n");
  expect_error(t, text, "bad.ini:5", "10001 runs", "limit of 10000");
  free(text);
}

/* Runs `printf '[%s]' WORDS` through /bin/sh and returns what it printed. */
static void through_shell(const char *words, char *out, size_t n) {
  char cmd[4096];
  snprintf(cmd, sizeof cmd, "printf '[%%s]' %s", words);
  FILE *p = popen(cmd, "r");
  size_t k = p ? fread(out, 1, n - 1, p) : 0;
  out[k] = '\0';
  if (p) pclose(p);
}

static void shell_quoting_round_trips(sf_test *t) {
  const char *words[] = {"plain", "two words", "it's", "$HOME `id` \\ \"q\"", "a=b", "", "*?[x]"};
  for (size_t i = 0; i < sizeof words / sizeof words[0]; i++) {
    char q[512], got[512], want[512];
    sf_shell_quote(q, sizeof q, words[i]);
    through_shell(q, got, sizeof got);
    snprintf(want, sizeof want, "[%s]", words[i]);
    if (strcmp(got, want) != 0) fprintf(stderr, "  %s -> %s -> %s\n", words[i], q, got);
    SF_CHECK(t, strcmp(got, want) == 0);
  }
}

static void command_lines_reproduce_the_overrides(sf_test *t) {
  sf_sweep *s = load(t,
                     "[sweep]\nname = c\nbase = continuum-2d\noutput = out dir\n"
                     "[vary]\ncase.description = it's here\n[set]\nnumerics.cells = 16\n");
  if (!s) return;
  sf_emit_options opt = {"/opt/sf/bin/siloflow", "/work", NULL, NULL, 0, 1};
  char *line = sf_sweep_command(s, 0, &opt);
  SF_CHECK(t, line != NULL);
  if (!line) return;
  char got[2048];
  through_shell(line, got, sizeof got);
  const char *want =
      "[/opt/sf/bin/siloflow][run][continuum-2d][-o][/work/out dir/description=it-s-here]"
      "[--set][numerics.cells=16][--set][case.description=it's here][--quiet]";
  if (strcmp(got, want) != 0) fprintf(stderr, "  %s\n  -> %s\n", line, got);
  SF_CHECK(t, strcmp(got, want) == 0);
  free(line);
  sf_sweep_destroy(&s);
}

/* The lines of the emitted SLURM script that carry the ranks: --ntasks is the largest
 * numerics.ranks of the sweep, a run of more than one rank starts with srun, a run of one as
 * before. */
static void slurm_script_requests_the_ranks(sf_test *t) {
  sf_sweep *s = load(t,
                     "[sweep]\nname = r\nbase = continuum-2d-quick\noutput = out\n"
                     "[vary]\nnumerics.ranks = 1, 4\n");
  if (!s) return;
  char path[] = "/tmp/sf_test_slurm_XXXXXX";
  const int fd = mkstemp(path);
  SF_CHECK(t, fd >= 0);
  if (fd < 0) return;
  close(fd);
  sf_emit_options opt = {"/opt/sf/bin/siloflow", "/work", NULL, NULL, 0, 2};
  sf_error err;
  SF_CHECK_INT(t, sf_sweep_emit_slurm(s, &opt, path, &err), SF_OK);
  FILE *f = fopen(path, "r");
  char line[4096];
  const char *want[] = {
      "#SBATCH --ntasks=4\n", "#SBATCH --cpus-per-task=2\n",
      "     cmd=(/opt/sf/bin/siloflow run continuum-2d-quick -o /work/out/ranks=1 --set "
      "numerics.ranks=1 --quiet) ;;\n",
      "     cmd=(srun --ntasks=4 --cpus-per-task=2 /opt/sf/bin/siloflow run continuum-2d-quick -o "
      "/work/out/ranks=4 --set numerics.ranks=4 --quiet) ;;\n"};
  int found[4] = {0};
  while (f && fgets(line, sizeof line, f))
    for (int k = 0; k < 4; k++) found[k] += strcmp(line, want[k]) == 0;
  if (f) fclose(f);
  for (int k = 0; k < 4; k++) {
    if (found[k] != 1) fprintf(stderr, "  expected once: %s", want[k]);
    SF_CHECK_INT(t, found[k], 1);
  }
  /* one rank everywhere: --ntasks=1 and no srun (the script of a sweep without the key) */
  sf_sweep_destroy(&s);
  s = load(t,
           "[sweep]\nname = r\nbase = continuum-2d-quick\noutput = out\n"
           "[vary]\nnumerics.cells = 16, 20\n");
  if (!s) return;
  SF_CHECK_INT(t, sf_sweep_emit_slurm(s, &opt, path, &err), SF_OK);
  f = fopen(path, "r");
  int ntasks1 = 0, srun = 0;
  while (f && fgets(line, sizeof line, f)) {
    ntasks1 += strcmp(line, "#SBATCH --ntasks=1\n") == 0;
    srun += strstr(line, "srun") != NULL;
  }
  if (f) fclose(f);
  SF_CHECK_INT(t, ntasks1, 1);
  SF_CHECK_INT(t, srun, 0);
  remove(path);
  sf_sweep_destroy(&s);
}

/* ---- Run states and results.csv --------------------------------------------------------- */

static void write_text(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  if (!f) return;
  fputs(text, f);
  fclose(f);
}

/* Splits one CSV line (quotes as written by results.csv) into at most max cells. */
static int split_csv(char *line, char **cells, int max) {
  int n = 0;
  char *p = line;
  while (n < max) {
    cells[n++] = p;
    char *w = p;
    bool quoted = *p == '"';
    if (quoted) p++;
    while (*p) {
      if (quoted && *p == '"' && p[1] == '"') {
        *w++ = '"';
        p += 2;
      } else if (quoted && *p == '"') {
        quoted = false;
        p++;
      } else if (!quoted && (*p == ',' || *p == '\n')) {
        break;
      } else {
        *w++ = *p++;
      }
    }
    char c = *p;
    *w = '\0';
    if (c != ',') break;
    p++;
  }
  return n;
}

static int column(char **header, int n, const char *name) {
  for (int k = 0; k < n; k++)
    if (strcmp(header[k], name) == 0) return k;
  return -1;
}

static void results_csv_has_one_row_per_run(sf_test *t) {
  char root[] = "/tmp/sf_test_sweep_XXXXXX";
  if (!mkdtemp(root)) {
    SF_CHECK(t, false);
    return;
  }
  char text[1024];
  snprintf(text, sizeof text,
           "[sweep]\nname = r\nbase = discrete-2d\noutput = %s\n[vary]\nmaterial.d = 2mm, 6mm\n"
           "orifice.D = 12mm, 36mm\n",
           root);
  sf_sweep *s = load(t, text);
  if (!s) return;
  SF_CHECK_INT(t, s->nruns, 4);
  char path[1400];
  /* Run 0 finished: a summary with numbers, an array, a null, strings and a bool. */
  mkdir(s->runs[0].dir, 0755);
  snprintf(path, sizeof path, "%s/summary.json", s->runs[0].dir);
  write_text(path,
             "{\"model\": \"discrete\", \"dimension\": 2, \"W\": null, \"D\": 0.012,"
             " \"mass_flow_rate\": 0.125, \"steady_window\": [1.5, 4.25], \"converged\": true,"
             " \"status\": \"ok\"}");
  /* Run 1 finished with a failure status. */
  mkdir(s->runs[1].dir, 0755);
  snprintf(path, sizeof path, "%s/summary.json", s->runs[1].dir);
  write_text(
      path,
      "{\"model\": \"discrete\", \"mass_flow_rate\": null, \"status\": \"diverged at t = 3 s\"}");
  /* Run 2: a directory without summary, and the runner's record of exit 3. */
  mkdir(s->runs[2].dir, 0755);
  snprintf(path, sizeof path, "%s/logs", root);
  mkdir(path, 0755);
  char log_path[1400], exit_path[1400];
  sf_sweep_log_paths(s, 2, log_path, exit_path, sizeof log_path);
  write_text(log_path,
             "starting\nstep 10\nsiloflow: error: NaN in the velocity at t = 0.3 s, step 12\n\n");
  write_text(exit_path, "exit 3\nwall_seconds 1.5\n");
  /* Run 3: never started. */
  char reason[256];
  SF_CHECK_INT(t, sf_sweep_run_state(s->runs[0].dir, reason, sizeof reason), SF_RUN_DONE);
  SF_CHECK_INT(t, sf_sweep_run_state(s->runs[1].dir, reason, sizeof reason), SF_RUN_FAILED);
  SF_CHECK(t, strstr(reason, "diverged") != NULL);
  SF_CHECK_INT(t, sf_sweep_run_state(s->runs[2].dir, NULL, 0), SF_RUN_INCOMPLETE);
  SF_CHECK_INT(t, sf_sweep_run_state(s->runs[3].dir, NULL, 0), SF_RUN_PENDING);
  /* A truncated summary is not complete. */
  char trunc_dir[1200];
  snprintf(trunc_dir, sizeof trunc_dir, "%s/truncated", root);
  mkdir(trunc_dir, 0755);
  snprintf(path, sizeof path, "%s/summary.json", trunc_dir);
  write_text(path, "{\"model\": \"discrete\", \"status\": \"o");
  SF_CHECK_INT(t, sf_sweep_run_state(trunc_dir, NULL, 0), SF_RUN_INCOMPLETE);

  sf_sweep_results *res = NULL;
  sf_error err;
  SF_CHECK_INT(t, sf_sweep_collect(s, &res, &err), SF_OK);
  if (!res) return;
  SF_CHECK_INT(t, res->state[2], SF_RUN_FAILED);
  SF_CHECK(t, strstr(res->reason[2], "exit 3") && strstr(res->reason[2], "NaN in the velocity"));
  SF_CHECK_CLOSE(t, sf_sweep_results_number(res, 0, "mass_flow_rate"), 0.125, 0);
  SF_CHECK(t, isnan(sf_sweep_results_number(res, 1, "mass_flow_rate")));
  snprintf(path, sizeof path, "%s/results.csv", root);
  SF_CHECK_INT(t, sf_sweep_write_results_csv(s, res, path, &err), SF_OK);
  sf_sweep_results_destroy(&res);

  FILE *f = fopen(path, "r");
  SF_CHECK(t, f != NULL);
  if (!f) return;
  char lines[6][2048];
  int nlines = 0;
  while (nlines < 6 && fgets(lines[nlines], sizeof lines[nlines], f)) nlines++;
  fclose(f);
  SF_CHECK_INT(t, nlines, 5); /* header + one row per run */
  char *h[64], *row[64];
  int nh = split_csv(lines[0], h, 64);
  int c_run = column(h, nh, "run"), c_state = column(h, nh, "state"),
      c_d = column(h, nh, "material.d");
  int c_q = column(h, nh, "mass_flow_rate"), c_ws = column(h, nh, "steady_window_start");
  int c_we = column(h, nh, "steady_window_end"), c_w = column(h, nh, "W"),
      c_fail = column(h, nh, "failure");
  int c_model = column(h, nh, "model"), c_conv = column(h, nh, "converged");
  SF_CHECK(t, c_run == 0 && c_state == 1 && c_d >= 0 && c_q >= 0 && c_ws >= 0 && c_we >= 0 &&
                  c_w >= 0 && c_fail == nh - 1 && c_model >= 0 && c_conv >= 0);
  if (c_d < 0 || c_q < 0 || c_ws < 0 || c_we < 0 || c_w < 0 || c_fail < 0 || c_model < 0 ||
      c_conv < 0)
    return;
  const char *states[4] = {"done", "failed", "failed", "pending"};
  for (int r = 0; r < 4; r++) {
    int n = split_csv(lines[r + 1], row, 64);
    SF_CHECK_INT(t, n, nh);
    if (n != nh) continue;
    SF_CHECK(t, strcmp(row[c_run], s->runs[r].name) == 0);
    SF_CHECK(t, strcmp(row[c_state], states[r]) == 0);
    /* The varied value in SI: 2mm -> 0.002 (r = 0, 1), 6mm -> 0.006. */
    SF_CHECK_CLOSE(t, strtod(row[c_d], NULL), r < 2 ? 0.002 : 0.006, 1e-15);
    if (r == 0) {
      SF_CHECK_CLOSE(t, strtod(row[c_q], NULL), 0.125, 0);
      SF_CHECK_CLOSE(t, strtod(row[c_ws], NULL), 1.5, 0);
      SF_CHECK_CLOSE(t, strtod(row[c_we], NULL), 4.25, 0);
      SF_CHECK(t, row[c_w][0] == '\0'); /* null -> empty */
      SF_CHECK(t, strcmp(row[c_model], "discrete") == 0);
      SF_CHECK(t, strcmp(row[c_conv], "1") == 0);
      SF_CHECK(t, row[c_fail][0] == '\0');
    }
    if (r == 1) SF_CHECK(t, strstr(row[c_fail], "diverged at t = 3 s") != NULL);
    if (r == 2) SF_CHECK(t, strstr(row[c_fail], "exit 3") != NULL);
    if (r == 3) SF_CHECK(t, row[c_q][0] == '\0');
  }
  sf_sweep_destroy(&s);
  char cmd[1200];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", root);
  SF_CHECK_INT(t, system(cmd), 0);
}

/* ---- The built-in sweeps ---------------------------------------------------------------- */

static sf_sweep *builtin(sf_test *t, const char *name) {
  sf_sweep *s = NULL;
  sf_error err;
  sf_status st = sf_sweep_load(&s, name, &err);
  if (st != SF_OK) fprintf(stderr, "  %s: %s\n", name, err.message);
  SF_CHECK(t, st == SF_OK);
  return s;
}

static void builtin_sweeps_load_and_every_run_validates(sf_test *t) {
  int count = 0;
  for (const sf_builtin_text *b = sf_builtin_sweeps(); b->name; b++, count++) {
    sf_sweep *s = builtin(t, b->name);
    if (!s) continue;
    SF_CHECK(t, strcmp(s->name, b->name) == 0);
    for (size_t i = 0; i < s->nruns; i++) {
      sf_case c;
      sf_error err;
      sf_status st = sf_sweep_run_case(s, i, &c, &err);
      if (st != SF_OK) fprintf(stderr, "  %s\n", err.message);
      SF_CHECK_INT(t, st, SF_OK);
    }
    sf_sweep_destroy(&s);
  }
  SF_CHECK_INT(t, count, 14);
}

/* The matrix of docs/matrix.md, checked on the effective cases (not on the sweep text). */
static void builtin_sweeps_reproduce_the_published_matrix(sf_test *t) {
  sf_sweep *s = builtin(t, "table1-continuum-2d");
  if (s) {
    SF_CHECK_INT(t, s->nruns, 7 * 2);
    sf_case c;
    sf_error err;
    int n30 = 0, n90 = 0;
    for (size_t i = 0; i < s->nruns; i++) {
      if (sf_sweep_run_case(s, i, &c, &err) != SF_OK) continue;
      SF_CHECK_INT(t, c.numerics.cells, 64);
      SF_CHECK(t, c.model.dimension == SF_DIM_2D);
      /* d = L/30 or L/90 to the 10 digits written. */
      if (fabs(c.material.d - c.geometry.L / 30) < 1e-10) n30++;
      if (fabs(c.material.d - c.geometry.L / 90) < 1e-10) n90++;
    }
    SF_CHECK(t, n30 == 7 && n90 == 7);
    sf_sweep_destroy(&s);
  }
  s = builtin(t, "table1-pseudo3d");
  if (s) {
    SF_CHECK_INT(t, s->nruns, 8 * 6 * 2);
    sf_case c;
    sf_error err;
    if (sf_sweep_run_case(s, 0, &c, &err) == SF_OK)
      SF_CHECK(t, c.model.dimension == SF_DIM_PSEUDO3D);
    sf_sweep_destroy(&s);
  }
  s = builtin(t, "table1-discrete-2d");
  if (s) {
    SF_CHECK_INT(t, s->nruns, 7 + 8);
    /* docs/matrix.md's N_p and N_t by D/d. */
    static const int np2[] = {5000, 7500, 10000, 11290, 13500, 15500, 20000};
    static const int nt2[] = {30000, 20000, 20000, 16000, 15000, 10000, 5200};
    static const int np6[] = {4000, 5400, 8400, 12000, 14000, 16000, 18000, 20000};
    static const int nt6[] = {30600, 22000, 20000, 20000, 16000, 9200, 8000, 6000};
    for (size_t i = 0; i < s->nruns; i++) {
      sf_case c;
      sf_error err;
      if (sf_sweep_run_case(s, i, &c, &err) != SF_OK) continue;
      SF_CHECK(t, c.model.kind == SF_MODEL_DISCRETE);
      double ratio = c.orifice.D / c.material.d;
      int k = (int)lround(ratio / 2) - 3; /* D/d = 6, 8, ... -> 0, 1, ... */
      SF_CHECK_CLOSE(t, ratio, 6 + 2 * k, 1e-9);
      bool small = fabs(c.material.d - 0.002) < 1e-12;
      SF_CHECK(t, small || fabs(c.material.d - 0.006) < 1e-12);
      if (k < 0 || k > 7 || (small && k > 6)) {
        SF_CHECK(t, false);
        continue;
      }
      SF_CHECK_INT(t, c.numerics.particles, small ? np2[k] : np6[k]);
      SF_CHECK_INT(t, c.numerics.steps, small ? nt2[k] : nt6[k]);
      /* docs/model.md §3: L = 3 D, y0 = 3.5 d_M with d_M = 1.1 d (the dispersion 0.2). */
      SF_CHECK_CLOSE(t, c.geometry.L, 3 * c.orifice.D, 1e-12);
      SF_CHECK_CLOSE(t, c.orifice.y0, 3.5 * (1 + c.material.dispersion / 2) * c.material.d, 1e-12);
    }
    sf_sweep_destroy(&s);
  }
  /* The thin silo over D (docs/matrix.md: the experiments' D = 5.4 ... 20 mm at W = 3.5 mm),
   * 3D spheres and their pseudo-3D twins in the same silo (L = 60 mm, y0 = 20 mm, d). */
  static const char *const thin[2] = {"discrete-3d-thin-D", "pseudo3d-thin-D"};
  static const double Dthin[4] = {0.0054, 0.010, 0.015, 0.020};
  for (int q = 0; q < 2; q++) {
    s = builtin(t, thin[q]);
    if (!s) continue;
    SF_CHECK_INT(t, s->nruns, 4);
    for (size_t i = 0; i < s->nruns && i < 4; i++) {
      sf_case c;
      sf_error err;
      if (sf_sweep_run_case(s, i, &c, &err) != SF_OK) {
        SF_CHECK(t, false);
        continue;
      }
      SF_CHECK(t, c.model.dimension == (q == 0 ? SF_DIM_3D : SF_DIM_PSEUDO3D));
      SF_CHECK_REL(t, c.orifice.D, Dthin[i], 1e-12);
      SF_CHECK_REL(t, c.geometry.W, 0.0035, 1e-12);
      SF_CHECK_REL(t, c.geometry.L, 0.060, 1e-12);
      SF_CHECK_REL(t, c.orifice.y0, 0.020, 1e-12);
      SF_CHECK_REL(t, c.material.d, 0.001129, 1e-12);
    }
    sf_sweep_destroy(&s);
  }
}

/* ---- Analysis on run directories written by the test ---------------------------------------- */

/* The outlet profile normalisation (2/sqrt(pi)) Gamma(nu+3/2)/Gamma(nu+1), coded here
 * independently of fit.h. */
static double profile_gamma(double nu) {
  return 2.0 / sqrt(acos(-1.0)) * tgamma(nu + 1.5) / tgamma(nu + 1.0);
}

static void write_outlet(const char *dir, double phi_mean, double nu_phi, double u_mean,
                         double nu_u) {
  char path[1300];
  snprintf(path, sizeof path, "%s/outlet.csv", dir);
  FILE *f = fopen(path, "w");
  if (!f) return;
  fprintf(f, "y_over_R,phi,u,v,speed\n");
  for (int k = 0; k < 21; k++) {
    double y = -0.95 + 0.095 * k, w = 1 - y * y;
    double phi = phi_mean * profile_gamma(nu_phi) * pow(w, nu_phi),
           u = u_mean * profile_gamma(nu_u) * pow(w, nu_u);
    fprintf(f, "%.17g,%.17g,%.17g,%.17g,%.17g\n", y, phi, u, -0.1 * u, 1.005 * u);
  }
  fclose(f);
}

static bool png_ok(const char *path, unsigned *width, unsigned *height) {
  unsigned char h[24];
  FILE *f = fopen(path, "rb");
  if (!f) return false;
  size_t n = fread(h, 1, sizeof h, f);
  fclose(f);
  static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (n != sizeof h || memcmp(h, sig, 8) != 0 || memcmp(h + 12, "IHDR", 4) != 0) return false;
  *width = (unsigned)h[16] << 24 | (unsigned)h[17] << 16 | (unsigned)h[18] << 8 | h[19];
  *height = (unsigned)h[20] << 24 | (unsigned)h[21] << 16 | (unsigned)h[22] << 8 | h[23];
  return *width > 0 && *height > 0;
}

static char *slurp(const char *path) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *text = malloc((size_t)n + 1);
  if (text) {
    size_t got = fread(text, 1, (size_t)n, f);
    text[got] = '\0';
  }
  fclose(f);
  return text;
}

/* The stagnant height written into run i's stagnant.csv at its k-th column. */
static double stagnant_h(size_t i, int k) {
  return 0.0101 + 0.001 * (double)i + 0.0001 * k;
}

/* Collects the sweep's runs and analyses them (checked); the analysis, or NULL. */
static sf_sweep_analysis *collect_and_analyse(sf_test *t, const sf_sweep *s,
                                              sf_sweep_results **res) {
  sf_sweep_analysis *a = NULL;
  sf_error err;
  SF_CHECK_INT(t, sf_sweep_collect(s, res, &err), SF_OK);
  sf_status st = *res ? sf_sweep_analyse(s, *res, NULL, &a, &err) : SF_ERR_IO;
  if (st != SF_OK) fprintf(stderr, "  analyse: %s\n", err.message);
  SF_CHECK_INT(t, st, SF_OK);
  return a;
}

/* Pseudo-3D runs whose summaries follow eq. 3.4, 3.8 and 3.10 exactly, with outlet
 * profiles of known exponents, and discrete runs following A5-A8: the analysis must
 * recover the constants, draw valid PNG figures and put the values in the reports. The
 * data are noise-free, so the only error left is the least-squares solver's tolerance
 * (its steps stop below ~1e-8 relative): 1e-5 relative is a safe bound that still
 * catches any plumbing error (a wrong column, unit or group gives O(1) errors). */
static void analysis_recovers_known_constants(sf_test *t) {
  char root[] = "/tmp/sf_test_analysis_XXXXXX";
  if (!mkdtemp(root)) {
    SF_CHECK(t, false);
    return;
  }
  const double g = 9.81, rho = 1500, cD = 0.5123, cW = 0.7071, cU = 1.137, g1 = 0.6180, g2 = 0.8333;
  const double nu_phi = 0.35, nu_u = 0.62;
  char text[4096];
  snprintf(text, sizeof text,
           "[sweep]\nname = synthetic\nbase = continuum-pseudo3d\noutput = %s/p3d\n"
           "[vary]\ngeometry.W = 0.2, 0.5, 2\norifice.D = 0.4375, 0.625, 0.75\n",
           root);
  sf_sweep *s = load(t, text);
  if (!s) return;
  char path[1400];
  snprintf(path, sizeof path, "%s/p3d", root);
  mkdir(path, 0755);
  for (size_t i = 0; i < s->nruns; i++) {
    double W = strtod(s->axes[0].values[s->runs[i].value_index[0]], NULL);
    double D = strtod(s->axes[1].values[s->runs[i].value_index[1]], NULL), A = D / W;
    double QA = cD * pow(A, 1.5) / sqrt(1 + (cD / cW) * (cD / cW) * A);
    double Q = rho * 1.0 * sqrt(g * pow(W, 5)) * QA;
    double U0 = cU * sqrt(g * D), theta = asin(sqrt(g1 / (1 + g2 * A))) * 180 / acos(-1.0);
    mkdir(s->runs[i].dir, 0755);
    snprintf(path, sizeof path, "%s/summary.json", s->runs[i].dir);
    snprintf(
        text, sizeof text,
        "{\"model\": \"continuum\", \"dimension\": \"pseudo-3d\", \"L\": 1, \"W\": %.17g, \"D\": "
        "%.17g,"
        " \"d\": 0.0333333333, \"y0\": 0.1, \"g\": %g, \"rho_p\": %g, \"phi_b\": 1, "
        "\"mass_flow_rate\": %.17g,"
        " \"mass_flow_rate_stderr\": %.17g, \"steady_window\": [1, 2], \"speed_center\": %.17g,"
        " \"theta_center_deg\": %.17g, \"wall_seconds\": 1.5, \"status\": \"ok\"}",
        W, D, g, rho, Q, 0.01 * Q, U0, theta);
    write_text(path, text);
    write_outlet(s->runs[i].dir, 1.0, nu_phi, U0, nu_u);
  }
  sf_sweep_results *res = NULL;
  sf_error err;
  sf_sweep_analysis *a = collect_and_analyse(t, s, &res);
  if (a) {
    SF_CHECK_INT(t, a->count[SF_GROUP_PSEUDO3D], 9);
    double e;
    SF_CHECK_REL(t, sf_sweep_analysis_param(a, SF_GROUP_PSEUDO3D, "3.4", "c_D", &e), cD, 1e-5);
    SF_CHECK_REL(t, sf_sweep_analysis_param(a, SF_GROUP_PSEUDO3D, "3.4", "c_W", &e), cW, 1e-5);
    SF_CHECK_REL(t, sf_sweep_analysis_param(a, SF_GROUP_PSEUDO3D, "3.8", "c_U", &e), cU, 1e-5);
    SF_CHECK_REL(t, sf_sweep_analysis_param(a, SF_GROUP_PSEUDO3D, "3.10", "gamma_1", &e), g1, 1e-5);
    SF_CHECK_REL(t, sf_sweep_analysis_param(a, SF_GROUP_PSEUDO3D, "3.10", "gamma_2", &e), g2, 1e-5);
    for (size_t k = 0; k < a->npoints; k++) {
      SF_CHECK(t, a->points[k].has_profile);
      SF_CHECK_REL(t, a->points[k].nu_phi, nu_phi, 1e-5);
      SF_CHECK_REL(t, a->points[k].nu_u, nu_u, 1e-5);
      /* Q_hb of the predictor: independently from docs/model.md §5 (rect: c_D 0.51, c_W 0.68,
       * alpha 1.0 / 0.46, beta 0.1). */
      const sf_sweep_point *p = &a->points[k];
      double A = p->D / p->W, GD = 1 - 1.0 * exp(-0.1 * p->D / p->d),
             GW = 1 - 0.46 * exp(-0.1 * p->W / p->d);
      double Qp =
          sqrt(g * pow(p->W, 5)) * GD * GW * 0.51 * pow(A, 1.5) / sqrt(1 + pow(0.51 / 0.68, 2) * A);
      SF_CHECK_REL(t, p->Q_hb_predicted, Qp / p->W / (sqrt(g) * pow(p->D, 1.5)), 1e-12);
    }
    SF_CHECK(t, a->nfigures >= 5);
    for (size_t k = 0; k < a->nfigures; k++) {
      unsigned w = 0, h = 0;
      bool ok = png_ok(a->figures[k].path, &w, &h);
      if (!ok) fprintf(stderr, "  not a PNG: %s\n", a->figures[k].path);
      SF_CHECK(t, ok);
      char gp[1300];
      snprintf(gp, sizeof gp, "%.*s.gp", (int)(strlen(a->figures[k].path) - 4), a->figures[k].path);
      struct stat sb;
      SF_CHECK(t, stat(gp, &sb) == 0);
    }
    sf_sweep_provenance prov = {12.5, 2, 1};
    SF_CHECK_INT(t, sf_sweep_write_report(s, res, a, &prov, &err), SF_OK);
    snprintf(path, sizeof path, "%s/report.md", s->output);
    char *md = slurp(path);
    snprintf(path, sizeof path, "%s/report.html", s->output);
    char *html = slurp(path);
    SF_CHECK(t, md && html);
    if (md && html) {
      /* The fitted values as the report prints them (%.4g). */
      const char *values[] = {"0.5123", "0.7071", "1.137", "0.618", "0.8333"};
      for (int k = 0; k < 5; k++) SF_CHECK(t, strstr(md, values[k]) && strstr(html, values[k]));
      SF_CHECK(
          t, strstr(html, "<img alt=\"QA_vs_A\" src=\"data:image/png;base64,iVBORw0KGgo") != NULL);
      SF_CHECK(t, strstr(md, "siloflow ") && strstr(md, "cores online") && strstr(md, "12.5 s"));
      SF_CHECK(t, strstr(md, "orifice.D = 0.4375, 0.625, 0.75") != NULL); /* the sweep file */
      /* figures side by side (the field maps) are drawn at least 360 px wide */
      SF_CHECK(t, strstr(html, "figure.side{flex:1 1 360px;min-width:360px;") != NULL);
    }
    free(md);
    free(html);
    snprintf(path, sizeof path, "%s/analysis/fits.json", s->output);
    char *json = slurp(path);
    SF_CHECK(t, json && strstr(json, "\"c_D\"") && strstr(json, "standard_errors"));
    free(json);
  }
  sf_sweep_analysis_destroy(&a);
  sf_sweep_results_destroy(&res);
  sf_sweep_destroy(&s);

  /* Discrete runs following A5-A8 with one beta. */
  const double xi[4] = {0.9, 0.6, 0.2, 0.7}, alpha[4] = {0.3, 0.4, 0.5, 0.45}, beta = 0.25,
               phi_b = 0.82;
  snprintf(text, sizeof text,
           "[sweep]\nname = disc\nbase = discrete-2d\noutput = %s/disc\n"
           "[vary]\norifice.D = 12mm, 16mm, 20mm, 24mm, 28mm, 32mm\n",
           root);
  s = load(t, text);
  if (!s) return;
  snprintf(path, sizeof path, "%s/disc", root);
  mkdir(path, 0755);
  for (size_t i = 0; i < s->nruns; i++) {
    double d = 0.002, D = 0.012 + 0.004 * (double)i, x = D / d, sg = sqrt(g * D), G[4];
    for (int k = 0; k < 4; k++) G[k] = xi[k] * (1 - alpha[k] * exp(-beta * x));
    mkdir(s->runs[i].dir, 0755);
    snprintf(path, sizeof path, "%s/summary.json", s->runs[i].dir);
    snprintf(text, sizeof text,
             "{\"model\": \"discrete\", \"dimension\": 2, \"W\": null, \"D\": %.17g, \"d\": %g, "
             "\"g\": %g,"
             " \"rho_p\": 2500, \"phi_b\": %g, \"phi_mean\": %.17g, \"u_mean\": %.17g, \"v_mean\": "
             "%.17g,"
             " \"mass_flow_rate\": %.17g, \"status\": \"ok\"}",
             D, d, g, phi_b, G[0] * phi_b, G[1] * sg, G[2] * sg, G[3] * 2500 * phi_b * D * sg);
    write_text(path, text);
    /* the run's own stagnant limit, which the stagnant_limits figure must draw as written */
    snprintf(path, sizeof path, "%s/stagnant.csv", s->runs[i].dir);
    snprintf(text, sizeof text, "x,h_stagnant\n0.001,%.17g\n0.002,%.17g\n0.003,%.17g\n",
             stagnant_h(i, 0), stagnant_h(i, 1), stagnant_h(i, 2));
    write_text(path, text);
    /* a free surface (the discrete run writes surface.csv too): at mid-run (t = 1) h = 0.04 */
    snprintf(path, sizeof path, "%s/surface.csv", s->runs[i].dir);
    write_text(path, "t,x,h\n0,0.001,0.05\n1,0.001,0.04\n2,0.001,0.03\n");
  }
  a = collect_and_analyse(t, s, &res);
  if (a) {
    const char *laws[4] = {"A5", "A6", "A7", "A8"};
    const char *xi_names[4] = {"xi_phi", "xi_u", "xi_v", "C'"};
    for (int k = 0; k < 4; k++) {
      const sf_sweep_fit *f = sf_sweep_analysis_fit(a, SF_GROUP_DISCRETE, laws[k]);
      SF_CHECK(t, f != NULL);
      if (!f) continue;
      /* The parameters in order: xi_k (or C'), alpha_k, beta. */
      SF_CHECK(t, f->result.nparams == 3);
      if (f->result.nparams != 3) continue;
      (void)xi_names;
      SF_CHECK_REL(t, f->result.value[0], xi[k], 1e-5);
      SF_CHECK_REL(t, f->result.value[1], alpha[k], 1e-5);
      SF_CHECK_REL(t, f->result.value[2], beta, 1e-5);
    }
    /* stagnant_limits.dat: every (x, h) of every run's stagnant.csv, and nothing else */
    snprintf(path, sizeof path, "%s/analysis/figures/stagnant_limits.dat", s->output);
    FILE *f = fopen(path, "r");
    SF_CHECK(t, f != NULL);
    int found = 0, other = 0;
    char line[256];
    while (f && fgets(line, sizeof line, f)) {
      double x, h;
      if (line[0] == '#' || sscanf(line, "%lf %lf", &x, &h) != 2) continue;
      bool match = false;
      for (size_t i = 0; i < s->nruns; i++)
        for (int k = 0; k < 3; k++)
          match |= fabs(x - 0.001 * (k + 1)) < 1e-15 && fabs(h - stagnant_h(i, k)) < 1e-15;
      if (match)
        found++;
      else
        other++;
    }
    if (f) fclose(f);
    SF_CHECK_INT(t, found, 3 * (int)s->nruns);
    SF_CHECK_INT(t, other, 0);
    /* surfaces.dat: the mid-run profile of the selected discrete runs, no other time */
    snprintf(path, sizeof path, "%s/analysis/figures/surfaces.dat", s->output);
    f = fopen(path, "r");
    SF_CHECK(t, f != NULL);
    int mid = 0, wrong = 0;
    while (f && fgets(line, sizeof line, f)) {
      double x, h;
      if (line[0] == '#' || sscanf(line, "%lf %lf", &x, &h) != 2) continue;
      if (fabs(x - 0.001) < 1e-15 && fabs(h - 0.04) < 1e-15)
        mid++;
      else
        wrong++;
    }
    if (f) fclose(f);
    SF_CHECK(t, mid >= 1);
    SF_CHECK_INT(t, wrong, 0);
  }
  sf_sweep_analysis_destroy(&a);
  sf_sweep_results_destroy(&res);
  sf_sweep_destroy(&s);
  char cmd[1200];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", root);
  if (getenv("SF_TEST_KEEP"))
    fprintf(stderr, "  kept %s\n", root); /* to look at the report */
  else
    SF_CHECK_INT(t, system(cmd), 0);
}

/* A combined sweep: the parts' runs in order as PART/RUN, each with its own base and
 * overrides, under <output>/PART/RUN with the part's logs beside them; the axes are the union
 * and a run has no value on the keys its part does not vary; -o re-roots the parts too, but
 * not a part whose directory [outputs] gives. */
static void combined_sweep_joins_its_parts(sf_test *t) {
  sf_sweep *s =
      load(t,
           "[sweep]\nname = both\nparts = table1-continuum-2d-quick, table1-discrete-2d-quick\n"
           "output = out\n");
  if (!s) return;
  sf_sweep *c = builtin(t, "table1-continuum-2d-quick"),
           *d = builtin(t, "table1-discrete-2d-quick");
  if (!c || !d) return;
  SF_CHECK_INT(t, (int)s->nparts, 2);
  SF_CHECK_INT(t, (int)s->nruns, (int)(c->nruns + d->nruns));
  SF_CHECK(t, strcmp(s->base, "continuum-2d + discrete-2d") == 0);
  size_t kD = SIZE_MAX, kd = SIZE_MAX;
  for (size_t k = 0; k < s->naxes; k++) {
    if (strcmp(s->axes[k].key, "orifice.D") == 0) kD = k;
    if (strcmp(s->axes[k].key, "material.d") == 0) kd = k;
  }
  SF_CHECK(t, kD != SIZE_MAX && kd != SIZE_MAX);
  if (kD == SIZE_MAX || kd == SIZE_MAX) return;
  SF_CHECK_INT(t, (int)s->axes[kD].nvalues, (int)(c->nruns + d->nruns)); /* both vary D, zipped */
  for (size_t i = 0; i < s->nruns; i++) {
    bool first = i < c->nruns;
    const sf_sweep *p = first ? c : d;
    const sf_sweep_run *part_run = &p->runs[first ? i : i - c->nruns], *run = &s->runs[i];
    char name[400], dir[1400], log[1400], exit_path[1400], want[1400];
    snprintf(name, sizeof name, "%s/%s", p->name, part_run->name);
    SF_CHECK(t, strcmp(run->name, name) == 0);
    snprintf(dir, sizeof dir, "out/%s/%s", p->name, part_run->name);
    SF_CHECK(t, strcmp(run->dir, dir) == 0);
    SF_CHECK(t, strcmp(run->base, p->base) == 0);
    SF_CHECK_INT(t, (int)run->nsets, (int)part_run->nsets);
    for (size_t k = 0; k < run->nsets && k < part_run->nsets; k++)
      SF_CHECK(t, strcmp(run->sets[k], part_run->sets[k]) == 0);
    sf_sweep_log_paths(s, i, log, exit_path, sizeof log);
    snprintf(want, sizeof want, "out/%s/logs/%s.log", p->name, part_run->name);
    SF_CHECK(t, strcmp(log, want) == 0);
    snprintf(want, sizeof want, "out/%s/logs/%s.exit", p->name, part_run->name);
    SF_CHECK(t, strcmp(exit_path, want) == 0);
    SF_CHECK(t, strcmp(s->axes[kD].values[run->value_index[kD]], find_set(run, "orifice.D")) == 0);
    if (first)
      SF_CHECK(t, run->value_index[kd] == SF_SWEEP_NO_VALUE);
    else
      SF_CHECK(t,
               strcmp(s->axes[kd].values[run->value_index[kd]], find_set(run, "material.d")) == 0);
    sf_case cs;
    sf_error err;
    sf_status st = sf_sweep_run_case(s, i, &cs, &err);
    if (st != SF_OK) fprintf(stderr, "  %s\n", err.message);
    SF_CHECK_INT(t, st, SF_OK);
    if (st == SF_OK) SF_CHECK_INT(t, cs.model.kind, first ? SF_MODEL_CONTINUUM : SF_MODEL_DISCRETE);
  }
  /* The emitted command of a discrete run names its own base. */
  char *line = sf_sweep_command(s, s->nruns - 1, NULL);
  SF_CHECK(t, line && strstr(line, "siloflow run discrete-2d ") == line);
  free(line);
  sf_error err;
  SF_CHECK_INT(t, sf_sweep_set_output(s, "elsewhere", &err), SF_OK);
  SF_CHECK(t, strncmp(s->runs[0].dir, "elsewhere/table1-continuum-2d-quick/", 36) == 0);
  SF_CHECK(t, strcmp(s->parts[1]->output, "elsewhere/table1-discrete-2d-quick") == 0);
  SF_CHECK(t, strcmp(s->parts[1]->runs[0].dir, s->runs[c->nruns].dir) == 0);
  sf_sweep_destroy(&s);
  sf_sweep_destroy(&c);
  sf_sweep_destroy(&d);

  /* [outputs]: a part that was run elsewhere keeps its directories, also under -o. */
  s = load(t,
           "[sweep]\nname = both\nparts = table1-continuum-2d-quick, "
           "table1-discrete-2d-quick\noutput = out\n"
           "[outputs]\ntable1-discrete-2d-quick = /scratch/disc\n");
  if (s) {
    SF_CHECK(t, strcmp(s->runs[0].dir, "out/table1-continuum-2d-quick/D=0.4375") == 0);
    SF_CHECK(t, strcmp(s->runs[3].dir, "/scratch/disc/d=2mm_D=12mm") == 0);
    SF_CHECK_INT(t, sf_sweep_set_output(s, "elsewhere", &err), SF_OK);
    SF_CHECK(t, strcmp(s->runs[0].dir, "elsewhere/table1-continuum-2d-quick/D=0.4375") == 0);
    SF_CHECK(t, strcmp(s->runs[3].dir, "/scratch/disc/d=2mm_D=12mm") == 0);
    char log[1400];
    sf_sweep_log_paths(s, 3, log, NULL, sizeof log);
    SF_CHECK(t, strcmp(log, "/scratch/disc/logs/d=2mm_D=12mm.log") == 0);
    sf_sweep_destroy(&s);
  }
  expect_error(t,
               "[sweep]\nparts = table1-continuum-2d-quick\n[outputs]\ntable1-pseudo3d-quick = x\n",
               "bad.ini:4", "table1-pseudo3d-quick", "not the name of a part");
  expect_error(t, "[sweep]\nbase = continuum-2d\n[outputs]\ntable1-pseudo3d-quick = x\n",
               "bad.ini:4", "[outputs]", "combined sweep");
  expect_error(t, "[sweep]\nbase = continuum-2d\nparts = table1-continuum-2d-quick\n", "bad.ini:3",
               "parts", "no base of its own");
  expect_error(t, "[sweep]\nparts = table1-continuum-2d-quick\n[vary]\norifice.D = 0.5, 0.6\n",
               "bad.ini:2", "parts", "[vary]");
  expect_error(t, "[sweep]\nparts = table1-continuum-2d-quick, no-such-sweep\n", "bad.ini:2",
               "parts", "no-such-sweep");
  expect_error(t, "[sweep]\nparts = table1-quick\n", "bad.ini:2", "table1-quick",
               "combines sweeps itself");
  expect_error(t, "[sweep]\nparts = table1-pseudo3d-quick, table1-pseudo3d-quick\n", "bad.ini:2",
               "two parts are named", "table1-pseudo3d-quick");
}

/* A sweep of 3D sphere runs with their pseudo-3D continuum twins (a combined sweep of two part
 * files), on hand-made summaries: the spheres are a group of their own (not fitted with the 2D
 * disks' A5-A8), eq. 3.4 is fitted to them (Q_A following it with known constants: recovered to
 * 1e-5, the fit's convergence tolerance), and the thin-silo table holds, per D in increasing
 * order, the correlation of docs/model.md §5 at the run's phi_b computed here independently
 * (1e-12: the same formula in another order of operations), the ratio and the twin at the same
 * D and W (the run at another W is not one). */
static void thin_silo_report_against_the_correlation(sf_test *t) {
  char root[] = "/tmp/sf_test_thin_XXXXXX";
  if (!mkdtemp(root)) {
    SF_CHECK(t, false);
    return;
  }
  const double g = 9.81, rho = 2500, W = 0.0035, d = 0.001129, cD = 0.45, cW = 0.30;
  const double Dv[3] = {0.008, 0.006, 0.010}, phi[3] = {0.53, 0.526, 0.52};
  char path[1400], text[4096];
  snprintf(path, sizeof path, "%s/spheres.ini", root);
  write_text(path,
             "[sweep]\nname = spheres\nbase = discrete-3d-thin-quick\n"
             "[vary]\norifice.D = 8mm, 6mm, 10mm\n");
  snprintf(path, sizeof path, "%s/twins.ini", root);
  write_text(path,
             "[sweep]\nname = twins\nbase = continuum-pseudo3d-quick\nmode = zip\n"
             "[vary]\norifice.D = 6mm, 8mm, 8mm\ngeometry.W = 3.5mm, 3.5mm, 5mm\n");
  snprintf(text, sizeof text,
           "[sweep]\nname = thin\noutput = %s/out\nparts = %s/spheres.ini, %s/twins.ini\n", root,
           root, root);
  sf_sweep *s = load(t, text);
  if (!s) return;
  SF_CHECK_INT(t, s->nruns, 6);
  snprintf(path, sizeof path, "%s/out", root);
  mkdir(path, 0755);
  snprintf(path, sizeof path, "%s/out/spheres", root);
  mkdir(path, 0755);
  snprintf(path, sizeof path, "%s/out/twins", root);
  mkdir(path, 0755);
  const double Qtwin[3] = {1.1e-3, 2.2e-3, 3.3e-3};
  for (size_t i = 0; i < s->nruns; i++) {
    mkdir(s->runs[i].dir, 0755);
    snprintf(path, sizeof path, "%s/summary.json", s->runs[i].dir);
    if (i < 3) {
      double A = Dv[i] / W, QA = cD * pow(A, 1.5) / sqrt(1 + (cD / cW) * (cD / cW) * A);
      double Q = rho * phi[i] * sqrt(g * pow(W, 5)) * QA;
      snprintf(text, sizeof text,
               "{\"model\": \"discrete\", \"dimension\": 3, \"L\": 0.02, \"W\": %.17g, \"D\": "
               "%.17g, \"d\": %.17g, \"y0\": 0.003, \"g\": %g, \"rho_p\": %g, \"phi_b\": %.17g, "
               "\"mass_flow_rate\": %.17g, \"mass_flow_rate_stderr\": %.17g, \"status\": \"ok\"}",
               W, Dv[i], d, g, rho, phi[i], Q, 0.02 * Q);
    } else {
      double Dt = i == 3 ? 0.006 : 0.008, Wt = i == 5 ? 0.005 : W;
      snprintf(text, sizeof text,
               "{\"model\": \"continuum\", \"dimension\": \"pseudo-3d\", \"L\": 0.02, \"W\": "
               "%.17g, \"D\": %.17g, \"d\": %.17g, \"y0\": 0.003, \"g\": %g, \"rho_p\": %g, "
               "\"phi_b\": 0.6, \"mass_flow_rate\": %.17g, \"mass_flow_rate_stderr\": %.17g, "
               "\"status\": \"ok\"}",
               Wt, Dt, d, g, rho, Qtwin[i - 3], 0.01 * Qtwin[i - 3]);
    }
    write_text(path, text);
  }
  sf_sweep_results *res = NULL;
  sf_error err;
  sf_sweep_analysis *a = collect_and_analyse(t, s, &res);
  if (a) {
    SF_CHECK_INT(t, a->count[SF_GROUP_DISCRETE_3D], 3);
    SF_CHECK_INT(t, a->count[SF_GROUP_DISCRETE], 0);
    SF_CHECK_INT(t, a->count[SF_GROUP_PSEUDO3D], 3);
    SF_CHECK(t, sf_sweep_analysis_fit(a, SF_GROUP_DISCRETE, "A8") == NULL);
    double e;
    SF_CHECK_REL(t, sf_sweep_analysis_param(a, SF_GROUP_DISCRETE_3D, "3.4", "c_D", &e), cD, 1e-5);
    SF_CHECK_REL(t, sf_sweep_analysis_param(a, SF_GROUP_DISCRETE_3D, "3.4", "c_W", &e), cW, 1e-5);
    sf_sweep_thin_row rows[4];
    memset(rows, 0, sizeof rows);
    SF_CHECK_INT(t, sf_sweep_thin_rows(a, rows, 4), 3);
    /* in D order: 6, 8, 10 mm = runs 1, 0, 2 of the spheres' part */
    const size_t order[3] = {1, 0, 2};
    for (int k = 0; k < 3; k++) {
      size_t i = order[k];
      const sf_sweep_thin_row *r = &rows[k];
      double A = Dv[i] / W, GD = 1 - 1.0 * exp(-0.1 * Dv[i] / d), GW = 1 - 0.46 * exp(-0.1 * W / d);
      double Qc = rho * phi[i] * sqrt(g * pow(W, 5)) * GD * GW * 0.51 * pow(A, 1.5) /
                  sqrt(1 + pow(0.51 / 0.68, 2) * A);
      double Q = rho * phi[i] * sqrt(g * pow(W, 5)) * cD * pow(A, 1.5) /
                 sqrt(1 + (cD / cW) * (cD / cW) * A);
      SF_CHECK_REL(t, r->D, Dv[i], 1e-15);
      SF_CHECK_REL(t, r->phi_b, phi[i], 1e-15);
      SF_CHECK_REL(t, r->Q, Q, 1e-15);
      SF_CHECK_REL(t, r->Q_err, 0.02 * Q, 1e-15);
      SF_CHECK_REL(t, r->Q_correlation, Qc, 1e-12);
      SF_CHECK_REL(t, r->ratio, Q / Qc, 1e-12);
      SF_CHECK(t, strcmp(s->runs[a->points[r->point].run].name, k == 0   ? "spheres/D=6mm"
                                                                : k == 1 ? "spheres/D=8mm"
                                                                         : "spheres/D=10mm") == 0);
    }
    SF_CHECK_REL(t, rows[0].Q_twin, Qtwin[0], 1e-15);
    SF_CHECK_REL(t, rows[0].Q_twin_err, 0.01 * Qtwin[0], 1e-15);
    SF_CHECK_REL(t, rows[1].Q_twin, Qtwin[1], 1e-15); /* not the run at W = 5 mm */
    SF_CHECK(t, rows[2].twin == SF_SWEEP_NO_VALUE && isnan(rows[2].Q_twin));
    /* thin-silo.csv: the same numbers (written with 10 significant digits) */
    snprintf(path, sizeof path, "%s/out/analysis/thin-silo.csv", root);
    sf_table *tab = NULL;
    SF_CHECK_INT(t, sf_table_read(path, &tab, &err), SF_OK);
    if (tab) {
      SF_CHECK_INT(t, tab->nrows, 3);
      const double *D = sf_table_column(tab, "D"), *Qc = sf_table_column(tab, "Q_correlation"),
                   *ratio = sf_table_column(tab, "ratio"), *Qp = sf_table_column(tab, "Q_pseudo3d");
      SF_CHECK(t, D && Qc && ratio && Qp);
      for (size_t k = 0; D && Qc && ratio && Qp && k < 3 && k < tab->nrows; k++) {
        SF_CHECK_REL(t, D[k], rows[k].D, 1e-9);
        SF_CHECK_REL(t, Qc[k], rows[k].Q_correlation, 1e-9);
        SF_CHECK_REL(t, ratio[k], rows[k].ratio, 1e-9);
        if (k < 2) SF_CHECK_REL(t, Qp[k], Qtwin[k], 1e-9);
      }
      sf_table_destroy(&tab);
    }
    bool seen_q = false, seen_qa = false;
    for (size_t k = 0; k < a->nfigures; k++) {
      unsigned w = 0, h = 0;
      seen_q |= strcmp(a->figures[k].name, "Q_vs_D_thin") == 0;
      seen_qa |= strcmp(a->figures[k].name, "QA_vs_A_3d") == 0;
      SF_CHECK(t, png_ok(a->figures[k].path, &w, &h));
    }
    SF_CHECK(t, seen_q && seen_qa);
    sf_sweep_provenance prov = {1.0, 1, 1};
    SF_CHECK_INT(t, sf_sweep_write_report(s, res, a, &prov, &err), SF_OK);
    snprintf(path, sizeof path, "%s/out/report.md", root);
    char *md = slurp(path);
    SF_CHECK(t, md && strstr(md, "Thin silo: Q(D) of the 3D spheres"));
    /* the correlation at D = 6 mm in g/s as the table prints it (%.4g) */
    char cell[64];
    snprintf(cell, sizeof cell, "| %.4g |", rows[0].Q_correlation * 1e3);
    SF_CHECK(t, md && strstr(md, cell));
    free(md);
  }
  sf_sweep_analysis_destroy(&a);
  sf_sweep_results_destroy(&res);
  sf_sweep_destroy(&s);
}

/* The cost model of the 3D spheres is not below their measured CPU cost (bench/RESULTS.md,
 * "The 3D run": 12.5 s for discrete-3d-thin-quick with its deposition; for discrete-3d-thin
 * 1500 - 1700 s per simulated second, so 1020 s for its 0.6 s before the deposition): a SLURM
 * request below it would be killed. */
static void sphere_estimate_covers_the_measured_cost(sf_test *t) {
  sf_case c;
  sf_error err;
  SF_CHECK_INT(t, sf_case_load(&c, "discrete-3d-thin-quick", &err), SF_OK);
  SF_CHECK(t, sf_sweep_estimate(&c).seconds >= 12.5);
  SF_CHECK_INT(t, sf_case_load(&c, "discrete-3d-thin", &err), SF_OK);
  SF_CHECK(t, sf_sweep_estimate(&c).seconds >= 1020);
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(product_expands_in_file_order),
      SF_TEST_ENTRY(ranges_are_linear_and_keep_units),
      SF_TEST_ENTRY(zip_pairs_values_and_name_keys_choose_names),
      SF_TEST_ENTRY(errors_name_file_line_and_key),
      SF_TEST_ENTRY(sweep_size_is_bounded),
      SF_TEST_ENTRY(shell_quoting_round_trips),
      SF_TEST_ENTRY(command_lines_reproduce_the_overrides),
      SF_TEST_ENTRY(slurm_script_requests_the_ranks),
      SF_TEST_ENTRY(results_csv_has_one_row_per_run),
      SF_TEST_ENTRY(builtin_sweeps_load_and_every_run_validates),
      SF_TEST_ENTRY(builtin_sweeps_reproduce_the_published_matrix),
      SF_TEST_ENTRY(combined_sweep_joins_its_parts),
      SF_TEST_ENTRY(analysis_recovers_known_constants),
      SF_TEST_ENTRY(thin_silo_report_against_the_correlation),
      SF_TEST_ENTRY(sphere_estimate_covers_the_measured_cost),
  };
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
