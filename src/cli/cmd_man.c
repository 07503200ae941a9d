/* cmd_man.c — `siloflow man`: prints the siloflow(1) man page in roff (man macros).
 *
 * The page is generated, never written by hand: COMMANDS comes from the command tables
 * of the CLI (sf_cli_commands(): name, synopsis, summary, details, options, the same as
 * --help) and CASE FILE from the key table (sf_case_keys()), so the page cannot drift from
 * the program. The build writes it to BUILD/siloflow.1 (`man -l build/siloflow.1`).
 * roff escaping: backslash becomes \e, '-' becomes \- (a real minus, so that options can
 * be searched and copied), the micro sign becomes \(mc, and a line starting with '.' or '\''
 * is protected by \&. Hyphenation is off (.nh): option names must not be split. */
#include <string.h>

#include "cli/cli.h"
#include "core/case_internal.h"
#include "siloflow/case.h"
#include "siloflow/init.h"

static const sf_cli_option options[] = {{NULL, NULL, NULL}};

/* Writes text as roff body text (one input line per text line). */
static void roff_text(FILE *out, const char *text) {
  bool line_start = true;
  for (const char *p = text; *p; p++) {
    char ch = *p;
    if (line_start && (ch == '.' || ch == '\'')) fputs("\\&", out);
    line_start = false;
    if ((unsigned char)ch == 0xC2 && (unsigned char)p[1] == 0xB5) { /* MICRO SIGN */
      fputs("\\(mc", out);
      p++;
      continue;
    }
    switch (ch) {
      case '\\':
        fputs("\\e", out);
        break;
      case '-':
        fputs("\\-", out);
        break;
      case '\n':
        fputc('\n', out);
        line_start = true;
        break;
      default:
        fputc(ch, out);
    }
  }
}

static void roff_line(FILE *out, const char *text) {
  roff_text(out, text);
  fputc('\n', out);
}

static void print_commands(FILE *out) {
  fputs(".SH COMMANDS\n", out);
  for (const sf_cli_command *const *c = sf_cli_commands(); *c; c++) {
    const sf_cli_command *cmd = *c;
    fputs(".SS \"", out);
    roff_text(out, cmd->name);
    fputs("\"\n.B siloflow ", out);
    roff_text(out, cmd->name);
    fputs("\n", out);
    if (cmd->synopsis[0]) roff_line(out, cmd->synopsis);
    fputs(".PP\n", out);
    roff_line(out, cmd->summary);
    if (cmd->details) {
      fputs(".PP\n", out);
      roff_line(out, cmd->details);
    }
    for (const sf_cli_option *o = cmd->options; o && o->name; o++) {
      fputs(".TP\n\\fB", out);
      roff_text(out, o->name);
      fputs("\\fR", out);
      if (o->arg) {
        fputs(" \\fI", out);
        roff_text(out, o->arg);
        fputs("\\fR", out);
      }
      fputc('\n', out);
      roff_line(out, o->doc);
    }
  }
}

static void print_case_file(FILE *out) {
  fputs(".SH CASE FILE\n", out);
  roff_line(out,
            "A case file is an INI file with the sections [case], [model], [geometry], "
            "[orifice], [material], [numerics] and [output]; lines starting with ';' or '#' "
            "are comments. Each key is written once, as 'key = value'. A key that is not "
            "written takes its default; an unknown section or key, a duplicate key, a "
            "malformed number, a wrong unit or a value out of range is an error (exit status "
            "2) that names the file, the line, the key and the accepted values.");
  fputs(".PP\n", out);
  roff_line(out,
            "Values are SI (m, s, kg/m^3, m/s^2). Lengths accept the suffixes km, m, cm, mm, "
            "um (or \xc2\xb5m) and nm, times s, ms and us, wall-clock times s, ms, min and h: "
            "10mm, 190um, 0.5ms and '2.5e-3 m' are all valid. Booleans are true/false, "
            "yes/no, on/off or 1/0. Any key can be overridden on the command line with "
            "--set SECTION.KEY=VALUE. 'siloflow cases --show NAME' prints a complete case "
            "file.");
  const char *section = "";
  for (const sf_key *k = sf_case_keys(); k->name; k++) {
    if (strcmp(section, k->section) != 0) {
      section = k->section;
      fprintf(out, ".SS \"[%s]\"\n", section);
    }
    char range[160];
    sf_case_key_range_text(k, range, sizeof range);
    const char *unit = sf_unit_symbol(k->unit);
    fputs(".TP\n.B ", out);
    roff_text(out, k->name);
    fputs("\n", out);
    roff_text(out, k->doc);
    fputs(".\n.br\n", out);
    fputs("Type ", out);
    roff_text(out, sf_case_key_type_name(k));
    if (unit[0]) {
      fputs(", unit ", out);
      roff_text(out, unit);
    }
    fputs(", default ", out);
    roff_text(out, k->default_value);
    fputs("; accepted: ", out);
    roff_text(out, range);
    fputs(".\n", out);
  }
}

static void print_builtin_cases(FILE *out) {
  fputs(".SH BUILT-IN CASES\n", out);
  for (const sf_builtin_text *b = sf_builtin_cases(); b->name; b++) {
    sf_case c;
    sf_error err;
    fputs(".TP\n.B ", out);
    roff_text(out, b->name);
    fputc('\n', out);
    if (sf_case_load_string(&c, b->text, b->name, &err) == SF_OK)
      roff_line(out, c.info.description);
    else
      roff_line(out, "(does not load; see siloflow cases)");
  }
}

