/* case_internal.h — helpers shared by the case system's files (case.c, case_keys.c, units.c). */
#ifndef SF_CORE_CASE_INTERNAL_H
#define SF_CORE_CASE_INTERNAL_H

#include <stdbool.h>
#include <stddef.h>

#include "siloflow/case.h"

/* The section names in file order, NULL-terminated. */
const char *const *sf_case_sections(void);

/* "length", "time", ... for messages. */
const char *sf_unit_name(sf_unit u);
/* The accepted suffixes of u as text ("km, m, cm, mm, um, nm"); "" when none. */
const char *sf_unit_suffixes(sf_unit u);

/* Parses a decimal number ([+-] digits [. digits] [e [+-] digits]) at the start of text
 * (no leading blanks, no inf/nan/hex). Returns false when there is none; else stores the
 * value and the end of the number. The value may be +-HUGE_VAL on overflow. */
bool sf_parse_decimal(const char *text, double *value, const char **end);

/* The accepted values of key k as text ("1e-06 to 10000 m", "one of continuum, discrete"). */
void sf_case_key_range_text(const sf_key *k, char *buf, size_t n);
/* The type of key k as text ("real", "integer", ...). */
const char *sf_case_key_type_name(const sf_key *k);

/* Shortest "%.Ng" (N = 1..17) that reads back as exactly x, into buf[n]. */
void sf_format_real(double x, char *buf, size_t n);

#endif
