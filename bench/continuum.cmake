# Continuum solver benchmark: the reference case, cost per step 32..256 cells, OpenMP speed-up.
sf_add_bench(continuum_reference ${CMAKE_CURRENT_SOURCE_DIR}/continuum_reference.c ${CMAKE_CURRENT_SOURCE_DIR}/bench_csv.c)
