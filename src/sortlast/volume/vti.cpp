// VTK XML image data (.vti), as vtkXMLImageDataWriter and ParaView write it: one Piece whose
// Extent is the WholeExtent, Origin and Spacing (a Direction only if it is the identity), and one
// point-data DataArray of one component. Its data may be
// - format="appended": after the '_' of the AppendedData element, encoding "raw" or "base64",
//   at the array's `offset` (bytes, or base64 characters, from the '_');
// - format="binary": inline base64;
// - format="ascii": inline numbers (read as a stream by one rank).
// Binary data starts with a header of `header_type` (UInt32 or UInt64) words in `byte_order`:
// without a compressor, one word giving the data's bytes; with vtkZLibDataCompressor or
// vtkLZ4DataCompressor, [number of blocks, block size, last block size (0: a full one), the
// compressed size of each block], and then the blocks, each compressed alone. In base64, an
// uncompressed header and its data are one base64 stream, a compressed header is a stream of its
// own with the blocks a second one (vtkXMLWriter::WriteBinaryData).
//
// The XML goes to pugixml. Appended raw data is not XML, so only the text before it is parsed:
// up to the AppendedData start tag, closed by hand, as VTK's own parser stops there. Inline data
// is part of the XML, so a file with inline arrays is parsed whole (mapped, not copied).
#include <fcntl.h>
#include <lz4.h>
#include <sys/mman.h>
#include <unistd.h>
#include <zlib.h>

#include <pugixml.hpp>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "sortlast/volume/file_bytes.hpp"
#include "sortlast/volume/readers.hpp"
#include "sortlast/volume/voxel_layout.hpp"

namespace sortlast {

namespace {

using detail::ReadOnlyFile;

// The whole file mapped privately and writable (pugixml parses in place; the pages it writes are
// copies, the file is never changed), unmapped when the object goes.
class MappedFile {
 public:
  MappedFile(const std::filesystem::path& path, const std::string& what) {
    const std::int64_t size = detail::file_size_checked(path);
    if (size == 0) throw std::runtime_error(what + ": empty file, not a VTK XML file");
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw std::runtime_error(what + ": cannot open for reading: " + std::strerror(errno));
    void* p = ::mmap(nullptr, static_cast<std::size_t>(size), PROT_READ | PROT_WRITE, MAP_PRIVATE, fd, 0);
    ::close(fd);
    if (p == MAP_FAILED) throw std::runtime_error(what + ": cannot map the file: " + std::strerror(errno));
    data_ = static_cast<char*>(p);
    size_ = static_cast<std::size_t>(size);
  }
  ~MappedFile() { ::munmap(data_, size_); }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  char* data() const { return data_; }
  std::size_t size() const { return size_; }

 private:
  char* data_ = nullptr;
  std::size_t size_ = 0;
};

// The parsed XML and where its appended data starts. Offsets of parsed text are offsets in the
// file: the parsed buffer's first bytes are the file's.
struct VtiXml {
  pugi::xml_document doc;
  std::string prefix;                 // the text before the appended data, closed (when there is some)
  const char* buffer = nullptr;       // what pugixml parsed in place
  std::int64_t appended_start = -1;   // the file offset just after AppendedData's '_'
  std::string appended_encoding;      // "raw" or "base64"

