/* cli.c — option matching, help printing and nearest-option suggestions. */
#include "cli/cli.h"

#include <string.h>

#include "core/text.h"

const sf_cli_command *const *sf_cli_commands(void) {
  static const sf_cli_command *const commands[] = {
      &sf_cmd_run,   &sf_cmd_cases,  &sf_cmd_predict, &sf_cmd_fit,
      &sf_cmd_sweep, &sf_cmd_sweeps, &sf_cmd_man,     NULL,
  };
  return commands;
}

bool sf_cli_is_help(const char *arg) {
  return strcmp(arg, "-h") == 0 || strcmp(arg, "--help") == 0;
}

bool sf_cli_take(int argc, char **argv, int *i, const char *name, const char **value, bool *bad) {
  const char *arg = argv[*i];
  size_t n = strlen(name);
  if (strncmp(arg, name, n) != 0) return false;
  if (arg[n] == '\0') {
    if (value) {
      if (*i + 1 >= argc) {
        fprintf(stderr, "siloflow: option %s needs a value\n", name);
        *bad = true;
        *i += 1;
        return true;
      }
      *value = argv[*i + 1];
      *i += 2;
    } else {
      *i += 1;
    }
    return true;
  }
  if (arg[n] == '=' && value) {
    *value = arg + n + 1;
    *i += 1;
    return true;
  }
  return false;
}

void sf_cli_print_help(FILE *out, const sf_cli_command *cmd) {
  fprintf(out, "usage: siloflow %s %s\n\n%s\n", cmd->name, cmd->synopsis, cmd->summary);
  if (cmd->details) fprintf(out, "\n%s\n", cmd->details);
  if (cmd->options && cmd->options[0].name) {
    fprintf(out, "\noptions:\n");
    for (const sf_cli_option *o = cmd->options; o->name; o++) {
      char head[64];
      snprintf(head, sizeof head, "%s%s%s", o->name, o->arg ? " " : "", o->arg ? o->arg : "");
      fprintf(out, "  %-26s %s\n", head, o->doc);
    }
  }
}

void sf_cli_unknown_option(const sf_cli_command *cmd, const char *arg) {
  const char *best = NULL;
  size_t best_distance = (size_t)-1;
  char bare[128];
  snprintf(bare, sizeof bare, "%s", arg);
  char *eq = strchr(bare, '=');
  if (eq) *eq = '\0';
  for (const sf_cli_option *o = cmd->options; o && o->name; o++) {
    size_t dist = sf_edit_distance(bare, o->name);
    if (dist < best_distance) {
      best_distance = dist;
      best = o->name;
    }
  }
  if (best && best_distance <= 3)
    fprintf(stderr,
            "siloflow %s: unknown option '%s' (did you mean '%s'?); see 'siloflow %s --help'\n",
            cmd->name, arg, best, cmd->name);
  else
    fprintf(stderr, "siloflow %s: unknown option '%s'; see 'siloflow %s --help'\n", cmd->name, arg,
            cmd->name);
}
