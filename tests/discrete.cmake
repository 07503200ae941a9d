# Discrete solver (contact dynamics of disks): core validation, silo set-up, driver.
sf_add_test_exe(test_discrete ${CMAKE_CURRENT_SOURCE_DIR}/test_discrete.c)
foreach(t disk_dropped_on_floor_stops disk_on_incline_slides_or_rolls
          head_on_impact_is_perfectly_inelastic local_solver_is_exact
          cell_list_equals_brute_force same_seed_same_hash restart_from_state_is_bit_identical
          contact_problem_replays relaxation_keeps_the_solution true_residual_is_the_distance_to_a_solution
          settled_column_stays_at_rest pile_has_a_repose_angle
          leaving_the_domain_is_a_numerical_failure gauss_seidel_loop_stops_by_its_rules)
  add_test(NAME discrete.${t} COMMAND test_discrete ${t})
  # passive waiting: spinning OpenMP threads crawl on a loaded 2-core machine (same results)
  set_tests_properties(discrete.${t} PROPERTIES LABELS "fast" ENVIRONMENT "OMP_WAIT_POLICY=passive")
endforeach()

# The driver (src/run/run_discrete.c) on a small silo: outputs, packing cache, resume.
# Each test has its own working directory and packing cache under the build tree.
sf_add_test_exe(test_discrete_run ${CMAKE_CURRENT_SOURCE_DIR}/test_discrete_run.c)
# corrupt_rng_state_is_refused rewrites a dataset of a checkpoint with HDF5 itself (the
# library's HDF5, linked through it)
foreach(t silo_run_writes_outputs snapshots_carry_ids_forces_and_chains cached_packing_gives_the_same_run resume_is_bit_identical
          corrupt_rng_state_is_refused
          narrow_outlet_clogs run_without_outflow_writes_its_summary reinserted_disks_land_on_the_column
          steady_run_has_a_stagnant_zone blow_up_keeps_the_last_good_state)
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/discrete_run_${t})
  file(MAKE_DIRECTORY ${dir})
  add_test(NAME discrete.run.${t} COMMAND test_discrete_run ${t} WORKING_DIRECTORY ${dir})
  set_tests_properties(discrete.run.${t} PROPERTIES LABELS "fast" ENVIRONMENT "OMP_NUM_THREADS=1")
endforeach()
# Tiers beside fast/slow: exact answers of simple contact problems (validation) and unit
# tests of the contact machinery.
foreach(t disk_dropped_on_floor_stops disk_on_incline_slides_or_rolls
          head_on_impact_is_perfectly_inelastic local_solver_is_exact
          true_residual_is_the_distance_to_a_solution)
  set_property(TEST discrete.${t} APPEND PROPERTY LABELS validation)
endforeach()
foreach(t cell_list_equals_brute_force same_seed_same_hash restart_from_state_is_bit_identical
          contact_problem_replays leaving_the_domain_is_a_numerical_failure
          gauss_seidel_loop_stops_by_its_rules)
  set_property(TEST discrete.${t} APPEND PROPERTY LABELS unit)
endforeach()
