// The steps of a time series, one file each (`run/step_%04d.vti`), read with the k-d bricks of
// the first step: every rank reads only its brick of every file. Where a rank can read its brick
// alone (positioned or block reads: raw, NRRD raw, .nii, .den, .vti, .mha/.mhd uncompressed,
// synthetic volumes), the next step is read on a thread of its own while the current frame
// renders and composites; a file read with the other ranks (a compressed stream that rank 0
// inflates, a collective HDF5 read) is read when it is taken.
#pragma once

#include <future>
#include <memory>
#include <string>

#include "sortlast/comm/communicator.hpp"
#include "sortlast/partition/read_partition.hpp"

namespace sortlast {

// Whether a rank reads its brick of `source` without the other ranks.
bool reads_alone(const VolumeSource& source);

class SeriesReader {
 public:
  // Steps to come are read with the bricks of `first` (which the reader copies the shape of)
  // and must have its dimensions.
  SeriesReader(Communicator& comm, const Partition& first, const ReadOptions& options = {});
  ~SeriesReader();  // waits for a read under way
  SeriesReader(const SeriesReader&) = delete;
  SeriesReader& operator=(const SeriesReader&) = delete;

  // Starts reading this rank's brick of `request` on a thread of its own when the file allows
  // it (else take() reads it). Not collective; one read at a time.
  void prefetch(const VolumeRequest& request);

  // The step of `request`, collectively: the prefetched brick (waiting for it if the read is
  // still under way), or one read now. Every rank throws the same std::runtime_error when any
  // rank fails (no such file, other dimensions, a bad file). `waited` gets the seconds this
  // rank waited for it, `overlapped` whether it was read while the previous frame ran.
  Partition take(const VolumeRequest& request, double& waited, bool& overlapped);

 private:
  struct Fetched;
  Communicator& comm_;
  ReadOptions options_;
  Partition shape_;  // the first step without its voxels: info, tree, this rank's brick box
  std::string pending_spec_;
  std::future<std::unique_ptr<Fetched>> pending_;
};

}  // namespace sortlast
