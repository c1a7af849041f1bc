# Partitioning: k-d bricks with ghost voxels, their distribution from rank 0, visibility order.
add_library(sortlast_partition kd_tree.cpp brick.cpp read_partition.cpp)
target_link_libraries(sortlast_partition PUBLIC sortlast_volume sortlast_comm PRIVATE $<BUILD_INTERFACE:sortlast_warnings>)
