/* run_spheres_diag.c — slab fields, outlet profiles, free surface and stagnant zone of the 3D
 * sphere run (run_spheres_diag.h; the model: Zhou, Lagrée, Popinet, Ruyer & Aussillous,
 * J. Fluid Mech. 829 (2017) 459–485). */
#define _POSIX_C_SOURCE 200809L
#include "run/run_spheres_diag.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/rundir.h"
#include "run/flow_field.h"
#include "run/run_rows.h"
#include "siloflow/coarse_grain3d.h"
#include "siloflow/csv.h"
#include "siloflow/diagnostics.h"
#include "siloflow/geometry.h"
#include "siloflow/vtk.h"

enum { SLAB_MID, SLAB_FRONT, SLAB_AVG, NSLABS };
static const char *const slab_suffix[NSLABS] = {"mid", "front", "avg"};
enum { FIELD_ARRAYS = 24 }; /* phi, u, v, w, speed, p, kin[6], con[6], stress[6] */

struct sf_sphere_diag {
  const sf_case *c;
  sf_sphere_silo *silo;
  sf_spheres *world;
  char dir[SF_PATH_MAX];
  double phi_b, dt, x_out;
  bool cylinder; /* the cylindrical silo (geometry.shape = cyl) */
  sf_cg3_grid grid[NSLABS];
  size_t nc;
  double *sums;                 /* SF_CG3_WIDTH nc per slab */
  double *end, *branch, *force; /* 3 per contact of the world's capacity */
  int ccap;
  double *imp0;             /* 3 per contact: the warm-start impulses (the opening) */
  bool stepped;             /* a discharge step since this process started */
  sf_window_acc *field_acc; /* mid and avg sums */
  sf_cg3_window prof, map;  /* the outlet bins: over y, and over (y, z) */
  size_t out_width;         /* profile, map, 1 (mass rate outside the bins) */
  double *out_buf;
  sf_window_acc *out_acc;
  int64_t snap_index;
  double next_snap;
  sf_pvd *fields_pvd;
  int64_t surface_index, nsurface, surface_cap;
  double *surface_rows, *top, *fill;
  sf_csv *surface_csv;
};

static sf_status join(char *out, const sf_sphere_diag *d, const char *name, sf_error *err) {
  return sf_path_join(out, SF_PATH_MAX, d->dir, name, err);
}

static sf_cg3_spheres bodies(sf_sphere_diag *d) {
  const sf_spheres_bodies b = sf_spheres_get_bodies(d->world);
  return (sf_cg3_spheres){b.n, b.x, b.v, b.r};
}

double sf_sphere_diag_box_fraction(sf_sphere_silo *silo, double x0, double x1, double y0,
                                   double y1) {
  const double W = sf_sphere_silo_get_params(silo)->geometry.W;
  const sf_spheres_bodies b = sf_spheres_get_bodies(sf_sphere_silo_world(silo));
  const double lo[3] = {x0, y0, 0.0}, hi[3] = {x1, y1, W};
  double volume = 0.0;
  for (int k = 0; k < b.n; k++) volume += sf_cg3_sphere_box_volume(b.x + 3 * k, b.r[k], lo, hi);
  return volume / ((x1 - x0) * (y1 - y0) * W);
}

/* Before the first step of this process (the opening) the world holds its warm-start list
 * only, the same whether it deposited, read the packing cache or a checkpoint (a world read
 * back has no contacts of a last step): the contacts are then that list's, the sphere pairs
 * with the normal along their centres (the list keeps no frame; the wall contacts, whose
 * normals it does not keep either, are left out of the stress), the impulses r_n n + r_t. */
