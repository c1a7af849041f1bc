// A rank's brick of an HDF5 dataset, read as one hyperslab: collectively through MPI-IO where the
// communicator and the HDF5 build allow it, each rank on its own otherwise. The one file outside
// comm/ and volume/hdf5.cpp that sees <hdf5.h> and <mpi.h> is hdf5_read.cpp; this header needs
// neither.
#pragma once

#include <string>

#include "sortlast/comm/communicator.hpp"
#include "sortlast/volume/voxel_layout.hpp"

namespace sortlast {

// Whether HDF5 bricks are read collectively by default: true unless the environment variable
// SORTLAST_HDF5_INDEPENDENT is "1" (for comparing the two, bench/hdf5_read_bench.py).
bool hdf5_collective_by_default();

struct Hdf5BrickRead {
  VoxelArray voxels;  // the box's voxels, x fastest, in their compact type (layout_voxel_array)
  std::string how;    // how they were read, for the statistics
};

// Collective over `comm`: every rank calls it with its own box [lo, lo + size) of the HDF5 layout
// `layout`, an empty box too. When every rank passes `collective` true, `comm` is an MPI
// communicator (mpi_comm_of) and HDF5 was built for MPI, the ranks open the file through MPI-IO
// and read with collective transfers (a rank with an empty box selects nothing); otherwise each
// reads its hyperslab alone (read_hdf5_box). HDF5's own buffers (1 MiB of type conversion, 1 MiB
// of chunk cache by default) are not counted anywhere. Throws std::runtime_error naming the dataset.
Hdf5BrickRead read_hdf5_brick(Communicator& comm, const VoxelLayout& layout, const Dims3& lo, const Dims3& size,
                              bool collective);

}  // namespace sortlast
