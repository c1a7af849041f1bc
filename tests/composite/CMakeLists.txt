sortlast_add_unit_test(schedule_test schedule_test.cpp schedule_oracle.cpp)
target_link_libraries(schedule_test PRIVATE sortlast_composite)

sortlast_add_unit_test(simulator_test simulator_test.cpp)
target_link_libraries(simulator_test PRIVATE sortlast_composite)
target_include_directories(simulator_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)

sortlast_add_unit_test(depth_simulator_test depth_simulator_test.cpp)
target_link_libraries(depth_simulator_test PRIVATE sortlast_composite)
target_include_directories(depth_simulator_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)

sortlast_add_mpi_test(composite_mpi_test RANKS 1 2 3 4 5 6 7 8 12 16 SOURCES composite_mpi_test.cpp)
target_link_libraries(composite_mpi_test PRIVATE sortlast_composite)
target_include_directories(composite_mpi_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)

sortlast_add_mpi_test(compositor_mpi_test RANKS 1 2 3 4 5 8 12 SOURCES compositor_mpi_test.cpp)
target_link_libraries(compositor_mpi_test PRIVATE sortlast_composite)
target_include_directories(compositor_mpi_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)

sortlast_add_mpi_test(depth_mpi_test RANKS 1 2 3 4 5 6 7 8 SOURCES depth_mpi_test.cpp)
target_link_libraries(depth_mpi_test PRIVATE sortlast_composite)
target_include_directories(depth_mpi_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
