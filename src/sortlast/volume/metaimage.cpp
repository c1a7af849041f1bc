// MetaImage (ITK, 3D Slicer, vtkMetaImageWriter): a text header of "Key = Value" lines ending
// with ElementDataFile, then, for "ElementDataFile = LOCAL" (.mha), the data; otherwise the data
// is the named file, relative to the header's folder (.mhd beside its .raw or .zraw). Accepted:
// ObjectType Image, NDims 3, DimSize, ElementSpacing (else ElementSize), Offset (or Position,
// Origin), ElementType MET_(U)CHAR/(U)SHORT/(U)INT/FLOAT/DOUBLE, ElementByteOrderMSB (or
// BinaryDataByteOrderMSB), BinaryData True, CompressedData (a zlib stream) with an optional
// CompressedDataSize, ElementNumberOfChannels 1, HeaderSize (bytes to skip in the data file; -1:
// the data is its last bytes), and a TransformMatrix only if it is the identity. Other keys are
// ignored. A list or pattern of data files is refused.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "sortlast/volume/file_bytes.hpp"
#include "sortlast/volume/readers.hpp"
#include "sortlast/volume/voxel_layout.hpp"

namespace sortlast {

namespace {

constexpr std::int64_t kMaxHeader = std::int64_t{1} << 20;

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> words(std::string_view s) {
  std::vector<std::string_view> out;
  while (true) {
    s = trim(s);
    if (s.empty()) return out;
    const std::size_t end = std::min(s.find(' '), s.find('\t'));
    out.push_back(s.substr(0, end));
    if (end == std::string_view::npos) return out;
    s.remove_prefix(end);
  }
}

// The header's values by key, and where the data would start in the header's own file (just past
// the ElementDataFile line).
struct MetaHeader {
  std::map<std::string, std::string, std::less<>> values;
  std::int64_t data_start = 0;

  const std::string* find(std::string_view key) const {
    const auto it = values.find(key);
    return it == values.end() ? nullptr : &it->second;
  }
  // The first of `keys` that the header gives, or null.
  const std::string* find_any(std::initializer_list<std::string_view> keys) const {
    for (const std::string_view k : keys)
      if (const std::string* v = find(k)) return v;
    return nullptr;
  }
  const std::string& require(std::string_view key, const std::string& what) const {
    const std::string* v = find(key);
    if (!v) throw std::runtime_error(what + ": MetaImage header lacks " + std::string(key));
    return *v;
  }
};

// Reads the "Key = Value" lines of `text` up to and including ElementDataFile; throws naming
// `what` on a line without " = ", a key given twice or a header without ElementDataFile.
MetaHeader parse_header(std::string_view text, const std::string& what) {
  MetaHeader header;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos && static_cast<std::int64_t>(text.size()) == kMaxHeader)
      throw std::runtime_error(what + ": MetaImage header longer than 1 MiB");
    const std::size_t stop = nl == std::string_view::npos ? text.size() : nl;
    const std::string_view line = trim(text.substr(pos, stop - pos));
    pos = nl == std::string_view::npos ? text.size() : nl + 1;
    if (line.empty()) continue;
    if (std::any_of(line.begin(), line.end(), [](char c) { return static_cast<unsigned char>(c) < 0x20 && c != '\t'; }))
      throw std::runtime_error(what + ": MetaImage header lacks ElementDataFile before binary data at byte " +
                               std::to_string(line.data() - text.data()));
    const std::size_t eq = line.find('=');
    if (eq == std::string_view::npos)
      throw std::runtime_error(what + ": bad MetaImage header line \"" + std::string(line.substr(0, 60)) + "\"");
    std::string key(trim(line.substr(0, eq)));
    const std::string value(trim(line.substr(eq + 1)));
    if (header.values.count(key)) throw std::runtime_error(what + ": " + key + " given twice");
    const bool last = key == "ElementDataFile";
    header.values.emplace(std::move(key), value);
    if (last) {
      header.data_start = static_cast<std::int64_t>(pos);
      return header;
    }
  }
  if (header.values.empty()) throw std::runtime_error(what + ": empty file, not a MetaImage file");
  throw std::runtime_error(what + ": MetaImage header lacks ElementDataFile (truncated?)");
}