  // The file offset of `text`, a pointer into the parsed buffer.
  std::int64_t offset_of(const char* text) const { return text - buffer; }
};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

// Parses `buffer` of `size` bytes in place; throws naming `what` on bad XML.
void parse_in_place(VtiXml& xml, char* buffer, std::size_t size, const std::string& what) {
  xml.buffer = buffer;
  const pugi::xml_parse_result result = xml.doc.load_buffer_inplace(buffer, size, pugi::parse_default, pugi::encoding_utf8);
  if (!result)
    throw std::runtime_error(what + ": bad XML at byte " + std::to_string(result.offset) + ": " + result.description());
}

// Parses the file's XML: all of it, or the text before the appended data.
void parse_vti_xml(VtiXml& xml, MappedFile& file, const std::string& what) {
  const std::string_view text(file.data(), file.size());
  const std::size_t tag = text.find("<AppendedData");
  if (tag == std::string_view::npos) {
    parse_in_place(xml, file.data(), file.size(), what);
    return;
  }
  const std::size_t close = text.find('>', tag);
  if (close == std::string_view::npos) throw std::runtime_error(what + ": truncated: the AppendedData tag does not end");
  const bool self_closed = text[close - 1] == '/';
  xml.prefix.assign(text.substr(0, close + 1));
  xml.prefix += self_closed ? "</VTKFile>" : "</AppendedData></VTKFile>";
  parse_in_place(xml, xml.prefix.data(), xml.prefix.size(), what);
  if (self_closed) return;
  std::size_t at = close + 1;
  while (at < text.size() && is_space(text[at])) ++at;
  if (at < text.size() && text[at] == '_') ++at;  // VTK takes data without the '_' too
  xml.appended_start = static_cast<std::int64_t>(at);
  const pugi::xml_node appended = xml.doc.child("VTKFile").child("AppendedData");
  xml.appended_encoding = appended.attribute("encoding").as_string("base64");
  if (xml.appended_encoding != "raw" && xml.appended_encoding != "base64")
    throw std::runtime_error(what + ": AppendedData encoding \"" + xml.appended_encoding +
                             "\" is not supported (raw and base64 are)");
}

// The numbers of attribute `name` of `node`: exactly `count` of them, else `fallback` when the
// attribute is absent and `fallback` is not empty; throws naming `what` otherwise.
template <class T>
std::vector<T> numbers(const pugi::xml_node& node, const char* name, std::size_t count, const std::string& what,
                       std::vector<T> fallback = {}) {
  const pugi::xml_attribute a = node.attribute(name);
  if (!a) {
    if (fallback.empty())
      throw std::runtime_error(what + ": " + node.name() + " lacks the " + name + " attribute");
    return fallback;
  }
  std::vector<T> out;
  std::string_view s = a.value();
  while (true) {
    while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
    if (s.empty()) break;
    std::size_t n = 0;
    while (n < s.size() && !is_space(s[n])) ++n;
    T v{};
    const auto [p, ec] = std::from_chars(s.data(), s.data() + n, v);
    if (ec != std::errc{} || p != s.data() + n || out.size() == count)
      throw std::runtime_error(what + ": bad " + name + " \"" + std::string(a.value()).substr(0, 80) + "\" (" +
                               std::to_string(count) + " numbers expected)");
    out.push_back(v);
    s.remove_prefix(n);
  }
  if (out.size() != count)
    throw std::runtime_error(what + ": bad " + name + " \"" + std::string(a.value()).substr(0, 80) + "\" (" +
                             std::to_string(count) + " numbers expected)");
  return out;
}

// The voxel type of a DataArray `type` attribute; throws naming `what` and the array.
VoxelType vtk_type(std::string_view type, const std::string& what, const std::string& array) {
  static constexpr std::pair<std::string_view, VoxelType> kTypes[] = {
      {"Int8", VoxelType::int8},     {"UInt8", VoxelType::uint8},   {"Int16", VoxelType::int16},
      {"UInt16", VoxelType::uint16}, {"Int32", VoxelType::int32},   {"UInt32", VoxelType::uint32},
      {"Float32", VoxelType::float32}, {"Float64", VoxelType::float64}};
  for (const auto& [name, t] : kTypes)
    if (name == type) return t;
  throw std::runtime_error(what + ": array \"" + array + "\" has type \"" + std::string(type) +
                           "\", which is not supported (Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 are)");
}

// The point-data array `name` (empty: the active Scalars, else the first); throws naming `what`
// and the arrays there are.
pugi::xml_node choose_array(const pugi::xml_node& piece, const std::string& name, const std::string& what) {
  const pugi::xml_node point_data = piece.child("PointData");
  std::string names;
  for (const pugi::xml_node a : point_data.children("DataArray"))
    names += std::string(names.empty() ? "" : ", ") + "\"" + a.attribute("Name").as_string() + "\"";
  const std::string wanted = name.empty() ? point_data.attribute("Scalars").as_string() : name;
  if (wanted.empty()) {
    if (const pugi::xml_node first = point_data.child("DataArray")) return first;
    const bool cells = !piece.child("CellData").child("DataArray").empty();
    throw std::runtime_error(what + ": no point data arrays" +
                             (cells ? std::string(" (cell data is not supported)") : std::string()));
  }
  for (const pugi::xml_node a : point_data.children("DataArray"))
    if (wanted == a.attribute("Name").as_string()) return a;
  throw std::runtime_error(what + ": no point data array \"" + wanted + "\" (" +
                           (names.empty() ? std::string("there are none") : "arrays: " + names) + ")");
}

// ---- reading the bytes of an array's stream: raw bytes, or base64 characters ----

// Where a stream of bytes is kept: raw at `offset` of the file, or base64-encoded from `offset`.
struct Stretch {
  std::int64_t offset = 0;
  bool base64 = false;
};

// The 6-bit value of a base64 character, -1 for '=', -2 for anything else.
int base64_value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  if (c == '=') return -1;
  return -2;
}

// The base64 characters needed for the first `bytes` bytes of a stream.
std::int64_t base64_chars(std::int64_t bytes) { return (bytes + 2) / 3 * 4; }

// Fills `out` with the bytes [first, first + out.size()) of the stream at `stretch` of `file`:
// a positioned read, or the decoding of just the base64 characters that hold them (4 for each 3).
// Throws naming `what` when the file ends first or a character is not base64.
void read_stretch(const ReadOnlyFile& file, const Stretch& stretch, std::int64_t first, std::span<std::byte> out,
                  const std::string& what) {
  if (out.empty()) return;
  const auto n = static_cast<std::int64_t>(out.size());
  if (!stretch.base64) {
    if (file.read_at(out, stretch.offset + first) != n)
      throw std::runtime_error(what + ": truncated: the file ends inside the data");
    return;
  }
  const std::int64_t group = first / 3, groups = (first + n + 2) / 3 - group;
  std::vector<char> text(static_cast<std::size_t>(groups * 4));
  const std::int64_t at = stretch.offset + group * 4;
  if (file.read_at(std::as_writable_bytes(std::span(text)), at) != static_cast<std::int64_t>(text.size()))
    throw std::runtime_error(what + ": truncated: the file ends inside the base64 data");
  std::vector<std::byte> bytes;
  bytes.reserve(static_cast<std::size_t>(groups * 3));
  for (std::int64_t g = 0; g < groups; ++g) {
    int v[4];
    for (int i = 0; i < 4; ++i) {
      const char c = text[static_cast<std::size_t>(g * 4 + i)];
      v[i] = base64_value(c);
      if (v[i] == -2 || (v[i] == -1 && i < 2))
        throw std::runtime_error(what + ": bad base64 character 0x" +
                                 std::string(1, "0123456789abcdef"[(static_cast<unsigned char>(c) >> 4) & 15]) +
                                 std::string(1, "0123456789abcdef"[static_cast<unsigned char>(c) & 15]) + " at byte " +
                                 std::to_string(at + g * 4 + i));
    }
    const unsigned word = static_cast<unsigned>(v[0]) << 18 | static_cast<unsigned>(v[1]) << 12 |
                          static_cast<unsigned>(std::max(v[2], 0)) << 6 | static_cast<unsigned>(std::max(v[3], 0));
    bytes.push_back(static_cast<std::byte>(word >> 16));
    if (v[2] < 0) break;  // "xx==": one byte, the end of the stream
    bytes.push_back(static_cast<std::byte>(word >> 8));
    if (v[3] < 0) break;
    bytes.push_back(static_cast<std::byte>(word));
  }
  const std::int64_t skip = first - group * 3;
  if (static_cast<std::int64_t>(bytes.size()) < skip + n)
    throw std::runtime_error(what + ": truncated base64 data (padding before the data's end)");
  std::memcpy(out.data(), bytes.data() + skip, out.size());
}

// The unsigned header word `i` (of `word_bytes` bytes, in `endian`) of `bytes`.
std::uint64_t header_word(std::span<const std::byte> bytes, std::size_t i, std::size_t word_bytes, Endian endian) {
  std::uint64_t v = 0;
  for (std::size_t b = 0; b < word_bytes; ++b) {
    const std::size_t at = i * word_bytes + (endian == Endian::big ? b : word_bytes - 1 - b);
    v = v << 8 | std::to_integer<std::uint64_t>(bytes[at]);
  }
  return v;
}

// ---- the encodings ----

// An uncompressed array in base64: its data bytes follow the header in one base64 stream.
class Base64Data final : public EncodedVoxelData {
 public:
  Base64Data(std::filesystem::path path, std::string what, Stretch stretch, std::int64_t skip)
      : path_(std::move(path)), what_(std::move(what)), stretch_(stretch), skip_(skip) {}

