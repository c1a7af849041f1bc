// read_partition against the serial path (load_volume, then extract_brick) on every format with
// odd dimensions: the same voxels bit for bit in every rank's brick, the same value range and
// non-finite counts; the gzip path's window bound on rank 0; bad files refused on every rank
// with the same one-line message.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <map>

#include "sortlast/comm/mpi_communicator.hpp"
#include "sortlast/partition/read_partition.hpp"
#include "sortlast/volume/load.hpp"
#include "test_files.hpp"
#include "vti_files.hpp"

namespace sortlast {
namespace {

using test::append;
using test::append_value;
using test::write_bytes;

Communicator& world() {
  static std::unique_ptr<Communicator> comm = make_world_communicator();
  return *comm;
}

constexpr Dims3 kDims{13, 9, 11};  // odd on every axis
constexpr std::int64_t kCount = kDims[0] * kDims[1] * kDims[2];

// A folder every rank sees: rank 0 names and makes it, the others learn its name.
class SharedDir {
 public:
  SharedDir() {
    Communicator& comm = world();
    std::string name;
    if (comm.rank() == 0) {
      name = (std::filesystem::temp_directory_path() / ("sortlast-readpart-" + std::to_string(::getpid()))).string();
      std::filesystem::remove_all(name);
      std::filesystem::create_directories(name);
    }
    Bytes b(reinterpret_cast<const std::byte*>(name.data()), reinterpret_cast<const std::byte*>(name.data() + name.size()));
    comm.broadcast(b, 0);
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

// Voxel i's value of type T: varied, negative for signed types, with NaN and infinities at a few
// places for floating types.
template <class T>
std::vector<unsigned char> voxel_data(bool big = false) {
  std::vector<unsigned char> out;
  for (std::int64_t i = 0; i < kCount; ++i) {
    T v = static_cast<T>((i * 37) % 251);
    if constexpr (std::is_signed_v<T>) v = static_cast<T>(v - 100);
    if constexpr (std::is_floating_point_v<T>) {
      v = static_cast<T>(0.25 * static_cast<double>(v));
      if (i == 5 || i == 700) v = std::numeric_limits<T>::quiet_NaN();
      if (i == 77) v = std::numeric_limits<T>::infinity();
      if (i == kCount - 1) v = -std::numeric_limits<T>::infinity();
    }
    append_value<T>(out, v, big);
  }
  return out;
}

std::string nrrd_header(const std::string& type, const std::string& encoding, const std::string& extra = "") {
  return "NRRD0004\ntype: " + type + "\ndimension: 3\nsizes: 13 9 11\nencoding: " + encoding +
         "\nendian: little\nspacings: 1 1.5 0.75\n" + extra;
}

std::vector<unsigned char> nifti(std::int16_t datatype, std::int16_t bitpix, const std::vector<unsigned char>& data,
                                 float slope = 0, float inter = 0) {
  std::vector<unsigned char> h;
  append_value<std::int32_t>(h, 348);
  h.resize(40, 0);
  append_value<std::int16_t>(h, 3);
  for (int i = 0; i < 7; ++i) append_value<std::int16_t>(h, static_cast<std::int16_t>(i < 3 ? kDims[static_cast<std::size_t>(i)] : 1));
  h.resize(70, 0);
  append_value<std::int16_t>(h, datatype);
  append_value<std::int16_t>(h, bitpix);
  h.resize(76, 0);
  for (float p : {1.0f, 0.8f, 1.2f, 2.5f, 1.0f, 1.0f, 1.0f, 1.0f}) append_value<float>(h, p);
  append_value<float>(h, 352.0f);
  append_value<float>(h, slope);
  append_value<float>(h, inter);
  h.resize(344, 0);
  append(h, std::string("n+1\0", 4));
  h.resize(352, 0);
  h.insert(h.end(), data.begin(), data.end());
  return h;
}

// Writes the test files on rank 0; returns the --volume specs (with a raw layout where needed).
std::vector<VolumeRequest> write_test_volumes(const SharedDir& dir) {
  std::vector<VolumeRequest> out;
  const auto add = [&](const std::string& name, const std::vector<unsigned char>& bytes, std::optional<RawSpec> raw = {}) {
    if (world().rank() == 0) write_bytes(dir / name, bytes);
    out.push_back({(dir / name).string(), dir / "data", raw});
  };
  add("u8.raw", voxel_data<std::uint8_t>(), RawSpec{kDims, VoxelType::uint8, Endian::little, {1, 2, 3}});
  add("i16be.raw", voxel_data<std::int16_t>(true), RawSpec{kDims, VoxelType::int16, Endian::big, {1, 1, 1}});
  add("f32.raw", voxel_data<float>(), RawSpec{kDims, VoxelType::float32, Endian::little, {1, 1, 1}});
  add("f64be.raw", voxel_data<double>(true), RawSpec{kDims, VoxelType::float64, Endian::big, {1, 1, 1}});
  {
    std::vector<unsigned char> f;
    append(f, nrrd_header("short", "raw") + "\n");
    const auto d = voxel_data<std::int16_t>();
    f.insert(f.end(), d.begin(), d.end());
    add("attached.nrrd", f);
    if (world().rank() == 0) write_bytes(dir / "detached.raw", voxel_data<std::uint16_t>());
    std::vector<unsigned char> h;
    append(h, nrrd_header("ushort", "raw", "data file: detached.raw\n"));
    add("detached.nhdr", h);
    std::vector<unsigned char> g;
    append(g, nrrd_header("float", "gzip") + "\n");
    const auto packed = test::gzip(voxel_data<float>(), dir / ("tmp" + std::to_string(world().rank()) + ".gz"));
    g.insert(g.end(), packed.begin(), packed.end());
    add("gzip.nrrd", g);
  }
  add("u8.nii", nifti(2, 8, voxel_data<std::uint8_t>(), 0.5f, -3.0f));
  add("f32.nii", nifti(16, 32, voxel_data<float>()));
  add("i16.nii.gz", test::gzip(nifti(4, 16, voxel_data<std::int16_t>(), 2.0f, 1.0f), dir / ("tmp" + std::to_string(world().rank()) + ".gz")));
  {
    std::vector<unsigned char> den;
    append_value<std::int16_t>(den, 1);
    den.resize(50, 0);
    for (const std::int64_t d : kDims) append_value<std::int16_t>(den, static_cast<std::int16_t>(d));
    den.resize(58, 0);
    append_value<std::uint32_t>(den, static_cast<std::uint32_t>(kCount));
    const auto d = voxel_data<std::uint8_t>();
    den.insert(den.end(), d.begin(), d.end());
    add("v.den", den);
  }
  {
    // .vti: blocks smaller than a row and larger than a plane, base64 split into groups, ASCII.
    const std::array<std::int64_t, 6> extent{0, 12, 0, 8, 0, 10};
    const auto vti = [&](const std::string& name, const std::string& type, std::vector<unsigned char> bytes,
                         const test::VtiEncoding& e) {
      std::string text;
      if (e.format == "ascii")
        for (std::size_t i = 0; i < bytes.size(); i += 8) {
          double v = 0;
          std::memcpy(&v, bytes.data() + i, 8);
          text += std::to_string(v) + " ";
        }
      add(name, test::vti_file({{"v", type, std::move(bytes), text}}, e, extent, "v", "0 0 0", "1 1.5 0.75"));
    };
    vti("zlib.vti", "Float32", voxel_data<float>(), {"appended", false, "zlib", false, false, 37});
    vti("lz4.vti", "Int16", voxel_data<std::int16_t>(true), {"binary", false, "lz4", true, true, 1500});
    vti("b64.vti", "UInt8", voxel_data<std::uint8_t>(), {"appended", true, "", false, false, 32768});
    vti("ascii.vti", "Float64", voxel_data<double>(), {"ascii", false, "", false, false, 32768});
    std::vector<unsigned char> mha;
    append(mha, "ObjectType = Image\nNDims = 3\nDimSize = 13 9 11\nElementSpacing = 1 1.5 0.75\n"
                "ElementType = MET_USHORT\nElementByteOrderMSB = True\nElementDataFile = LOCAL\n");
    const auto u16 = voxel_data<std::uint16_t>(true);
    mha.insert(mha.end(), u16.begin(), u16.end());
    add("u16.mha", mha);
    const auto f32 = voxel_data<float>();
    uLongf packed_size = compressBound(static_cast<uLong>(f32.size()));
    std::vector<unsigned char> packed(packed_size);
    compress2(packed.data(), &packed_size, f32.data(), static_cast<uLong>(f32.size()), 6);
    packed.resize(packed_size);
    if (world().rank() == 0) write_bytes(dir / "f32.zraw", packed);
    std::vector<unsigned char> mhd;
    append(mhd, "ObjectType = Image\nNDims = 3\nDimSize = 13 9 11\nElementType = MET_FLOAT\nCompressedData = True\n"
                "ElementDataFile = f32.zraw\n");
    add("f32.mhd", mhd);
  }
  for (const char* s : {"sphere:13x9x11", "cube:15x13x11", "marschner-lobb:13x9x11"}) out.push_back({s, dir / "data", {}});
  world().barrier();
  return out;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}
bool same_bits(const VoxelArray& a, const VoxelArray& b) { return same_bits(a.to_floats(), b.to_floats()); }

// The type each test volume's voxels are kept in: the file's type for 8- and 16-bit integers
// (scaled ones too), float32 for everything else.
VoxelType expected_stored_type(const std::string& spec) {
  const std::string name = std::filesystem::path(spec).filename().string();
  if (name == "u8.raw" || name == "u8.nii" || name == "v.den" || name == "b64.vti") return VoxelType::uint8;
  if (name == "i16be.raw" || name == "attached.nrrd" || name == "i16.nii.gz" || name == "lz4.vti") return VoxelType::int16;
  if (name == "detached.nhdr" || name == "u16.mha") return VoxelType::uint16;
  return VoxelType::float32;
}

TEST(ReadPartition, EveryFormatMatchesTheSerialPath) {
  Communicator& comm = world();
  const SharedDir dir;
  for (const VolumeRequest& request : write_test_volumes(dir)) {
    SCOPED_TRACE(request.spec);
    const Volume serial = load_volume(request.spec, request.data_dir, request.raw);
    ReadOptions options;
    options.window_bytes = 1000;  // gzip: a slab of one or two planes
    options.chunk_bytes = 100;
    const Partition part = read_partition(comm, request, options);
    EXPECT_EQ(part.info.dims, serial.dims);
    EXPECT_EQ(part.info.spacing, serial.spacing);
    EXPECT_EQ(part.info.min_value, serial.min_value);
    EXPECT_EQ(part.info.max_value, serial.max_value);
    EXPECT_EQ(part.info.nan_voxels, serial.nan_voxels);
    EXPECT_EQ(part.info.infinite_voxels, serial.infinite_voxels);
    EXPECT_EQ(part.info.source, serial.source);
    const Brick expected = extract_brick(serial, part.tree.brick(comm.rank()));
    EXPECT_EQ(part.brick.owned, expected.owned);
    EXPECT_EQ(part.brick.origin, expected.origin);
    EXPECT_EQ(part.brick.dims, expected.dims);
    EXPECT_TRUE(same_bits(part.brick.voxels, expected.voxels));
    EXPECT_EQ(part.brick.voxels.stored_type(), expected_stored_type(request.spec));
    EXPECT_EQ(part.brick.voxels.bytes(), part.brick.voxel_count() * static_cast<std::int64_t>(voxel_bytes(expected_stored_type(request.spec))));
    // Every voxel is counted by exactly one rank.
    EXPECT_EQ(comm.sum(part.read.counted_voxels), serial.voxel_count());
    const std::string name = std::filesystem::path(request.spec).filename().string();
    const std::map<std::string, std::string> how = {{"zlib.vti", "zlib blocks of the brick"},
                                                    {"lz4.vti", "LZ4 blocks of the brick, from base64"},
                                                    {"b64.vti", "base64 characters of the brick"},
                                                    {"ascii.vti", "ASCII parsed on rank 0, sent in slabs"},
                                                    {"u16.mha", "positioned reads"},
                                                    {"f32.mhd", "inflated on rank 0, sent in slabs"}};
    if (how.count(name)) {
      EXPECT_EQ(part.read.how, how.at(name));
    }
  }
}

TEST(ReadPartition, NonFiniteVoxelsAreCountedOnceAndStoredAsNaN) {
  Communicator& comm = world();
  const SharedDir dir;
  if (comm.rank() == 0) write_bytes(dir / "f.raw", voxel_data<float>());
  comm.barrier();
  const Partition part = read_partition(comm, {(dir / "f.raw").string(), {}, RawSpec{kDims, VoxelType::float32, Endian::little, {1, 1, 1}}});
  EXPECT_EQ(part.info.nan_voxels, 2);
  EXPECT_EQ(part.info.infinite_voxels, 2);
  for (const float v : part.brick.voxels.to_floats()) EXPECT_FALSE(std::isinf(v));
  EXPECT_EQ(part.info.max_value, 0.25f * 150);  // (250 - 100) / 4
}

// A gzip volume much larger than the window: rank 0 never holds more than its stated bound.
TEST(ReadPartition, GzipWindowIsBounded) {
  Communicator& comm = world();
  const SharedDir dir;
  const Dims3 dims{61, 47, 255};
  const std::int64_t count = dims[0] * dims[1] * dims[2];
  if (comm.rank() == 0) {
    std::vector<unsigned char> data;
    for (std::int64_t i = 0; i < count; ++i) append_value<std::uint16_t>(data, static_cast<std::uint16_t>((i * 7919) % 65521));
    std::vector<unsigned char> f;
    append(f, "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 61 47 255\nencoding: gzip\nendian: little\n\n");
    const auto packed = test::gzip(data, dir / "tmp.gz");
    f.insert(f.end(), packed.begin(), packed.end());
    write_bytes(dir / "big.nrrd", f);
  }
  comm.barrier();
  ReadOptions options;
  options.window_bytes = 16384;  // two planes of 5734 bytes
  options.chunk_bytes = 4096;
  const VolumeRequest request{(dir / "big.nrrd").string(), {}, {}};
  const Partition part = read_partition(comm, request, options);
  const std::int64_t bound = 2 * options.window_bytes + options.chunk_bytes + 1;
  const std::int64_t data_bytes = count * 2;
  ASSERT_LT(bound * 30, data_bytes);  // the volume is far larger than the window
  if (comm.rank() == 0) {
    EXPECT_GT(part.read.staging_peak_bytes, 0);
    EXPECT_LE(part.read.staging_peak_bytes, bound);
  } else {
    EXPECT_LE(part.read.staging_peak_bytes, options.window_bytes + 1);
  }
  const Volume serial = load_volume(request.spec, {});
  EXPECT_TRUE(same_bits(part.brick.voxels, extract_brick(serial, part.tree.brick(comm.rank())).voxels));
  EXPECT_EQ(part.info.max_value, serial.max_value);
}

// Bad files: every rank throws, with the same message naming the file and the problem.
TEST(ReadPartition, BadFilesFailOnEveryRankWithOneMessage) {
  Communicator& comm = world();
  const SharedDir dir;
  std::vector<unsigned char> data;
  for (std::int64_t i = 0; i < kCount; ++i) append_value<std::uint16_t>(data, static_cast<std::uint16_t>(i));
  if (comm.rank() == 0) {
    std::vector<unsigned char> cut, more;
    append(cut, nrrd_header("ushort", "gzip") + "\n");
    more = cut;
    auto packed = test::gzip(data, dir / "tmp.gz");
    cut.insert(cut.end(), packed.begin(), packed.begin() + static_cast<std::ptrdiff_t>(packed.size() / 2));
    write_bytes(dir / "cut.nrrd", cut);
    auto twice = data;
    twice.insert(twice.end(), data.begin(), data.end());
    packed = test::gzip(twice, dir / "tmp.gz");
    more.insert(more.end(), packed.begin(), packed.end());
    write_bytes(dir / "more.nrrd", more);
    std::vector<unsigned char> bad = test::gzip(nifti(4, 16, data), dir / "tmp.gz");
    bad.resize(bad.size() * 2 / 3);
    write_bytes(dir / "cut.nii.gz", bad);
    std::vector<unsigned char> raw(data.begin(), data.end() - 3);
    write_bytes(dir / "short.raw", raw);
    std::vector<unsigned char> corrupt;
    append(corrupt, nrrd_header("ushort", "gzip") + "\n");
    packed = test::gzip(data, dir / "tmp.gz");
    for (std::size_t i = packed.size() / 3; i < packed.size() / 3 + 8; ++i) packed[i] = static_cast<unsigned char>(packed[i] ^ 0x5a);
    corrupt.insert(corrupt.end(), packed.begin(), packed.end());
    write_bytes(dir / "corrupt.nrrd", corrupt);
    // A .vti whose last zlib block (the top z planes, one rank's brick) is corrupt; and one with
    // a bad base64 character near its end.
    const test::VtiEncoding zlib{"appended", false, "zlib", false, false, 2 * 13 * 9};
    auto vti = test::vti_file({{"v", "UInt16", data, ""}}, zlib, {0, 12, 0, 8, 0, 10}, "v");
    const auto end_of = [](const std::vector<unsigned char>& f, const std::string& mark) {
      return std::string(f.begin(), f.end()).find(mark);
    };
    vti[end_of(vti, "\n  </AppendedData>") - 1] ^= 0x5a;  // the last block's checksum
    write_bytes(dir / "corrupt.vti", vti);
    const test::VtiEncoding b64{"binary", false, "", false, false, 32768};
    vti = test::vti_file({{"v", "UInt16", data, ""}}, b64, {0, 12, 0, 8, 0, 10}, "v");
    vti[end_of(vti, "\n        </DataArray>") - 5] = '*';
    write_bytes(dir / "badchar.vti", vti);
  }
  comm.barrier();
  const std::vector<std::pair<VolumeRequest, std::vector<std::string>>> cases = {
      {{(dir / "cut.nrrd").string(), {}, {}}, {"cut.nrrd", "truncated compressed data"}},
      {{(dir / "more.nrrd").string(), {}, {}}, {"more.nrrd", "more than"}},
      {{(dir / "cut.nii.gz").string(), {}, {}}, {"cut.nii.gz", "truncated"}},
      {{(dir / "corrupt.nrrd").string(), {}, {}}, {"corrupt.nrrd", "compressed data"}},
      {{(dir / "short.raw").string(), {}, RawSpec{kDims, VoxelType::uint16, Endian::little, {1, 1, 1}}}, {"short.raw", "truncated"}},
      {{(dir / "none.nii").string(), {}, {}}, {"none.nii", "no such file"}},
      {{"sphere:0", {}, {}}, {"sphere:0", "bad dimensions"}},
      {{(dir / "corrupt.vti").string(), {}, {}}, {"corrupt.vti", "corrupt zlib block 10 of 11"}},
      {{(dir / "badchar.vti").string(), {}, {}}, {"badchar.vti", "bad base64 character 0x2a"}},
  };
  for (const auto& [request, parts] : cases) {
    SCOPED_TRACE(request.spec);
    std::string message;
    try {
      ReadOptions options;
      options.window_bytes = 2000;
      read_partition(comm, request, options);
    } catch (const std::runtime_error& e) {
      message = e.what();
    }
    for (const std::string& part : parts) EXPECT_NE(message.find(part), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos);
    // The same message on every rank: rank 0's is broadcast and compared.
    Bytes b(reinterpret_cast<const std::byte*>(message.data()), reinterpret_cast<const std::byte*>(message.data() + message.size()));
    comm.broadcast(b, 0);
    EXPECT_EQ(std::string(reinterpret_cast<const char*>(b.data()), b.size()), message);
  }
}

}  // namespace
}  // namespace sortlast