static int opening_contacts(sf_sphere_diag *d, sf_spheres_contacts *sc) {
  const sf_spheres_state_view v = sf_spheres_state(d->world);
  const int n = v.ncontacts <= d->ccap ? v.ncontacts : d->ccap;
  int m = 0;
  for (int q = 0; q < n; q++) {
    d->imp0[3 * q] = v.rn[q];
    d->imp0[3 * q + 1] = d->imp0[3 * q + 2] = 0.0;
    const int i = v.body_i[q], j = v.body_j[q];
    if (j < 0 || !(v.rn[q] > 0.0)) continue;
    double e[3], len = 0.0;
    for (int a = 0; a < 3; a++) {
      e[a] = v.x[3 * i + a] - v.x[3 * j + a];
      len += e[a] * e[a];
    }
    len = sqrt(len);
    if (!(len > 0.0)) continue;
    for (int a = 0; a < 3; a++) {
      d->end[3 * m + a] = v.x[3 * i + a];
      d->branch[3 * m + a] = e[a];
      d->force[3 * m + a] = (v.rn[q] * e[a] / len + v.rt[3 * q + a]) / d->dt;
    }
    m++;
  }
  /* for the surface: the pairs and walls with their normal impulses */
  *sc = (sf_spheres_contacts){n, v.body_i, v.body_j, NULL, NULL, d->imp0};
  return m;
}

/* The contacts of the world's last step as branches (coarse_grain3d.h). */
static sf_cg3_contacts contacts(sf_sphere_diag *d) {
  if (!d->stepped) {
    sf_spheres_contacts sc;
    const int m = opening_contacts(d, &sc);
    return (sf_cg3_contacts){m, d->end, d->branch, d->force};
  }
  const sf_spheres_contacts sc = sf_spheres_get_contacts(d->world);
  const sf_spheres_bodies b = sf_spheres_get_bodies(d->world);
  const int n = sc.n <= d->ccap ? sc.n : d->ccap;
  const sf_spheres_contacts cut = {n, sc.body_i, sc.body_j, sc.frame, sc.gap, sc.imp};
  const int m = sf_cg3_contacts_of_step(&cut, b.x, b.r, d->dt, d->end, d->branch, d->force);
  return (sf_cg3_contacts){m, d->end, d->branch, d->force};
}

/* ---- creation, state ------------------------------------------------------------------- */

void sf_sphere_diag_destroy(sf_sphere_diag **dp) {
  sf_sphere_diag *d = *dp;
  if (!d) return;
  sf_error e;
  sf_csv_close(&d->surface_csv, &e);
  sf_pvd_destroy(&d->fields_pvd);
  sf_window_acc_destroy(&d->field_acc);
  sf_window_acc_destroy(&d->out_acc);
  free(d->sums);
  free(d->end);
  free(d->imp0);
  free(d->out_buf);
  free(d->surface_rows);
  free(d->top);
  free(d);
  *dp = NULL;
}

/* The window sums, indices and surface rows of a checkpoint (as written below). */
static sf_status read_state(sf_sphere_diag *d, const char *path, sf_error *err) {
  sf_checkpoint_reader *cr = NULL;
  sf_status s = sf_checkpoint_open(&cr, path, err);
  if (s != SF_OK) return s;
  const size_t nin = SF_SPHERE_INTERVALS;
  size_t fl = 0, ol = 0, sl = 0;
  if ((s = sf_checkpoint_length(cr, "cg3/field_sums", &fl, err)) ||
      (s = sf_checkpoint_length(cr, "cg3/outlet_sums", &ol, err)) ||
      (s = sf_checkpoint_length(cr, "cg3/surface_rows", &sl, err)) ||
      (s = sf_checkpoint_get_int64(cr, "cg3/snap_index", &d->snap_index, err)) ||
      (s = sf_checkpoint_get_double(cr, "cg3/next_snap", &d->next_snap, err)) ||
      (s = sf_checkpoint_get_int64(cr, "cg3/surface_index", &d->surface_index, err))) {
    sf_checkpoint_close(&cr);
    return s;
  }
  if (fl != nin * d->field_acc->width || ol != nin * d->out_acc->width ||
      sl % SF_SURFACE_COLS != 0 || sl / SF_SURFACE_COLS > (size_t)d->surface_cap ||
      d->snap_index < 0 || d->surface_index < 0 || !isfinite(d->next_snap)) {
    sf_checkpoint_close(&cr);
    return sf_error_set(err, SF_ERR_IO,
                        "%s: the field, outlet or surface sums do not fit this case (corrupt "
                        "checkpoint, or one of another case)",
                        path);
  }
  d->nsurface = (int64_t)(sl / SF_SURFACE_COLS);
  s = sf_checkpoint_read_double(cr, "cg3/field_sums", d->field_acc->sums, fl, err);
  if (s == SF_OK)
    s = sf_checkpoint_read_double(cr, "cg3/field_covered", d->field_acc->covered, nin, err);
  if (s == SF_OK) s = sf_checkpoint_read_double(cr, "cg3/outlet_sums", d->out_acc->sums, ol, err);
  if (s == SF_OK)
    s = sf_checkpoint_read_double(cr, "cg3/outlet_covered", d->out_acc->covered, nin, err);
  if (s == SF_OK && sl > 0)
    s = sf_checkpoint_read_double(cr, "cg3/surface_rows", d->surface_rows, sl, err);
  sf_checkpoint_close(&cr);
  return s;
}

