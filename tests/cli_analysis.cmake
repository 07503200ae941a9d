# Analysis commands run as processes: `siloflow predict` and `siloflow fit`.
sf_add_test_exe(test_cli_analysis ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_analysis.c)
target_link_libraries(test_cli_analysis PRIVATE PkgConfig::CJSON)
add_test(NAME cli_analysis COMMAND test_cli_analysis ${SF_CLI})
set_tests_properties(cli_analysis PROPERTIES LABELS "fast")
# Output to standard output is checked: a full device is an input/output error (exit 4), not a
# success with the output lost (skipped where /dev/full is missing).
add_test(NAME cli_stdout_full_is_an_io_error
         COMMAND sh -c "test -c /dev/full || exit 77; \"$1\" predict --D 10mm --W 3.5mm --d 190um --json > /dev/full 2> err.txt; s=$?; cat err.txt; test $s -eq 4 && grep -q 'standard output' err.txt" sh ${SF_CLI})
set_tests_properties(cli_stdout_full_is_an_io_error PROPERTIES LABELS "fast" SKIP_RETURN_CODE 77)
# Files that are not siloflow's to replace: --progress-file and --plot paths (FIFOs, links,
# other files, the run's own files, missing directories) are refused and left as they were.
add_test(NAME cli_own_files COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_own_files.sh ${SF_CLI})
set_tests_properties(cli_own_files PROPERTIES LABELS "fast" TIMEOUT 120)
