# Continuum: the two-phase mu(I) granular flow with VOF on the staggered grid (stag_flow.h): a
# closed silo at rest (2D and pseudo-3D), the volume balance of a discharge, 3D against 2D, the
# discharge at two time steps, the Bagnold profile. On 2 ranks (the VOF's halo of width 2) the
# run tests of tests/stag_run.cmake check the discharge: its volume balance to round-off, its
# flow rate against 1 rank, its bits.
sf_add_test_exe(test_stag_flow ${CMAKE_CURRENT_SOURCE_DIR}/test_stag_flow.c)
foreach(t closed_silo_stays_at_rest discharge_volume_balance pseudo3d_column_held_by_friction
          silo_3d_matches_2d discharge_independent_of_dt bagnold_profile
          bad_definitions_are_refused)
  add_test(NAME stag_flow.${t} COMMAND test_stag_flow ${t})
  set_tests_properties(stag_flow.${t} PROPERTIES LABELS "fast;unit;validation"
                       ENVIRONMENT "OMP_NUM_THREADS=1" FAIL_REGULAR_EXPRESSION "FAILED")
endforeach()
