/* case.c — reading, overriding, validating and writing case files (INI, through inih).
 *
 * A case is the defaults of the key table (case_keys.c) overridden by a case file, then by
 * `--set SECTION.KEY=VALUE` assignments. The text goes to inih's ini_parse_stream through a
 * reader of our own that hands it one line at a time, so that every handler call knows its
 * line number (Debian's libinih is built without INI_HANDLER_LINENO). The reader also
 * checks what inih would silently accept: section headers that name no section, lines
 * longer than inih's 200-byte line buffer (which it would split), and indented lines
 * (which inih appends to the previous value as Python's configparser does, or, right after
 * a section header, takes as lines of their own).
 *
 * Every error is SF_ERR_INPUT with one message of the form
 *   FILE:LINE: SECTION.KEY = 'VALUE': what is wrong; accepted: RANGE
 * (or "--set SECTION.KEY=VALUE: ..." for overrides). The first error in the file is the
 * one reported; on error the case is left unchanged. Each value's origin (file line,
 * default or --set) is kept in c->source, so sf_case_validate can name the lines of the
 * keys of a cross-key inconsistency (an orifice that does not fit in the wall, ...). */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <fcntl.h>
#include <ini.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/case_internal.h"
#include "core/text.h"
#include "siloflow/assert.h"

/* inih's line buffer (INI_MAX_LINE, stack mode): a line must fit with "\r\n\0". */
#define SF_INI_MAX_LINE 200
/* Case files larger than this are not case files. */
#define SF_CASE_MAX_FILE_BYTES (1 << 20)

_Static_assert(sizeof(sf_model_kind) == sizeof(int) && sizeof(sf_dimension) == sizeof(int) &&
                   sizeof(sf_continuum_engine) == sizeof(int),
               "ENUM keys are stored as int");

/* ---- Key access --------------------------------------------------------------------- */

static size_t key_index(const sf_key *k) {
  return (size_t)(k - sf_case_keys());
}
static void *key_ptr(sf_case *c, const sf_key *k) {
  return (char *)c + k->offset;
}
static const void *key_cptr(const sf_case *c, const sf_key *k) {
  return (const char *)c + k->offset;
}

static double get_real(const sf_case *c, const sf_key *k) {
  double x;
  memcpy(&x, key_cptr(c, k), sizeof x);
  return x;
}

static bool section_known(const char *section) {
  for (const char *const *s = sf_case_sections(); *s; s++)
    if (strcmp(*s, section) == 0) return true;
  return false;
}

const sf_key *sf_case_find_key(const char *section, const char *name) {
  for (const sf_key *k = sf_case_keys(); k->name; k++)
    if (strcmp(k->section, section) == 0 && strcmp(k->name, name) == 0) return k;
  return NULL;
}

/* Key by its member of sf_case, for validation messages. */
static const sf_key *key_at(size_t offset) {
  for (const sf_key *k = sf_case_keys(); k->name; k++)
    if (k->offset == offset) return k;
  SF_ASSERT(!"no key at this offset");
  return NULL;
}
#define KEY(sec, member) key_at(offsetof(sf_case, sec.member))

const char *sf_case_key_type_name(const sf_key *k) {
  switch (k->type) {
    case SF_KEY_REAL:
      return "real";
    case SF_KEY_INT:
      return "integer";
    case SF_KEY_UINT64:
      return "integer";
    case SF_KEY_BOOL:
      return "boolean";
    case SF_KEY_ENUM:
      return "choice";
    case SF_KEY_STRING:
      return "text";
  }
  return "?";
}

/* Writes the choices "a|b|c" as "a, b, c". */
static void choices_text(const char *choices, char *buf, size_t n) {
  size_t j = 0;
  for (const char *p = choices; *p && j + 3 < n; p++) {
    if (*p == '|') {
      buf[j++] = ',';
      buf[j++] = ' ';
    } else {
      buf[j++] = *p;
    }
  }
  buf[j] = '\0';
}

void sf_case_key_range_text(const sf_key *k, char *buf, size_t n) {
  char lo[32], hi[32], list[128];
  switch (k->type) {
    case SF_KEY_REAL:
      /* The bounds are round numbers chosen by hand: %g prints them as written. */
      snprintf(lo, sizeof lo, "%g", k->min);
      snprintf(hi, sizeof hi, "%g", k->max);
      snprintf(buf, n, "%s to %s%s%s", lo, hi, k->unit == SF_UNIT_NONE ? "" : " ",
               sf_unit_symbol(k->unit));
      return;
    case SF_KEY_INT:
      snprintf(buf, n, "whole number %.0f to %.0f", k->min, k->max);
      return;
    case SF_KEY_UINT64:
      snprintf(buf, n, "whole number 0 to %" PRIu64, UINT64_MAX);
      return;
    case SF_KEY_BOOL:
      snprintf(buf, n, "true or false (also yes/no, on/off, 1/0)");
      return;
    case SF_KEY_ENUM:
      choices_text(k->choices, list, sizeof list);
      snprintf(buf, n, "one of %s", list);
      return;
    case SF_KEY_STRING:
      if (strcmp(k->name, "name") == 0)
        snprintf(buf, n, "1 to %s characters from A-Z a-z 0-9 . _ + -", k->choices);
      else
        snprintf(buf, n, "at most %s printable characters, without ';'", k->choices);
      return;
  }
}

void sf_case_value_text(const sf_case *c, const sf_key *k, char *buf, unsigned n) {
  const void *p = key_cptr(c, k);
  switch (k->type) {
    case SF_KEY_REAL:
      sf_format_real(get_real(c, k), buf, n);
      return;
    case SF_KEY_INT: {
      int v;
      memcpy(&v, p, sizeof v);
      snprintf(buf, n, "%d", v);
      return;
    }
    case SF_KEY_UINT64: {
      uint64_t v;
      memcpy(&v, p, sizeof v);
      snprintf(buf, n, "%" PRIu64, v);
      return;
    }
    case SF_KEY_BOOL: {
      bool v;
      memcpy(&v, p, sizeof v);
      snprintf(buf, n, "%s", v ? "true" : "false");
      return;
    }
    case SF_KEY_ENUM: {
      int v;
      memcpy(&v, p, sizeof v);
      const char *s = k->choices;
      for (int i = 0; i < v && s; i++) {
        s = strchr(s, '|');
        if (s) s++;
      }
      size_t len = s ? strcspn(s, "|") : 0;
      snprintf(buf, n, "%.*s", (int)len, s ? s : "");
      return;
    }
    case SF_KEY_STRING:
      snprintf(buf, n, "%s", (const char *)p);
      return;
  }
}

/* ---- Values ------------------------------------------------------------------------- */

static bool only_blanks(const char *s) {
  while (*s == ' ' || *s == '\t' || *s == '\r' || *s == '\n') s++;
  return *s == '\0';
}

