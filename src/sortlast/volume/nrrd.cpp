// NRRD reader (attached .nrrd and detached .nhdr), after the NRRD0004/5 format description:
// a magic line, "field: value" lines, "#" comments and "key:=value" pairs, then a blank line
// before attached data.
#include <charconv>
#include <cmath>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sortlast/volume/file_bytes.hpp"
#include "sortlast/volume/readers.hpp"
#include "sortlast/volume/voxel_layout.hpp"

namespace sortlast {
namespace {

constexpr std::int64_t kMaxHeader = 1 << 20;

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> words(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

std::int64_t to_int(std::string_view s, const std::string& what, const std::string& field) {
  std::int64_t v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc{} || p != s.data() + s.size())
    throw std::runtime_error(what + ": bad integer \"" + std::string(s) + "\" in field \"" + field +
                             "\"");
  return v;
}

double to_double(std::string_view s, const std::string& what, const std::string& field) {
  if (s == "nan" || s == "NaN" || s == "NAN") return std::nan("");
  double v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc{} || p != s.data() + s.size())
    throw std::runtime_error(what + ": bad number \"" + std::string(s) + "\" in field \"" + field +
                             "\"");
  return v;
}

VoxelType nrrd_type(std::string_view t, const std::string& what) {
  static const std::map<std::string_view, VoxelType> types = {
      {"uchar", VoxelType::uint8},          {"unsigned char", VoxelType::uint8},
      {"uint8", VoxelType::uint8},          {"uint8_t", VoxelType::uint8},
      {"signed char", VoxelType::int8},     {"int8", VoxelType::int8},
      {"int8_t", VoxelType::int8},          {"short", VoxelType::int16},
      {"short int", VoxelType::int16},      {"signed short", VoxelType::int16},
      {"signed short int", VoxelType::int16}, {"int16", VoxelType::int16},
      {"int16_t", VoxelType::int16},        {"ushort", VoxelType::uint16},
      {"unsigned short", VoxelType::uint16}, {"unsigned short int", VoxelType::uint16},
      {"uint16", VoxelType::uint16},        {"uint16_t", VoxelType::uint16},
      {"int", VoxelType::int32},            {"signed int", VoxelType::int32},
      {"int32", VoxelType::int32},          {"int32_t", VoxelType::int32},
      {"uint", VoxelType::uint32},          {"unsigned int", VoxelType::uint32},
      {"uint32", VoxelType::uint32},        {"uint32_t", VoxelType::uint32},
      {"float", VoxelType::float32},        {"double", VoxelType::float64},
  };
  const auto it = types.find(t);
  if (it == types.end())
    throw std::runtime_error(what + ": unknown or unsupported NRRD voxel type \"" + std::string(t) +
                             "\"");
  return it->second;
}

// The Euclidean length of a "(a,b,c)" vector.
double vector_length(std::string_view v, const std::string& what) {
  if (v.size() < 2 || v.front() != '(' || v.back() != ')')
    throw std::runtime_error(what + ": bad space direction \"" + std::string(v) + "\"");
  v = v.substr(1, v.size() - 2);
  double sum = 0;
  int n = 0;
  while (true) {
    const std::size_t comma = v.find(',');
    const double c = to_double(trim(v.substr(0, comma)), what, "space directions");
    if (!std::isfinite(c))
      throw std::runtime_error(what + ": non-finite space direction component");
    sum += c * c;
    ++n;
    if (comma == std::string_view::npos) break;
    v.remove_prefix(comma + 1);
    if (n > 16) break;
  }
  if (n < 1 || n > 16) throw std::runtime_error(what + ": bad space direction vector");
  return std::sqrt(sum);
}

// The header's "field: value" lines by field name, and where attached data would start: just past
// the blank line that ends the header, or -1 when there is none.
struct NrrdHeader {
  std::map<std::string, std::string> fields;
  std::int64_t data_start = -1;

