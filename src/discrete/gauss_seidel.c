/* gauss_seidel.c — the dimension-independent loop of the non-linear Gauss–Seidel, its stopping
 * rules and the band layout of its contacts (gauss_seidel.h), for the 2D disks and the 3D
 * spheres. */
#include "discrete/gauss_seidel.h"

#include <math.h>
#include <string.h>

#include "siloflow/assert.h"

/* The residual pass, inside a parallel region (every thread calls it; *max2 is 0 on entry and
 * was set before a barrier): the groups' sums in partial (QUAD, QM16), the largest |dv|^2 of
 * each thread's groups, then over the threads. Ends with a barrier. */
static void residual_pass(const sf_gs_layout *L, const sf_gs_kernel *K, bool sums, double *partial,
                          double *max2) {
  double m = 0.0;
#pragma omp for schedule(static) nowait
  for (int g = 0; g < L->ngroups; g++) {
    const sf_gs_residual_sums s = K->residual(K->problem, L->group_start[g], L->group_start[g + 1]);
    if (sums) {
      partial[2 * g] = s.change2;
      partial[2 * g + 1] = s.scale2;
    }
    m = s.max2 > m ? s.max2 : m;
  }
#pragma omp critical(sf_gs_residual_max)
  if (m > *max2) *max2 = m;
#pragma omp barrier
}

/* The norm of the residual pass (one thread): out->residual and out->max; returns whether the
 * norm's test holds. Group sums are added in group order. */
static bool residual_norm(const sf_gs_layout *L, const sf_gs_control *c, const double *partial,
                          double max2, sf_gs_result *out) {
  if (c->norm == SF_GS_NORM_MAX) {
    out->residual = out->max = sqrt(max2) * (1.0 / c->velocity_scale);
    return out->residual <= c->tolerance;
  }
  double d = 0.0, s = 0.0;
  for (int g = 0; g < L->ngroups; g++) {
    d += partial[2 * g];
    s += partial[2 * g + 1];
  }
  const int n = L->group_start[L->ngroups];
  out->residual = s > 0.0 ? sqrt(d / s) : 0.0;
  out->max = s > 0.0 ? sqrt(max2 / (s / n)) : 0.0;
  if (c->norm == SF_GS_NORM_QM16)
    return out->residual <= c->tolerance && out->max <= 16.0 * c->tolerance;
  return out->residual <= c->tolerance;
}

/* e_k from the groups' sweep sums, added in group order (one thread). */
static double impulse_change(int ngroups, const double *partial) {
  double d = 0.0, r = 0.0;
  for (int g = 0; g < ngroups; g++) {
    d += partial[2 * g];
    r += partial[2 * g + 1];
  }
  return r > 0.0 ? d / r : 0.0;
}

static bool no_contact(const sf_gs_layout *L, sf_gs_result *out) {
  *out = (sf_gs_result){.converged = true};
  return L->ngroups == 0 || L->group_start[L->ngroups] == 0;
}

void sf_gs_run(const sf_gs_layout *L, const sf_gs_kernel *K, const sf_gs_control *c,
               double *partial, sf_gs_result *out) {
  if (no_contact(L, out)) return;
  const bool by_change = c->rule == SF_GS_STOP_CHANGE;
  const bool measure = by_change || c->measure_change;
  const bool sums = c->norm != SF_GS_NORM_MAX;
  SF_ASSERT(c->max_iterations >= 1 && c->velocity_scale > 0.0 && c->check_interval >= 1);
  SF_ASSERT(partial || (!measure && !sums));
  const int threads = c->threads > 1 ? c->threads : 1;
  int iterations = 0, checks = 0;
  double change = 0.0, max2 = 0.0;
  bool done = false, check = false, met = false;
  sf_gs_result truth = {0};
#pragma omp parallel num_threads(threads) if (threads > 1 && c->parallel)
  {
    int k = 0; /* sweeps, counted by every thread itself (the same count for all) */
    while (!done) {
      for (int ph = 0; ph < L->nphases; ph++) {
#pragma omp for schedule(static)
        for (int g = L->phase_start[ph]; g < L->phase_start[ph + 1]; g++) {
          double size = 0.0;
          const double moved =
              K->sweep(K->problem, k, L->group_start[g], L->group_start[g + 1], &size);
          if (measure) {
            partial[2 * g] = moved;
            partial[2 * g + 1] = size;
          }
        }
      }
      k++;
#pragma omp single
      {
        iterations = k;
        const bool capped = k >= c->max_iterations;
        if (measure) change = impulse_change(L->ngroups, partial);
        if (by_change)
          check = change <= c->tolerance || capped;
        else
          check = (c->check_first && k == 1) || k % c->check_interval == 0 || capped;
        max2 = 0.0;
      }
      if (check) {
        residual_pass(L, K, sums, partial, &max2);
#pragma omp single
        {
          checks++;
          met = residual_norm(L, c, partial, max2, &truth);
          if (by_change || met || k >= c->max_iterations) done = true;
        }
      }
    }
  }
  out->iterations = iterations;
  out->residual = truth.residual;
  out->max = truth.max;
  out->change = change;
  out->checks = checks;
  out->converged = by_change ? change <= c->tolerance : met;
}

