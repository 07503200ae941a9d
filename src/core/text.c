/* text.c — edit distance (Wagner–Fischer, two rows) and trimming. */
#include "core/text.h"

#include <ctype.h>
#include <errno.h>
#include <fenv.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

size_t sf_edit_distance(const char *a, const char *b) {
  size_t na = strlen(a), nb = strlen(b);
  size_t *prev = malloc((nb + 1) * sizeof *prev), *cur = malloc((nb + 1) * sizeof *cur);
  if (!prev || !cur) {
    free(prev);
    free(cur);
    return (size_t)-1;
  }
  for (size_t j = 0; j <= nb; j++) prev[j] = j;
  for (size_t i = 1; i <= na; i++) {
    cur[0] = i;
    for (size_t j = 1; j <= nb; j++) {
      size_t sub = prev[j - 1] + (a[i - 1] != b[j - 1]);
      size_t del = prev[j] + 1, ins = cur[j - 1] + 1;
      size_t best = sub < del ? sub : del;
      cur[j] = best < ins ? best : ins;
    }
    size_t *tmp = prev;
    prev = cur;
    cur = tmp;
  }
  size_t d = prev[nb];
  free(prev);
  free(cur);
  return d;
}

void sf_trim_copy(char *dst, size_t n, const char *src) {
  while (*src && isspace((unsigned char)*src)) src++;
  size_t len = strlen(src);
  while (len > 0 && isspace((unsigned char)src[len - 1])) len--;
  if (len >= n) len = n - 1;
  memcpy(dst, src, len);
  dst[len] = '\0';
}

int sf_compare_nocase(const char *a, const char *b) {
  for (;; a++, b++) {
    int ca = tolower((unsigned char)*a), cb = tolower((unsigned char)*b);
    if (ca != cb || ca == 0) return ca - cb;
  }
}

int sf_is_near_miss(const char *name, const char *candidate, size_t *distance) {
  size_t d = sf_edit_distance(name, candidate), len = strlen(name);
  if (distance) *distance = d;
  return d > 0 && (d <= 2 || 3 * d <= len) && d < len;
}

double sf_strtod(const char *text, char **end) {
  fenv_t env;
  feholdexcept(&env); /* no traps, flags saved */
  double v = strtod(text, end);
  int e = errno;
  fesetenv(&env); /* traps and flags as they were */
  errno = e;
  return v;
}

size_t sf_escape_controls(char *dst, size_t n, const char *src) {
  static const char hex[] = "0123456789abcdef";
  size_t found = 0, j = 0;
  bool full = n == 0;
  for (const unsigned char *p = (const unsigned char *)src; *p; p++) {
    bool control = *p < 0x20 || *p == 0x7f;
    found += control;
    if (full) continue; /* no room left: keep counting */
    if (j + (control ? 4 : 1) >= n) {
      full = true;
    } else if (control) {
      dst[j++] = '\\';
      dst[j++] = 'x';
      dst[j++] = hex[*p >> 4];
      dst[j++] = hex[*p & 15];
    } else {
      dst[j++] = (char)*p;
    }
  }
  if (n > 0) dst[j] = '\0';
  return found;
}
