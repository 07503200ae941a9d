# Continuum run driver: the diagnostics it composes (window averages by intervals, outlet
# profiles, volume balance) on synthetic data.
sf_add_test_exe(test_continuum_run_diag ${CMAKE_CURRENT_SOURCE_DIR}/test_continuum_run_diag.c)
add_test(NAME continuum_run_diag COMMAND test_continuum_run_diag)
set_tests_properties(continuum_run_diag PROPERTIES LABELS "fast")

# The driver end to end on the quick built-in case (`siloflow run`): run directory contents,
# volume balance, bit-identical --resume after an interruption, a closed silo at rest, a run
# that never becomes steady, exit status 3 on a solve that cannot converge.
sf_add_test_exe(test_continuum_run ${CMAKE_CURRENT_SOURCE_DIR}/test_continuum_run.c)
add_test(NAME continuum_run COMMAND test_continuum_run ${SF_CLI} ${CMAKE_CURRENT_BINARY_DIR}/continuum_run_work)
set_tests_properties(continuum_run PROPERTIES LABELS "fast")

# Slow tier: grid convergence of the reference case's Q_hb at 64, 128, 256 cells across L
# (scripts/continuum-convergence.sh; about 10 CPU minutes).
if(SF_SLOW_TESTS)
  add_test(NAME continuum_run_convergence
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_continuum_run_convergence.sh ${SF_CLI} ${CMAKE_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/continuum_convergence_work)
  set_tests_properties(continuum_run_convergence PROPERTIES LABELS "slow" TIMEOUT 7200)
endif()
set_property(TEST continuum_run_diag APPEND PROPERTY LABELS unit)
