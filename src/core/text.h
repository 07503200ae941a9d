/* text.h — small string helpers used by the parsers (internal). */
#ifndef SF_CORE_TEXT_H
#define SF_CORE_TEXT_H

#include <stddef.h>

/* Levenshtein distance between a and b (case-sensitive), for "did you mean" hints. */
size_t sf_edit_distance(const char *a, const char *b);
/* Copies src into dst (size n), trimming leading and trailing white space. */
void sf_trim_copy(char *dst, size_t n, const char *src);
/* strtod with the floating-point exceptions held: out-of-range input ("1e999") sets errno to
 * ERANGE as usual instead of trapping in Debug builds (SF_TRAP_FPE traps FE_OVERFLOW). */
double sf_strtod(const char *text, char **end);

#endif