void sf_gs_residual(const sf_gs_layout *L, const sf_gs_kernel *K, const sf_gs_control *c,
                    double *partial, sf_gs_result *out) {
  if (no_contact(L, out)) return;
  const bool sums = c->norm != SF_GS_NORM_MAX;
  SF_ASSERT(c->velocity_scale > 0.0 && (partial || !sums));
  const int threads = c->threads > 1 ? c->threads : 1;
  double max2 = 0.0;
  bool met = false;
#pragma omp parallel num_threads(threads) if (threads > 1 && c->parallel)
  {
    residual_pass(L, K, sums, partial, &max2);
#pragma omp single
    met = residual_norm(L, c, partial, max2, out);
  }
  out->checks = 1;
  out->converged = met;
}

int sf_gs_layout_bands(int n, const double *key, double top, double h, int nbins, int max_bands,
                       int *bin, int *count, int *dest, int *phase_start, int *nphases,
                       int *group_start) {
  SF_ASSERT(max_bands >= 1 && max_bands <= 16 && nbins >= 1 && h > 0.0);
  memset(count, 0, ((size_t)nbins + 1) * sizeof(int));
  for (int q = 0; q < n; q++) {
    int b = (int)((top - key[q]) / h);
    b = b < 0 ? 0 : (b >= nbins ? nbins - 1 : b);
    bin[q] = b;
    count[b + 1]++;
  }
  /* rows -> bands of about n / max_bands contacts, at least one row each */
  int band_first_bin[17], nbands = 0;
  long acc = 0;
  band_first_bin[0] = 0;
  for (int b = 0; b < nbins; b++) {
    acc += count[b + 1];
    if (nbands < max_bands - 1 && acc >= (long)(nbands + 1) * n / max_bands && b + 1 < nbins)
      band_first_bin[++nbands] = b + 1;
  }
  band_first_bin[++nbands] = nbins;
  int band_count[16] = {0};
  for (int k = 0, b = 0; b < nbins; b++) {
    while (b >= band_first_bin[k + 1]) k++;
    band_count[k] += count[b + 1];
  }
  /* groups: even bands (phase 0) then odd bands (phase 1) */
  int order[16], ng = 0;
  for (int k = 0; k < nbands; k += 2) order[ng++] = k;
  const int neven = ng;
  for (int k = 1; k < nbands; k += 2) order[ng++] = k;
  int band_start[16];
  group_start[0] = 0;
  for (int g = 0; g < ng; g++) {
    band_start[order[g]] = group_start[g];
    group_start[g + 1] = group_start[g] + band_count[order[g]];
  }
  *nphases = neven < ng ? 2 : 1;
  phase_start[0] = 0;
  phase_start[1] = neven;
  phase_start[*nphases] = ng;
  /* the fill cursor of each row: rows of a band are consecutive, top first */
  for (int k = 0, cursor = 0, b = 0; b < nbins; b++) {
    while (b >= band_first_bin[k + 1]) k++;
    if (b == band_first_bin[k]) cursor = band_start[k];
    const int c = count[b + 1];
    count[b + 1] = cursor;
    cursor += c;
  }
  for (int q = 0; q < n; q++) dest[q] = count[bin[q] + 1]++;
  return ng;
}
