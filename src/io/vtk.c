/* vtk.c — writers of VTK XML ImageData (.vti) and PolyData (.vtp), and .pvd collections.
 *
 * Reference: "VTK File Formats", XML section (vtk.org, VTK User's Guide ch. 19): with
 * version="1.0" and header_type="UInt64" every binary block is preceded by its byte
 * count as a UInt64; appended raw blocks follow a single '_' and DataArray offsets
 * count from just after it; inline binary is base64 (RFC 4648) of the header followed
 * by base64 of the data, encoded separately (what vtkXMLWriter does). Data are
 * streamed through a small fixed buffer (no per-array allocation): components given
 * as separate arrays are interleaved tuple by tuple, missing ones as 0. */
#define _POSIX_C_SOURCE 200809L
#include "siloflow/vtk.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "io/io_util.h"
#include "io/vtk_internal.h"
#include "io/xml_scan.h"

/* ---- one output array ---- */

typedef enum { SOURCE_REAL, SOURCE_SEQUENCE, SOURCE_INT64, SOURCE_SEGMENT_POINTS } source_kind;

typedef struct out_array {
  const char *name;
  source_kind source;
  int components; /* written components */
  size_t ntuples;
  const sf_real *values[SF_VTK_MAX_COMPONENTS]; /* SOURCE_REAL: per component, NULL = 0;
                                                 * SOURCE_SEGMENT_POINTS: x0, y0, x1, y1 */
  int64_t first, stride; /* SOURCE_SEQUENCE: values first, first + stride, ... */
  const int64_t *ints;   /* SOURCE_INT64 */
} out_array;

static bool is_integer(const out_array *a) {
  return a->source == SOURCE_SEQUENCE || a->source == SOURCE_INT64;
}

static uint64_t array_bytes(const out_array *a) {
  return (uint64_t)a->ntuples * (uint64_t)a->components * 8u;
}

static bool little_endian(void) {
  const uint16_t one = 1;
  unsigned char first;
  memcpy(&first, &one, 1);
  return first == 1;
}

/* ---- byte sink: raw bytes or base64 ---- */

typedef struct sink {
  FILE *f;
  bool base64;
  unsigned char pending[3];
  int npending;
} sink;

static const char b64_alphabet[] =
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

static void b64_group(FILE *f, const unsigned char *in, int n) {
  char out[4];
  unsigned v = (unsigned)in[0] << 16 | (n > 1 ? (unsigned)in[1] << 8 : 0u) | (n > 2 ? in[2] : 0u);
  out[0] = b64_alphabet[(v >> 18) & 63];
  out[1] = b64_alphabet[(v >> 12) & 63];
  out[2] = n > 1 ? b64_alphabet[(v >> 6) & 63] : '=';
  out[3] = n > 2 ? b64_alphabet[v & 63] : '=';
  fwrite(out, 1, 4, f);
}

static void sink_put(sink *s, const void *data, size_t n) {
  if (!s->base64) {
    fwrite(data, 1, n, s->f);
    return;
  }
  const unsigned char *p = data;
  while (n > 0) {
    s->pending[s->npending++] = *p++;
    n--;
    if (s->npending == 3) {
      b64_group(s->f, s->pending, 3);
      s->npending = 0;
    }
  }
}

/* Ends one base64 stream (padding); nothing for raw output. */
static void sink_finish(sink *s) {
  if (s->base64 && s->npending > 0) b64_group(s->f, s->pending, s->npending);
  s->npending = 0;
}

