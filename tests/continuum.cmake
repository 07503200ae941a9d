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
# Tiers beside fast/slow: checks against exact solutions (Poiseuille, Bagnold, Janssen,
# manufactured) or published data (Ghia et al. 1982).
set_property(TEST continuum_poiseuille_second_order continuum_cavity_re100_ghia
             continuum_bagnold_profile continuum_bagnold_rest_below_mu_s
             continuum_hele_shaw_sliding_layer continuum_janssen_silo_at_rest
             continuum_sliding_column_keeps_janssen_pressure continuum_viscous_operator_second_order
             APPEND PROPERTY LABELS validation)
if(SF_SLOW_TESTS)
  set_property(TEST continuum_cavity_re1000_ghia APPEND PROPERTY LABELS validation)
endif()
