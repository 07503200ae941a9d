/* replay.h — a recorded contact problem (contact.h, contact_io.c) held with its free velocities
 * and warm start, so that a research program can solve it again and again from the same state
 * (not part of the library). Every function prints the error and exits with status 1 on failure. */
#ifndef SILOFLOW_EXPERIMENTS_REPLAY_H
#define SILOFLOW_EXPERIMENTS_REPLAY_H

#include "siloflow/case.h"
#include "siloflow/contact.h"
#include "siloflow/silo_discrete.h"

typedef struct replay {
  sf_contact_problem_file *f;
  sf_contact_problem *p; /* the problem the solvers work on */
  int nb, nc;            /* bodies, contacts */
  double *v0;            /* free velocities: vx (nb), vy (nb), w (nb) */
  double *rn0, *rt0;     /* the recorded warm start */
} replay;

/* Reads the problem of `path`. */
replay replay_open(const char *path);

/* The free velocities back into the problem, and the impulses rn, rt (NULL: the warm start). */
void replay_set(replay *r, const double *rn, const double *rt);

/* The velocities of the impulses the problem holds (free velocities + M^-1 H^T r), and the
 * library's true residual of that iterate (sf_contact_problem_residual, one thread). */
sf_contact_residual replay_residual(replay *r);

void replay_close(replay *r);

/* The silo of the built-in or file case `case_name` (loaded into *c), one thread, deposited or
 * read from the packing cache (run/packing_cache.h) and opened: where problems are recorded. */
sf_silo *replay_case_silo(const char *case_name, sf_case *c);

#endif
