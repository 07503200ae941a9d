# Grid: the staggered grid on PETSc (stag.h) against exact and manufactured solutions, on one
# rank and on two (mpirun), and 1 rank against 2 to the solver tolerance.
sf_add_test_exe(test_stag ${CMAKE_CURRENT_SOURCE_DIR}/test_stag.c)
find_program(SF_MPIRUN NAMES mpirun mpiexec REQUIRED)
set(SF_MPIRUN2 ${SF_MPIRUN} --allow-run-as-root --oversubscribe -np 2)
foreach(t poisson_2d_second_order poisson_3d_second_order viscous_2d_second_order
          viscous_3d_second_order plane_poiseuille_2d_is_exact plane_poiseuille_3d_is_exact
          duct_poiseuille_series projection_2d_is_exact_at_the_orifice
          projection_3d_is_exact_at_the_orifice poisson_density_contrast_1e4 viscous_contrast_1e7
          bad_definitions_are_refused same_ranks_same_bits gather_scatter_natural_order
          rank_boxes_and_owned_cells face_to_cell_is_exact_for_linear_velocity)
  add_test(NAME stag.${t} COMMAND test_stag ${t})
  set_tests_properties(stag.${t} PROPERTIES LABELS "fast;unit;validation"
                       ENVIRONMENT "OMP_NUM_THREADS=1" FAIL_REGULAR_EXPRESSION "FAILED")
endforeach()
# on two ranks: the decomposition and PETSc's halo exchange
foreach(t poisson_3d_second_order viscous_2d_second_order duct_poiseuille_series
          projection_2d_is_exact_at_the_orifice projection_3d_is_exact_at_the_orifice
          same_ranks_same_bits gather_scatter_natural_order rank_boxes_and_owned_cells
          face_to_cell_is_exact_for_linear_velocity)
  add_test(NAME stag.mpi2.${t} COMMAND ${SF_MPIRUN2} $<TARGET_FILE:test_stag> ${t})
  set_tests_properties(stag.mpi2.${t} PROPERTIES LABELS "fast;unit;validation;mpi"
                       ENVIRONMENT "OMP_NUM_THREADS=1" FAIL_REGULAR_EXPRESSION "FAILED"
                       PROCESSORS 2)
endforeach()
# 1 rank writes its result, 2 ranks compare with it; a second 2-rank process gives the same bits
set(SF_STAG_RESULT ${CMAKE_CURRENT_BINARY_DIR}/stag_ranks1.txt)
set(SF_STAG_RESULT2 ${CMAKE_CURRENT_BINARY_DIR}/stag_ranks2.txt)
add_test(NAME stag.ranks1 COMMAND test_stag ranks_agree)
set_tests_properties(stag.ranks1 PROPERTIES LABELS "fast;unit" FIXTURES_SETUP stag_ranks
                     ENVIRONMENT "OMP_NUM_THREADS=1;SF_STAG_RESULT=${SF_STAG_RESULT};SF_STAG_MODE=write")
add_test(NAME stag.ranks2_agree_with_1 COMMAND ${SF_MPIRUN2} $<TARGET_FILE:test_stag> ranks_agree)
set_tests_properties(stag.ranks2_agree_with_1 PROPERTIES LABELS "fast;unit;mpi"
                     FIXTURES_REQUIRED stag_ranks PROCESSORS 2 FAIL_REGULAR_EXPRESSION "FAILED"
                     ENVIRONMENT "OMP_NUM_THREADS=1;SF_STAG_RESULT=${SF_STAG_RESULT};SF_STAG_MODE=compare")
add_test(NAME stag.ranks2_write COMMAND ${SF_MPIRUN2} $<TARGET_FILE:test_stag> ranks_agree)
set_tests_properties(stag.ranks2_write PROPERTIES LABELS "fast;unit;mpi" FIXTURES_SETUP stag_ranks2
                     PROCESSORS 2 FAIL_REGULAR_EXPRESSION "FAILED"
                     ENVIRONMENT "OMP_NUM_THREADS=1;SF_STAG_RESULT=${SF_STAG_RESULT2};SF_STAG_MODE=write")