sf_status sf_sphere_diag_write_state(sf_sphere_diag *d, sf_checkpoint_writer *w, sf_error *err) {
  const size_t nin = SF_SPHERE_INTERVALS;
  sf_status s = SF_OK;
  if (d->surface_csv && (s = sf_csv_flush(d->surface_csv, err)) != SF_OK) return s;
  if ((s = sf_checkpoint_write_double(w, "cg3/field_sums", d->field_acc->sums,
                                      nin * d->field_acc->width, err)) ||
      (s = sf_checkpoint_write_double(w, "cg3/field_covered", d->field_acc->covered, nin, err)) ||
      (s = sf_checkpoint_write_double(w, "cg3/outlet_sums", d->out_acc->sums,
                                      nin * d->out_acc->width, err)) ||
      (s = sf_checkpoint_write_double(w, "cg3/outlet_covered", d->out_acc->covered, nin, err)) ||
      (s = sf_checkpoint_write_double(w, "cg3/surface_rows", d->surface_rows,
                                      (size_t)d->nsurface * SF_SURFACE_COLS, err)) ||
      (s = sf_checkpoint_set_int64(w, "cg3/snap_index", d->snap_index, err)) ||
      (s = sf_checkpoint_set_double(w, "cg3/next_snap", d->next_snap, err)) ||
      (s = sf_checkpoint_set_int64(w, "cg3/surface_index", d->surface_index, err)))
    return s;
  return SF_OK;
}