template <class T>
T to_number(std::string_view s, const std::string& what, std::string_view key) {
  T v{};
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc{} || p != s.data() + s.size())
    throw std::runtime_error(what + ": bad number \"" + std::string(s.substr(0, 40)) + "\" in " + std::string(key));
  return v;
}

// The `count` numbers of `value` (of key `key`).
template <class T>
std::vector<T> to_numbers(const std::string& value, std::size_t count, const std::string& what, std::string_view key) {
  const auto w = words(value);
  if (w.size() != count)
    throw std::runtime_error(what + ": " + std::string(key) + " must give " + std::to_string(count) + " numbers, not \"" +
                             value.substr(0, 60) + "\"");
  std::vector<T> out;
  for (const std::string_view x : w) out.push_back(to_number<T>(x, what, key));
  return out;
}

// True or False (either case, or 1 / 0); `fallback` when the header lacks `key`.
bool to_bool(const std::string* value, bool fallback, const std::string& what, std::string_view key) {
  if (!value) return fallback;
  std::string v = *value;
  std::transform(v.begin(), v.end(), v.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (v == "true" || v == "1") return true;
  if (v == "false" || v == "0") return false;
  throw std::runtime_error(what + ": " + std::string(key) + " must be True or False, not \"" + value->substr(0, 40) + "\"");
}

VoxelType meta_type(const std::string& type, const std::string& what) {
  static const std::map<std::string, VoxelType, std::less<>> types = {
      {"MET_UCHAR", VoxelType::uint8},   {"MET_CHAR", VoxelType::int8},   {"MET_USHORT", VoxelType::uint16},
      {"MET_SHORT", VoxelType::int16},   {"MET_UINT", VoxelType::uint32}, {"MET_INT", VoxelType::int32},
      {"MET_FLOAT", VoxelType::float32}, {"MET_DOUBLE", VoxelType::float64}};
  const auto it = types.find(type);
  if (it == types.end())
    throw std::runtime_error(what + ": ElementType \"" + type.substr(0, 40) +
                             "\" is not supported (MET_UCHAR, MET_CHAR, MET_USHORT, MET_SHORT, MET_UINT, MET_INT, "
                             "MET_FLOAT, MET_DOUBLE are)");
  return it->second;
}

// Throws unless the header describes one 3-D image of single-channel binary voxels with an
// identity transform.
void check_kind(const MetaHeader& h, const std::string& what) {
  if (const std::string* o = h.find("ObjectType"); o && *o != "Image")
    throw std::runtime_error(what + ": ObjectType \"" + o->substr(0, 40) + "\" is not Image");
  const auto ndims = to_number<int>(h.require("NDims", what), what, "NDims");
  if (ndims != 3) throw std::runtime_error(what + ": NDims " + std::to_string(ndims) + " is not supported (only 3)");
  if (const std::string* c = h.find("ElementNumberOfChannels"); c && to_number<int>(*c, what, "ElementNumberOfChannels") != 1)
    throw std::runtime_error(what + ": ElementNumberOfChannels " + *c + " is not supported (only 1)");
  if (!to_bool(h.find("BinaryData"), true, what, "BinaryData"))
    throw std::runtime_error(what + ": BinaryData False (ASCII voxels) is not supported");
  if (const std::string* m = h.find_any({"TransformMatrix", "Rotation", "Orientation"})) {
    const auto t = to_numbers<double>(*m, 9, what, "TransformMatrix");
    for (int i = 0; i < 9; ++i)
      if (t[static_cast<std::size_t>(i)] != (i % 4 == 0 ? 1.0 : 0.0))
        throw std::runtime_error(what + ": TransformMatrix is not the identity (rotated images are not supported)");
  }
}

}  // namespace

