/* vtk_read.c — reader of VTK XML ImageData (.vti) and PolyData (.vtp) files, for
 * round-trip tests and for re-reading fields in analysis.
 *
 * The XML part is scanned tag by tag (xml_scan.c) with a nesting stack, so unbalanced
 * markup is reported. An `<AppendedData encoding="raw">` section holds binary bytes
 * that are not XML: the scanner jumps over it using the block sizes (each block is a
 * UInt32/UInt64 byte count and the bytes), then expects `</AppendedData>`. Inline
 * arrays are base64 (decoded as one continuous stream, so both "header and data
 * encoded separately" and "encoded together" work) or ascii. Every block's byte count
 * is checked against the tuples the dataset needs. Values are converted to double;
 * data in the other byte order is swapped. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "io/io_util.h"
#include "io/vtk_internal.h"
#include "io/xml_scan.h"
#include "siloflow/vtk.h"

typedef enum {
  SECTION_NONE,
  SECTION_POINT_DATA,
  SECTION_CELL_DATA,
  SECTION_POINTS,
  SECTION_OTHER
} section;
typedef enum { FORMAT_APPENDED, FORMAT_BINARY, FORMAT_ASCII } data_format;

typedef struct pending_array {
  char name[128];
  char type[16];
  int components;
  section where;
  data_format format;
  uint64_t offset;  /* appended */
  const char *text; /* inline */
  size_t text_len;
} pending_array;

typedef struct reader {
  const char *path;
  char *data;
  size_t size;
  bool swap;        /* file byte order differs from ours */
  int header_bytes; /* 4 (UInt32) or 8 (UInt64) */
  size_t npending, capacity;
  pending_array *pending;
  const char *appended; /* first byte after '_' */
  size_t appended_len;
} reader;

static bool host_little_endian(void) {
  const uint16_t one = 1;
  unsigned char first;
  memcpy(&first, &one, 1);
  return first == 1;
}

static void swap_bytes(unsigned char *p, size_t n) {
  for (size_t i = 0; i < n / 2; i++) {
    unsigned char t = p[i];
    p[i] = p[n - 1 - i];
    p[n - 1 - i] = t;
  }
}

static int type_size(const char *type) {
  static const struct {
    const char *name;
    int size;
  } types[] = {{"Float64", 8}, {"Float32", 4}, {"Int64", 8},  {"UInt64", 8}, {"Int32", 4},
               {"UInt32", 4},  {"Int16", 2},   {"UInt16", 2}, {"Int8", 1},   {"UInt8", 1}};
  for (size_t i = 0; i < sizeof types / sizeof types[0]; i++)
    if (strcmp(type, types[i].name) == 0) return types[i].size;
  return 0;
}

/* Converts one element of the given type at p (already in host byte order). */
static double element_value(const char *type, const unsigned char *p) {
  if (strcmp(type, "Float64") == 0) {
    double v;
    memcpy(&v, p, 8);
    return v;
  }
  if (strcmp(type, "Float32") == 0) {
    float v;
    memcpy(&v, p, 4);
    return v;
  }
  if (strcmp(type, "Int64") == 0) {
    int64_t v;
    memcpy(&v, p, 8);
    return (double)v;
  }
  if (strcmp(type, "UInt64") == 0) {
    uint64_t v;
    memcpy(&v, p, 8);
    return (double)v;
  }
  if (strcmp(type, "Int32") == 0) {
    int32_t v;
    memcpy(&v, p, 4);
    return v;
  }
  if (strcmp(type, "UInt32") == 0) {
    uint32_t v;
    memcpy(&v, p, 4);
    return v;
  }
  if (strcmp(type, "Int16") == 0) {
    int16_t v;
    memcpy(&v, p, 2);
    return v;
  }
  if (strcmp(type, "UInt16") == 0) {
    uint16_t v;
    memcpy(&v, p, 2);
    return v;
  }
  if (strcmp(type, "Int8") == 0) {
    int8_t v;
    memcpy(&v, p, 1);
    return v;
  }
  return (double)p[0];
}

static int b64_value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

/* Decodes base64 text (white space ignored; padding may end any 4-character group, so
 * concatenated streams decode in one pass). Returns the byte count or -1 if invalid.
 * out must hold 3 * (len / 4 + 1) bytes. */
