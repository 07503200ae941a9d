# VOF: PLIC geometry, exact initialisation, free-surface height, conservative advection
# (translation, Zalesak, single vortex), boundary-flux budget; in 2D and in 3D.
set(SF_VOF_TEST_HELPERS ${CMAKE_CURRENT_SOURCE_DIR}/vof_exact.c ${CMAKE_CURRENT_SOURCE_DIR}/vof_run.c)
sf_add_test_exe(test_vof ${CMAKE_CURRENT_SOURCE_DIR}/test_vof.c ${SF_VOF_TEST_HELPERS})
add_test(NAME vof COMMAND test_vof)
set_tests_properties(vof PROPERTIES LABELS "fast")
# 3D: plane volume and inverse, exact plane, height map, six sides, sweep rotation, sphere
# translation and LeVeque's 3D deformation (volume to round-off, convergence), outflow budget,
# a z-independent field against the 2D code, halo boxes, threads.
sf_add_test_exe(test_vof3d ${CMAKE_CURRENT_SOURCE_DIR}/test_vof3d.c ${SF_VOF_TEST_HELPERS})
add_test(NAME vof3d COMMAND test_vof3d)
set_tests_properties(vof3d PROPERTIES LABELS "fast")
if(SF_SLOW_TESTS)
  # The fast list plus finer Zalesak and the long (T = 8) reversed vortex.
  sf_add_test_exe(test_vof_slow ${CMAKE_CURRENT_SOURCE_DIR}/test_vof.c ${SF_VOF_TEST_HELPERS})
  target_compile_definitions(test_vof_slow PRIVATE SF_VOF_SLOW=1)
  add_test(NAME vof_slow COMMAND test_vof_slow)
  set_tests_properties(vof_slow PROPERTIES LABELS "slow")
  # The 3D fast list plus the sphere translation and the deformation at N = 32 -> 64.
  sf_add_test_exe(test_vof3d_slow ${CMAKE_CURRENT_SOURCE_DIR}/test_vof3d.c ${SF_VOF_TEST_HELPERS})
  target_compile_definitions(test_vof3d_slow PRIVATE SF_VOF_SLOW=1)
  add_test(NAME vof3d_slow COMMAND test_vof3d_slow)
  set_tests_properties(vof3d_slow PROPERTIES LABELS "slow")
  set_property(TEST vof3d_slow APPEND PROPERTY LABELS validation)
endif()
set_property(TEST vof APPEND PROPERTY LABELS unit)
set_property(TEST vof3d APPEND PROPERTY LABELS unit validation)