  // The value of field `name`, or null when the header lacks it.
  const std::string* find(const char* name) const {
    const auto it = fields.find(name);
    return it == fields.end() ? nullptr : &it->second;
  }
  // The value of field `name`; throws, naming `what`, when the header lacks it.
  const std::string& require(const char* name, const std::string& what) const {
    const std::string* v = find(name);
    if (!v) throw std::runtime_error(what + ": NRRD header lacks the \"" + std::string(name) + "\" field");
    return *v;
  }
};

// Reads the header of file `what` from `text`, its first bytes (at most kMaxHeader): checks the
// magic line, skips comments and key/value pairs, and rejects bad or repeated field lines.
NrrdHeader parse_header(std::string_view text, const std::string& what) {
  NrrdHeader header;
  std::size_t pos = 0;
  bool first = true;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos && static_cast<std::int64_t>(text.size()) == kMaxHeader)
      throw std::runtime_error(what + ": NRRD header longer than 1 MiB");
    const std::size_t stop = nl == std::string_view::npos ? text.size() : nl;
    std::string_view line = text.substr(pos, stop - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = nl == std::string_view::npos ? text.size() : nl + 1;
    if (first) {
      if (line.size() != 8 || line.substr(0, 7) != "NRRD000" || line[7] < '1' || line[7] > '5')
        throw std::runtime_error(what + ": not a NRRD file (no NRRD0001..NRRD0005 magic line)");
      first = false;
      continue;
    }
    if (line.empty()) {
      header.data_start = static_cast<std::int64_t>(pos);
      break;
    }
    if (line.front() == '#') continue;
    if (line.find(":=") != std::string_view::npos) continue;  // key/value pair: not needed
    const std::size_t colon = line.find(": ");
    if (colon == std::string_view::npos)
      throw std::runtime_error(what + ": bad NRRD header line \"" +
                               std::string(line.substr(0, 60)) + "\"");
    std::string key(trim(line.substr(0, colon)));
    const std::string value(trim(line.substr(colon + 2)));
    if (header.fields.count(key)) throw std::runtime_error(what + ": field \"" + key + "\" given twice");
    header.fields.emplace(std::move(key), value);
  }
  if (first) throw std::runtime_error(what + ": empty file, not a NRRD file");
  return header;
}

// Throws, naming `what`, unless the header's "dimension" is 3.
void check_dimension(const NrrdHeader& header, const std::string& what) {
  const std::int64_t dimension = to_int(header.require("dimension", what), what, "dimension");
  if (dimension != 3)
    throw std::runtime_error(what + ": NRRD dimension " + std::to_string(dimension) +
                             " is not supported (only 3)");
}

// The voxel counts of "sizes"; throws unless it gives 3 integers.
Dims3 nrrd_sizes(const NrrdHeader& header, const std::string& what) {
  const auto size_words = words(header.require("sizes", what));
  if (size_words.size() != 3)
    throw std::runtime_error(what + ": \"sizes\" must give 3 numbers");
  Dims3 dims{};
  for (int a = 0; a < 3; ++a) dims[a] = to_int(size_words[static_cast<std::size_t>(a)], what, "sizes");
  return dims;
}

// The voxel spacing from "spacings" (absolute values, NaN read as 1) or else from the lengths of
// "space directions" ("none" read as 1); 1 on every axis when the header gives neither.
Vec3d nrrd_spacing(const NrrdHeader& header, const std::string& what) {
  Vec3d spacing{1, 1, 1};
  if (const std::string* s = header.find("spacings")) {
    const auto w = words(*s);
    if (w.size() != 3) throw std::runtime_error(what + ": \"spacings\" must give 3 numbers");
    for (int a = 0; a < 3; ++a) {
      const double d = std::fabs(to_double(w[static_cast<std::size_t>(a)], what, "spacings"));
      spacing[a] = std::isnan(d) ? 1.0 : d;
    }
  } else if (const std::string* s2 = header.find("space directions")) {
    const auto w = words(*s2);
    if (w.size() != 3) throw std::runtime_error(what + ": \"space directions\" must give 3 vectors");
    for (int a = 0; a < 3; ++a) {
      const std::string_view v = w[static_cast<std::size_t>(a)];
      spacing[a] = v == "none" ? 1.0 : vector_length(v, what);
    }
  }
  return spacing;
}