  std::unique_ptr<DataRangeReader> open() const override { return std::make_unique<Reader>(*this); }
  std::string how() const override { return "base64 characters of the brick"; }

 private:
  struct Reader final : DataRangeReader {
    explicit Reader(const Base64Data& d) : data(d), file(d.path_, d.what_) {}
    void read(std::int64_t first, std::span<std::byte> out) override {
      read_stretch(file, data.stretch_, data.skip_ + first, out, data.what_);
    }
    const Base64Data& data;
    ReadOnlyFile file;
  };

  std::filesystem::path path_;
  std::string what_;
  Stretch stretch_;
  std::int64_t skip_;  // the header's bytes before the data
};

enum class Compressor { zlib, lz4 };

// The block table of a compressed array: every block's uncompressed size is block_size but the
// last one's, last_size.
struct Blocks {
  std::int64_t count = 0, block_size = 0, last_size = 0;
  std::vector<std::int64_t> starts;  // count + 1 offsets of the compressed blocks in their stream

  std::int64_t size_of(std::int64_t i) const { return i + 1 == count ? last_size : block_size; }
};

// An array compressed in blocks: a range decompresses only the blocks that hold it.
class BlockData final : public EncodedVoxelData {
 public:
  BlockData(std::filesystem::path path, std::string what, std::string array, Compressor compressor, Stretch stretch,
            Blocks blocks)
      : path_(std::move(path)), what_(std::move(what)), array_(std::move(array)), compressor_(compressor),
        stretch_(stretch), blocks_(std::move(blocks)) {}

