/* text.h — small string helpers used by the parsers (internal). */
#ifndef SF_CORE_TEXT_H
#define SF_CORE_TEXT_H

#include <stddef.h>

/* Levenshtein distance between a and b (case-sensitive), for "did you mean" hints. */
size_t sf_edit_distance(const char *a, const char *b);
/* Whether candidate is close enough to name, a mistyped word, to be offered as "did you mean":
 * at most 2 edits, or at most a third of the name's length. */
int sf_is_near_miss(const char *name, const char *candidate, size_t *distance);
/* Copies src into dst (size n), trimming leading and trailing white space. */
void sf_trim_copy(char *dst, size_t n, const char *src);
/* strtod with the floating-point exceptions held: out-of-range input ("1e999") sets errno to
 * ERANGE as usual instead of trapping in Debug builds (SF_TRAP_FPE traps FE_OVERFLOW). */
double sf_strtod(const char *text, char **end);

/* ASCII case-insensitive comparison, like strcmp (strcasecmp is POSIX, not C17). */
int sf_compare_nocase(const char *a, const char *b);

/* Copies src into dst (size n) with every ASCII control byte (0x00-0x1f, 0x7f) written as
 * \xNN, so that quoting user text in a message cannot drive the terminal; truncates to fit.
 * Returns the number of control bytes found in src. */
size_t sf_escape_controls(char *dst, size_t n, const char *src);

#endif
