/* test_io_vtk.c — ParaView writers and readers: .vti / .vtp written in both encodings
 * and read back bit for bit, the file headers checked by hand (independently of the
 * reader), a hand-written ascii file read, damaged files refused, .pvd collections, and a
 * .pvti assembled from its pieces. */
#define _POSIX_C_SOURCE 200809L
#include <float.h>
#include <stdint.h>

#include "sf_test.h"
#include "siloflow/vtk.h"
#include "test_io_util.h"

static char scratch[1024];

enum { NX = 7, NY = 5, NC = NX * NY };

static void make_fields(double *p, double *u, double *v, double *f) {
  for (int k = 0; k < NC; k++) {
    p[k] = 1000.0 + k / 3.0;
    u[k] = -0.5 + k * 0.01;
    v[k] = (k % 2 ? 1 : -1) * k / 11.0;
    f[k] = k / (double)NC;
  }
  f[0] = NAN;
  f[1] = -0.0;
  f[2] = DBL_MIN / 8; /* subnormal */
  f[3] = DBL_MAX;
}

static const sf_vtk_grid grid = {NX, NY, -0.25, 0.1, 0.05, 0.04};

static sf_status write_fields(const char *path, sf_vtk_encoding enc, double *p, double *u,
                              double *v, double *f, sf_error *err) {
  const sf_vtk_field fields[] = {
      {"p", 1, {p, NULL, NULL}},
      {"velocity", 2, {u, v, NULL}},
      {"f", 1, {f, NULL, NULL}},
  };
  return sf_vtk_write_image(path, &grid, fields, 3, enc, err);
}

static void check_image(sf_test *t, const char *path, const double *p, const double *u,
                        const double *v, const double *f) {
  sf_vtk_dataset *d = NULL;
  sf_error err;
  SF_CHECK_INT(t, sf_vtk_read(path, &d, &err), SF_OK);
  if (!d) {
    fprintf(stderr, "  %s\n", err.message);
    return;
  }
  SF_CHECK_INT(t, d->kind, SF_VTK_IMAGE_DATA);
  const int extent[6] = {0, NX, 0, NY, 0, 0};
  SF_CHECK(t, memcmp(d->extent, extent, sizeof extent) == 0);
  SF_CHECK(t, d->origin[0] == grid.x0 && d->origin[1] == grid.y0 && d->origin[2] == 0.0);
  SF_CHECK(t, d->spacing[0] == grid.dx && d->spacing[1] == grid.dy);
  SF_CHECK_INT(t, d->narrays, 3);
  const sf_vtk_array *ap = sf_vtk_dataset_array(d, "p");
  const sf_vtk_array *av = sf_vtk_dataset_array(d, "velocity");
  const sf_vtk_array *af = sf_vtk_dataset_array(d, "f");
  SF_CHECK(t, ap && av && af);
  if (!ap || !av || !af) {
    sf_vtk_dataset_destroy(&d);
    return;
  }
  SF_CHECK(t, ap->on_cells && ap->components == 1 && ap->ntuples == NC);
  SF_CHECK(t, tio_same_bits(ap->values, p, NC));
  SF_CHECK(t, tio_same_bits(af->values, f, NC));
  SF_CHECK_INT(t, av->components, 3);
  int exact = 0;
  for (int k = 0; k < NC; k++)
    exact += tio_same_bits(&av->values[3 * k], &u[k], 1) &&
             tio_same_bits(&av->values[3 * k + 1], &v[k], 1) && av->values[3 * k + 2] == 0.0;
  SF_CHECK_INT(t, exact, NC);
  sf_vtk_dataset_destroy(&d);
  SF_CHECK(t, d == NULL);
}

