/* assert.h — SF_ASSERT: checks of the program's own invariants (bugs, not user errors).
 *
 * Active in every build type unless SF_NO_ASSERT is defined: the checks guard array
 * indices and invariants whose violation would otherwise corrupt results silently.
 * A failed assertion prints the expression, file and line and aborts. */
#ifndef SILOFLOW_ASSERT_H
#define SILOFLOW_ASSERT_H

_Noreturn void sf_assert_fail(const char *expr, const char *file, int line);

#ifdef SF_NO_ASSERT
#define SF_ASSERT(cond) ((void)0)
#else
#define SF_ASSERT(cond) ((cond) ? (void)0 : sf_assert_fail(#cond, __FILE__, __LINE__))
#endif

#endif
