// The HDF5 reader on small files written here with HDF5's C library: the name split, the layout
// (dims from the C-order shape, type, spacing and origin attributes), whole and box reads of every
// voxel type in either byte order, chunked and gzip-compressed datasets, and one-line errors.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "hdf5_files.hpp"
#include "sortlast/volume/hdf5.hpp"
#include "sortlast/volume/load.hpp"
#include "sortlast/volume/readers.hpp"
#include "test_files.hpp"

namespace sortlast {
namespace {

using test::Hdf5DatasetOptions;
using test::ScratchDir;
using test::write_hdf5;

// (nz, ny, nx): dims {4, 3, 2}.
const std::vector<hsize_t> kShape{2, 3, 4};
const Dims3 kDims{4, 3, 2};

// Voxel i (x fastest) has value 7 * i - 60 for signed types, 7 * i for unsigned ones.
template <class T>
T value_of(std::int64_t i) {
  return static_cast<T>(std::is_signed_v<T> ? 7 * i - 60 : 7 * i);
}

template <class T>
std::vector<T> values_of(std::int64_t count) {
  std::vector<T> out;
  for (std::int64_t i = 0; i < count; ++i) out.push_back(value_of<T>(i));
  return out;
}

template <class F>
void expect_error(F&& f, std::initializer_list<std::string> parts) {
  testing::internal::CaptureStderr();
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "message: " << msg << " lacks " << p;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "message spans lines: " << msg;
  }
  // HDF5's own error stack is never printed.
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

TEST(Hdf5Name, SplitsFileAndDatasetAfterAnHdf5Extension) {
  const auto a = split_hdf5_name("run/out.h5:/fields/density");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->file, std::filesystem::path("run/out.h5"));
  EXPECT_EQ(a->dataset, "/fields/density");
  ASSERT_TRUE(split_hdf5_name("A.HDF5:/v"));
  EXPECT_EQ(split_hdf5_name("A.HDF5:/v")->file, std::filesystem::path("A.HDF5"));
  ASSERT_TRUE(split_hdf5_name("c:/x/b.he5:/v"));
  EXPECT_EQ(split_hdf5_name("c:/x/b.he5:/v")->file, std::filesystem::path("c:/x/b.he5"));
  EXPECT_FALSE(split_hdf5_name("sphere:64"));
  EXPECT_FALSE(split_hdf5_name("out.h5"));
  EXPECT_FALSE(split_hdf5_name("out.h5:density"));  // a dataset path is absolute
  EXPECT_FALSE(split_hdf5_name("x.nrrd:/v"));
  EXPECT_FALSE(split_hdf5_name(".h5:/v"));
  EXPECT_TRUE(has_hdf5_extension("a/b.H5"));
  EXPECT_FALSE(has_hdf5_extension("a/b.h5.gz"));
}

// Writes the values of T as `file_type`, reads them whole and as a box, and checks the values and
// the compact type they are kept in.
template <class T>
void round_trip(const ScratchDir& dir, const std::string& name, hid_t file_type, VoxelType expected) {
  SCOPED_TRACE(name);
  const auto file = dir / (name + ".h5");
  write_hdf5(file, "/group/volume", kShape, values_of<T>(24), {.file_type = file_type});
  const std::string spec = file.string() + ":/group/volume";
  const VoxelLayout layout = file_layout(spec);
  EXPECT_EQ(layout.dims, kDims);
  EXPECT_EQ(layout.type, expected);
  EXPECT_EQ(layout.hdf5_dataset, "/group/volume");
  EXPECT_EQ(layout.data_path, file);
  const Volume v = read_volume_file(spec);
  ASSERT_EQ(v.dims, kDims);
  ASSERT_EQ(v.voxels.size(), 24u);
  for (std::int64_t i = 0; i < 24; ++i) EXPECT_EQ(v.voxels[static_cast<std::size_t>(i)], static_cast<float>(value_of<T>(i))) << i;
  EXPECT_EQ(v.at(3, 2, 1), static_cast<float>(value_of<T>(23)));
  // The box x 1..2, y 1..2, z 0..1, in the type the readers keep.
  const VoxelArray box = read_layout_box(layout, {1, 1, 0}, {2, 2, 2});
  EXPECT_EQ(box.stored_type(), stored_voxel_type(expected));
  ASSERT_EQ(box.size(), 8);
  std::int64_t at = 0;
  for (std::int64_t z = 0; z < 2; ++z)
    for (std::int64_t y = 1; y < 3; ++y)
      for (std::int64_t x = 1; x < 3; ++x) EXPECT_EQ(box.value(at++), static_cast<float>(value_of<T>((z * 3 + y) * 4 + x)));
  EXPECT_EQ(read_layout_box(layout, {0, 0, 0}, {0, 3, 2}).size(), 0);
}

TEST(Hdf5Reader, RoundTripsEveryVoxelTypeInEitherByteOrder) {
  const ScratchDir dir("hdf5-types");
  round_trip<std::uint8_t>(dir, "u8", H5T_STD_U8LE, VoxelType::uint8);
  round_trip<std::int8_t>(dir, "i8", H5T_STD_I8LE, VoxelType::int8);
  round_trip<std::uint16_t>(dir, "u16", H5T_STD_U16LE, VoxelType::uint16);
  round_trip<std::int16_t>(dir, "i16be", H5T_STD_I16BE, VoxelType::int16);
  round_trip<std::uint32_t>(dir, "u32", H5T_STD_U32LE, VoxelType::uint32);
  round_trip<std::int32_t>(dir, "i32be", H5T_STD_I32BE, VoxelType::int32);
  round_trip<float>(dir, "f32", H5T_IEEE_F32LE, VoxelType::float32);
  round_trip<double>(dir, "f64be", H5T_IEEE_F64BE, VoxelType::float64);
}

// Values a float cannot hold exactly, or at all, convert as decode_voxels_into converts them.
TEST(Hdf5Reader, ConvertsWideValuesAsTheOtherReaders) {
  const ScratchDir dir("hdf5-wide");
  const std::vector<double> f64{1e300, -1e300, std::numeric_limits<double>::quiet_NaN(), 0.1, 1.0 / 3, 5, 6, 7};
  const std::vector<std::int32_t> i32{16777217, -16777219, 2147483647, -2147483647 - 1, 1, 2, 3, 4};
  const std::vector<std::uint32_t> u32{4294967295u, 16777217u, 0, 1, 2, 3, 4, 5};
  const std::vector<hsize_t> shape{2, 2, 2};
  write_hdf5(dir / "f64.h5", "/v", shape, f64);
  write_hdf5(dir / "i32.h5", "/v", shape, i32);
  write_hdf5(dir / "u32.h5", "/v", shape, u32);
  const auto expect_decoded = [&](const std::string& name, VoxelType type, const auto& values) {
    SCOPED_TRACE(name);
    std::vector<float> expected(values.size());
    decode_voxels_into(std::as_bytes(std::span(values)), type, Endian::little, expected.data());
    const VoxelArray read = read_layout_box(file_layout((dir / name).string() + ":/v"), {0, 0, 0}, {2, 2, 2});
    const std::vector<float> got = read.to_floats();
    ASSERT_EQ(got.size(), expected.size());
    for (std::size_t i = 0; i < got.size(); ++i) {
      if (std::isnan(expected[i])) EXPECT_TRUE(std::isnan(got[i])) << i;
      else EXPECT_EQ(got[i], expected[i]) << i;
    }
  };
  expect_decoded("f64.h5", VoxelType::float64, f64);
  expect_decoded("i32.h5", VoxelType::int32, i32);
  expect_decoded("u32.h5", VoxelType::uint32, u32);
  const Volume v = read_volume_file((dir / "f64.h5").string() + ":/v");
  EXPECT_EQ(v.infinite_voxels, 2);
  EXPECT_EQ(v.nan_voxels, 1);
  EXPECT_EQ(v.max_value, 7.0f);
}

TEST(Hdf5Reader, ReadsChunkedGzipDatasets) {
  const ScratchDir dir("hdf5-gzip");
  const std::vector<hsize_t> shape{7, 6, 5};  // dims {5, 6, 7}
  const auto values = values_of<std::uint16_t>(5 * 6 * 7);
  write_hdf5(dir / "z.h5", "/v", shape, values, {.chunk = {3, 4, 2}, .gzip_level = 6});
  const std::string spec = (dir / "z.h5").string() + ":/v";
  const Volume whole = load_volume(spec, dir.path());
  ASSERT_EQ(whole.dims, (Dims3{5, 6, 7}));
  for (std::int64_t i = 0; i < 5 * 6 * 7; ++i) ASSERT_EQ(whole.voxels[static_cast<std::size_t>(i)], values[static_cast<std::size_t>(i)]) << i;
  // A box across chunk edges on every axis.
  const VoxelLayout layout = file_layout(spec);
  const VoxelArray box = read_layout_box(layout, {1, 2, 2}, {3, 3, 4});
  const auto stored = box.values<std::uint16_t>();
  std::size_t at = 0;
  for (std::int64_t z = 2; z < 6; ++z)
    for (std::int64_t y = 2; y < 5; ++y)
      for (std::int64_t x = 1; x < 4; ++x) EXPECT_EQ(stored[at++], values[static_cast<std::size_t>((z * 6 + y) * 5 + x)]);
  // A float dataset through gzip too, resolved as --volume resolves it.
  write_hdf5(dir / "f.h5", "/a/b/c", shape, values_of<float>(5 * 6 * 7), {.chunk = {7, 6, 5}, .gzip_level = 1});
  const VolumeSource source = resolve_volume((dir / "f.h5").string() + ":/a/b/c", dir.path());
  EXPECT_FALSE(source.synthetic);
  EXPECT_EQ(source.dims(), (Dims3{5, 6, 7}));
  EXPECT_EQ(read_layout(source.layout, source.source).voxels[209], -60.0f + 7 * 209);
}

TEST(Hdf5Reader, SpacingAndOriginFromAttributes) {
  const ScratchDir dir("hdf5-geometry");
  const auto values = values_of<std::uint8_t>(24);
  const auto layout_with = [&](const std::string& name, std::vector<std::pair<std::string, std::vector<double>>> attributes) {
    write_hdf5(dir / (name + ".h5"), "/v", kShape, values, {.attributes = std::move(attributes)});
    return file_layout((dir / (name + ".h5")).string() + ":/v");
  };
  const VoxelLayout plain = layout_with("plain", {});
  EXPECT_EQ(plain.spacing, (Vec3d{1, 1, 1}));
  EXPECT_EQ(plain.origin, (Vec3d{0, 0, 0}));
  EXPECT_EQ(layout_with("xyz", {{"spacing", {0.5, 2, 3}}}).spacing, (Vec3d{0.5, 2, 3}));
  // element_size_um is in the dataset's axis order, z y x.
  EXPECT_EQ(layout_with("zyx", {{"element_size_um", {3, 2, 0.5}}}).spacing, (Vec3d{0.5, 2, 3}));
  EXPECT_EQ(layout_with("both", {{"element_size_um", {9, 9, 9}}, {"spacing", {1, 2, 4}}}).spacing, (Vec3d{1, 2, 4}));
  const VoxelLayout placed = layout_with("origin", {{"origin", {-1.5, 0, 10}}});
  EXPECT_EQ(placed.origin, (Vec3d{-1.5, 0, 10}));
  EXPECT_EQ(read_volume_file((dir / "xyz.h5").string() + ":/v").spacing, (Vec3d{0.5, 2, 3}));

  expect_error([&] { layout_with("two", {{"spacing", {1, 2}}}); }, {"two.h5:/v", "attribute spacing must hold 3 numbers"});
  expect_error([&] { layout_with("negative", {{"spacing", {1, -2, 1}}}); }, {"negative.h5:/v", "spacing"});
  expect_error([&] { layout_with("far", {{"origin", {1, std::numeric_limits<double>::infinity(), 1}}}); },
               {"far.h5:/v", "origin"});
}

TEST(Hdf5Reader, ErrorsNameTheFileAndDatasetOnOneLine) {
  const ScratchDir dir("hdf5-errors");
  const auto f = [&](const std::string& name) { return (dir / name).string(); };
  write_hdf5(dir / "ok.h5", "/group/v", kShape, values_of<float>(24));
  write_hdf5(dir / "ok.h5", "/flat", {4, 6}, values_of<float>(24), {.add = true});
  write_hdf5(dir / "ok.h5", "/wide", kShape, values_of<std::int64_t>(24), {.add = true});
  write_hdf5(dir / "ok.h5", "/empty", {0, 3, 4}, std::vector<float>{}, {.add = true});
  write_hdf5(dir / "ok.h5", "/huge", {1, 1, hsize_t{1} << 21}, std::vector<std::uint8_t>{}, {.add = true, .leave_unwritten = true});
  write_hdf5(dir / "ok.h5", "/too_many", {2048, 2048, 1024}, std::vector<std::uint8_t>{}, {.add = true, .leave_unwritten = true});
  test::write_bytes(dir / "text.h5", std::vector<unsigned char>(100, 'x'));

  expect_error([&] { file_layout(f("missing.h5") + ":/v"); }, {"missing.h5:/v", "no such file"});
  expect_error([&] { file_layout(f("text.h5") + ":/v"); }, {"text.h5:/v", "not an HDF5 file"});
  expect_error([&] { file_layout(f("ok.h5") + ":/nope"); }, {"ok.h5:/nope", "no such dataset"});
  expect_error([&] { file_layout(f("ok.h5") + ":/group/nope/deeper"); }, {"ok.h5:/group/nope/deeper", "no such dataset"});
  expect_error([&] { file_layout(f("ok.h5") + ":/group"); }, {"ok.h5:/group", "not a dataset"});
  expect_error([&] { file_layout(f("ok.h5") + ":/flat"); }, {"ok.h5:/flat", "2-D dataset", "3-D"});
  expect_error([&] { file_layout(f("ok.h5") + ":/wide"); }, {"ok.h5:/wide", "unsupported voxel type (8-byte integer)"});
  expect_error([&] { file_layout(f("ok.h5") + ":/empty"); }, {"ok.h5:/empty", "zero or absurd"});
  expect_error([&] { file_layout(f("ok.h5") + ":/huge"); }, {"ok.h5:/huge", "zero or absurd"});
  expect_error([&] { file_layout(f("ok.h5") + ":/too_many"); }, {"ok.h5:/too_many", "exceed"});
  expect_error([&] { file_layout(f("ok.h5")); }, {"ok.h5", "needs the dataset", ":/group/dataset"});
  expect_error([&] { load_volume(f("ok.h5") + ":/nope", dir.path()); }, {"ok.h5:/nope", "no such dataset"});
  // A file that changed after its header was read.
  const VoxelLayout layout = file_layout(f("ok.h5") + ":/group/v");
  write_hdf5(dir / "ok.h5", "/group/v", {2, 3, 5}, values_of<float>(30));
  expect_error([&] { read_layout_box(layout, {0, 0, 0}, {1, 1, 1}); }, {"ok.h5:/group/v", "changed"});
  EXPECT_THROW(read_layout_box(layout, {0, 0, 0}, {5, 1, 1}), std::logic_error);
}

}  // namespace
}  // namespace sortlast
