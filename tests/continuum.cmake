# Continuum solver validation (tests/test_continuum.c): each check is its own CTest entry.
sf_add_test_exe(test_continuum ${CMAKE_CURRENT_SOURCE_DIR}/test_continuum.c)
foreach(check poiseuille_second_order cavity_re100_ghia bagnold_profile bagnold_rest_below_mu_s
              hele_shaw_sliding_layer closed_silo_at_rest janssen_silo_at_rest
              sliding_column_keeps_janssen_pressure silo_volume_balance_and_restart
              silo_thread_independent viscous_operator_second_order viscous_solver_contrast_1e7
              silo_nan_is_a_numeric_error)
  add_test(NAME continuum_${check} COMMAND test_continuum ${check})
  set_tests_properties(continuum_${check} PROPERTIES LABELS "fast")
endforeach()
if(SF_SLOW_TESTS)
  add_test(NAME continuum_cavity_re1000_ghia COMMAND test_continuum cavity_re1000_ghia)
  set_tests_properties(continuum_cavity_re1000_ghia PROPERTIES LABELS "slow" TIMEOUT 1800)
endif()
