# Architecture: the include-layer order of docs/architecture.md (cmake/check_layers.cmake), on
# the sources and, to show that it can fail, on a fixture where analysis includes an io header.
add_test(NAME layers COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
                             -P ${CMAKE_SOURCE_DIR}/cmake/check_layers.cmake)
set_tests_properties(layers PROPERTIES LABELS "fast;unit" PASS_REGULAR_EXPRESSION "files follow the layer order")
add_test(NAME layers.detects_a_violation
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/data/layers
                 -P ${CMAKE_SOURCE_DIR}/cmake/check_layers.cmake)
set_tests_properties(layers.detects_a_violation PROPERTIES LABELS "fast;unit"
                     PASS_REGULAR_EXPRESSION "includes siloflow/csv.h \\(layer io\\), which analysis may not use")

# The public headers compile: each alone (self-contained) and all together through the
# umbrella siloflow.h, in one translation unit, with the project's warnings (a build failure).
file(GLOB SF_PUBLIC_HEADER_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/include/siloflow/*.h)
set(SF_HEADER_CHECK_DIR ${CMAKE_CURRENT_BINARY_DIR}/header_check_sources)
set(SF_HEADER_CHECK_SOURCES "")
foreach(h IN LISTS SF_PUBLIC_HEADER_FILES)
  get_filename_component(name ${h} NAME_WE)
  set(src ${SF_HEADER_CHECK_DIR}/alone_${name}.c)
  file(CONFIGURE OUTPUT ${src} CONTENT "#include \"siloflow/${name}.h\"\nint sf_header_check_${name}(void);\nint sf_header_check_${name}(void) { return 0; }\n")
  list(APPEND SF_HEADER_CHECK_SOURCES ${src})
endforeach()
set(src ${SF_HEADER_CHECK_DIR}/umbrella.c)
file(CONFIGURE OUTPUT ${src} CONTENT "#include \"siloflow/siloflow.h\"\nint main(void) {\n  sf_init();\n  return 0;\n}\n")
add_executable(header_checks ${src} ${SF_HEADER_CHECK_SOURCES})
target_compile_options(header_checks PRIVATE ${SF_WARNINGS})
target_link_libraries(header_checks PRIVATE siloflow)
add_test(NAME headers.umbrella_compiles COMMAND header_checks)
set_tests_properties(headers.umbrella_compiles PROPERTIES LABELS "fast;unit")
