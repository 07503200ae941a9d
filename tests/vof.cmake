# VOF: PLIC geometry, exact initialisation, free-surface height, conservative advection
# (translation, Zalesak, single vortex), boundary-flux budget.
sf_add_test_exe(test_vof ${CMAKE_CURRENT_SOURCE_DIR}/test_vof.c)
add_test(NAME vof COMMAND test_vof)
set_tests_properties(vof PROPERTIES LABELS "fast")
if(SF_SLOW_TESTS)
  # The fast list plus finer Zalesak and the long (T = 8) reversed vortex.
  sf_add_test_exe(test_vof_slow ${CMAKE_CURRENT_SOURCE_DIR}/test_vof.c)
  target_compile_definitions(test_vof_slow PRIVATE SF_VOF_SLOW=1)
  add_test(NAME vof_slow COMMAND test_vof_slow)
  set_tests_properties(vof_slow PROPERTIES LABELS "slow")
endif()
set_property(TEST vof APPEND PROPERTY LABELS unit)
