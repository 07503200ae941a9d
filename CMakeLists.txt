# siloflow — granular discharge through a lateral orifice: continuum, discrete, analysis.
cmake_minimum_required(VERSION 3.25)
project(siloflow VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 17)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(SF_WERROR "Treat warnings as errors" OFF)
option(SF_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SF_SLOW_TESTS "Register the slow validation tier (make validate)" OFF)
option(SF_FUZZ "Build the libFuzzer harnesses (clang only)" OFF)
option(SF_BENCH "Build the benchmarks" ON)
option(SF_EXPERIMENTS "Build the research programs of experiments/ (make experiments)" OFF)
# Debug arena: sf_arena_alloc fills new memory with signalling NaNs instead of handing out
# whatever was there, so that a read before write traps (Debug builds trap FP exceptions).
if(CMAKE_BUILD_TYPE STREQUAL "Debug")
  set(SF_ARENA_POISON_DEFAULT ON)
else()
  set(SF_ARENA_POISON_DEFAULT OFF)
endif()
option(SF_ARENA_POISON "Fill arena allocations with signalling NaNs (default ON in Debug)"
       ${SF_ARENA_POISON_DEFAULT})

include(GNUInstallDirs)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
# PETSc (Debian petsc-dev) gives the distributed staggered grid (DMStag) and the linear solvers
# (KSP/PC, hypre); it is built on OpenMPI and links OpenMPI's parallel HDF5, so the project's
# HDF5 is that same variant: one HDF5 library in the process (docs/architecture.md,
# "Dependencies").
pkg_check_modules(PETSC REQUIRED IMPORTED_TARGET PETSc>=3.18)
# Debian's PETSc.pc carries its own build's flags (-D_FORTIFY_SOURCE=2, -Wdate-time): the
# project's flags stay its own; only PETSc's include directories and libraries are taken.
set_property(TARGET PkgConfig::PETSC PROPERTY INTERFACE_COMPILE_OPTIONS "")
pkg_check_modules(MPI REQUIRED IMPORTED_TARGET ompi-c)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5-openmpi)
find_package(OpenMP REQUIRED COMPONENTS C)

set(SF_WARNINGS -Wall -Wextra -pedantic -Wmissing-prototypes -Wshadow -Wstrict-prototypes
                -Wno-unused-parameter)
if(SF_WERROR)
  list(APPEND SF_WARNINGS -Werror)
endif()
# Bit-reproducibility (docs): no fused multiply-add contraction, on every compiler and build
# type, so gcc and clang round every product and sum alike (clang contracts by default, and gcc
# does in GNU mode or with an -march that has FMA).
add_compile_options(-ffp-contract=off)
set(SF_SAN_FLAGS "")
if(SF_SANITIZE)
  set(SF_SAN_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_compile_options(${SF_SAN_FLAGS})
  add_link_options(${SF_SAN_FLAGS})
endif()

# Built-in cases and sweeps, compiled in from cases/*.ini and sweeps/*.ini.
set(SF_GEN_DIR ${CMAKE_BINARY_DIR}/generated)
file(GLOB SF_CASE_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/cases/*.ini)
file(GLOB SF_SWEEP_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/sweeps/*.ini)
add_custom_command(
  OUTPUT ${SF_GEN_DIR}/builtin_cases.c
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${SF_GEN_DIR}/builtin_cases.c -DSYMBOL=sf_builtin_cases
          -DINPUT_DIR=${CMAKE_SOURCE_DIR}/cases -P ${CMAKE_SOURCE_DIR}/cmake/embed_texts.cmake
  DEPENDS ${SF_CASE_FILES} ${CMAKE_SOURCE_DIR}/cmake/embed_texts.cmake
  COMMENT "Embedding built-in cases")
add_custom_command(
  OUTPUT ${SF_GEN_DIR}/builtin_sweeps.c
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${SF_GEN_DIR}/builtin_sweeps.c -DSYMBOL=sf_builtin_sweeps
          -DINPUT_DIR=${CMAKE_SOURCE_DIR}/sweeps -P ${CMAKE_SOURCE_DIR}/cmake/embed_texts.cmake
  DEPENDS ${SF_SWEEP_FILES} ${CMAKE_SOURCE_DIR}/cmake/embed_texts.cmake
  COMMENT "Embedding built-in sweeps")

# The library: every layer except the command line.
# Layers, lowest first (docs/architecture.md): each folder includes only those before it.
set(SF_LAYERS core io grid geometry continuum discrete analysis run campaign)
set(SF_LIB_SOURCES "")
foreach(layer IN LISTS SF_LAYERS)
  file(GLOB layer_sources CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${layer}/*.c)
  list(APPEND SF_LIB_SOURCES ${layer_sources})
endforeach()
add_library(siloflow ${SF_LIB_SOURCES} ${SF_GEN_DIR}/builtin_cases.c ${SF_GEN_DIR}/builtin_sweeps.c)
target_include_directories(siloflow
  PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_compile_options(siloflow PRIVATE ${SF_WARNINGS})
target_compile_definitions(siloflow PRIVATE SF_VERSION_STRING="${PROJECT_VERSION}"
                           $<$<CONFIG:Debug>:SF_TRAP_FPE>)
if(SF_ARENA_POISON)
  target_compile_definitions(siloflow PRIVATE SF_ARENA_POISON)
endif()
target_link_libraries(siloflow PUBLIC PkgConfig::GSL PkgConfig::INIH PkgConfig::CJSON
                      PkgConfig::HDF5 PkgConfig::PETSC PkgConfig::MPI OpenMP::OpenMP_C m)
set_target_properties(siloflow PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0)

# The executable.
file(GLOB SF_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.c)
add_executable(siloflow_cli ${SF_CLI_SOURCES})
set_target_properties(siloflow_cli PROPERTIES OUTPUT_NAME siloflow)
target_include_directories(siloflow_cli PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_compile_options(siloflow_cli PRIVATE ${SF_WARNINGS})
target_link_libraries(siloflow_cli PRIVATE siloflow)

# Man page, generated by the executable from the same tables as --help.
add_custom_command(
  OUTPUT ${CMAKE_BINARY_DIR}/siloflow.1
  COMMAND siloflow_cli man > ${CMAKE_BINARY_DIR}/siloflow.1
  DEPENDS siloflow_cli
  COMMENT "Generating the man page")
add_custom_target(manpage ALL DEPENDS ${CMAKE_BINARY_DIR}/siloflow.1)

# pkg-config file and installation.
configure_file(${CMAKE_SOURCE_DIR}/cmake/siloflow.pc.in ${CMAKE_BINARY_DIR}/siloflow.pc @ONLY)
install(TARGETS siloflow siloflow_cli
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/include/siloflow DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_BINARY_DIR}/siloflow.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
install(FILES ${CMAKE_BINARY_DIR}/siloflow.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)

# Tests: one executable per area; each area registers itself in tests/<area>.cmake.
enable_testing()
add_subdirectory(tests)
if(SF_BENCH)
  add_subdirectory(bench)
endif()
if(SF_EXPERIMENTS)
  add_subdirectory(experiments)
endif()
if(SF_FUZZ)
  add_subdirectory(fuzz)
endif()
