/* sweep_results.c — the state of each run of a sweep and the results table results.csv.
 *
 * A run is finished when its directory holds a complete summary.json: the run writes it
 * last (atomically), so a file that parses as a JSON object with a "status" string is
 * complete. Status "ok" is success; "clogged" is a result too (the discrete model ends a
 * run whose outlet stopped flowing that way); anything else is a failure. The runner
 * also leaves <output>/logs/<run>.log (the run's stdout and stderr) and <run>.exit
 * ("exit N" or "signal N"); they give the reason of a run that ended without a summary.
 *
 * results.csv: one row per run of the sweep, columns `run, state`, the varied keys
 * (SI numbers when the key is numeric, e.g. 2mm -> 0.002), every summary.json field
 * (the union over runs, in order of first appearance; numbers with 15 significant
 * digits, or 16 or 17 where needed to re-read exactly; null and absent -> empty cell; true/false ->
 * 1/0; arrays flattened: a two-element *_window array into *_window_start/_end, others
 * into key_0, key_1, ...; objects into key.sub), and `failure` (the reason of a failed
 * run, empty otherwise). Text cells are quoted when they hold a comma or a quote. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "campaign/sweep.h"
#include "core/text.h"

const char *sf_run_state_name(sf_run_state s) {
  switch (s) {
    case SF_RUN_PENDING:
      return "pending";
    case SF_RUN_INCOMPLETE:
      return "incomplete";
    case SF_RUN_DONE:
      return "done";
    case SF_RUN_FAILED:
      return "failed";
  }
  return "?";
}

static char *read_file(const char *path, size_t max) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  size_t cap = 4096, len = 0;
  char *text = malloc(cap);
  while (text) {
    if (len + 1 >= cap) {
      if (cap >= max) break;
      char *grown = realloc(text, cap * 2);
      if (!grown) {
        free(text);
        text = NULL;
        break;
      }
      text = grown;
      cap *= 2;
    }
    size_t n = fread(text + len, 1, cap - 1 - len, f);
    len += n;
    if (n == 0) break;
  }
  fclose(f);
  if (text) text[len] = '\0';
  return text;
}

static cJSON *read_summary(const char *dir) {
  char path[1100];
  snprintf(path, sizeof path, "%s/summary.json", dir);
  char *text = read_file(path, (size_t)64 << 20);
  if (!text) return NULL;
  cJSON *j = cJSON_Parse(text);
  free(text);
  if (j && (!cJSON_IsObject(j) || !cJSON_IsString(cJSON_GetObjectItemCaseSensitive(j, "status")))) {
    cJSON_Delete(j);
    return NULL;
  }
  return j;
}

static bool status_is_success(const char *status) {
  return strcmp(status, "ok") == 0 || strcmp(status, "clogged") == 0;
}

sf_run_state sf_sweep_run_state(const char *dir, char *reason, size_t reason_size) {
  char dummy[8];
  if (!reason) {
    reason = dummy;
    reason_size = sizeof dummy;
  }
  reason[0] = '\0';
  struct stat st;
  if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode)) {
    snprintf(reason, reason_size, "not started");
    return SF_RUN_PENDING;
  }
  cJSON *j = read_summary(dir);
  if (!j) {
    snprintf(reason, reason_size, "no complete summary.json");
    return SF_RUN_INCOMPLETE;
  }
  const char *status = cJSON_GetObjectItemCaseSensitive(j, "status")->valuestring;
  sf_run_state state = status_is_success(status) ? SF_RUN_DONE : SF_RUN_FAILED;
  snprintf(reason, reason_size, "%s%s", state == SF_RUN_FAILED ? "summary status: " : "", status);
  cJSON_Delete(j);
  return state;
}

/* ---- Logs of the runner ---- */

