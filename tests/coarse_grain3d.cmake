# Coarse-grained fields of sphere packings (coarse_grain3d.h): exact sphere–box volumes, the
# sphere inside a cylinder,
# conservation, velocities and stresses against exact answers, the outlet's crossing-count
# flux, the height map and the stagnant zone (validation), one test per answer.
sf_add_test_exe(test_coarse_grain3d ${CMAKE_CURRENT_SOURCE_DIR}/test_coarse_grain3d.c)
foreach(t sphere_box_volume_is_exact sphere_cylinder_volume_is_exact volume_is_conserved_on_tilings
          uniform_translation_gives_the_velocity one_contact_gives_the_virial_stress
          column_at_rest_carries_its_weight solved_column_carries_its_weight
          contacts_of_step_give_forces_and_branches
          outlet_flux_of_a_uniform_stream
          surface_is_the_top_of_loaded_spheres stagnant_zone_of_a_linear_field)
  add_test(NAME analysis_coarse_grain3d.${t} COMMAND test_coarse_grain3d ${t})
  set_tests_properties(analysis_coarse_grain3d.${t} PROPERTIES LABELS "fast;validation")
endforeach()
