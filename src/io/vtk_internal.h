/* vtk_internal.h — what the VTK writer and reader files share; internal. */
#ifndef SF_IO_VTK_INTERNAL_H
#define SF_IO_VTK_INTERNAL_H

#include <stdio.h>

#include "siloflow/vtk.h"

/* Prints ` NAME="i0 i1 j0 j1 k0 k1" Origin="x y z" Spacing="dx dy dz"` without the leading
 * blank (values to 17 digits). */
void sf_vtk_print_geometry(FILE *f, const char *extent_name, const int extent[6],
                           const double origin[3], const double spacing[3]);
/* Reads the .pvti at path whose text is data[0 .. size) and its pieces (sf_vtk_read). */
sf_status sf_vtk_read_pimage(const char *path, const char *data, size_t size, sf_vtk_dataset **out,
                             sf_error *err);

#endif
