# Research programs (make experiments): questions about the solvers that were measured once and
# may be asked again. Not part of the product: not built by `make`, `make test` or `make bench`.
# Each reads its own arguments and prints its figures; the studies in docs/studies/ cite them.
function(sf_add_experiment name)
  add_executable(${name} ${ARGN} ${CMAKE_SOURCE_DIR}/bench/bench_silo.c)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/bench)
  target_compile_options(${name} PRIVATE ${SF_WARNINGS})
  target_link_libraries(${name} PRIVATE siloflow)
endfunction()
# Where the error of a capped NLGS solve sits: velocity error against a long solve, and the
# part of it that rigid motions of clumps of disks capture.
sf_add_experiment(nlgs_error_scales ${CMAKE_CURRENT_SOURCE_DIR}/nlgs_error_scales.c)
# A semismooth Newton solver with GMRES on the same recorded problem, against the NLGS.
sf_add_experiment(nlgs_newton ${CMAKE_CURRENT_SOURCE_DIR}/nlgs_newton.c)
# Recorded contact problems of a case, the true residual against the sweeps, and the solver leads
# (skipping zero impulses, residual-driven sweeping) measured on them.
sf_add_experiment(contact_leads ${CMAKE_CURRENT_SOURCE_DIR}/contact_leads.c)
# The discharge of the staggered granular flow (stag_flow.h) at several CFL numbers: Q_hb and
# wall time on the continuum-2d silo.
sf_add_experiment(stag_dt_independence ${CMAKE_CURRENT_SOURCE_DIR}/stag_dt_independence.c)