static long b64_decode(const char *text, size_t len, unsigned char *out) {
  long n = 0;
  int group[4], ngroup = 0, npad = 0;
  for (size_t i = 0; i < len; i++) {
    char c = text[i];
    if (c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;
    if (c == '=') {
      if (ngroup < 2) return -1;
      group[ngroup++] = 0;
      npad++;
    } else {
      int v = b64_value(c);
      if (v < 0 || npad > 0) return -1;
      group[ngroup++] = v;
    }
    if (ngroup == 4) {
      unsigned bits = (unsigned)group[0] << 18 | (unsigned)group[1] << 12 |
                      (unsigned)group[2] << 6 | (unsigned)group[3];
      out[n++] = (unsigned char)(bits >> 16);
      if (npad < 2) out[n++] = (unsigned char)(bits >> 8);
      if (npad < 1) out[n++] = (unsigned char)bits;
      ngroup = npad = 0;
    }
  }
  return ngroup == 0 ? n : -1;
}

static uint64_t read_header(const reader *r, const unsigned char *p) {
  unsigned char b[8];
  memcpy(b, p, (size_t)r->header_bytes);
  if (r->swap) swap_bytes(b, (size_t)r->header_bytes);
  if (r->header_bytes == 4) {
    uint32_t v;
    memcpy(&v, b, 4);
    return v;
  }
  uint64_t v;
  memcpy(&v, b, 8);
  return v;
}

static sf_status add_pending(reader *r, const sf_xml_tag *tag, section where, sf_error *err) {
  if (r->npending == r->capacity) {
    size_t capacity = r->capacity ? 2 * r->capacity : 16;
    pending_array *bigger = realloc(r->pending, capacity * sizeof *bigger);
    if (!bigger) return sf_error_set(err, SF_ERR_NOMEM, "out of memory reading '%s'", r->path);
    r->pending = bigger;
    r->capacity = capacity;
  }
  pending_array *a = &r->pending[r->npending];
  memset(a, 0, sizeof *a);
  char text[64];
  if (!sf_xml_attr_get(tag, "Name", a->name, sizeof a->name)) a->name[0] = '\0';
  if (!sf_xml_attr_get(tag, "type", a->type, sizeof a->type) || type_size(a->type) == 0)
    return sf_error_set(err, SF_ERR_IO, "'%s': DataArray '%s' has a missing or unknown type",
                        r->path, a->name);
  a->components = 1;
  if (sf_xml_attr_get(tag, "NumberOfComponents", text, sizeof text)) a->components = atoi(text);
  if (a->components < 1 || a->components > 64)
    return sf_error_set(err, SF_ERR_IO, "'%s': DataArray '%s' has %d components", r->path, a->name,
                        a->components);
  if (!sf_xml_attr_get(tag, "format", text, sizeof text))
    return sf_error_set(err, SF_ERR_IO, "'%s': DataArray '%s' has no format", r->path, a->name);
  if (strcmp(text, "appended") == 0) {
    a->format = FORMAT_APPENDED;
    char offset[32];
    char *end;
    if (!sf_xml_attr_get(tag, "offset", offset, sizeof offset))
      return sf_error_set(err, SF_ERR_IO, "'%s': appended DataArray '%s' has no offset", r->path,
                          a->name);
    a->offset = strtoull(offset, &end, 10);
    if (end == offset)
      return sf_error_set(err, SF_ERR_IO, "'%s': bad offset of '%s'", r->path, a->name);
  } else if (strcmp(text, "binary") == 0) {
    a->format = FORMAT_BINARY;
  } else if (strcmp(text, "ascii") == 0) {
    a->format = FORMAT_ASCII;
  } else {
    return sf_error_set(err, SF_ERR_IO, "'%s': DataArray '%s' has unknown format '%s'", r->path,
                        a->name, text);
  }
  a->where = where;
  r->npending++;
  return SF_OK;
}

/* The bytes of pending array a (header checked); *bytes points into r->data or into
 * *scratch (malloc'd, caller frees). */
static sf_status array_bytes_of(reader *r, const pending_array *a, const unsigned char **bytes,
                                uint64_t *nbytes, unsigned char **scratch, sf_error *err) {
  *scratch = NULL;
  if (a->format == FORMAT_APPENDED) {
    if (!r->appended)
      return sf_error_set(err, SF_ERR_IO,
                          "'%s': array '%s' is appended but there is no AppendedData", r->path,
                          a->name);
    if (a->offset + (uint64_t)r->header_bytes > r->appended_len)
      return sf_error_set(err, SF_ERR_IO, "'%s': array '%s' lies past the end of the file", r->path,
                          a->name);
    const unsigned char *p = (const unsigned char *)r->appended + a->offset;
    *nbytes = read_header(r, p);
    if (*nbytes > r->appended_len - a->offset - (uint64_t)r->header_bytes)
      return sf_error_set(err, SF_ERR_IO, "'%s': array '%s' is truncated", r->path, a->name);
    *bytes = p + r->header_bytes;
    return SF_OK;
  }
  unsigned char *buf = malloc(3 * (a->text_len / 4 + 1) + 8);
  if (!buf) return sf_error_set(err, SF_ERR_NOMEM, "out of memory reading '%s'", r->path);
  long n = b64_decode(a->text, a->text_len, buf);
  if (n < r->header_bytes) {
    free(buf);
    return sf_error_set(err, SF_ERR_IO, "'%s': array '%s' is not valid base64 data", r->path,
                        a->name);
  }
  *nbytes = read_header(r, buf);
  if (*nbytes != (uint64_t)(n - r->header_bytes)) {
    free(buf);
    return sf_error_set(err, SF_ERR_IO, "'%s': array '%s' announces %llu bytes but holds %ld",
                        r->path, a->name, (unsigned long long)*nbytes, n - r->header_bytes);
  }
  *scratch = buf;
  *bytes = buf + r->header_bytes;
  return SF_OK;
}

/* Decodes pending array a of ntuples tuples into out (ntuples * components doubles). */
static sf_status decode_array(reader *r, const pending_array *a, size_t ntuples, double *out,
                              sf_error *err) {
  size_t count = ntuples * (size_t)a->components;
  if (a->format == FORMAT_ASCII) {
    const char *p = a->text, *end = a->text + a->text_len;
    for (size_t i = 0; i < count; i++) {
      while (p < end && (*p == ' ' || *p == '\n' || *p == '\r' || *p == '\t')) p++;
      char *stop;
      out[i] = p < end ? strtod(p, &stop) : 0.0;
      if (p >= end || stop == p || stop > end)
        return sf_error_set(err, SF_ERR_IO, "'%s': ascii array '%s' has fewer than %zu values",
                            r->path, a->name, count);
      p = stop;
    }
    return SF_OK;
  }
  const unsigned char *bytes = NULL;
  uint64_t nbytes = 0;
  unsigned char *scratch = NULL;
  sf_status s = array_bytes_of(r, a, &bytes, &nbytes, &scratch, err);
  if (s != SF_OK) return s;
  size_t size = (size_t)type_size(a->type);
  if (nbytes != (uint64_t)count * size) {
    free(scratch);
    return sf_error_set(err, SF_ERR_IO,
                        "'%s': array '%s' has %llu bytes, expected %zu (%zu tuples of %d %s)",
                        r->path, a->name, (unsigned long long)nbytes, count * size, ntuples,
                        a->components, a->type);
  }
  unsigned char element[8];
  for (size_t i = 0; i < count; i++) {
    memcpy(element, bytes + i * size, size);
    if (r->swap) swap_bytes(element, size);
    out[i] = element_value(a->type, element);
  }
  free(scratch);
  return SF_OK;
}

static bool parse_ints(const char *text, int *v, int n) {
  char *end;
  for (int i = 0; i < n; i++) {
    errno = 0;
    long x = strtol(text, &end, 10);
    if (end == text || errno) return false;
    v[i] = (int)x;
    text = end;
  }
  return true;
}

static bool parse_doubles(const char *text, double *v, int n) {
  char *end;
  for (int i = 0; i < n; i++) {
    v[i] = strtod(text, &end);
    if (end == text) return false;
    text = end;
  }
  return true;
}

static sf_status malformed(const reader *r, size_t pos, const char *what, sf_error *err) {
  int line = 1;
  for (size_t i = 0; i < pos && i < r->size; i++) line += (r->data[i] == '\n');
  return sf_error_set(err, SF_ERR_IO, "'%s' line %d: %s", r->path, line, what);
}

/* Scans the markup, fills d's geometry and r's pending arrays. */
static sf_status scan(reader *r, sf_vtk_dataset *d, size_t *ncells, sf_error *err) {
  char stack[16][32];
  int depth = 0, pieces = 0;
  bool seen_root = false, seen_dataset = false;
  section where = SECTION_NONE;
  size_t pos = 0;
  sf_xml_tag tag;
  int rc;
  *ncells = 0;
  while ((rc = sf_xml_next(r->data, r->size, &pos, &tag)) == 1) {
    char text[256];
    if (tag.kind == SF_XML_CLOSE) {
      if (depth == 0 || tag.name_len >= sizeof stack[0] ||
          strncmp(stack[depth - 1], tag.name, tag.name_len) != 0 ||
          stack[depth - 1][tag.name_len] != '\0')
        return malformed(r, tag.start, "closing tag does not match the open element", err);
      depth--;
      if (sf_xml_is(&tag, "PointData") || sf_xml_is(&tag, "CellData") ||
          sf_xml_is(&tag, "Points") || sf_xml_is(&tag, "Verts") || sf_xml_is(&tag, "Lines") ||
          sf_xml_is(&tag, "Strips") || sf_xml_is(&tag, "Polys") || sf_xml_is(&tag, "FieldData"))
        where = SECTION_NONE;
      continue;
    }
    if (depth == 0 && seen_root)
      return malformed(r, tag.start, "content after the root element", err);
    if (sf_xml_is(&tag, "VTKFile")) {
      if (depth != 0) return malformed(r, tag.start, "nested VTKFile", err);
      seen_root = true;
      if (!sf_xml_attr_get(&tag, "type", text, sizeof text))
        return malformed(r, tag.start, "VTKFile has no type", err);
      if (strcmp(text, "ImageData") == 0)
        d->kind = SF_VTK_IMAGE_DATA;
      else if (strcmp(text, "PolyData") == 0)
        d->kind = SF_VTK_POLY_DATA;
      else
        return sf_error_set(err, SF_ERR_UNSUPPORTED, "'%s': VTK dataset type '%s' is not supported",
                            r->path, text);
      if (sf_xml_attr_get(&tag, "compressor", text, sizeof text) && text[0])
        return sf_error_set(err, SF_ERR_UNSUPPORTED,
                            "'%s': compressed VTK data (%s) is not supported", r->path, text);
      if (sf_xml_attr_get(&tag, "byte_order", text, sizeof text)) {
        if (strcmp(text, "LittleEndian") != 0 && strcmp(text, "BigEndian") != 0)
          return malformed(r, tag.start, "unknown byte_order", err);
        r->swap = (strcmp(text, "LittleEndian") == 0) != host_little_endian();
      }
      r->header_bytes = 4;
      if (sf_xml_attr_get(&tag, "header_type", text, sizeof text)) {
        if (strcmp(text, "UInt64") == 0)
          r->header_bytes = 8;
        else if (strcmp(text, "UInt32") != 0)
          return malformed(r, tag.start, "unknown header_type", err);
      }
    } else if (!seen_root) {
      return malformed(r, tag.start, "the root element is not VTKFile", err);
    } else if (sf_xml_is(&tag, "ImageData") || sf_xml_is(&tag, "PolyData")) {
      if ((d->kind == SF_VTK_IMAGE_DATA) != sf_xml_is(&tag, "ImageData"))
        return malformed(r, tag.start, "dataset element does not match VTKFile type", err);
      seen_dataset = true;
      if (d->kind == SF_VTK_IMAGE_DATA) {
        if (!sf_xml_attr_get(&tag, "WholeExtent", text, sizeof text) ||
            !parse_ints(text, d->extent, 6))
          return malformed(r, tag.start, "ImageData needs a WholeExtent of 6 integers", err);
        d->origin[0] = d->origin[1] = d->origin[2] = 0;
        d->spacing[0] = d->spacing[1] = d->spacing[2] = 1;
        if (sf_xml_attr_get(&tag, "Origin", text, sizeof text) &&
            !parse_doubles(text, d->origin, 3))
          return malformed(r, tag.start, "bad Origin", err);
        if (sf_xml_attr_get(&tag, "Spacing", text, sizeof text) &&
            !parse_doubles(text, d->spacing, 3))
          return malformed(r, tag.start, "bad Spacing", err);
        size_t cells = 1;
        for (int axis = 0; axis < 3; axis++) {
          int n = d->extent[2 * axis + 1] - d->extent[2 * axis];
          if (n < 0) return malformed(r, tag.start, "negative extent", err);
          if (n > 0) cells *= (size_t)n;
        }
        *ncells = cells;
        size_t points = 1;
        for (int axis = 0; axis < 3; axis++)
          points *= (size_t)(d->extent[2 * axis + 1] - d->extent[2 * axis] + 1);
        d->npoints = points;
      }
    } else if (sf_xml_is(&tag, "Piece")) {
      if (++pieces > 1)
        return sf_error_set(err, SF_ERR_UNSUPPORTED,
                            "'%s': files with several pieces are not supported", r->path);
      if (d->kind == SF_VTK_POLY_DATA) {
        static const char *const cell_kinds[] = {"NumberOfVerts", "NumberOfLines", "NumberOfStrips",
                                                 "NumberOfPolys"};
        if (!sf_xml_attr_get(&tag, "NumberOfPoints", text, sizeof text))
          return malformed(r, tag.start, "Piece has no NumberOfPoints", err);
        d->npoints = strtoull(text, NULL, 10);
        for (int k = 0; k < 4; k++)
          if (sf_xml_attr_get(&tag, cell_kinds[k], text, sizeof text))
            *ncells += strtoull(text, NULL, 10);
      }
    } else if (sf_xml_is(&tag, "PointData")) {
      where = SECTION_POINT_DATA;
    } else if (sf_xml_is(&tag, "CellData")) {
      where = SECTION_CELL_DATA;
    } else if (sf_xml_is(&tag, "Points")) {
      where = SECTION_POINTS;
    } else if (sf_xml_is(&tag, "Verts") || sf_xml_is(&tag, "Lines") || sf_xml_is(&tag, "Strips") ||
               sf_xml_is(&tag, "Polys") || sf_xml_is(&tag, "FieldData")) {
      where = SECTION_OTHER;
    } else if (sf_xml_is(&tag, "DataArray")) {
      sf_status s = add_pending(r, &tag, where, err);
      if (s != SF_OK) return s;
      if (tag.kind == SF_XML_OPEN) {
        /* Inline content runs to the next tag, which must close this DataArray. */
        pending_array *a = &r->pending[r->npending - 1];
        a->text = r->data + tag.end;
        const char *lt = memchr(a->text, '<', r->size - tag.end);
        a->text_len = lt ? (size_t)(lt - a->text) : r->size - tag.end;
      }
    } else if (sf_xml_is(&tag, "AppendedData")) {
      if (!sf_xml_attr_get(&tag, "encoding", text, sizeof text) || strcmp(text, "raw") != 0)
        return sf_error_set(err, SF_ERR_UNSUPPORTED, "'%s': only raw AppendedData is supported",
                            r->path);
      if (tag.kind != SF_XML_OPEN) return malformed(r, tag.start, "empty AppendedData", err);
      const char *underscore = memchr(r->data + tag.end, '_', r->size - tag.end);
      if (!underscore) return malformed(r, tag.start, "AppendedData without '_'", err);
      for (const char *c = r->data + tag.end; c < underscore; c++)
        if (*c != ' ' && *c != '\n' && *c != '\r' && *c != '\t')
          return malformed(r, tag.start, "text before '_'", err);
      r->appended = underscore + 1;
      r->appended_len = (size_t)(r->data + r->size - r->appended);
      /* Skip the binary blocks: the end is the farthest block end. */
      uint64_t end = 0;
      for (size_t i = 0; i < r->npending; i++) {
        const pending_array *a = &r->pending[i];
        if (a->format != FORMAT_APPENDED) continue;
        if (a->offset + (uint64_t)r->header_bytes > r->appended_len)
          return sf_error_set(err, SF_ERR_IO,
                              "'%s': array '%s' lies past the end of the file (truncated?)",
                              r->path, a->name);
        uint64_t nbytes = read_header(r, (const unsigned char *)r->appended + a->offset);
        uint64_t block_end = a->offset + (uint64_t)r->header_bytes + nbytes;
        if (block_end > r->appended_len)
          return sf_error_set(err, SF_ERR_IO, "'%s': array '%s' is truncated", r->path, a->name);
        if (block_end > end) end = block_end;
      }
      pos = (size_t)(r->appended - r->data) + (size_t)end;
    }
    if (tag.kind == SF_XML_OPEN) {
      if (depth == 16 || tag.name_len >= sizeof stack[0])
        return malformed(r, tag.start, "elements nested too deep", err);
      memcpy(stack[depth], tag.name, tag.name_len);
      stack[depth][tag.name_len] = '\0';
      depth++;
    }
  }
  if (rc < 0) return malformed(r, pos, "malformed markup", err);
  if (!seen_root || !seen_dataset || depth != 0)
    return malformed(r, r->size,
                     depth ? "unclosed elements at the end of the file (truncated?)" : "no dataset",
                     err);
  if (pieces != 1) return malformed(r, r->size, "no Piece", err);
  return SF_OK;
}

/* Whether the root element is a VTKFile of type PImageData. */
static bool is_pimage(const char *data, size_t size) {
  size_t pos = 0;
  sf_xml_tag tag;
  char type[32];
  while (sf_xml_next(data, size, &pos, &tag) == 1)
    if (sf_xml_is(&tag, "VTKFile"))
      return sf_xml_attr_get(&tag, "type", type, sizeof type) && strcmp(type, "PImageData") == 0;
  return false;
}

sf_status sf_vtk_read(const char *path, sf_vtk_dataset **out, sf_error *err) {
  *out = NULL;
  reader r = {0};
  r.path = path;
  sf_status s = sf_io_read_file(path, &r.data, &r.size, err);
  if (s != SF_OK) return s;
  if (is_pimage(r.data, r.size)) {
    s = sf_vtk_read_pimage(path, r.data, r.size, out, err);
    free(r.data);
    return s;
  }
  sf_vtk_dataset *d = calloc(1, sizeof *d);
  if (!d) {
    free(r.data);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory reading '%s'", path);
  }
  size_t ncells = 0;
  s = scan(&r, d, &ncells, err);
  size_t ndata = 0;
  for (size_t i = 0; s == SF_OK && i < r.npending; i++)
    if (r.pending[i].where == SECTION_POINT_DATA || r.pending[i].where == SECTION_CELL_DATA)
      ndata++;
  if (s == SF_OK && ndata > 0) {
    d->arrays = calloc(ndata, sizeof *d->arrays);
    if (!d->arrays) s = sf_error_set(err, SF_ERR_NOMEM, "out of memory reading '%s'", path);
  }
  for (size_t i = 0; s == SF_OK && i < r.npending; i++) {
    const pending_array *a = &r.pending[i];
    if (a->where == SECTION_POINTS) {
      if (d->kind != SF_VTK_POLY_DATA || a->components != 3 || d->points) {
        s = sf_error_set(err, SF_ERR_IO, "'%s': unexpected Points array", path);
        break;
      }
      d->points = malloc((d->npoints ? d->npoints : 1) * 3 * sizeof *d->points);
      if (!d->points)
        s = sf_error_set(err, SF_ERR_NOMEM, "out of memory reading '%s'", path);
      else
        s = decode_array(&r, a, d->npoints, d->points, err);
    } else if (a->where == SECTION_POINT_DATA || a->where == SECTION_CELL_DATA) {
      sf_vtk_array *dst = &d->arrays[d->narrays++];
      snprintf(dst->name, sizeof dst->name, "%s", a->name);
      dst->on_cells = (a->where == SECTION_CELL_DATA);
      dst->components = a->components;
      dst->ntuples = dst->on_cells ? ncells : d->npoints;
      dst->values =
          malloc((dst->ntuples ? dst->ntuples : 1) * (size_t)a->components * sizeof *dst->values);
      if (!dst->values)
        s = sf_error_set(err, SF_ERR_NOMEM, "out of memory reading '%s'", path);
      else
        s = decode_array(&r, a, dst->ntuples, dst->values, err);
    }
  }
  if (s == SF_OK && d->kind == SF_VTK_POLY_DATA && !d->points && d->npoints > 0)
    s = sf_error_set(err, SF_ERR_IO, "'%s': PolyData without Points", path);
  free(r.pending);
  free(r.data);
  if (s != SF_OK) {
    sf_vtk_dataset_destroy(&d);
    return s;
  }
  *out = d;
  return SF_OK;
}

const sf_vtk_array *sf_vtk_dataset_array(const sf_vtk_dataset *d, const char *name) {
  for (size_t i = 0; i < d->narrays; i++)
    if (strcmp(d->arrays[i].name, name) == 0) return &d->arrays[i];
  return NULL;
}

void sf_vtk_dataset_destroy(sf_vtk_dataset **d) {
  if (!d || !*d) return;
  for (size_t i = 0; i < (*d)->narrays; i++) free((*d)->arrays[i].values);
  free((*d)->arrays);
  free((*d)->points);
  free(*d);
  *d = NULL;
}
