# Analysis commands run as processes: `siloflow predict` and `siloflow fit`.
sf_add_test_exe(test_cli_analysis ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_analysis.c)
target_link_libraries(test_cli_analysis PRIVATE PkgConfig::CJSON)
add_test(NAME cli_analysis COMMAND test_cli_analysis ${SF_CLI})
set_tests_properties(cli_analysis PROPERTIES LABELS "fast")
