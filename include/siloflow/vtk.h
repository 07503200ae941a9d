/* vtk.h — ParaView files: VTK XML ImageData (.vti) for continuum fields, PolyData
 * (.vtp) for particles (points) and for line segments (force chains), and the .pvd
 * collection that lists the snapshots in time.
 *
 * Format (VTK "XML file formats", VTKFile version 1.0, header_type UInt64, host byte
 * order, no compression):
 *   SF_VTK_RAW     (default) binary appended raw data: after `<AppendedData
 *                  encoding="raw">` and a '_' come, per array, a UInt64 byte count and
 *                  the raw bytes; each DataArray's offset counts from just after '_'.
 *   SF_VTK_BASE64  inline binary: each DataArray holds base64(UInt64 byte count)
 *                  followed by base64(raw bytes), encoded separately as VTK does.
 * Values are Float64, so a write -> sf_vtk_read round trip is exact in both encodings.
 * Files are replaced atomically (`<path>.tmp`, fsync, rename), so ParaView reloading
 * during a run never sees a partial file.
 *
 * Arrays are passed as structure of arrays: one pointer per component. A 2-component
 * vector (u, v) is written with 3 components (u, v, 0), as ParaView's glyph and
 * stream tracer filters expect. */
#ifndef SILOFLOW_VTK_H
#define SILOFLOW_VTK_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "siloflow/status.h"
#include "siloflow/types.h"

typedef enum { SF_VTK_RAW, SF_VTK_BASE64 } sf_vtk_encoding;

/* A data array: a scalar (components = 1), a vector (2 or 3 components) or a tensor
 * (9 components, row by row: xx xy xz yx yy yz zx zy zz, which ParaView shows as a tensor). */
enum { SF_VTK_MAX_COMPONENTS = 9 };
typedef struct sf_vtk_field {
  const char *name; /* ParaView's array name, e.g. "speed", "velocity" */
  int components;   /* 1, 2, 3 or 9 */
  const sf_real *values[SF_VTK_MAX_COMPONENTS]; /* values[c][k]: component c of cell (or
                                                 * point) k; unused entries NULL */
} sf_vtk_field;

/* A uniform 2D grid of nx * ny cells; cell (i, j) is [x0 + i dx, x0 + (i+1) dx] x
 * [y0 + j dy, y0 + (j+1) dy] and cell arrays are indexed k = j nx + i (x fastest, the
 * bottom row first) — VTK's own ImageData order. */
typedef struct sf_vtk_grid {
  int nx, ny;    /* cells */
  double x0, y0; /* lower-left corner of cell (0, 0) (m) */
  double dx, dy; /* cell size (m) */
} sf_vtk_grid;

/* Writes the cell arrays fields[0 .. nfields) on grid to path (.vti). */
sf_status sf_vtk_write_image(const char *path, const sf_vtk_grid *grid, const sf_vtk_field *fields,
                             size_t nfields, sf_vtk_encoding encoding, sf_error *err);

/* ---- parallel ImageData: one .vti piece per rank and the .pvti that lists them ---- */

/* A box of cells of a uniform 2D or 3D grid: the whole grid has n[a] cells in direction a,
 * cell (i, j, k) is [origin + i spacing, origin + (i + 1) spacing] per direction; the piece
 * holds cells start[a] .. start[a] + count[a] - 1, its cell arrays indexed
 * (i - start[0]) + count[0] ((j - start[1]) + count[1] (k - start[2])) (x fastest). In 2D
 * (dim 2) the third direction is unused (one layer of cells, extent 0 0). */
typedef struct sf_vtk_box {
  int dim;           /* 2 or 3 */
  int n[3];          /* cells of the whole grid */
  int start[3];      /* first cell of the piece */
  int count[3];      /* cells of the piece */
  double origin[3];  /* corner of cell (0, 0, 0) (m) */
  double spacing[3]; /* cell size (m) */
} sf_vtk_box;

/* The piece's extent in point indices (whole: the whole grid's), VTK's "i0 i1 j0 j1 k0 k1". */
void sf_vtk_box_extent(const sf_vtk_box *box, bool whole, int extent[6]);
/* Writes the cell arrays of the piece box to path (.vti whose extent is the piece's). */
sf_status sf_vtk_write_image_piece(const char *path, const sf_vtk_box *box,
                                   const sf_vtk_field *fields, size_t nfields,
                                   sf_vtk_encoding encoding, sf_error *err);
/* Writes the .pvti that assembles npieces pieces: boxes[r] (the same whole grid, origin and
 * spacing) stored in files[r], a path relative to the .pvti's directory. fields give the
 * arrays' names and components (their values are not used). */
sf_status sf_vtk_write_pimage(const char *path, const sf_vtk_box *boxes, const char *const *files,
                              size_t npieces, const sf_vtk_field *fields, size_t nfields,
                              sf_error *err);

/* Disks (2D) or spheres as points with point data. A NULL array is left out (z and vz
 * NULL: 0). The points also form one vertex cell each, so ParaView shows them with
 * any representation; use the Point Gaussian representation or Glyph filter scaled
 * by "radius" to draw the grains. */
