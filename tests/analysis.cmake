# Analysis: CSV tables, the predictor, the law fits, the steady window, streamlines.
foreach(area table predict fit steady streamline)
  sf_add_test_exe(test_${area} ${CMAKE_CURRENT_SOURCE_DIR}/test_${area}.c)
  add_test(NAME analysis_${area} COMMAND test_${area})
  set_tests_properties(analysis_${area} PROPERTIES LABELS "fast")
endforeach()
# Tiers beside fast/slow: unit tests of one module.
foreach(area table predict fit steady streamline)
  set_property(TEST analysis_${area} APPEND PROPERTY LABELS unit)
endforeach()
# Coarse-grained fields of disk packings: exact areas, conservation, stresses against exact
# answers (validation), one test per answer.
sf_add_test_exe(test_coarse_grain ${CMAKE_CURRENT_SOURCE_DIR}/test_coarse_grain.c)
foreach(t disk_cell_area_is_exact phi_conserves_area_and_stays_below_one
          one_contact_gives_the_virial_stress two_streams_give_the_kinetic_stress
          column_at_rest_carries_its_weight solved_column_carries_its_weight
          layer_has_a_flat_surface)
  add_test(NAME analysis_coarse_grain.${t} COMMAND test_coarse_grain ${t})
  set_tests_properties(analysis_coarse_grain.${t} PROPERTIES LABELS "fast;validation")
endforeach()