static void vti_round_trip_both_encodings(sf_test *t) {
  double p[NC], u[NC], v[NC], f[NC];
  make_fields(p, u, v, f);
  char path[2048];
  sf_error err;
  tio_path(path, sizeof path, scratch, "raw.vti");
  SF_CHECK_INT(t, write_fields(path, SF_VTK_RAW, p, u, v, f, &err), SF_OK);
  check_image(t, path, p, u, v, f);
  tio_path(path, sizeof path, scratch, "base64.vti");
  SF_CHECK_INT(t, write_fields(path, SF_VTK_BASE64, p, u, v, f, &err), SF_OK);
  check_image(t, path, p, u, v, f);
  char tmp[2100];
  snprintf(tmp, sizeof tmp, "%s.tmp", path);
  SF_CHECK(t, !tio_exists(tmp));
}

/* A base64 decoder written for the test (RFC 4648 alphabet), for one padded group run. */
static size_t test_b64(const char *s, size_t nchars, unsigned char *out) {
  static const char alphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  size_t n = 0;
  for (size_t i = 0; i + 4 <= nchars; i += 4) {
    unsigned bits = 0;
    int pad = 0;
    for (int j = 0; j < 4; j++) {
      const char *pos = strchr(alphabet, s[i + j]);
      if (s[i + j] == '=') pad++;
      bits = bits << 6 | (unsigned)(s[i + j] == '=' || !pos ? 0 : pos - alphabet);
    }
    out[n++] = (unsigned char)(bits >> 16);
    if (pad < 2) out[n++] = (unsigned char)(bits >> 8);
    if (pad < 1) out[n++] = (unsigned char)bits;
  }
  return n;
}

static void vti_headers_match_the_vtk_format(sf_test *t) {
  double p[NC], u[NC], v[NC], f[NC];
  make_fields(p, u, v, f);
  char path[2048];
  sf_error err;
  tio_path(path, sizeof path, scratch, "header.vti");
  SF_CHECK_INT(t, write_fields(path, SF_VTK_RAW, p, u, v, f, &err), SF_OK);
  size_t size = 0;
  char *text = tio_read(path, &size);
  if (!text) return;
  const uint16_t one = 1;
  const char *order = (*(const unsigned char *)&one == 1) ? "LittleEndian" : "BigEndian";
  char root[256];
  snprintf(root, sizeof root,
           "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"%s\" header_type=\"UInt64\">",
           order);
  SF_CHECK(t, strncmp(text, "<?xml version=\"1.0\"?>\n", 22) == 0);
  SF_CHECK(t, strstr(text, root) != NULL);
  SF_CHECK(t,
           strstr(text, "WholeExtent=\"0 7 0 5 0 0\"") && strstr(text, "Origin=\"-0.25 0.1 0\""));
  /* Appended block layout: '_' then [UInt64 nbytes][data] per array; offsets from '_'. */
  const char *appended = strstr(text, "<AppendedData encoding=\"raw\">");
  const char *underscore = appended ? strchr(appended, '_') : NULL;
  SF_CHECK(t, underscore != NULL);
  const char *second = strstr(text, "Name=\"velocity\"");
  const char *third = strstr(text, "Name=\"f\"");
  SF_CHECK(t,
           second && strstr(second, "offset=\"288\"") && strstr(second, "offset=\"288\"") < third);
  SF_CHECK(t, third && strstr(third, "offset=\"1136\"")); /* 288 + 8 + 35*3*8 */
  if (underscore) {
    const unsigned char *block = (const unsigned char *)underscore + 1;
    uint64_t nbytes;
    memcpy(&nbytes, block, 8);
    SF_CHECK(t, nbytes == NC * 8);
    SF_CHECK(t, memcmp(block + 8, p, NC * 8) == 0);
    memcpy(&nbytes, block + 288, 8);
    SF_CHECK(t, nbytes == NC * 3 * 8);
    double uvw[3];
    memcpy(uvw, block + 288 + 8 + 3 * 8 * 4, sizeof uvw); /* tuple 4 */
    SF_CHECK(t, uvw[0] == u[4] && uvw[1] == v[4] && uvw[2] == 0.0);
    const char *tail = (const char *)block + 1136 + 8 + NC * 8;
    SF_CHECK(
        t, (size_t)(tail - text) < size && strcmp(tail, "\n  </AppendedData>\n</VTKFile>\n") == 0);
  }
  free(text);

  /* Inline base64: 12 characters for the 8-byte header (VTK encodes it on its own),
   * then the data. */
  tio_path(path, sizeof path, scratch, "header64.vti");
  SF_CHECK_INT(t, write_fields(path, SF_VTK_BASE64, p, u, v, f, &err), SF_OK);
  text = tio_read(path, &size);
  if (!text) return;
  const char *array = strstr(text, "format=\"binary\">");
  SF_CHECK(t, array != NULL && strstr(text, "AppendedData") == NULL);
  if (array) {
    const char *data = array + strlen("format=\"binary\">");
    while (*data == ' ' || *data == '\n') data++;
    unsigned char decoded[NC * 8 + 8];
    SF_CHECK(t, test_b64(data, 12, decoded) == 8);
    uint64_t nbytes;
    memcpy(&nbytes, decoded, 8);
    SF_CHECK(t, nbytes == NC * 8);
    SF_CHECK(t, test_b64(data + 12, 4 * ((NC * 8 + 2) / 3), decoded) == NC * 8);
    SF_CHECK(t, memcmp(decoded, p, NC * 8) == 0);
  }
  free(text);
}

