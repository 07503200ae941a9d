# Discrete solver in 3D: a random deposit of spheres in the thin silo box.
sf_add_bench(spheres_thin_box ${CMAKE_CURRENT_SOURCE_DIR}/spheres_thin_box.c
             ${CMAKE_CURRENT_SOURCE_DIR}/bench_csv.c)
# The thin rectangular silo of spheres: deposit, opening, discharge with re-insertion.
sf_add_bench(sphere_silo_discharge ${CMAKE_CURRENT_SOURCE_DIR}/sphere_silo_discharge.c
             ${CMAKE_CURRENT_SOURCE_DIR}/bench_sphere_silo.c ${CMAKE_CURRENT_SOURCE_DIR}/bench_csv.c)