  std::unique_ptr<DataRangeReader> open() const override { return std::make_unique<Reader>(*this); }
  std::string how() const override {
    return std::string(compressor_ == Compressor::zlib ? "zlib" : "LZ4") + " blocks of the brick" +
           (stretch_.base64 ? ", from base64" : "");
  }

 private:
  struct Reader final : DataRangeReader {
    explicit Reader(const BlockData& d) : data(d), file(d.path_, d.what_) {}

    void read(std::int64_t first, std::span<std::byte> out) override {
      const Blocks& b = data.blocks_;
      std::int64_t done = 0;
      while (done < static_cast<std::int64_t>(out.size())) {
        const std::int64_t at = first + done, i = at / b.block_size;
        if (i >= b.count) throw std::logic_error("BlockData: read past the data");
        load(i);
        const std::int64_t from = at - i * b.block_size;
        const std::int64_t n = std::min(static_cast<std::int64_t>(out.size()) - done, b.size_of(i) - from);
        std::memcpy(out.data() + done, block.data() + from, static_cast<std::size_t>(n));
        done += n;
      }
    }

    // Decompresses block i into `block`, unless it is there already.
    void load(std::int64_t i) {
      if (i == loaded) return;
      const Blocks& b = data.blocks_;
      const std::int64_t size = b.starts[static_cast<std::size_t>(i) + 1] - b.starts[static_cast<std::size_t>(i)];
      packed.resize(static_cast<std::size_t>(size));
      read_stretch(file, data.stretch_, b.starts[static_cast<std::size_t>(i)], packed, data.what_);
      block.resize(static_cast<std::size_t>(b.size_of(i)));
      bool ok = false;
      if (data.compressor_ == Compressor::zlib) {
        uLongf length = static_cast<uLongf>(block.size());
        ok = uncompress(reinterpret_cast<Bytef*>(block.data()), &length, reinterpret_cast<const Bytef*>(packed.data()),
                        static_cast<uLong>(packed.size())) == Z_OK &&
             length == block.size();
      } else {
        const int length = LZ4_decompress_safe(reinterpret_cast<const char*>(packed.data()),
                                               reinterpret_cast<char*>(block.data()), static_cast<int>(packed.size()),
                                               static_cast<int>(block.size()));
        ok = length >= 0 && static_cast<std::size_t>(length) == block.size();
      }
      if (!ok)
        throw std::runtime_error(data.what_ + ": corrupt " + (data.compressor_ == Compressor::zlib ? "zlib" : "LZ4") +
                                 " block " + std::to_string(i) + " of " + std::to_string(b.count) + " in array \"" +
                                 data.array_ + "\"");
      loaded = i;
    }

    const BlockData& data;
    ReadOnlyFile file;
    std::vector<std::byte> packed, block;
    std::int64_t loaded = -1;
  };

  std::filesystem::path path_;
  std::string what_, array_;
  Compressor compressor_;
  Stretch stretch_;
  Blocks blocks_;
};

// An inline ASCII array: numbers separated by white space, read in order from `offset`.
class AsciiData final : public EncodedVoxelData {
 public:
  AsciiData(std::filesystem::path path, std::string what, std::string array, std::int64_t offset, VoxelType type)
      : path_(std::move(path)), what_(std::move(what)), array_(std::move(array)), offset_(offset), type_(type) {}

