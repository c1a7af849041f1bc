# Partitioning: k-d bricks with ghost voxels, their distribution from rank 0, visibility order.
add_library(sortlast_partition kd_tree.cpp brick.cpp read_partition.cpp series_reader.cpp)
find_package(Threads REQUIRED)
target_link_libraries(sortlast_partition PUBLIC sortlast_volume sortlast_comm PRIVATE Threads::Threads $<BUILD_INTERFACE:sortlast_warnings>)
# HDF5 bricks (hdf5_read.cpp): collective hyperslab reads through MPI-IO with a parallel HDF5.
target_sources(sortlast_partition PRIVATE hdf5_read.cpp)
target_link_libraries(sortlast_partition PRIVATE HDF5::HDF5)
target_compile_definitions(sortlast_partition PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
