# `siloflow run` on the staggered engine (numerics.engine = staggered), end to end: the built-in
# continuum-2d-quick-staggered against the collocated engine's stored answer, resume to the same
# bits, bad values of the key; on 2 MPI ranks against 1 (Q_hb to 5 significant digits), the
# bits of a rank count and a 2-rank checkpoint resumed on 1 (tests/test_stag_run.sh); in the
# slow tier the built-in 16-cell case on 1 and 2 ranks (the driver's split margin; 5 – 17 s on
# the loaded 2-core machine).
find_program(SF_MPIRUN NAMES mpirun mpiexec REQUIRED)
add_test(NAME stag_run.serial
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_stag_run.sh serial ${SF_CLI}
                 ${CMAKE_CURRENT_BINARY_DIR}/stag_run_serial_work
                 ${CMAKE_CURRENT_SOURCE_DIR}/answers/continuum-2d-quick.json)
set_tests_properties(stag_run.serial PROPERTIES LABELS "fast;e2e" FAIL_REGULAR_EXPRESSION "FAILED")
add_test(NAME stag_run.mpi2
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_stag_run.sh mpi ${SF_CLI}
                 ${CMAKE_CURRENT_BINARY_DIR}/stag_run_mpi_work ${SF_MPIRUN} --allow-run-as-root
                 --oversubscribe -np 2)
set_tests_properties(stag_run.mpi2 PROPERTIES LABELS "fast;e2e;mpi" PROCESSORS 2
                     FAIL_REGULAR_EXPRESSION "FAILED")
if(SF_SLOW_TESTS)
  add_test(NAME stag_run.mpi2_quick
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_stag_run.sh mpi-quick ${SF_CLI}
                   ${CMAKE_CURRENT_BINARY_DIR}/stag_run_mpi_quick_work ${SF_MPIRUN}
                   --allow-run-as-root --oversubscribe -np 2)
  set_tests_properties(stag_run.mpi2_quick PROPERTIES LABELS "slow;e2e;mpi" PROCESSORS 2
                       FAIL_REGULAR_EXPRESSION "FAILED")
endif()