  std::unique_ptr<DataRangeReader> open() const override { return std::make_unique<Reader>(*this); }
  std::string how() const override { return "ASCII parsed on rank 0, sent in slabs"; }
  bool streamed() const override { return true; }

 private:
  struct Reader final : DataRangeReader {
    explicit Reader(const AsciiData& d) : data(d), file(d.path_, d.what_), at(d.offset_) {}

    void read(std::int64_t first, std::span<std::byte> out) override {
      const auto vb = static_cast<std::int64_t>(voxel_bytes(data.type_));
      if (first != values * vb) throw std::logic_error("AsciiData: ranges out of order");
      for (std::size_t i = 0; i < out.size(); i += static_cast<std::size_t>(vb)) {
        const std::string token = next_token();
        if (token.empty())
          throw std::runtime_error(data.what_ + ": truncated: array \"" + data.array_ + "\" has " +
                                   std::to_string(values) + " ASCII values where more are needed");
        store(token, out.data() + i);
        ++values;
      }
    }

    void finish() override {
      if (!next_token().empty())
        throw std::runtime_error(data.what_ + ": array \"" + data.array_ + "\" has more ASCII values than the " +
                                 std::to_string(values) + " the dimensions need");
    }

    // The next character, or -1 at the end of the file.
    int next_char() {
      if (used == buffer.size()) {
        buffer.resize(65536);
        const std::int64_t got = file.read_at(std::as_writable_bytes(std::span(buffer)), at);
        buffer.resize(static_cast<std::size_t>(got));
        at += got;
        used = 0;
        if (got == 0) return -1;
      }
      return static_cast<unsigned char>(buffer[used++]);
    }

    // The next number's text; empty at the end of the array's text ('<' or the end of the file).
    std::string next_token() {
      int c = next_char();
      while (c >= 0 && is_space(static_cast<char>(c))) c = next_char();
      std::string token;
      while (c >= 0 && c != '<' && !is_space(static_cast<char>(c))) {
        if (token.size() > 64) throw std::runtime_error(data.what_ + ": bad ASCII value in array \"" + data.array_ + "\"");
        token.push_back(static_cast<char>(c));
        c = next_char();
      }
      if (c == '<') used = used > 0 ? used - 1 : 0;  // leave the end mark for the next call
      return token;
    }

    // Parses `token` as a value of the array's type and writes its little-endian bytes at `out`.
    void store(const std::string& token, std::byte* out) const {
      const char* end = token.data() + token.size();
      std::uint64_t bits = 0;
      bool ok = false;
      if (data.type_ == VoxelType::float32 || data.type_ == VoxelType::float64) {
        double v = 0;
        const auto [p, ec] = std::from_chars(token.data(), end, v);
        ok = ec == std::errc{} && p == end;
        bits = data.type_ == VoxelType::float64 ? std::bit_cast<std::uint64_t>(v)
                                                 : std::bit_cast<std::uint32_t>(static_cast<float>(v));
      } else {
        std::int64_t v = 0;
        const auto [p, ec] = std::from_chars(token.data(), end, v);
        ok = ec == std::errc{} && p == end && in_range(v);
        bits = static_cast<std::uint64_t>(v);
      }
      if (!ok)
        throw std::runtime_error(data.what_ + ": bad ASCII value \"" + token + "\" for type " +
                                 std::string(voxel_type_name(data.type_)) + " in array \"" + data.array_ + "\"");
      for (std::size_t b = 0; b < voxel_bytes(data.type_); ++b) out[b] = static_cast<std::byte>(bits >> (8 * b));
    }

    bool in_range(std::int64_t v) const {
      switch (data.type_) {
        case VoxelType::int8: return v >= -128 && v <= 127;
        case VoxelType::uint8: return v >= 0 && v <= 255;
        case VoxelType::int16: return v >= -32768 && v <= 32767;
        case VoxelType::uint16: return v >= 0 && v <= 65535;
        case VoxelType::int32: return v >= std::numeric_limits<std::int32_t>::min() && v <= std::numeric_limits<std::int32_t>::max();
        case VoxelType::uint32: return v >= 0 && v <= std::numeric_limits<std::uint32_t>::max();
        default: return false;
      }
    }

    const AsciiData& data;
    ReadOnlyFile file;
    std::int64_t at;  // the file offset of the next bytes to buffer
    std::vector<char> buffer;
    std::size_t used = 0;
    std::int64_t values = 0;
  };

