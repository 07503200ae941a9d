/* main.c — the `siloflow` executable: dispatches to one command of the table in cli.c. */
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "cli/cli.h"
#include "siloflow/init.h"

static void print_usage(FILE *out) {
  fprintf(out,
          "usage: siloflow COMMAND [options]\n\n"
          "Granular discharge through a lateral orifice: continuum (mu(I)) and discrete\n"
          "(contact dynamics) solvers, the engineering predictor and the scaling-law fits.\n\n"
          "commands:\n");
  for (const sf_cli_command *const *c = sf_cli_commands(); *c; c++)
    fprintf(out, "  %-9s %s\n", (*c)->name, (*c)->summary);
  fprintf(out, "\n'siloflow COMMAND --help' describes one command; 'siloflow --version' prints the "
               "version.\nExit status: 0 done, 2 bad command line or case, 3 numerical failure, "
               "4 input/output error.\n");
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
  fprintf(stderr, "siloflow: unknown command '%s'; see 'siloflow --help'\n", argv[1]);
  return 2;
}