void sf_sweep_log_paths(const sf_sweep *s, size_t i, char *log_path, char *exit_path, size_t n) {
  const char *dir = s->runs[i].dir, *slash = strrchr(dir, '/');
  int parent = slash ? (int)(slash - dir) + 1 : 0; /* "<parent>/" */
  const char *leaf = dir + parent;
  if (log_path) snprintf(log_path, n, "%.*slogs/%s.log", parent, dir, leaf);
  if (exit_path) snprintf(exit_path, n, "%.*slogs/%s.exit", parent, dir, leaf);
}

/* The last `lines` non-empty lines of a text file, joined with " | ". */
static void tail_lines(const char *path, int lines, char *out, size_t n) {
  out[0] = '\0';
  char *text = read_file(path, (size_t)16 << 20);
  if (!text) return;
  size_t len = strlen(text);
  /* Walk back over `lines` line breaks (ignoring trailing blank lines). */
  size_t end = len;
  while (end > 0 && (text[end - 1] == '\n' || text[end - 1] == '\r' || text[end - 1] == ' ')) end--;
  size_t start = end;
  int found = 0;
  while (start > 0) {
    if (text[start - 1] == '\n' && ++found == lines) break;
    start--;
  }
  size_t k = 0;
  for (size_t c = start; c < end && k + 4 < n; c++) {
    char ch = text[c];
    if (ch == '\r') continue;
    if (ch == '\n') {
      memcpy(out + k, " | ", 3);
      k += 3;
    } else if ((unsigned char)ch >= 32) {
      out[k++] = ch;
    }
  }
  out[k] = '\0';
  free(text);
}

void sf_sweep_failure_reason(const sf_sweep *s, size_t i, const char *what, char *out, size_t n) {
  char log_path[1400], exit_path[1400], tail[700];
  sf_sweep_log_paths(s, i, log_path, exit_path, sizeof log_path);
  tail_lines(log_path, 4, tail, sizeof tail);
  snprintf(out, n, "%s%s%s", what, tail[0] ? ": " : "", tail);
}

/* ---- Collection ---- */

sf_status sf_sweep_collect(const sf_sweep *s, sf_sweep_results **out, sf_error *err) {
  *out = NULL;
  sf_sweep_results *r = calloc(1, sizeof *r);
  if (!r) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  r->nruns = s->nruns;
  r->state = calloc(s->nruns ? s->nruns : 1, sizeof *r->state);
  r->reason = calloc(s->nruns ? s->nruns : 1, sizeof *r->reason);
  r->summary = calloc(s->nruns ? s->nruns : 1, sizeof *r->summary);
  if (!r->state || !r->reason || !r->summary) {
    sf_sweep_results_destroy(&r);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  }
  for (size_t i = 0; i < s->nruns; i++) {
    char why[256];
    r->state[i] = sf_sweep_run_state(s->runs[i].dir, why, sizeof why);
    if (r->state[i] == SF_RUN_DONE || r->state[i] == SF_RUN_FAILED)
      r->summary[i] = read_summary(s->runs[i].dir);
    if (r->state[i] == SF_RUN_FAILED) {
      sf_sweep_failure_reason(s, i, why, r->reason[i], sizeof r->reason[i]);
      continue;
    }
    if (r->state[i] == SF_RUN_DONE) continue;
    /* No summary: did the runner record an exit? */
    char exit_path[1400];
    sf_sweep_log_paths(s, i, NULL, exit_path, sizeof exit_path);
    char *exit_text = read_file(exit_path, 4096);
    if (exit_text) {
      char what[128];
      char *nl = strchr(exit_text, '\n');
      if (nl) *nl = '\0';
      if (strcmp(exit_text, "exit 0") == 0)
        snprintf(what, sizeof what, "exit 0 but no complete summary.json");
      else
        snprintf(what, sizeof what, "%s", exit_text);
      free(exit_text);
      r->state[i] = SF_RUN_FAILED;
      sf_sweep_failure_reason(s, i, what, r->reason[i], sizeof r->reason[i]);
    } else {
      snprintf(r->reason[i], sizeof r->reason[i], "%s", why);
    }
  }
  *out = r;
  return SF_OK;
}

