#include "sortlast/base/clock.hpp"
#include "sortlast/partition/brick.hpp"

#include <cstring>
#include <stdexcept>

namespace sortlast {

namespace {

constexpr int kBrickTag = 3101;

// Flat little helpers for the description broadcast.
void put(Bytes& out, const void* p, std::size_t n) {
  const auto* b = static_cast<const std::byte*>(p);
  out.insert(out.end(), b, b + n);
}

template <class T>
T take(const Bytes& in, std::size_t& pos) {
  if (pos + sizeof(T) > in.size()) throw std::runtime_error("malformed volume description message");
  T t;
  std::memcpy(&t, in.data() + pos, sizeof t);
  pos += sizeof t;
  return t;
}

}  // namespace

Box3 stored_voxels(const Box3& owned, const Dims3& volume_dims, int ghost) {
  Box3 s;
  for (int a = 0; a < 3; ++a) {
    s.lo[a] = std::max<std::int64_t>(0, owned.lo[a] - ghost);
    s.hi[a] = std::min<std::int64_t>(volume_dims[a], owned.hi[a] + 1 + ghost);
    if (owned.hi[a] <= owned.lo[a]) s.hi[a] = s.lo[a];  // nothing owned: nothing stored
  }
  return s;
}

Box3 counted_voxels(const Box3& owned, const Dims3& volume_dims) {
  Box3 c = owned;
  if (owned.empty()) return Box3{};
  for (int a = 0; a < 3; ++a)
    if (owned.hi[a] == volume_dims[a] - 1) c.hi[a] = volume_dims[a];
  return c;
}

Brick extract_brick(const Volume& volume, const Box3& owned, int ghost) {
  Brick b;
  b.owned = owned;
  const Box3 s = stored_voxels(owned, volume.dims, ghost);
  for (int a = 0; a < 3; ++a) {
    b.origin[a] = s.lo[a];
    b.dims[a] = std::max<std::int64_t>(0, s.hi[a] - s.lo[a]);
  }
  std::vector<float> values(static_cast<std::size_t>(b.voxel_count()));
  float* out = values.data();
  for (std::int64_t z = 0; z < b.dims[2]; ++z)
    for (std::int64_t y = 0; y < b.dims[1]; ++y) {
      const float* row = volume.voxels.data() + volume.index(s.lo[0], s.lo[1] + y, s.lo[2] + z);
      std::memcpy(out, row, static_cast<std::size_t>(b.dims[0]) * sizeof(float));
      out += b.dims[0];
    }
  b.voxels = VoxelArray(std::move(values));
  return b;
}

VolumeInfo volume_info(const Volume& volume) {
  return {volume.dims, volume.spacing, volume.min_value, volume.max_value, volume.nan_voxels,
          volume.infinite_voxels, volume.source, volume.origin};
}

Partition distribute_volume(Communicator& comm, const Volume* volume_on_root, int ghost) {
  const double start = seconds_now();
  Partition part;
  const bool root = comm.rank() == 0;
  if (root && !volume_on_root) throw std::invalid_argument("rank 0 must pass the volume");

  Bytes desc;
  if (root) {
    const VolumeInfo info = volume_info(*volume_on_root);
    put(desc, info.dims.data(), sizeof info.dims);
    put(desc, info.spacing.data(), sizeof info.spacing);
    put(desc, info.origin.data(), sizeof info.origin);
    put(desc, &info.min_value, sizeof info.min_value);
    put(desc, &info.max_value, sizeof info.max_value);
    put(desc, &info.nan_voxels, sizeof info.nan_voxels);
    put(desc, &info.infinite_voxels, sizeof info.infinite_voxels);
    put(desc, info.source.data(), info.source.size());
  }
  comm.broadcast(desc, 0);
  std::size_t pos = 0;
  for (auto& d : part.info.dims) d = take<std::int64_t>(desc, pos);
  for (auto& s : part.info.spacing) s = take<double>(desc, pos);
  for (auto& o : part.info.origin) o = take<double>(desc, pos);
  part.info.min_value = take<float>(desc, pos);
  part.info.max_value = take<float>(desc, pos);
  part.info.nan_voxels = take<std::int64_t>(desc, pos);
  part.info.infinite_voxels = take<std::int64_t>(desc, pos);
  part.info.source.assign(reinterpret_cast<const char*>(desc.data()) + pos, desc.size() - pos);

  part.tree = KdTree::build(part.info.dims, comm.size(), part.info.spacing);
  const double read_start = seconds_now();
  if (root) {
    for (int r = 1; r < comm.size(); ++r) {
      const Brick b = extract_brick(*volume_on_root, part.tree.brick(r), ghost);
      comm.send(r, std::as_bytes(b.voxels.values<float>()), kBrickTag);
    }
    part.brick = extract_brick(*volume_on_root, part.tree.brick(0), ghost);
  } else {
    Brick& b = part.brick;
    b.owned = part.tree.brick(comm.rank());
    const Box3 s = stored_voxels(b.owned, part.info.dims, ghost);
    for (int a = 0; a < 3; ++a) {
      b.origin[a] = s.lo[a];
      b.dims[a] = std::max<std::int64_t>(0, s.hi[a] - s.lo[a]);
    }
    Bytes data;
    comm.receive(0, data, kBrickTag);
    if (static_cast<std::int64_t>(data.size()) !=
        b.voxel_count() * static_cast<std::int64_t>(sizeof(float)))
      throw std::runtime_error("brick message of " + std::to_string(data.size()) +
                               " bytes does not match the brick's " +
                               std::to_string(b.voxel_count()) + " voxels");
    b.voxels = VoxelArray(std::vector<float>(static_cast<std::size_t>(b.voxel_count())));
    if (!data.empty()) std::memcpy(b.voxels.values<float>().data(), data.data(), data.size());
  }
  part.read_seconds = seconds_now() - read_start;
  part.seconds = seconds_now() - start;
  return part;
}

}  // namespace sortlast
