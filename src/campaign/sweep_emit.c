/* sweep_emit.c — the command line of each run of a sweep, and the commands file.
 *
 * A run's command is `EXE run BASE -o DIR --set K=V ... --quiet`, every word quoted
 * for a POSIX shell with single quotes ('...'; a quote inside becomes '\''), so the line
 * can be pasted into bash, fed to `parallel` or to `xargs -d '\n' -n 1 sh -c`. Paths
 * (DIR, and BASE when it is a file) are made absolute from opt->workdir so that the
 * line works from any directory of a shared file system. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "campaign/sweep.h"

/* Appends ch at out[k] when it fits (keeping room for the terminating NUL). */
static void put(char *out, size_t n, size_t *k, char ch) {
  if (*k + 1 < n) out[*k] = ch;
  (*k)++;
}

size_t sf_shell_quote(char *out, size_t n, const char *text) {
  size_t k = 0;
  bool plain = text[0] != '\0';
  for (const char *c = text; *c; c++)
    if (!((*c >= 'a' && *c <= 'z') || (*c >= 'A' && *c <= 'Z') || (*c >= '0' && *c <= '9') ||
          strchr("/._-+=:,@%", *c)))
      plain = false;
  if (!plain) put(out, n, &k, '\'');
  for (const char *c = text; *c; c++) {
    if (*c == '\'' && !plain) {
      /* close the quote, an escaped quote, reopen: ' -> '\'' */
      put(out, n, &k, '\'');
      put(out, n, &k, '\\');
      put(out, n, &k, '\'');
      put(out, n, &k, '\'');
    } else {
      put(out, n, &k, *c);
    }
  }
  if (!plain) put(out, n, &k, '\'');
  if (n) out[k < n ? k : n - 1] = '\0';
  return k;
}

/* A growing string. */
typedef struct strbuf {
  char *p;
  size_t len, cap;
  bool bad;
} strbuf;

static void sb_add(strbuf *b, const char *text) {
  size_t n = strlen(text);
  if (b->bad) return;
  if (b->len + n + 1 > b->cap) {
    size_t cap = b->cap ? b->cap : 256;
    while (b->len + n + 1 > cap) cap *= 2;
    char *grown = realloc(b->p, cap);
    if (!grown) {
      b->bad = true;
      return;
    }
    b->p = grown;
    b->cap = cap;
  }
  memcpy(b->p + b->len, text, n + 1);
  b->len += n;
}

static void sb_word(strbuf *b, const char *word) {
  size_t need = sf_shell_quote(NULL, 0, word) + 1;
  char *q = malloc(need);
  if (!q) {
    b->bad = true;
    return;
  }
  sf_shell_quote(q, need, word);
  if (b->len) sb_add(b, " ");
  sb_add(b, q);
  free(q);
}

static void absolute(char *out, size_t n, const char *path, const char *workdir) {
  if (path[0] == '/' || !workdir || !workdir[0])
    snprintf(out, n, "%s", path);
  else if (strncmp(path, "./", 2) == 0)
    snprintf(out, n, "%s/%s", workdir, path + 2);
  else
    snprintf(out, n, "%s/%s", workdir, path);
}

static bool base_is_file(const char *base) {
  struct stat st;
  return strchr(base, '/') || (stat(base, &st) == 0 && S_ISREG(st.st_mode));
}

char *sf_sweep_command(const sf_sweep *s, size_t i, const sf_emit_options *opt) {
  const sf_sweep_run *run = &s->runs[i];
  strbuf b = {0};
  char path[2048];
  sb_word(&b, opt && opt->exe ? opt->exe : "siloflow");
  sb_word(&b, "run");
  if (base_is_file(run->base)) {
    absolute(path, sizeof path, run->base, opt ? opt->workdir : NULL);
    sb_word(&b, path);
  } else {
    sb_word(&b, run->base);
  }
  sb_word(&b, "-o");
  absolute(path, sizeof path, run->dir, opt ? opt->workdir : NULL);
  sb_word(&b, path);
  for (size_t k = 0; k < run->nsets; k++) {
    sb_word(&b, "--set");
    sb_word(&b, run->sets[k]);
  }
  sb_word(&b, "--quiet");
  if (b.bad) {
    free(b.p);
    return NULL;
  }
  return b.p;
}

sf_status sf_sweep_emit_commands(const sf_sweep *s, const sf_emit_options *opt, const char *path,
                                 sf_error *err) {
  FILE *f = fopen(path, "w");
  if (!f) return sf_error_set(err, SF_ERR_IO, "%s: cannot write the commands file", path);
  fprintf(f,
          "# siloflow sweep %s: %zu runs, one command per line (generated from %s).\n"
          "# Run them with e.g.  parallel -j 4 < %s\n"
          "#                or   grep -v '^#' %s | xargs -d '\\n' -n 1 -P 4 sh -c\n"
          "# then gather the results with: siloflow sweep %s --collect -o %s\n",
          s->name, s->nruns, s->origin, path, path, s->origin, s->output);
  sf_status st = SF_OK;
  for (size_t i = 0; i < s->nruns && st == SF_OK; i++) {
    char *line = sf_sweep_command(s, i, opt);
    if (!line)
      st = sf_error_set(err, SF_ERR_NOMEM, "out of memory");
    else
      fprintf(f, "%s\n", line);
    free(line);
  }
  if (fclose(f) != 0 && st == SF_OK) st = sf_error_set(err, SF_ERR_IO, "%s: write error", path);
  return st;
}