void sf_sweep_results_destroy(sf_sweep_results **rp) {
  if (!rp || !*rp) return;
  sf_sweep_results *r = *rp;
  if (r->summary)
    for (size_t i = 0; i < r->nruns; i++) cJSON_Delete(r->summary[i]);
  free(r->summary);
  free(r->state);
  free(r->reason);
  free(r);
  *rp = NULL;
}

double sf_sweep_results_number(const sf_sweep_results *r, size_t i, const char *key) {
  if (!r->summary[i]) return NAN;
  const cJSON *v = cJSON_GetObjectItemCaseSensitive(r->summary[i], key);
  return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

const char *sf_sweep_results_text(const sf_sweep_results *r, size_t i, const char *key) {
  if (!r->summary[i]) return NULL;
  const cJSON *v = cJSON_GetObjectItemCaseSensitive(r->summary[i], key);
  return cJSON_IsString(v) ? v->valuestring : NULL;
}

bool sf_sweep_value_number(const char *key, const char *text, double *value) {
  char section[64];
  const char *dot = strchr(key, '.');
  if (!dot || (size_t)(dot - key) >= sizeof section) return false;
  memcpy(section, key, (size_t)(dot - key));
  section[dot - key] = '\0';
  for (const sf_key *k = sf_case_keys(); k->name; k++) {
    if (strcmp(k->section, section) != 0 || strcmp(k->name, dot + 1) != 0) continue;
    if (k->type != SF_KEY_REAL && k->type != SF_KEY_INT && k->type != SF_KEY_UINT64) return false;
    return sf_parse_quantity(text, k->unit, value, NULL) == SF_OK;
  }
  return false;
}

/* ---- results.csv ---- */

typedef struct column_list {
  char **names;
  size_t n;
} column_list;

static bool has_column(const column_list *c, const char *name) {
  for (size_t i = 0; i < c->n; i++)
    if (strcmp(c->names[i], name) == 0) return true;
  return false;
}

static bool add_column(column_list *c, const char *name) {
  if (has_column(c, name)) return true;
  char **grown = realloc(c->names, (c->n + 1) * sizeof *grown);
  if (!grown) return false;
  c->names = grown;
  size_t len = strlen(name) + 1;
  c->names[c->n] = malloc(len);
  if (!c->names[c->n]) return false;
  memcpy(c->names[c->n++], name, len);
  return true;
}

/* Flattens one JSON value under `name`: calls back with (column name, value) pairs. */
typedef bool (*flat_fn)(void *user, const char *column, const cJSON *value);

static bool flatten(const char *name, const cJSON *v, flat_fn fn, void *user) {
  char column[256];
  if (cJSON_IsArray(v)) {
    int n = cJSON_GetArraySize(v);
    size_t len = strlen(name);
    bool window = n == 2 && len >= 6 && strcmp(name + len - 6, "window") == 0;
    for (int k = 0; k < n; k++) {
      if (window)
        snprintf(column, sizeof column, "%s_%s", name, k == 0 ? "start" : "end");
      else
        snprintf(column, sizeof column, "%s_%d", name, k);
      if (!flatten(column, cJSON_GetArrayItem(v, k), fn, user)) return false;
    }
    return true;
  }
  if (cJSON_IsObject(v)) {
    for (const cJSON *c = v->child; c; c = c->next) {
      snprintf(column, sizeof column, "%s.%s", name, c->string);
      if (!flatten(column, c, fn, user)) return false;
    }
    return true;
  }
  return fn(user, name, v);
}

static bool collect_column(void *user, const char *column, const cJSON *value) {
  (void)value;
  return add_column(user, column);
}

typedef struct find_state {
  const char *column;
  const cJSON *found;
} find_state;

static bool find_column(void *user, const char *column, const cJSON *value) {
  find_state *fs = user;
  if (!fs->found && strcmp(column, fs->column) == 0) fs->found = value;
  return true;
}

static void write_text_cell(FILE *f, const char *text) {
  if (strpbrk(text, ",\"\n\r")) {
    fputc('"', f);
    for (const char *c = text; *c; c++) {
      if (*c == '"') fputc('"', f);
      fputc(*c == '\n' || *c == '\r' ? ' ' : *c, f);
    }
    fputc('"', f);
  } else {
    fputs(text, f);
  }
}

/* %.15g, or %.16g / %.17g when needed to read back as exactly x. */
static void write_real(FILE *f, double x) {
  char buf[40];
  for (int digits = 15; digits <= 17; digits++) {
    snprintf(buf, sizeof buf, "%.*g", digits, x);
    if (sf_strtod(buf, NULL) == x) break; /* near DBL_MAX a shorter text overflows */
  }
  fputs(buf, f);
}

static void write_json_cell(FILE *f, const cJSON *v) {
  if (!v || cJSON_IsNull(v)) return;
  if (cJSON_IsNumber(v)) {
    if (isfinite(v->valuedouble)) write_real(f, v->valuedouble);
  } else if (cJSON_IsBool(v)) {
    fputs(cJSON_IsTrue(v) ? "1" : "0", f);
  } else if (cJSON_IsString(v)) {
    write_text_cell(f, v->valuestring);
  }
}

sf_status sf_sweep_write_results_csv(const sf_sweep *s, const sf_sweep_results *r, const char *path,
                                     sf_error *err) {
  column_list cols = {0};
  bool ok = true;
  for (size_t i = 0; i < r->nruns && ok; i++) {
    if (!r->summary[i]) continue;
    for (const cJSON *c = r->summary[i]->child; c && ok; c = c->next)
      ok = flatten(c->string, c, collect_column, &cols);
  }
  sf_status st = SF_OK;
  char tmp[1200];
  snprintf(tmp, sizeof tmp, "%s.tmp", path);
  FILE *f = ok ? fopen(tmp, "w") : NULL;
  if (!ok)
    st = sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  else if (!f)
    st = sf_error_set(err, SF_ERR_IO, "%s: cannot write: %s", tmp, strerror(errno));
  if (f) {
    fputs("run,state", f);
    for (size_t k = 0; k < s->naxes; k++) fprintf(f, ",%s", s->axes[k].key);
    for (size_t c = 0; c < cols.n; c++) {
      bool clash = false;
      for (size_t k = 0; k < s->naxes; k++) clash |= strcmp(cols.names[c], s->axes[k].key) == 0;
      fprintf(f, ",%s%s", clash ? "summary." : "", cols.names[c]);
    }
    fputs(",failure\n", f);
    for (size_t i = 0; i < r->nruns; i++) {
      write_text_cell(f, s->runs[i].name);
      fprintf(f, ",%s", sf_run_state_name(r->state[i]));
      for (size_t k = 0; k < s->naxes; k++) {
        fputc(',', f);
        if (s->runs[i].value_index[k] == SF_SWEEP_NO_VALUE) continue; /* not varied by its part */
        const char *text = s->axes[k].values[s->runs[i].value_index[k]];
        double v;
        if (sf_sweep_value_number(s->axes[k].key, text, &v))
          write_real(f, v);
        else
          write_text_cell(f, text);
      }
      for (size_t c = 0; c < cols.n; c++) {
        fputc(',', f);
        if (!r->summary[i]) continue;
        find_state fs = {cols.names[c], NULL};
        for (const cJSON *e = r->summary[i]->child; e && !fs.found; e = e->next)
          flatten(e->string, e, find_column, &fs);
        write_json_cell(f, fs.found);
      }
      fputc(',', f);
      if (r->state[i] == SF_RUN_FAILED) write_text_cell(f, r->reason[i]);
      fputc('\n', f);
    }
    if (fclose(f) != 0)
      st = sf_error_set(err, SF_ERR_IO, "%s: write error", tmp);
    else if (rename(tmp, path) != 0)
      st = sf_error_set(err, SF_ERR_IO, "%s: cannot rename to %s: %s", tmp, path, strerror(errno));
  }
  for (size_t c = 0; c < cols.n; c++) free(cols.names[c]);
  free(cols.names);
  return st;
}
