// The partitioning phase without a rank that holds the whole volume: every rank finds its own
// k-d brick and reads (or generates) only that brick's voxels; whole-volume facts come from
// reductions.
#pragma once

#include <cstdint>

#include "sortlast/comm/communicator.hpp"
#include "sortlast/partition/brick.hpp"
#include "sortlast/partition/hdf5_read.hpp"
#include "sortlast/volume/load.hpp"

namespace sortlast {

struct ReadOptions {
  int ghost = kGhostVoxels;
  // Compressed input: rank 0 inflates the stream and holds at most this many bytes of whole z
  // planes at once (at least one plane), sending each rank its part of every slab as it passes.
  std::int64_t window_bytes = std::int64_t{16} << 20;
  std::int64_t chunk_bytes = std::int64_t{1} << 20;  // compressed input read at once
  // How far the frames' rays run along each axis (rays_along in render/camera.hpp), for the
  // k-d tree to cut planes they cross least (KdTree::build); all zero: the longest axis.
  Vec3d rays_along{0, 0, 0};
  // HDF5 datasets: read collectively through MPI-IO, or each rank alone (read_hdf5_brick).
  bool hdf5_collective = hdf5_collective_by_default();
};

// Collective over `comm`. Every rank resolves `request` (reading only headers), builds the same
// k-d tree of comm.size() bricks and obtains its brick with ghost voxels:
// - synthetic volumes: generated for the brick alone;
// - uncompressed files (raw, NRRD raw, .nii, .den, .mha/.mhd, .vti raw appended): positioned
//   reads of the brick's rows; .vti base64 or compressed blocks: only the characters or blocks
//   that hold the brick's rows are read and decoded;
// - HDF5 datasets: one hyperslab per rank, collective when options.hdf5_collective (hdf5_read.hpp);
// - compressed files (NRRD gzip, .nii.gz, compressed .mha/.mhd) and .vti ASCII arrays: read as
//   a stream by rank 0, which sends each rank its slabs; rank 0 holds at most 2 * window + chunk + 1 bytes besides its own brick
//   (a slab, one rank's part of it with a status byte, the compressed input).
// The value range (over finite voxels) and the NaN and infinite counts are reduced over ranks;
// every non-finite voxel is stored as NaN. On any failure every rank throws std::runtime_error
// with the same message (the first failing rank's), so that no rank hangs.
// With `first` (an earlier step of a series), the file must have first's dimensions and its
// bricks are first's (same k-d tree).
Partition read_partition(Communicator& comm, const VolumeRequest& request, const ReadOptions& options = {},
                         const Partition* first = nullptr);

// Throws std::runtime_error naming `source` when its dimensions are not those of `first`, the
// first step of a series.
void check_same_grid(const VolumeSource& source, const VolumeInfo& first);

// Collective: fills part.info's value range (of the finite voxels) and NaN and infinite counts
// from every rank's brick (each voxel counted by one rank), and stores every infinite voxel of
// this rank's brick as NaN.
void reduce_value_facts(Communicator& comm, Partition& part);

// The first failing rank's `error` on every rank, "" when every rank passed "". Collective.
std::string agreed_error(Communicator& comm, const std::string& error);

}  // namespace sortlast