// The "encoding", "gz" spelled "gzip"; throws unless it is raw or gzip.
std::string nrrd_encoding(const NrrdHeader& header, const std::string& what) {
  std::string encoding = header.require("encoding", what);
  if (encoding == "gz") encoding = "gzip";
  if (encoding != "raw" && encoding != "gzip")
    throw std::runtime_error(what + ": NRRD encoding \"" + encoding +
                             "\" is not supported (raw and gzip are)");
  return encoding;
}

// The byte order of "endian", little when absent; throws when it is absent for voxels of `type`
// wider than one byte, or is neither little nor big.
Endian nrrd_endian(const NrrdHeader& header, VoxelType type, const std::string& what) {
  Endian endian = Endian::little;
  if (const std::string* e = header.find("endian")) {
    if (*e == "little") endian = Endian::little;
    else if (*e == "big") endian = Endian::big;
    else throw std::runtime_error(what + ": bad endian \"" + *e + "\"");
  } else if (voxel_bytes(type) > 1) {
    throw std::runtime_error(what + ": NRRD header lacks the \"endian\" field");
  }
  return endian;
}

// What to skip before the data: "byte skip" (-1: the data is the file's last bytes, raw only) and
// "line skip", either spelling, 0 when absent.
struct NrrdSkips {
  std::int64_t bytes = 0, lines = 0;
};

// The header's skips; throws on a skip that is negative (or -1 bytes with `encoding` not raw).
NrrdSkips nrrd_skips(const NrrdHeader& header, const std::string& encoding, const std::string& what) {
  NrrdSkips skip;
  if (const std::string* s = header.find("byte skip")) skip.bytes = to_int(*s, what, "byte skip");
  if (const std::string* s = header.find("byteskip")) skip.bytes = to_int(*s, what, "byteskip");
  if (const std::string* s = header.find("line skip")) skip.lines = to_int(*s, what, "line skip");
  if (const std::string* s = header.find("lineskip")) skip.lines = to_int(*s, what, "lineskip");
  if (skip.bytes < -1 || (skip.bytes == -1 && encoding != "raw"))
    throw std::runtime_error(what + ": bad byte skip " + std::to_string(skip.bytes));
  if (skip.lines < 0) throw std::runtime_error(what + ": bad line skip " + std::to_string(skip.lines));
  return skip;
}

// Where the data is, before any skip: the detached "data file" (relative to the header `path`'s
// folder) at offset 0, or the header file itself just past its blank line.
std::pair<std::filesystem::path, std::int64_t> nrrd_data_place(const NrrdHeader& header,
                                                               const std::filesystem::path& path,
                                                               const std::string& what) {
  const std::string* data_file = header.find("data file");
  if (!data_file) data_file = header.find("datafile");
  if (data_file) {
    if (data_file->empty() || data_file->rfind("LIST", 0) == 0 || words(*data_file).size() != 1)
      throw std::runtime_error(what + ": only a single detached data file is supported, not \"" +
                               *data_file + "\"");
    std::filesystem::path p(*data_file);
    return {p.is_absolute() ? p : path.parent_path() / p, 0};
  }
  if (header.data_start < 0)
    throw std::runtime_error(what + ": NRRD header has no blank line and no data file");
  return {path, header.data_start};
}