sf_status sf_sphere_diag_create(sf_sphere_diag **out, const sf_case *c, sf_sphere_silo *silo,
                                const char *dir, double column_top, double phi_b, int64_t steps,
                                double T, const char *checkpoint, sf_error *err) {
  *out = NULL;
  sf_sphere_diag *d = calloc(1, sizeof *d);
  if (!d) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  const sf_sphere_silo_params *p = sf_sphere_silo_get_params(silo);
  const double L = p->geometry.L, W = p->geometry.W, dg = p->d;
  d->c = c;
  d->silo = silo;
  d->world = sf_sphere_silo_world(silo);
  snprintf(d->dir, sizeof d->dir, "%s", dir);
  d->phi_b = phi_b;
  d->dt = p->dt;
  d->x_out = sf_sphere_silo_x_out(silo);
  const int nx = (int)fmax(2.0, round(L / dg));
  const double h = L / nx;
  const int ny = (int)fmax(2.0, ceil(column_top * 1.05 / h));
  /* The cylinder (axis at x = z = L/2, window centred on +x): its depth across z is the
   * diameter L; the mid-plane is the vertical plane through the axis and the window's centre,
   * and the "front" slab the band of the window's chord, the grains in front of the window. */
  d->cylinder = p->geometry.shape == SF_SILO_CYL;
  const double depth = d->cylinder ? L : W;
  const double chord = d->cylinder ? L * sin(fmin(0.5 * W / (0.5 * L), 0.5 * acos(-1.0))) : 0.0;
  const double slab[NSLABS][2] = {
      {0.5 * depth - 0.5 * dg, 0.5 * depth + 0.5 * dg},
      {d->cylinder ? 0.5 * (L - chord) : 0.0, d->cylinder ? 0.5 * (L + chord) : 0.5 * dg},
      {0.0, depth}};
  for (int k = 0; k < NSLABS; k++)
    d->grid[k] = (sf_cg3_grid){2, nx, ny, 0.0, 0.0, h, h, slab[k][0], slab[k][1]};
  d->nc = (size_t)nx * ny;
  d->ccap = sf_spheres_contact_capacity(d->world);
  const int bins = c->output.outlet_bins;
  const int nz = (int)fmax(1.0, round(W / dg));
  /* the window's second coordinate: z across the thin silo's thickness, or the arc length
   * s = R phi on the cylinder's inner face from the window's centre line (s in [-W/2, W/2]) */
  const double wz0 = d->cylinder ? -0.5 * W : 0.0;
  d->prof = (sf_cg3_window){bins, 1, c->orifice.y0, c->orifice.D, wz0, W};
  d->map = (sf_cg3_window){bins, nz, c->orifice.y0, c->orifice.D, wz0, W};
  d->out_width = (size_t)SF_CG3_OUT_WIDTH * bins * (1 + nz) + 1;
  const double s_int = c->output.surface_interval;
  const int64_t profiles =
      s_int > 0.0 ? (int64_t)fmin((double)(steps + 1), floor(T / s_int) + 2.0) : 0;
  d->surface_cap = profiles * nx;
  d->sums = malloc((size_t)SF_CG3_WIDTH * NSLABS * d->nc * sizeof(double));
  d->end = malloc((9 * (size_t)d->ccap + 1) * sizeof(double));
  d->imp0 = malloc((3 * (size_t)d->ccap + 1) * sizeof(double));
  d->out_buf = malloc(d->out_width * sizeof(double));
  d->surface_rows = malloc(((size_t)d->surface_cap * SF_SURFACE_COLS + 1) * sizeof(double));
  d->top = malloc(2 * (size_t)nx * sizeof(double));
  sf_status s = SF_OK;
  if (!d->sums || !d->end || !d->imp0 || !d->out_buf || !d->surface_rows || !d->top) {
    s = sf_error_set(err, SF_ERR_NOMEM, "out of memory for the run's diagnostics");
    goto fail;
  }
  d->branch = d->end + 3 * (size_t)d->ccap;
  d->force = d->branch + 3 * (size_t)d->ccap;
  d->fill = d->top + nx;
  if ((s = sf_window_acc_create(&d->field_acc, SF_SPHERE_INTERVALS, 0.0, T,
                                2 * (size_t)SF_CG3_WIDTH * d->nc, err)) != SF_OK ||
      (s = sf_window_acc_create(&d->out_acc, SF_SPHERE_INTERVALS, 0.0, T, d->out_width, err)) !=
          SF_OK)
    goto fail;
  const bool resume = checkpoint != NULL;
  if (resume && (s = read_state(d, checkpoint, err)) != SF_OK) goto fail;
  char path[SF_PATH_MAX];
  if ((c->output.field_interval > 0.0 &&
       ((s = sf_rundir_subdir(d->dir, "fields", NULL, 0, err)) != SF_OK ||
        (s = join(path, d, "fields.pvd", err)) != SF_OK ||
        (s = sf_pvd_open(&d->fields_pvd, path, resume, err)) != SF_OK)) ||
      (s_int > 0.0 &&
       (s = sf_run_rows_rewrite(d->dir, "surface.csv", sf_surface_header, d->surface_rows,
                                d->nsurface, SF_SURFACE_COLS, &d->surface_csv, err)) != SF_OK))
    goto fail;
  *out = d;
  return SF_OK;
fail:
  sf_sphere_diag_destroy(&d);
  return s;
}

/* ---- during the run -------------------------------------------------------------------- */