static void write_array_data(sink *s, const out_array *a) {
  uint64_t header = array_bytes(a);
  sink_put(s, &header, sizeof header);
  sink_finish(s);
  enum { BLOCK = 512 };
  double buffer[BLOCK * SF_VTK_MAX_COMPONENTS];
  for (size_t k0 = 0; k0 < a->ntuples; k0 += BLOCK) {
    size_t k1 = a->ntuples - k0 < BLOCK ? a->ntuples : k0 + BLOCK;
    size_t m = 0;
    if (a->source == SOURCE_SEQUENCE || a->source == SOURCE_INT64) {
      int64_t seq[BLOCK];
      for (size_t k = k0; k < k1; k++)
        seq[m++] = a->source == SOURCE_INT64 ? a->ints[k] : a->first + a->stride * (int64_t)k;
      sink_put(s, seq, m * sizeof seq[0]);
      continue;
    }
    for (size_t k = k0; k < k1; k++) {
      if (a->source == SOURCE_SEGMENT_POINTS) { /* point 2 q: start of segment q, 2 q + 1: end */
        const size_t q = k / 2, e = 2 * (k % 2);
        buffer[m++] = a->values[e][q];
        buffer[m++] = a->values[e + 1][q];
        buffer[m++] = 0.0;
        continue;
      }
      for (int c = 0; c < a->components; c++) buffer[m++] = a->values[c] ? a->values[c][k] : 0.0;
    }
    sink_put(s, buffer, m * sizeof buffer[0]);
  }
  sink_finish(s);
}

/* ---- XML ---- */

typedef struct vtk_writer {
  FILE *f;
  sf_vtk_encoding encoding;
  uint64_t offset; /* appended: offset of the next block */
} vtk_writer;

static void write_header(vtk_writer *w, const char *type) {
  fprintf(w->f,
          "<?xml version=\"1.0\"?>\n<VTKFile type=\"%s\" version=\"1.0\" byte_order=\"%s\" "
          "header_type=\"UInt64\">\n",
          type, little_endian() ? "LittleEndian" : "BigEndian");
}

static void write_data_array(vtk_writer *w, const out_array *a, const char *indent) {
  fprintf(w->f, "%s<DataArray type=\"%s\" Name=\"", indent, is_integer(a) ? "Int64" : "Float64");
  sf_io_xml_escape(w->f, a->name);
  fprintf(w->f, "\" NumberOfComponents=\"%d\" NumberOfTuples=\"%zu\"", a->components, a->ntuples);
  if (w->encoding == SF_VTK_RAW) {
    fprintf(w->f, " format=\"appended\" offset=\"%llu\"/>\n", (unsigned long long)w->offset);
    w->offset += 8u + array_bytes(a);
  } else {
    fprintf(w->f, " format=\"binary\">\n%s  ", indent);
    sink s = {w->f, true, {0}, 0};
    write_array_data(&s, a);
    fprintf(w->f, "\n%s</DataArray>\n", indent);
  }
}

static void write_appended(vtk_writer *w, const out_array *arrays, size_t n) {
  if (w->encoding != SF_VTK_RAW) return;
  fputs("  <AppendedData encoding=\"raw\">\n   _", w->f);
  sink s = {w->f, false, {0}, 0};
  for (size_t i = 0; i < n; i++) write_array_data(&s, &arrays[i]);
  fputs("\n  </AppendedData>\n", w->f);
}

static sf_status check_field(const sf_vtk_field *field, const char *path, sf_error *err) {
  if (!field->name || !*field->name)
    return sf_error_set(err, SF_ERR_INPUT, "'%s': a data array has no name", path);
  if (field->components < 1 || (field->components > 3 && field->components != 9))
    return sf_error_set(err, SF_ERR_INPUT,
                        "'%s': array '%s' has %d components (1 to 3, or 9 for a tensor)", path,
                        field->name, field->components);
  for (int c = 0; c < field->components; c++)
    if (!field->values[c])
      return sf_error_set(err, SF_ERR_INPUT, "'%s': array '%s' has no values for component %d",
                          path, field->name, c);
  return SF_OK;
}

static out_array field_array(const sf_vtk_field *field, size_t ntuples) {
  out_array a = {.name = field->name,
                 .source = SOURCE_REAL,
                 .components = field->components == 2 ? 3 : field->components,
                 .ntuples = ntuples};
  for (int c = 0; c < field->components; c++) a.values[c] = field->values[c];
  return a;
}

static out_array real_array(const char *name, int components, size_t ntuples, const sf_real *v0,
                            const sf_real *v1, const sf_real *v2) {
  return (out_array){.name = name,
                     .source = SOURCE_REAL,
                     .components = components,
                     .ntuples = ntuples,
                     .values = {v0, v1, v2}};
}

