# The LIGGGHTS peer (bench/liggghts_peer.c, bench/peers/liggghts_thin_silo.sh): the thin silo of
# spheres run by siloflow and by LIGGGHTS from the same deposit. Optional: built only where the
# Debian package liggghts is installed (scripts/install-deps.sh with SF_WITH_LIGGGHTS=1;
# docs/discrete-3d.md).
find_program(SF_LIGGGHTS_EXE NAMES liggghts lmp_serial lmp_mpi)
if(SF_LIGGGHTS_EXE)
  sf_add_bench(liggghts_peer ${CMAKE_CURRENT_SOURCE_DIR}/liggghts_peer.c
               ${CMAKE_CURRENT_SOURCE_DIR}/bench_csv.c ${CMAKE_CURRENT_SOURCE_DIR}/bench_sphere_silo.c)
  target_compile_definitions(liggghts_peer PRIVATE
                             SF_LIGGGHTS_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/peers/liggghts_thin_silo.sh")
  message(STATUS "LIGGGHTS found (${SF_LIGGGHTS_EXE}): bench/liggghts_peer is built")
else()
  message(STATUS "LIGGGHTS not found: bench/liggghts_peer is not built (optional)")
endif()
