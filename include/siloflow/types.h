/* types.h — the scalar type of siloflow. All fields and particle arrays use sf_real. */
#ifndef SILOFLOW_TYPES_H
#define SILOFLOW_TYPES_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef double sf_real;

#endif