static int cmd_main(const sf_cli_command *self, int argc, char **argv) {
  if (argc > 1) {
    sf_cli_unknown_option(self, argv[1]);
    return 2;
  }
  FILE *out = stdout;
  fprintf(out, ".\\\" siloflow(1), generated by 'siloflow man' from the command and key tables.\n");
  fputs(".TH SILOFLOW 1 \"\" \"siloflow ", out);
  roff_text(out, sf_version());
  fputs("\" \"User Commands\"\n.nh\n.ad l\n", out);
  fputs(".SH NAME\nsiloflow \\- granular discharge from silos through a lateral orifice\n", out);
  fputs(".SH SYNOPSIS\n", out);
  for (const sf_cli_command *const *c = sf_cli_commands(); *c; c++) {
    fputs(".B siloflow ", out);
    roff_text(out, (*c)->name);
    fputc('\n', out);
    if ((*c)->synopsis[0]) roff_line(out, (*c)->synopsis);
    fputs(".br\n", out);
  }
  fputs(".B siloflow\n\\-\\-help | \\-\\-version\n", out);
  fputs(".SH DESCRIPTION\n", out);
  roff_line(out,
            "siloflow simulates the discharge of a granular material from a silo through an "
            "orifice in a side wall: a continuum model (incompressible mu(I) visco-plastic "
            "Navier-Stokes with a volume-of-fluid free surface, pure 2D or thickness-averaged "
            "pseudo-3D with side-wall friction) and a discrete model (2D non-smooth contact "
            "dynamics of rigid disks). It measures the steady flow rate and the outlet "
            "profiles, predicts flow rates from the experimental scaling laws and fits those "
            "laws to tables of runs.");
  fputs(".PP\n", out);
  roff_line(out, "'siloflow COMMAND --help' prints the help of one command.");
  print_commands(out);
  print_case_file(out);
  print_builtin_cases(out);
  fputs(
      ".SH EXIT STATUS\n.TP\n.B 0\ndone\n.TP\n.B 2\nbad command line or case (the message "
      "names the file, line, key and the accepted range or the nearest valid key)\n.TP\n.B 3\n"
      "no result: a numerical failure (the last good state is kept), or no steady discharge by "
      "the end of the run (the outputs are kept; summary.json status says why)\n.TP\n.B 4\n"
      "input/output error\n.TP\n.B 130\nSIGINT or SIGTERM stopped a run after saving its "
      "checkpoint; 'siloflow run \\-\\-resume \\-o DIR' continues it\n",
      out);
  fputs(".SH ENVIRONMENT\n", out);
  fputs(".TP\n.B OMP_WAIT_POLICY\n", out);
  roff_line(out,
            "When it is not set, siloflow sets it to passive and executes itself once more, so "
            "that idle OpenMP threads sleep rather than spin on cores shared with other jobs; a "
            "value set by the user is kept.");
  fputs(".TP\n.B OMP_NUM_THREADS\n", out);
  roff_line(out,
            "Threads of a run when neither --threads nor numerics.threads gives a number "
            "(default: all cores). The other OMP_* variables are read by the OpenMP library.");
  fputs(".TP\n.B SILOFLOW_CACHE\n", out);
  roff_line(out,
            "Directory of the discrete packing cache (default $XDG_CACHE_HOME/siloflow, else "
            "~/.cache/siloflow).");
  fputs(".SH EXAMPLES\n", out);
  static const char *const examples[][2] = {
      {"siloflow cases", "the built-in cases"},
      {"siloflow run continuum-2d-quick -o runs/quick",
       "a coarse continuum silo in about a second"},
      {"siloflow run continuum-2d --set orifice.D=0.4375",
       "the reference case with another orifice"},
      {"siloflow run --resume -o runs/quick", "continue an interrupted run from its checkpoint"},
      {"siloflow predict --geometry rect --D 10mm --W 3.5mm --d 190um",
       "an engineering prediction"},
      {"siloflow sweep table1-continuum-2d -j 2", "a campaign: runs, fits, figures, report"},
      {"siloflow sweep table1-pseudo3d-quick -j 2", "9 coarse pseudo-3D runs and their fits"},
      {"siloflow fit --law 3.4 "
       "runs/sweeps/table1-pseudo3d-quick/analysis/fit-continuum-pseudo3d.csv",
       "fit law 3.4 to the table of that sweep's runs"},
      {"siloflow man > siloflow.1; man -l siloflow.1", "read this page"},
  };
  for (size_t i = 0; i < sizeof examples / sizeof examples[0]; i++) {
    fputs(".TP\n.B ", out);
    roff_line(out, examples[i][0]);
    roff_line(out, examples[i][1]);
  }
  fputs(".SH FILES\n", out);
  roff_line(out,
            "A run writes into its run directory (default runs/CASE-TIMESTAMP/): case.ini "
            "(the complete effective case), summary.json, flow.csv, outlet.csv, surface.csv, "
            "ParaView files, checkpoint.h5, figures/*.png and log.txt.");
  fputs(".SH SEE ALSO\n", out);
  roff_line(out, "The documentation in docs/ of the source tree, docs/cases.md for the keys.");
  return ferror(out) ? 4 : 0;
}

const sf_cli_command sf_cmd_man = {
    "man",
    "",
    "print the siloflow(1) man page (roff)",
    "Prints the manual page, generated from the command tables and the case-file key table, "
    "to standard output: 'siloflow man > siloflow.1; man -l siloflow.1'.",
    options,
    cmd_main,
};
