/* sphere_silo_state.c — the sphere silo's state in a checkpoint (world, warm start, RNG,
 * counters) and the packing cache built on it (include/siloflow/sphere_silo.h, "State for
 * checkpoints and the packing cache"; docs/discrete-3d.md "The run"). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "siloflow/hash.h"
#include "siloflow/sphere_silo.h"

static bool all_finite(const sf_real *v, size_t n) {
  for (size_t k = 0; k < n; k++)
    if (!isfinite(v[k])) return false;
  return true;
}

sf_status sf_sphere_silo_write_state(sf_sphere_silo *silo, sf_checkpoint_writer *w, sf_error *err) {
  sf_spheres *world = sf_sphere_silo_world(silo);
  sf_spheres_state_view v = sf_spheres_state(world);
  const size_t n = (size_t)v.n, nc = (size_t)v.ncontacts;
  sf_rng *rng = sf_sphere_silo_rng(silo);
  const size_t rs = sf_rng_state_size(rng);
  unsigned char *rbuf = malloc(rs ? rs : 1);
  if (!rbuf) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  sf_rng_state_save(rng, rbuf);
  const sf_sphere_silo_counters *k = sf_sphere_silo_get_counters(silo);
  sf_status st;
  if ((st = sf_checkpoint_write_double(w, "spheres/x", v.x, 3 * n, err)) ||
      (st = sf_checkpoint_write_double(w, "spheres/v", v.v, 3 * n, err)) ||
      (st = sf_checkpoint_write_double(w, "spheres/w", v.w, 3 * n, err)) ||
      (st = sf_checkpoint_write_double(w, "spheres/r", v.r, n, err)) ||
      (st = sf_checkpoint_write_int32(w, "contacts/i", v.body_i, nc, err)) ||
      (st = sf_checkpoint_write_int32(w, "contacts/j", v.body_j, nc, err)) ||
      (st = sf_checkpoint_write_double(w, "contacts/rn", v.rn, nc, err)) ||
      (st = sf_checkpoint_write_double(w, "contacts/rt", v.rt, 3 * nc, err)) ||
      (st = sf_checkpoint_write_bytes(w, "rng", rbuf, rs, err)) ||
      (st = sf_checkpoint_set_double(w, "t", v.t, err)) ||
      (st = sf_checkpoint_set_int64(w, "step", v.step, err)) ||
      (st = sf_checkpoint_set_int64(w, "capped", v.capped, err)) ||
      (st = sf_checkpoint_set_int64(w, "silo_open", sf_sphere_silo_is_open(silo), err)) ||
      (st = sf_checkpoint_set_double(w, "silo_t_open", k->t_open, err)) ||
      (st = sf_checkpoint_set_double(w, "silo_mass_out", k->mass_out, err)) ||
      (st = sf_checkpoint_set_int64(w, "silo_spheres_out", k->spheres_out, err)) ||
      (st = sf_checkpoint_set_int64(w, "silo_reinserted", k->reinserted, err)) ||
      (st = sf_checkpoint_set_double(w, "silo_t_last_out", k->t_last_out, err))) {
    free(rbuf);
    return st;
  }
  free(rbuf);
  return SF_OK;
}

sf_status sf_sphere_silo_read_state(sf_sphere_silo *silo, sf_checkpoint_reader *r, sf_error *err) {
  const char *file = sf_checkpoint_file(r);
  sf_spheres *world = sf_sphere_silo_world(silo);
  sf_rng *rng = sf_sphere_silo_rng(silo);
  const int particles = sf_sphere_silo_get_params(silo)->particles;
  size_t n3 = 0, nc = 0, rs_stored = 0;
  const size_t rs = sf_rng_state_size(rng);
  sf_status st;
  if ((st = sf_checkpoint_length(r, "spheres/x", &n3, err)) ||
      (st = sf_checkpoint_length(r, "contacts/i", &nc, err)) ||
      (st = sf_checkpoint_length(r, "rng", &rs_stored, err)))
    return st;
  if (n3 != 3 * (size_t)particles)
    return sf_error_set(err, SF_ERR_IO, "%s: the state has %zu spheres, the case %d", file, n3 / 3,
                        particles);
  if (nc > (size_t)sf_spheres_contact_capacity(world))
    return sf_error_set(err, SF_ERR_IO,
                        "%s: the state has %zu contacts, more than the %d the world holds", file,
                        nc, sf_spheres_contact_capacity(world));
  if (rs_stored != rs)
    return sf_error_set(err, SF_ERR_IO, "%s: the RNG state has %zu bytes, expected %zu", file,
                        rs_stored, rs);
  const size_t n = n3 / 3;
  sf_spheres_state_view v = sf_spheres_state(world);
  unsigned char *rbuf = malloc(rs ? rs : 1);
  if (!rbuf) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  double t = 0.0;
  int64_t step = 0, capped = 0, open = 0;
  sf_sphere_silo_counters k;
  memset(&k, 0, sizeof k);
  if ((st = sf_checkpoint_read_double(r, "spheres/x", v.x, 3 * n, err)) ||
      (st = sf_checkpoint_read_double(r, "spheres/v", v.v, 3 * n, err)) ||
      (st = sf_checkpoint_read_double(r, "spheres/w", v.w, 3 * n, err)) ||
      (st = sf_checkpoint_read_double(r, "spheres/r", v.r, n, err)) ||
      (st = sf_checkpoint_read_int32(r, "contacts/i", v.body_i, nc, err)) ||
      (st = sf_checkpoint_read_int32(r, "contacts/j", v.body_j, nc, err)) ||
      (st = sf_checkpoint_read_double(r, "contacts/rn", v.rn, nc, err)) ||
      (st = sf_checkpoint_read_double(r, "contacts/rt", v.rt, 3 * nc, err)) ||
      (st = sf_checkpoint_read_bytes(r, "rng", rbuf, rs, err)) ||
      (st = sf_checkpoint_get_double(r, "t", &t, err)) ||
      (st = sf_checkpoint_get_int64(r, "step", &step, err)) ||
      (st = sf_checkpoint_get_int64(r, "capped", &capped, err)) ||
      (st = sf_checkpoint_get_int64(r, "silo_open", &open, err)) ||
      (st = sf_checkpoint_get_double(r, "silo_t_open", &k.t_open, err)) ||
      (st = sf_checkpoint_get_double(r, "silo_mass_out", &k.mass_out, err)) ||
      (st = sf_checkpoint_get_int64(r, "silo_spheres_out", &k.spheres_out, err)) ||
      (st = sf_checkpoint_get_int64(r, "silo_reinserted", &k.reinserted, err)) ||
      (st = sf_checkpoint_get_double(r, "silo_t_last_out", &k.t_last_out, err))) {
    free(rbuf);
    return st;
  }
  sf_error e2;
  if (!all_finite(v.x, 3 * n) || !all_finite(v.v, 3 * n) || !all_finite(v.w, 3 * n) ||
      !all_finite(v.rn, nc) || !all_finite(v.rt, 3 * nc))
    st = sf_error_set(err, SF_ERR_IO,
                      "%s: the state holds a non-finite position, velocity, spin or impulse", file);
  else if (!(isfinite(t) && t >= 0.0) || step < 0 || capped < 0 || capped > step)
    st = sf_error_set(err, SF_ERR_IO,
                      "%s: the state's time t = %g s, step %lld, capped %lld: out of range", file,
                      t, (long long)step, (long long)capped);
  else if (!(isfinite(k.mass_out) && k.mass_out >= 0.0) || k.spheres_out < 0 ||
           k.reinserted != k.spheres_out ||
           !(isgreaterequal(k.t_open, 0.0) && islessequal(k.t_open, t)) ||
           !(isgreaterequal(k.t_last_out, k.t_open) && islessequal(k.t_last_out, t)) ||
           (open != 0 && open != 1))
    st = sf_error_set(err, SF_ERR_IO, "%s: the silo's counters are out of range", file);
  else if (sf_rng_state_load(rng, rbuf, rs, &e2) != SF_OK)
    st = sf_error_set(err, SF_ERR_IO, "%s: %s", file, e2.message);
  free(rbuf);
  if (st != SF_OK) return st;
  if (sf_spheres_restore(world, (int)n, (int)nc, t, step, capped, &e2) != SF_OK)
    return sf_error_set(err, SF_ERR_IO, "%s: %s", file, e2.message);
  sf_sphere_silo_set_counters(silo, &k, open != 0);
  return SF_OK;
}

uint64_t sf_sphere_silo_packing_key(const sf_sphere_silo *silo) {
  const sf_sphere_silo_params *p = sf_sphere_silo_get_params(silo);
  const sf_geometry *g = &p->geometry;
  char text[1024];
  snprintf(text, sizeof text,
           "siloflow-sphere-packing-1|shape=%d|L=%.17g|W=%.17g|H=%.17g|g=%.17g|y0=%.17g|D=%.17g|"
           "d=%.17g|disp=%.17g|rho=%.17g|mup=%.17g|muw=%.17g|dt=%.17g|theta=%.17g|tol=%.17g|"
           "it=%d|N=%d|seed=%llu|settle=%.17g|cap=%d",
           (int)g->shape, g->L, g->W, g->H, g->g, g->orifice.y0, g->orifice.D, p->d, p->dispersion,
           p->rho_p, p->friction_particle, p->friction_wall, p->dt, p->theta, p->tolerance,
           p->max_iterations, p->particles, (unsigned long long)p->seed, p->settle_energy,
           p->settle_max_steps);
  return sf_hash_bytes(SF_HASH_SEED, text, strlen(text));
}

static sf_status write_packing(sf_sphere_silo *silo, const char *path,
                               const sf_sphere_deposit_info *info, sf_error *err) {
  sf_checkpoint_writer *w = NULL;
  sf_status st = sf_checkpoint_create(&w, path, err);
  if (st != SF_OK) return st;
  if ((st = sf_sphere_silo_write_state(silo, w, err)) ||
      (st = sf_checkpoint_set_int64(w, "settle_steps", info->steps, err)) ||
      (st = sf_checkpoint_set_double(w, "settle_energy", info->energy, err)) ||
      (st = sf_checkpoint_set_int64(w, "settled", info->settled, err)) ||
      (st = sf_checkpoint_set_double(w, "column_height", info->column_height, err))) {
    sf_checkpoint_abort(&w);
    return st;
  }
  return sf_checkpoint_commit(&w, err);
}

static sf_status read_packing(sf_sphere_silo *silo, const char *path, sf_sphere_deposit_info *info,
                              sf_error *err) {
  sf_checkpoint_reader *r = NULL;
  sf_status st = sf_checkpoint_open(&r, path, err);
  if (st != SF_OK) return st;
  int64_t steps = 0, settled = 0;
  if ((st = sf_sphere_silo_read_state(silo, r, err)) == SF_OK &&
      ((st = sf_checkpoint_get_int64(r, "settle_steps", &steps, err)) ||
       (st = sf_checkpoint_get_double(r, "settle_energy", &info->energy, err)) ||
       (st = sf_checkpoint_get_int64(r, "settled", &settled, err)) ||
       (st = sf_checkpoint_get_double(r, "column_height", &info->column_height, err)))) {
  }
  sf_checkpoint_close(&r);
  if (st == SF_OK && (sf_sphere_silo_is_open(silo) || steps < 0 || steps > INT32_MAX))
    st = sf_error_set(err, SF_ERR_IO, "%s: not a closed silo's deposit", path);
  info->steps = (int)steps;
  info->settled = settled != 0;
  return st;
}

/* A silo that failed to read a cache entry may hold part of it: back to an empty world. */
static void empty_world(sf_sphere_silo *silo) {
  sf_error ignored;
  sf_spheres_restore(sf_sphere_silo_world(silo), 0, 0, 0.0, 0, 0, &ignored);
}

