/* vtk_parallel.c — the .pvti of a parallel ImageData (VTK "XML file formats", parallel
 * files): the whole grid, the arrays' names and components (PCellData) and one
 * `<Piece Extent=... Source=.../>` per piece file; written once (rank 0) after the pieces,
 * and read back with its pieces into one dataset. */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <string.h>

#include "io/io_util.h"
#include "io/vtk_internal.h"
#include "io/xml_scan.h"

sf_status sf_vtk_write_pimage(const char *path, const sf_vtk_box *boxes, const char *const *files,
                              size_t npieces, const sf_vtk_field *fields, size_t nfields,
                              sf_error *err) {
  if (npieces < 1) return sf_error_set(err, SF_ERR_INPUT, "'%s': no pieces", path);
  sf_atomic_file af;
  sf_status s = sf_atomic_open(&af, path, err);
  if (s != SF_OK) return s;
  int extent[6];
  sf_vtk_box_extent(&boxes[0], true, extent);
  fputs(
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PImageData\" version=\"1.0\" "
      "header_type=\"UInt64\">\n  <PImageData GhostLevel=\"0\" ",
      af.f);
  sf_vtk_print_geometry(af.f, "WholeExtent", extent, boxes[0].origin, boxes[0].spacing);
  fputs(">\n    <PPointData>\n    </PPointData>\n    <PCellData>\n", af.f);
  for (size_t i = 0; i < nfields; i++) {
    fputs("      <PDataArray type=\"Float64\" Name=\"", af.f);
    sf_io_xml_escape(af.f, fields[i].name);
    fprintf(af.f, "\" NumberOfComponents=\"%d\"/>\n",
            fields[i].components == 2 ? 3 : fields[i].components);
  }
  fputs("    </PCellData>\n", af.f);
  for (size_t r = 0; r < npieces; r++) {
    sf_vtk_box_extent(&boxes[r], false, extent);
    fprintf(af.f, "    <Piece Extent=\"%d %d %d %d %d %d\" Source=\"", extent[0], extent[1],
            extent[2], extent[3], extent[4], extent[5]);
    sf_io_xml_escape(af.f, files[r]);
    fputs("\"/>\n", af.f);
  }
  fputs("  </PImageData>\n</VTKFile>\n", af.f);
  return sf_atomic_commit(&af, err);
}

/* ---- reading ---- */

static bool ints6(const char *text, int v[6]) {
  char *end = NULL;
  for (int k = 0; k < 6; k++) {
    v[k] = (int)strtol(text, &end, 10);
    if (end == text) return false;
    text = end;
  }
  return true;
}
static bool doubles3(const char *text, double v[3]) {
  char *end = NULL;
  for (int k = 0; k < 3; k++) {
    v[k] = strtod(text, &end);
    if (end == text) return false;
    text = end;
  }
  return true;
}
/* cells of an extent per direction (an empty direction is one layer) */
static void extent_cells(const int e[6], size_t c[3]) {
  for (int a = 0; a < 3; a++)
    c[a] = e[2 * a + 1] > e[2 * a] ? (size_t)(e[2 * a + 1] - e[2 * a]) : 1;
}

typedef struct piece_ref {
  int extent[6];
  char source[SF_PATH_MAX];
} piece_ref;

/* Copies the cell arrays of the piece file at path (extent e) into d. */
static sf_status add_piece(sf_vtk_dataset *d, unsigned char *hits, const char *path, const int e[6],
                           sf_error *err) {
  sf_vtk_dataset *p = NULL;
  sf_status s = sf_vtk_read(path, &p, err);
  if (s != SF_OK) return s;
  if (p->kind != SF_VTK_IMAGE_DATA || memcmp(p->extent, e, sizeof p->extent) != 0)
    s = sf_error_set(err, SF_ERR_IO, "'%s': not an ImageData piece of the extent its .pvti gives",
                     path);
  size_t pc[3], wc[3];
  extent_cells(e, pc);
  extent_cells(d->extent, wc);
  for (int a = 0; s == SF_OK && a < 3; a++)
    if (e[2 * a] < d->extent[2 * a] || e[2 * a + 1] > d->extent[2 * a + 1])
      s = sf_error_set(err, SF_ERR_IO, "'%s': the piece lies outside the whole extent", path);
  for (size_t i = 0; s == SF_OK && i < d->narrays; i++) {
    sf_vtk_array *dst = &d->arrays[i];
    const sf_vtk_array *src = sf_vtk_dataset_array(p, dst->name);
    if (!src || !src->on_cells || src->components != dst->components) {
      s = sf_error_set(err, SF_ERR_IO, "'%s': no cell array '%s' of %d components", path, dst->name,
                       dst->components);
      break;
    }
    size_t q = 0;
    for (size_t k = 0; k < pc[2]; k++)
      for (size_t j = 0; j < pc[1]; j++)
        for (size_t ii = 0; ii < pc[0]; ii++, q++) {
          const size_t gi = (size_t)(e[0] - d->extent[0]) + ii,
                       gj = (size_t)(e[2] - d->extent[2]) + j,
                       gk = (size_t)(e[4] - d->extent[4]) + k;
          const size_t cell = gi + wc[0] * (gj + wc[1] * gk);
          if (i == 0) hits[cell]++;
          memcpy(&dst->values[cell * (size_t)dst->components],
                 &src->values[q * (size_t)src->components],
                 (size_t)dst->components * sizeof *dst->values);
        }
  }
  sf_vtk_dataset_destroy(&p);
  return s;
}

