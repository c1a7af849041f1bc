#include "sortlast/partition/series_reader.hpp"

#include <stdexcept>

#include "sortlast/base/clock.hpp"
#include "sortlast/volume/synthetic.hpp"

namespace sortlast {

bool reads_alone(const VolumeSource& source) {
  // HDF5 goes through read_partition: its collective read is MPI, which only the main thread calls.
  return source.synthetic.has_value() || (!source.layout.streamed() && source.layout.hdf5_dataset.empty());
}

// What the thread of prefetch() found: the file's header and this rank's voxels, or an error.
struct SeriesReader::Fetched {
  VolumeSource source;
  bool alone = false;  // read here (else take() reads it with the other ranks)
  VoxelArray voxels;
  std::string how, error;
  double seconds = 0;
};

SeriesReader::SeriesReader(Communicator& comm, const Partition& first, const ReadOptions& options)
    : comm_(comm), options_(options) {
  shape_.info = first.info;
  shape_.tree = first.tree;
  shape_.brick.owned = first.brick.owned;
  shape_.brick.origin = first.brick.origin;
  shape_.brick.dims = first.brick.dims;
}

SeriesReader::~SeriesReader() {
  if (pending_.valid()) pending_.wait();
}

void SeriesReader::prefetch(const VolumeRequest& request) {
  if (pending_.valid()) pending_.wait();
  pending_spec_ = request.spec;
  const Brick shape{shape_.brick.owned, shape_.brick.origin, shape_.brick.dims, {}};
  const VolumeInfo first = shape_.info;
  pending_ = std::async(std::launch::async, [request, shape, first] {
    auto f = std::make_unique<Fetched>();
    const double start = seconds_now();
    f->error = attempt([&] {
      f->source = resolve_volume(request.spec, request.data_dir, request.raw, request.array);
      check_same_grid(f->source, first);
      f->alone = reads_alone(f->source);
      if (!f->alone) return;
      if (f->source.synthetic) {
        f->how = "generated per brick";
        f->voxels = VoxelArray(synthetic_box(*f->source.synthetic, shape.origin, shape.dims));
      } else {
        f->how = f->source.layout.encoded ? f->source.layout.encoded->how() : "positioned reads";
        f->voxels = read_layout_box(f->source.layout, shape.origin, shape.dims);
      }
    });
    f->seconds = seconds_now() - start;
    return f;
  });
}

Partition SeriesReader::take(const VolumeRequest& request, double& waited, bool& overlapped) {
  const double start = seconds_now();
  std::unique_ptr<Fetched> f;
  if (pending_.valid() && pending_spec_ == request.spec) f = pending_.get();
  else if (pending_.valid()) pending_.wait();
  waited = seconds_now() - start;
  // Every rank read the same header, so they agree on reading alone unless one failed.
  const bool alone = f && f->error.empty() && f->alone;
  const std::string agreed = agreed_error(comm_, f ? f->error : std::string());
  if (!agreed.empty()) throw std::runtime_error(agreed);
  if (comm_.min(std::int64_t{alone ? 1 : 0}) == 0) {
    overlapped = false;
    Partition part = read_partition(comm_, request, options_, &shape_);
    waited = seconds_now() - start;
    return part;
  }
  overlapped = true;
  Partition part;
  part.info.dims = f->source.dims();
  part.info.spacing = f->source.spacing();
  part.info.source = f->source.source;
  part.info.origin = f->source.origin();
  part.tree = shape_.tree;
  part.brick.owned = shape_.brick.owned;
  part.brick.origin = shape_.brick.origin;
  part.brick.dims = shape_.brick.dims;
  part.brick.voxels = std::move(f->voxels);
  part.read.how = f->how + ", while the previous frame ran";
  part.read_seconds = f->seconds;
  reduce_value_facts(comm_, part);
  part.seconds = f->seconds;
  return part;
}

}  // namespace sortlast