sf_status sf_sphere_silo_deposit_cached(sf_sphere_silo *silo, const char *cache_dir, sf_logger *log,
                                        volatile sig_atomic_t *stop, sf_sphere_deposit_info *info,
                                        bool *from_cache, sf_error *err) {
  *from_cache = false;
  memset(info, 0, sizeof *info);
  char path[4200] = "";
  if (cache_dir) {
    snprintf(path, sizeof path, "%s/sphere-packing-%016llx.h5", cache_dir,
             (unsigned long long)sf_sphere_silo_packing_key(silo));
    struct stat stt;
    if (stat(path, &stt) == 0) {
      /* the RNG as the seed left it, put back if the entry is refused */
      sf_rng *rng = sf_sphere_silo_rng(silo);
      const size_t rs = sf_rng_state_size(rng);
      unsigned char *seeded = malloc(rs ? rs : 1);
      if (!seeded) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
      sf_rng_state_save(rng, seeded);
      sf_error e2;
      if (read_packing(silo, path, info, &e2) == SF_OK) {
        free(seeded);
        *from_cache = true;
        sf_log_info(log, "sphere packing read from the cache %s", path);
        return SF_OK;
      }
      sf_log_warn(log, "sphere packing cache %s unusable (%s): depositing again", path, e2.message);
      empty_world(silo);
      sf_error ignored;
      sf_status rst = sf_rng_state_load(rng, seeded, rs, &ignored);
      free(seeded);
      if (rst != SF_OK) return sf_error_set(err, SF_ERR_IO, "%s: %s", path, ignored.message);
      memset(info, 0, sizeof *info);
    }
  }
  sf_status st = sf_sphere_silo_deposit_until(silo, stop, info, err);
  if (st != SF_OK) return st;
  if (cache_dir) {
    sf_error e2;
    if (write_packing(silo, path, info, &e2) != SF_OK)
      sf_log_warn(log, "could not cache the sphere packing: %s", e2.message);
    else
      sf_log_info(log, "sphere packing cached in %s", path);
  }
  return SF_OK;
}
