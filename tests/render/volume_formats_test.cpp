// The .vti and MetaImage readers on small files written here: every type and encoding against
// the voxel values, boxes read by range (only the brick's blocks and base64 characters are
// decoded), the array choice, the origin, and one-line errors for bad files.
#include <gtest/gtest.h>

#include <cmath>
#include <type_traits>

#include "sortlast/volume/load.hpp"
#include "sortlast/volume/readers.hpp"
#include "sortlast/volume/voxel_layout.hpp"
#include "test_files.hpp"
#include "vti_files.hpp"

namespace sortlast {
namespace {

using test::append;
using test::append_value;
using test::ScratchDir;
using test::VtiArray;
using test::VtiEncoding;
using test::write_bytes;

const Dims3 kDims{5, 4, 3};
constexpr int kCount = 60;
const std::array<std::int64_t, 6> kExtent{0, 4, 0, 3, 0, 2};

// The value of voxel i as type T: negatives for signed types, halves for floats.
template <class T>
T value_of(int i) {
  if constexpr (std::is_floating_point_v<T>) return static_cast<T>(i * 0.5 - 3.0);
  else if constexpr (std::is_signed_v<T>) return static_cast<T>(i - 7);
  else return static_cast<T>(i * 3);
}

template <class T>
std::vector<unsigned char> voxel_bytes_of(bool big) {
  std::vector<unsigned char> out;
  for (int i = 0; i < kCount; ++i) append_value<T>(out, value_of<T>(i), big);
  return out;
}

template <class T>
std::string voxel_text() {
  std::string out;
  for (int i = 0; i < kCount; ++i) {
    const T v = value_of<T>(i);
    if constexpr (std::is_floating_point_v<T>) out += std::to_string(v);
    else out += std::to_string(static_cast<long long>(v));
    out += i % 7 == 6 ? "\n   " : " ";
  }
  return out;
}

template <class T>
void expect_values(const Volume& v) {
  ASSERT_EQ(v.dims, kDims);
  ASSERT_EQ(v.voxels.size(), static_cast<std::size_t>(kCount));
  for (int i = 0; i < kCount; ++i)
    EXPECT_EQ(v.voxels[static_cast<std::size_t>(i)], static_cast<float>(value_of<T>(i))) << "voxel " << i;
}

// Expects `f` to throw std::runtime_error whose one-line message contains every one of `parts`.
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

template <class T>
VtiArray array_of(const std::string& type, const VtiEncoding& e, const std::string& name = "values") {
  return {name, type, voxel_bytes_of<T>(e.big_endian), voxel_text<T>()};
}

// Every encoding vtkXMLWriter has, for the type T named `type`.
template <class T>
void round_trip_every_encoding(const std::string& type) {
  ScratchDir dir("vti-" + type);
  int n = 0;
  for (const std::string format : {"ascii", "binary", "appended"})
    for (const bool base64 : {false, true})
      for (const std::string compressor : {"", "zlib", "lz4"})
        for (const bool wide : {false, true})
          for (const bool big : {false, true})
            for (const std::int64_t block : {32768, 7, 40}) {
              if (format == "ascii" && (base64 || !compressor.empty() || wide || big || block != 32768)) continue;
              if (format == "binary" && base64) continue;
              if (compressor.empty() && block != 32768) continue;
              const VtiEncoding e{format, base64, compressor, wide, big, block};
              const std::string what = format + (base64 ? " base64" : "") + " " + compressor + (wide ? " UInt64" : "") +
                                       (big ? " big" : "") + " block " + std::to_string(block);
              SCOPED_TRACE(what);
              const auto path = dir / ("v" + std::to_string(n++) + ".vti");
              write_bytes(path, test::vti_file({array_of<T>(type, e)}, e, kExtent, "values"));
              const Volume v = read_vti(path);
              expect_values<T>(v);
              // A box by range equals the same box of the whole volume.
              const VoxelLayout layout = vti_layout(path);
              if (layout.streamed()) continue;
              const Dims3 lo{1, 1, 1}, size{3, 2, 2};
              const std::vector<float> box = read_layout_box(layout, lo, size).to_floats();
              std::size_t at = 0;
              for (std::int64_t z = lo[2]; z < lo[2] + size[2]; ++z)
                for (std::int64_t y = lo[1]; y < lo[1] + size[1]; ++y)
                  for (std::int64_t x = lo[0]; x < lo[0] + size[0]; ++x) EXPECT_EQ(box[at++], v.at(x, y, z));
            }
}

TEST(VtiReader, EveryTypeInEveryEncoding) {
  round_trip_every_encoding<std::int8_t>("Int8");
  round_trip_every_encoding<std::uint8_t>("UInt8");
  round_trip_every_encoding<std::int16_t>("Int16");
  round_trip_every_encoding<std::uint16_t>("UInt16");
  round_trip_every_encoding<std::int32_t>("Int32");
  round_trip_every_encoding<std::uint32_t>("UInt32");
  round_trip_every_encoding<float>("Float32");
  round_trip_every_encoding<double>("Float64");
}

TEST(VtiReader, ReportsHowABrickIsRead) {
  ScratchDir dir("vti-how");
  const auto how = [&](const VtiEncoding& e) {
    write_bytes(dir / "h.vti", test::vti_file({array_of<float>("Float32", e)}, e, kExtent, ""));
    const VoxelLayout layout = vti_layout(dir / "h.vti");
    return layout.encoded ? layout.encoded->how() : std::string("plain");
  };
  EXPECT_EQ(how({"appended", false, "", false, false, 32768}), "plain");
  EXPECT_EQ(how({"appended", false, "zlib", false, false, 32768}), "zlib blocks of the brick");
  EXPECT_EQ(how({"appended", true, "lz4", false, false, 32768}), "LZ4 blocks of the brick, from base64");
  EXPECT_EQ(how({"binary", false, "", false, false, 32768}), "base64 characters of the brick");
  EXPECT_EQ(how({"ascii", false, "", false, false, 32768}), "ASCII parsed on rank 0, sent in slabs");
}

// The byte offset in `file` of the compressed block `i`, for an appended raw array (UInt32 header).
std::size_t block_offset(const std::vector<unsigned char>& file, int i) {
  const std::string text(file.begin(), file.end());
  std::size_t at = text.find("   _") + 4;
  const auto word = [&](std::size_t k) {
    std::uint32_t w = 0;
    std::memcpy(&w, file.data() + at + 4 * k, 4);
    return static_cast<std::size_t>(w);
  };
  const std::size_t blocks = word(0);
  std::size_t offset = at + 4 * (3 + blocks);
  for (int k = 0; k < i; ++k) offset += word(3 + static_cast<std::size_t>(k));
  return offset;
}

TEST(VtiReader, ABoxDecodesOnlyItsBlocks) {
  ScratchDir dir("vti-blocks");
  // Blocks of one z plane (20 float32 = 80 bytes): 3 blocks; block 2 holds plane z = 2 alone.
  const VtiEncoding e{"appended", false, "zlib", false, false, 80};
  auto file = test::vti_file({array_of<float>("Float32", e)}, e, kExtent, "values");
  const std::size_t at = block_offset(file, 2);
  for (std::size_t k = 0; k < 6; ++k) file[at + k] ^= 0x5a;
  write_bytes(dir / "c.vti", file);
  const VoxelLayout layout = vti_layout(dir / "c.vti");
  const std::vector<float> planes = read_layout_box(layout, {0, 0, 0}, {5, 4, 2}).to_floats();
  for (int i = 0; i < 40; ++i) EXPECT_EQ(planes[static_cast<std::size_t>(i)], value_of<float>(i));
  expect_error([&] { read_layout_box(layout, {0, 0, 2}, {5, 4, 1}); }, {"c.vti", "corrupt zlib block 2 of 3", "\"values\""});
  expect_error([&] { read_vti(dir / "c.vti"); }, {"c.vti", "corrupt zlib block 2"});
}

TEST(VtiReader, ABoxDecodesOnlyItsBase64Characters) {
  ScratchDir dir("vti-base64");
  const VtiEncoding e{"binary", false, "", false, false, 32768};
  auto file = test::vti_file({array_of<std::uint8_t>("UInt8", e)}, e, kExtent, "values");
  // The stream is 4 header bytes and 60 voxels: voxel 57's characters are near the text's end.
  const std::string text(file.begin(), file.end());
  const std::size_t end = text.find("\n        </DataArray>");
  file[end - 3] = '!';
  write_bytes(dir / "b.vti", file);
  const VoxelLayout layout = vti_layout(dir / "b.vti");
  const std::vector<float> first = read_layout_box(layout, {0, 0, 0}, {5, 4, 2}).to_floats();
  for (int i = 0; i < 40; ++i) EXPECT_EQ(first[static_cast<std::size_t>(i)], value_of<std::uint8_t>(i));
  expect_error([&] { read_vti(dir / "b.vti"); }, {"b.vti", "bad base64 character 0x21"});
}

TEST(VtiReader, ChoosesTheArray) {
  ScratchDir dir("vti-arrays");
  const VtiEncoding e{"appended", true, "zlib", false, false, 32768};
  VtiArray other = array_of<std::int16_t>("Int16", e, "other");
  const std::vector<VtiArray> arrays{other, array_of<float>("Float32", e, "density")};
  write_bytes(dir / "active.vti", test::vti_file(arrays, e, kExtent, "density"));
  expect_values<float>(read_vti(dir / "active.vti"));
  expect_values<std::int16_t>(read_vti(dir / "active.vti", "other"));
  write_bytes(dir / "first.vti", test::vti_file(arrays, e, kExtent, ""));
  expect_values<std::int16_t>(read_vti(dir / "first.vti"));
  expect_values<float>(load_volume((dir / "first.vti").string(), dir.path(), std::nullopt, "density"));
  expect_error([&] { read_vti(dir / "first.vti", "pressure"); },
               {"first.vti", "no point data array \"pressure\"", "\"other\", \"density\""});
  write_bytes(dir / "u8.raw", voxel_bytes_of<std::uint8_t>(false));
  expect_error([&] { file_layout(dir / "u8.raw", "density"); }, {"u8.raw", "only .vti files have named arrays"});
}

TEST(VtiReader, OriginAndSpacing) {
  ScratchDir dir("vti-origin");
  const VtiEncoding e;
  write_bytes(dir / "o.vti", test::vti_file({array_of<float>("Float32", e)}, e, {2, 6, 0, 3, -1, 1}, "", "1 2 3", "0.5 1 2"));
  const VoxelLayout layout = vti_layout(dir / "o.vti");
  EXPECT_EQ(layout.dims, kDims);
  EXPECT_EQ(layout.spacing, (Vec3d{0.5, 1, 2}));
  EXPECT_EQ(layout.origin, (Vec3d{2, 2, 1}));
  EXPECT_EQ(resolve_volume((dir / "o.vti").string(), dir.path()).origin(), (Vec3d{2, 2, 1}));
}

// `file` with its first occurrence of `from` replaced by `to`.
std::vector<unsigned char> replaced(std::vector<unsigned char> file, const std::string& from, const std::string& to) {
  std::string text(file.begin(), file.end());
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return {text.begin(), text.end()};
}

TEST(VtiReader, Errors) {
  ScratchDir dir("vti-errors");
  const VtiEncoding e{"appended", false, "zlib", false, false, 32768};
  const auto good = test::vti_file({array_of<float>("Float32", e)}, e, kExtent, "values");
  const auto bad = [&](const std::string& name, const std::vector<unsigned char>& bytes) {
    write_bytes(dir / name, bytes);
    return dir / name;
  };
  expect_error([&] { read_vti(dir / "missing.vti"); }, {"missing.vti", "no such file"});
  expect_error([&] { read_vti(bad("empty.vti", {})); }, {"empty.vti", "empty file"});
  expect_error([&] { read_vti(bad("xml.vti", replaced(good, "<Piece", "<Piece <"))); }, {"xml.vti", "bad XML"});
  expect_error([&] { read_vti(bad("poly.vti", replaced(good, "\"ImageData\"", "\"PolyData\""))); },
               {"poly.vti", "\"PolyData\" file, not ImageData"});
  expect_error([&] { read_vti(bad("comp.vti", replaced(good, "NumberOfComponents=\"1\"", "NumberOfComponents=\"3\""))); },
               {"comp.vti", "3 components (only 1 is supported)"});
  expect_error([&] { read_vti(bad("i64.vti", replaced(good, "\"Float32\"", "\"Int64\""))); },
               {"i64.vti", "type \"Int64\"", "not supported"});
  expect_error([&] { read_vti(bad("lzma.vti", replaced(good, "vtkZLibDataCompressor", "vtkLZMADataCompressor"))); },
               {"lzma.vti", "vtkLZMADataCompressor", "not supported"});
  expect_error([&] { read_vti(bad("dims.vti", replaced(good, "WholeExtent=\"0 4", "WholeExtent=\"0 5"))); },
               {"dims.vti", "Extent differs"});
  {
    auto f = replaced(good, "WholeExtent=\"0 4", "WholeExtent=\"0 5");
    f = replaced(f, "Extent=\"0 4", "Extent=\"0 5");
    expect_error([&] { read_vti(bad("size.vti", f)); }, {"size.vti", "compression header", "need 288 bytes"});
  }
  expect_error([&] { read_vti(bad("dir.vti", replaced(good, "Direction=\"1 0 0", "Direction=\"0 1 0"))); },
               {"dir.vti", "Direction is not the identity"});
  {
    const std::string text(good.begin(), good.end());
    const std::size_t cut = text.find("\n  </AppendedData>") - 5;
    expect_error([&] { read_vti(bad("cut.vti", {good.begin(), good.begin() + static_cast<std::ptrdiff_t>(cut)})); },
                 {"cut.vti", "truncated"});
  }
  {
    const VtiEncoding plain{"appended", false, "", false, false, 32768};
    auto f = test::vti_file({array_of<float>("Float32", plain)}, plain, kExtent, "values");
    const std::string text(f.begin(), f.end());
    f[text.find("   _") + 4] = 0xf1;  // the size header: 241 bytes, not 240
    expect_error([&] { read_vti(bad("hdr.vti", f)); }, {"hdr.vti", "holds 241 bytes", "needs 240"});
  }
  {
    auto f = test::vti_file({array_of<float>("Float32", e)}, e, kExtent, "values");
    write_bytes(dir / "cells.vti", replaced(replaced(f, "<PointData Scalars=\"values\">", "<PointData/><CellData>"),
                                            "</PointData>\n      <CellData>", ""));
    expect_error([&] { read_vti(dir / "cells.vti"); }, {"cells.vti", "cell data is not supported"});
  }
  {
    const VtiEncoding ascii{"ascii", false, "", false, false, 32768};
    auto f = test::vti_file({array_of<float>("Float32", ascii)}, ascii, kExtent, "values");
    expect_error([&] { read_vti(bad("few.vti", replaced(f, " 26.500000", ""))); }, {"few.vti", "truncated", "\"values\""});
    expect_error([&] { read_vti(bad("many.vti", replaced(f, " 26.500000", " 26.5 1"))); },
                 {"many.vti", "more ASCII values"});
    expect_error([&] { read_vti(bad("word.vti", replaced(f, " 26.500000", " x"))); }, {"word.vti", "bad ASCII value \"x\""});
  }
  {
    const VtiEncoding inline64{"binary", false, "lz4", true, true, 50};
    auto f = test::vti_file({array_of<double>("Float64", inline64)}, inline64, kExtent, "values");
    expect_error([&] { read_vti(bad("long.vti", replaced(f, "\n        </DataArray>", "AAAA\n        </DataArray>"))); },
                 {"long.vti", "base64 characters where its header needs"});
  }
}

// ---- MetaImage ----

std::string meta_header(const std::string& type, const std::string& data_file, const std::string& extra = "") {
  return "ObjectType = Image\nNDims = 3\nBinaryData = True\n" + extra +
         "TransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = 1.5 -2 3\nElementSpacing = 0.5 1 2\nDimSize = 5 4 3\n"
         "ElementType = " + type + "\nElementDataFile = " + data_file + "\n";
}

std::vector<unsigned char> zlib_compressed(const std::vector<unsigned char>& in) {
  uLongf size = compressBound(static_cast<uLong>(in.size()));
  std::vector<unsigned char> out(size);
  compress2(out.data(), &size, in.data(), static_cast<uLong>(in.size()), 6);
  out.resize(size);
  return out;
}

template <class T>
void meta_round_trip(const std::string& type) {
  ScratchDir dir("mha-" + type);
  for (const bool big : {false, true})
    for (const bool compressed : {false, true}) {
      SCOPED_TRACE(type + (big ? " big" : "") + (compressed ? " compressed" : ""));
      const auto voxels = voxel_bytes_of<T>(big);
      const auto data = compressed ? zlib_compressed(voxels) : voxels;
      const std::string extra = std::string("ElementByteOrderMSB = ") + (big ? "True" : "False") + "\nCompressedData = " +
                                (compressed ? "True\nCompressedDataSize = " + std::to_string(data.size()) : "False") + "\n";
      std::vector<unsigned char> mha;
      append(mha, meta_header(type, "LOCAL", extra));
      mha.insert(mha.end(), data.begin(), data.end());
      write_bytes(dir / "v.mha", mha);
      const Volume v = read_metaimage(dir / "v.mha");
      expect_values<T>(v);
      EXPECT_EQ(v.spacing, (Vec3d{0.5, 1, 2}));
      EXPECT_EQ(metaimage_layout(dir / "v.mha").origin, (Vec3d{1.5, -2, 3}));
      std::vector<unsigned char> mhd;
      append(mhd, meta_header(type, compressed ? "v.zraw" : "v.raw", extra));
      write_bytes(dir / "v.mhd", mhd);
      write_bytes(dir / (compressed ? "v.zraw" : "v.raw"), data);
      expect_values<T>(read_volume_file(dir / "v.mhd"));
    }
}

TEST(MetaImageReader, EveryTypeRawAndCompressed) {
  meta_round_trip<std::uint8_t>("MET_UCHAR");
  meta_round_trip<std::int8_t>("MET_CHAR");
  meta_round_trip<std::uint16_t>("MET_USHORT");
  meta_round_trip<std::int16_t>("MET_SHORT");
  meta_round_trip<std::uint32_t>("MET_UINT");
  meta_round_trip<std::int32_t>("MET_INT");
  meta_round_trip<float>("MET_FLOAT");
  meta_round_trip<double>("MET_DOUBLE");
}

TEST(MetaImageReader, HeaderSizeAndOtherSpellings) {
  ScratchDir dir("mha-spellings");
  std::vector<unsigned char> skipped = voxel_bytes_of<std::int16_t>(true);
  skipped.insert(skipped.begin(), 10, 0xee);
  write_bytes(dir / "h.raw", skipped);
  std::vector<unsigned char> mhd;
  append(mhd, "ObjectType = Image\nNDims = 3\nDimSize = 5 4 3\nElementSize = 2 2 2\nPosition = 4 5 6\n"
              "BinaryDataByteOrderMSB = True\nHeaderSize = 10\nElementType = MET_SHORT\nElementDataFile = h.raw\n");
  write_bytes(dir / "h.mhd", mhd);
  const Volume v = read_metaimage(dir / "h.mhd");
  expect_values<std::int16_t>(v);
  EXPECT_EQ(v.spacing, (Vec3d{2, 2, 2}));
  EXPECT_EQ(metaimage_layout(dir / "h.mhd").origin, (Vec3d{4, 5, 6}));
  write_bytes(dir / "h.mhd", replaced(mhd, "HeaderSize = 10", "HeaderSize = -1"));
  expect_values<std::int16_t>(read_metaimage(dir / "h.mhd"));
}

TEST(MetaImageReader, Errors) {
  ScratchDir dir("mha-errors");
  const auto voxels = voxel_bytes_of<float>(false);
  std::vector<unsigned char> good;
  append(good, meta_header("MET_FLOAT", "LOCAL"));
  good.insert(good.end(), voxels.begin(), voxels.end());
  const auto bad = [&](const std::string& name, const std::vector<unsigned char>& bytes) {
    write_bytes(dir / name, bytes);
    return dir / name;
  };
  expect_error([&] { read_metaimage(dir / "missing.mha"); }, {"missing.mha", "no such file"});
  expect_error([&] { read_metaimage(bad("nd.mha", replaced(good, "NDims = 3", "NDims = 2"))); }, {"nd.mha", "NDims 2"});
  expect_error([&] { read_metaimage(bad("t.mha", replaced(good, "MET_FLOAT", "MET_LONG_LONG"))); },
               {"t.mha", "ElementType \"MET_LONG_LONG\" is not supported"});
  expect_error([&] { read_metaimage(bad("ch.mha", replaced(good, "NDims = 3\n", "NDims = 3\nElementNumberOfChannels = 3\n"))); },
               {"ch.mha", "ElementNumberOfChannels 3"});
  expect_error([&] { read_metaimage(bad("list.mha", replaced(good, "= LOCAL", "= slice%03d.raw 1 3 1"))); },
               {"list.mha", "list or pattern"});
  expect_error([&] { read_metaimage(bad("short.mha", {good.begin(), good.end() - 4})); }, {"short.mha", "truncated"});
  {
    auto f = good;
    f.push_back(0);
    expect_error([&] { read_metaimage(bad("long.mha", f)); }, {"long.mha", "do not match DimSize 5x4x3"});
  }
  expect_error([&] { read_metaimage(bad("nofile.mhd", replaced(good, "= LOCAL", "= absent.raw"))); },
               {"absent.raw", "no such file"});
  expect_error([&] { read_metaimage(bad("line.mha", replaced(good, "NDims = 3", "NDims 3"))); },
               {"line.mha", "bad MetaImage header line"});
  expect_error([&] { read_metaimage(bad("end.mha", replaced(good, "ElementDataFile = LOCAL\n", ""))); },
               {"end.mha", "lacks ElementDataFile"});
  expect_error([&] { read_metaimage(bad("rot.mha", replaced(good, "1 0 0 0 1 0", "0 1 0 1 0 0"))); },
               {"rot.mha", "TransformMatrix is not the identity"});
  {
    std::vector<unsigned char> z;
    append(z, meta_header("MET_FLOAT", "LOCAL", "CompressedData = True\n"));
    auto packed = zlib_compressed(voxels);
    packed[packed.size() / 2] ^= 0xff;
    packed[packed.size() / 2 + 1] ^= 0xff;
    z.insert(z.end(), packed.begin(), packed.end());
    expect_error([&] { read_metaimage(bad("z.mha", z)); }, {"z.mha", "compressed data"});
  }
}

}  // namespace
}  // namespace sortlast
