# Geometry: the silo description (open boundary points, outlet coordinates, flow-rate scalings).
sf_add_test_exe(test_geometry ${CMAKE_CURRENT_SOURCE_DIR}/test_geometry.c)
add_test(NAME geometry COMMAND test_geometry)
set_tests_properties(geometry PROPERTIES LABELS "fast")
