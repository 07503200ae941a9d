/* cli.h — the command-line layer: one table per command, shared by parsing, --help and
 * the man page (`siloflow man` prints roff generated from these tables).
 *
 * Each command lives in its own cmd_<name>.c and defines one sf_cli_command. A
 * command's main returns the process exit status (docs/outputs.md: 0 done, 2 bad command
 * line or case, 3 numerical failure, 4 input/output error). */
#ifndef SF_CLI_H
#define SF_CLI_H

#include <stdbool.h>
#include <stdio.h>

typedef struct sf_cli_option {
  const char *name; /* "--D", "-o", or "--json"; NULL ends the table */
  const char *arg;  /* placeholder of its value ("LENGTH"), NULL for a flag */
  const char *doc;  /* one line */
} sf_cli_option;

typedef struct sf_cli_command {
  const char *name;     /* "predict" */
  const char *synopsis; /* "[options]" */
  const char *summary;  /* one line */
  const char *details;  /* a paragraph for --help and the man page (may be NULL) */
  const sf_cli_option *options;
  int (*main)(const struct sf_cli_command *self, int argc, char **argv);
} sf_cli_command;

/* The commands, NULL-terminated, in the order of `siloflow --help`. */
const sf_cli_command *const *sf_cli_commands(void);

/* Prints `siloflow NAME --help`. */
void sf_cli_print_help(FILE *out, const sf_cli_command *cmd);

/* Option matching for a command's own loop over argv. If argv[*i] is `name` (or
 * `name=VALUE`), returns true, stores the value (next argument or after '=') in
 * *value for options with an argument, and advances *i past what it consumed. A
 * missing value prints an error naming the option and sets *bad. */
bool sf_cli_take(int argc, char **argv, int *i, const char *name, const char **value, bool *bad);
/* True when argv[i] is -h or --help. */
bool sf_cli_is_help(const char *arg);
/* Prints "siloflow CMD: unknown option X (nearest: Y); see `siloflow CMD --help`". */
void sf_cli_unknown_option(const sf_cli_command *cmd, const char *arg);

/* Each command, defined in its cmd_*.c file. */
extern const sf_cli_command sf_cmd_run;
extern const sf_cli_command sf_cmd_cases;
extern const sf_cli_command sf_cmd_predict;
extern const sf_cli_command sf_cmd_fit;
extern const sf_cli_command sf_cmd_sweep;
extern const sf_cli_command sf_cmd_sweeps;
extern const sf_cli_command sf_cmd_man;

#endif
