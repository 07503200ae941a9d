# Case files: units, key table, parser errors, --set, validation, round trips, built-in cases.
sf_add_test_exe(test_case ${CMAKE_CURRENT_SOURCE_DIR}/test_case.c)
add_test(NAME case COMMAND test_case)
set_tests_properties(case PROPERTIES LABELS "fast" TIMEOUT 60)
set_property(TEST case APPEND PROPERTY LABELS unit)
