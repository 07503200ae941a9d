# The Siconos peer (bench/siconos_peer.c): Siconos numerics' friction-contact solvers on recorded
# contact problems, against siloflow's. Optional: built only where libsiconos-numerics-dev is
# installed (scripts/install-deps.sh installs it with SF_BENCH_SICONOS=1; docs/discrete.md).
find_path(SF_SICONOS_NUMERICS_INCLUDE fc2d_Solvers.h PATH_SUFFIXES siconos/numerics)
find_library(SF_SICONOS_NUMERICS_LIB siconos_numerics)
if(SF_SICONOS_NUMERICS_INCLUDE AND SF_SICONOS_NUMERICS_LIB)
  get_filename_component(sf_siconos_root ${SF_SICONOS_NUMERICS_INCLUDE} DIRECTORY)
  sf_add_bench(siconos_peer ${CMAKE_CURRENT_SOURCE_DIR}/siconos_peer.c
               ${CMAKE_CURRENT_SOURCE_DIR}/bench_silo.c ${CMAKE_CURRENT_SOURCE_DIR}/bench_csv.c)
  target_include_directories(siconos_peer SYSTEM PRIVATE ${SF_SICONOS_NUMERICS_INCLUDE}
                             ${sf_siconos_root} /usr/include/suitesparse)
  target_link_libraries(siconos_peer PRIVATE ${SF_SICONOS_NUMERICS_LIB} m)
  message(STATUS "Siconos numerics found: bench/siconos_peer is built")
else()
  message(STATUS "Siconos numerics not found: bench/siconos_peer is not built (optional)")
endif()
