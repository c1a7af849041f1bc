// read_partition on HDF5 datasets against the serial read (load_volume, then extract_brick): every
// rank's brick the same voxels bit for bit, collective (MPI-IO) and independent alike, for every
// voxel type, contiguous and chunked with gzip; ranks with an empty brick taking part in the
// collective read; bad datasets refused on every rank with one message.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "hdf5_files.hpp"
#include "sortlast/comm/mpi_communicator.hpp"
#include "sortlast/partition/read_partition.hpp"
#include "sortlast/volume/load.hpp"

namespace sortlast {
namespace {

using test::Hdf5DatasetOptions;
using test::write_hdf5;

Communicator& world() {
  static std::unique_ptr<Communicator> comm = make_world_communicator();
  return *comm;
}

// (nz, ny, nx) of dims {13, 9, 11}: odd on every axis.
const std::vector<hsize_t> kShape{11, 9, 13};
constexpr std::int64_t kCount = 13 * 9 * 11;

// A folder every rank sees: rank 0 names and makes it, the others learn its name.
class SharedDir {
 public:
  SharedDir() {
    std::string name;
    if (world().rank() == 0) {
      name = (std::filesystem::temp_directory_path() / ("sortlast-hdf5-" + std::to_string(::getpid()))).string();
      std::filesystem::remove_all(name);
      std::filesystem::create_directories(name);
    }
    Bytes b(reinterpret_cast<const std::byte*>(name.data()), reinterpret_cast<const std::byte*>(name.data() + name.size()));
    world().broadcast(b, 0);
    path_ = std::string(reinterpret_cast<const char*>(b.data()), b.size());
  }
  ~SharedDir() {
    world().barrier();
    if (world().rank() == 0) std::filesystem::remove_all(path_);
  }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Voxel i's value of type T: varied, negative for signed types, with NaN and an infinity for
// floating types.
template <class T>
std::vector<T> voxel_values() {
  std::vector<T> out;
  for (std::int64_t i = 0; i < kCount; ++i) {
    T v = static_cast<T>((i * 37) % 251);
    if constexpr (std::is_signed_v<T>) v = static_cast<T>(v - 100);
    if constexpr (std::is_floating_point_v<T>) {
      v = static_cast<T>(0.25 * static_cast<double>(v));
      if (i == 5) v = std::numeric_limits<T>::quiet_NaN();
      if (i == 77) v = std::numeric_limits<T>::infinity();
    }
    out.push_back(v);
  }
  return out;
}

struct Case {
  std::string spec;
  VoxelType stored;
};

// Writes the test datasets on rank 0 (one file, several datasets); returns their specs.
std::vector<Case> write_test_datasets(const SharedDir& dir) {
  const std::string file = (dir / "volumes.h5").string();
  std::vector<Case> out;
  bool first = true;
  const auto add = [&](const std::string& name, const auto& values, Hdf5DatasetOptions options, VoxelType stored) {
    options.add = !first;
    first = false;
    if (world().rank() == 0) write_hdf5(file, name, kShape, values, options);
    out.push_back({file + ":" + name, stored});
  };
  const std::vector<hsize_t> chunk{4, 5, 3};
  add("/u8", voxel_values<std::uint8_t>(), {}, VoxelType::uint8);
  add("/i8", voxel_values<std::int8_t>(), {.chunk = chunk}, VoxelType::int8);
  add("/gz/u16", voxel_values<std::uint16_t>(), {.chunk = chunk, .gzip_level = 6}, VoxelType::uint16);
  add("/i16be", voxel_values<std::int16_t>(), {.file_type = H5T_STD_I16BE}, VoxelType::int16);
  add("/u32", voxel_values<std::uint32_t>(), {}, VoxelType::float32);
  add("/gz/i32be", voxel_values<std::int32_t>(), {.file_type = H5T_STD_I32BE, .chunk = chunk, .gzip_level = 1}, VoxelType::float32);
  add("/f32", voxel_values<float>(), {.attributes = {{"spacing", {1, 1.5, 0.75}}}}, VoxelType::float32);
  add("/gz/f64", voxel_values<double>(), {.chunk = chunk, .gzip_level = 9}, VoxelType::float32);
  world().barrier();
  return out;
}

bool same_bits(const VoxelArray& a, const VoxelArray& b) {
  const std::vector<float> x = a.to_floats(), y = b.to_floats();
  return x.size() == y.size() && (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(float)) == 0);
}

TEST(Hdf5ReadPartition, EveryTypeMatchesTheSerialReadCollectiveOrNot) {
  Communicator& comm = world();
  const SharedDir dir;
  for (const Case& c : write_test_datasets(dir)) {
    const Volume serial = load_volume(c.spec, {});
    for (const bool collective : {true, false}) {
      SCOPED_TRACE(c.spec + (collective ? " collective" : " independent"));
      ReadOptions options;
      options.hdf5_collective = collective;
      const Partition part = read_partition(comm, {c.spec, {}, {}}, options);
      EXPECT_EQ(part.info.dims, (Dims3{13, 9, 11}));
      EXPECT_EQ(part.info.dims, serial.dims);
      EXPECT_EQ(part.info.spacing, serial.spacing);
      EXPECT_EQ(part.info.min_value, serial.min_value);
      EXPECT_EQ(part.info.max_value, serial.max_value);
      EXPECT_EQ(part.info.nan_voxels, serial.nan_voxels);
      EXPECT_EQ(part.info.infinite_voxels, serial.infinite_voxels);
      const Brick expected = extract_brick(serial, part.tree.brick(comm.rank()));
      EXPECT_EQ(part.brick.origin, expected.origin);
      EXPECT_EQ(part.brick.dims, expected.dims);
      EXPECT_EQ(part.brick.voxels.stored_type(), c.stored);
      EXPECT_TRUE(same_bits(part.brick.voxels, expected.voxels));
      EXPECT_EQ(comm.sum(part.read.counted_voxels), kCount);
      if (collective) {
        EXPECT_NE(part.read.how.find("MPI-IO"), std::string::npos) << part.read.how;
      } else {
        EXPECT_EQ(part.read.how, "independent HDF5 hyperslabs");
      }
    }
  }
  // The spacing attribute reached every rank.
  const Partition part = read_partition(comm, {(dir / "volumes.h5").string() + ":/f32", {}, {}});
  EXPECT_EQ(part.info.spacing, (Vec3d{1, 1.5, 0.75}));
}

// dims {2, 2, 2}, one cell: on 2 or more ranks one brick owns it (and stores all 8 voxels) and the
// others are empty, yet take part in the collective read (selecting nothing).
TEST(Hdf5ReadPartition, RanksWithAnEmptyBrickTakePartInTheCollectiveRead) {
  Communicator& comm = world();
  const SharedDir dir;
  const std::string file = (dir / "tiny.h5").string();
  const std::vector<float> values{3.5f, -1, 0, 2, 7, 1, 1, 0.5f};
  if (comm.rank() == 0) write_hdf5(file, "/v", {2, 2, 2}, values, {.chunk = {1, 2, 1}, .gzip_level = 4});
  comm.barrier();
  for (const bool collective : {true, false}) {
    SCOPED_TRACE(collective ? "collective" : "independent");
    ReadOptions options;
    options.hdf5_collective = collective;
    const Partition part = read_partition(comm, {file + ":/v", {}, {}}, options);
    const std::int64_t fewest = comm.min(part.brick.voxel_count()), most = comm.max(part.brick.voxel_count());
    EXPECT_EQ(fewest, comm.size() > 1 ? 0 : 8);
    EXPECT_EQ(most, 8);
    if (part.brick.voxel_count() == 8) {
      EXPECT_EQ(part.brick.voxels.to_floats(), values);
    }
    EXPECT_EQ(part.info.min_value, -1.0f);
    EXPECT_EQ(part.info.max_value, 7.0f);
  }
}

TEST(Hdf5ReadPartition, BadDatasetsFailOnEveryRankWithOneMessage) {
  Communicator& comm = world();
  const SharedDir dir;
  const std::string file = (dir / "bad.h5").string();
  if (comm.rank() == 0) {
    write_hdf5(file, "/flat", {4, 6}, std::vector<float>(24, 1.0f));
    write_hdf5(file, "/wide", {2, 2, 2}, std::vector<std::int64_t>(8, 1), {.add = true});
  }
  comm.barrier();
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {file + ":/nope", {"bad.h5:/nope", "no such dataset"}},
      {file + ":/flat", {"bad.h5:/flat", "2-D"}},
      {file + ":/wide", {"bad.h5:/wide", "unsupported voxel type"}},
      {(dir / "none.h5").string() + ":/v", {"none.h5:/v", "no such file"}},
  };
  for (const auto& [spec, parts] : cases) {
    SCOPED_TRACE(spec);
    std::string message;
    try {
      read_partition(comm, {spec, {}, {}});
    } catch (const std::runtime_error& e) {
      message = e.what();
    }
    for (const std::string& part : parts) EXPECT_NE(message.find(part), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos);
    Bytes b(reinterpret_cast<const std::byte*>(message.data()), reinterpret_cast<const std::byte*>(message.data() + message.size()));
    comm.broadcast(b, 0);
    EXPECT_EQ(std::string(reinterpret_cast<const char*>(b.data()), b.size()), message);
  }
}

}  // namespace
}  // namespace sortlast
