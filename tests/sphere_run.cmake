# The driver of the 3D sphere silo (`siloflow run` with model.dimension = 3): outputs, the
# packing cache, --resume bit for bit, clogging; the built-in quick case (slow: about 40 s).
sf_add_test_exe(test_sphere_run ${CMAKE_CURRENT_SOURCE_DIR}/test_sphere_run.c)
foreach(t run_outputs_agree cached_packing_gives_the_same_run resume_is_bit_identical
          small_window_clogs signal_during_deposition_stops_it quick_case_rate_is_the_slope)
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/sphere_run_${t})
  file(MAKE_DIRECTORY ${dir})
  add_test(NAME sphere_run.${t} COMMAND test_sphere_run ${t} WORKING_DIRECTORY ${dir})
  set_tests_properties(sphere_run.${t} PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1;OMP_WAIT_POLICY=passive")
endforeach()
foreach(t run_outputs_agree cached_packing_gives_the_same_run resume_is_bit_identical
          small_window_clogs signal_during_deposition_stops_it)
  set_property(TEST sphere_run.${t} PROPERTY LABELS fast e2e)
endforeach()
set_property(TEST sphere_run.quick_case_rate_is_the_slope PROPERTY LABELS slow e2e)

# Bad input: exit status 2 before a run directory is made, the message naming the file and
# line of each key involved and the accepted range.
set(SF_SPHERE_BAD ${CMAKE_CURRENT_BINARY_DIR}/sphere_run_bad)
sf_cli_case_test(sphere_run_lattice_above_H 2
  "numerics\\.particles = 3000 \\(--set\\) with geometry\\.H = 0\\.06 m \\(builtin:discrete-3d-thin-quick:18\\).*accepted: .*<= geometry\\.H"
  run discrete-3d-thin-quick -o ${SF_SPHERE_BAD} --set numerics.particles=3000)
sf_cli_case_test(sphere_run_too_thin 2
  "spheres_too_thin\\.ini:[0-9]+\\) with geometry\\.W = 0\\.0012 m \\(.*spheres_too_thin\\.ini:[0-9]+\\): .*does not fit across the thickness.*accepted: 1\\.1 material\\.d \\(1 \\+ dispersion/2\\) <= geometry\\.W"
  run ${CMAKE_CURRENT_SOURCE_DIR}/data/case/spheres_too_thin.ini -o ${SF_SPHERE_BAD})
sf_cli_case_test(sphere_run_no_pseudo3d 2
  "model\\.dimension = pseudo-3d \\(--set\\): the discrete model has no thickness-averaged form"
  run discrete-3d-thin-quick -o ${SF_SPHERE_BAD} --set model.dimension=pseudo-3d)
sf_cli_case_test(sphere_run_bad_interval 2
  "output\\.particle_interval = '-1': -1 s is out of range.*accepted: 0 to 1e\\+09 s"
  run discrete-3d-thin-quick -o ${SF_SPHERE_BAD} --set output.particle_interval=-1)
sf_cli_case_test(sphere_run_cases_lists_them 0 "^discrete-3d-thin-quick +discrete +3 " cases)