static void vtp_round_trip_both_encodings(sf_test *t) {
  enum { N = 50 };
  double x[N], y[N], r[N], vx[N], vy[N], w[N], contacts[N];
  for (int i = 0; i < N; i++) {
    x[i] = 0.01 * i + 1.0 / 3.0;
    y[i] = -0.002 * i * i;
    r[i] = 0.001 * (1 + i % 3) / 7.0;
    vx[i] = 0.1 + 0.2 * i;
    vy[i] = -(double)i / 9.0;
    w[i] = i * 3.14159;
    contacts[i] = i % 5;
  }
  const sf_vtk_field extra[] = {{"contacts", 1, {contacts, NULL, NULL}}};
  int64_t id[N];
  for (int i = 0; i < N; i++) id[i] = 1000000007LL * i; /* beyond 2^53 for large i: exact */
  const sf_vtk_particles particles = {N, x, y, NULL, r, vx, vy, NULL, w, extra, 1, id, NULL, NULL};
  const sf_vtk_encoding encodings[] = {SF_VTK_RAW, SF_VTK_BASE64};
  for (int e = 0; e < 2; e++) {
    char path[2048];
    sf_error err;
    tio_path(path, sizeof path, scratch, e ? "p64.vtp" : "praw.vtp");
    SF_CHECK_INT(t, sf_vtk_write_particles(path, &particles, encodings[e], &err), SF_OK);
    sf_vtk_dataset *d = NULL;
    SF_CHECK_INT(t, sf_vtk_read(path, &d, &err), SF_OK);
    if (!d) continue;
    SF_CHECK_INT(t, d->kind, SF_VTK_POLY_DATA);
    SF_CHECK_INT(t, d->npoints, N);
    int exact = 0;
    for (int i = 0; i < N; i++)
      exact +=
          d->points[3 * i] == x[i] && d->points[3 * i + 1] == y[i] && d->points[3 * i + 2] == 0;
    SF_CHECK_INT(t, exact, N);
    const sf_vtk_array *ar = sf_vtk_dataset_array(d, "radius");
    const sf_vtk_array *av = sf_vtk_dataset_array(d, "velocity");
    const sf_vtk_array *as = sf_vtk_dataset_array(d, "spin");
    const sf_vtk_array *ac = sf_vtk_dataset_array(d, "contacts");
    const sf_vtk_array *ai = sf_vtk_dataset_array(d, "id");
    SF_CHECK(t, ar && av && as && ac && ai);
    if (ai) {
      exact = 0;
      for (int i = 0; i < N; i++) exact += ai->values[i] == (double)id[i];
      SF_CHECK_INT(t, exact, N);
    }
    if (ar && av && as && ac) {
      SF_CHECK(t, !ar->on_cells && ar->ntuples == N && tio_same_bits(ar->values, r, N));
      SF_CHECK(t, tio_same_bits(as->values, w, N) && tio_same_bits(ac->values, contacts, N));
      SF_CHECK_INT(t, av->components, 3);
      exact = 0;
      for (int i = 0; i < N; i++)
        exact += av->values[3 * i] == vx[i] && av->values[3 * i + 1] == vy[i] &&
                 av->values[3 * i + 2] == 0;
      SF_CHECK_INT(t, exact, N);
    }
    sf_vtk_dataset_destroy(&d);
  }
  /* Spheres: the spin is a vector (spin_x, spin_y, spin), written with 3 components. */
  char path[2048];
  sf_error err;
  {
    double wx[N], wy[N];
    for (int i = 0; i < N; i++) {
      wx[i] = -0.5 * i;
      wy[i] = 1.0 / (i + 3.0);
    }
    const sf_vtk_particles spheres = {N, x, y, r, r, vx, vy, vy, w, NULL, 0, id, wx, wy};
    tio_path(path, sizeof path, scratch, "spheres.vtp");
    SF_CHECK_INT(t, sf_vtk_write_particles(path, &spheres, SF_VTK_RAW, &err), SF_OK);
    sf_vtk_dataset *d = NULL;
    SF_CHECK_INT(t, sf_vtk_read(path, &d, &err), SF_OK);
    const sf_vtk_array *as = d ? sf_vtk_dataset_array(d, "spin") : NULL;
    SF_CHECK(t, as && as->components == 3 && as->ntuples == N);
    if (as) {
      int exact = 0;
      for (int i = 0; i < N; i++)
        exact += as->values[3 * i] == wx[i] && as->values[3 * i + 1] == wy[i] &&
                 as->values[3 * i + 2] == w[i];
      SF_CHECK_INT(t, exact, N);
    }
    sf_vtk_dataset_destroy(&d);
  }
  /* No particles (all drained): still a valid file. */
  tio_path(path, sizeof path, scratch, "empty.vtp");
  const sf_vtk_particles none = {0,    NULL, NULL, NULL, NULL, NULL, NULL,
                                 NULL, NULL, NULL, 0,    NULL, NULL, NULL};
  SF_CHECK_INT(t, sf_vtk_write_particles(path, &none, SF_VTK_RAW, &err), SF_OK);
  sf_vtk_dataset *d = NULL;
  SF_CHECK_INT(t, sf_vtk_read(path, &d, &err), SF_OK);
  SF_CHECK(t, d && d->npoints == 0 && d->narrays == 0);
  sf_vtk_dataset_destroy(&d);
}

