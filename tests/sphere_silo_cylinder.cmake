# The cylindrical silo of spheres: floor, walls and window, free fall on the wall, deposition,
# a short discharge.
sf_add_test_exe(test_sphere_silo_cylinder ${CMAKE_CURRENT_SOURCE_DIR}/test_sphere_silo_cylinder.c)
foreach(t floor_ends_under_the_wall sphere_rests_on_the_wall window_edges_let_through_exactly
          frictionless_sphere_falls_freely_on_the_wall deposit_fills_the_cylinder
          discharge_counts_every_sphere bad_cylinder_is_refused)
  add_test(NAME sphere_silo_cylinder.${t} COMMAND test_sphere_silo_cylinder ${t})
  set_tests_properties(sphere_silo_cylinder.${t} PROPERTIES LABELS "fast"
                       ENVIRONMENT "OMP_WAIT_POLICY=passive")
endforeach()
foreach(t floor_ends_under_the_wall sphere_rests_on_the_wall window_edges_let_through_exactly
          frictionless_sphere_falls_freely_on_the_wall deposit_fills_the_cylinder)
  set_property(TEST sphere_silo_cylinder.${t} APPEND PROPERTY LABELS validation)
endforeach()
foreach(t discharge_counts_every_sphere bad_cylinder_is_refused)
  set_property(TEST sphere_silo_cylinder.${t} APPEND PROPERTY LABELS unit)
endforeach()
