# Sweeps: parsing, expansion, errors, quoting, results.csv, built-in sweeps (unit tests),
# and the command line as processes (tests/test_sweep_cli.sh).
sf_add_test_exe(test_sweep ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep.c)
add_test(NAME sweep COMMAND test_sweep)
set_tests_properties(sweep PROPERTIES LABELS "fast")
add_test(NAME sweep_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep_cli.sh ${SF_CLI})
set_tests_properties(sweep_cli PROPERTIES LABELS "fast" TIMEOUT 60)
# End to end: five coarse, short continuum runs through `siloflow sweep` (about 20 s on 2 cores).
add_test(NAME sweep_e2e COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep_e2e.sh ${SF_CLI})
set_tests_properties(sweep_e2e PROPERTIES LABELS "fast;e2e" TIMEOUT 180)
# A combined sweep (parts): two continuum and two small discrete runs through `siloflow sweep`.
add_test(NAME sweep_combined COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep_combined.sh ${SF_CLI})
set_tests_properties(sweep_combined PROPERTIES LABELS "fast;e2e" TIMEOUT 180)
set_property(TEST sweep APPEND PROPERTY LABELS unit)
# The built-in quick sweep over D of the thin silo (three 3D sphere runs and their pseudo-3D
# twins, about 3 minutes on 2 loaded cores): slow tier.
add_test(NAME sweep_thin COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep_thin.sh ${SF_CLI})
set_tests_properties(sweep_thin PROPERTIES LABELS "slow;e2e" TIMEOUT 900)