/* A 9-component tensor on an ImageData and line segments with cell data (force chains) come
 * back exactly: NumberOfComponents 9 in row order, 2 points per segment, one cell value per
 * segment, in both encodings. */
static void tensor_and_segments_round_trip(sf_test *t) {
  enum { TX = 3, TY = 2, TC = TX * TY, NS = 5 };
  double comp[9][TC];
  for (int c = 0; c < 9; c++)
    for (int k = 0; k < TC; k++) comp[c][k] = (c + 1) * 0.1 + k / 7.0;
  sf_vtk_field tensor = {"stress", 9, {NULL}};
  for (int c = 0; c < 9; c++) tensor.values[c] = comp[c];
  sf_vtk_grid tgrid = {TX, TY, 0.0, 0.0, 0.5, 0.25};
  double x0[NS], y0[NS], x1[NS], y1[NS], fn[NS], ft[NS];
  for (int k = 0; k < NS; k++) {
    x0[k] = k / 3.0;
    y0[k] = -k / 11.0;
    x1[k] = x0[k] + 0.1;
    y1[k] = y0[k] + 0.2 * k;
    fn[k] = 1.5 * k;
    ft[k] = -0.25 * k;
  }
  const sf_vtk_field cell[] = {{"normal_force", 1, {fn}}, {"tangential_force", 1, {ft}}};
  const sf_vtk_segments seg = {NS, x0, y0, x1, y1, cell, 2};
  const sf_vtk_encoding encodings[] = {SF_VTK_RAW, SF_VTK_BASE64};
  for (int e = 0; e < 2; e++) {
    char path[2048];
    sf_error err;
    tio_path(path, sizeof path, scratch, e ? "t64.vti" : "traw.vti");
    SF_CHECK_INT(t, sf_vtk_write_image(path, &tgrid, &tensor, 1, encodings[e], &err), SF_OK);
    sf_vtk_dataset *d = NULL;
    SF_CHECK_INT(t, sf_vtk_read(path, &d, &err), SF_OK);
    const sf_vtk_array *a = d ? sf_vtk_dataset_array(d, "stress") : NULL;
    SF_CHECK(t, a && a->on_cells && a->components == 9 && a->ntuples == TC);
    if (a) {
      int exact = 0;
      for (int k = 0; k < TC; k++)
        for (int c = 0; c < 9; c++) exact += a->values[9 * k + c] == comp[c][k];
      SF_CHECK_INT(t, exact, 9 * TC);
    }
    sf_vtk_dataset_destroy(&d);
    tio_path(path, sizeof path, scratch, e ? "s64.vtp" : "sraw.vtp");
    SF_CHECK_INT(t, sf_vtk_write_segments(path, &seg, encodings[e], &err), SF_OK);
    SF_CHECK_INT(t, sf_vtk_read(path, &d, &err), SF_OK);
    if (!d) continue;
    SF_CHECK_INT(t, d->npoints, 2 * NS);
    int exact = 0;
    for (int k = 0; k < NS; k++)
      exact += d->points[6 * k] == x0[k] && d->points[6 * k + 1] == y0[k] &&
               d->points[6 * k + 3] == x1[k] && d->points[6 * k + 4] == y1[k] &&
               d->points[6 * k + 2] == 0 && d->points[6 * k + 5] == 0;
    SF_CHECK_INT(t, exact, NS);
    const sf_vtk_array *an = sf_vtk_dataset_array(d, "normal_force"),
                       *at = sf_vtk_dataset_array(d, "tangential_force");
    SF_CHECK(t, an && at && an->on_cells && an->ntuples == NS && at->ntuples == NS);
    if (an && at)
      SF_CHECK(t, tio_same_bits(an->values, fn, NS) && tio_same_bits(at->values, ft, NS));
    sf_vtk_dataset_destroy(&d);
  }
  /* a 4-component array is neither a vector nor a tensor */
  char path[2048];
  sf_error err;
  tio_path(path, sizeof path, scratch, "bad.vti");
  tensor.components = 4;
  SF_CHECK_INT(t, sf_vtk_write_image(path, &tgrid, &tensor, 1, SF_VTK_RAW, &err), SF_ERR_INPUT);
}

