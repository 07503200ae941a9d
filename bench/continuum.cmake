# Continuum solver benchmark: the reference case, cost per step 32..256 cells, OpenMP speed-up.
sf_add_bench(continuum_reference ${CMAKE_CURRENT_SOURCE_DIR}/continuum_reference.c ${CMAKE_CURRENT_SOURCE_DIR}/bench_csv.c)
# The staggered grid's solves on PETSc (projection, viscous), 2D and a 3D box; mpirun -np 2 for
# the strong scaling.
sf_add_bench(stag_solvers ${CMAKE_CURRENT_SOURCE_DIR}/stag_solvers.c ${CMAKE_CURRENT_SOURCE_DIR}/bench_csv.c)
# One Navier–Stokes step on the staggered grid (advection, viscous solve, projection), 2D 64 x 256.
sf_add_bench(stag_step ${CMAKE_CURRENT_SOURCE_DIR}/stag_step.c ${CMAKE_CURRENT_SOURCE_DIR}/bench_csv.c)
# Strong scaling of the 3D step (a lid-driven cube of 100^3 cells): 1 rank against mpirun -np 2.
sf_add_bench(stag_scaling ${CMAKE_CURRENT_SOURCE_DIR}/stag_scaling.c ${CMAKE_CURRENT_SOURCE_DIR}/bench_csv.c)
