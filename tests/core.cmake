# Core: status codes, arena, RNG, progress.
sf_add_test_exe(test_core ${CMAKE_CURRENT_SOURCE_DIR}/test_core.c)
add_test(NAME core COMMAND test_core)
set_tests_properties(core PROPERTIES LABELS "fast")
set_property(TEST core APPEND PROPERTY LABELS unit)
