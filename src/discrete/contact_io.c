/* contact_io.c — writing a contact problem (contact.h) to a text file and reading it back,
 * so that a step's problem can be replayed in a test (the Siconos "problem file" habit).
 *
 * Format (whitespace separated, '#' lines are comments; reals with 17 significant digits so
 * that they read back bit for bit):
 *     siloflow-contact-problem 1
 *     bodies N
 *     N lines: vx vy w inv_m inv_I r
 *     contacts M phases P groups G
 *     P+1 integers: phase_start
 *     G+1 integers: group_start
 *     M lines: i j nx ny bias mu rn rt */
#include <stdlib.h>
#include <string.h>

#include "siloflow/contact.h"

struct sf_contact_problem_file {
  sf_contact_problem p;
  sf_real *vx, *vy, *w, *inv_m, *inv_I, *r, *nx, *ny, *bias, *mu;
  int *phase_start, *group_start, *body_i, *body_j;
};

sf_status sf_contact_problem_write(const sf_contact_problem *p, const char *path, sf_error *err) {
  FILE *f = fopen(path, "w");
  if (!f) return sf_error_set(err, SF_ERR_IO, "cannot write the contact problem to '%s'", path);
  fprintf(f, "siloflow-contact-problem 1\n# vx vy w inv_m inv_I r\nbodies %d\n", p->nbodies);
  for (int b = 0; b < p->nbodies; b++)
    fprintf(f, "%.17g %.17g %.17g %.17g %.17g %.17g\n", p->vx[b], p->vy[b], p->w[b], p->inv_m[b],
            p->inv_I[b], p->r[b]);
  fprintf(f, "contacts %d phases %d groups %d\n", p->ncontacts, p->nphases, p->ngroups);
  for (int c = 0; c <= p->nphases; c++)
    fprintf(f, "%d%c", p->phase_start[c], c == p->nphases ? '\n' : ' ');
  for (int c = 0; c <= p->ngroups; c++)
    fprintf(f, "%d%c", p->group_start[c], c == p->ngroups ? '\n' : ' ');
  fprintf(f, "# i j nx ny bias mu rn rt\n");
  for (int k = 0; k < p->ncontacts; k++)
    fprintf(f, "%d %d %.17g %.17g %.17g %.17g %.17g %.17g\n", p->body_i[k], p->body_j[k], p->nx[k],
            p->ny[k], p->bias[k], p->mu[k], p->rn[k], p->rt[k]);
  int bad = ferror(f);
  if (fclose(f) != 0 || bad) return sf_error_set(err, SF_ERR_IO, "error writing '%s'", path);
  return SF_OK;
}

/* Next non-comment token. */
static int next_token(FILE *f, char *buf, size_t size) {
  for (;;) {
    if (fscanf(f, " ") < 0) return 0;
    int c = fgetc(f);
    if (c == EOF) return 0;
    if (c == '#') {
      while ((c = fgetc(f)) != EOF && c != '\n') {
      }
      continue;
    }
    ungetc(c, f);
    char fmt[16];
    snprintf(fmt, sizeof fmt, "%%%zus", size - 1);
    return fscanf(f, fmt, buf) == 1;
  }
}

static int read_int(FILE *f, int *v) {
  char buf[64], *end;
  if (!next_token(f, buf, sizeof buf)) return 0;
  long x = strtol(buf, &end, 10);
  if (*end) return 0;
  *v = (int)x;
  return 1;
}

static int read_real(FILE *f, sf_real *v) {
  char buf[64], *end;
  if (!next_token(f, buf, sizeof buf)) return 0;
  *v = strtod(buf, &end);
  return *end == '\0';
}

static int expect(FILE *f, const char *word) {
  char buf[64];
  return next_token(f, buf, sizeof buf) && strcmp(buf, word) == 0;
}

void sf_contact_problem_file_destroy(sf_contact_problem_file **fp) {
  if (!fp || !*fp) return;
  sf_contact_problem_file *q = *fp;
  free(q->vx);
  free(q->vy);
  free(q->w);
  free(q->inv_m);
  free(q->inv_I);
  free(q->r);
  free(q->nx);
  free(q->ny);
  free(q->bias);
  free(q->mu);
  free(q->p.rn);
  free(q->p.rt);
  free(q->p.inv_wnn);
  free(q->p.inv_wtt);
  free(q->p.zero_run);
  free(q->p.partial);
  free(q->phase_start);
  free(q->group_start);
  free(q->body_i);
  free(q->body_j);
  free(q);
  *fp = NULL;
}

sf_contact_problem *sf_contact_problem_file_problem(sf_contact_problem_file *f) {
  return &f->p;
}

