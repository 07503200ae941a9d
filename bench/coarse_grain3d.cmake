# The slab-field sample of sphere packings (coarse_grain3d.h) on 20000 spheres.
sf_add_bench(coarse_grain3d ${CMAKE_CURRENT_SOURCE_DIR}/coarse_grain3d.c
             ${CMAKE_CURRENT_SOURCE_DIR}/bench_csv.c)
