/* sweep_spec.c — reads a sweep file (INI, through inih) and expands it into runs.
 *
 * Expansion (docs/sweep.md): with axes k = 0..K-1 of n_k values, `product` makes
 * prod n_k runs, run r taking value (r / prod_{j>k} n_j) mod n_k of axis k (the first
 * axis varies slowest, like nested loops written in file order); `zip` needs every
 * n_k equal to n and makes n runs, run r taking value r of every axis. A range
 * "a:b:n" stands for the n values a + (b - a) i / (n - 1), i = 0..n-1 (n = 1: a), written
 * with 10 significant digits and the unit suffix of a and b.
 *
 * Combined sweeps ([sweep] parts = A, B): each part is loaded (a file path relative to the
 * combining file's directory, or a built-in name), re-rooted at <output>/<part name>, and its
 * runs are appended in order as PART/RUN with their own base and overrides; the axes are the
 * union of the parts' keys in order of first appearance, each holding the values of every
 * part that varies it (a run's index points into its own part's stretch of values).
 *
 * Line numbers: inih's handler does not receive them in Debian's build, so the text is
 * fed through a reader that counts the lines it hands out; the handler reads the count. */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <errno.h>
#include <ini.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "campaign/sweep.h"
#include "core/text.h"

/* ---- Small owned-string helpers ----------------------------------------------------------- */

static char *dup_text(const char *s) {
  size_t n = strlen(s) + 1;
  char *d = malloc(n);
  if (d) memcpy(d, s, n);
  return d;
}

/* Appends a copy of text to a list of n texts. The list grows by doubling (to 1, 2, 4, ...
 * entries, when n is 0 or a power of two), so a list of n values costs O(n), not the O(n^2) of
 * one realloc per value (a 100000-value range took over 10 s under AddressSanitizer). */
static bool push_text(char ***list, size_t *n, const char *text) {
  char **grown = *list;
  if ((*n & (*n - 1)) == 0) {
    grown = realloc(*list, (*n ? 2 * *n : 1) * sizeof **list);
    if (!grown) return false;
  }
  *list = grown;
  grown[*n] = dup_text(text);
  if (!grown[*n]) return false;
  (*n)++;
  return true;
}

static void free_texts(char **list, size_t n) {
  for (size_t i = 0; i < n; i++) free(list[i]);
  free(list);
}

/* ---- The parser state ----------------------------------------------------------------------- */

typedef struct reader_state {
  const char *p; /* next unread character */
  int line;      /* number of lines handed to inih so far */
  int long_line; /* first line longer than inih's buffer (0: none) */
  bool indented; /* the last line handed out starts with a blank (inih: a continuation) */
} reader_state;

typedef struct parse_state {
  sf_sweep *s;
  reader_state *rd;
  sf_error *err;
  bool failed;
  char last_section[32];
  char last_key[96];
  bool seen_name, seen_base, seen_mode, seen_output, seen_description, seen_name_keys, seen_parts;
  char name_keys[1024];
  int name_keys_line;
  char parts[1024];
  int parts_line;
  size_t nfixed_outputs;     /* [outputs] PART = DIR lines of a combined sweep */
  char outputs[16][2][1024]; /* part name, its output root */
  int outputs_line[16];
  char dir[1024];
} parse_state;

static char *read_line(char *str, int num, void *stream) {
  reader_state *rd = stream;
  if (*rd->p == '\0') return NULL;
  rd->line++;
  rd->indented = *rd->p == ' ' || *rd->p == '\t';
  int k = 0;
  while (*rd->p && *rd->p != '\n') {
    if (k < num - 1)
      str[k++] = *rd->p;
    else if (!rd->long_line)
      rd->long_line = rd->line;
    rd->p++;
  }
  if (*rd->p == '\n') rd->p++;
  str[k] = '\0';
  return str;
}