sf_status sf_contact_problem_read(const char *path, sf_contact_problem_file **out, sf_error *err) {
  *out = NULL;
  FILE *f = fopen(path, "r");
  if (!f) return sf_error_set(err, SF_ERR_IO, "cannot read the contact problem '%s'", path);
  sf_contact_problem_file *q = calloc(1, sizeof *q);
  int nb = 0, nc = 0, nph = 0, ng = 0, version = 0;
  if (!q) goto bad;
  if (!expect(f, "siloflow-contact-problem") || !read_int(f, &version) || version != 1) goto bad;
  if (!expect(f, "bodies") || !read_int(f, &nb) || nb < 0 || nb > 100000000) goto bad;
  size_t bn = (size_t)nb + 1;
  q->vx = malloc(bn * sizeof(sf_real));
  q->vy = malloc(bn * sizeof(sf_real));
  q->w = malloc(bn * sizeof(sf_real));
  q->inv_m = malloc(bn * sizeof(sf_real));
  q->inv_I = malloc(bn * sizeof(sf_real));
  q->r = malloc(bn * sizeof(sf_real));
  if (!q->vx || !q->vy || !q->w || !q->inv_m || !q->inv_I || !q->r) goto bad;
  for (int b = 0; b < nb; b++)
    if (!read_real(f, &q->vx[b]) || !read_real(f, &q->vy[b]) || !read_real(f, &q->w[b]) ||
        !read_real(f, &q->inv_m[b]) || !read_real(f, &q->inv_I[b]) || !read_real(f, &q->r[b]))
      goto bad;
  if (!expect(f, "contacts") || !read_int(f, &nc) || nc < 0 || nc > 400000000) goto bad;
  if (!expect(f, "phases") || !read_int(f, &nph) || nph < 0 || nph > 1000000) goto bad;
  if (!expect(f, "groups") || !read_int(f, &ng) || ng < 0 || ng > nc + 1000000) goto bad;
  size_t cn = (size_t)nc + 1;
  q->phase_start = malloc((size_t)(nph + 1) * sizeof(int));
  q->group_start = malloc((size_t)(ng + 1) * sizeof(int));
  q->body_i = malloc(cn * sizeof(int));
  q->body_j = malloc(cn * sizeof(int));
  q->nx = malloc(cn * sizeof(sf_real));
  q->ny = malloc(cn * sizeof(sf_real));
  q->bias = malloc(cn * sizeof(sf_real));
  q->mu = malloc(cn * sizeof(sf_real));
  q->p.rn = malloc(cn * sizeof(sf_real));
  q->p.rt = malloc(cn * sizeof(sf_real));
  q->p.inv_wnn = malloc(cn * sizeof(sf_real));
  q->p.inv_wtt = malloc(cn * sizeof(sf_real));
  q->p.zero_run = malloc(cn + 1);
  if (!q->phase_start || !q->group_start || !q->body_i || !q->body_j || !q->nx || !q->ny ||
      !q->bias || !q->mu || !q->p.rn || !q->p.rt || !q->p.inv_wnn || !q->p.inv_wtt ||
      !q->p.zero_run)
    goto bad;
  for (int c = 0; c <= nph; c++)
    if (!read_int(f, &q->phase_start[c]) || q->phase_start[c] < 0 || q->phase_start[c] > ng ||
        (c > 0 && q->phase_start[c] < q->phase_start[c - 1]))
      goto bad;
  if (q->phase_start[0] != 0 || q->phase_start[nph] != ng) goto bad;
  for (int c = 0; c <= ng; c++)
    if (!read_int(f, &q->group_start[c]) || q->group_start[c] < 0 || q->group_start[c] > nc ||
        (c > 0 && q->group_start[c] < q->group_start[c - 1]))
      goto bad;
  if (q->group_start[0] != 0 || q->group_start[ng] != nc) goto bad;
  for (int k = 0; k < nc; k++) {
    if (!read_int(f, &q->body_i[k]) || !read_int(f, &q->body_j[k]) || !read_real(f, &q->nx[k]) ||
        !read_real(f, &q->ny[k]) || !read_real(f, &q->bias[k]) || !read_real(f, &q->mu[k]) ||
        !read_real(f, &q->p.rn[k]) || !read_real(f, &q->p.rt[k]))
      goto bad;
    if (q->body_i[k] < 0 || q->body_i[k] >= nb || q->body_j[k] >= nb) goto bad;
  }
  q->p.partial = malloc((size_t)(2 * ng + 2) * sizeof(sf_real));
  if (!q->p.partial) goto bad;
  fclose(f);
  q->p.nbodies = nb;
  q->p.vx = q->vx;
  q->p.vy = q->vy;
  q->p.w = q->w;
  q->p.inv_m = q->inv_m;
  q->p.inv_I = q->inv_I;
  q->p.r = q->r;
  q->p.ncontacts = nc;
  q->p.nphases = nph;
  q->p.ngroups = ng;
  q->p.phase_start = q->phase_start;
  q->p.group_start = q->group_start;
  q->p.body_i = q->body_i;
  q->p.body_j = q->body_j;
  q->p.nx = q->nx;
  q->p.ny = q->ny;
  q->p.bias = q->bias;
  q->p.mu = q->mu;
  *out = q;
  return SF_OK;
bad:
  fclose(f);
  sf_contact_problem_file_destroy(&q);
  return sf_error_set(err, SF_ERR_INPUT, "'%s' is not a valid siloflow contact problem file", path);
}

sf_status sf_contact_problem_record_once(const sf_contact_problem *p, void *recorder,
                                         sf_error *err) {
  sf_contact_problem_recorder *r = recorder;
  if (r->written) return SF_OK;
  r->written = true;
  return sf_contact_problem_write(p, r->path, err);
}
