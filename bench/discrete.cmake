# Discrete solver: the reference case at 1 and 2 threads and the cost per step versus N.
sf_add_bench(discrete_reference ${CMAKE_CURRENT_SOURCE_DIR}/discrete_reference.c
             ${CMAKE_CURRENT_SOURCE_DIR}/bench_silo.c ${CMAKE_CURRENT_SOURCE_DIR}/bench_csv.c)
# The coarse-graining sample of the discrete outputs (coarse_grain.h) on 10000 disks.
sf_add_bench(coarse_grain ${CMAKE_CURRENT_SOURCE_DIR}/coarse_grain.c
             ${CMAKE_CURRENT_SOURCE_DIR}/bench_csv.c)
