/* cmd_sweep.c — placeholder until the command is written (replaced by its owner). */
#include "cli/cli.h"

static const sf_cli_option options[] = {{0, 0, 0}};

static int cmd_main(const sf_cli_command *self, int argc, char **argv) {
  (void)argc;
  (void)argv;
  fprintf(stderr, "siloflow %s: not available yet\n", self->name);
  return 2;
}

const sf_cli_command sf_cmd_sweep = {"sweep", "[options]", "(not available yet)", NULL, options, cmd_main};
