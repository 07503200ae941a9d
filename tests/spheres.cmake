# Discrete solver in 3D (contact dynamics of spheres) and the 3D walls.
sf_add_test_exe(test_spheres ${CMAKE_CURRENT_SOURCE_DIR}/test_spheres.c)
foreach(t sphere_dropped_on_floor_stops sphere_on_incline_slides_or_rolls
          local_solve_is_exact_on_the_cone one_contact_conserves_momenta wall_distances_are_exact
          windows_let_spheres_through cell_list_equals_brute_force same_result_for_any_thread_count
          restart_from_state_is_bit_identical capped_solves_are_counted static_column_wall_load layer_reproduces_disks
          leaving_the_domain_is_a_numerical_failure pile_between_walls_has_a_repose_angle)
  add_test(NAME spheres.${t} COMMAND test_spheres ${t})
  set_tests_properties(spheres.${t} PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive")
  # The pile and the static column settle thousands of steps: seconds in Release, minutes in
  # the Debug and sanitizer builds of the CI matrix, which run only `fast`; they run in `make
  # test`'s Release build.
  if(NOT t MATCHES "^(pile_between_walls_has_a_repose_angle|static_column_wall_load)$")
    set_property(TEST spheres.${t} APPEND PROPERTY LABELS fast)
  endif()
endforeach()
foreach(t sphere_dropped_on_floor_stops sphere_on_incline_slides_or_rolls
          local_solve_is_exact_on_the_cone one_contact_conserves_momenta wall_distances_are_exact
          windows_let_spheres_through static_column_wall_load layer_reproduces_disks
          pile_between_walls_has_a_repose_angle)
  set_property(TEST spheres.${t} APPEND PROPERTY LABELS validation)
endforeach()
foreach(t cell_list_equals_brute_force same_result_for_any_thread_count
          restart_from_state_is_bit_identical capped_solves_are_counted
          leaving_the_domain_is_a_numerical_failure)
  set_property(TEST spheres.${t} APPEND PROPERTY LABELS unit)
endforeach()