  std::filesystem::path path_;
  std::string what_, array_;
  std::int64_t offset_;
  VoxelType type_;
};

// ---- the layout ----

// What the header attributes of one array say: its name, and how its binary data is kept.
struct ArrayPlace {
  std::string name;
  std::size_t word_bytes = 4;           // header_type: 4 (UInt32) or 8 (UInt64)
  std::optional<Compressor> compressor;
  Stretch stretch;                      // where the array's stream (header first) starts
  std::int64_t file_size = 0;
};

// The compressed array's block table, read from the header at `place`; checks it against the
// `need` data bytes and the file's size. Returns the blocks, with `data` set to where they start.
Blocks read_blocks(const ReadOnlyFile& file, const ArrayPlace& place, Endian endian, std::int64_t need,
                   Stretch& data, const std::string& what) {
  const auto wb = static_cast<std::int64_t>(place.word_bytes);
  const auto encoded_size = [&](std::int64_t bytes) { return place.stretch.base64 ? base64_chars(bytes) : bytes; };
  const std::int64_t room = place.file_size - place.stretch.offset;
  if (encoded_size(3 * wb) > room) throw std::runtime_error(what + ": truncated: the file ends inside the compression header");
  std::vector<std::byte> head(static_cast<std::size_t>(3 * wb));
  read_stretch(file, place.stretch, 0, head, what);
  const std::uint64_t count = header_word(head, 0, place.word_bytes, endian);
  const std::uint64_t block_size = header_word(head, 1, place.word_bytes, endian);
  const std::uint64_t last = header_word(head, 2, place.word_bytes, endian);
  const std::string mismatch = what + ": array \"" + place.name + "\" has a compression header of " +
                               std::to_string(count) + " blocks of " + std::to_string(block_size) +
                               " bytes (the last " + std::to_string(last) + ") where the dimensions need " +
                               std::to_string(need) + " bytes";
  const auto n = static_cast<std::uint64_t>(need);
  if (count == 0 || block_size == 0 || count > n || last > block_size || (count > 1 && count - 1 > n / block_size))
    throw std::runtime_error(mismatch);
  Blocks b;
  b.count = static_cast<std::int64_t>(count);
  b.block_size = static_cast<std::int64_t>(block_size);
  b.last_size = last == 0 ? b.block_size : static_cast<std::int64_t>(last);
  if ((b.count - 1) * b.block_size + b.last_size != need) throw std::runtime_error(mismatch);
  const std::int64_t header_bytes = (3 + b.count) * wb;
  if (encoded_size(header_bytes) > room) throw std::runtime_error(what + ": truncated: the file ends inside the compression header");
  std::vector<std::byte> sizes(static_cast<std::size_t>(b.count * wb));
  read_stretch(file, place.stretch, 3 * wb, sizes, what);
  data = {place.stretch.offset + encoded_size(header_bytes), place.stretch.base64};
  b.starts.resize(static_cast<std::size_t>(b.count) + 1);
  for (std::int64_t i = 0; i < b.count; ++i) {
    const std::uint64_t size = header_word(sizes, static_cast<std::size_t>(i), place.word_bytes, endian);
    const auto raw = static_cast<std::uint64_t>(b.size_of(i));
    const std::uint64_t bound = *place.compressor == Compressor::zlib
                                    ? compressBound(static_cast<uLong>(raw))
                                    : static_cast<std::uint64_t>(LZ4_compressBound(static_cast<int>(std::min<std::uint64_t>(raw, LZ4_MAX_INPUT_SIZE))));
    if (size == 0 || size > bound || (*place.compressor == Compressor::lz4 && raw > LZ4_MAX_INPUT_SIZE))
      throw std::runtime_error(what + ": corrupt compression header: block " + std::to_string(i) + " of array \"" +
                               place.name + "\" claims " + std::to_string(size) + " compressed bytes");
    b.starts[static_cast<std::size_t>(i) + 1] = b.starts[static_cast<std::size_t>(i)] + static_cast<std::int64_t>(size);
  }
  if (data.offset + encoded_size(b.starts.back()) > place.file_size)
    throw std::runtime_error(what + ": truncated: array \"" + place.name + "\" needs " +
                             std::to_string(b.starts.back()) + " compressed bytes that the file does not hold");
  return b;
}

// Fills in how `layout` reads the binary array at `place` (raw, base64, compressed or not);
// returns the file offset where the array's stream ends.
std::int64_t place_binary_array(VoxelLayout& layout, const ArrayPlace& place, const std::string& what) {
  const std::int64_t need = layout.data_bytes();
  const ReadOnlyFile file(layout.data_path, what);
  if (place.compressor) {
    Stretch data;
    Blocks blocks = read_blocks(file, place, layout.endian, need, data, what);
    const std::int64_t end = data.offset + (data.base64 ? base64_chars(blocks.starts.back()) : blocks.starts.back());
    layout.encoded = std::make_shared<BlockData>(layout.data_path, what, place.name, *place.compressor, data, std::move(blocks));
    return end;
  }
  const auto wb = static_cast<std::int64_t>(place.word_bytes);
  const std::int64_t stream_end = place.stretch.offset + (place.stretch.base64 ? base64_chars(wb + need) : wb + need);
  if (place.stretch.offset + (place.stretch.base64 ? base64_chars(wb) : wb) > place.file_size)
    throw std::runtime_error(what + ": truncated: the file ends before array \"" + place.name + "\"");
  std::vector<std::byte> head(static_cast<std::size_t>(wb));
  read_stretch(file, place.stretch, 0, head, what);
  const std::uint64_t bytes = header_word(head, 0, place.word_bytes, layout.endian);
  if (bytes != static_cast<std::uint64_t>(need))
    throw std::runtime_error(what + ": array \"" + place.name + "\" holds " + std::to_string(bytes) +
                             " bytes where " + dims_string(layout.dims) + " " + std::string(voxel_type_name(layout.type)) +
                             " needs " + std::to_string(need));
  if (stream_end > place.file_size)
    throw std::runtime_error(what + ": truncated: array \"" + place.name + "\" needs " + std::to_string(need) +
                             " bytes that the file does not hold");
  if (place.stretch.base64) layout.encoded = std::make_shared<Base64Data>(layout.data_path, what, place.stretch, wb);
  else layout.data_offset = place.stretch.offset + wb;  // plain voxels: positioned reads
  return stream_end;
}

// The file offset where an inline array's text starts (past leading white space), and its length
// up to the end of the element's text; throws when it has none.
std::pair<std::int64_t, std::int64_t> inline_text(const VtiXml& xml, const pugi::xml_node& array, const std::string& what,
                                                  const std::string& name) {
  const pugi::xml_node text = array.first_child();
  if (text.type() != pugi::node_pcdata) throw std::runtime_error(what + ": array \"" + name + "\" has no data");
  const char* s = text.value();
  std::size_t length = std::strlen(s), start = 0;
  while (start < length && is_space(s[start])) ++start;
  while (length > start && is_space(s[length - 1])) --length;
  return {xml.offset_of(s) + static_cast<std::int64_t>(start), static_cast<std::int64_t>(length - start)};
}

// The checks and facts of the VTKFile and ImageData elements: dims, spacing, origin.
void read_image_geometry(VoxelLayout& layout, const pugi::xml_node& image, const pugi::xml_node& piece,
                         const std::string& what) {
  const auto whole = numbers<std::int64_t>(image, "WholeExtent", 6, what);
  const auto extent = numbers<std::int64_t>(piece, "Extent", 6, what, whole);
  if (extent != whole)
    throw std::runtime_error(what + ": the Piece's Extent differs from the WholeExtent (only whole images are supported)");
  const auto spacing = numbers<double>(image, "Spacing", 3, what, {1, 1, 1});
  const auto origin = numbers<double>(image, "Origin", 3, what, {0, 0, 0});
  const auto direction = numbers<double>(image, "Direction", 9, what, {1, 0, 0, 0, 1, 0, 0, 0, 1});
  for (int i = 0; i < 9; ++i)
    if (direction[static_cast<std::size_t>(i)] != (i % 4 == 0 ? 1.0 : 0.0))
      throw std::runtime_error(what + ": Direction is not the identity (rotated image data is not supported)");
  for (int a = 0; a < 3; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    if (whole[2 * ua + 1] < whole[2 * ua] || whole[2 * ua + 1] - whole[2 * ua] >= kMaxSide)
      throw std::runtime_error(what + ": bad WholeExtent (an axis from " + std::to_string(whole[2 * ua]) + " to " +
                               std::to_string(whole[2 * ua + 1]) + ")");
    layout.dims[ua] = whole[2 * ua + 1] - whole[2 * ua] + 1;
    layout.spacing[ua] = spacing[ua];
    layout.origin[ua] = origin[ua] + static_cast<double>(whole[2 * ua]) * spacing[ua];
  }
  validate_geometry(layout.dims, layout.spacing, what);
}

}  // namespace

