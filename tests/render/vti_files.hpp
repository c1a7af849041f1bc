// Writers of small VTK XML image data (.vti) files in every encoding vtkXMLWriter uses, for the
// reader tests and the fuzz seeds: inline ASCII or base64, appended raw or base64, uncompressed
// or in zlib or LZ4 blocks, UInt32 or UInt64 headers, either byte order. The layout follows
// vtkXMLWriter::WriteBinaryData: an uncompressed header and its data form one base64 stream, a
// compressed header is a stream of its own and its blocks a second one.
#pragma once

#include <lz4.h>
#include <zlib.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace sortlast::test {

// How the file keeps its arrays.
struct VtiEncoding {
  std::string format = "appended";  // "ascii", "binary" (inline base64) or "appended"
  bool base64 = false;              // appended: encoding="base64" (else "raw")
  std::string compressor;           // "", "zlib" or "lz4"
  bool uint64_header = false;
  bool big_endian = false;
  std::int64_t block_size = 32768;  // uncompressed bytes per compressed block
};

// One point-data array: its VTK type name and its bytes, already in the file's byte order (for
// "ascii", `text` is written instead).
struct VtiArray {
  std::string name, type;
  std::vector<unsigned char> bytes;
  std::string text;
  int components = 1;
};

inline std::string base64_encode(const std::vector<unsigned char>& in) {
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < in.size(); i += 3) {
    const unsigned b0 = in[i], b1 = i + 1 < in.size() ? in[i + 1] : 0u, b2 = i + 2 < in.size() ? in[i + 2] : 0u;
    const unsigned w = b0 << 16 | b1 << 8 | b2;
    out += digits[(w >> 18) & 63];
    out += digits[(w >> 12) & 63];
    out += i + 1 < in.size() ? digits[(w >> 6) & 63] : '=';
    out += i + 2 < in.size() ? digits[w & 63] : '=';
  }
  return out;
}

// The header words in the file's word size and byte order.
inline std::vector<unsigned char> header_bytes(const std::vector<std::uint64_t>& words, const VtiEncoding& e) {
  std::vector<unsigned char> out;
  const int n = e.uint64_header ? 8 : 4;
  for (const std::uint64_t w : words)
    for (int b = 0; b < n; ++b) out.push_back(static_cast<unsigned char>(w >> (8 * (e.big_endian ? n - 1 - b : b))));
  return out;
}

// The array's binary stream as it appears in the file: raw bytes, or base64 text.
inline std::string binary_stream(const VtiArray& a, const VtiEncoding& e, bool base64) {
  const auto as_text = [](const std::vector<unsigned char>& v) { return std::string(v.begin(), v.end()); };
  if (e.compressor.empty()) {
    std::vector<unsigned char> all = header_bytes({a.bytes.size()}, e);
    all.insert(all.end(), a.bytes.begin(), a.bytes.end());
    return base64 ? base64_encode(all) : as_text(all);
  }
  const auto bs = static_cast<std::size_t>(e.block_size);
  std::vector<std::uint64_t> words{(a.bytes.size() + bs - 1) / bs, bs, a.bytes.size() % bs};
  std::vector<unsigned char> blocks;
  for (std::size_t at = 0; at < a.bytes.size(); at += bs) {
    const std::size_t n = std::min(bs, a.bytes.size() - at);
    std::vector<unsigned char> packed;
    if (e.compressor == "zlib") {
      uLongf size = compressBound(static_cast<uLong>(n));
      packed.resize(size);
      compress2(packed.data(), &size, a.bytes.data() + at, static_cast<uLong>(n), 6);
      packed.resize(size);
    } else {
      packed.resize(static_cast<std::size_t>(LZ4_compressBound(static_cast<int>(n))));
      const int size = LZ4_compress_default(reinterpret_cast<const char*>(a.bytes.data() + at),
                                            reinterpret_cast<char*>(packed.data()), static_cast<int>(n),
                                            static_cast<int>(packed.size()));
      packed.resize(static_cast<std::size_t>(size));
    }
    words.push_back(packed.size());
    blocks.insert(blocks.end(), packed.begin(), packed.end());
  }
  const std::vector<unsigned char> head = header_bytes(words, e);
  if (base64) return base64_encode(head) + base64_encode(blocks);
  return as_text(head) + as_text(blocks);
}

// A whole .vti file of `arrays` on the grid `extent` (x0 x1 y0 y1 z0 z1); `scalars` names the
// active scalars (empty: no Scalars attribute).
inline std::vector<unsigned char> vti_file(const std::vector<VtiArray>& arrays, const VtiEncoding& e,
                                           const std::array<std::int64_t, 6>& extent, const std::string& scalars,
                                           const std::string& origin = "0 0 0", const std::string& spacing = "1 1 1") {
  std::string extent_text;
  for (const std::int64_t x : extent) extent_text += (extent_text.empty() ? "" : " ") + std::to_string(x);
  std::string xml = "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"" +
                    std::string(e.big_endian ? "BigEndian" : "LittleEndian") + "\" header_type=\"" +
                    (e.uint64_header ? "UInt64" : "UInt32") + "\"";
  if (!e.compressor.empty())
    xml += std::string(" compressor=\"") + (e.compressor == "zlib" ? "vtkZLibDataCompressor" : "vtkLZ4DataCompressor") + "\"";
  xml += ">\n  <ImageData WholeExtent=\"" + extent_text + "\" Origin=\"" + origin + "\" Spacing=\"" + spacing +
         "\" Direction=\"1 0 0 0 1 0 0 0 1\">\n    <Piece Extent=\"" + extent_text + "\">\n      <PointData" +
         (scalars.empty() ? std::string() : " Scalars=\"" + scalars + "\"") + ">\n";
  std::string appended;
  for (const VtiArray& a : arrays) {
    xml += "        <DataArray type=\"" + a.type + "\" Name=\"" + a.name + "\" NumberOfComponents=\"" +
           std::to_string(a.components) + "\" format=\"" + e.format + "\"";
    if (e.format == "appended") {
      xml += " offset=\"" + std::to_string(appended.size()) + "\"/>\n";
      appended += binary_stream(a, e, e.base64);
    } else if (e.format == "binary") {
      xml += ">\n          " + binary_stream(a, e, true) + "\n        </DataArray>\n";
    } else {
      xml += ">\n          " + a.text + "\n        </DataArray>\n";
    }
  }
  xml += "      </PointData>\n      <CellData>\n      </CellData>\n    </Piece>\n  </ImageData>\n";
  if (e.format == "appended")
    xml += std::string("  <AppendedData encoding=\"") + (e.base64 ? "base64" : "raw") + "\">\n   _" + appended +
           "\n  </AppendedData>\n";
  xml += "</VTKFile>\n";
  return {xml.begin(), xml.end()};
}

}  // namespace sortlast::test
