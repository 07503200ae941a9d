# libFuzzer harnesses of the case system (SF_FUZZ=ON, CC=clang; run by scripts/run-fuzz.sh,
# `make fuzz`). The core layer (src/core: the parser, units, key table, errors) is compiled
# a second time into siloflow_fuzz_core with coverage instrumentation, AddressSanitizer and
# UndefinedBehaviorSanitizer, so that the rest of the fuzz build stays an ordinary build.
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SF_FUZZ=ON needs clang's libFuzzer: configure with CC=clang")
endif()

set(SF_FUZZ_SAN -fsanitize=address,undefined -fno-sanitize-recover=undefined
                -fno-omit-frame-pointer -g)

add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/builtin_cases.c
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/builtin_cases.c
          -DSYMBOL=sf_builtin_cases -DINPUT_DIR=${CMAKE_SOURCE_DIR}/cases
          -P ${CMAKE_SOURCE_DIR}/cmake/embed_texts.cmake
  DEPENDS ${SF_CASE_FILES} ${CMAKE_SOURCE_DIR}/cmake/embed_texts.cmake
  COMMENT "Embedding built-in cases (fuzz)")

file(GLOB SF_FUZZ_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/core/*.c)
add_library(siloflow_fuzz_core STATIC ${SF_FUZZ_CORE_SOURCES}
            ${CMAKE_CURRENT_BINARY_DIR}/builtin_cases.c)
target_include_directories(siloflow_fuzz_core PUBLIC ${CMAKE_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_compile_definitions(siloflow_fuzz_core PRIVATE SF_VERSION_STRING="${PROJECT_VERSION}")
target_compile_options(siloflow_fuzz_core PRIVATE -fsanitize=fuzzer-no-link ${SF_FUZZ_SAN})
target_link_libraries(siloflow_fuzz_core PUBLIC PkgConfig::GSL PkgConfig::INIH m)

foreach(harness fuzz_case_load fuzz_case_set)
  add_executable(${harness} ${CMAKE_CURRENT_SOURCE_DIR}/${harness}.c)
  target_include_directories(${harness} PRIVATE ${CMAKE_SOURCE_DIR}/src)
  target_compile_options(${harness} PRIVATE ${SF_WARNINGS} -fsanitize=fuzzer ${SF_FUZZ_SAN})
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer ${SF_FUZZ_SAN})
  target_link_libraries(${harness} PRIVATE siloflow_fuzz_core)
endforeach()