VoxelLayout vti_layout(const std::filesystem::path& path, const std::string& array_name) {
  const std::string what = path.string();
  MappedFile file(path, what);
  VtiXml xml;
  parse_vti_xml(xml, file, what);

  const pugi::xml_node root = xml.doc.child("VTKFile");
  if (!root) throw std::runtime_error(what + ": not a VTK XML file (no VTKFile element)");
  const std::string type = root.attribute("type").as_string();
  if (type != "ImageData") throw std::runtime_error(what + ": a VTK XML \"" + type + "\" file, not ImageData");
  const pugi::xml_node image = root.child("ImageData");
  if (!image) throw std::runtime_error(what + ": no ImageData element");
  const auto pieces = std::distance(image.children("Piece").begin(), image.children("Piece").end());
  if (pieces != 1)
    throw std::runtime_error(what + ": " + std::to_string(pieces) + " pieces (only one is supported)");
  const pugi::xml_node piece = image.child("Piece");

  VoxelLayout layout;
  layout.data_path = path;
  layout.what = what;
  read_image_geometry(layout, image, piece, what);

  ArrayPlace place;
  const std::string byte_order = root.attribute("byte_order").as_string("LittleEndian");
  if (byte_order == "BigEndian") layout.endian = Endian::big;
  else if (byte_order != "LittleEndian") throw std::runtime_error(what + ": bad byte_order \"" + byte_order + "\"");
  const std::string header_type = root.attribute("header_type").as_string("UInt32");
  if (header_type == "UInt64") place.word_bytes = 8;
  else if (header_type != "UInt32") throw std::runtime_error(what + ": bad header_type \"" + header_type + "\"");
  const std::string compressor = root.attribute("compressor").as_string();
  if (compressor == "vtkZLibDataCompressor") place.compressor = Compressor::zlib;
  else if (compressor == "vtkLZ4DataCompressor") place.compressor = Compressor::lz4;
  else if (!compressor.empty())
    throw std::runtime_error(what + ": compressor \"" + compressor +
                             "\" is not supported (none, vtkZLibDataCompressor and vtkLZ4DataCompressor are)");

  const pugi::xml_node array = choose_array(piece, array_name, what);
  place.name = array.attribute("Name").as_string();
  layout.type = vtk_type(array.attribute("type").as_string(), what, place.name);
  if (const int components = array.attribute("NumberOfComponents").as_int(1); components != 1)
    throw std::runtime_error(what + ": array \"" + place.name + "\" has " + std::to_string(components) +
                             " components (only 1 is supported)");
  if (const pugi::xml_attribute tuples = array.attribute("NumberOfTuples");
      tuples && tuples.as_llong(-1) != layout.voxel_count())
    throw std::runtime_error(what + ": array \"" + place.name + "\" has " + tuples.value() + " tuples where " +
                             dims_string(layout.dims) + " needs " + std::to_string(layout.voxel_count()));
  place.file_size = static_cast<std::int64_t>(file.size());

  const std::string format = array.attribute("format").as_string();
  if (format == "appended") {
    if (xml.appended_start < 0)
      throw std::runtime_error(what + ": array \"" + place.name + "\" is appended but the file has no AppendedData");
    const std::int64_t offset = array.attribute("offset").as_llong(-1);
    if (offset < 0 || offset > place.file_size - xml.appended_start)
      throw std::runtime_error(what + ": array \"" + place.name + "\" has a bad offset \"" +
                               array.attribute("offset").as_string() + "\"");
    place.stretch = {xml.appended_start + offset, xml.appended_encoding == "base64"};
    place_binary_array(layout, place, what);
  } else if (format == "binary") {
    const auto [start, length] = inline_text(xml, array, what, place.name);
    place.stretch = {start, true};
    place.file_size = start + length;  // the stream must lie inside the element's text
    if (const std::int64_t end = place_binary_array(layout, place, what); end != start + length)
      throw std::runtime_error(what + ": array \"" + place.name + "\" has " + std::to_string(length) +
                               " base64 characters where its header needs " + std::to_string(end - start));
  } else if (format == "ascii") {
    const auto [start, length] = inline_text(xml, array, what, place.name);
    (void)length;
    layout.endian = Endian::little;  // AsciiData writes little-endian voxels
    layout.encoded = std::make_shared<AsciiData>(path, what, place.name, start, layout.type);
  } else {
    throw std::runtime_error(what + ": array \"" + place.name + "\" has format \"" + format +
                             "\" (ascii, binary and appended are supported)");
  }
  return layout;
}

Volume read_vti(const std::filesystem::path& path, const std::string& array) {
  return read_layout(vti_layout(path, array), path.string());
}

}  // namespace sortlast
