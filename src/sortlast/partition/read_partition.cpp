#include "sortlast/base/clock.hpp"
#include "sortlast/partition/read_partition.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "sortlast/volume/synthetic.hpp"

namespace sortlast {

namespace {

constexpr int kSlabTag = 3102;
constexpr std::byte kSlabData{0}, kSlabError{1};


Dims3 box_size(const Box3& b) {
  return {std::max<std::int64_t>(0, b.hi[0] - b.lo[0]), std::max<std::int64_t>(0, b.hi[1] - b.lo[1]),
          std::max<std::int64_t>(0, b.hi[2] - b.lo[2])};
}

// The compressed path's slabs: z planes [k * planes, (k + 1) * planes), the same on every rank.
struct Slabs {
  std::int64_t planes = 1, count = 0;
  Slabs(const VoxelLayout& layout, std::int64_t window_bytes) {
    const std::int64_t plane_bytes = layout.dims[0] * layout.dims[1] * static_cast<std::int64_t>(voxel_bytes(layout.type));
    planes = std::max<std::int64_t>(1, window_bytes / plane_bytes);
    count = (layout.dims[2] + planes - 1) / planes;
  }
  std::int64_t lo(std::int64_t k) const { return k * planes; }
  // The planes of slab k inside the stored box `s`: [z0, z1), empty when z0 >= z1.
  std::pair<std::int64_t, std::int64_t> part(std::int64_t k, const Box3& s, std::int64_t nz) const {
    if (s.empty()) return {0, 0};
    return {std::max(lo(k), s.lo[2]), std::min({lo(k) + planes, nz, s.hi[2]})};
  }
};

// Rank 0 inflates the stream slab by slab and sends every rank the rows of its stored box in
// each slab it overlaps; a failure is sent to every rank still waiting, in place of its slabs.
void stream_from_root(Communicator& comm, const VoxelLayout& layout, const KdTree& tree, const ReadOptions& options,
                      Brick& mine, BrickReadReport& report) {
  const Slabs slabs(layout, options.window_bytes);
  const auto vb = static_cast<std::int64_t>(voxel_bytes(layout.type));
  const std::int64_t nx = layout.dims[0], ny = layout.dims[1], nz = layout.dims[2];
  std::vector<Box3> stored(static_cast<std::size_t>(comm.size()));
  for (int r = 0; r < comm.size(); ++r)
    stored[static_cast<std::size_t>(r)] = stored_voxels(tree.brick(r), layout.dims, options.ghost);
  std::vector<std::byte> slab, message;
  std::int64_t k = 0;
  std::string error = attempt([&] {
    InflatedVoxelStream stream(layout, options.chunk_bytes);
    for (; k < slabs.count; ++k) {
      const std::int64_t planes = std::min(slabs.planes, nz - slabs.lo(k));
      slab.resize(static_cast<std::size_t>(planes * nx * ny * vb));
      stream.read_exact(slab);
      for (int r = 0; r < comm.size(); ++r) {
        const Box3& s = stored[static_cast<std::size_t>(r)];
        const auto [z0, z1] = slabs.part(k, s, nz);
        if (z0 >= z1) continue;
        const Dims3 size = box_size(s);
        const std::int64_t row_bytes = size[0] * vb;
        message.resize(static_cast<std::size_t>(1 + (z1 - z0) * size[1] * row_bytes));
        message[0] = kSlabData;
        std::byte* out = message.data() + 1;
        for (std::int64_t z = z0; z < z1; ++z)
          for (std::int64_t y = s.lo[1]; y < s.hi[1]; ++y) {
            const std::int64_t at = (((z - slabs.lo(k)) * ny + y) * nx + s.lo[0]) * vb;
            std::memcpy(out, slab.data() + at, static_cast<std::size_t>(row_bytes));
            out += row_bytes;
          }
        report.staging_peak_bytes =
            std::max(report.staging_peak_bytes, static_cast<std::int64_t>(slab.capacity() + message.capacity()) +
                                                    stream.chunk_bytes());
        if (r == 0) {
          decode_layout_voxels(layout, std::span(message).subspan(1), mine.voxels, (z0 - s.lo[2]) * size[0] * size[1]);
        } else {
          comm.send(r, message, kSlabTag);
        }
      }
    }
    stream.finish();
  });
  if (error.empty() || k >= slabs.count) {
    if (!error.empty()) throw std::runtime_error(error);
    return;
  }
  // Slab k failed before any of it was sent: every rank expecting slab k or later gets the error.
  message.assign(1, kSlabError);
  message.insert(message.end(), reinterpret_cast<const std::byte*>(error.data()),
                 reinterpret_cast<const std::byte*>(error.data() + error.size()));
  for (int r = 1; r < comm.size(); ++r) {
    const Box3& s = stored[static_cast<std::size_t>(r)];
    if (!s.empty() && s.hi[2] > slabs.lo(k)) comm.send(r, message, kSlabTag);
  }
  throw std::runtime_error(error);
}

// Every rank but 0: receives its part of each slab its stored box overlaps, or an error.
void receive_slabs(Communicator& comm, const VoxelLayout& layout, const ReadOptions& options, Brick& mine,
                   BrickReadReport& report) {
  const Slabs slabs(layout, options.window_bytes);
  const auto vb = static_cast<std::int64_t>(voxel_bytes(layout.type));
  const Box3 s{mine.origin, {mine.origin[0] + mine.dims[0], mine.origin[1] + mine.dims[1], mine.origin[2] + mine.dims[2]}};
  Bytes message;
  for (std::int64_t k = 0; k < slabs.count; ++k) {
    const auto [z0, z1] = slabs.part(k, s, layout.dims[2]);
    if (z0 >= z1) continue;
    comm.receive(0, message, kSlabTag);
    report.staging_peak_bytes = std::max(report.staging_peak_bytes, static_cast<std::int64_t>(message.capacity()));
    if (message.empty()) throw std::runtime_error("empty slab message from rank 0");
    if (message[0] == kSlabError)
      throw std::runtime_error(std::string(reinterpret_cast<const char*>(message.data()) + 1, message.size() - 1));
    const std::int64_t voxels = (z1 - z0) * mine.dims[0] * mine.dims[1];
    if (message[0] != kSlabData || static_cast<std::int64_t>(message.size()) != 1 + voxels * vb)
      throw std::runtime_error("slab message of " + std::to_string(message.size()) + " bytes does not match " +
                               std::to_string(voxels) + " voxels");
    decode_layout_voxels(layout, std::span(message).subspan(1), mine.voxels, (z0 - s.lo[2]) * mine.dims[0] * mine.dims[1]);
  }
}

}  // namespace

void check_same_grid(const VolumeSource& source, const VolumeInfo& first) {
  if (source.dims() != first.dims)
    throw std::runtime_error(source.source + ": dimensions " + dims_string(source.dims()) + " differ from " +
                             dims_string(first.dims) + " of the series' first step, " + first.source);
}

std::string agreed_error(Communicator& comm, const std::string& error) {
  const std::int64_t none = std::numeric_limits<std::int64_t>::max();
  const std::int64_t first = comm.min(error.empty() ? none : std::int64_t{comm.rank()});
  if (first == none) return {};
  Bytes text;
  if (first == comm.rank()) text.assign(reinterpret_cast<const std::byte*>(error.data()),
                                        reinterpret_cast<const std::byte*>(error.data() + error.size()));
  comm.broadcast(text, static_cast<int>(first));
  return std::string(reinterpret_cast<const char*>(text.data()), text.size());
}

Partition read_partition(Communicator& comm, const VolumeRequest& request, const ReadOptions& options,
                         const Partition* first) {
  const double start = seconds_now();
  Partition part;
  VolumeSource source;
  std::string error = attempt([&] { source = resolve_volume(request.spec, request.data_dir, request.raw, request.array); });
  if (error.empty() && first != nullptr) error = attempt([&] { check_same_grid(source, first->info); });
  if (const std::string agreed = agreed_error(comm, error); !agreed.empty()) throw std::runtime_error(agreed);

  part.info.dims = source.dims();
  part.info.spacing = source.spacing();
  part.info.source = source.source;
  part.info.origin = source.origin();
  part.tree = first ? first->tree : KdTree::build(part.info.dims, comm.size(), part.info.spacing, options.rays_along);
  Brick& b = part.brick;
  b.owned = part.tree.brick(comm.rank());
  const Box3 s = stored_voxels(b.owned, part.info.dims, options.ghost);
  b.origin = s.lo;
  b.dims = box_size(s);
  const double read_start = seconds_now();
  error = attempt([&] {
    if (source.synthetic) {
      part.read.how = "generated per brick";
      b.voxels = VoxelArray(synthetic_box(*source.synthetic, b.origin, b.dims));
    } else if (!source.layout.hdf5_dataset.empty()) {
      Hdf5BrickRead read = read_hdf5_brick(comm, source.layout, b.origin, b.dims, options.hdf5_collective);
      part.read.how = std::move(read.how);
      b.voxels = std::move(read.voxels);
    } else if (!source.layout.streamed()) {
      part.read.how = source.layout.encoded ? source.layout.encoded->how() : "positioned reads";
      b.voxels = read_layout_box(source.layout, b.origin, b.dims);
      const std::int64_t run = b.dims[0] == part.info.dims[0] ? b.dims[0] * b.dims[1] : b.dims[0];
      part.read.staging_peak_bytes = run * static_cast<std::int64_t>(voxel_bytes(source.layout.type));
    } else {
      part.read.how = source.layout.encoded ? source.layout.encoded->how() : "inflated on rank 0, sent in slabs";
      b.voxels = layout_voxel_array(source.layout, b.voxel_count());
      if (comm.rank() == 0) stream_from_root(comm, source.layout, part.tree, options, b, part.read);
      else receive_slabs(comm, source.layout, options, b, part.read);
    }
  });
  part.read_seconds = seconds_now() - read_start;
  if (const std::string agreed = agreed_error(comm, error); !agreed.empty()) throw std::runtime_error(agreed);

  reduce_value_facts(comm, part);
  part.seconds = seconds_now() - start;
  return part;
}

void reduce_value_facts(Communicator& comm, Partition& part) {
  Brick& b = part.brick;
  // Whole-volume facts, over the voxels this rank counts (every voxel is counted by exactly one
  // rank): the range of the finite ones and the non-finite counts.
  VoxelCensus counts;
  const Box3 c = counted_voxels(b.owned, part.info.dims);
  const Dims3 cs = box_size(c);
  for (std::int64_t z = c.lo[2]; z < c.hi[2]; ++z)
    for (std::int64_t y = c.lo[1]; y < c.hi[1]; ++y) {
      const std::int64_t at = ((z - b.origin[2]) * b.dims[1] + (y - b.origin[1])) * b.dims[0] + (c.lo[0] - b.origin[0]);
      counts.add(b.voxels, at, cs[0]);
    }
  mask_infinite(b.voxels);
  part.read.counted_voxels = cs[0] * cs[1] * cs[2];
  const double lo = comm.min(counts.min_value), hi = comm.max(counts.max_value);
  part.info.min_value = lo <= hi ? static_cast<float>(lo) : 0.0f;
  part.info.max_value = lo <= hi ? static_cast<float>(hi) : 0.0f;
  part.info.nan_voxels = comm.sum(counts.nan_voxels);
  part.info.infinite_voxels = comm.sum(counts.infinite_voxels);
}

}  // namespace sortlast
