/* main.c — the `siloflow` executable: dispatches to one command of the table in cli.c.
 *
 * Shared machines: libgomp's default lets an idle OpenMP thread spin for a while before it
 * sleeps, which on cores shared with other jobs made runs 3 to 40 times slower than with
 * OMP_WAIT_POLICY=passive (bench/RESULTS.md). libgomp reads the variable when it is loaded,
 * before main, so when the user has not set it the program sets it to passive and executes
 * itself once again (docs/outputs.md, "Environment"). A user's own setting is kept. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli/cli.h"
#include "core/text.h"
#include "siloflow/init.h"

static void print_usage(FILE *out) {
  fprintf(out,
          "usage: siloflow COMMAND [options]\n\n"
          "Granular discharge through a lateral orifice: continuum (mu(I)) and discrete\n"
          "(contact dynamics) solvers, the engineering predictor and the scaling-law fits.\n\n"
          "commands:\n");
  for (const sf_cli_command *const *c = sf_cli_commands(); *c; c++)
    fprintf(out, "  %-9s %s\n", (*c)->name, (*c)->summary);
  fprintf(out,
          "\n'siloflow COMMAND --help' describes one command; 'siloflow --version' prints the "
          "version.\nExit status: 0 done, 2 bad command line or case, 3 no result (numerical "
          "failure, or no steady discharge), 4 input/output error, 130 interrupted.\n");
}

/* Re-executes the program with OMP_WAIT_POLICY=passive unless the variable is set; returns
 * only when that is not needed or not possible (then the run goes on with the default). */
static void ensure_wait_policy(char **argv) {
  if (getenv("OMP_WAIT_POLICY")) return;
  if (setenv("OMP_WAIT_POLICY", "passive", 1) != 0) return;
  execv("/proc/self/exe", argv);
  if (strchr(argv[0], '/'))
    execv(argv[0], argv);
  else
    execvp(argv[0], argv);
}

/* Standard output is output like any file: what a full disk or a closed pipe refused is an
 * input/output error (exit status 4), not a success with the output lost. */
static int finish(int status) {
  errno = 0;
  if (fflush(stdout) != 0 || ferror(stdout)) {
    const int e = errno;
    fprintf(stderr, "siloflow: error: cannot write to standard output: %s\n",
            e ? strerror(e) : "write error");
    return status == 0 ? 4 : status;
  }
  return status;
}

static int dispatch(int argc, char **argv);

int main(int argc, char **argv) {
  ensure_wait_policy(argv);
  sf_init();
  return finish(dispatch(argc, argv));
}

static int dispatch(int argc, char **argv) {
  if (argc < 2) {
    print_usage(stderr);
    return 2;
  }
  if (sf_cli_is_help(argv[1])) {
    print_usage(stdout);
    return 0;
  }
  if (strcmp(argv[1], "--version") == 0 || strcmp(argv[1], "-V") == 0) {
    printf("siloflow %s\n", sf_version());
    return 0;
  }
  for (const sf_cli_command *const *c = sf_cli_commands(); *c; c++) {
    if (strcmp(argv[1], (*c)->name) == 0) {
      for (int i = 2; i < argc; i++) {
        if (strcmp(argv[i], "--") == 0) break;
        if (sf_cli_is_help(argv[i])) {
          sf_cli_print_help(stdout, *c);
          return 0;
        }
      }
      return (*c)->main(*c, argc - 1, argv + 1);
    }
  }
  const char *nearest = NULL;
  size_t best = (size_t)-1, dist = 0;
  for (const sf_cli_command *const *c = sf_cli_commands(); *c; c++)
    if (sf_is_near_miss(argv[1], (*c)->name, &dist) && dist < best) {
      best = dist;
      nearest = (*c)->name;
    }
  if (nearest)
    fprintf(stderr, "siloflow: unknown command '%s'; did you mean '%s'? (see 'siloflow --help')\n",
            argv[1], nearest);
  else
    fprintf(stderr, "siloflow: unknown command '%s'; see 'siloflow --help'\n", argv[1]);
  return 2;
}
