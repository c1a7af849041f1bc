// The volume readers on small files written here: round trips of every format and voxel type,
// and the errors for bad input (missing, truncated, mismatched, unknown type, corrupt).
#include <gtest/gtest.h>

#include <random>

#include "sortlast/volume/load.hpp"
#include "sortlast/volume/readers.hpp"
#include "sortlast/volume/synthetic.hpp"
#include "test_files.hpp"

namespace sortlast {
namespace {

using test::append;
using test::append_value;
using test::ScratchDir;
using test::write_bytes;

const Dims3 kDims{4, 3, 2};

// Voxel i has value i - 5 (so int types see negatives), as type T.
template <class T>
std::vector<unsigned char> voxel_bytes_of(bool big = false) {
  std::vector<unsigned char> out;
  for (int i = 0; i < 24; ++i) append_value<T>(out, static_cast<T>(std::is_signed_v<T> ? i - 5 : i), big);
  return out;
}

template <class T>
void expect_values(const Volume& v) {
  ASSERT_EQ(v.dims, kDims);
  ASSERT_EQ(v.voxels.size(), 24u);
  for (int i = 0; i < 24; ++i) EXPECT_EQ(v.voxels[static_cast<std::size_t>(i)], static_cast<float>(std::is_signed_v<T> ? i - 5 : i));
  EXPECT_EQ(v.min_value, std::is_signed_v<T> ? -5.0f : 0.0f);
}

// Expects `f` to throw std::runtime_error whose message contains every one of `parts`.
template <class F>
void expect_error(F&& f, std::initializer_list<std::string> parts) {
  try {
    f();
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "message: " << msg << " lacks " << p;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "message spans lines: " << msg;
  }
}

TEST(RawReader, RoundTripsEveryType) {
  ScratchDir dir("raw");
  write_bytes(dir / "u8.raw", voxel_bytes_of<std::uint8_t>());
  expect_values<std::uint8_t>(read_raw(dir / "u8.raw", kDims, VoxelType::uint8));
  write_bytes(dir / "i16.raw", voxel_bytes_of<std::int16_t>());
  expect_values<std::int16_t>(read_raw(dir / "i16.raw", kDims, VoxelType::int16));
  write_bytes(dir / "u16be.raw", voxel_bytes_of<std::uint16_t>(true));
  expect_values<std::uint16_t>(read_raw(dir / "u16be.raw", kDims, VoxelType::uint16, Endian::big));
  write_bytes(dir / "f32.raw", voxel_bytes_of<float>());
  const Volume v = read_raw(dir / "f32.raw", kDims, VoxelType::float32, Endian::little, {1, 2, 3});
  expect_values<float>(v);
  EXPECT_EQ(v.spacing, (Vec3d{1, 2, 3}));
  EXPECT_EQ(v.at(3, 2, 1), 23 - 5);
}

TEST(RawReader, Errors) {
  ScratchDir dir("raw-errors");
  expect_error([&] { read_raw(dir / "missing.raw", kDims, VoxelType::uint8); }, {"missing.raw", "no such file"});
  auto bytes = voxel_bytes_of<std::int16_t>();
  bytes.pop_back();
  write_bytes(dir / "short.raw", bytes);
  expect_error([&] { read_raw(dir / "short.raw", kDims, VoxelType::int16); }, {"short.raw", "truncated"});
  bytes.push_back(0);
  bytes.push_back(0);
  write_bytes(dir / "long.raw", bytes);
  expect_error([&] { read_raw(dir / "long.raw", kDims, VoxelType::int16); }, {"long.raw", "do not match"});
  expect_error([&] { read_raw(dir / "long.raw", {0, 3, 2}, VoxelType::int16); }, {"long.raw", "zero or absurd"});
  expect_error([&] { read_raw(dir / "long.raw", {1 << 20, 1 << 20, 1 << 20}, VoxelType::int16); }, {"exceed"});
  expect_error([&] { parse_voxel_type("complex64"); }, {"unknown voxel type", "complex64"});
}

std::string nrrd_header(const std::string& type, const std::string& encoding, const std::string& extra = "") {
  return "NRRD0004\n# a comment\ntype: " + type + "\ndimension: 3\nsizes: 4 3 2\nspacings: 0.5 0.5 2\nencoding: " +
         encoding + "\nendian: little\nkey:=value\n" + extra;
}

TEST(NrrdReader, AttachedRawAndGzip) {
  ScratchDir dir("nrrd");
  std::vector<unsigned char> f;
  append(f, nrrd_header("short", "raw") + "\n");
  const auto data = voxel_bytes_of<std::int16_t>();
  f.insert(f.end(), data.begin(), data.end());
  write_bytes(dir / "a.nrrd", f);
  const Volume v = read_nrrd(dir / "a.nrrd");
  expect_values<std::int16_t>(v);
  EXPECT_EQ(v.spacing, (Vec3d{0.5, 0.5, 2}));

  std::vector<unsigned char> g;
  append(g, nrrd_header("float", "gzip") + "\n");
  const auto packed = test::gzip(voxel_bytes_of<float>(), dir / "tmp.gz");
  g.insert(g.end(), packed.begin(), packed.end());
  write_bytes(dir / "g.nrrd", g);
  expect_values<float>(read_volume_file(dir / "g.nrrd"));
}

TEST(NrrdReader, DetachedHeaderBigEndianAndSpaceDirections) {
  ScratchDir dir("nhdr");
  write_bytes(dir / "data.raw", [] {
    std::vector<unsigned char> b(7, 'x');  // skipped by "byte skip"
    const auto d = voxel_bytes_of<std::uint16_t>(true);
    b.insert(b.end(), d.begin(), d.end());
    return b;
  }());
  std::vector<unsigned char> h;
  append(h, "NRRD0005\ntype: uint16\ndimension: 3\nsizes: 4 3 2\nspace: left-posterior-superior\n"
            "space directions: (0,0,3) (0,1.5,0) (2,0,0)\nencoding: raw\nendian: big\nbyte skip: 7\n"
            "data file: data.raw\n");
  write_bytes(dir / "v.nhdr", h);
  const Volume v = read_volume_file(dir / "v.nhdr");
  expect_values<std::uint16_t>(v);
  EXPECT_EQ(v.spacing, (Vec3d{3, 1.5, 2}));
}

TEST(NrrdReader, Errors) {
  ScratchDir dir("nrrd-errors");
  const auto data = voxel_bytes_of<std::int16_t>();
  const auto write = [&](const std::string& name, const std::string& header, std::size_t keep) {
    std::vector<unsigned char> f;
    append(f, header + "\n");
    f.insert(f.end(), data.begin(), data.begin() + static_cast<std::ptrdiff_t>(keep));
    write_bytes(dir / name, f);
    return dir / name;
  };
  expect_error([&] { read_nrrd(write("t.nrrd", nrrd_header("short", "raw"), 40)); }, {"t.nrrd", "truncated"});
  expect_error([&] { read_nrrd(write("u.nrrd", nrrd_header("complex", "raw"), 48)); },
               {"u.nrrd", "unknown", "complex"});
  expect_error([&] { read_nrrd(write("m.nrrd", nrrd_header("uchar", "raw"), 48)); }, {"m.nrrd", "do not match"});
  expect_error([&] { read_nrrd(write("e.nrrd", nrrd_header("short", "bzip2"), 48)); }, {"e.nrrd", "bzip2"});
  expect_error([&] { read_nrrd(write("z.nrrd", "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 0 2\nencoding: raw\nendian: little\n", 48)); },
               {"z.nrrd", "zero or absurd"});
  expect_error([&] { read_nrrd(write("d.nrrd", "NRRD0004\ntype: short\ndimension: 2\nsizes: 4 3\nencoding: raw\n", 48)); },
               {"d.nrrd", "dimension 2"});
  expect_error([&] { read_nrrd(write("x.nrrd", "P5 not nrrd", 48)); }, {"x.nrrd", "not a NRRD"});
  expect_error([&] { read_nrrd(write("s.nrrd", "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 x\nencoding: raw\nendian: little\n", 48)); },
               {"s.nrrd", "bad integer"});
  expect_error([&] { read_nrrd(write("f.nhdr", nrrd_header("short", "raw", "data file: nowhere.raw\n"), 0)); },
               {"nowhere.raw", "no such file"});
  // gzip data cut short, and gzip data holding too much.
  std::vector<unsigned char> g;
  append(g, nrrd_header("short", "gzip") + "\n");
  auto packed = test::gzip(data, dir / "tmp.gz");
  auto cut = g;
  cut.insert(cut.end(), packed.begin(), packed.begin() + static_cast<std::ptrdiff_t>(packed.size() / 2));
  write_bytes(dir / "gt.nrrd", cut);
  expect_error([&] { read_nrrd(dir / "gt.nrrd"); }, {"gt.nrrd", "compressed"});
  auto more = data;
  more.insert(more.end(), data.begin(), data.end());
  packed = test::gzip(more, dir / "tmp.gz");
  g.insert(g.end(), packed.begin(), packed.end());
  write_bytes(dir / "gl.nrrd", g);
  expect_error([&] { read_nrrd(dir / "gl.nrrd"); }, {"gl.nrrd", "more than"});
}

// A NIfTI-1 single file: 348-byte header, 4 bytes of extension flags, then the voxels.
std::vector<unsigned char> nifti(std::int16_t datatype, std::int16_t bitpix, const std::vector<unsigned char>& data,
                                 bool big = false, float slope = 0, float inter = 0, std::int16_t dim0 = 3,
                                 Dims3 dims = kDims) {
  std::vector<unsigned char> h;
  append_value<std::int32_t>(h, 348, big);
  h.resize(40, 0);
  append_value<std::int16_t>(h, dim0, big);
  for (int i = 0; i < 7; ++i) append_value<std::int16_t>(h, static_cast<std::int16_t>(i < 3 ? dims[static_cast<std::size_t>(i)] : 1), big);
  h.resize(70, 0);
  append_value<std::int16_t>(h, datatype, big);
  append_value<std::int16_t>(h, bitpix, big);
  h.resize(76, 0);
  for (float p : {1.0f, 0.8f, 0.8f, 2.5f, 1.0f, 1.0f, 1.0f, 1.0f}) append_value<float>(h, p, big);
  append_value<float>(h, 352.0f, big);
  append_value<float>(h, slope, big);
  append_value<float>(h, inter, big);
  h.resize(344, 0);
  append(h, std::string("n+1\0", 4));
  h.resize(352, 0);
  h.insert(h.end(), data.begin(), data.end());
  return h;
}

TEST(NiftiReader, RoundTrips) {
  ScratchDir dir("nifti");
  write_bytes(dir / "u8.nii", nifti(2, 8, voxel_bytes_of<std::uint8_t>()));
  Volume v = read_volume_file(dir / "u8.nii");
  expect_values<std::uint8_t>(v);
  EXPECT_EQ(v.spacing, (Vec3d{static_cast<double>(0.8f), static_cast<double>(0.8f), 2.5}));
  write_bytes(dir / "i16be.nii", nifti(4, 16, voxel_bytes_of<std::int16_t>(true), true));
  expect_values<std::int16_t>(read_nifti(dir / "i16be.nii"));
  write_bytes(dir / "u16.nii.gz", test::gzip(nifti(512, 16, voxel_bytes_of<std::uint16_t>()), dir / "tmp.gz"));
  expect_values<std::uint16_t>(read_volume_file(dir / "u16.nii.gz"));
  write_bytes(dir / "f32.nii.gz", test::gzip(nifti(16, 32, voxel_bytes_of<float>()), dir / "tmp.gz"));
  expect_values<float>(read_nifti(dir / "f32.nii.gz"));
  // 4-D with one volume is 3-D; scl_slope / scl_inter scale the values.
  write_bytes(dir / "s.nii", nifti(2, 8, voxel_bytes_of<std::uint8_t>(), false, 2.0f, -1.0f, 4));
  v = read_nifti(dir / "s.nii");
  EXPECT_EQ(v.voxels[3], 5.0f);
  EXPECT_EQ(v.min_value, -1.0f);
}

TEST(NiftiReader, Errors) {
  ScratchDir dir("nifti-errors");
  expect_error([&] { read_nifti(dir / "none.nii.gz"); }, {"none.nii.gz", "no such file"});
  auto f = nifti(4, 16, voxel_bytes_of<std::int16_t>());
  f.resize(f.size() - 3);
  write_bytes(dir / "short.nii", f);
  expect_error([&] { read_nifti(dir / "short.nii"); }, {"short.nii", "truncated"});
  write_bytes(dir / "short.nii.gz", test::gzip(f, dir / "tmp.gz"));
  expect_error([&] { read_nifti(dir / "short.nii.gz"); }, {"short.nii.gz", "truncated"});
  write_bytes(dir / "long.nii", nifti(2, 8, voxel_bytes_of<std::int16_t>()));
  expect_error([&] { read_nifti(dir / "long.nii"); }, {"long.nii", "more data"});
  write_bytes(dir / "type.nii", nifti(32, 64, voxel_bytes_of<float>()));
  expect_error([&] { read_nifti(dir / "type.nii"); }, {"type.nii", "datatype 32"});
  write_bytes(dir / "dims.nii", nifti(2, 8, voxel_bytes_of<std::uint8_t>(), false, 0, 0, 3, {4, 0, 2}));
  expect_error([&] { read_nifti(dir / "dims.nii"); }, {"dims.nii", "dim[2]"});
  write_bytes(dir / "big.nii", nifti(2, 8, voxel_bytes_of<std::uint8_t>(), false, 0, 0, 3, {30000, 30000, 30000}));
  expect_error([&] { read_nifti(dir / "big.nii"); }, {"big.nii", "exceed"});
  write_bytes(dir / "hdr.nii", {1, 2, 3});
  expect_error([&] { read_nifti(dir / "hdr.nii"); }, {"hdr.nii", "truncated NIfTI header"});
  auto magic = nifti(2, 8, voxel_bytes_of<std::uint8_t>());
  magic[345] = 'X';
  write_bytes(dir / "magic.nii", magic);
  expect_error([&] { read_nifti(dir / "magic.nii"); }, {"magic.nii", "magic"});
}

TEST(DenReader, RoundTripAndErrors) {
  ScratchDir dir("den");
  std::vector<unsigned char> f;
  append_value<std::int16_t>(f, 1);
  for (int field = 0; field < 9; ++field)
    for (int a = 0; a < 3; ++a) append_value<std::int16_t>(f, static_cast<std::int16_t>(kDims[static_cast<std::size_t>(a)]));
  append_value<std::int16_t>(f, 0);
  append_value<std::int32_t>(f, 24);
  ASSERT_EQ(f.size(), 62u);
  auto full = f;
  const auto data = voxel_bytes_of<std::uint8_t>();
  full.insert(full.end(), data.begin(), data.end());
  write_bytes(dir / "b.den", full);
  expect_values<std::uint8_t>(read_volume_file(dir / "b.den"));
  full.pop_back();
  write_bytes(dir / "t.den", full);
  expect_error([&] { read_den(dir / "t.den"); }, {"t.den", "truncated"});
  f[58] = 25;  // map length disagrees with the dimensions
  write_bytes(dir / "i.den", f);
  expect_error([&] { read_den(dir / "i.den"); }, {"i.den", "inconsistent"});
}

TEST(LoadVolume, NamesSyntheticAndErrors) {
  ScratchDir dir("load");
  const Volume cube = load_volume("cube:32x32x16", dir.path());
  EXPECT_EQ(cube.dims, (Dims3{32, 32, 16}));
  EXPECT_EQ(cube.max_value, 1.0f);
  EXPECT_EQ(load_volume("sphere:16", dir.path()).dims, (Dims3{16, 16, 16}));
  EXPECT_EQ(load_volume("marschner-lobb", dir.path()).dims, (Dims3{41, 41, 41}));
  expect_error([&] { load_volume("ct-head", dir.path()); }, {"ct-head", "scripts/get-data"});
  expect_error([&] { load_volume("cube:0", dir.path()); }, {"cube:0"});
  expect_error([&] { load_volume((dir / "v.xyz").string(), dir.path()); }, {"v.xyz", "no such file"});
  write_bytes(dir / "v.xyz", {1, 2, 3});
  expect_error([&] { load_volume((dir / "v.xyz").string(), dir.path()); }, {"v.xyz", "unknown volume format"});
}

TEST(SyntheticVolumes, CubeFrameIsSparseEdges) {
  const Volume v = make_cube_frame({64, 64, 32}, 2);
  std::int64_t on = 0;
  for (float x : v.voxels) on += x > 0;
  // Twelve bars of 2x2 cross-section: a small fraction of the volume, but spanning its box.
  EXPECT_GT(on, 0);
  EXPECT_LT(on, v.voxel_count() / 20);
  EXPECT_EQ(v.at(8, 8, 4), 1.0f);     // a corner of the frame
  EXPECT_EQ(v.at(32, 32, 16), 0.0f);  // the hollow centre
  EXPECT_EQ(v.at(32, 8, 4), 1.0f);    // on an edge
}

// Corrupted copies of valid files (bytes flipped, files cut) must give a clean error or a
// volume, never a crash; run under a sanitizer this also finds reads past buffers.
TEST(Readers, SurviveCorruptInput) {
  ScratchDir dir("fuzz");
  std::vector<std::pair<std::string, std::vector<unsigned char>>> seeds;
  {
    std::vector<unsigned char> f;
    append(f, nrrd_header("short", "raw") + "\n");
    const auto d = voxel_bytes_of<std::int16_t>();
    f.insert(f.end(), d.begin(), d.end());
    seeds.emplace_back("a.nrrd", f);
    std::vector<unsigned char> g;
    append(g, nrrd_header("short", "gzip") + "\n");
    const auto p = test::gzip(d, dir / "tmp.gz");
    g.insert(g.end(), p.begin(), p.end());
    seeds.emplace_back("g.nrrd", g);
    seeds.emplace_back("n.nii", nifti(4, 16, d));
    seeds.emplace_back("n.nii.gz", test::gzip(nifti(4, 16, d), dir / "tmp.gz"));
  }
  std::mt19937 rng(42);
  int errors = 0, fine = 0;
  for (const auto& [name, seed] : seeds) {
    for (int trial = 0; trial < 150; ++trial) {
      auto f = seed;
      const int kind = trial % 3;
      if (kind == 0 || kind == 2) {
        const int flips = 1 + static_cast<int>(rng() % 4);
        for (int i = 0; i < flips; ++i) f[rng() % f.size()] = static_cast<unsigned char>(rng());
      }
      if (kind >= 1) f.resize(rng() % f.size());
      write_bytes(dir / name, f);
      try {
        const Volume v = read_volume_file(dir / name);
        EXPECT_EQ(static_cast<std::int64_t>(v.voxels.size()), v.voxel_count());
        ++fine;
      } catch (const std::runtime_error&) {
        ++errors;
      }
    }
  }
  EXPECT_GT(errors, 0);
}

}  // namespace
}  // namespace sortlast