void sf_sphere_diag_after_step(sf_sphere_diag *d, const sf_sphere_silo_step_info *si, double t0,
                               double t1, int64_t step) {
  d->stepped = true;
  memset(d->out_buf, 0, d->out_width * sizeof(double));
  double *prof = d->out_buf, *map = prof + (size_t)SF_CG3_OUT_WIDTH * d->prof.ny;
  double *outside = d->out_buf + d->out_width - 1;
  const double rate = 1.0 / (t1 - t0);
  for (int k = 0; k < si->spheres_out; k++) {
    const sf_sphere_silo_exit *e = &si->exits[k];
    double y, z;
    if (d->cylinder) {
      /* the cylinder: the height and the arc position s = R phi of the centre as it left
       * (beyond the tube's outer face; the angle changes little over the last step) */
      const double R = 0.5 * sf_sphere_silo_get_params(d->silo)->geometry.L;
      y = e->x[1];
      z = R * atan2(e->x[2] - R, e->x[0] - R);
    } else {
      /* the centre on x = x_out: back along the velocity, by at most the step */
      const double back = e->v[0] > 0.0 ? fmin((e->x[0] - d->x_out) / e->v[0], t1 - t0) : 0.0;
      y = e->x[1] - back * e->v[1];
      z = e->x[2] - back * e->v[2];
    }
    const double m = e->m * rate, v[3] = {e->v[0], e->v[1], e->v[2]};
    if (!sf_cg3_outlet_add(&d->prof, y, z, m, v, prof)) *outside += m;
    sf_cg3_outlet_add(&d->map, y, z, m, v, map);
  }
  sf_window_acc_add(d->out_acc, t0, t1, d->out_buf);
  if (step % SF_SPHERE_FIELD_EVERY == 0) {
    const sf_cg3_spheres b = bodies(d);
    const sf_cg3_contacts cc = contacts(d);
    const size_t w = (size_t)SF_CG3_WIDTH * d->nc;
    sf_cg3_sample(&d->grid[SLAB_MID], &b, &cc, d->sums);
    sf_cg3_sample(&d->grid[SLAB_AVG], &b, &cc, d->sums + w);
    sf_window_acc_add(d->field_acc, t1 - SF_SPHERE_FIELD_EVERY * (t1 - t0), t1, d->sums);
  }
}

/* The fields of each slab's sums and their .vti arrays, named per slab. */
typedef struct slab_arrays {
  double *mem;
  sf_cg3_fields f[NSLABS];
  const double *t9[NSLABS][9];
  char names[NSLABS][5][24];
} slab_arrays;

static sf_status slab_arrays_make(slab_arrays *a, const sf_sphere_diag *d, const int *slabs,
                                  const double *const *sums, int n, sf_error *err) {
  a->mem = malloc((size_t)FIELD_ARRAYS * n * d->nc * sizeof(double));
  if (!a->mem) return sf_error_set(err, SF_ERR_NOMEM, "out of memory for the fields");
  for (int k = 0; k < n; k++) {
    double *m = a->mem + (size_t)FIELD_ARRAYS * k * d->nc;
    sf_cg3_fields *f = &a->f[k];
    double **slot[] = {&f->phi, &f->u, &f->v, &f->w, &f->speed, &f->p};
    for (size_t q = 0; q < sizeof slot / sizeof slot[0]; q++) *slot[q] = m + q * d->nc;
    for (int t = 0; t < 6; t++) {
      f->kin[t] = m + (6 + t) * d->nc;
      f->con[t] = m + (12 + t) * d->nc;
      f->stress[t] = m + (18 + t) * d->nc;
    }
    sf_cg3_fields_from_sums(&d->grid[slabs[k]], d->c->material.rho_p, sums[k], f);
    /* xx xy xz / yx yy yz / zx zy zz from xx, xy, xz, yy, yz, zz */
    static const int full[9] = {0, 1, 2, 1, 3, 4, 2, 4, 5};
    for (int q = 0; q < 9; q++) a->t9[k][q] = f->stress[full[q]];
    static const char *const base[5] = {"phi", "velocity", "speed", "p", "stress"};
    for (int q = 0; q < 5; q++)
      snprintf(a->names[k][q], sizeof a->names[k][q], "%s_%s", base[q], slab_suffix[slabs[k]]);
  }
  return SF_OK;
}

