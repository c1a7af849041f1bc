// sortlast_fuzz_seeds OUTDIR: writes the seed corpus of every fuzz target, made by the project's
// own encoders, into OUTDIR/wire, OUTDIR/npy, OUTDIR/nrrd, OUTDIR/nifti, OUTDIR/vti and
// OUTDIR/metaimage (the .vti files by the tests' writer, tests/render/vti_files.hpp).
// Deterministic: the same program writes the same files, so the corpus is built, never committed.
#include <zlib.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "sortlast/composite/wire_pixel.hpp"
#include "sortlast/encode/encoding.hpp"
#include "sortlast/io/npy.hpp"
#include "vti_files.hpp"
#include "wire_cases.hpp"

namespace fs = std::filesystem;
using sortlast::Bytes;

namespace {

void write_file(const fs::path& path, const void* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

void write_file(const fs::path& path, const Bytes& bytes) { write_file(path, bytes.data(), bytes.size()); }

// A sparse image: a disc of random premultiplied pixels with blank holes in it.
template <class P>
sortlast::Image<P> sparse_image(std::int64_t width, std::int64_t height, unsigned seed) {
  sortlast::Image<P> image(width, height);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double cx = unit(rng) * static_cast<double>(width), cy = unit(rng) * static_cast<double>(height);
  const double r = (0.2 + 0.4 * unit(rng)) * static_cast<double>(std::max(width, height));
  for (std::int64_t y = 0; y < height; ++y)
    for (std::int64_t x = 0; x < width; ++x) {
      const double dx = static_cast<double>(x) - cx, dy = static_cast<double>(y) - cy;
      if (dx * dx + dy * dy > r * r || unit(rng) < 0.2) continue;
      const double alpha = 0.05 + 0.9 * unit(rng);
      P& p = image.at(x, y);
      for (int c = 0; c < P::channels; ++c) {
        const double v = c == P::channels - 1 ? alpha : alpha * unit(rng);
        using T = typename P::channel_type;
        if constexpr (std::is_integral_v<T>) p.c[c] = static_cast<T>(v * 255.0 + 0.5);
        else p.c[c] = static_cast<T>(v);
      }
    }
  return image;
}

// The two seeds of one choice: "decode-NAME", the selector `head` and `image`'s region encoded
// with wire pixels W (left out above 64 KiB), and "trip-NAME", the selector `trip_head` and the
// first pixels of the image, 48 of them at most. Returns how many it wrote.
template <class P, class W>
int write_wire_seeds(const fs::path& dir, const std::string& name, sortlast::EncodingKind kind,
                     const sortlast::fuzz::RegionCase& rc, const sortlast::Image<P>& image,
                     std::array<std::uint8_t, 2> head, std::array<std::uint8_t, 2> trip_head) {
  int written = 0;
  Bytes input{std::byte{head[0]}, std::byte{head[1]}};
  sortlast::encode<W>(kind, image, rc.region, sortlast::bounding_rect(image), input);
  if (input.size() <= 65536) {
    write_file(dir / ("decode-" + name), input);
    ++written;
  }
  const std::size_t n = std::min<std::size_t>(48, image.pixels().size()) * sizeof(P);
  Bytes trip{std::byte{trip_head[0]}, std::byte{trip_head[1]}};
  sortlast::put_bytes(trip, image.data(), n);
  write_file(dir / ("trip-" + name), trip);
  return written + 1;
}

void wire_seeds(const fs::path& dir) {
  using namespace sortlast::fuzz;
  int written = 0;
  for (int e = 0; e < static_cast<int>(kEncodings.size()); ++e)
    for (int f = 0; f < 4; ++f)
      for (int w = 0; w < 3; ++w)
        for (int c = 0; c < static_cast<int>(kRegionCases.size()); ++c) {
          if (w == 1 && kFormats[f] == sortlast::PixelFormat::rgba8) continue;  // no half wire for 8-bit pixels
          const RegionCase& rc = kRegionCases[static_cast<std::size_t>(c)];
          const std::string name = std::to_string(e) + "-" + std::to_string(f) + "-" + std::to_string(w) + "-" +
                                   std::to_string(c);
          sortlast::visit_format(kFormats[f], [&](auto pixel) {
            using P = decltype(pixel);
            sortlast::visit_wire<P>(kWires[w], [&](auto wire_pixel) {
              const auto image = sparse_image<P>(rc.width, rc.height, static_cast<unsigned>(c * 16 + f));
              written += write_wire_seeds<P, decltype(wire_pixel)>(dir, name, kEncodings[e], rc, image,
                                                                   choice_bytes(e, f, w, c % 3, c, false),
                                                                   choice_bytes(e, f, w, 0, c, true));
            });
          });
        }
  // The depth format, native wire only.
  for (int e = 0; e < static_cast<int>(kEncodings.size()); ++e)
    for (int c = 0; c < static_cast<int>(kRegionCases.size()); ++c) {
      const RegionCase& rc = kRegionCases[static_cast<std::size_t>(c)];
      using P = sortlast::RGBAZ32;
      const auto image = sparse_image<P>(rc.width, rc.height, static_cast<unsigned>(c * 16 + 5));
      written += write_wire_seeds<P, P>(dir, std::to_string(e) + "-depth-" + std::to_string(c), kEncodings[e], rc,
                                        image, depth_choice_bytes(e, c % 3, c, false), depth_choice_bytes(e, 0, c, true));
    }
  std::printf("wire: %d seeds\n", written);
}

template <class T>
sortlast::NpyArray npy_array(sortlast::NpyType type, std::vector<std::int64_t> shape, const std::vector<T>& values) {
  sortlast::NpyArray a;
  a.type = type;
  a.shape = std::move(shape);
  a.data.resize(values.size() * sizeof(T));
  if (!values.empty()) std::memcpy(a.data.data(), values.data(), a.data.size());
  return a;
}

// The same file with a version 2.0 or 3.0 preamble (a 4-byte header length).
Bytes npy_with_version(const Bytes& v1, int major) {
  const std::size_t header_length = std::to_integer<std::size_t>(v1[8]) | (std::to_integer<std::size_t>(v1[9]) << 8);
  Bytes out(v1.begin(), v1.begin() + 6);
  out.push_back(std::byte{static_cast<std::uint8_t>(major)});
  out.push_back(std::byte{0});
  for (int i = 0; i < 4; ++i) out.push_back(std::byte{static_cast<std::uint8_t>((header_length >> (8 * i)) & 0xff)});
  out.insert(out.end(), v1.begin() + 10, v1.end());
  return out;
}

// A .npy file with the header text given literally (padded with spaces and a newline).
Bytes npy_with_header(std::string dict, std::size_t data_bytes) {
  dict.append((64 - (10 + dict.size() + 1) % 64) % 64, ' ');
  dict.push_back('\n');
  Bytes out;
  for (const char c : std::string("\x93NUMPY\x01\x00", 8)) out.push_back(static_cast<std::byte>(c));
  out.push_back(std::byte{static_cast<std::uint8_t>(dict.size() & 0xff)});
  out.push_back(std::byte{static_cast<std::uint8_t>(dict.size() >> 8)});
  for (const char c : dict) out.push_back(static_cast<std::byte>(c));
  out.resize(out.size() + data_bytes, std::byte{0x3f});
  return out;
}

void npy_seeds(const fs::path& dir) {
  using sortlast::NpyType;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<float> f(4 * 4 * 4);
  for (float& v : f) v = unit(rng);
  std::vector<double> d(3 * 5 * 2);
  for (double& v : d) v = unit(rng);
  std::vector<std::uint8_t> u(2 * 2 * 4);
  for (std::size_t i = 0; i < u.size(); ++i) u[i] = static_cast<std::uint8_t>(i * 17);
  std::vector<float> bad = {0.5f, 0.5f, 0.5f, 2.0f, -1.0f, 0.0f, 0.0f, 0.5f, std::nanf(""), 0, 0, 1, 0, 0, 0, 1e30f};
  const std::vector<std::pair<std::string, sortlast::NpyArray>> arrays = {
      {"rgba-f4", npy_array(NpyType::float32, {4, 4, 4}, f)},
      {"ga-f8", npy_array(NpyType::float64, {3, 5, 2}, d)},
      {"rgba-u1", npy_array(NpyType::uint8, {2, 2, 4}, u)},
      {"bad-values", npy_array(NpyType::float32, {2, 2, 4}, bad)},
      {"empty", npy_array(NpyType::float32, {0, 3, 4}, std::vector<float>{})},
      {"vector", npy_array(NpyType::float64, {5}, std::vector<double>(5, 0.25))},
      {"scalar", npy_array(NpyType::float32, {}, std::vector<float>{1.0f})},
  };
  for (const auto& [name, array] : arrays) {
    const Bytes v1 = sortlast::encode_npy(array);
    write_file(dir / (name + ".npy"), v1);
    write_file(dir / (name + "-v2.npy"), npy_with_version(v1, 2));
    write_file(dir / (name + "-v3.npy"), npy_with_version(v1, 3));
  }
  write_file(dir / "python2.npy", npy_with_header("{'descr': '<f4', 'fortran_order': False, 'shape': (2L, 1L, 2L), }", 16));
  write_file(dir / "quotes.npy", npy_with_header("{\"shape\": (1, 2, 4), \"descr\": \"<f8\", \"fortran_order\": False}", 64));
  write_file(dir / "fortran.npy", npy_with_header("{'descr': '<f4', 'fortran_order': True, 'shape': (2, 2, 2), }", 32));
  write_file(dir / "big-endian.npy", npy_with_header("{'descr': '>f8', 'fortran_order': False, 'shape': (1, 1, 2), }", 16));
  std::printf("npy: %zu seeds\n", arrays.size() * 3 + 4);
}

// `bytes` compressed as gzip (format 1) or zlib (format 0).
Bytes deflate_bytes(const Bytes& bytes, bool gzip) {
  z_stream z{};
  if (deflateInit2(&z, 9, Z_DEFLATED, gzip ? 15 + 16 : 15, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw std::runtime_error("deflateInit2 failed");
  Bytes out(deflateBound(&z, static_cast<uLong>(bytes.size())) + 64);
  z.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(bytes.data()));
  z.avail_in = static_cast<uInt>(bytes.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  if (deflate(&z, Z_FINISH) != Z_STREAM_END) throw std::runtime_error("deflate failed");
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

Bytes ramp(std::size_t n, unsigned seed) {
  Bytes b(n);
  std::mt19937 rng(seed);
  for (std::byte& x : b) x = static_cast<std::byte>(rng() & 0xff);
  return b;
}

Bytes text_then(const std::string& text, const Bytes& data) {
  Bytes out(text.size());
  std::memcpy(out.data(), text.data(), text.size());
  out.insert(out.end(), data.begin(), data.end());
  return out;
}

void nrrd_seeds(const fs::path& dir) {
  const Bytes u8 = ramp(4 * 3 * 2, 1), i16 = ramp(3 * 3 * 3 * 2, 2), f32 = ramp(2 * 2 * 2 * 4, 3);
  std::vector<float> floats(2 * 3 * 4);
  for (std::size_t i = 0; i < floats.size(); ++i) floats[i] = static_cast<float>(i) * 0.5f;
  Bytes fdata(floats.size() * 4);
  std::memcpy(fdata.data(), floats.data(), fdata.size());
  const std::vector<std::pair<std::string, Bytes>> files = {
      {"uchar-raw", text_then("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 3 2\nencoding: raw\n\n", u8)},
      {"short-big", text_then("NRRD0005\n# comment\ntype: short\ndimension: 3\nsizes: 3 3 3\nendian: big\n"
                              "spacings: 0.5 1 2\nencoding: raw\nkey:=value\n\n", i16)},
      {"float-gzip", text_then("NRRD0004\ntype: float\ndimension: 3\nsizes: 2 3 4\nendian: little\n"
                               "space directions: (1,0,0) (0,2,0) (0,0,0.5)\nencoding: gzip\n\n",
                               deflate_bytes(fdata, true))},
      {"float-zlib", text_then("NRRD0004\ntype: float\ndimension: 3\nsizes: 2 3 4\nendian: little\nencoding: gz\n\n",
                               deflate_bytes(fdata, false))},
      {"detached-skip", text_then("NRRD0004\ntype: uint32\ndimension: 3\nsizes: 2 2 2\nendian: little\n"
                                  "encoding: raw\ndata file: d.raw\nbyte skip: -1\n\n", f32)},
      {"line-skip", text_then("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 3 2\nencoding: raw\n"
                              "line skip: 2\n\nfirst\nsecond\n", u8)},
      {"double-crlf", text_then("NRRD0004\r\ntype: double\r\ndimension: 3\r\nsizes: 1 1 3\r\nendian: little\r\n"
                                "encoding: raw\r\nbyte skip: 0\r\n\r\n", ramp(24, 4))},
  };
  for (const auto& [name, bytes] : files) write_file(dir / (name + ".nrrd"), bytes);
  std::printf("nrrd: %zu seeds\n", files.size());
}

template <class T>
void put(Bytes& h, std::size_t at, T v, bool big) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof b);
  if (big)
    for (std::size_t i = 0; i < sizeof b / 2; ++i) std::swap(b[i], b[sizeof b - 1 - i]);
  std::memcpy(h.data() + at, b, sizeof b);
}

// A single-file NIfTI-1 volume: the 348-byte header, a 4-byte empty extension, the voxels.
Bytes nifti_file(std::int16_t nx, std::int16_t ny, std::int16_t nz, std::int16_t datatype, std::int16_t bitpix,
                 bool big, float slope, const Bytes& voxels) {
  Bytes h(352);
  put<std::int32_t>(h, 0, 348, big);
  put<std::int16_t>(h, 40, 3, big);
  put<std::int16_t>(h, 42, nx, big);
  put<std::int16_t>(h, 44, ny, big);
  put<std::int16_t>(h, 46, nz, big);
  for (std::size_t i = 4; i <= 7; ++i) put<std::int16_t>(h, 40 + 2 * i, 1, big);
  put<std::int16_t>(h, 70, datatype, big);
  put<std::int16_t>(h, 72, bitpix, big);
  for (std::size_t i = 1; i <= 3; ++i) put<float>(h, 76 + 4 * i, 0.5f * static_cast<float>(i), big);
  put<float>(h, 108, 352.0f, big);
  put<float>(h, 112, slope, big);
  put<float>(h, 116, slope == 0.0f ? 0.0f : 10.0f, big);
  std::memcpy(h.data() + 344, "n+1\0", 4);
  h.insert(h.end(), voxels.begin(), voxels.end());
  return h;
}

void nifti_seeds(const fs::path& dir) {
  const std::vector<std::pair<std::string, Bytes>> files = {
      {"uint8", nifti_file(4, 3, 2, 2, 8, false, 0.0f, ramp(24, 5))},
      {"int16-big", nifti_file(3, 3, 3, 4, 16, true, 0.0f, ramp(54, 6))},
      {"float32-scaled", nifti_file(2, 2, 2, 16, 32, false, 2.0f, ramp(32, 7))},
      {"float64", nifti_file(2, 1, 2, 64, 64, false, 0.0f, ramp(32, 8))},
      {"uint16", nifti_file(2, 2, 1, 512, 16, false, 1.0f, ramp(8, 9))},
  };
  for (const auto& [name, bytes] : files) {
    write_file(dir / (name + ".nii"), bytes);
    write_file(dir / (name + ".nii.gz"), deflate_bytes(bytes, true));
  }
  std::printf("nifti: %zu seeds\n", files.size() * 2);
}

// Every encoding of the .vti writer on a small grid, each file holding an Int16 array "v" and a
// Float32 one, "w".
void vti_seeds(const fs::path& dir) {
  using sortlast::test::VtiEncoding;
  const Bytes i16 = ramp(4 * 3 * 2 * 2, 10), f32 = ramp(4 * 3 * 2 * 4, 11);
  const std::vector<unsigned char> a(reinterpret_cast<const unsigned char*>(i16.data()),
                                     reinterpret_cast<const unsigned char*>(i16.data()) + i16.size());
  std::vector<unsigned char> b(reinterpret_cast<const unsigned char*>(f32.data()),
                               reinterpret_cast<const unsigned char*>(f32.data()) + f32.size());
  for (std::size_t i = 3; i < b.size(); i += 4) b[i] &= 0x3f;  // finite floats
  std::string text;
  for (int i = 0; i < 24; ++i) text += std::to_string(i * 7 - 40) + " ";
  int written = 0;
  const std::vector<VtiEncoding> encodings = {
      {"ascii", false, "", false, false, 32768},       {"binary", false, "", false, false, 32768},
      {"binary", false, "zlib", true, true, 16},       {"binary", false, "lz4", false, false, 20},
      {"appended", false, "", true, false, 32768},     {"appended", false, "zlib", false, false, 10},
      {"appended", true, "", false, true, 32768},      {"appended", true, "lz4", true, false, 30},
  };
  for (const VtiEncoding& e : encodings) {
    const auto file = sortlast::test::vti_file({{"v", "Int16", a, text}, {"w", "Float32", b, text}}, e, {0, 3, 0, 2, 1, 2}, "w",
                                               "0.5 0 -1", "1 2 0.5");
    write_file(dir / ("seed-" + std::to_string(written++) + ".vti"), file.data(), file.size());
  }
  std::printf("vti: %d seeds\n", written);
}

void metaimage_seeds(const fs::path& dir) {
  const Bytes u8 = ramp(4 * 3 * 2, 12), i16 = ramp(3 * 3 * 3 * 2, 13), f32 = ramp(2 * 2 * 2 * 4, 14);
  const std::string head = "ObjectType = Image\nNDims = 3\nBinaryData = True\n";
  const std::vector<std::pair<std::string, Bytes>> files = {
      {"uchar", text_then(head + "DimSize = 4 3 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n", u8)},
      {"short-msb", text_then(head + "ElementByteOrderMSB = True\nOffset = 1 2 3\nElementSpacing = 0.5 1 2\n"
                                     "DimSize = 3 3 3\nElementType = MET_SHORT\nElementDataFile = LOCAL\n", i16)},
      {"float-zlib", text_then(head + "CompressedData = True\nDimSize = 2 2 2\nElementType = MET_FLOAT\n"
                                      "ElementDataFile = LOCAL\n", deflate_bytes(f32, false))},
      {"detached", text_then(head + "DimSize = 2 2 2\nHeaderSize = -1\nElementType = MET_UINT\n"
                                    "ElementDataFile = d.raw\n", f32)},
  };
  for (const auto& [name, bytes] : files) write_file(dir / (name + ".mha"), bytes);
  std::printf("metaimage: %zu seeds\n", files.size());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTDIR\n", argv[0]);
    return 2;
  }
  try {
    const fs::path out = argv[1];
    for (const char* target : {"wire", "npy", "nrrd", "nifti", "vti", "metaimage"}) fs::create_directories(out / target);
    wire_seeds(out / "wire");
    npy_seeds(out / "npy");
    nrrd_seeds(out / "nrrd");
    nifti_seeds(out / "nifti");
    vti_seeds(out / "vti");
    metaimage_seeds(out / "metaimage");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sortlast_fuzz_seeds: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
