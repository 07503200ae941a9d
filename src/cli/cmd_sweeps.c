/* cmd_sweeps.c — `siloflow sweeps`: lists the built-in sweeps (the files sweeps/NAME.ini, compiled
 * in), one line each: name, number of runs, base case, description. `--show NAME` prints the sweep
 * file itself. */
#include <stdio.h>
#include <string.h>

#include "campaign/sweep.h"
#include "cli/cli.h"

static const sf_cli_option options[] = {
    {"--show", "NAME", "print the sweep file of the built-in sweep NAME"},
    {0, 0, 0},
};

static int cmd_main(const sf_cli_command *self, int argc, char **argv) {
  const char *show = NULL;
  for (int i = 1; i < argc;) {
    bool bad = false;
    if (sf_cli_take(argc, argv, &i, "--show", &show, &bad)) {
      if (bad) return 2;
      continue;
    }
    sf_cli_unknown_option(self, argv[i]);
    return 2;
  }
  const sf_builtin_text *list = sf_builtin_sweeps();
  if (show) {
    for (const sf_builtin_text *b = list; b->name; b++)
      if (strcmp(b->name, show) == 0) {
        fputs(b->text, stdout);
        return 0;
      }
    fprintf(stderr, "siloflow sweeps: no built-in sweep named '%s'; 'siloflow sweeps' lists them\n",
            show);
    return 2;
  }
  int status = 0;
  for (const sf_builtin_text *b = list; b->name; b++) {
    sf_sweep *s = NULL;
    sf_error err;
    char origin[128];
    snprintf(origin, sizeof origin, "builtin:%s", b->name);
    if (sf_sweep_load_string(&s, b->text, origin, NULL, &err) != SF_OK) {
      fprintf(stderr, "siloflow sweeps: %s\n", err.message);
      status = 4;
      continue;
    }
    printf("%-28s %4zu runs  base %-22s %s\n", s->name, s->nruns, s->base, s->description);
    sf_sweep_destroy(&s);
  }
  return status;
}

const sf_cli_command sf_cmd_sweeps = {
    "sweeps",
    "[--show NAME]",
    "list the built-in sweeps (the published run matrix and quick variants)",
    "Each line gives the sweep's name, its number of runs, its base case and a description. "
    "Run one with 'siloflow sweep NAME -j N'; '--show NAME' prints its sweep file, a starting "
    "point for your own.",
    options,
    cmd_main};
