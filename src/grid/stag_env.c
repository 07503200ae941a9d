/* stag_env.c — the process-wide set-up of MPI and PETSc (stag.h): once per process, with the
 * floating-point traps of debug builds held while the libraries start (they probe the FPU and
 * the network with operations that may raise), and without PETSc's signal handlers.
 *
 * A process that no launcher started (no OMPI_COMM_WORLD_SIZE, PMIX_RANK or PMI_RANK) is an
 * MPI singleton: OpenMPI is then told, unless the user's environment says otherwise, not to
 * start its daemon (ess_singleton_isolated) and to load only the transport a lone process
 * needs (pml ob1, btl self). MPI_Init took 0.9 – 1.2 s without that and 0.2 – 0.3 s with it on
 * the loaded development machine, a second for every `siloflow run` of a sweep. */
#define _POSIX_C_SOURCE 200809L
#include <fenv.h>
#include <stdlib.h>
#include <string.h>

#include "grid/stag_internal.h"

sf_status sf_parallel_init(const char *options, sf_error *err) {
  PetscBool up = PETSC_FALSE;
  if (PetscInitialized(&up) == 0 && up) return SF_OK;
  if (!getenv("OMPI_COMM_WORLD_SIZE") && !getenv("PMIX_RANK") && !getenv("PMI_RANK")) {
    setenv("OMPI_MCA_ess_singleton_isolated", "1", 0); /* 0: a user's setting stays */
    setenv("OMPI_MCA_pml", "ob1", 0);
    setenv("OMPI_MCA_btl", "self", 0);
  }
  fenv_t env;
  feholdexcept(&env);
  PetscErrorCode ierr = PetscOptionsSetValue(NULL, "-no_signal_handler", NULL);
  if (!ierr) ierr = PetscInitializeNoArguments();
  fesetenv(&env);
  if (ierr) return sf_error_set(err, SF_ERR_NUMERIC, "cannot start MPI and PETSc (error %d)", ierr);
  if (options && options[0]) {
    ierr = PetscOptionsInsertString(NULL, options);
    if (ierr)
      return sf_error_set(err, SF_ERR_INPUT,
                          "cannot read the PETSc options '%s' (accepted: -name [value] ...)",
                          options);
  }
  /* PETSc starts its event log for -log_view only when the option is there at initialisation;
   * options given here come after it, and PetscFinalize then fails on -log_view ("Must use
   * -log_view or PetscLogDefaultBegin() before calling this routine") instead of printing */
  PetscBool log_view = PETSC_FALSE;
  if (PetscOptionsHasName(NULL, NULL, "-log_view", &log_view) == 0 && log_view)
    PetscLogDefaultBegin();
  return SF_OK;
}

void sf_parallel_finalize(void) {
  PetscBool up = PETSC_FALSE, down = PETSC_FALSE;
  if (PetscInitialized(&up) || !up) return;
  if (PetscFinalized(&down) || down) return;
  fenv_t env;
  feholdexcept(&env);
  PetscFinalize();
  fesetenv(&env);
}

int sf_parallel_rank(void) {
  PetscBool up = PETSC_FALSE;
  if (PetscInitialized(&up) || !up) return 0;
  PetscMPIInt r = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &r);
  return r;
}

int sf_parallel_size(void) {
  PetscBool up = PETSC_FALSE;
  if (PetscInitialized(&up) || !up) return 1;
  PetscMPIInt s = 1;
  MPI_Comm_size(PETSC_COMM_WORLD, &s);
  return s;
}

bool sf_parallel_is_option(const char *arg) {
  static const char *const prefixes[] = {
      "-ksp_", "-pc_", "-mg_", "-sf_poisson_", "-sf_viscous_", "-log_view", "-options_left"};
  for (size_t i = 0; i < sizeof prefixes / sizeof prefixes[0]; i++)
    if (strncmp(arg, prefixes[i], strlen(prefixes[i])) == 0) return true;
  return false;
}

sf_status sf_parallel_share_status(sf_status st, sf_error *err) {
  const int size = sf_parallel_size();
  if (size == 1) return st;
  const int mine = st != SF_OK ? sf_parallel_rank() : size;
  int first = size;
  MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, PETSC_COMM_WORLD);
  if (first == size) return SF_OK;
  struct {
    int code;
    char message[sizeof err->message];
  } shared = {(int)st, ""};
  if (err && mine == first) memcpy(shared.message, err->message, sizeof shared.message);
  MPI_Bcast(&shared, (int)sizeof shared, MPI_BYTE, first, PETSC_COMM_WORLD);
  if (err) {
    err->status = (sf_status)shared.code;
    memcpy(err->message, shared.message, sizeof shared.message);
  }
  return (sf_status)shared.code;
}

void sf_parallel_broadcast(void *bytes, size_t n) {
  if (sf_parallel_size() > 1) MPI_Bcast(bytes, (int)n, MPI_BYTE, 0, PETSC_COMM_WORLD);
}
