# Continuum: the two-phase mu(I) granular flow with VOF on the staggered grid (stag_flow.h): a
# closed silo at rest (2D and pseudo-3D), the volume balance of a discharge, 3D against 2D, the
# discharge at two time steps, the Bagnold profile. One rank (the flow refuses more: checked on 2).
sf_add_test_exe(test_stag_flow ${CMAKE_CURRENT_SOURCE_DIR}/test_stag_flow.c)
foreach(t closed_silo_stays_at_rest discharge_volume_balance pseudo3d_column_held_by_friction
          silo_3d_matches_2d discharge_independent_of_dt bagnold_profile
          bad_definitions_are_refused ranks_other_than_one_are_refused)
  add_test(NAME stag_flow.${t} COMMAND test_stag_flow ${t})
  set_tests_properties(stag_flow.${t} PROPERTIES LABELS "fast;unit;validation"
                       ENVIRONMENT "OMP_NUM_THREADS=1" FAIL_REGULAR_EXPRESSION "FAILED")
endforeach()
find_program(SF_MPIRUN NAMES mpirun mpiexec REQUIRED)
add_test(NAME stag_flow.mpi2.ranks_other_than_one_are_refused
         COMMAND ${SF_MPIRUN} --allow-run-as-root --oversubscribe -np 2
                 $<TARGET_FILE:test_stag_flow> ranks_other_than_one_are_refused)
set_tests_properties(stag_flow.mpi2.ranks_other_than_one_are_refused PROPERTIES
                     LABELS "fast;unit;mpi" ENVIRONMENT "OMP_NUM_THREADS=1"
                     FAIL_REGULAR_EXPRESSION "FAILED" PROCESSORS 2)
