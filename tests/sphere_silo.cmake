# The thin rectangular silo of spheres: deposition, opening, outlet count and re-insertion.
sf_add_test_exe(test_sphere_silo ${CMAKE_CURRENT_SOURCE_DIR}/test_sphere_silo.c)
foreach(t deposit_is_at_rest_inside_the_walls reinsertion_conserves_the_spheres
          closed_or_small_windows_let_nothing_out discharge_is_positive_and_deterministic
          same_run_for_any_thread_count bad_silo_is_refused)
  add_test(NAME sphere_silo.${t} COMMAND test_sphere_silo ${t})
  set_tests_properties(sphere_silo.${t} PROPERTIES LABELS "fast" ENVIRONMENT "OMP_WAIT_POLICY=passive")
endforeach()
foreach(t deposit_is_at_rest_inside_the_walls closed_or_small_windows_let_nothing_out
          discharge_is_positive_and_deterministic)
  set_property(TEST sphere_silo.${t} APPEND PROPERTY LABELS validation)
endforeach()
foreach(t reinsertion_conserves_the_spheres same_run_for_any_thread_count bad_silo_is_refused)
  set_property(TEST sphere_silo.${t} APPEND PROPERTY LABELS unit)
endforeach()