/* Parses the .pvti: the whole grid into d, its arrays (allocated), and its pieces. */
static sf_status parse_pimage(const char *path, const char *data, size_t size, sf_vtk_dataset *d,
                              piece_ref **pieces, size_t *npieces, sf_error *err) {
  size_t pos = 0, cap = 0;
  sf_xml_tag tag;
  int rc;
  bool whole = false;
  char text[SF_PATH_MAX];
  while ((rc = sf_xml_next(data, size, &pos, &tag)) == 1) {
    if (tag.kind == SF_XML_CLOSE) continue;
    if (sf_xml_is(&tag, "PImageData")) {
      whole = sf_xml_attr_get(&tag, "WholeExtent", text, sizeof text) && ints6(text, d->extent) &&
              sf_xml_attr_get(&tag, "Origin", text, sizeof text) && doubles3(text, d->origin) &&
              sf_xml_attr_get(&tag, "Spacing", text, sizeof text) && doubles3(text, d->spacing);
      if (!whole) break;
    } else if (sf_xml_is(&tag, "PDataArray")) {
      sf_vtk_array *more = realloc(d->arrays, (d->narrays + 1) * sizeof *more);
      if (!more) return sf_error_set(err, SF_ERR_NOMEM, "out of memory reading '%s'", path);
      d->arrays = more;
      sf_vtk_array *a = &d->arrays[d->narrays];
      *a = (sf_vtk_array){.on_cells = true, .components = 1};
      if (!sf_xml_attr_get(&tag, "Name", a->name, sizeof a->name))
        return sf_error_set(err, SF_ERR_IO, "'%s': a PDataArray has no Name", path);
      if (sf_xml_attr_get(&tag, "NumberOfComponents", text, sizeof text))
        a->components = atoi(text);
      if (a->components < 1 || a->components > SF_VTK_MAX_COMPONENTS)
        return sf_error_set(err, SF_ERR_IO, "'%s': array '%s' has %d components", path, a->name,
                            a->components);
      d->narrays++;
    } else if (sf_xml_is(&tag, "Piece")) {
      if (*npieces == cap) {
        cap = cap ? 2 * cap : 16;
        piece_ref *more = realloc(*pieces, cap * sizeof *more);
        if (!more) return sf_error_set(err, SF_ERR_NOMEM, "out of memory reading '%s'", path);
        *pieces = more;
      }
      piece_ref *p = &(*pieces)[*npieces];
      if (!sf_xml_attr_get(&tag, "Extent", text, sizeof text) || !ints6(text, p->extent) ||
          !sf_xml_attr_get(&tag, "Source", p->source, sizeof p->source))
        return sf_error_set(err, SF_ERR_IO, "'%s': a Piece lacks a valid Extent or Source", path);
      (*npieces)++;
    }
  }
  if (rc < 0 || !whole)
    return sf_error_set(err, SF_ERR_IO,
                        "'%s': malformed .pvti (a PImageData needs WholeExtent, "
                        "Origin and Spacing)",
                        path);
  for (int a = 0; a < 3; a++)
    if (d->extent[2 * a + 1] < d->extent[2 * a])
      return sf_error_set(err, SF_ERR_IO, "'%s': negative whole extent", path);
  return SF_OK;
}

sf_status sf_vtk_read_pimage(const char *path, const char *data, size_t size, sf_vtk_dataset **out,
                             sf_error *err) {
  *out = NULL;
  sf_vtk_dataset *d = calloc(1, sizeof *d);
  if (!d) return sf_error_set(err, SF_ERR_NOMEM, "out of memory reading '%s'", path);
  d->kind = SF_VTK_IMAGE_DATA;
  piece_ref *pieces = NULL;
  size_t npieces = 0;
  sf_status s = parse_pimage(path, data, size, d, &pieces, &npieces, err);
  size_t wc[3] = {1, 1, 1};
  if (s == SF_OK) extent_cells(d->extent, wc);
  const size_t ncells = wc[0] * wc[1] * wc[2];
  d->npoints = 1;
  for (int a = 0; a < 3; a++) d->npoints *= (size_t)(d->extent[2 * a + 1] - d->extent[2 * a] + 1);
  unsigned char *hits = s == SF_OK ? calloc(ncells, 1) : NULL;
  if (s == SF_OK && !hits) s = sf_error_set(err, SF_ERR_NOMEM, "out of memory reading '%s'", path);
  for (size_t i = 0; s == SF_OK && i < d->narrays; i++) {
    d->arrays[i].ntuples = ncells;
    d->arrays[i].values = calloc(ncells * (size_t)d->arrays[i].components, sizeof(double));
    if (!d->arrays[i].values)
      s = sf_error_set(err, SF_ERR_NOMEM, "out of memory reading '%s'", path);
  }
  char dir[SF_PATH_MAX], piece_path[2 * SF_PATH_MAX + 2];
  if (s == SF_OK) s = sf_io_dirname(path, dir, sizeof dir, err);
  for (size_t r = 0; s == SF_OK && r < npieces; r++) {
    snprintf(piece_path, sizeof piece_path, "%s/%s", dir, pieces[r].source);
    s = add_piece(d, hits, piece_path, pieces[r].extent, err);
  }
  for (size_t c = 0; s == SF_OK && c < ncells; c++)
    if (hits[c] != 1)
      s = sf_error_set(err, SF_ERR_IO, "'%s': cell %zu is in %d pieces (accepted: exactly 1)", path,
                       c, hits[c]);
  free(hits);
  free(pieces);
  if (s != SF_OK) {
    sf_vtk_dataset_destroy(&d);
    return s;
  }
  *out = d;
  return SF_OK;
}