static out_array sequence_array(const char *name, size_t ntuples, int64_t first, int64_t stride) {
  return (out_array){.name = name,
                     .source = SOURCE_SEQUENCE,
                     .components = 1,
                     .ntuples = ntuples,
                     .first = first,
                     .stride = stride};
}

static void print_double(FILE *f, double v) {
  char text[SF_DOUBLE_CHARS];
  sf_io_format_double(text, v);
  fputs(text, f);
}

/* Extent of a box's piece (whole: of the whole grid) in point indices, "i0 i1 j0 j1 k0 k1". */
void sf_vtk_box_extent(const sf_vtk_box *box, bool whole, int extent[6]) {
  for (int a = 0; a < 3; a++) {
    const bool used = a < box->dim;
    extent[2 * a] = whole || !used ? 0 : box->start[a];
    extent[2 * a + 1] = !used ? 0 : whole ? box->n[a] : box->start[a] + box->count[a];
  }
}

void sf_vtk_print_geometry(FILE *f, const char *extent_name, const int extent[6],
                           const double origin[3], const double spacing[3]) {
  fprintf(f, "%s=\"%d %d %d %d %d %d\" Origin=\"", extent_name, extent[0], extent[1], extent[2],
          extent[3], extent[4], extent[5]);
  for (int a = 0; a < 3; a++) {
    if (a) fputc(' ', f);
    print_double(f, origin[a]);
  }
  fputs("\" Spacing=\"", f);
  for (int a = 0; a < 3; a++) {
    if (a) fputc(' ', f);
    print_double(f, spacing[a]);
  }
  fputc('"', f);
}

static sf_status check_box(const char *path, const sf_vtk_box *b, sf_error *err) {
  bool ok = b->dim >= 2 && b->dim <= 3;
  for (int a = 0; ok && a < b->dim; a++)
    ok = b->n[a] >= 1 && b->start[a] >= 0 && b->count[a] >= 1 &&
         b->start[a] + b->count[a] <= b->n[a] && b->spacing[a] > 0;
  if (!ok)
    return sf_error_set(err, SF_ERR_INPUT,
                        "'%s': invalid piece (dim %d, cells %d..%d of %d in x; accepted: dim 2 or "
                        "3, a non-empty piece inside the grid, spacing > 0)",
                        path, b->dim, b->start[0], b->start[0] + b->count[0] - 1, b->n[0]);
  return SF_OK;
}

sf_status sf_vtk_write_image_piece(const char *path, const sf_vtk_box *box,
                                   const sf_vtk_field *fields, size_t nfields,
                                   sf_vtk_encoding encoding, sf_error *err) {
  sf_status s = check_box(path, box, err);
  if (s != SF_OK) return s;
  size_t ncells = 1;
  for (int a = 0; a < box->dim; a++) ncells *= (size_t)box->count[a];
  out_array *arrays = calloc(nfields ? nfields : 1, sizeof *arrays);
  if (!arrays) return sf_error_set(err, SF_ERR_NOMEM, "out of memory writing '%s'", path);
  for (size_t i = 0; i < nfields && s == SF_OK; i++) {
    s = check_field(&fields[i], path, err);
    arrays[i] = field_array(&fields[i], ncells);
  }
  sf_atomic_file af;
  if (s == SF_OK) s = sf_atomic_open(&af, path, err);
  if (s != SF_OK) {
    free(arrays);
    return s;
  }
  vtk_writer w = {af.f, encoding, 0};
  int extent[6];
  sf_vtk_box_extent(box, false, extent); /* a piece file's whole extent is its own */
  write_header(&w, "ImageData");
  fputs("  <ImageData ", af.f);
  sf_vtk_print_geometry(af.f, "WholeExtent", extent, box->origin, box->spacing);
  fprintf(af.f,
          ">\n    <Piece Extent=\"%d %d %d %d %d %d\">\n      <PointData>\n      </PointData>\n"
          "      <CellData>\n",
          extent[0], extent[1], extent[2], extent[3], extent[4], extent[5]);
  for (size_t i = 0; i < nfields; i++) write_data_array(&w, &arrays[i], "        ");
  fputs("      </CellData>\n    </Piece>\n  </ImageData>\n", af.f);
  write_appended(&w, arrays, nfields);
  fputs("</VTKFile>\n", af.f);
  free(arrays);
  return sf_atomic_commit(&af, err);
}