// The offset just past `lines` newlines from `offset` in `data_path` (`data_size` bytes), read in
// bounded chunks; throws, naming `data_what`, when the file has fewer.
std::int64_t skip_lines(const std::filesystem::path& data_path, const std::string& data_what, std::int64_t data_size,
                        std::int64_t offset, std::int64_t line_skip) {
  std::int64_t lines = 0;
  while (lines < line_skip) {
    if (offset >= data_size)
      throw std::runtime_error(data_what + ": truncated: fewer lines than \"line skip\"");
    const auto chunk = detail::read_bytes(data_path, offset, std::min<std::int64_t>(65536, data_size - offset));
    std::size_t i = 0;
    for (; i < chunk.size() && lines < line_skip; ++i)
      if (chunk[i] == std::byte{'\n'}) ++lines;
    offset += static_cast<std::int64_t>(i);
  }
  return offset;
}

// The data's offset after `byte_skip` from `offset` in a file of `data_size` bytes (-1: the last
// `need` bytes); throws, naming `data_what`, when the file is too short.
std::int64_t skip_bytes(const std::string& data_what, std::int64_t data_size, std::int64_t offset,
                        std::int64_t byte_skip, std::int64_t need) {
  if (byte_skip == -1) {
    if (data_size - offset < need)
      throw std::runtime_error(data_what + ": truncated: " + std::to_string(data_size - offset) +
                               " bytes of data where " + std::to_string(need) + " are needed");
    return data_size - need;
  }
  if (byte_skip > data_size - offset)
    throw std::runtime_error(data_what + ": truncated: byte skip " + std::to_string(byte_skip) +
                             " goes past the end of the file");
  return offset + byte_skip;
}

// Throws, naming the data file, unless raw data of `layout` leaves exactly the `need` bytes its
// dimensions take from its offset to the end of its `data_size`-byte file.
void check_raw_size(const VoxelLayout& layout, std::int64_t data_size, std::int64_t need) {
  const std::int64_t available = data_size - layout.data_offset;
  if (available < need)
    throw std::runtime_error(layout.what + ": truncated: " + std::to_string(available) +
                             " bytes of data where " + dims_string(layout.dims) + " " +
                             std::string(voxel_type_name(layout.type)) + " needs " + std::to_string(need));
  if (available > need)
    throw std::runtime_error(layout.what + ": " + std::to_string(available) +
                             " bytes of data do not match sizes " + dims_string(layout.dims) + " " +
                             std::string(voxel_type_name(layout.type)) + " (" + std::to_string(need) +
                             " bytes)");
}

}  // namespace

VoxelLayout nrrd_layout(const std::filesystem::path& path) {
  const std::string what = path.string();
  const std::int64_t file_size = detail::file_size_checked(path);
  const auto head = detail::read_bytes(path, 0, std::min(file_size, kMaxHeader));
  const NrrdHeader header =
      parse_header(std::string_view(reinterpret_cast<const char*>(head.data()), head.size()), what);

  check_dimension(header, what);
  const VoxelType type = nrrd_type(header.require("type", what), what);
  const Dims3 dims = nrrd_sizes(header, what);
  const Vec3d spacing = nrrd_spacing(header, what);
  validate_geometry(dims, spacing, what);
  const std::string encoding = nrrd_encoding(header, what);
  const Endian endian = nrrd_endian(header, type, what);
  const NrrdSkips skip = nrrd_skips(header, encoding, what);

  auto [data_path, offset] = nrrd_data_place(header, path, what);
  const std::string data_what = data_path.string();
  const std::int64_t data_size = detail::file_size_checked(data_path);
  if (skip.lines > 0) offset = skip_lines(data_path, data_what, data_size, offset, skip.lines);
  const std::int64_t count = dims[0] * dims[1] * dims[2];
  const std::int64_t need = count * static_cast<std::int64_t>(voxel_bytes(type));
  offset = skip_bytes(data_what, data_size, offset, skip.bytes, need);
  VoxelLayout layout{.dims = dims, .spacing = spacing, .type = type, .endian = endian, .data_path = data_path,
                     .what = data_what, .gzip = encoding == "gzip", .data_offset = offset};
  if (encoding == "raw") check_raw_size(layout, data_size, need);
  return layout;
}

Volume read_nrrd(const std::filesystem::path& path) { return read_layout(nrrd_layout(path), path.string()); }

}  // namespace sortlast
