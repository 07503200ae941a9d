# VOF advection: cells x steps per second in 3D (100^3) and 2D (1000^2), 1 and 2 threads.
sf_add_bench(vof_advection ${CMAKE_CURRENT_SOURCE_DIR}/vof_advection.c ${CMAKE_CURRENT_SOURCE_DIR}/bench_csv.c)