sf_status sf_vtk_write_image(const char *path, const sf_vtk_grid *grid, const sf_vtk_field *fields,
                             size_t nfields, sf_vtk_encoding encoding, sf_error *err) {
  if (grid->nx < 1 || grid->ny < 1 || !(grid->dx > 0) || !(grid->dy > 0))
    return sf_error_set(err, SF_ERR_INPUT, "'%s': invalid grid (%d x %d cells of %g x %g m)", path,
                        grid->nx, grid->ny, grid->dx, grid->dy);
  const sf_vtk_box box = {.dim = 2,
                          .n = {grid->nx, grid->ny, 1},
                          .count = {grid->nx, grid->ny, 1},
                          .origin = {grid->x0, grid->y0, 0.0},
                          .spacing = {grid->dx, grid->dy, grid->dx}};
  return sf_vtk_write_image_piece(path, &box, fields, nfields, encoding, err);
}

sf_status sf_vtk_write_particles(const char *path, const sf_vtk_particles *p,
                                 sf_vtk_encoding encoding, sf_error *err) {
  if (p->n > 0 && (!p->x || !p->y))
    return sf_error_set(err, SF_ERR_INPUT, "'%s': particle positions missing", path);
  size_t npoint_arrays = 4 + p->nextra;
  out_array *arrays = calloc(npoint_arrays + 3, sizeof *arrays);
  if (!arrays) return sf_error_set(err, SF_ERR_NOMEM, "out of memory writing '%s'", path);
  size_t na = 0;
  if (p->id)
    arrays[na++] = (out_array){
        .name = "id", .source = SOURCE_INT64, .components = 1, .ntuples = p->n, .ints = p->id};
  if (p->radius) arrays[na++] = real_array("radius", 1, p->n, p->radius, NULL, NULL);
  if (p->vx && p->vy) arrays[na++] = real_array("velocity", 3, p->n, p->vx, p->vy, p->vz);
  if (p->spin)
    arrays[na++] = p->spin_x && p->spin_y
                       ? real_array("spin", 3, p->n, p->spin_x, p->spin_y, p->spin)
                       : real_array("spin", 1, p->n, p->spin, NULL, NULL);
  sf_status s = SF_OK;
  for (size_t i = 0; i < p->nextra && s == SF_OK; i++) {
    s = check_field(&p->extra[i], path, err);
    arrays[na++] = field_array(&p->extra[i], p->n);
  }
  size_t npoint_data = na;
  arrays[na++] = real_array("Points", 3, p->n, p->x, p->y, p->z);
  arrays[na++] = sequence_array("connectivity", p->n, 0, 1);
  arrays[na++] = sequence_array("offsets", p->n, 1, 1);
  sf_atomic_file af;
  if (s == SF_OK) s = sf_atomic_open(&af, path, err);
  if (s != SF_OK) {
    free(arrays);
    return s;
  }
  vtk_writer w = {af.f, encoding, 0};
  write_header(&w, "PolyData");
  fprintf(
      af.f,
      "  <PolyData>\n    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"%zu\" NumberOfLines=\"0\" "
      "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n      <PointData>\n",
      p->n, p->n);
  for (size_t i = 0; i < npoint_data; i++) write_data_array(&w, &arrays[i], "        ");
  fputs("      </PointData>\n      <CellData>\n      </CellData>\n      <Points>\n", af.f);
  write_data_array(&w, &arrays[npoint_data], "        ");
  fputs("      </Points>\n      <Verts>\n", af.f);
  write_data_array(&w, &arrays[npoint_data + 1], "        ");
  write_data_array(&w, &arrays[npoint_data + 2], "        ");
  fputs("      </Verts>\n    </Piece>\n  </PolyData>\n", af.f);
  write_appended(&w, arrays, na);
  fputs("</VTKFile>\n", af.f);
  free(arrays);
  return sf_atomic_commit(&af, err);
}

