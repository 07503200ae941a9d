# Discrete solver: the reference case at 1 and 2 threads and the cost per step versus N.
sf_add_bench(discrete_reference ${CMAKE_CURRENT_SOURCE_DIR}/discrete_reference.c
             ${CMAKE_CURRENT_SOURCE_DIR}/bench_silo.c)
# Where the error of a capped NLGS solve sits: velocity error against a long solve, and the
# part of it that rigid motions of clumps of disks capture.
sf_add_bench(nlgs_error_scales ${CMAKE_CURRENT_SOURCE_DIR}/nlgs_error_scales.c
             ${CMAKE_CURRENT_SOURCE_DIR}/bench_silo.c)
# A semismooth Newton solver with GMRES on the same recorded problem, against the NLGS.
sf_add_bench(nlgs_newton ${CMAKE_CURRENT_SOURCE_DIR}/nlgs_newton.c
             ${CMAKE_CURRENT_SOURCE_DIR}/bench_silo.c)