/* An ascii ImageData file as ParaView's "Save Data" writes it (typed by hand here). */
static const char ascii_vti[] =
    "<?xml version=\"1.0\"?>\n"
    "<!-- written by hand -->\n"
    "<VTKFile type='ImageData' version='0.1' byte_order='LittleEndian'>\n"
    "  <ImageData WholeExtent=\"0 2 0 1 0 0\" Origin=\"1 2 0\" Spacing=\"0.5 0.25 1\">\n"
    "  <Piece Extent=\"0 2 0 1 0 0\">\n"
    "    <PointData Scalars=\"id\">\n"
    "      <DataArray type=\"Int32\" Name=\"id\" format=\"ascii\">0 1 2\n 3 4 5</DataArray>\n"
    "    </PointData>\n"
    "    <CellData>\n"
    "      <DataArray type=\"Float32\" Name=\"a &amp; b\" NumberOfComponents=\"2\" "
    "format=\"ascii\">\n"
    "        0.5 -1 2.25 1e3\n      </DataArray>\n"
    "    </CellData>\n"
    "  </Piece>\n  </ImageData>\n</VTKFile>\n";

static void vtk_reads_a_hand_written_ascii_file(sf_test *t) {
  char path[2048];
  sf_error err;
  tio_path(path, sizeof path, scratch, "ascii.vti");
  SF_CHECK(t, tio_write(path, ascii_vti, strlen(ascii_vti)));
  sf_vtk_dataset *d = NULL;
  SF_CHECK_INT(t, sf_vtk_read(path, &d, &err), SF_OK);
  if (!d) {
    fprintf(stderr, "  %s\n", err.message);
    return;
  }
  SF_CHECK(t, d->origin[0] == 1 && d->spacing[1] == 0.25 && d->npoints == 6);
  const sf_vtk_array *id = sf_vtk_dataset_array(d, "id");
  const sf_vtk_array *ab = sf_vtk_dataset_array(d, "a & b");
  SF_CHECK(t, id && !id->on_cells && id->ntuples == 6 && id->values[5] == 5);
  SF_CHECK(t, ab && ab->on_cells && ab->ntuples == 2 && ab->components == 2);
  if (ab)
    SF_CHECK(t, ab->values[0] == 0.5 && ab->values[1] == -1 && ab->values[2] == 2.25 &&
                    ab->values[3] == 1000);
  sf_vtk_dataset_destroy(&d);
}