sf_status sf_vtk_write_segments(const char *path, const sf_vtk_segments *sg,
                                sf_vtk_encoding encoding, sf_error *err) {
  if (sg->n > 0 && (!sg->x0 || !sg->y0 || !sg->x1 || !sg->y1))
    return sf_error_set(err, SF_ERR_INPUT, "'%s': segment end points missing", path);
  out_array *arrays = calloc(sg->nfields + 3, sizeof *arrays);
  if (!arrays) return sf_error_set(err, SF_ERR_NOMEM, "out of memory writing '%s'", path);
  sf_status s = SF_OK;
  size_t na = 0;
  for (size_t i = 0; i < sg->nfields && s == SF_OK; i++) {
    s = check_field(&sg->fields[i], path, err);
    arrays[na++] = field_array(&sg->fields[i], sg->n);
  }
  arrays[na] = (out_array){.name = "Points",
                           .source = SOURCE_SEGMENT_POINTS,
                           .components = 3,
                           .ntuples = 2 * sg->n,
                           .values = {sg->x0, sg->y0, sg->x1, sg->y1}};
  arrays[na + 1] = sequence_array("connectivity", 2 * sg->n, 0, 1);
  arrays[na + 2] = sequence_array("offsets", sg->n, 2, 2);
  sf_atomic_file af;
  if (s == SF_OK) s = sf_atomic_open(&af, path, err);
  if (s != SF_OK) {
    free(arrays);
    return s;
  }
  vtk_writer w = {af.f, encoding, 0};
  write_header(&w, "PolyData");
  fprintf(af.f,
          "  <PolyData>\n    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"0\" "
          "NumberOfLines=\"%zu\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n      "
          "<PointData>\n      </PointData>\n      <CellData>\n",
          2 * sg->n, sg->n);
  for (size_t i = 0; i < na; i++) write_data_array(&w, &arrays[i], "        ");
  fputs("      </CellData>\n      <Points>\n", af.f);
  write_data_array(&w, &arrays[na], "        ");
  fputs("      </Points>\n      <Lines>\n", af.f);
  write_data_array(&w, &arrays[na + 1], "        ");
  write_data_array(&w, &arrays[na + 2], "        ");
  fputs("      </Lines>\n    </Piece>\n  </PolyData>\n", af.f);
  write_appended(&w, arrays, na + 3);
  fputs("</VTKFile>\n", af.f);
  free(arrays);
  return sf_atomic_commit(&af, err);
}

/* ---- .pvd ---- */

typedef struct pvd_entry {
  double time;
  char *file;
} pvd_entry;

struct sf_pvd {
  char path[SF_PATH_MAX];
  size_t count, capacity;
  pvd_entry *entries;
};

static sf_status pvd_push(sf_pvd *pvd, double time, const char *file) {
  if (pvd->count == pvd->capacity) {
    size_t capacity = pvd->capacity ? 2 * pvd->capacity : 64;
    pvd_entry *bigger = realloc(pvd->entries, capacity * sizeof *bigger);
    if (!bigger) return SF_ERR_NOMEM;
    pvd->entries = bigger;
    pvd->capacity = capacity;
  }
  size_t len = strlen(file);
  char *copy = malloc(len + 1);
  if (!copy) return SF_ERR_NOMEM;
  memcpy(copy, file, len + 1);
  pvd->entries[pvd->count++] = (pvd_entry){time, copy};
  return SF_OK;
}