static sf_status write_vti(sf_sphere_diag *d, const char *rel, const slab_arrays *a, int n,
                           sf_error *err) {
  const sf_cg3_grid *g = &d->grid[0];
  const sf_vtk_grid grid = {g->n1, g->n2, g->lo1, g->lo2, g->h1, g->h2};
  sf_vtk_field fields[5 * NSLABS];
  for (int k = 0; k < n; k++) {
    const sf_cg3_fields *f = &a->f[k];
    fields[5 * k] = (sf_vtk_field){a->names[k][0], 1, {f->phi}};
    fields[5 * k + 1] = (sf_vtk_field){a->names[k][1], 3, {f->u, f->v, f->w}};
    fields[5 * k + 2] = (sf_vtk_field){a->names[k][2], 1, {f->speed}};
    fields[5 * k + 3] = (sf_vtk_field){a->names[k][3], 1, {f->p}};
    fields[5 * k + 4] = (sf_vtk_field){a->names[k][4], 9, {NULL}};
    for (int q = 0; q < 9; q++) fields[5 * k + 4].values[q] = a->t9[k][q];
  }
  char path[SF_PATH_MAX];
  sf_status s = join(path, d, rel, err);
  if (s == SF_OK) s = sf_vtk_write_image(path, &grid, fields, 5 * (size_t)n, SF_VTK_RAW, err);
  return s;
}

/* fields/fields_N.vti: the three slabs of this configuration. */
static sf_status write_snapshot(sf_sphere_diag *d, double t, sf_error *err) {
  const sf_cg3_spheres b = bodies(d);
  const sf_cg3_contacts cc = contacts(d);
  const size_t w = (size_t)SF_CG3_WIDTH * d->nc;
  const int slabs[NSLABS] = {SLAB_MID, SLAB_FRONT, SLAB_AVG};
  const double *sums[NSLABS];
  for (int k = 0; k < NSLABS; k++) {
    sf_cg3_sample(&d->grid[k], &b, &cc, d->sums + k * w);
    sums[k] = d->sums + k * w;
  }
  slab_arrays a;
  sf_status s = slab_arrays_make(&a, d, slabs, sums, NSLABS, err);
  if (s != SF_OK) return s;
  char rel[96];
  snprintf(rel, sizeof rel, "fields/fields_%06lld.vti", (long long)d->snap_index);
  if ((s = write_vti(d, rel, &a, NSLABS, err)) == SF_OK &&
      (s = sf_pvd_add(d->fields_pvd, t, rel, err)) == SF_OK)
    d->snap_index++;
  free(a.mem);
  return s;
}

/* A surface profile (surface.csv): over round(L / d) strips of the whole thickness, the top of
 * the loaded spheres and the fill height at phi_b (coarse_grain3d.h, sf_cg3_surface). */
static sf_status write_surface(sf_sphere_diag *d, double t, sf_error *err) {
  const sf_cg3_spheres b = bodies(d);
  sf_spheres_contacts sc = sf_spheres_get_contacts(d->world);
  if (!d->stepped) opening_contacts(d, &sc);
  const sf_cg3_grid *g = &d->grid[SLAB_AVG];
  const double W = g->slab_hi;
  sf_cg3_surface(&b, &sc, g->n1, g->lo1, g->h1, 1, 0.0, W, d->phi_b, d->top, d->fill);
  sf_status s =
      sf_run_rows_surface(t, g->n1, g->lo1, g->h1, d->c->material.d, d->top, d->fill,
                          d->surface_rows, &d->nsurface, d->surface_cap, d->surface_csv, err);
  if (s == SF_OK) d->surface_index++;
  return s;
}

