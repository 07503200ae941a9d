# Discrete solver: the reference case at 1 and 2 threads and the cost per step versus N.
sf_add_bench(discrete_reference ${CMAKE_CURRENT_SOURCE_DIR}/discrete_reference.c
             ${CMAKE_CURRENT_SOURCE_DIR}/bench_silo.c ${CMAKE_CURRENT_SOURCE_DIR}/bench_csv.c)