add_test(NAME stag.ranks2_same_bits_in_another_process COMMAND ${SF_MPIRUN2} $<TARGET_FILE:test_stag> ranks_agree)
set_tests_properties(stag.ranks2_same_bits_in_another_process PROPERTIES LABELS "fast;unit;mpi"
                     FIXTURES_REQUIRED stag_ranks2 PROCESSORS 2 FAIL_REGULAR_EXPRESSION "FAILED"
                     ENVIRONMENT "OMP_NUM_THREADS=1;SF_STAG_RESULT=${SF_STAG_RESULT2};SF_STAG_MODE=compare")
# `siloflow run` passes PETSc options through (without it, -sf_viscous_ksp_type would be an
# unknown option, exit status 2); -options_left shows that PETSc received them.
add_test(NAME stag.run_takes_petsc_options
         COMMAND ${SF_CLI} run continuum-2d-quick -o ${CMAKE_CURRENT_BINARY_DIR}/stag_petsc_run --force
                 --quiet -sf_viscous_ksp_type gmres -options_left)
set_tests_properties(stag.run_takes_petsc_options PROPERTIES LABELS "fast;e2e"
                     PASS_REGULAR_EXPRESSION "Option left: name:-sf_viscous_ksp_type value: gmres")
# -log_view given to `siloflow run` prints PETSc's performance summary at the end (PETSc had not
# started its event log for an option added after its initialisation, and its finalisation
# printed "PETSC ERROR: Must use -log_view ..." instead)
add_test(NAME stag.run_log_view_prints_the_summary
         COMMAND ${SF_CLI} run continuum-2d-quick -o ${CMAKE_CURRENT_BINARY_DIR}/stag_log_view_run
                 --force --quiet -log_view)
set_tests_properties(stag.run_log_view_prints_the_summary PROPERTIES LABELS "fast;e2e"
                     PASS_REGULAR_EXPRESSION "PETSc Performance Summary"
                     FAIL_REGULAR_EXPRESSION "PETSC ERROR")
# Only the staggered engine distributes its run (tests/stag_run.cmake): the collocated engine on
# N ranks is refused with exit 2 and one message (rank 0's) instead of N runs writing one
# directory.
string(REPLACE ";" " " sf_mpirun2_line "${SF_MPIRUN2}")
add_test(NAME stag.run_refuses_several_ranks
         COMMAND sh -c "rm -rf \"$2\"; out=$(${sf_mpirun2_line} \"$1\" run continuum-2d-quick -o \"$2\" --quiet 2>&1); rc=$?; echo \"$out\"; echo \"exit $rc\"; test $rc -eq 2 && test $(echo \"$out\" | grep -c 'started on 2 MPI ranks') -eq 1 && test ! -e \"$2\""
                 sh ${SF_CLI} ${CMAKE_CURRENT_BINARY_DIR}/stag_two_ranks_run)
set_tests_properties(stag.run_refuses_several_ranks PROPERTIES LABELS "fast;e2e;mpi")
# The viscous solve's LU fallback reproduces its bits on 2 ranks (MUMPS's parallel
# factorisation does not: the fallback factorises on every rank, stag_viscous.c).
add_test(NAME stag.mpi2.viscous_fallback_same_bits
         COMMAND ${SF_MPIRUN2} $<TARGET_FILE:test_stag> viscous_fallback_same_bits)
set_tests_properties(stag.mpi2.viscous_fallback_same_bits PROPERTIES
                     LABELS "fast;unit;mpi" ENVIRONMENT "OMP_NUM_THREADS=1"
                     FAIL_REGULAR_EXPRESSION "FAILED" PROCESSORS 2)
