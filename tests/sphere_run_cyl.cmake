# The driver of the 3D sphere silo with the cylindrical silo (geometry.shape = cyl): outputs,
# phi_b in the coaxial cylinder, --resume bit for bit; the built-in quick cylinder (slow).
sf_add_test_exe(test_sphere_run_cyl ${CMAKE_CURRENT_SOURCE_DIR}/test_sphere_run_cyl.c)
foreach(t cylinder_outputs_agree cylinder_resume_is_bit_identical quick_cylinder_case)
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/sphere_run_cyl_${t})
  file(MAKE_DIRECTORY ${dir})
  add_test(NAME sphere_run_cyl.${t} COMMAND test_sphere_run_cyl ${t} WORKING_DIRECTORY ${dir})
  set_tests_properties(sphere_run_cyl.${t} PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1;OMP_WAIT_POLICY=passive")
endforeach()
set_property(TEST sphere_run_cyl.cylinder_outputs_agree PROPERTY LABELS fast e2e)
set_property(TEST sphere_run_cyl.cylinder_resume_is_bit_identical PROPERTY LABELS fast e2e)
set_property(TEST sphere_run_cyl.quick_cylinder_case PROPERTY LABELS slow e2e)

# Bad input: exit status 2 before a run directory is made, the message naming the file and
# line of each key involved and the accepted range.
set(SF_SPHERE_CYL_BAD ${CMAKE_CURRENT_BINARY_DIR}/sphere_run_cyl_bad)
sf_cli_case_test(sphere_run_cyl_arc_too_long 2
  "geometry\\.W = 0\\.049 m \\(--set\\) with geometry\\.L = 0\\.016 m \\(builtin:discrete-3d-cylinder-quick:[0-9]+\\): the window's arc leaves less than.*accepted: geometry\\.W <= pi geometry\\.L - 2 material\\.d \\(1 \\+ dispersion/2\\)"
  run discrete-3d-cylinder-quick -o ${SF_SPHERE_CYL_BAD} --set geometry.W=49mm)
sf_cli_case_test(sphere_run_cyl_arc_below_sphere 2
  "material\\.d = 0\\.001347 m \\(builtin:discrete-3d-cylinder-quick:[0-9]+\\) with geometry\\.W = 0\\.0014 m \\(--set\\): the window's arc is not wider than the largest sphere.*accepted: material\\.d \\(1 \\+ dispersion/2\\) < geometry\\.W"
  run discrete-3d-cylinder-quick -o ${SF_SPHERE_CYL_BAD} --set geometry.W=1.4mm)
sf_cli_case_test(sphere_run_cyl_lattice_above_H 2
  "numerics\\.particles = 3000 \\(--set\\) with geometry\\.H = 0\\.06 m \\(builtin:discrete-3d-cylinder-quick:[0-9]+\\): .*layers of 49 in the circle.*accepted: .*sites in the circle.*<= geometry\\.H"
  run discrete-3d-cylinder-quick -o ${SF_SPHERE_CYL_BAD} --set numerics.particles=3000)
sf_cli_case_test(sphere_run_cyl_no_lattice_site 2
  "geometry\\.L = 0\\.0015 m \\(--set\\): no sphere with its deposition spacing.*fits in the circle"
  run discrete-3d-cylinder-quick -o ${SF_SPHERE_CYL_BAD} --set geometry.L=1.5mm --set geometry.W=1.5mm)
sf_cli_case_test(sphere_run_cyl_column_below_window 2
  "numerics\\.particles = 100 \\(--set\\) with orifice\\.D = 0\\.008 m .*below the window's top.*accepted: numerics\\.particles pi <d\\^3>/6 / \\(0\\.5 pi L\\^2 / 4\\) >= orifice\\.y0 \\+ orifice\\.D"
  run discrete-3d-cylinder-quick -o ${SF_SPHERE_CYL_BAD} --set numerics.particles=100)
sf_cli_case_test(sphere_run_cyl_not_continuum 2
  "geometry\\.shape = cyl \\(--set\\) with model\\.dimension = 2 .*only the 3D discrete model has the cylindrical silo"
  run continuum-2d-quick -o ${SF_SPHERE_CYL_BAD} --set geometry.shape=cyl)
sf_cli_case_test(sphere_run_cyl_bad_shape 2
  "geometry\\.shape = 'tube': 'tube' is not a choice. accepted: one of rect, cyl"
  run discrete-3d-cylinder-quick -o ${SF_SPHERE_CYL_BAD} --set geometry.shape=tube)
sf_cli_case_test(sphere_run_cyl_cases_lists_quick 0 "^discrete-3d-cylinder-quick +discrete +3 " cases)
sf_cli_case_test(sphere_run_cyl_cases_lists_full 0 "^discrete-3d-cylinder +discrete +3 " cases)