static sf_status read_text(const char *path, const char *text, size_t n) {
  if (!tio_write(path, text, n)) return SF_ERR_INTERRUPTED;
  sf_vtk_dataset *d = NULL;
  sf_error err;
  sf_status s = sf_vtk_read(path, &d, &err);
  sf_vtk_dataset_destroy(&d);
  return s;
}

static void vtk_reader_refuses_damaged_files(sf_test *t) {
  double p[NC], u[NC], v[NC], f[NC];
  make_fields(p, u, v, f);
  char path[2048], bad[2048];
  sf_error err;
  sf_vtk_dataset *d = NULL;
  tio_path(bad, sizeof bad, scratch, "bad.vti");
  SF_CHECK_INT(t, sf_vtk_read(bad, &d, &err), SF_ERR_IO); /* missing */
  SF_CHECK(t, d == NULL && strstr(err.message, bad));
  tio_path(path, sizeof path, scratch, "good.vti");
  SF_CHECK_INT(t, write_fields(path, SF_VTK_RAW, p, u, v, f, &err), SF_OK);
  size_t size = 0;
  char *text = tio_read(path, &size);
  if (!text) return;
  for (size_t cut = 100; cut < size; cut += size / 7)
    SF_CHECK_INT(t, read_text(bad, text, cut), SF_ERR_IO);
  /* A byte count that disagrees with the grid. */
  char *copy = malloc(size + 1);
  memcpy(copy, text, size + 1);
  char *block = strchr(strstr(copy, "<AppendedData"), '_') + 1;
  block[0] ^= 8;
  SF_CHECK_INT(t, read_text(bad, copy, size), SF_ERR_IO);
  /* Unbalanced markup. */
  memcpy(copy, text, size + 1);
  memcpy(strstr(copy, "</CellData>"), "</CellDatx>", 11);
  SF_CHECK_INT(t, read_text(bad, copy, size), SF_ERR_IO);
  memcpy(copy, text, size + 1);
  memcpy(strstr(copy, "</ImageData>"), "            ", 12); /* ImageData never closed */
  SF_CHECK_INT(t, read_text(bad, copy, size), SF_ERR_IO);
  SF_CHECK_INT(t, read_text(bad, "<VTKFile type=\"ImageData\"", 25), SF_ERR_IO);
  SF_CHECK_INT(t, read_text(bad, "not xml at all", 14), SF_ERR_IO);
  SF_CHECK_INT(t, read_text(bad, "<VTKFile type=\"UnstructuredGrid\"></VTKFile>", 43),
               SF_ERR_UNSUPPORTED);
  free(copy);
  free(text);
}

/* Two pieces of a 3D grid (x split at 3 of 7 cells) assemble into the whole grid's cells; a
 * .pvti whose pieces overlap, or that names a missing piece, is refused. */
