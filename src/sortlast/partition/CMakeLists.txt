# Partitioning: k-d bricks with ghost voxels, their distribution from rank 0, visibility order.
add_library(sortlast_partition kd_tree.cpp brick.cpp read_partition.cpp series_reader.cpp)
find_package(Threads REQUIRED)
target_link_libraries(sortlast_partition PUBLIC sortlast_volume sortlast_comm PRIVATE Threads::Threads $<BUILD_INTERFACE:sortlast_warnings>)
