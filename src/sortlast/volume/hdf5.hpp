// HDF5 volumes: a 3-D dataset of a file, named on the command line as "file.h5:/group/dataset".
// The dataset's C-order shape (nz, ny, nx) gives dims {nx, ny, nz}: x is the fastest axis, as in
// every other reader. HDF5 itself reads the file (any byte order, contiguous or chunked, with any
// filter the library has, such as gzip); this header keeps <hdf5.h>, and the <mpi.h> a parallel
// HDF5 build brings with it, out of the code that includes it.
//
// Geometry from the dataset's attributes, when present:
// - spacing: "spacing", 3 numbers in x, y, z order; else "element_size_um", 3 numbers in the
//   dataset's axis order z, y, x (as Fiji's and ilastik's HDF5 files keep it); else 1, 1, 1.
// - origin: "origin", 3 numbers in x, y, z order; else 0, 0, 0.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "sortlast/volume/voxel_layout.hpp"

namespace sortlast {

// A --volume that names an HDF5 dataset: the file and the dataset's absolute path in it.
struct Hdf5Name {
  std::filesystem::path file;
  std::string dataset;
};

// `spec` split at the first ":/" that follows a file name ending .h5, .hdf5 or .he5 (any case);
// nullopt when `spec` has no such part (then it is no HDF5 dataset name).
std::optional<Hdf5Name> split_hdf5_name(const std::string& spec);

// True when `path` ends .h5, .hdf5 or .he5 (any case): an HDF5 file, which needs a dataset.
bool has_hdf5_extension(const std::filesystem::path& path);

// The layout of dataset `dataset` of the HDF5 file `file`, read from the file's metadata only:
// dims, voxel type (integers of 1, 2 or 4 bytes, either sign; floats of 4 or 8 bytes), spacing
// and origin (see above). Throws std::runtime_error with one line that names "file:dataset" for
// a missing file, a file that is not HDF5, a missing dataset, a dataset that is not 3-D, of
// another type or of absurd dims, and a malformed geometry attribute.
VoxelLayout hdf5_layout(const std::filesystem::path& file, const std::string& dataset);

// How a box read reaches the file: HDF5 property lists as hid_t values, 0 (H5P_DEFAULT) for the
// library's defaults. The collective read of partition/hdf5_read.cpp passes MPI-IO ones.
struct Hdf5Access {
  std::int64_t file_access = 0;  // for H5Fopen
  std::int64_t transfer = 0;     // for H5Dread
  bool collective = false;       // every rank of the file access's communicator calls, empty boxes too
};

// The voxels of the box [lo, lo + size) of an HDF5 layout, x fastest, in their compact type (see
// layout_voxel_array), read as one hyperslab. A collective `access` opens, reads and closes even
// for an empty box (selecting nothing), as MPI-IO needs of every rank. Throws std::logic_error for
// a box outside the volume, std::runtime_error naming the dataset when HDF5 fails.
VoxelArray read_hdf5_box(const VoxelLayout& layout, const Dims3& lo, const Dims3& size,
                         const Hdf5Access& access = {});

}  // namespace sortlast