static void pvti_assembles_its_pieces(sf_test *t) {
  enum { N0 = 7, N1 = 3, N2 = 2 };
  const int cut = 3;
  sf_vtk_box boxes[2];
  double values[2][N0 * N1 * N2];
  for (int r = 0; r < 2; r++) {
    boxes[r] = (sf_vtk_box){.dim = 3,
                            .n = {N0, N1, N2},
                            .start = {r ? cut : 0, 0, 0},
                            .count = {r ? N0 - cut : cut, N1, N2},
                            .origin = {1.0, -2.0, 0.5},
                            .spacing = {0.5, 0.25, 2.0}};
    int q = 0;
    for (int k = 0; k < N2; k++)
      for (int j = 0; j < N1; j++)
        for (int i = boxes[r].start[0]; i < boxes[r].start[0] + boxes[r].count[0]; i++)
          values[r][q++] = i + 10.0 * j + 100.0 * k; /* the cell's whole-grid index */
  }
  char path[2048], piece[2][2048];
  const char *files[2] = {"piece_a.vti", "piece_b.vti"};
  sf_error err;
  for (int r = 0; r < 2; r++) {
    tio_path(piece[r], sizeof piece[r], scratch, files[r]);
    const sf_vtk_field f = {.name = "p", .components = 1, .values = {values[r]}};
    SF_CHECK_INT(t, sf_vtk_write_image_piece(piece[r], &boxes[r], &f, 1, SF_VTK_BASE64, &err),
                 SF_OK);
  }
  const sf_vtk_field meta = {.name = "p", .components = 1};
  tio_path(path, sizeof path, scratch, "whole.pvti");
  SF_CHECK_INT(t, sf_vtk_write_pimage(path, boxes, files, 2, &meta, 1, &err), SF_OK);
  sf_vtk_dataset *d = NULL;
  SF_CHECK_INT(t, sf_vtk_read(path, &d, &err), SF_OK);
  const sf_vtk_array *a = d ? sf_vtk_dataset_array(d, "p") : NULL;
  SF_CHECK(t, a != NULL && a->ntuples == N0 * N1 * N2);
  if (a) {
    const int ext[6] = {0, N0, 0, N1, 0, N2};
    SF_CHECK(t, memcmp(d->extent, ext, sizeof ext) == 0);
    SF_CHECK(t, d->origin[1] == -2.0 && d->spacing[2] == 2.0);
    int wrong = 0;
    for (int c = 0; c < N0 * N1 * N2; c++)
      wrong += a->values[c] != (c % N0) + 10.0 * (c / N0 % N1) + 100.0 * (c / (N0 * N1));
    SF_CHECK_INT(t, wrong, 0);
  }
  sf_vtk_dataset_destroy(&d);
  sf_vtk_box overlap[2] = {boxes[0], boxes[0]}; /* the first piece twice */
  const char *twice[2] = {files[0], files[0]};
  SF_CHECK_INT(t, sf_vtk_write_pimage(path, overlap, twice, 2, &meta, 1, &err), SF_OK);
  SF_CHECK_INT(t, sf_vtk_read(path, &d, &err), SF_ERR_IO);
  SF_CHECK(t, strstr(err.message, "in 2 pieces") || strstr(err.message, "in 0 pieces"));
  const char *missing[2] = {files[0], "no_such_piece.vti"};
  SF_CHECK_INT(t, sf_vtk_write_pimage(path, boxes, missing, 2, &meta, 1, &err), SF_OK);
  SF_CHECK_INT(t, sf_vtk_read(path, &d, &err), SF_ERR_IO);
  SF_CHECK(t, strstr(err.message, "no_such_piece.vti") != NULL);
}