sf_status sf_sphere_diag_outputs_due(sf_sphere_diag *d, double t, double dt, sf_error *err) {
  sf_status s = SF_OK;
  const double fi = d->c->output.field_interval, si = d->c->output.surface_interval;
  if (fi > 0.0 && t >= d->next_snap - 1e-9 * dt) {
    if ((s = write_snapshot(d, t, err)) != SF_OK) return s;
    d->next_snap += fi;
  }
  if (si > 0.0 && t >= (double)d->surface_index * si - 1e-9 * dt) s = write_surface(d, t, err);
  return s;
}

/* ---- results --------------------------------------------------------------------------- */

/* outlet_profile.csv and outlet_map.csv of the mean rates om (bins' sums per second); the
 * mass-weighted mean crossing velocity into vmean[3], the bins' total rate returned. */
static sf_status write_outlet(sf_sphere_diag *d, const double *om, double vmean[3], double *rate,
                              sf_error *err) {
  const int ny = d->prof.ny, nz = d->map.nz;
  double *flux = malloc((size_t)ny * (1 + nz) * 4 * sizeof(double));
  if (!flux) return sf_error_set(err, SF_ERR_NOMEM, "out of memory for the outlet profiles");
  double *vel = flux + (size_t)ny * (1 + nz);
  const double *msums = om + (size_t)SF_CG3_OUT_WIDTH * ny;
  sf_cg3_outlet_profiles(&d->prof, om, 1.0, flux, vel);
  sf_cg3_outlet_profiles(&d->map, msums, 1.0, flux + ny, vel + 3 * (size_t)ny);
  double mass = 0.0, mv[3] = {0.0, 0.0, 0.0};
  for (int j = 0; j < ny; j++) {
    mass += om[SF_CG3_OUT_WIDTH * j + 1];
    for (int a = 0; a < 3; a++) mv[a] += om[SF_CG3_OUT_WIDTH * j + 2 + a];
  }
  for (int a = 0; a < 3; a++) vmean[a] = mass > 0.0 ? mv[a] / mass : NAN;
  *rate = mass;
  const double dz = d->map.W / nz;
  char path[SF_PATH_MAX];
  sf_csv *csv = NULL;
  sf_status s = join(path, d, "outlet_profile.csv", err);
  if (s == SF_OK) s = sf_csv_open(&csv, path, "y_over_R,flux,u,v,w", SF_CSV_CREATE, err);
  for (int j = 0; j < ny && s == SF_OK; j++) {
    const double row[5] = {-1.0 + (2.0 * j + 1.0) / ny, flux[j], vel[3 * j], vel[3 * j + 1],
                           vel[3 * j + 2]};
    s = sf_csv_write_row(csv, row, 5, err);
  }
  sf_status s2 = csv ? sf_csv_close(&csv, err) : SF_OK;
  if (s == SF_OK) s = s2;
  if (s == SF_OK && (s = join(path, d, "outlet_map.csv", err)) == SF_OK)
    s = sf_csv_open(&csv, path, "y_over_R,z,flux,u,v,w", SF_CSV_CREATE, err);
  for (int l = 0; l < nz && s == SF_OK; l++)
    for (int j = 0; j < ny && s == SF_OK; j++) {
      const size_t b = (size_t)l * ny + j;
      const double *fm = flux + ny, *vm = vel + 3 * (size_t)ny;
      const double row[6] = {-1.0 + (2.0 * j + 1.0) / ny,
                             d->map.z0 + (l + 0.5) * dz,
                             fm[b],
                             vm[3 * b],
                             vm[3 * b + 1],
                             vm[3 * b + 2]};
      s = sf_csv_write_row(csv, row, 6, err);
    }
  s2 = csv ? sf_csv_close(&csv, err) : SF_OK;
  if (s == SF_OK) s = s2;
  free(flux);
  return s;
}

