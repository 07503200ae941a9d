# Tests. Each area has a file tests/<area>.cmake that adds its executables with
# sf_add_test(NAME SOURCES... LABELS ...). Label `fast` marks tests that also run
# under ASan+UBSan in CI; label `slow` is registered only with SF_SLOW_TESTS (make validate).
# Beside the tier: `unit` (one module alone), `validation` (against exact solutions or
# published data), `answers` (stored answers, tests/answers), `e2e` (whole sweeps as processes).
# Labels are appended after the fact with set_property(TEST ... APPEND PROPERTY LABELS ...).
function(sf_add_test_exe name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/tests)
  target_compile_options(${name} PRIVATE ${SF_WARNINGS})
  target_compile_definitions(${name} PRIVATE SF_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/data"
                             SF_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                             $<$<BOOL:${SF_ARENA_POISON}>:SF_ARENA_POISON>)
  target_link_libraries(${name} PRIVATE siloflow)
endfunction()

set(SF_CLI $<TARGET_FILE:siloflow_cli>)
file(GLOB SF_TEST_AREAS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
list(SORT SF_TEST_AREAS)
foreach(area IN LISTS SF_TEST_AREAS)
  include(${area})
endforeach()
