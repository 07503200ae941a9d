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
sf_add_experiment(contact_leads ${CMAKE_CURRENT_SOURCE_DIR}/contact_leads.c
                  ${CMAKE_CURRENT_SOURCE_DIR}/replay.c)
# A proximal-point regularised semismooth Newton with a sparse direct solve (UMFPACK, from
# SuiteSparse: libsuitesparse-dev, scripts/install-deps.sh) and a two-subdomain block
# Gauss–Seidel, on recorded problems against the NLGS. Built only where UMFPACK is found.
find_library(SF_UMFPACK_LIBRARY umfpack)
find_path(SF_UMFPACK_INCLUDE suitesparse/umfpack.h)
if(SF_UMFPACK_LIBRARY AND SF_UMFPACK_INCLUDE)
  sf_add_experiment(contact_newton ${CMAKE_CURRENT_SOURCE_DIR}/contact_newton.c
                    ${CMAKE_CURRENT_SOURCE_DIR}/replay.c)
  target_include_directories(contact_newton PRIVATE ${SF_UMFPACK_INCLUDE})
  target_link_libraries(contact_newton PRIVATE ${SF_UMFPACK_LIBRARY})
else()
  message(STATUS "UMFPACK not found: experiments/contact_newton.c is not built")
endif()
# The discharge of the staggered granular flow (stag_flow.h) at several CFL numbers: Q_hb and
# wall time on the continuum-2d silo.
sf_add_experiment(stag_dt_independence ${CMAKE_CURRENT_SOURCE_DIR}/stag_dt_independence.c)