sf_status sf_sphere_diag_results(sf_sphere_diag *d, bool found, double w0, double w1, cJSON *j,
                                 sf_error *err) {
  sf_status s = SF_OK;
  if (d->surface_csv && (s = sf_csv_close(&d->surface_csv, err)) != SF_OK) return s;
  double *om = malloc((d->out_width + d->field_acc->width) * sizeof(double));
  if (!om) return sf_error_set(err, SF_ERR_NOMEM, "out of memory for the window means");
  double *fm = om + d->out_width;
  double vmean[3] = {NAN, NAN, NAN}, rate = NAN, outside = NAN, used0 = NAN, used1 = NAN;
  if (sf_window_acc_mean(d->out_acc, w0, w1, om, &used0, &used1)) {
    s = write_outlet(d, om, vmean, &rate, err);
    outside = om[d->out_width - 1];
  }
  const double speed = sqrt(vmean[0] * vmean[0] + vmean[1] * vmean[1] + vmean[2] * vmean[2]);
  const double threshold = found && isgreater(speed, 0.0) ? 0.01 * speed : NAN;
  double area = NAN, hmax = NAN;
  const sf_cg3_grid *g = &d->grid[SLAB_MID];
  if (s == SF_OK && sf_window_acc_mean(d->field_acc, w0, w1, fm, NULL, NULL)) {
    const int slabs[2] = {SLAB_MID, SLAB_AVG};
    const double *sums[2] = {fm, fm + (size_t)SF_CG3_WIDTH * d->nc};
    slab_arrays a;
    if ((s = sf_rundir_subdir(d->dir, "fields", NULL, 0, err)) == SF_OK &&
        (s = slab_arrays_make(&a, d, slabs, sums, 2, err)) == SF_OK) {
      s = write_vti(d, "fields/fields_steady.vti", &a, 2, err);
      if (s == SF_OK && isgreater(threshold, 0.0)) { /* NaN without a steady window: quiet */
        const sf_cg3_fields *f = &a.f[0];
        const double phi_min = sf_flow_field_fraction_min(true, d->phi_b);
        unsigned char *st = malloc(d->nc);
        double *height = malloc(((size_t)g->n1 + d->nc) * sizeof(double));
        if (!st || !height) {
          s = sf_error_set(err, SF_ERR_NOMEM, "out of memory for the stagnant zone");
        } else {
          sf_cg3_stagnant(g, f->phi, f->speed, phi_min, threshold, st, height, height + g->n1);
          int cells = 0;
          hmax = 0.0;
          for (size_t k = 0; k < d->nc; k++) cells += st[k];
          for (int i = 0; i < g->n1; i++) hmax = fmax(hmax, height[i]);
          area = cells * g->h1 * g->h2;
        }
        free(st);
        free(height);
        const sf_flow_field ff = {.nx = g->n1,
                                  .ny = g->n2,
                                  .dx = g->h1,
                                  .dy = g->h2,
                                  .u = f->u,
                                  .v = f->v,
                                  .speed = f->speed,
                                  .fraction = f->phi,
                                  .fraction_min = phi_min,
                                  .seed_x = (g->n1 - 0.5) * g->h1,
                                  .seed_y0 = d->prof.y0,
                                  .seed_y1 = d->prof.y0 + d->prof.D,
                                  .nlines = 14,
                                  .stagnant_threshold = threshold};
        if (s == SF_OK) s = sf_flow_field_write(&ff, d->dir, NULL, err);
      }
      free(a.mem);
    }
  }
  free(om);
  if (s != SF_OK) return s;
  const double window[2] = {used0, used1};
  if (sf_json_set_number(j, "outlet_mass_flow_rate", rate) ||
      sf_json_set_number(j, "outlet_mass_flow_rate_outside_bins", outside) ||
      sf_json_set_numbers(j, "outlet_window", window, 2) ||
      sf_json_set_number(j, "u_mean", vmean[0]) || sf_json_set_number(j, "v_mean", vmean[1]) ||
      sf_json_set_number(j, "w_mean", vmean[2]) ||
      sf_json_set_number(j, "stagnant_threshold", threshold) ||
      sf_json_set_number(j, "stagnant_area_mid", area) ||
      sf_json_set_number(j, "stagnant_height_max", hmax) ||
      sf_json_set_number(j, "field_cell", g->h1))
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory building summary.json");
  return SF_OK;
}
