# The frame loop layer and the public Renderer over it.
sortlast_add_unit_test(brick_layout_test brick_layout_test.cpp)
target_link_libraries(brick_layout_test PRIVATE sortlast_pipeline)

sortlast_add_mpi_test(renderer_mpi_test RANKS 1 2 3 4 5 6 7 8 SOURCES renderer_mpi_test.cpp)
target_link_libraries(renderer_mpi_test PRIVATE sortlast_renderer sortlast_render)
