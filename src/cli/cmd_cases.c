/* cmd_cases.c — `siloflow cases`: the built-in cases and the keys of the case file.
 *
 *   siloflow cases                      one line per built-in case: name, model, dimension,
 *                                       description
 *   siloflow cases --keys [--markdown]  every key: section.key, type, unit, default, range,
 *                                       doc (--markdown: the table of docs/cases.md)
 *   siloflow cases --show CASE [--set SECTION.KEY=VALUE ...]
 *                                       the effective, validated case file of CASE
 *
 * Everything comes from the key table (case_keys.c) and the embedded cases/NAME.ini files. */
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "core/case_internal.h"
#include "siloflow/case.h"
#include "siloflow/status.h"

static const sf_cli_option options[] = {
    {"--keys", NULL, "list every key of the case file (type, unit, default, range, doc)"},
    {"--markdown", NULL, "with --keys: print a markdown table (the one in docs/cases.md)"},
    {"--show", "CASE", "print the effective case file of CASE (built-in name or file)"},
    {"--set", "SECTION.KEY=VALUE", "with --show: override a key (repeatable)"},
    {NULL, NULL, NULL},
};

static int list_cases(void) {
  int status = 0, width = 4;
  for (const sf_builtin_text *b = sf_builtin_cases(); b->name; b++)
    if ((int)strlen(b->name) > width) width = (int)strlen(b->name);
  for (const sf_builtin_text *b = sf_builtin_cases(); b->name; b++) {
    sf_case c;
    sf_error err;
    char origin[128];
    snprintf(origin, sizeof origin, "builtin:%s", b->name);
    if (sf_case_load_string(&c, b->text, origin, &err) != SF_OK) {
      fprintf(stderr, "siloflow cases: built-in case %s: %s\n", b->name, err.message);
      status = 2;
      continue;
    }
    char type[32], dimension[32];
    sf_case_value_text(&c, sf_case_find_key("model", "type"), type, sizeof type);
    sf_case_value_text(&c, sf_case_find_key("model", "dimension"), dimension, sizeof dimension);
    printf("%-*s  %-10s %-10s %s\n", width, b->name, type, dimension, c.info.description);
  }
  return status;
}

/* Markdown table cells must not contain '|'. */
static void print_markdown_cell(const char *text) {
  for (const char *p = text; *p; p++) {
    if (*p == '|')
      fputs("\\|", stdout);
    else
      putchar(*p);
  }
}

static void list_keys(bool markdown) {
  if (markdown) {
    printf("| key | type | unit | default | accepted | description |\n");
    printf("|---|---|---|---|---|---|\n");
  }
  for (const sf_key *k = sf_case_keys(); k->name; k++) {
    char range[160];
    sf_case_key_range_text(k, range, sizeof range);
    const char *unit = sf_unit_symbol(k->unit);
    if (markdown) {
      printf("| `%s.%s` | %s | %s | `%s` | ", k->section, k->name, sf_case_key_type_name(k),
             unit[0] ? unit : "-", k->default_value);
      print_markdown_cell(range);
      printf(" | ");
      print_markdown_cell(k->doc);
      printf(" |\n");
    } else {
      printf("%s.%s\n  type %s, unit %s, default %s\n  accepted: %s\n  %s\n", k->section, k->name,
             sf_case_key_type_name(k), unit[0] ? unit : "(none)", k->default_value, range, k->doc);
    }
  }
}

static int show_case(const char *name, int nset, const char *const *sets) {
  sf_case c;
  sf_error err;
  if (sf_case_load(&c, name, &err) != SF_OK) {
    fprintf(stderr, "siloflow cases: %s\n", err.message);
    return sf_status_exit_code(err.status);
  }
  for (int i = 0; i < nset; i++) {
    if (sf_case_set(&c, sets[i], &err) != SF_OK) {
      fprintf(stderr, "siloflow cases: %s\n", err.message);
      return sf_status_exit_code(err.status);
    }
  }
  if (sf_case_validate(&c, NULL, &err) != SF_OK) {
    fprintf(stderr, "siloflow cases: %s\n", err.message);
    return sf_status_exit_code(err.status);
  }
  char *text = sf_case_to_string(&c);
  if (!text) {
    fprintf(stderr, "siloflow cases: out of memory\n");
    return sf_status_exit_code(SF_ERR_NOMEM);
  }
  fputs(text, stdout);
  free(text);
  return 0;
}

static int cmd_main(const sf_cli_command *self, int argc, char **argv) {
  bool keys = false, markdown = false, bad = false;
  const char *show = NULL;
  const char **sets = calloc((size_t)argc + 1, sizeof *sets);
  int nset = 0;
  if (!sets) return sf_status_exit_code(SF_ERR_NOMEM);
  for (int i = 1; i < argc && !bad;) {
    const char *value = NULL;
    if (sf_cli_take(argc, argv, &i, "--keys", NULL, &bad)) {
      keys = true;
    } else if (sf_cli_take(argc, argv, &i, "--markdown", NULL, &bad)) {
      markdown = true;
    } else if (sf_cli_take(argc, argv, &i, "--show", &value, &bad)) {
      show = value;
    } else if (sf_cli_take(argc, argv, &i, "--set", &value, &bad)) {
      if (!bad) sets[nset++] = value;
    } else {
      sf_cli_unknown_option(self, argv[i]);
      bad = true;
    }
  }
  int status = 0;
  if (!bad && show && keys) {
    fprintf(stderr, "siloflow cases: --show and --keys do not go together\n");
    bad = true;
  } else if (!bad && markdown && !keys) {
    fprintf(stderr, "siloflow cases: --markdown goes with --keys\n");
    bad = true;
  } else if (!bad && nset > 0 && !show) {
    fprintf(stderr, "siloflow cases: --set goes with --show CASE\n");
    bad = true;
  }
  if (bad)
    status = 2;
  else if (keys)
    list_keys(markdown);
  else if (show)
    status = show_case(show, nset, sets);
  else
    status = list_cases();
  free(sets);
  return status;
}

const sf_cli_command sf_cmd_cases = {
    "cases",
    "[--keys [--markdown] | --show CASE [--set SECTION.KEY=VALUE ...]]",
    "list the built-in cases and the keys of the case file",
    "Without options, prints one line per built-in case: its name, model, dimension and "
    "description. --keys documents every key of the case file; --show prints the complete "
    "effective case file of a built-in case (or of a case file), after the --set overrides, "
    "as `siloflow run` would write it into case.ini.",
    options,
    cmd_main,
};
