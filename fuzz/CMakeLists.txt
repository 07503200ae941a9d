# libFuzzer harnesses of the case system and of the sweep parser (SF_FUZZ=ON, CC=clang; run
# by scripts/run-fuzz.sh, `make fuzz`). The core layer (src/core: the parser, units, key table,
# errors) is compiled a second time into siloflow_fuzz_core with coverage instrumentation,
# AddressSanitizer and UndefinedBehaviorSanitizer, and the sweep parser with its expansion and
# command lines (src/campaign/sweep_spec.c, sweep_case.c, sweep_emit.c: they need only the core)
# into siloflow_fuzz_sweep, so that the rest of the fuzz build stays an ordinary build.
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SF_FUZZ=ON needs clang's libFuzzer: configure with CC=clang")
endif()

set(SF_FUZZ_SAN -fsanitize=address,undefined -fno-sanitize-recover=undefined
                -fno-omit-frame-pointer -g)

# The built-in cases and sweeps, embedded as in the main build.
foreach(kind cases sweeps)
  string(TOUPPER ${kind} KIND)
  string(REGEX REPLACE "S$" "" KIND ${KIND})
  add_custom_command(
    OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/builtin_${kind}.c
    COMMAND ${CMAKE_COMMAND} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/builtin_${kind}.c
            -DSYMBOL=sf_builtin_${kind} -DINPUT_DIR=${CMAKE_SOURCE_DIR}/${kind}
            -P ${CMAKE_SOURCE_DIR}/cmake/embed_texts.cmake
    DEPENDS ${SF_${KIND}_FILES} ${CMAKE_SOURCE_DIR}/cmake/embed_texts.cmake
    COMMENT "Embedding built-in ${kind} (fuzz)")
endforeach()

file(GLOB SF_FUZZ_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/core/*.c)
add_library(siloflow_fuzz_core STATIC ${SF_FUZZ_CORE_SOURCES}
            ${CMAKE_CURRENT_BINARY_DIR}/builtin_cases.c)
target_include_directories(siloflow_fuzz_core PUBLIC ${CMAKE_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_compile_definitions(siloflow_fuzz_core PRIVATE SF_VERSION_STRING="${PROJECT_VERSION}")
target_compile_options(siloflow_fuzz_core PRIVATE -fsanitize=fuzzer-no-link ${SF_FUZZ_SAN})
target_link_libraries(siloflow_fuzz_core PUBLIC PkgConfig::GSL PkgConfig::INIH m)

add_library(siloflow_fuzz_sweep STATIC
            ${CMAKE_SOURCE_DIR}/src/campaign/sweep_spec.c
            ${CMAKE_SOURCE_DIR}/src/campaign/sweep_case.c
            ${CMAKE_SOURCE_DIR}/src/campaign/sweep_emit.c
            ${CMAKE_CURRENT_BINARY_DIR}/builtin_sweeps.c)
target_include_directories(siloflow_fuzz_sweep PUBLIC ${CMAKE_SOURCE_DIR}/include
                           ${CMAKE_SOURCE_DIR}/src)
target_compile_options(siloflow_fuzz_sweep PRIVATE -fsanitize=fuzzer-no-link ${SF_FUZZ_SAN})
target_link_libraries(siloflow_fuzz_sweep PUBLIC siloflow_fuzz_core PkgConfig::CJSON)

foreach(harness fuzz_case_load fuzz_case_set fuzz_sweep_load)
  add_executable(${harness} ${CMAKE_CURRENT_SOURCE_DIR}/${harness}.c)
  target_include_directories(${harness} PRIVATE ${CMAKE_SOURCE_DIR}/src)
  target_compile_options(${harness} PRIVATE ${SF_WARNINGS} -fsanitize=fuzzer ${SF_FUZZ_SAN})
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer ${SF_FUZZ_SAN})
  target_link_libraries(${harness} PRIVATE siloflow_fuzz_core)
endforeach()
target_link_libraries(fuzz_sweep_load PRIVATE siloflow_fuzz_sweep)
