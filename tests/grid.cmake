# Grid: the generic multigrid driver on manufactured Poisson/Helmholtz problems.
sf_add_test_exe(test_multigrid ${CMAKE_CURRENT_SOURCE_DIR}/test_multigrid.c)
add_test(NAME multigrid COMMAND test_multigrid)
set_tests_properties(multigrid PROPERTIES LABELS "fast")
# Unit tests of the multigrid module, and second order against manufactured exact solutions.
set_property(TEST multigrid APPEND PROPERTY LABELS unit validation)
