# Volumes, partitioning and rendering: unit tests, and MPI tests of the whole pipeline.
sortlast_add_unit_test(volume_reader_test volume_reader_test.cpp)
target_link_libraries(volume_reader_test PRIVATE sortlast_render ZLIB::ZLIB)

sortlast_add_unit_test(partition_test partition_test.cpp)
target_link_libraries(partition_test PRIVATE sortlast_render)

sortlast_add_unit_test(render_test render_test.cpp)
target_link_libraries(render_test PRIVATE sortlast_render)

sortlast_add_mpi_test(render_mpi_test RANKS 1 2 4 8 16 SOURCES render_mpi_test.cpp)
target_link_libraries(render_mpi_test PRIVATE sortlast_render sortlast_composite)

sortlast_add_mpi_test(read_partition_mpi_test RANKS 1 2 3 4 5 6 7 8 SOURCES read_partition_mpi_test.cpp)
target_link_libraries(read_partition_mpi_test PRIVATE sortlast_partition ZLIB::ZLIB)

# The command on bad input, on several ranks: one clear error, non-zero exit, no hang.
if(TARGET sortlast)
  foreach(p IN ITEMS 4)
    add_test(NAME render_cli_test.np${p}
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/render_cli_test.sh ${p} ${SORTLAST_MPIRUN} -- $<TARGET_FILE:sortlast>)
    set_tests_properties(render_cli_test.np${p} PROPERTIES TIMEOUT 300 LABELS mpi)
  endforeach()
endif()

sortlast_add_unit_test(render_threads_test render_threads_test.cpp)
target_link_libraries(render_threads_test PRIVATE sortlast_render)

sortlast_add_unit_test(compact_voxels_test compact_voxels_test.cpp)
target_link_libraries(compact_voxels_test PRIVATE sortlast_render)

sortlast_add_unit_test(render_simd_test render_simd_test.cpp)
target_link_libraries(render_simd_test PRIVATE sortlast_render)

sortlast_add_unit_test(render_controls_test render_controls_test.cpp)
target_link_libraries(render_controls_test PRIVATE sortlast_render)
