# Files of the staggered grid that do not depend on the rank count: HDF5 checkpoints written on
# 2 ranks and read on 1 and the reverse (bit for bit), a resumed step equal to the uninterrupted
# one, a time-stepped flow on 2 ranks against 1 (solver tolerance) and against another 2-rank
# process (bit for bit).
sf_add_test_exe(test_stag_io ${CMAKE_CURRENT_SOURCE_DIR}/test_stag_io.c)
find_program(SF_MPIRUN NAMES mpirun mpiexec REQUIRED)
set(SF_MPIRUN2 ${SF_MPIRUN} --allow-run-as-root --oversubscribe -np 2)
set(sf_io_dir ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME stag_io.checkpoint_of_another_grid_is_refused
         COMMAND test_stag_io checkpoint_of_another_grid_is_refused WORKING_DIRECTORY ${sf_io_dir})
add_test(NAME stag_io.resume_is_uninterrupted COMMAND test_stag_io resume_is_uninterrupted
         WORKING_DIRECTORY ${sf_io_dir})
set_tests_properties(stag_io.checkpoint_of_another_grid_is_refused stag_io.resume_is_uninterrupted
                     PROPERTIES LABELS "fast;unit" ENVIRONMENT "OMP_NUM_THREADS=1"
                     FAIL_REGULAR_EXPRESSION "FAILED")
add_test(NAME stag_io.vtk_pieces_read_back COMMAND test_stag_io vtk_pieces_read_back
         WORKING_DIRECTORY ${sf_io_dir})
add_test(NAME stag_io.mpi2.vtk_pieces_read_back
         COMMAND ${SF_MPIRUN2} $<TARGET_FILE:test_stag_io> vtk_pieces_read_back
         WORKING_DIRECTORY ${sf_io_dir})
set_tests_properties(stag_io.vtk_pieces_read_back PROPERTIES LABELS "fast;unit"
                     ENVIRONMENT "OMP_NUM_THREADS=1" FAIL_REGULAR_EXPRESSION "FAILED")
set_tests_properties(stag_io.mpi2.vtk_pieces_read_back PROPERTIES LABELS "fast;unit;mpi"
                     ENVIRONMENT "OMP_NUM_THREADS=1" FAIL_REGULAR_EXPRESSION "FAILED" PROCESSORS 2)
add_test(NAME stag_io.mpi2.resume_is_uninterrupted
         COMMAND ${SF_MPIRUN2} $<TARGET_FILE:test_stag_io> resume_is_uninterrupted
         WORKING_DIRECTORY ${sf_io_dir})
set_tests_properties(stag_io.mpi2.resume_is_uninterrupted PROPERTIES LABELS "fast;unit;mpi"
                     ENVIRONMENT "OMP_NUM_THREADS=1" FAIL_REGULAR_EXPRESSION "FAILED" PROCESSORS 2
                     RESOURCE_LOCK stag_io_resume)
set_tests_properties(stag_io.resume_is_uninterrupted PROPERTIES RESOURCE_LOCK stag_io_resume)
# name test ranks mode file fixture-set fixture-needed
function(sf_stag_io_pair name test ranks mode file setup needs)
  if(ranks EQUAL 1)
    set(cmd $<TARGET_FILE:test_stag_io> ${test})
  else()
    set(cmd ${SF_MPIRUN2} $<TARGET_FILE:test_stag_io> ${test})
  endif()
  add_test(NAME stag_io.${name} COMMAND ${cmd})
  set_tests_properties(stag_io.${name} PROPERTIES LABELS "fast;unit;mpi" PROCESSORS ${ranks}
                       FAIL_REGULAR_EXPRESSION "FAILED"
                       ENVIRONMENT "OMP_NUM_THREADS=1;SF_STAG_CKPT=${sf_io_dir}/${file};SF_STAG_MODE=${mode}")
  if(setup)
    set_tests_properties(stag_io.${name} PROPERTIES FIXTURES_SETUP ${setup})
  endif()
  if(needs)
    set_tests_properties(stag_io.${name} PROPERTIES FIXTURES_REQUIRED ${needs})
  endif()
endfunction()
sf_stag_io_pair(checkpoint_written_on_2 checkpoint_any_ranks 2 write ckpt_r2.h5 ckpt_r2 "")
sf_stag_io_pair(checkpoint_read_on_1 checkpoint_any_ranks 1 read ckpt_r2.h5 "" ckpt_r2)
sf_stag_io_pair(checkpoint_written_on_1 checkpoint_any_ranks 1 write ckpt_r1.h5 ckpt_r1 "")
sf_stag_io_pair(checkpoint_read_on_2 checkpoint_any_ranks 2 read ckpt_r1.h5 "" ckpt_r1)
sf_stag_io_pair(step_on_1 step_ranks_agree 1 write step_r1.h5 step_r1 "")
sf_stag_io_pair(step_on_2_agrees_with_1 step_ranks_agree 2 tolerance step_r1.h5 "" step_r1)
sf_stag_io_pair(step_on_2 step_ranks_agree 2 write step_r2.h5 step_r2 "")
sf_stag_io_pair(step_on_2_same_bits_in_another_process step_ranks_agree 2 bits step_r2.h5 "" step_r2)