/* Parses text as the value of key k into c. On failure writes what is wrong (without
 * location) into problem and leaves c unchanged. */
static bool set_value(sf_case *c, const sf_key *k, const char *text, char *problem, size_t n) {
  void *p = key_ptr(c, k);
  if (k->type != SF_KEY_STRING && only_blanks(text)) {
    snprintf(problem, n, "no value given");
    return false;
  }
  switch (k->type) {
    case SF_KEY_REAL: {
      double x;
      sf_error err;
      if (sf_parse_quantity(text, k->unit, &x, &err) != SF_OK) {
        snprintf(problem, n, "%.400s", err.message);
        return false;
      }
      if (k->unit == SF_UNIT_LENGTH && x < 0) {
        snprintf(problem, n, "a length cannot be negative");
        return false;
      }
      if (!(x >= k->min && x <= k->max)) {
        char v[32];
        sf_format_real(x, v, sizeof v);
        snprintf(problem, n, "%s%s%s is out of range", v, k->unit == SF_UNIT_NONE ? "" : " ",
                 sf_unit_symbol(k->unit));
        return false;
      }
      memcpy(p, &x, sizeof x);
      return true;
    }
    case SF_KEY_INT: {
      double x;
      const char *end;
      while (*text == ' ' || *text == '\t') text++;
      if (!sf_parse_decimal(text, &x, &end) || !only_blanks(end)) {
        snprintf(problem, n, "'%s' is not a whole number", text);
        return false;
      }
      if (x != floor(x)) {
        snprintf(problem, n, "'%s' is not a whole number", text);
        return false;
      }
      if (!(x >= k->min && x <= k->max)) {
        snprintf(problem, n, "%s is out of range", text);
        return false;
      }
      int v = (int)x;
      memcpy(p, &v, sizeof v);
      return true;
    }
    case SF_KEY_UINT64: {
      while (*text == ' ' || *text == '\t') text++;
      const char *q = text;
      if (*q == '+') q++;
      if (*q == '-') {
        snprintf(problem, n, "%s is out of range (it cannot be negative)", text);
        return false;
      }
      const char *digits = q;
      while (*q >= '0' && *q <= '9') q++;
      if (q == digits || !only_blanks(q)) {
        snprintf(problem, n, "'%s' is not a whole number", text);
        return false;
      }
      errno = 0;
      unsigned long long v = strtoull(digits, NULL, 10);
      if (errno == ERANGE) {
        snprintf(problem, n, "%s is out of range", text);
        return false;
      }
      uint64_t u = (uint64_t)v;
      memcpy(p, &u, sizeof u);
      return true;
    }
    case SF_KEY_BOOL: {
      static const char *const words[] = {"true", "yes", "on", "1", "false", "no", "off", "0"};
      char t[16];
      sf_trim_copy(t, sizeof t, text);
      for (int i = 0; i < 8; i++) {
        if (strcasecmp(t, words[i]) == 0) {
          bool v = i < 4;
          memcpy(p, &v, sizeof v);
          return true;
        }
      }
      snprintf(problem, n, "'%s' is not a boolean", text);
      return false;
    }
    case SF_KEY_ENUM: {
      char t[64];
      sf_trim_copy(t, sizeof t, text);
      const char *s = k->choices;
      const char *best = NULL;
      size_t best_len = 0, best_distance = (size_t)-1;
      for (int i = 0; s; i++) {
        size_t len = strcspn(s, "|");
        char choice[32];
        snprintf(choice, sizeof choice, "%.*s", (int)len, s);
        if (strcasecmp(choice, t) == 0) {
          memcpy(p, &i, sizeof i);
          return true;
        }
        size_t dist = sf_edit_distance(t, choice);
        if (dist < best_distance) best_distance = dist, best = s, best_len = len;
        s = s[len] ? s + len + 1 : NULL;
      }
      if (best && best_distance <= 3)
        snprintf(problem, n, "'%s' is not a choice (did you mean '%.*s'?)", t, (int)best_len, best);
      else
        snprintf(problem, n, "'%s' is not a choice", t);
      return false;
    }
    case SF_KEY_STRING: {
      char t[512];
      sf_trim_copy(t, sizeof t, text);
      size_t len = strlen(t), max = (size_t)strtoul(k->choices, NULL, 10);
      bool is_name = strcmp(k->name, "name") == 0;
      if (len > max || strlen(text) >= sizeof t) {
        snprintf(problem, n, "text of %zu characters is too long", strlen(text));
        return false;
      }
      if (is_name && len == 0) {
        snprintf(problem, n, "the name must not be empty");
        return false;
      }
      for (size_t i = 0; i < len; i++) {
        unsigned char ch = (unsigned char)t[i];
        bool ok =
            is_name ? ((ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') ||
                       (ch >= '0' && ch <= '9') || ch == '.' || ch == '_' || ch == '+' || ch == '-')
                    : (ch >= 0x20 && ch != 0x7f && ch != ';');
        if (!ok) {
          if (ch < 0x20 || ch == 0x7f)
            snprintf(problem, n, "control character 0x%02x is not allowed", ch);
          else
            snprintf(problem, n, "character '%c' is not allowed", ch);
          return false;
        }
      }
      memcpy(p, t, len + 1);
      return true;
    }
  }
  return false;
}

void sf_case_defaults(sf_case *c) {
  memset(c, 0, sizeof *c);
  for (const sf_key *k = sf_case_keys(); k->name; k++) {
    char problem[256];
    bool ok = set_value(c, k, k->default_value, problem, sizeof problem);
    SF_ASSERT(ok); /* a default outside its own range is a bug of the table */
  }
}

bool sf_case_equal(const sf_case *a, const sf_case *b) {
  for (const sf_key *k = sf_case_keys(); k->name; k++) {
    if (k->type == SF_KEY_STRING) {
      if (strcmp(key_cptr(a, k), key_cptr(b, k)) != 0) return false;
      continue;
    }
    size_t size = k->type == SF_KEY_REAL     ? sizeof(double)
                  : k->type == SF_KEY_UINT64 ? sizeof(uint64_t)
                  : k->type == SF_KEY_BOOL   ? sizeof(bool)
                                             : sizeof(int);
    if (memcmp(key_cptr(a, k), key_cptr(b, k), size) != 0) return false;
  }
  return true;
}

/* ---- Messages ----------------------------------------------------------------------- */

static sf_status key_error(sf_error *err, const char *loc, const sf_key *k, const char *value,
                           const char *problem) {
  char range[160];
  sf_case_key_range_text(k, range, sizeof range);
  return sf_error_set(err, SF_ERR_INPUT, "%s: %s.%s = '%.80s': %s; accepted: %s", loc, k->section,
                      k->name, value, problem, range);
}

/* "nearest valid key" hint for SECTION.NAME, into buf ("" when nothing is close). */
static void unknown_key_hint(const char *section, const char *name, char *buf, size_t n) {
  const sf_key *best = NULL, *exact_elsewhere = NULL;
  size_t best_distance = (size_t)-1;
  char keys_of[512] = "";
  size_t used = 0;
  for (const sf_key *k = sf_case_keys(); k->name; k++) {
    if (strcmp(k->name, name) == 0 && !exact_elsewhere) exact_elsewhere = k;
    if (strcmp(k->section, section) != 0) continue;
    size_t dist = sf_edit_distance(name, k->name);
    if (dist < best_distance) best_distance = dist, best = k;
    if (used + strlen(k->name) + 3 < sizeof keys_of)
      used += (size_t)snprintf(keys_of + used, sizeof keys_of - used, "%s%s", used ? ", " : "",
                               k->name);
  }
  size_t len = strlen(name);
  if (exact_elsewhere)
    snprintf(buf, n, " (did you mean '%s.%s'? keys of [%s]: %s)", exact_elsewhere->section,
             exact_elsewhere->name, section, keys_of);
  else if (best && (best_distance <= 2 || best_distance <= len / 2))
    snprintf(buf, n, " (did you mean '%s'? keys of [%s]: %s)", best->name, section, keys_of);
  else
    snprintf(buf, n, " (keys of [%s]: %s)", section, keys_of);
}

static void unknown_section_hint(const char *section, char *buf, size_t n) {
  const char *best = NULL;
  size_t best_distance = (size_t)-1;
  for (const char *const *s = sf_case_sections(); *s; s++) {
    size_t dist = sf_edit_distance(section, *s);
    if (strcasecmp(section, *s) == 0) dist = 0;
    if (dist < best_distance) best_distance = dist, best = *s;
  }
  if (best && best_distance <= 3)
    snprintf(buf, n,
             " (did you mean [%s]? sections: case, model, geometry, orifice, material, "
             "numerics, output)",
             best);
  else
    snprintf(buf, n, " (sections: case, model, geometry, orifice, material, numerics, output)");
}

/* ---- Parsing ------------------------------------------------------------------------ */

typedef struct parse_ctx {
  sf_case *c;
  const char *origin;
  const char *text;           /* the whole text, for quoting lines */
  const char *pos;            /* next byte the reader hands out */
  int line;                   /* line number of the line inih is processing */
  bool line_indented;         /* that line starts with white space and has content */
  bool after_header;          /* no key line since the start or the last section header:
                               * inih reads an indented line here as a line of its own */
  int seen[SF_CASE_MAX_KEYS]; /* line where each key was set in this text, 0 none */
  char prev_section[64], prev_name[64];
  int prev_line;
  bool failed;
  int err_line;
  sf_error *err;
} parse_ctx;

static void fail_at(parse_ctx *ctx, int line) {
  ctx->failed = true;
  ctx->err_line = line;
}

/* Mirrors inih's find_chars_or_comment for the section header: the name ends at ']' or at
 * an inline comment (';' after white space). */
static void check_section_header(parse_ctx *ctx, const char *line, size_t len) {
  size_t i = 0;
  if (ctx->line == 1 && len >= 3 && (unsigned char)line[0] == 0xEF &&
      (unsigned char)line[1] == 0xBB && (unsigned char)line[2] == 0xBF)
    i = 3;
  while (i < len && (line[i] == ' ' || line[i] == '\t')) i++;
  if (i >= len || line[i] != '[') return;
  size_t start = ++i;
  bool was_space = false;
  while (i < len && line[i] != ']' && !(was_space && line[i] == ';')) {
    was_space = line[i] == ' ' || line[i] == '\t';
    i++;
  }
  if (i >= len || line[i] != ']') return; /* inih reports the syntax error */
  char name[64];
  snprintf(name, sizeof name, "%.*s", (int)(i - start), line + start);
  if (section_known(name) && i - start < sizeof name) return;
  char hint[160];
  unknown_section_hint(name, hint, sizeof hint);
  sf_error_set(ctx->err, SF_ERR_INPUT, "%s:%d: [%.40s]: unknown section%s", ctx->origin, ctx->line,
               name, hint);
  fail_at(ctx, ctx->line);
}

/* ini_reader: one line of ctx->text per call, with its number in ctx->line. */
static char *read_line(char *str, int num, void *stream) {
  parse_ctx *ctx = stream;
  if (*ctx->pos == '\0') return NULL;
  const char *end = strchr(ctx->pos, '\n');
  size_t len = end ? (size_t)(end - ctx->pos) : strlen(ctx->pos);
  const char *line = ctx->pos;
  ctx->pos = end ? end + 1 : line + len;
  ctx->line++;
  size_t first = 0;
  while (first < len && (line[first] == ' ' || line[first] == '\t' || line[first] == '\r')) first++;
  bool blank = first == len;
  bool comment = !blank && (line[first] == ';' || line[first] == '#');
  ctx->line_indented = first > 0 && !blank && !comment;
  size_t room = (size_t)num - 3;
  if (len > room) {
    if (!blank && !comment) {
      if (!ctx->failed) {
        sf_error_set(ctx->err, SF_ERR_INPUT,
                     "%s:%d: line of %zu characters is too long (at most %zu, comments excepted)",
                     ctx->origin, ctx->line, len, room);
        fail_at(ctx, ctx->line);
      }
      return NULL;
    }
    len = room; /* a long comment: inih sees its beginning only */
  }
  if (!ctx->failed && ctx->line_indented && ctx->after_header) {
    /* inih continues a value only after a key; here it would take the line as it stands */
    sf_error_set(ctx->err, SF_ERR_INPUT,
                 "%s:%d: an indented line (leading white space) is not accepted; remove the "
                 "leading white space",
                 ctx->origin, ctx->line);
    fail_at(ctx, ctx->line);
  }
  if (!blank && !comment && !ctx->line_indented) ctx->after_header = line[first] == '[';
  if (!ctx->failed && !comment) check_section_header(ctx, line, len);
  memcpy(str, line, len);
  str[len] = '\n';
  str[len + 1] = '\0';
  return str;
}

static int handle_pair(void *user, const char *section, const char *name, const char *value) {
  parse_ctx *ctx = user;
  if (ctx->failed) return 1;
  int line = ctx->line;
  char loc[600];
  snprintf(loc, sizeof loc, "%s:%d", ctx->origin, line);
  sf_error *err = ctx->err;
  char hint[700];

  if (ctx->line_indented && ctx->prev_line > 0 && ctx->prev_line < line &&
      strcmp(ctx->prev_section, section) == 0 && strcmp(ctx->prev_name, name) == 0) {
    sf_error_set(err, SF_ERR_INPUT,
                 "%s: [%.40s] %.40s: an indented line continues the value of the line above "
                 "(multi-line values are not accepted); remove the leading white space",
                 loc, section, name);
    fail_at(ctx, line);
    return 0;
  }
  snprintf(ctx->prev_section, sizeof ctx->prev_section, "%s", section);
  snprintf(ctx->prev_name, sizeof ctx->prev_name, "%s", name);
  ctx->prev_line = line;

  if (section[0] == '\0') {
    const sf_key *elsewhere = NULL;
    for (const sf_key *k = sf_case_keys(); k->name && !elsewhere; k++)
      if (strcmp(k->name, name) == 0) elsewhere = k;
    if (elsewhere)
      sf_error_set(err, SF_ERR_INPUT,
                   "%s: key '%.40s' comes before any [section] header (did you mean %s.%s, "
                   "i.e. under [%s]?)",
                   loc, name, elsewhere->section, elsewhere->name, elsewhere->section);
    else
      sf_error_set(err, SF_ERR_INPUT,
                   "%s: key '%.40s' comes before any [section] header (sections: case, model, "
                   "geometry, orifice, material, numerics, output)",
                   loc, name);
    fail_at(ctx, line);
    return 0;
  }
  if (!section_known(section)) {
    unknown_section_hint(section, hint, sizeof hint);
    sf_error_set(err, SF_ERR_INPUT, "%s: [%.40s]: unknown section%s", loc, section, hint);
    fail_at(ctx, line);
    return 0;
  }
  const sf_key *k = sf_case_find_key(section, name);
  if (!k) {
    unknown_key_hint(section, name, hint, sizeof hint);
    sf_error_set(err, SF_ERR_INPUT, "%s: %s.%.40s: unknown key%s", loc, section, name, hint);
    fail_at(ctx, line);
    return 0;
  }
  size_t idx = key_index(k);
  if (ctx->seen[idx]) {
    sf_error_set(err, SF_ERR_INPUT,
                 "%s: %s.%s: duplicate key (first set on line %d); accepted: each key once", loc,
                 k->section, k->name, ctx->seen[idx]);
    fail_at(ctx, line);
    return 0;
  }
  char problem[512];
  if (!set_value(ctx->c, k, value, problem, sizeof problem)) {
    key_error(err, loc, k, value, problem);
    fail_at(ctx, line);
    return 0;
  }
  ctx->seen[idx] = line;
  ctx->c->source.line[idx] = line;
  return 1;
}

/* Copies line `line` (1-based) of text into buf, for quoting in syntax errors. */
static void quote_line(const char *text, int line, char *buf, size_t n) {
  const char *p = text;
  for (int i = 1; i < line && p; i++) {
    p = strchr(p, '\n');
    if (p) p++;
  }
  if (!p) p = "";
  size_t len = strcspn(p, "\r\n");
  if (len > 60) len = 60;
  snprintf(buf, n, "%.*s", (int)len, p);
}

sf_status sf_case_load_string(sf_case *c, const char *text, const char *origin, sf_error *err) {
  SF_ASSERT(c && text);
  if (!origin) origin = "case";
  sf_case *tmp = malloc(sizeof *tmp);
  parse_ctx *ctx = calloc(1, sizeof *ctx);
  if (!tmp || !ctx) {
    free(tmp);
    free(ctx);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory reading %s", origin);
  }
  sf_error local;
  sf_case_defaults(tmp);
  snprintf(tmp->source.origin, sizeof tmp->source.origin, "%s", origin);
  ctx->c = tmp;
  ctx->origin = origin;
  ctx->text = text;
  ctx->pos = text;
  ctx->after_header = true;
  ctx->err = err ? err : &local;
  int ret = ini_parse_stream(read_line, ctx, handle_pair, ctx);
  sf_status status = SF_OK;
  if (ret > 0 && (!ctx->failed || ret < ctx->err_line)) {
    char quoted[64];
    quote_line(text, ret, quoted, sizeof quoted);
    status = sf_error_set(err, SF_ERR_INPUT,
                          "%s:%d: syntax error in '%s': expected '[section]', 'key = value' or "
                          "a comment starting with ';' or '#'",
                          origin, ret, quoted);
  } else if (ctx->failed) {
    status = SF_ERR_INPUT;
  } else if (ret < 0) {
    status = sf_error_set(err, SF_ERR_NOMEM, "out of memory reading %s", origin);
  }
  if (status == SF_OK) *c = *tmp;
  free(tmp);
  free(ctx);
  return status;
}

/* A case file without [case] name is named after its file: the base name without ".ini",
 * characters other than letters, digits, '.', '_', '-' replaced by '_' (docs/cases.md). */
static void name_after_file(sf_case *c, const char *path) {
  const char *base = strrchr(path, '/');
  base = base ? base + 1 : path;
  size_t len = strlen(base);
  if (len > 4 && strcmp(base + len - 4, ".ini") == 0) len -= 4;
  if (len == 0) return;
  if (len >= sizeof c->info.name) len = sizeof c->info.name - 1;
  for (size_t i = 0; i < len; i++) {
    char ch = base[i];
    bool ok = (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') ||
              ch == '.' || ch == '_' || ch == '-';
    c->info.name[i] = ok ? ch : '_';
  }
  c->info.name[len] = '\0';
}

static const char *file_kind(mode_t mode) {
  if (S_ISFIFO(mode)) return "FIFO (named pipe)";
  if (S_ISCHR(mode)) return "character device";
  if (S_ISBLK(mode)) return "block device";
  if (S_ISSOCK(mode)) return "socket";
  return "special file";
}

sf_status sf_case_load_file(sf_case *c, const char *path, sf_error *err) {
  SF_ASSERT(c && path);
  struct stat st;
  if (stat(path, &st) != 0) {
    if (errno == ENOENT)
      return sf_error_set(err, SF_ERR_INPUT, "%s: case file does not exist", path);
    return sf_error_set(err, SF_ERR_IO, "%s: cannot read case file: %s", path, strerror(errno));
  }
  if (S_ISDIR(st.st_mode))
    return sf_error_set(err, SF_ERR_INPUT, "%s: is a directory, not a case file", path);
  /* Opened without blocking and checked on the open file: a FIFO nobody writes to would
   * block the open (and the read) forever. */
  int fd = open(path, O_RDONLY | O_NONBLOCK | O_NOCTTY);
  if (fd < 0)
    return sf_error_set(err, SF_ERR_IO, "%s: cannot open case file: %s", path, strerror(errno));
  if (fstat(fd, &st) != 0) {
    int e = errno;
    close(fd);
    return sf_error_set(err, SF_ERR_IO, "%s: cannot read case file: %s", path, strerror(e));
  }
  if (!S_ISREG(st.st_mode)) {
    close(fd);
    return sf_error_set(err, SF_ERR_INPUT,
                        "%s: is a %s, not a regular file; accepted: a case file (save the text "
                        "to a file first)",
                        path, file_kind(st.st_mode));
  }
  int flags = fcntl(fd, F_GETFL);
  if (flags >= 0) fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  FILE *f = fdopen(fd, "rb");
  if (!f) {
    close(fd);
    return sf_error_set(err, SF_ERR_IO, "%s: cannot open case file: %s", path, strerror(errno));
  }
  char *text = malloc(SF_CASE_MAX_FILE_BYTES + 1);
  if (!text) {
    fclose(f);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory reading %s", path);
  }
  size_t n = fread(text, 1, SF_CASE_MAX_FILE_BYTES + 1, f);
  bool read_error = ferror(f);
  fclose(f);
  sf_status status = SF_OK;
  if (read_error)
    status = sf_error_set(err, SF_ERR_IO, "%s: cannot read case file", path);
  else if (n > SF_CASE_MAX_FILE_BYTES)
    status = sf_error_set(err, SF_ERR_INPUT, "%s: larger than %d bytes, not a case file", path,
                          SF_CASE_MAX_FILE_BYTES);
  else if (memchr(text, '\0', n))
    status = sf_error_set(err, SF_ERR_INPUT, "%s: contains a NUL byte, not a text case file", path);
  if (status == SF_OK) {
    text[n] = '\0';
    status = sf_case_load_string(c, text, path, err);
  }
  free(text);
  if (status == SF_OK && c->source.line[key_index(KEY(info, name))] == 0) name_after_file(c, path);
  return status;
}

sf_status sf_case_set(sf_case *c, const char *assignment, sf_error *err) {
  SF_ASSERT(c && assignment);
  char loc[300];
  char shown[240];
  /* No key name or value holds a control byte; quoting one raw would drive the terminal. */
  if (sf_escape_controls(shown, sizeof shown, assignment) > 0)
    return sf_error_set(err, SF_ERR_INPUT,
                        "--set %.200s: contains a control character (shown as \\xNN); accepted: "
                        "SECTION.KEY=VALUE in printable characters",
                        shown);
  snprintf(loc, sizeof loc, "--set %.200s", assignment);
  const char *eq = strchr(assignment, '=');
  if (!eq)
    return sf_error_set(err, SF_ERR_INPUT,
                        "%s: expected SECTION.KEY=VALUE, e.g. orifice.D=0.25 or numerics.cells=128",
                        loc);
  char lhs[128];
  size_t lhs_len = (size_t)(eq - assignment);
  if (lhs_len >= sizeof lhs)
    return sf_error_set(err, SF_ERR_INPUT, "%s: no such key (the name is too long)", loc);
  char raw[128];
  memcpy(raw, assignment, lhs_len);
  raw[lhs_len] = '\0';
  sf_trim_copy(lhs, sizeof lhs, raw);
  char *dot = strchr(lhs, '.');
  char hint[700];
  if (!dot) {
    const sf_key *elsewhere = NULL;
    for (const sf_key *k = sf_case_keys(); k->name && !elsewhere; k++)
      if (strcmp(k->name, lhs) == 0) elsewhere = k;
    if (elsewhere)
      return sf_error_set(err, SF_ERR_INPUT, "%s: expected SECTION.KEY=VALUE (did you mean %s.%s?)",
                          loc, elsewhere->section, elsewhere->name);
    return sf_error_set(err, SF_ERR_INPUT,
                        "%s: expected SECTION.KEY=VALUE, e.g. orifice.D=0.25 (see 'siloflow "
                        "cases --keys')",
                        loc);
  }
  *dot = '\0';
  const char *section = lhs, *name = dot + 1;
  if (!section_known(section)) {
    unknown_section_hint(section, hint, sizeof hint);
    return sf_error_set(err, SF_ERR_INPUT, "%s: [%s]: unknown section%s", loc, section, hint);
  }
  const sf_key *k = sf_case_find_key(section, name);
  if (!k) {
    unknown_key_hint(section, name, hint, sizeof hint);
    return sf_error_set(err, SF_ERR_INPUT, "%s: %s.%s: unknown key%s", loc, section, name, hint);
  }
  const char *value = eq + 1;
  char trimmed[512];
  if (strlen(value) >= sizeof trimmed) {
    char problem[64];
    snprintf(problem, sizeof problem, "value of %zu characters is too long", strlen(value));
    return key_error(err, loc, k, value, problem);
  }
  sf_trim_copy(trimmed, sizeof trimmed, value);
  char problem[512];
  if (!set_value(c, k, trimmed, problem, sizeof problem))
    return key_error(err, loc, k, trimmed, problem);
  c->source.line[key_index(k)] = -1;
  return SF_OK;
}

/* ---- Loading by name ---------------------------------------------------------------- */

sf_status sf_case_load(sf_case *c, const char *name_or_path, sf_error *err) {
  SF_ASSERT(c && name_or_path);
  /* An existing file wins over a built-in of the same name; a directory does not (a run
   * directory may well be called like its case). */
  struct stat st;
  bool exists = stat(name_or_path, &st) == 0;
  if (exists && !S_ISDIR(st.st_mode)) return sf_case_load_file(c, name_or_path, err);
  for (const sf_builtin_text *b = sf_builtin_cases(); b->name; b++) {
    if (strcmp(b->name, name_or_path) == 0) {
      char origin[160];
      snprintf(origin, sizeof origin, "builtin:%s", b->name);
      return sf_case_load_string(c, b->text, origin, err);
    }
  }
  /* The names, as many as fit in the message (sf_error holds 1024 bytes). */
  char list[760] = "";
  size_t used = 0;
  for (const sf_builtin_text *b = sf_builtin_cases(); b->name; b++) {
    if (used + strlen(b->name) + 8 >= sizeof list) {
      snprintf(list + used, sizeof list - used, ", ...");
      break;
    }
    used += (size_t)snprintf(list + used, sizeof list - used, "%s%s", used ? ", " : "", b->name);
  }
  if (exists) return sf_case_load_file(c, name_or_path, err); /* says "is a directory" */
  size_t len = strlen(name_or_path);
  bool looks_like_path =
      strchr(name_or_path, '/') != NULL || (len > 4 && strcmp(name_or_path + len - 4, ".ini") == 0);
  if (looks_like_path) return sf_case_load_file(c, name_or_path, err); /* "does not exist" */
  const char *nearest = NULL;
  size_t best = (size_t)-1, dist = 0;
  for (const sf_builtin_text *b = sf_builtin_cases(); b->name; b++)
    if (sf_is_near_miss(name_or_path, b->name, &dist) && dist < best) {
      best = dist;
      nearest = b->name;
    }
  if (nearest)
    return sf_error_set(err, SF_ERR_INPUT,
                        "no case file or built-in case named '%.200s'; did you mean '%s'? "
                        "('siloflow cases' lists them)",
                        name_or_path, nearest);
  return sf_error_set(err, SF_ERR_INPUT,
                      "no case file or built-in case named '%.200s' (built-in: %s)", name_or_path,
                      used ? list : "none");
}

/* ---- Validation --------------------------------------------------------------------- */

typedef struct validate_ctx {
  const sf_case *c;
  const char *origin;
} validate_ctx;

/* Where key k got its value: "FILE:LINE", "--set" or "FILE (default)". */
static void where(const validate_ctx *v, const sf_key *k, char *buf, size_t n) {
  int line = v->c->source.line[key_index(k)];
  if (line > 0)
    snprintf(buf, n, "%s:%d", v->origin, line);
  else if (line < 0)
    snprintf(buf, n, "--set %s.%s", k->section, k->name);
  else
    snprintf(buf, n, "%s (default of %s.%s)", v->origin, k->section, k->name);
}

/* "geometry.H = 4 m (line 5)" for the message body. */
static void describe(const validate_ctx *v, const sf_key *k, char *buf, size_t n) {
  char value[64];
  sf_case_value_text(v->c, k, value, sizeof value);
  int line = v->c->source.line[key_index(k)];
  char from[100];
  if (line > 0)
    snprintf(from, sizeof from, "%.80s:%d", v->origin, line);
  else if (line < 0)
    snprintf(from, sizeof from, "--set");
  else
    snprintf(from, sizeof from, "default");
  snprintf(buf, n, "%s.%s = %s%s%s (%s)", k->section, k->name, value,
           k->unit == SF_UNIT_NONE ? "" : " ", sf_unit_symbol(k->unit), from);
}

/* The key the user most likely has to change: the last one set (--set, then the highest
 * line), so the message points at a line the user wrote. */
static const sf_key *principal(const validate_ctx *v, const sf_key *a, const sf_key *b) {
  int la = v->c->source.line[key_index(a)], lb = v->c->source.line[key_index(b)];
  if (la < 0) return a;
  if (lb < 0) return b;
  return lb > la ? b : a;
}

static sf_status cross_error(const validate_ctx *v, sf_error *err, const sf_key *a, const sf_key *b,
                             const char *problem, const char *accepted) {
  char loc[600], da[200], db[200];
  where(v, principal(v, a, b), loc, sizeof loc);
  describe(v, a, da, sizeof da);
  describe(v, b, db, sizeof db);
  return sf_error_set(err, SF_ERR_INPUT, "%s: %s with %s: %s; accepted: %s", loc, da, db, problem,
                      accepted);
}

double sf_case_discrete_dt(const sf_case *c) {
  if (c->numerics.dt_star > 0.0) return c->numerics.dt_star * sqrt(c->material.d / c->geometry.g);
  return c->numerics.dt;
}

/* Sites of the cylinder's deposition lattice (sphere_silo.h, "Cylindrical silo"): the square
 * lattice of pitch p over [0, L]^2, the sites at most R - d_M/2 - sqrt(2) 0.05 d from the
 * axis. */
static int cylinder_sites(double L, double d, double d_M, double pitch) {
  const int n = (int)floor(L / pitch);
  const double R = 0.5 * L, reach = R - 0.5 * d_M - sqrt(2.0) * 0.05 * d;
  int sites = 0;
  for (int j = 0; j < n; j++)
    for (int i = 0; i < n; i++)
      if (hypot((i + 0.5) * L / n - R, (j + 0.5) * L / n - R) <= reach) sites++;
  return sites;
}

/* The cylindrical silo of spheres (geometry.shape = cyl): the window's arc passes the largest
 * sphere and leaves a wall of 2 d_M, the lattice inside the circle holds a sphere and all of
 * them below H, the column covers the window. */
static sf_status validate_sphere_cylinder(const validate_ctx *v, const sf_case *c, sf_error *err) {
  const sf_geometry_params *g = &c->geometry;
  const sf_orifice_params *o = &c->orifice;
  const sf_material_params *m = &c->material;
  const double pi = 3.14159265358979323846;
  char problem[256];
  const double d_M = m->d * (1 + m->dispersion / 2), pitch = 1.1 * d_M;
  if (!(d_M < g->W)) {
    snprintf(problem, sizeof problem,
             "the window's arc is not wider than the largest sphere (d_M = %g m)", d_M);
    return cross_error(v, err, KEY(material, d), KEY(geometry, W), problem,
                       "material.d (1 + dispersion/2) < geometry.W");
  }
  if (!(g->W <= pi * g->L - 2 * d_M)) {
    snprintf(problem, sizeof problem,
             "the window's arc leaves less than 2 d_M = %g m of the circumference pi L = %g m",
             2 * d_M, pi * g->L);
    return cross_error(v, err, KEY(geometry, W), KEY(geometry, L), problem,
                       "geometry.W <= pi geometry.L - 2 material.d (1 + dispersion/2)");
  }
  const int sites = cylinder_sites(g->L, m->d, d_M, pitch);
  if (sites < 1) {
    snprintf(problem, sizeof problem,
             "no sphere with its deposition spacing (1.1 d_M = %g m) fits in the circle", pitch);
    return cross_error(v, err, KEY(material, d), KEY(geometry, L), problem,
                       "a lattice site of pitch 1.1 d_M within L/2 - d_M/2 - 0.07 d of the axis");
  }
  const double layers = ceil(c->numerics.particles / (double)sites);
  const double top = (layers - 1 + 0.6) * pitch + d_M / 2;
  if (!(top <= g->H)) {
    snprintf(problem, sizeof problem,
             "the %d spheres' deposition lattice (%.0f layers of %d in the circle) reaches %.4g m, "
             "above the walls' top",
             c->numerics.particles, layers, sites, top);
    return cross_error(v, err, KEY(numerics, particles), KEY(geometry, H), problem,
                       "(ceil(particles / sites in the circle) - 0.4) 1.1 d_M + d_M / 2 <= "
                       "geometry.H");
  }
  /* as the thin silo's: a loose packing 0.5 over the disk pi L^2 / 4 */
  const double mean_d3 = m->d * m->d * m->d * (1 + m->dispersion * m->dispersion / 4);
  const double column =
      c->numerics.particles * (pi / 6) * mean_d3 / (0.5 * pi * 0.25 * g->L * g->L);
  if (!(column >= o->y0 + o->D)) {
    snprintf(problem, sizeof problem,
             "the spheres make a column of at most %.3g m, below the window's top (%.3g m)", column,
             o->y0 + o->D);
    return cross_error(v, err, KEY(numerics, particles), KEY(orifice, D), problem,
                       "numerics.particles pi <d^3>/6 / (0.5 pi L^2 / 4) >= orifice.y0 + "
                       "orifice.D");
  }
  return SF_OK;
}

/* The 3D discrete silo (sphere_silo.h): the deposition lattice of pitch 1.1 d_M (d_M = d (1 +
 * dispersion/2)) must hold a sphere across L and across W and all of them below the walls'
 * top H, and the column must reach over the window. */
static sf_status validate_spheres(const validate_ctx *v, const sf_case *c, sf_error *err) {
  const sf_geometry_params *g = &c->geometry;
  const sf_orifice_params *o = &c->orifice;
  const sf_material_params *m = &c->material;
  char problem[256];
  if (!(o->y0 + o->D <= g->H)) {
    snprintf(problem, sizeof problem,
             "the window [y0, y0 + D] = [%g, %g] m does not fit in the wall of height H", o->y0,
             o->y0 + o->D);
    return cross_error(v, err, KEY(orifice, D), KEY(geometry, H), problem,
                       "orifice.y0 + orifice.D <= geometry.H");
  }
  if (g->shape == SF_SILO_CYL) return validate_sphere_cylinder(v, c, err);
  const double d_M = m->d * (1 + m->dispersion / 2), pitch = 1.1 * d_M;
  const double nx = floor(g->L / pitch), nz = floor(g->W / pitch);
  if (!(nz >= 1)) {
    snprintf(problem, sizeof problem,
             "the largest sphere with its deposition spacing (1.1 d_M = %g m) does not fit "
             "across the thickness",
             pitch);
    return cross_error(v, err, KEY(material, d), KEY(geometry, W), problem,
                       "1.1 material.d (1 + dispersion/2) <= geometry.W");
  }
  if (!(nx >= 1)) {
    snprintf(problem, sizeof problem,
             "the largest sphere with its deposition spacing (1.1 d_M = %g m) does not fit "
             "across the silo",
             pitch);
    return cross_error(v, err, KEY(material, d), KEY(geometry, L), problem,
                       "1.1 material.d (1 + dispersion/2) <= geometry.L");
  }
  const double layers = ceil(c->numerics.particles / (nx * nz));
  const double top = (layers - 1 + 0.6) * pitch + d_M / 2;
  if (!(top <= g->H)) {
    snprintf(problem, sizeof problem,
             "the %d spheres' deposition lattice (%.0f layers of %.0f) reaches %.4g m, above the "
             "walls' top",
             c->numerics.particles, layers, nx * nz, top);
    return cross_error(v, err, KEY(numerics, particles), KEY(geometry, H), problem,
                       "(ceil(particles / (floor(L / 1.1 d_M) floor(W / 1.1 d_M))) - 0.4) 1.1 d_M "
                       "+ d_M / 2 <= geometry.H");
  }
  /* Column of N spheres at a loose packing 0.5 (random packings of spheres are 0.55 to 0.64):
   * fails only when the grains surely cannot cover the window. <d^3> = d^3 (1 + dispersion^2
   * / 4) for diameters uniform over d (1 +- dispersion/2). */
  const double pi = 3.14159265358979323846;
  const double mean_d3 = m->d * m->d * m->d * (1 + m->dispersion * m->dispersion / 4);
  const double column = c->numerics.particles * (pi / 6) * mean_d3 / (0.5 * g->L * g->W);
  if (!(column >= o->y0 + o->D)) {
    snprintf(problem, sizeof problem,
             "the spheres make a column of at most %.3g m, below the window's top (%.3g m)", column,
             o->y0 + o->D);
    return cross_error(v, err, KEY(numerics, particles), KEY(orifice, D), problem,
                       "numerics.particles pi <d^3>/6 / (0.5 L W) >= orifice.y0 + orifice.D");
  }
  return SF_OK;
}

sf_status sf_case_validate(const sf_case *c, const char *origin, sf_error *err) {
  SF_ASSERT(c);
  validate_ctx v = {c, origin ? origin : (c->source.origin[0] ? c->source.origin : "case")};
  char loc[600], problem[256];

  /* Each value in its range (values may have been set directly in C). */
  for (const sf_key *k = sf_case_keys(); k->name; k++) {
    double x = NAN;
    int i = 0;
    if (k->type == SF_KEY_REAL) x = get_real(c, k);
    if (k->type == SF_KEY_INT || k->type == SF_KEY_ENUM) {
      memcpy(&i, key_cptr(c, k), sizeof i);
      x = i;
    }
    if (k->type == SF_KEY_ENUM) {
      int count = 1;
      for (const char *s = k->choices; (s = strchr(s, '|')); s++) count++;
      if (i < 0 || i >= count) {
        where(&v, k, loc, sizeof loc);
        snprintf(problem, sizeof problem, "choice number %d does not exist", i);
        return key_error(err, loc, k, "?", problem);
      }
      continue;
    }
    /* quiet comparisons: a NaN value is out of range, not an FP exception (Debug traps) */
    if ((k->type == SF_KEY_REAL || k->type == SF_KEY_INT) &&
        !(isgreaterequal(x, k->min) && islessequal(x, k->max))) {
      char value[64];
      sf_case_value_text(c, k, value, sizeof value);
      where(&v, k, loc, sizeof loc);
      return key_error(err, loc, k, value, "out of range");
    }
  }

  const sf_geometry_params *g = &c->geometry;
  const sf_orifice_params *o = &c->orifice;
  const sf_material_params *m = &c->material;
  bool continuum = c->model.kind == SF_MODEL_CONTINUUM;
  const sf_key *kdim = KEY(model, dimension), *ktype = KEY(model, kind), *kW = KEY(geometry, W);
  const sf_key *kD = KEY(orifice, D), *ky0 = KEY(orifice, y0), *kH = KEY(geometry, H);
  const sf_key *kL = KEY(geometry, L), *kd = KEY(material, d);
  sf_status s_err;

  if (!continuum && c->model.dimension == SF_DIM_PSEUDO3D)
    return cross_error(&v, err, ktype, kdim,
                       "the discrete model has no thickness-averaged form (disks in 2D, spheres "
                       "in 3D)",
                       "model.dimension = 2 or 3 with model.type = discrete");
  if (!continuum && c->numerics.engine != SF_ENGINE_COLLOCATED)
    return cross_error(&v, err, KEY(numerics, engine), ktype,
                       "the engine chooses the continuum's discretisation; the discrete model "
                       "has none",
                       "numerics.engine = collocated (the default) with model.type = discrete");
  if (continuum && c->model.dimension == SF_DIM_3D) {
    /* The key names 3D, which the geometry describes, but no continuum solver runs it yet:
     * refuse it here, before a run directory is made, not when the solver starts. */
    where(&v, kdim, loc, sizeof loc);
    return sf_error_set(err, SF_ERR_INPUT,
                        "%s: model.dimension = 3: no 3D continuum solver exists yet; accepted: 2 "
                        "or pseudo-3d (thickness-averaged, with side-wall friction), or 3 with "
                        "model.type = discrete (spheres)",
                        loc);
  }
  if (g->shape == SF_SILO_CYL && (continuum || c->model.dimension != SF_DIM_3D))
    return cross_error(&v, err, KEY(geometry, shape), kdim,
                       "only the 3D discrete model has the cylindrical silo",
                       "geometry.shape = cyl with model.type = discrete and model.dimension = 3");
  if (c->model.dimension != SF_DIM_2D && !(g->W > 0))
    return cross_error(&v, err, kdim, kW, "a pseudo-3d or 3D silo needs its thickness",
                       "geometry.W > 0 unless model.dimension = 2");
  if (c->model.dimension == SF_DIM_2D && g->W != 0)
    return cross_error(&v, err, kdim, kW,
                       "a pure 2D run has no thickness (set model.dimension = pseudo-3d to use W)",
                       "geometry.W = 0 when model.dimension = 2");
  if (!(m->d < o->D))
    return cross_error(&v, err, kd, kD, "the grains are not smaller than the orifice",
                       "material.d < orifice.D");
  /* D >= L is accepted on purpose: the orifice is cut in the wall x = L, so its height
   * along y is bounded by the wall height H (checked below), not by the width L; the
   * published continuum matrix reaches D = 0.75 L and A = D/W is what matters. */
  if (continuum) {
    const sf_key *kfill = KEY(geometry, fill_height), *kcells = KEY(numerics, cells);
    if (!(o->y0 + o->D <= g->H)) {
      snprintf(problem, sizeof problem,
               "the orifice [y0, y0 + D] = [%g, %g] m does not fit in the wall of height H", o->y0,
               o->y0 + o->D);
      return cross_error(&v, err, kD, kH, problem, "orifice.y0 + orifice.D <= geometry.H");
    }
    if (!(g->fill_height <= g->H))
      return cross_error(&v, err, kfill, kH, "the initial column is higher than the domain",
                         "geometry.fill_height <= geometry.H");
    if (!(g->fill_height > o->y0))
      return cross_error(&v, err, kfill, ky0, "the grains do not reach the orifice",
                         "geometry.fill_height > orifice.y0");
    /* The orifice is a set of boundary cells: with fewer than 2 there is no outlet profile. */
    double cells_in_orifice = o->D / g->L * c->numerics.cells;
    if (!(cells_in_orifice >= 2)) {
      snprintf(problem, sizeof problem, "the orifice spans %.3g grid cells", cells_in_orifice);
      return cross_error(&v, err, kD, kcells, problem,
                         "orifice.D >= 2 geometry.L / numerics.cells");
    }
    /* Floor and cap in the same units: eta_min rho sqrt(g) d^1.5 < eta_max rho sqrt(g) L^1.5. */
    if (!(m->eta_min * pow(m->d, 1.5) < m->eta_max * pow(g->L, 1.5)))
      return cross_error(&v, err, KEY(material, eta_min), KEY(material, eta_max),
                         "the viscosity floor is not below the cap",
                         "eta_min d^1.5 < eta_max L^1.5");
  } else if (c->model.dimension == SF_DIM_3D) {
    if ((s_err = validate_spheres(&v, c, err)) != SF_OK) return s_err;
  } else {
    /* Largest disk d_M = d (1 + dispersion/2) must fit across the silo. */
    double d_max = m->d * (1 + m->dispersion / 2);
    if (!(d_max < g->L)) {
      snprintf(problem, sizeof problem, "the largest disk (d_M = %g m) does not fit in the silo",
               d_max);
      return cross_error(&v, err, kd, kL, problem, "material.d (1 + dispersion/2) < geometry.L");
    }
    /* Column height of N disks at a loose packing 0.7 (random packings of disks are 0.8 to
     * 0.9), so the check fails only when the grains surely cannot cover the orifice.
     * <d^2> = d^2 (1 + dispersion^2/12) for diameters uniform over d (1 +- dispersion/2). */
    double mean_d2 = m->d * m->d * (1 + m->dispersion * m->dispersion / 12);
    const double pi = 3.14159265358979323846;
    double column = c->numerics.particles * (pi / 4) * mean_d2 / (0.7 * g->L);
    if (!(column >= o->y0 + o->D)) {
      snprintf(problem, sizeof problem,
               "the disks make a column of at most %.3g m, below the orifice's top (%.3g m)",
               column, o->y0 + o->D);
      return cross_error(&v, err, KEY(numerics, particles), kD, problem,
                         "numerics.particles pi d^2/4 / (0.7 L) >= orifice.y0 + orifice.D");
    }
  }
  return SF_OK;
}

/* ---- Writing ------------------------------------------------------------------------ */

typedef struct text_buffer {
  char *data;
  size_t len, cap;
  bool failed;
} text_buffer;

static void append(text_buffer *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void append(text_buffer *b, const char *fmt, ...) {
  if (b->failed) return;
  for (;;) {
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(b->data + b->len, b->cap - b->len, fmt, ap);
    va_end(ap);
    if (n < 0) {
      b->failed = true;
      return;
    }
    if ((size_t)n < b->cap - b->len) {
      b->len += (size_t)n;
      return;
    }
    size_t cap = 2 * b->cap + (size_t)n + 1;
    char *data = realloc(b->data, cap);
    if (!data) {
      b->failed = true;
      return;
    }
    b->data = data;
    b->cap = cap;
  }
}

char *sf_case_to_string(const sf_case *c) {
  text_buffer b = {malloc(4096), 0, 4096, false};
  if (!b.data) return NULL;
  b.data[0] = '\0';
  append(&b,
         "# siloflow case file: every key with its effective value, in SI units.\n"
         "# Read it with 'siloflow run FILE'; 'siloflow cases --keys' documents the keys.\n");
  for (const char *const *s = sf_case_sections(); *s; s++) {
    append(&b, "\n[%s]\n", *s);
    for (const sf_key *k = sf_case_keys(); k->name; k++) {
      if (strcmp(k->section, *s) != 0) continue;
      char value[300], range[160];
      sf_case_value_text(c, k, value, sizeof value);
      sf_case_key_range_text(k, range, sizeof range);
      append(&b, "# %s\n#   [%s; default %s]\n%s = %s\n", k->doc, range, k->default_value, k->name,
             value);
    }
  }
  if (b.failed) {
    free(b.data);
    return NULL;
  }
  return b.data;
}

sf_status sf_case_write(const sf_case *c, const char *path, sf_error *err) {
  char *text = sf_case_to_string(c);
  if (!text) return sf_error_set(err, SF_ERR_NOMEM, "out of memory writing %s", path);
  FILE *f = fopen(path, "w");
  if (!f) {
    sf_status s =
        sf_error_set(err, SF_ERR_IO, "%s: cannot write case file: %s", path, strerror(errno));
    free(text);
    return s;
  }
  size_t len = strlen(text);
  bool ok = fwrite(text, 1, len, f) == len;
  ok = (fclose(f) == 0) && ok;
  free(text);
  if (!ok) return sf_error_set(err, SF_ERR_IO, "%s: cannot write case file", path);
  return SF_OK;
}