static void pvd_lists_snapshots_in_time(sf_test *t) {
  char path[2048];
  sf_error err;
  tio_path(path, sizeof path, scratch, "fields.pvd");
  sf_pvd *pvd = NULL;
  SF_CHECK_INT(t, sf_pvd_open(&pvd, path, true, &err), SF_OK); /* missing file: empty */
  if (!pvd) return;
  SF_CHECK_INT(t, sf_pvd_count(pvd), 0);
  SF_CHECK_INT(t, sf_pvd_add(pvd, 0.0, "fields/fields_000000.vti", &err), SF_OK);
  SF_CHECK_INT(t, sf_pvd_add(pvd, 0.1 + 0.2, "fields/a&b <1>.vti", &err), SF_OK);
  SF_CHECK_INT(t, sf_pvd_add(pvd, 0.5, "fields/fields_000002.vti", &err), SF_OK);
  SF_CHECK_INT(t, sf_pvd_add(pvd, NAN, "x.vti", &err), SF_ERR_INPUT);
  sf_pvd_destroy(&pvd);
  SF_CHECK(t, pvd == NULL);
  char *text = tio_read(path, NULL);
  SF_CHECK(t, text && strstr(text, "<VTKFile type=\"Collection\"") &&
                  strstr(text, "a&amp;b &lt;1&gt;.vti"));
  free(text);
  /* Resume: the entries come back exactly; a snapshot at an earlier time replaces the later ones.
   */
  SF_CHECK_INT(t, sf_pvd_open(&pvd, path, true, &err), SF_OK);
  if (!pvd) return;
  SF_CHECK_INT(t, sf_pvd_count(pvd), 3);
  double want = 0.1 + 0.2, got = sf_pvd_time(pvd, 1);
  SF_CHECK(t, tio_same_bits(&got, &want, 1));
  SF_CHECK(t, strcmp(sf_pvd_file(pvd, 1), "fields/a&b <1>.vti") == 0);
  SF_CHECK_INT(t, sf_pvd_add(pvd, 0.4, "fields/fields_000002.vti", &err), SF_OK);
  SF_CHECK_INT(t, sf_pvd_count(pvd), 3);
  SF_CHECK(t, sf_pvd_time(pvd, 2) == 0.4);
  /* 0.3 < 0.1 + 0.2 = 0.30000000000000004: it replaces that entry and the one at 0.4. */
  SF_CHECK_INT(t, sf_pvd_add(pvd, 0.3, "fields/again.vti", &err), SF_OK);
  SF_CHECK_INT(t, sf_pvd_count(pvd), 2);
  sf_pvd_destroy(&pvd);
  SF_CHECK_INT(t, sf_pvd_open(&pvd, path, true, &err), SF_OK);
  SF_CHECK(t,
           pvd && sf_pvd_count(pvd) == 2 && strcmp(sf_pvd_file(pvd, 1), "fields/again.vti") == 0);
  SF_CHECK(t, pvd && sf_pvd_time(pvd, 1) == 0.3);
  sf_pvd_destroy(&pvd);
  /* A fresh (not resumed) collection starts empty and overwrites the file. */
  SF_CHECK_INT(t, sf_pvd_open(&pvd, path, false, &err), SF_OK);
  SF_CHECK_INT(t, sf_pvd_add(pvd, 1.0, "fields/new.vti", &err), SF_OK);
  sf_pvd_destroy(&pvd);
  SF_CHECK_INT(t, sf_pvd_open(&pvd, path, true, &err), SF_OK);
  SF_CHECK(t, pvd && sf_pvd_count(pvd) == 1);
  sf_pvd_destroy(&pvd);
  /* A file that is not a collection is refused on resume. */
  SF_CHECK(t, tio_write(path, "<VTKFile><Other/></VTKFile>", 27));
  SF_CHECK_INT(t, sf_pvd_open(&pvd, path, true, &err), SF_ERR_IO);
  SF_CHECK(t, pvd == NULL);
}

int main(int argc, char **argv) {
  if (!tio_scratch("sf_test_io_vtk", scratch, sizeof scratch)) return 1;
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(vti_round_trip_both_encodings),
      SF_TEST_ENTRY(vti_headers_match_the_vtk_format),
      SF_TEST_ENTRY(vtp_round_trip_both_encodings),
      SF_TEST_ENTRY(tensor_and_segments_round_trip),
      SF_TEST_ENTRY(vtk_reads_a_hand_written_ascii_file),
      SF_TEST_ENTRY(vtk_reader_refuses_damaged_files),
      SF_TEST_ENTRY(pvd_lists_snapshots_in_time),
      SF_TEST_ENTRY(pvti_assembles_its_pieces),
  };
  int rc = sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
  tio_remove_tree(scratch);
  return rc;
}