/* Loads the DataSet entries of an existing .pvd. */
static sf_status pvd_load(sf_pvd *pvd, sf_error *err) {
  char *data;
  size_t size;
  sf_status s = sf_io_read_file(pvd->path, &data, &size, err);
  if (s != SF_OK) return s;
  size_t pos = 0;
  sf_xml_tag tag;
  int rc;
  bool collection = false;
  while (s == SF_OK && (rc = sf_xml_next(data, size, &pos, &tag)) == 1) {
    if (sf_xml_is(&tag, "Collection") && tag.kind == SF_XML_OPEN) collection = true;
    if (!sf_xml_is(&tag, "DataSet") || tag.kind == SF_XML_CLOSE) continue;
    char time_text[64], file[SF_PATH_MAX];
    char *end = NULL;
    double t = NAN;
    if (sf_xml_attr_get(&tag, "timestep", time_text, sizeof time_text)) t = strtod(time_text, &end);
    if (!end || end == time_text || !sf_xml_attr_get(&tag, "file", file, sizeof file)) {
      s = sf_error_set(err, SF_ERR_IO, "'%s': a DataSet entry lacks a valid timestep or file",
                       pvd->path);
      break;
    }
    if (pvd_push(pvd, t, file) != SF_OK)
      s = sf_error_set(err, SF_ERR_NOMEM, "out of memory reading '%s'", pvd->path);
  }
  if (s == SF_OK && (rc < 0 || !collection))
    s = sf_error_set(err, SF_ERR_IO, "'%s' is not a ParaView collection (.pvd) file", pvd->path);
  free(data);
  return s;
}

sf_status sf_pvd_open(sf_pvd **out, const char *path, bool keep_existing, sf_error *err) {
  *out = NULL;
  sf_pvd *pvd = calloc(1, sizeof *pvd);
  if (!pvd) return sf_error_set(err, SF_ERR_NOMEM, "out of memory opening '%s'", path);
  if (snprintf(pvd->path, sizeof pvd->path, "%s", path) >= (int)sizeof pvd->path) {
    free(pvd);
    return sf_error_set(err, SF_ERR_IO, "path too long: '%s'", path);
  }
  if (keep_existing) {
    FILE *probe = fopen(path, "rb");
    if (probe) {
      fclose(probe);
      sf_status s = pvd_load(pvd, err);
      if (s != SF_OK) {
        sf_pvd_destroy(&pvd);
        return s;
      }
    }
  }
  *out = pvd;
  return SF_OK;
}

sf_status sf_pvd_add(sf_pvd *pvd, double time, const char *file, sf_error *err) {
  if (!isfinite(time))
    return sf_error_set(err, SF_ERR_INPUT, "'%s': snapshot time is not finite", pvd->path);
  while (pvd->count > 0 && pvd->entries[pvd->count - 1].time >= time)
    free(pvd->entries[--pvd->count].file);
  if (pvd_push(pvd, time, file) != SF_OK)
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory in '%s'", pvd->path);
  sf_atomic_file af;
  sf_status s = sf_atomic_open(&af, pvd->path, err);
  if (s != SF_OK) return s;
  fputs("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\">\n  <Collection>\n",
        af.f);
  for (size_t i = 0; i < pvd->count; i++) {
    fputs("    <DataSet timestep=\"", af.f);
    print_double(af.f, pvd->entries[i].time);
    fputs("\" group=\"\" part=\"0\" file=\"", af.f);
    sf_io_xml_escape(af.f, pvd->entries[i].file);
    fputs("\"/>\n", af.f);
  }
  fputs("  </Collection>\n</VTKFile>\n", af.f);
  return sf_atomic_commit(&af, err);
}

size_t sf_pvd_count(const sf_pvd *pvd) {
  return pvd->count;
}
double sf_pvd_time(const sf_pvd *pvd, size_t i) {
  return i < pvd->count ? pvd->entries[i].time : NAN;
}
const char *sf_pvd_file(const sf_pvd *pvd, size_t i) {
  return i < pvd->count ? pvd->entries[i].file : NULL;
}

void sf_pvd_destroy(sf_pvd **pvd) {
  if (!pvd || !*pvd) return;
  for (size_t i = 0; i < (*pvd)->count; i++) free((*pvd)->entries[i].file);
  free((*pvd)->entries);
  free(*pvd);
  *pvd = NULL;
}
