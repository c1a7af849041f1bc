// The volume readers against the bad files docs/robustness.md names, through their public entry points:
// truncated data, a dimension of zero or beyond 2^31 voxels (or one that wraps 32 bits), and an
// unknown voxel type. Each must be refused with std::runtime_error naming the file and the fault.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "sortlast/volume/readers.hpp"

namespace sortlast {
namespace {

namespace fs = std::filesystem;

class VolumeRobustness : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("sortlast-volume-robustness-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  fs::path write(const std::string& name, const std::vector<unsigned char>& bytes) {
    const fs::path path = dir_ / name;
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    return path;
  }
  fs::path write(const std::string& name, const std::string& text, std::size_t data_bytes = 0) {
    std::vector<unsigned char> bytes(text.begin(), text.end());
    bytes.resize(bytes.size() + data_bytes, 7);
    return write(name, bytes);
  }

  fs::path dir_;
};

// Runs `read` and expects std::runtime_error whose message names `path` and contains `words`.
template <class F>
void expect_refused(F&& read, const fs::path& path, const std::string& words) {
  try {
    read();
    ADD_FAILURE() << path << ": accepted, expected an error containing '" << words << "'";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << "message does not name the file: " << message;
    EXPECT_NE(message.find(words), std::string::npos) << "expected '" << words << "' in: " << message;
  }
}

std::vector<unsigned char> gzip(const std::vector<unsigned char>& bytes) {
  z_stream z{};
  deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
  std::vector<unsigned char> out(deflateBound(&z, static_cast<uLong>(bytes.size())) + 32);
  z.next_in = const_cast<unsigned char*>(bytes.data());
  z.avail_in = static_cast<uInt>(bytes.size());
  z.next_out = out.data();
  z.avail_out = static_cast<uInt>(out.size());
  deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

// A little-endian single-file NIfTI-1 volume with data at 352.
std::vector<unsigned char> nifti(std::int16_t nx, std::int16_t ny, std::int16_t nz, std::int16_t datatype,
                                 std::int16_t bitpix, std::size_t data_bytes) {
  std::vector<unsigned char> h(352 + data_bytes, 3);
  std::fill(h.begin(), h.begin() + 352, 0);
  const auto put16 = [&](std::size_t at, std::int16_t v) { std::memcpy(h.data() + at, &v, 2); };
  const std::int32_t size = 348;
  std::memcpy(h.data(), &size, 4);
  put16(40, 3);
  put16(42, nx);
  put16(44, ny);
  put16(46, nz);
  for (std::size_t i = 4; i <= 7; ++i) put16(40 + 2 * i, 1);
  put16(70, datatype);
  put16(72, bitpix);
  const float one = 1.0f, offset = 352.0f;
  for (std::size_t i = 1; i <= 3; ++i) std::memcpy(h.data() + 76 + 4 * i, &one, 4);
  std::memcpy(h.data() + 108, &offset, 4);
  std::memcpy(h.data() + 344, "n+1\0", 4);
  return h;
}

std::string nrrd_header(const std::string& type, const std::string& sizes, const std::string& encoding = "raw") {
  return "NRRD0004\ntype: " + type + "\ndimension: 3\nsizes: " + sizes + "\nendian: little\nencoding: " + encoding +
         "\n\n";
}

TEST_F(VolumeRobustness, RawTruncatedZeroHugeAndUnknownType) {
  const fs::path p = write("v.raw", std::string(63, 'x'));
  expect_refused([&] { read_raw(p, {4, 4, 4}, VoxelType::uint8); }, p, "truncated");
  expect_refused([&] { read_raw(p, {0, 4, 4}, VoxelType::uint8); }, p, "zero or absurd");
  expect_refused([&] { read_raw(p, {(std::int64_t{1} << 31) + 1, 1, 1}, VoxelType::uint8); }, p, "zero or absurd");
  expect_refused([&] { read_raw(p, {1 << 20, 1 << 20, 1}, VoxelType::uint8); }, p, "exceed");
  EXPECT_THROW(parse_voxel_type("float16"), std::runtime_error);
}

TEST_F(VolumeRobustness, NrrdTruncated) {
  const fs::path raw = write("raw.nrrd", nrrd_header("uint16", "4 4 4"), 127);
  expect_refused([&] { read_nrrd(raw); }, raw, "truncated");
  std::vector<unsigned char> data(128, 1);
  std::vector<unsigned char> file;
  const std::string head = nrrd_header("uint16", "4 4 4", "gzip");
  file.assign(head.begin(), head.end());
  const auto z = gzip(data);
  file.insert(file.end(), z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2));
  const fs::path gz = write("gz.nrrd", file);
  expect_refused([&] { read_nrrd(gz); }, gz, "truncated");
  const fs::path detached = write("d.nhdr", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n"
                                            "data file: d.raw\n\n");
  const fs::path data_file = write("d.raw", std::string(10, 'x'));
  expect_refused([&] { read_nrrd(detached); }, data_file, "truncated");
}

TEST_F(VolumeRobustness, NrrdDimensionsZeroHugeOrWrapping) {
  const fs::path zero = write("zero.nrrd", nrrd_header("uint8", "0 4 4"));
  expect_refused([&] { read_nrrd(zero); }, zero, "zero or absurd");
  const fs::path negative = write("negative.nrrd", nrrd_header("uint8", "-4 4 4"));
  expect_refused([&] { read_nrrd(negative); }, negative, "zero or absurd");
  const fs::path huge = write("huge.nrrd", nrrd_header("uint8", "2147483649 1 1"));
  expect_refused([&] { read_nrrd(huge); }, huge, "zero or absurd");
  // 2^32 + 1 would be 1 if anything kept it in 32 bits.
  const fs::path wraps = write("wraps.nrrd", nrrd_header("uint8", "4294967297 1 1"), 1);
  expect_refused([&] { read_nrrd(wraps); }, wraps, "zero or absurd");
  const fs::path product = write("product.nrrd", nrrd_header("uint8", "1048576 1048576 2"));
  expect_refused([&] { read_nrrd(product); }, product, "exceed");
  const fs::path overflow = write("overflow.nrrd", nrrd_header("uint8", "99999999999999999999 1 1"));
  expect_refused([&] { read_nrrd(overflow); }, overflow, "bad integer");
}

TEST_F(VolumeRobustness, NrrdUnknownType) {
  for (const char* type : {"complex", "float16", "block", "int64"}) {
    const fs::path p = write(std::string(type) + ".nrrd", nrrd_header(type, "2 2 2"), 64);
    expect_refused([&] { read_nrrd(p); }, p, "unknown or unsupported NRRD voxel type");
  }
}

TEST_F(VolumeRobustness, NiftiTruncated) {
  std::vector<unsigned char> short_header = nifti(4, 4, 4, 2, 8, 0);
  short_header.resize(200);
  const fs::path header = write("header.nii", short_header);
  expect_refused([&] { read_nifti(header); }, header, "truncated");
  const fs::path data = write("data.nii", nifti(4, 4, 4, 4, 16, 127));
  expect_refused([&] { read_nifti(data); }, data, "truncated");
  const auto whole = nifti(4, 4, 4, 4, 16, 128);
  const fs::path gz = write("data.nii.gz", gzip(std::vector<unsigned char>(whole.begin(), whole.end() - 1)));
  expect_refused([&] { read_nifti(gz); }, gz, "truncated");
}

TEST_F(VolumeRobustness, NiftiDimensionsZeroNegativeOrTooMany) {
  // NIfTI-1 stores each dimension as int16, so no single axis can pass 2^31; the product can.
  const fs::path zero = write("zero.nii", nifti(0, 4, 4, 2, 8, 0));
  expect_refused([&] { read_nifti(zero); }, zero, "dim[1] is 0");
  const fs::path negative = write("negative.nii", nifti(4, -3, 4, 2, 8, 0));
  expect_refused([&] { read_nifti(negative); }, negative, "dim[2] is -3");
  const fs::path product = write("product.nii", nifti(32767, 32767, 32767, 2, 8, 16));
  expect_refused([&] { read_nifti(product); }, product, "exceed");
}

TEST_F(VolumeRobustness, NiftiUnknownType) {
  for (const int datatype : {1, 32, 128, 1024, 2048, -7}) {
    const fs::path p = write("type" + std::to_string(datatype) + ".nii", nifti(2, 2, 2, static_cast<std::int16_t>(datatype), 8, 8));
    expect_refused([&] { read_nifti(p); }, p, "unknown or unsupported NIfTI datatype");
  }
}

TEST_F(VolumeRobustness, UnknownExtension) {
  const fs::path p = write("volume.vtk", std::string(16, 'x'));
  expect_refused([&] { read_volume_file(p); }, p, "unknown volume format");
}

}  // namespace
}  // namespace sortlast
