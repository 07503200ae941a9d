# The driver of the 3D sphere silo (`siloflow run` with model.dimension = 3): outputs, the
# packing cache, --resume bit for bit, clogging; the built-in quick case (slow: about 40 s).
sf_add_test_exe(test_sphere_run ${CMAKE_CURRENT_SOURCE_DIR}/test_sphere_run.c)
foreach(t run_outputs_agree cached_packing_gives_the_same_run resume_is_bit_identical
          small_window_clogs quick_case_rate_is_the_slope)
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/sphere_run_${t})
  file(MAKE_DIRECTORY ${dir})
  add_test(NAME sphere_run.${t} COMMAND test_sphere_run ${t} WORKING_DIRECTORY ${dir})
  set_tests_properties(sphere_run.${t} PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1;OMP_WAIT_POLICY=passive")
endforeach()
foreach(t run_outputs_agree cached_packing_gives_the_same_run resume_is_bit_identical
          small_window_clogs)
  set_property(TEST sphere_run.${t} PROPERTY LABELS fast e2e)
endforeach()
set_property(TEST sphere_run.quick_case_rate_is_the_slope PROPERTY LABELS slow e2e)
