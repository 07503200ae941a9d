/* stag_vtk.h — a snapshot of a staggered-grid state (stag.h) as parallel VTK ImageData: each
 * rank writes its own cells to DIR/STEM_pRRRR.vti (cell arrays "pressure", "vof" when given,
 * and "velocity", the cell-centred face velocity with 3 components), rank 0 writes
 * DIR/STEM.pvti that assembles the pieces and, when a collection is given, adds STEM.pvti at
 * the snapshot's time to it (a .pvd in DIR). ParaView opens the .pvd or the .pvti; sf_vtk_read
 * reads a .pvti back as one dataset. The files' content does not depend on the rank count
 * except for their division into pieces. Collective over the grid's ranks; the status and
 * message are the first failing rank's on every rank (SF_ERR_IO when a file cannot be
 * written). */
#ifndef SF_RUN_STAG_VTK_H
#define SF_RUN_STAG_VTK_H

#include "siloflow/stag.h"
#include "siloflow/status.h"
#include "siloflow/vtk.h"

/* u on faces, p and vof (NULL: not written) on cells; pvd may be NULL (used on rank 0 only). */
sf_status sf_stag_vtk_write(const char *dir, const char *stem, const sf_stag_field *u,
                            const sf_stag_field *p, const sf_stag_field *vof, double time,
                            sf_pvd *pvd, sf_error *err);

#endif
