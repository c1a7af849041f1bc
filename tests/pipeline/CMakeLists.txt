# The frame loop layer and the public Renderer over it.
sortlast_add_unit_test(brick_layout_test brick_layout_test.cpp)
target_link_libraries(brick_layout_test PRIVATE sortlast_pipeline)

sortlast_add_mpi_test(renderer_mpi_test RANKS 1 2 3 4 5 6 7 8 SOURCES renderer_mpi_test.cpp)
target_link_libraries(renderer_mpi_test PRIVATE sortlast_renderer sortlast_render)
target_include_directories(renderer_mpi_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# The C API from C, at several process counts.
add_executable(renderer_c_test renderer_c_test.c)
set_target_properties(renderer_c_test PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
                      LINKER_LANGUAGE CXX)
target_link_libraries(renderer_c_test PRIVATE sortlast_renderer m sortlast_warnings)
foreach(p 1 2 3 4 8)
  add_test(NAME renderer_c_test.np${p} COMMAND ${SORTLAST_MPIRUN} -n ${p} $<TARGET_FILE:renderer_c_test>)
  set_tests_properties(renderer_c_test.np${p} PROPERTIES TIMEOUT 120 LABELS "mpi")
endforeach()

# The in-situ example (examples/insitu/heat.cpp): a heat equation on an MPI_Cart grid rendering
# its own blocks; the test runs it and checks that the numbered PNGs were written.
add_executable(insitu_heat ${PROJECT_SOURCE_DIR}/examples/insitu/heat.cpp)
target_link_libraries(insitu_heat PRIVATE sortlast_renderer sortlast_warnings)
string(REPLACE ";" " " _mpirun "${SORTLAST_MPIRUN}")
foreach(p 1 4 6)
  set(_dir ${CMAKE_CURRENT_BINARY_DIR}/insitu_np${p})
  add_test(NAME insitu.heat.np${p}
           COMMAND bash -c "rm -rf ${_dir} && mkdir -p ${_dir} && ${_mpirun} -n ${p} $<TARGET_FILE:insitu_heat> 40 20 ${_dir} && test -s ${_dir}/heat_0020.png && test -s ${_dir}/heat_0040.png")
  set_tests_properties(insitu.heat.np${p} PROPERTIES TIMEOUT 300 LABELS mpi)
endforeach()

# A Renderer's later frames of one size allocate no image (operator new and the pixel allocator
# counted), at several process counts.
sortlast_add_mpi_test(renderer_alloc_mpi_test RANKS 1 2 3 4 SOURCES renderer_alloc_mpi_test.cpp)
target_link_libraries(renderer_alloc_mpi_test PRIVATE sortlast_renderer sortlast_render)
target_include_directories(renderer_alloc_mpi_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