typedef struct sf_vtk_particles {
  size_t n;                    /* number of particles */
  const sf_real *x, *y, *z;    /* centres (m) */
  const sf_real *radius;       /* written as "radius" (m) */
  const sf_real *vx, *vy, *vz; /* written as "velocity", 3 components (m/s) */
  const sf_real *spin;         /* written as "spin": angular velocity about z (rad/s) */
  const sf_vtk_field *extra;   /* more point arrays (e.g. contact count, pressure) */
  size_t nextra;
  const int64_t *id; /* written as "id" (Int64), the first point array; NULL: none */
  /* spheres: with both set, "spin" is the angular velocity vector (spin_x, spin_y, spin),
   * 3 components (rad/s); NULL (disks): the scalar spin above */
  const sf_real *spin_x, *spin_y;
} sf_vtk_particles;

/* Writes the particles to path (.vtp). */
sf_status sf_vtk_write_particles(const char *path, const sf_vtk_particles *particles,
                                 sf_vtk_encoding encoding, sf_error *err);

/* Line segments (2D), e.g. the force chains of a packing: segment k runs from (x0[k], y0[k])
 * to (x1[k], y1[k]) (z = 0); each is one line cell with its own two points (2 k and 2 k + 1),
 * and fields[] are cell data (one value per segment). */
typedef struct sf_vtk_segments {
  size_t n;                         /* number of segments */
  const sf_real *x0, *y0, *x1, *y1; /* end points (m) */
  const sf_vtk_field *fields;       /* cell arrays */
  size_t nfields;
} sf_vtk_segments;

/* Writes the segments to path (.vtp, PolyData with Lines). */
sf_status sf_vtk_write_segments(const char *path, const sf_vtk_segments *segments,
                                sf_vtk_encoding encoding, sf_error *err);

/* ---- reading back (.vti and .vtp as written above; also inline "ascii" arrays) ---- */

typedef enum { SF_VTK_IMAGE_DATA, SF_VTK_POLY_DATA } sf_vtk_kind;

/* An array read from a file: ntuples * components values, interleaved (a 2-component
 * vector written above comes back with 3 components, the third 0). */
typedef struct sf_vtk_array {
  char name[128];
  bool on_cells; /* CellData (true) or PointData (false) */
  int components;
  size_t ntuples;
  double *values; /* values[k * components + c]; owned by the dataset */
} sf_vtk_array;

typedef struct sf_vtk_dataset {
  sf_vtk_kind kind;
  /* ImageData: WholeExtent (point indices), Origin (m) and Spacing (m). */
  int extent[6];
  double origin[3], spacing[3];
  /* PolyData: npoints points, points[3 k + c]. */
  size_t npoints;
  double *points;
  size_t narrays;
  sf_vtk_array *arrays;
} sf_vtk_dataset;

/* Reads path (.vti or .vtp, uncompressed: appended raw, inline base64 or ascii;
 * Float32/64 and Int8..64/UInt8..64 arrays, converted to double). A .pvti (PImageData) is
 * read with its pieces and comes back as one ImageData of its whole extent, its cell arrays
 * assembled from the pieces (each cell from exactly one piece, else SF_ERR_IO). SF_ERR_IO for an
 * unreadable file, malformed XML, inconsistent sizes; SF_ERR_UNSUPPORTED for
 * compressed data or other dataset types. */
sf_status sf_vtk_read(const char *path, sf_vtk_dataset **out, sf_error *err);
/* The array named name (NULL if none). */
const sf_vtk_array *sf_vtk_dataset_array(const sf_vtk_dataset *d, const char *name);
void sf_vtk_dataset_destroy(sf_vtk_dataset **d);

/* ---- .pvd collections ---- */

/* A time series of files for ParaView: `<Collection>` of `<DataSet timestep=T
 * file=F/>`. Every sf_pvd_add rewrites the file atomically, so it is always complete
 * and loadable while the run goes on. */
typedef struct sf_pvd sf_pvd;

/* Starts the collection at path. keep_existing (resume) first loads the entries of an
 * existing file (a missing file is an empty collection); otherwise it starts empty and
 * the file is (re)written on the first sf_pvd_add. */
sf_status sf_pvd_open(sf_pvd **out, const char *path, bool keep_existing, sf_error *err);
/* Adds file (a path relative to the .pvd's directory, e.g. "fields/fields_000012.vti")
 * at time (s) and rewrites the .pvd. Entries at times >= time are dropped first, so a
 * resumed run replaces the snapshots it writes again and the list stays in time order. */
sf_status sf_pvd_add(sf_pvd *pvd, double time, const char *file, sf_error *err);
size_t sf_pvd_count(const sf_pvd *pvd);
double sf_pvd_time(const sf_pvd *pvd, size_t i);      /* s */
const char *sf_pvd_file(const sf_pvd *pvd, size_t i); /* owned by pvd */
void sf_pvd_destroy(sf_pvd **pvd);

#endif
