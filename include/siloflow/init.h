/* init.h — process-wide set-up done once by the executable and by each test.
 *
 * Switches GSL's abort-on-error handler off (siloflow checks GSL return codes and
 * reports them as sf_status) and, in debug builds, traps floating-point exceptions
 * (invalid, divide-by-zero, overflow) so that a NaN is caught where it is made. */
#ifndef SILOFLOW_INIT_H
#define SILOFLOW_INIT_H

void sf_init(void);
/* siloflow's version string, e.g. "0.1.0". */
const char *sf_version(void);

#endif
