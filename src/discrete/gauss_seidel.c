/* gauss_seidel.c — the dimension-independent loop of the non-linear Gauss–Seidel and the band
 * layout of its contacts (gauss_seidel.h). */
#include "discrete/gauss_seidel.h"

#include <string.h>

#include "siloflow/assert.h"

void sf_gs_run(const sf_gs_layout *L, const sf_gs_kernel *K, const sf_gs_control *c,
               double *partial, sf_gs_result *out) {
  out->iterations = 0;
  out->residual = 0.0;
  out->converged = true;
  if (L->ngroups == 0 || L->group_start[L->ngroups] == 0) return;
  SF_ASSERT(c->max_iterations >= 1 && c->velocity_scale > 0.0 && c->check_interval >= 1);
  const int threads = c->threads > 1 ? c->threads : 1;
  const int ngroups = L->ngroups;
  const double inv_v = 1.0 / c->velocity_scale;
  int iterations = 0;
  double residual = 0.0;
  bool done = false;
#pragma omp parallel num_threads(threads) if (threads > 1 && c->parallel)
  {
    int k = 0; /* sweeps, counted by every thread itself (the same count for all) */
    while (!done) {
      for (int ph = 0; ph < L->nphases; ph++) {
#pragma omp for schedule(static)
        for (int g = L->phase_start[ph]; g < L->phase_start[ph + 1]; g++)
          K->sweep(K->problem, L->group_start[g], L->group_start[g + 1]);
      }
      k++;
      const bool check = k == 1 || k % c->check_interval == 0 || k >= c->max_iterations;
      if (check) {
#pragma omp for schedule(static)
        for (int g = 0; g < ngroups; g++)
          partial[g] = K->residual(K->problem, L->group_start[g], L->group_start[g + 1]);
      }
#pragma omp single
      {
        iterations = k;
        if (check) {
          double m = 0.0;
          for (int g = 0; g < ngroups; g++) m = partial[g] > m ? partial[g] : m;
          residual = m * inv_v;
          if (residual <= c->tolerance || k >= c->max_iterations) done = true;
        }
      }
    }
  }
  out->iterations = iterations;
  out->residual = residual;
  out->converged = residual <= c->tolerance;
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
