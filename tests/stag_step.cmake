# Continuum: the Navier–Stokes time step on the staggered grid (stag_step.h) against exact
# solutions (Poiseuille start-up, a Taylor–Green vortex in a stream) and published data (the
# lid-driven cavity of Ghia et al. 1982), on one rank and on two.
sf_add_test_exe(test_stag_step ${CMAKE_CURRENT_SOURCE_DIR}/test_stag_step.c)
find_program(SF_MPIRUN NAMES mpirun mpiexec REQUIRED)
set(SF_MPIRUN2 ${SF_MPIRUN} --allow-run-as-root --oversubscribe -np 2)
foreach(t poiseuille_startup_first_order_in_time poiseuille_startup_3d_matches_2d
          taylor_green_stream_first_order divergence_at_tolerance_every_step cavity_re100_ghia
          dt_is_the_cfl_limit bad_definitions_are_refused)
  add_test(NAME stag_step.${t} COMMAND test_stag_step ${t})
  set_tests_properties(stag_step.${t} PROPERTIES LABELS "fast;unit;validation"
                       ENVIRONMENT "OMP_NUM_THREADS=1" FAIL_REGULAR_EXPRESSION "FAILED")
endforeach()
# on two ranks: the advection's halo reads and the step's solves distributed
foreach(t poiseuille_startup_3d_matches_2d divergence_at_tolerance_every_step)
  add_test(NAME stag_step.mpi2.${t} COMMAND ${SF_MPIRUN2} $<TARGET_FILE:test_stag_step> ${t})
  set_tests_properties(stag_step.mpi2.${t} PROPERTIES LABELS "fast;unit;validation;mpi"
                       ENVIRONMENT "OMP_NUM_THREADS=1" FAIL_REGULAR_EXPRESSION "FAILED"
                       PROCESSORS 2)
endforeach()