static int fail(parse_state *ps, const char *section, const char *name, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

static int fail(parse_state *ps, const char *section, const char *name, const char *fmt, ...) {
  if (ps->failed) return 0;
  char what[640];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(what, sizeof what, fmt, ap);
  va_end(ap);
  sf_error_set(ps->err, SF_ERR_INPUT, "%s:%d: [%s] %s: %s", ps->s->origin, ps->rd->line, section,
               name, what);
  ps->failed = true;
  return 0;
}

static const char *const sweep_keys[] = {"name",   "description", "base",  "mode",
                                         "output", "name_keys",   "parts", NULL};

static const char *nearest(const char *word, const char *const *choices) {
  const char *best = NULL;
  size_t best_d = (size_t)-1;
  for (const char *const *c = choices; *c; c++) {
    size_t d = sf_edit_distance(word, *c);
    if (d < best_d) {
      best_d = d;
      best = *c;
    }
  }
  return best_d <= 3 ? best : NULL;
}

/* Splits "a:b:n" into its n values; false (with a message) when malformed. */
static bool expand_range(parse_state *ps, const char *section, const char *key, const char *text,
                         sf_sweep_axis *axis) {
  char buf[1024];
  snprintf(buf, sizeof buf, "%s", text);
  char *parts[3];
  int np = 0;
  for (char *tok = buf; np < 3; np++) {
    parts[np] = tok;
    char *colon = strchr(tok, ':');
    if (!colon) {
      np++;
      break;
    }
    *colon = '\0';
    tok = colon + 1;
  }
  if (np != 3 || strchr(parts[2], ':')) {
    fail(ps, section, key, "range '%s' must be start:stop:count", text);
    return false;
  }
  double a = 0, b = 0;
  char ua[16], ub[16];
  for (int k = 0; k < 2; k++) {
    char t[96];
    sf_trim_copy(t, sizeof t, parts[k]);
    char *end;
    errno = 0;
    double v = sf_strtod(t, &end);
    if (end == t || errno) {
      fail(ps, section, key, "range '%s': '%s' is not a number", text, t);
      return false;
    }
    char *unit = k == 0 ? ua : ub;
    snprintf(unit, 16, "%s", end);
    for (char *c = unit; *c; c++)
      if (!isalpha((unsigned char)*c)) {
        fail(ps, section, key, "range '%s': '%s' is not a number with a unit suffix", text, t);
        return false;
      }
    if (k == 0)
      a = v;
    else
      b = v;
  }
  if (strcmp(ua, ub) != 0) {
    fail(ps, section, key, "range '%s': start and stop have different units ('%s', '%s')", text, ua,
         ub);
    return false;
  }
  char t[32];
  sf_trim_copy(t, sizeof t, parts[2]);
  char *end;
  long n = strtol(t, &end, 10);
  if (end == t || *end || n < 1 || n > SF_SWEEP_MAX_RUNS) {
    fail(ps, section, key, "range '%s': count '%s' must be an integer in [1, %d] (the most runs)",
         text, t, SF_SWEEP_MAX_RUNS);
    return false;
  }
  for (long i = 0; i < n; i++) {
    double v = n == 1 ? a : a + (b - a) * (double)i / (double)(n - 1);
    char val[64];
    snprintf(val, sizeof val, "%.10g%s", v, ua);
    if (!push_text(&axis->values, &axis->nvalues, val)) {
      fail(ps, section, key, "out of memory");
      return false;
    }
  }
  return true;
}

static bool add_values(parse_state *ps, const char *section, const char *key, const char *value,
                       sf_sweep_axis *axis) {
  char buf[1024];
  snprintf(buf, sizeof buf, "%s", value);
  char trimmed[1024];
  sf_trim_copy(trimmed, sizeof trimmed, buf);
  if (trimmed[0] == '\0') {
    fail(ps, section, key, "empty list of values");
    return false;
  }
  if (!strchr(trimmed, ',') && strchr(trimmed, ':'))
    return expand_range(ps, section, key, trimmed, axis);
  size_t count = 0;
  for (char *p = trimmed; *p; p++) count += (*p == ',');
  char *tok = trimmed;
  for (size_t k = 0; k <= count; k++) {
    char *comma = strchr(tok, ',');
    if (comma) *comma = '\0';
    char v[256];
    sf_trim_copy(v, sizeof v, tok);
    if (v[0] == '\0' && k == count && count > 0) break; /* a trailing comma: the list goes on */
    if (v[0] == '\0') {
      fail(ps, section, key, "empty value in the list '%s' (value %zu)", value, k + 1);
      return false;
    }
    if (strchr(v, ':')) {
      fail(ps, section, key, "'%s': a range start:stop:count must be the key's only value", v);
      return false;
    }
    if (!push_text(&axis->values, &axis->nvalues, v)) {
      fail(ps, section, key, "out of memory");
      return false;
    }
    tok = comma ? comma + 1 : tok + strlen(tok);
  }
  return true;
}

static bool is_case_key(const char *name) {
  const char *dot = strchr(name, '.');
  return dot && dot != name && dot[1] != '\0' && !strchr(dot + 1, '.');
}

static int handler(void *user, const char *section, const char *name, const char *value) {
  parse_state *ps = user;
  sf_sweep *s = ps->s;
  if (ps->failed) return 0;
  bool continuation =
      ps->rd->indented && strcmp(section, ps->last_section) == 0 && strcmp(name, ps->last_key) == 0;
  snprintf(ps->last_section, sizeof ps->last_section, "%s", section);
  snprintf(ps->last_key, sizeof ps->last_key, "%s", name);
  if (strcmp(section, "sweep") == 0) {
    char v[1024];
    sf_trim_copy(v, sizeof v, value);
    bool *seen = NULL;
    if (strcmp(name, "name") == 0) {
      seen = &ps->seen_name;
      if (strlen(v) >= sizeof s->name || v[0] == '\0')
        return fail(ps, section, name, "must be 1 to %zu characters", sizeof s->name - 1);
      for (const char *c = v; *c; c++)
        if (!isalnum((unsigned char)*c) && *c != '-' && *c != '_' && *c != '.')
          return fail(ps, section, name, "'%s': use letters, digits, '-', '_' and '.'", v);
      memcpy(s->name, v, strlen(v) + 1); /* fits: checked above */
    } else if (strcmp(name, "description") == 0) {
      seen = &ps->seen_description;
      sf_trim_copy(s->description, sizeof s->description, v); /* truncated to fit */
    } else if (strcmp(name, "base") == 0) {
      seen = &ps->seen_base;
      if (v[0] == '\0')
        return fail(ps, section, name, "empty: name a built-in case or a case file");
      struct stat st;
      char path[2048];
      if (v[0] != '/' && ps->dir[0])
        snprintf(path, sizeof path, "%s/%s", ps->dir, v);
      else
        snprintf(path, sizeof path, "%s", v);
      bool looks_like_path = strchr(v, '/') || strstr(v, ".ini");
      if (stat(path, &st) == 0 && S_ISREG(st.st_mode)) {
        if (strlen(path) >= sizeof s->base) return fail(ps, section, name, "path too long");
        memcpy(s->base, path, strlen(path) + 1); /* fits: checked above */
      } else if (looks_like_path) {
        return fail(ps, section, name, "no case file '%s'", path);
      } else {
        snprintf(s->base, sizeof s->base, "%s", v);
      }
    } else if (strcmp(name, "mode") == 0) {
      seen = &ps->seen_mode;
      if (strcmp(v, "product") == 0)
        s->mode = SF_SWEEP_PRODUCT;
      else if (strcmp(v, "zip") == 0)
        s->mode = SF_SWEEP_ZIP;
      else
        return fail(ps, section, name, "'%s' is not one of product|zip", v);
    } else if (strcmp(name, "output") == 0) {
      seen = &ps->seen_output;
      if (v[0] == '\0' || strlen(v) >= sizeof s->output - 300)
        return fail(ps, section, name, "must be a directory path of 1 to %zu characters",
                    sizeof s->output - 301);
      snprintf(s->output, sizeof s->output, "%s", v);
    } else if (strcmp(name, "name_keys") == 0) {
      seen = &ps->seen_name_keys;
      snprintf(ps->name_keys, sizeof ps->name_keys, "%s", v);
      ps->name_keys_line = ps->rd->line;
    } else if (strcmp(name, "parts") == 0) {
      seen = &ps->seen_parts;
      if (v[0] == '\0') return fail(ps, section, name, "empty: name the sweeps to combine");
      snprintf(ps->parts, sizeof ps->parts, "%s", v);
      ps->parts_line = ps->rd->line;
    } else {
      const char *near = nearest(name, sweep_keys);
      if (near) return fail(ps, section, name, "unknown key (did you mean '%s'?)", near);
      return fail(ps, section, name,
                  "unknown key (keys: name, description, base, mode, output, name_keys, parts)");
    }
    if (*seen) return fail(ps, section, name, "duplicate key");
    *seen = true;
    return 1;
  }
  if (strcmp(section, "vary") == 0) {
    if (!is_case_key(name))
      return fail(ps, section, name, "not a case key: write SECTION.KEY, e.g. orifice.D");
    sf_sweep_axis *axis = NULL;
    for (size_t k = 0; k < s->naxes; k++)
      if (strcmp(s->axes[k].key, name) == 0) axis = &s->axes[k];
    if (axis && !continuation)
      return fail(ps, section, name, "duplicate key (first on line %d)", axis->line);
    if (!axis) {
      if (strlen(name) >= sizeof axis->key) return fail(ps, section, name, "key too long");
      sf_sweep_axis *grown = realloc(s->axes, (s->naxes + 1) * sizeof *grown);
      if (!grown) return fail(ps, section, name, "out of memory");
      s->axes = grown;
      axis = &s->axes[s->naxes++];
      memset(axis, 0, sizeof *axis);
      snprintf(axis->key, sizeof axis->key, "%s", name);
      axis->line = ps->rd->line;
      axis->in_name = true;
    }
    return add_values(ps, section, name, value, axis) ? 1 : 0;
  }
  if (strcmp(section, "set") == 0) {
    if (!is_case_key(name))
      return fail(ps, section, name, "not a case key: write SECTION.KEY, e.g. numerics.cells");
    char v[1024];
    sf_trim_copy(v, sizeof v, value);
    if (v[0] == '\0') return fail(ps, section, name, "empty value");
    size_t klen = strlen(name);
    for (size_t k = 0; k < s->nfixed; k++)
      if (strncmp(s->fixed[k], name, klen) == 0 && s->fixed[k][klen] == '=')
        return fail(ps, section, name, "duplicate key");
    char assignment[1200];
    snprintf(assignment, sizeof assignment, "%s=%s", name, v);
    if (!push_text(&s->fixed, &s->nfixed, assignment))
      return fail(ps, section, name, "out of memory");
    return 1;
  }
  if (strcmp(section, "outputs") == 0) {
    char v[1024];
    sf_trim_copy(v, sizeof v, value);
    if (v[0] == '\0')
      return fail(ps, section, name, "empty: give the output root of part %s", name);
    for (size_t k = 0; k < ps->nfixed_outputs; k++)
      if (strcmp(ps->outputs[k][0], name) == 0) return fail(ps, section, name, "duplicate key");
    if (ps->nfixed_outputs >= 16) return fail(ps, section, name, "more than 16 parts");
    if (strlen(name) >= sizeof ps->outputs[0][0] || strlen(v) >= sizeof ps->outputs[0][1] - 300)
      return fail(ps, section, name, "too long");
    snprintf(ps->outputs[ps->nfixed_outputs][0], sizeof ps->outputs[0][0], "%s", name);
    snprintf(ps->outputs[ps->nfixed_outputs][1], sizeof ps->outputs[0][1], "%s",
             v); /* like output */
    ps->outputs_line[ps->nfixed_outputs++] = ps->rd->line;
    return 1;
  }
  static const char *const sections[] = {"sweep", "vary", "set", "outputs", NULL};
  const char *near = nearest(section, sections);
  if (near)
    return fail(ps, section, name, "unknown section [%s] (did you mean [%s]?)", section, near);
  return fail(ps, section, name,
              "unknown section [%s] (sections: [sweep], [vary], [set], [outputs])", section);
}

/* ---- Expansion ---- */

static void sanitise(char *dst, size_t n, const char *src) {
  size_t k = 0;
  for (const char *c = src; *c && k + 1 < n; c++)
    dst[k++] = (isalnum((unsigned char)*c) || *c == '.' || *c == '+' || *c == '-') ? *c : '-';
  dst[k] = '\0';
}

static void free_runs(sf_sweep *s) {
  for (size_t r = 0; r < s->nruns; r++) {
    free(s->runs[r].value_index);
    free_texts(s->runs[r].sets, s->runs[r].nsets);
  }
  free(s->runs);
  s->runs = NULL;
  s->nruns = 0;
}

static sf_status make_dirs(sf_sweep *s, sf_error *err) {
  for (size_t r = 0; r < s->nruns; r++) {
    int n = snprintf(s->runs[r].dir, sizeof s->runs[r].dir, "%s/%s", s->output, s->runs[r].name);
    if (n < 0 || (size_t)n >= sizeof s->runs[r].dir)
      return sf_error_set(err, SF_ERR_INPUT, "%s: output path '%s/%s' is too long", s->origin,
                          s->output, s->runs[r].name);
  }
  return SF_OK;
}

static int by_name_then_index(const void *a, const void *b) {
  const sf_sweep_run *ra = *(const sf_sweep_run *const *)a, *rb = *(const sf_sweep_run *const *)b;
  int c = strcmp(ra->name, rb->name);
  return c ? c : (ra > rb) - (ra < rb);
}

/* The first run r whose name an earlier run q already has (the smallest such r, and the first
 * q), found by sorting (O(n log n): a sweep may have SF_SWEEP_MAX_RUNS runs); r = 0 when the
 * names are distinct. false when out of memory. */
static bool first_repeated_name(const sf_sweep *s, size_t *q, size_t *r) {
  *q = *r = 0;
  if (s->nruns < 2) return true;
  sf_sweep_run **sorted = malloc(s->nruns * sizeof *sorted);
  if (!sorted) return false;
  for (size_t i = 0; i < s->nruns; i++) sorted[i] = &s->runs[i];
  qsort(sorted, s->nruns, sizeof *sorted, by_name_then_index);
  for (size_t i = 1; i < s->nruns; i++) /* a group of equal names: its first two, by index */
    if (strcmp(sorted[i]->name, sorted[i - 1]->name) == 0 &&
        (i < 2 || strcmp(sorted[i - 1]->name, sorted[i - 2]->name) != 0)) {
      size_t second = (size_t)(sorted[i] - s->runs);
      if (*r == 0 || second < *r) {
        *r = second;
        *q = (size_t)(sorted[i - 1] - s->runs);
      }
    }
  free(sorted);
  return true;
}

static sf_status expand(sf_sweep *s, sf_error *err) {
  size_t nruns = 1;
  if (s->mode == SF_SWEEP_ZIP && s->naxes > 0) {
    nruns = s->axes[0].nvalues;
    if (nruns > SF_SWEEP_MAX_RUNS)
      return sf_error_set(err, SF_ERR_INPUT, "%s:%d: [vary] %s: %zu runs, over the limit of %d",
                          s->origin, s->axes[0].line, s->axes[0].key, nruns, SF_SWEEP_MAX_RUNS);
    for (size_t k = 1; k < s->naxes; k++)
      if (s->axes[k].nvalues != nruns)
        return sf_error_set(
            err, SF_ERR_INPUT,
            "%s:%d: [vary] %s: mode = zip needs lists of equal length, but it has %zu "
            "values and %s (line %d) has %zu",
            s->origin, s->axes[k].line, s->axes[k].key, s->axes[k].nvalues, s->axes[0].key,
            s->axes[0].line, nruns);
  } else {
    for (size_t k = 0; k < s->naxes; k++) {
      if (nruns > SF_SWEEP_MAX_RUNS / s->axes[k].nvalues)
        return sf_error_set(err, SF_ERR_INPUT,
                            "%s:%d: [vary] %s: the product has over %d runs (the limit)", s->origin,
                            s->axes[k].line, s->axes[k].key, SF_SWEEP_MAX_RUNS);
      nruns *= s->axes[k].nvalues;
    }
  }
  s->runs = calloc(nruns, sizeof *s->runs);
  if (!s->runs)
    return sf_error_set(err, SF_ERR_NOMEM, "%s: cannot hold %zu runs", s->origin, nruns);
  s->nruns = nruns;
  for (size_t r = 0; r < nruns; r++) {
    sf_sweep_run *run = &s->runs[r];
    run->value_index = calloc(s->naxes ? s->naxes : 1, sizeof *run->value_index);
    if (!run->value_index) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
    size_t rest = r;
    for (size_t k = s->naxes; k-- > 0;) {
      if (s->mode == SF_SWEEP_ZIP) {
        run->value_index[k] = r;
      } else {
        run->value_index[k] = rest % s->axes[k].nvalues;
        rest /= s->axes[k].nvalues;
      }
    }
    snprintf(run->base, sizeof run->base, "%s", s->base);
    for (size_t k = 0; k < s->nfixed; k++)
      if (!push_text(&run->sets, &run->nsets, s->fixed[k]))
        return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
    size_t len = 0;
    run->name[0] = '\0';
    for (size_t k = 0; k < s->naxes; k++) {
      const char *v = s->axes[k].values[run->value_index[k]];
      char assignment[1200];
      snprintf(assignment, sizeof assignment, "%s=%s", s->axes[k].key, v);
      if (!push_text(&run->sets, &run->nsets, assignment))
        return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
      if (!s->axes[k].in_name) continue;
      char part[400], clean[256];
      sanitise(clean, sizeof clean, v);
      snprintf(part, sizeof part, "%s%s=%s", len ? "_" : "", s->axes[k].label, clean);
      if (len + strlen(part) >= sizeof run->name)
        return sf_error_set(err, SF_ERR_INPUT, "%s: run name too long ('%s...'); use name_keys",
                            s->origin, run->name);
      memcpy(run->name + len, part, strlen(part) + 1);
      len += strlen(part);
    }
    if (len == 0) snprintf(run->name, sizeof run->name, "run-%zu", r);
  }
  size_t q = 0, r = 0;
  if (!first_repeated_name(s, &q, &r)) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  if (r > 0)
    return sf_error_set(err, SF_ERR_INPUT,
                        "%s: runs %zu and %zu both get the name '%s': add the distinguishing keys "
                        "to name_keys, or remove repeated values",
                        s->origin, q + 1, r + 1, s->runs[r].name);
  return make_dirs(s, err);
}

static sf_status apply_name_keys(sf_sweep *s, const char *list, int line, sf_error *err) {
  /* Labels: the name after the dot, unless two axes share it. */
  for (size_t k = 0; k < s->naxes; k++) {
    const char *short_name = strchr(s->axes[k].key, '.') + 1;
    bool shared = false;
    for (size_t j = 0; j < s->naxes; j++)
      if (j != k && strcmp(strchr(s->axes[j].key, '.') + 1, short_name) == 0) shared = true;
    snprintf(s->axes[k].label, sizeof s->axes[k].label, "%s", shared ? s->axes[k].key : short_name);
  }
  if (!list[0]) return SF_OK;
  for (size_t k = 0; k < s->naxes; k++) s->axes[k].in_name = false;
  char buf[1024];
  snprintf(buf, sizeof buf, "%s", list);
  for (char *tok = strtok(buf, ", \t"); tok; tok = strtok(NULL, ", \t")) {
    bool found = false;
    for (size_t k = 0; k < s->naxes; k++)
      if (strcmp(tok, s->axes[k].key) == 0 || strcmp(tok, s->axes[k].label) == 0) {
        s->axes[k].in_name = true;
        found = true;
      }
    if (!found)
      return sf_error_set(err, SF_ERR_INPUT,
                          "%s:%d: [sweep] name_keys: '%s' is not a key of [vary]", s->origin, line,
                          tok);
  }
  return SF_OK;
}

/* ---- Combined sweeps (top of file) ---- */

/* The sweeps being loaded, innermost first: a part that names one of them is a cycle. */
typedef struct load_chain {
  const char *origin;
  const struct load_chain *up;
} load_chain;

static sf_status sweep_load(sf_sweep **out, const char *name_or_path, const load_chain *chain,
                            sf_error *err);
static sf_status sweep_load_string(sf_sweep **out, const char *text, const char *origin,
                                   const char *dir, const load_chain *chain, sf_error *err);

/* The file path a part token names (relative to dir when it looks like a path). */
static void part_path(const char *tok, const char *dir, char *path, size_t size) {
  bool looks_like_path = strchr(tok, '/') || strstr(tok, ".ini");
  if (looks_like_path && tok[0] != '/' && dir && dir[0])
    snprintf(path, size, "%s/%s", dir, tok);
  else
    snprintf(path, size, "%s", tok);
}

/* Whether origin a and path b name the same sweep (the same file, or the same built-in). */
static bool same_sweep(const char *a, const char *b) {
  struct stat sa, sb;
  if (stat(a, &sa) == 0 && stat(b, &sb) == 0)
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  if (strncmp(a, "builtin:", 8) == 0 && stat(b, &sb) != 0) return strcmp(a + 8, b) == 0;
  return false;
}

/* SF_ERR_INPUT if the part at path is one of the sweeps being loaded. */
static sf_status check_cycle(const char *origin, int line, const char *tok, const char *path,
                             const load_chain *chain, sf_error *err) {
  for (const load_chain *c = chain; c; c = c->up)
    if (same_sweep(c->origin, path)) {
      if (c == chain)
        return sf_error_set(err, SF_ERR_INPUT,
                            "%s:%d: [sweep] parts: '%s' is this sweep itself: a sweep cannot "
                            "be a part of itself",
                            origin, line, tok);
      return sf_error_set(err, SF_ERR_INPUT,
                          "%s:%d: [sweep] parts: '%s' is %s, which names this sweep as a "
                          "part: a cycle of combined sweeps",
                          origin, line, tok, c->origin);
    }
  return SF_OK;
}

static sf_status add_part(sf_sweep *s, const char *tok, int line, const char *dir,
                          const load_chain *chain, sf_error *err) {
  char path[2048];
  part_path(tok, dir, path, sizeof path);
  sf_status st = check_cycle(s->origin, line, tok, path, chain, err);
  if (st != SF_OK) return st;
  sf_error inner;
  sf_error_clear(&inner);
  sf_sweep *p = NULL;
  st = sweep_load(&p, path, chain, &inner);
  if (st != SF_OK)
    return sf_error_set(err, st, "%s:%d: [sweep] parts: %s", s->origin, line, inner.message);
  if (p->nparts) {
    sf_sweep_destroy(&p);
    return sf_error_set(err, SF_ERR_INPUT,
                        "%s:%d: [sweep] parts: '%s' combines sweeps itself; name its parts instead",
                        s->origin, line, tok);
  }
  for (size_t q = 0; q < s->nparts; q++)
    if (strcmp(s->parts[q]->name, p->name) == 0) {
      sf_sweep_destroy(&p);
      return sf_error_set(err, SF_ERR_INPUT,
                          "%s:%d: [sweep] parts: two parts are named '%s' (they would share "
                          "one output directory)",
                          s->origin, line, s->parts[q]->name);
    }
  sf_sweep **grown = realloc(s->parts, (s->nparts + 1) * sizeof *grown);
  if (!grown) {
    sf_sweep_destroy(&p);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  }
  s->parts = grown;
  s->parts[s->nparts++] = p;
  return SF_OK;
}

/* Re-roots each part at <output>/<part name>, except those whose output [outputs] gives, and
 * takes the run directories from the parts. */
static sf_status root_parts(sf_sweep *s, sf_error *err) {
  for (size_t q = 0; q < s->nparts; q++) {
    if (s->parts[q]->output_fixed) continue;
    char root[1100];
    snprintf(root, sizeof root, "%s/%s", s->output, s->parts[q]->name);
    sf_status st = sf_sweep_set_output(s->parts[q], root, err);
    if (st != SF_OK) return st;
  }
  size_t i = 0;
  for (size_t q = 0; q < s->nparts; q++)
    for (size_t r = 0; r < s->parts[q]->nruns && i < s->nruns; r++, i++)
      snprintf(s->runs[i].dir, sizeof s->runs[i].dir, "%s", s->parts[q]->runs[r].dir);
  return SF_OK;
}

/* [outputs] PART = DIR: that part's runs live in DIR (where it was run alone), whatever the
 * combined sweep's output. */
static sf_status fix_outputs(sf_sweep *s, const parse_state *ps, sf_error *err) {
  for (size_t k = 0; k < ps->nfixed_outputs; k++) {
    sf_sweep *part = NULL;
    for (size_t q = 0; q < s->nparts; q++)
      if (strcmp(s->parts[q]->name, ps->outputs[k][0]) == 0) part = s->parts[q];
    if (!part)
      return sf_error_set(err, SF_ERR_INPUT, "%s:%d: [outputs] %s: not the name of a part (%s)",
                          s->origin, ps->outputs_line[k], ps->outputs[k][0], ps->parts);
    sf_status st = sf_sweep_set_output(part, ps->outputs[k][1], err);
    if (st != SF_OK) return st;
    part->output_fixed = true;
  }
  return SF_OK;
}

/* The axis of `key`, appended when new; SIZE_MAX when out of memory. */
static size_t union_axis(sf_sweep *s, const sf_sweep_axis *like) {
  for (size_t k = 0; k < s->naxes; k++)
    if (strcmp(s->axes[k].key, like->key) == 0) return k;
  sf_sweep_axis *grown = realloc(s->axes, (s->naxes + 1) * sizeof *grown);
  if (!grown) return SIZE_MAX;
  s->axes = grown;
  sf_sweep_axis *a = &s->axes[s->naxes];
  memset(a, 0, sizeof *a);
  snprintf(a->key, sizeof a->key, "%s", like->key);
  snprintf(a->label, sizeof a->label, "%s", like->label);
  a->line = like->line;
  return s->naxes++;
}

static sf_status combine(sf_sweep *s, const parse_state *ps, const load_chain *chain,
                         sf_error *err) {
  const char *list = ps->parts, *dir = ps->dir;
  int line = ps->parts_line;
  char buf[1024];
  snprintf(buf, sizeof buf, "%s", list);
  char *save = NULL; /* strtok_r: loading a part parses (and tokenises) its own file */
  for (char *tok = strtok_r(buf, ", \t", &save); tok; tok = strtok_r(NULL, ", \t", &save)) {
    sf_status st = add_part(s, tok, line, dir, chain, err);
    if (st != SF_OK) return st;
  }
  if (s->nparts == 0)
    return sf_error_set(err, SF_ERR_INPUT, "%s:%d: [sweep] parts: no sweep named", s->origin, line);
  size_t len = 0;
  for (size_t q = 0; q < s->nparts; q++) {
    int n =
        snprintf(s->base + len, sizeof s->base - len, "%s%s", q ? " + " : "", s->parts[q]->base);
    if (n < 0 || (size_t)n >= sizeof s->base - len) break; /* a label only: truncated is fine */
    len += (size_t)n;
  }
  sf_status st = fix_outputs(s, ps, err);
  if (st != SF_OK) return st;
  size_t total = 0;
  for (size_t q = 0; q < s->nparts; q++) total += s->parts[q]->nruns;
  if (total > SF_SWEEP_MAX_RUNS)
    return sf_error_set(err, SF_ERR_INPUT, "%s:%d: [sweep] parts: %zu runs, over the limit of %d",
                        s->origin, line, total, SF_SWEEP_MAX_RUNS);
  s->runs = calloc(total ? total : 1, sizeof *s->runs);
  if (!s->runs) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  /* Axes first (a run's value_index needs the final count), remembering where each part's
   * values start in the union. */
  size_t **where = calloc(s->nparts, sizeof *where), **start = calloc(s->nparts, sizeof *start);
  bool ok = where && start;
  for (size_t q = 0; ok && q < s->nparts; q++) {
    const sf_sweep *p = s->parts[q];
    where[q] = calloc(p->naxes ? p->naxes : 1, sizeof **where);
    start[q] = calloc(p->naxes ? p->naxes : 1, sizeof **start);
    ok = where[q] && start[q];
    for (size_t k = 0; ok && k < p->naxes; k++) {
      size_t m = union_axis(s, &p->axes[k]);
      ok = m != SIZE_MAX;
      if (!ok) break;
      where[q][k] = m;
      start[q][k] = s->axes[m].nvalues;
      for (size_t v = 0; ok && v < p->axes[k].nvalues; v++)
        ok = push_text(&s->axes[m].values, &s->axes[m].nvalues, p->axes[k].values[v]);
    }
  }
  for (size_t q = 0; ok && q < s->nparts; q++) {
    const sf_sweep *p = s->parts[q];
    for (size_t i = 0; ok && i < p->nruns; i++) {
      const sf_sweep_run *pr = &p->runs[i];
      sf_sweep_run *run = &s->runs[s->nruns++];
      int n = snprintf(run->name, sizeof run->name, "%s/%s", p->name, pr->name);
      if (n < 0 || (size_t)n >= sizeof run->name) {
        st = sf_error_set(err, SF_ERR_INPUT, "%s: run name '%s/%s' is too long", s->origin, p->name,
                          pr->name);
        ok = false;
        break;
      }
      snprintf(run->base, sizeof run->base, "%s", pr->base);
      run->value_index = malloc((s->naxes ? s->naxes : 1) * sizeof *run->value_index);
      ok = run->value_index != NULL;
      for (size_t k = 0; ok && k < s->naxes; k++) run->value_index[k] = SF_SWEEP_NO_VALUE;
      for (size_t k = 0; ok && k < p->naxes; k++)
        run->value_index[where[q][k]] = start[q][k] + pr->value_index[k];
      for (size_t k = 0; ok && k < pr->nsets; k++)
        ok = push_text(&run->sets, &run->nsets, pr->sets[k]);
    }
  }
  for (size_t q = 0; q < s->nparts; q++) {
    if (where) free(where[q]);
    if (start) free(start[q]);
  }
  free(where);
  free(start);
  if (st != SF_OK) return st;
  if (!ok) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  return root_parts(s, err);
}

sf_status sf_sweep_load_string(sf_sweep **out, const char *text, const char *origin,
                               const char *dir, sf_error *err) {
  return sweep_load_string(out, text, origin, dir, NULL, err);
}

static sf_status sweep_load_string(sf_sweep **out, const char *text, const char *origin,
                                   const char *dir, const load_chain *up, sf_error *err) {
  const load_chain chain = {origin, up};
  *out = NULL;
  sf_sweep *s = calloc(1, sizeof *s);
  if (!s) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  snprintf(s->origin, sizeof s->origin, "%s", origin);
  s->text = dup_text(text);
  reader_state rd = {text, 0, 0, false};
  parse_state ps = {0};
  ps.s = s;
  ps.rd = &rd;
  ps.err = err;
  snprintf(ps.dir, sizeof ps.dir, "%s", dir ? dir : "");
  int bad = ini_parse_stream(read_line, &rd, handler, &ps);
  sf_status st = SF_OK;
  if (!s->text)
    st = sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  else if (ps.failed)
    st = SF_ERR_INPUT;
  else if (rd.long_line)
    st = sf_error_set(err, SF_ERR_INPUT,
                      "%s:%d: line longer than %d characters "
                      "(continue a long list on indented lines)",
                      origin, rd.long_line, INI_MAX_LINE - 1);
  else if (bad)
    st = sf_error_set(err, SF_ERR_INPUT,
                      "%s:%d: not an INI line (expected [section] or KEY = VALUE)", origin, bad);
  else if (!ps.seen_base && !ps.seen_parts)
    st = sf_error_set(err, SF_ERR_INPUT,
                      "%s: [sweep] base is missing: name a built-in case or a case file (or "
                      "combine sweeps with parts)",
                      origin);
  else if (ps.seen_base && ps.seen_parts)
    st = sf_error_set(err, SF_ERR_INPUT,
                      "%s:%d: [sweep] parts: a combined sweep has no base of its own (each "
                      "part has its base)",
                      origin, ps.parts_line);
  else if (!ps.seen_parts && ps.nfixed_outputs)
    st = sf_error_set(err, SF_ERR_INPUT,
                      "%s:%d: [outputs] belongs to a combined sweep ([sweep] parts)", origin,
                      ps.outputs_line[0]);
  else if (ps.seen_parts && (s->naxes || s->nfixed || ps.seen_mode || ps.seen_name_keys))
    st = sf_error_set(err, SF_ERR_INPUT,
                      "%s:%d: [sweep] parts: a combined sweep has no [vary], [set], mode or "
                      "name_keys of its own (they belong to its parts)",
                      origin, ps.parts_line);
  if (st == SF_OK && !ps.seen_name) {
    /* The name defaults to the file stem. */
    const char *slash = strrchr(origin, '/');
    const char *colon = strrchr(origin, ':');
    const char *stem = slash ? slash + 1 : colon ? colon + 1 : origin;
    snprintf(s->name, sizeof s->name, "%s", stem);
    char *ext = strstr(s->name, ".ini");
    if (ext) *ext = '\0';
  }
  if (st == SF_OK && !ps.seen_output)
    snprintf(s->output, sizeof s->output, "runs/sweeps/%s", s->name);
  if (st == SF_OK && ps.seen_parts && up) {
    /* a part that combines sweeps itself is refused before its parts are loaded (one of them
     * may be the sweep that names it) */
    char buf[1024], path[2048];
    snprintf(buf, sizeof buf, "%s", ps.parts);
    char *save = NULL;
    for (char *tok = strtok_r(buf, ", \t", &save); st == SF_OK && tok;
         tok = strtok_r(NULL, ", \t", &save)) {
      part_path(tok, ps.dir, path, sizeof path);
      st = check_cycle(origin, ps.parts_line, tok, path, &chain, err);
    }
    if (st == SF_OK)
      st = sf_error_set(err, SF_ERR_INPUT,
                        "%s:%d: [sweep] parts: this part combines sweeps itself; name its "
                        "parts instead",
                        origin, ps.parts_line);
  } else if (st == SF_OK && ps.seen_parts) {
    st = combine(s, &ps, &chain, err);
  } else if (st == SF_OK) {
    st = apply_name_keys(s, ps.name_keys, ps.name_keys_line, err);
    if (st == SF_OK) st = expand(s, err);
  }
  if (st != SF_OK) {
    sf_sweep_destroy(&s);
    return st;
  }
  *out = s;
  return SF_OK;
}

sf_status sf_sweep_load(sf_sweep **out, const char *name_or_path, sf_error *err) {
  return sweep_load(out, name_or_path, NULL, err);
}

static sf_status sweep_load(sf_sweep **out, const char *name_or_path, const load_chain *chain,
                            sf_error *err) {
  *out = NULL;
  struct stat st;
  if (stat(name_or_path, &st) == 0 && S_ISREG(st.st_mode)) {
    FILE *f = fopen(name_or_path, "rb");
    if (!f)
      return sf_error_set(err, SF_ERR_IO, "%s: cannot open: %s", name_or_path, strerror(errno));
    size_t cap = (size_t)st.st_size + 1;
    char *text = malloc(cap);
    if (!text) {
      fclose(f);
      return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
    }
    size_t n = fread(text, 1, cap - 1, f);
    int bad = ferror(f);
    fclose(f);
    text[n] = '\0';
    if (bad) {
      free(text);
      return sf_error_set(err, SF_ERR_IO, "%s: read error", name_or_path);
    }
    char dir[1024];
    snprintf(dir, sizeof dir, "%s", name_or_path);
    char *slash = strrchr(dir, '/');
    if (slash)
      *slash = '\0';
    else
      snprintf(dir, sizeof dir, ".");
    sf_status s = sweep_load_string(out, text, name_or_path, dir, chain, err);
    free(text);
    return s;
  }
  char names[1024] = "";
  for (const sf_builtin_text *b = sf_builtin_sweeps(); b->name; b++) {
    if (strcmp(b->name, name_or_path) == 0) {
      char origin[128];
      snprintf(origin, sizeof origin, "builtin:%s", b->name);
      return sweep_load_string(out, b->text, origin, NULL, chain, err);
    }
    size_t len = strlen(names);
    snprintf(names + len, sizeof names - len, "%s%s", len ? ", " : "", b->name);
  }
  const char *nearest = NULL;
  size_t best = (size_t)-1, dist = 0;
  for (const sf_builtin_text *b = sf_builtin_sweeps(); b->name; b++)
    if (sf_is_near_miss(name_or_path, b->name, &dist) && dist < best) {
      best = dist;
      nearest = b->name;
    }
  if (nearest)
    return sf_error_set(
        err, SF_ERR_INPUT,
        "no sweep file or built-in sweep named '%s'; did you mean '%s'? (built-in: %s)",
        name_or_path, nearest, names[0] ? names : "none");
  return sf_error_set(err, SF_ERR_INPUT,
                      "no sweep file or built-in sweep named '%s' (built-in: %s)", name_or_path,
                      names[0] ? names : "none");
}

sf_status sf_sweep_set_output(sf_sweep *s, const char *root, sf_error *err) {
  if (!root[0] || strlen(root) >= sizeof s->output - 300)
    return sf_error_set(err, SF_ERR_USAGE, "output root '%s' is empty or too long", root);
  snprintf(s->output, sizeof s->output, "%s", root);
  return s->nparts ? root_parts(s, err) : make_dirs(s, err);
}

void sf_sweep_destroy(sf_sweep **sp) {
  if (!sp || !*sp) return;
  sf_sweep *s = *sp;
  free_runs(s);
  for (size_t k = 0; k < s->naxes; k++) free_texts(s->axes[k].values, s->axes[k].nvalues);
  free(s->axes);
  free_texts(s->fixed, s->nfixed);
  for (size_t q = 0; q < s->nparts; q++) sf_sweep_destroy(&s->parts[q]);
  free(s->parts);
  free(s->text);
  free(s);
  *sp = NULL;
}