VoxelLayout metaimage_layout(const std::filesystem::path& path) {
  const std::string what = path.string();
  const std::int64_t file_size = detail::file_size_checked(path);
  const auto head = detail::read_bytes(path, 0, std::min(file_size, kMaxHeader));
  const MetaHeader h = parse_header(std::string_view(reinterpret_cast<const char*>(head.data()), head.size()), what);
  check_kind(h, what);

  VoxelLayout layout;
  const auto dims = to_numbers<std::int64_t>(h.require("DimSize", what), 3, what, "DimSize");
  std::vector<double> spacing{1, 1, 1}, origin{0, 0, 0};
  if (const std::string* s = h.find("ElementSpacing")) spacing = to_numbers<double>(*s, 3, what, "ElementSpacing");
  else if (const std::string* s2 = h.find("ElementSize")) spacing = to_numbers<double>(*s2, 3, what, "ElementSize");
  if (const std::string* o = h.find_any({"Offset", "Position", "Origin"})) origin = to_numbers<double>(*o, 3, what, "Offset");
  for (std::size_t a = 0; a < 3; ++a) {
    layout.dims[a] = dims[a];
    layout.spacing[a] = spacing[a];
    layout.origin[a] = origin[a];
    if (!std::isfinite(origin[a])) throw std::runtime_error(what + ": Offset is not finite");
  }
  validate_geometry(layout.dims, layout.spacing, what);
  layout.type = meta_type(h.require("ElementType", what), what);
  const std::string* msb = h.find_any({"ElementByteOrderMSB", "BinaryDataByteOrderMSB"});
  layout.endian = to_bool(msb, false, what, "ElementByteOrderMSB") ? Endian::big : Endian::little;
  layout.gzip = to_bool(h.find("CompressedData"), false, what, "CompressedData");

  // The data file and where its voxels start.
  const std::string& data_file = h.require("ElementDataFile", what);
  if (data_file == "LOCAL") {
    layout.data_path = path;
    layout.data_offset = h.data_start;
  } else {
    if (data_file.empty() || data_file.find('%') != std::string::npos || words(data_file).size() != 1 ||
        data_file.rfind("LIST", 0) == 0)
      throw std::runtime_error(what + ": ElementDataFile \"" + data_file.substr(0, 60) +
                               "\" is a list or pattern of files (only LOCAL or one file is supported)");
    const std::filesystem::path p(data_file);
    layout.data_path = p.is_absolute() ? p : path.parent_path() / p;
  }
  layout.what = layout.data_path.string();
  const std::int64_t data_size = detail::file_size_checked(layout.data_path);
  const std::int64_t need = layout.data_bytes();
  std::int64_t header_size = 0;
  if (const std::string* hs = h.find("HeaderSize")) header_size = to_number<std::int64_t>(*hs, what, "HeaderSize");
  if (header_size == -1 && !layout.gzip) {
    if (data_size - layout.data_offset < need)
      throw std::runtime_error(layout.what + ": truncated: " + std::to_string(data_size - layout.data_offset) +
                               " bytes of data where " + std::to_string(need) + " are needed");
    layout.data_offset = data_size - need;
  } else if (header_size < 0 || header_size > data_size - layout.data_offset) {
    throw std::runtime_error(what + ": bad HeaderSize " + std::to_string(header_size) + " for a data file of " +
                             std::to_string(data_size) + " bytes");
  } else {
    layout.data_offset += header_size;
  }
  const std::int64_t available = data_size - layout.data_offset;
  if (layout.gzip) {
    if (const std::string* c = h.find("CompressedDataSize")) {
      const auto compressed = to_number<std::int64_t>(*c, what, "CompressedDataSize");
      if (compressed < 0 || compressed > available)
        throw std::runtime_error(layout.what + ": truncated: CompressedDataSize " + *c + " but " +
                                 std::to_string(available) + " bytes of data");
    }
  } else if (available < need) {
    throw std::runtime_error(layout.what + ": truncated: " + std::to_string(available) + " bytes of data where " +
                             dims_string(layout.dims) + " " + std::string(voxel_type_name(layout.type)) + " needs " +
                             std::to_string(need));
  } else if (available > need) {
    throw std::runtime_error(layout.what + ": " + std::to_string(available) + " bytes of data do not match DimSize " +
                             dims_string(layout.dims) + " " + std::string(voxel_type_name(layout.type)) + " (" +
                             std::to_string(need) + " bytes)");
  }
  return layout;
}

Volume read_metaimage(const std::filesystem::path& path) { return read_layout(metaimage_layout(path), path.string()); }

}  // namespace sortlast
