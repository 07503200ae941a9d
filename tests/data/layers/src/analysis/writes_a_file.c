/* A fixture of the layer check (tests/layers.cmake): analysis may not use io. */
#include "siloflow/csv.h"
