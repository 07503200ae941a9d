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
