#include "sortlast/io/npy.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <system_error>

#include "sortlast/io/atomic_file.hpp"

namespace sortlast {

namespace {

constexpr std::array<unsigned char, 6> npy_magic = {0x93, 'N', 'U', 'M', 'P', 'Y'};
constexpr std::size_t array_align = 64;            // numpy pads the preamble + header to this
constexpr std::size_t growth_axis_max_digits = 21;  // numpy's spare room for a growing shape[0]
constexpr std::size_t max_dimensions = 64;          // NPY_MAXDIMS of numpy 2 (32 before)

[[noreturn]] void fail(const std::string& name, const std::string& problem) {
  throw std::runtime_error(name + ": " + problem);
}

// Reverses the bytes of every element; .npy data is little-endian and NpyArray data is native.
[[maybe_unused]] void swap_byte_order(std::span<std::byte> data, std::size_t element_size) {
  if (element_size < 2) return;
  for (std::size_t i = 0; i + element_size <= data.size(); i += element_size)
    std::reverse(data.begin() + static_cast<std::ptrdiff_t>(i),
                 data.begin() + static_cast<std::ptrdiff_t>(i + element_size));
}

bool is_header_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_word_char(char c) {
  return is_digit(c) || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_' || c == '.';
}

// Shortens text quoted from a header so that a message stays one readable line.
std::string excerpt(std::string_view text) {
  constexpr std::size_t limit = 40;
  return text.size() <= limit ? std::string(text) : std::string(text.substr(0, limit)) + "...";
}

// A strict parser of the Python dict literal in a .npy header. The header has already been
// checked to hold only printable ASCII and white space, so '\0' from peek() means "end".
class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& name) : text_(text), name_(name) {}

  void parse(NpyType& type, std::vector<std::int64_t>& shape) {
    bool seen_descr = false, seen_order = false, seen_shape = false;
    skip_space();
    if (!accept('{')) error("expected '{' at the start of the header");
    for (;;) {
      skip_space();
      if (accept('}')) break;
      const std::string_view key = parse_string("a quoted key");
      skip_space();
      if (!accept(':')) error("expected ':' after key '" + excerpt(key) + "'");
      if (key == "descr") {
        mark_seen(seen_descr, key);
        type = parse_descr();
      } else if (key == "fortran_order") {
        mark_seen(seen_order, key);
        parse_fortran_order();
      } else if (key == "shape") {
        mark_seen(seen_shape, key);
        shape = parse_shape();
      } else {
        error("unknown key '" + excerpt(key) + "' (expected 'descr', 'fortran_order' and 'shape')");
      }
      skip_space();
      if (accept(',')) continue;
      if (accept('}')) break;
      error("expected ',' or '}' after the value of '" + std::string(key) + "'");
    }
    skip_space();
    if (pos_ != text_.size()) error("unexpected text after the closing '}'");
    if (!seen_descr) error("missing key 'descr'");
    if (!seen_order) error("missing key 'fortran_order'");
    if (!seen_shape) error("missing key 'shape'");
  }

 private:
  [[noreturn]] void error(const std::string& problem) const {
    fail(name_, ".npy header: " + problem + " (at character " + std::to_string(pos_) + ")");
  }

  void mark_seen(bool& seen, std::string_view key) const {
    if (seen) error("key '" + std::string(key) + "' appears twice");
    seen = true;
  }

  char peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }
  void skip_space() {
    while (pos_ < text_.size() && is_header_space(text_[pos_])) ++pos_;
  }
  bool accept(char c) {
    if (pos_ < text_.size() && text_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }

  // A Python string literal in single or double quotes, without escapes.
  std::string_view parse_string(const char* what) {
    const char quote = peek();
    if (quote != '\'' && quote != '"') error(std::string("expected ") + what);
    const std::size_t start = ++pos_;
    while (pos_ < text_.size() && text_[pos_] != quote) {
      if (text_[pos_] == '\\') error("escape sequences in strings are not supported");
      ++pos_;
    }
    if (pos_ >= text_.size()) error("unterminated string");
    const std::string_view s = text_.substr(start, pos_ - start);
    ++pos_;
    return s;
  }

  // A run of identifier-like characters, for True/False and for quoting bad tokens.
  std::string_view parse_word() {
    const std::size_t start = pos_;
    while (pos_ < text_.size() && is_word_char(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }

  NpyType parse_descr() {
    skip_space();
    if (peek() == '[') error("structured dtypes are not supported (expected '<f4', '<f8' or '|u1')");
    if (peek() != '\'' && peek() != '"') error("'descr' must be a string such as '<f4'");
    const std::string_view descr = parse_string("a dtype string");
    std::string_view code = descr;
    char order = '\0';
    if (!code.empty() && (code[0] == '<' || code[0] == '>' || code[0] == '|' || code[0] == '=')) {
      order = code[0];
      code.remove_prefix(1);
    }
    const std::string quoted = std::string("'").append(excerpt(descr)).append("'");
    if (!code.empty() && code[0] == 'O') error("object arrays (dtype " + quoted + ") are not supported");
    std::optional<NpyType> type;
    if (code == "f4") type = NpyType::float32;
    if (code == "f8") type = NpyType::float64;
    if (code == "u1") type = NpyType::uint8;
    if (!type) error("unsupported dtype " + quoted + " (expected '<f4', '<f8' or '|u1')");
    if (*type != NpyType::uint8) {
      if (order == '>') error("big-endian dtype " + quoted + " is not supported (expected little-endian '<')");
      if (order == '|') error("dtype " + quoted + " has no byte order (expected '<')");
    }
    return *type;
  }

  void parse_fortran_order() {
    skip_space();
    const std::string_view word = parse_word();
    if (word == "False") return;
    if (word == "True") error("fortran_order True (column-major data) is not supported");
    error("'fortran_order' must be True or False");
  }

  std::vector<std::int64_t> parse_shape() {
    skip_space();
    if (!accept('(')) error("'shape' must be a tuple of integers such as (16, 16, 4)");
    std::vector<std::int64_t> dims;
    bool after_comma = false;
    for (;;) {
      skip_space();
      if (accept(')')) {
        if (dims.size() == 1 && !after_comma)
          error("'shape' (" + std::to_string(dims[0]) + ") is not a tuple; one dimension is written (" +
                std::to_string(dims[0]) + ",)");
        break;
      }
      if (!dims.empty() && !after_comma) error("expected ',' or ')' in 'shape'");
      if (dims.size() == max_dimensions)
        error("'shape' has more than " + std::to_string(max_dimensions) + " dimensions");
      dims.push_back(parse_dimension());
      skip_space();
      after_comma = accept(',');
    }
    return dims;
  }

  std::int64_t parse_dimension() {
    if (peek() == '-') {
      ++pos_;
      error("negative dimension -" + excerpt(parse_word()) + " in 'shape'");
    }
    if (!is_digit(peek())) error("expected a non-negative integer in 'shape'");
    const std::size_t start = pos_;
    std::int64_t value = 0;
    while (is_digit(peek())) {
      const int digit = peek() - '0';
      if (value > (std::numeric_limits<std::int64_t>::max() - digit) / 10)
        error("dimension in 'shape' does not fit in 64 bits");
      value = value * 10 + digit;
      ++pos_;
    }
    if (text_[start] == '0' && pos_ - start > 1) error("dimension with leading zeros in 'shape'");
    if (peek() == 'L' || peek() == 'l') ++pos_;  // written by NumPy under Python 2
    if (is_word_char(peek())) {
      pos_ = start;
      error("expected an integer in 'shape', found '" + excerpt(parse_word()) + "'");
    }
    return value;
  }

  std::string_view text_;
  const std::string& name_;
  std::size_t pos_ = 0;
};

std::string_view descr_of(NpyType type) {
  switch (type) {
    case NpyType::float32: return "<f4";
    case NpyType::float64: return "<f8";
    case NpyType::uint8: return "|u1";
  }
  return "?";
}

// Why `array` cannot be written, or nothing when it can.
std::optional<std::string> inconsistency(const NpyArray& array) {
  if (array.shape.size() > max_dimensions)
    return "shape has " + std::to_string(array.shape.size()) + " dimensions, more than " +
           std::to_string(max_dimensions);
  const std::int64_t count = npy_element_count(array.shape);
  const auto size = static_cast<std::int64_t>(npy_type_size(array.type));
  if (count < 0 || count > std::numeric_limits<std::int64_t>::max() / size)
    return "shape " + npy_shape_string(array.shape) + " has a negative dimension or too many elements";
  if (static_cast<std::int64_t>(array.data.size()) != count * size)
    return "data holds " + std::to_string(array.data.size()) + " bytes but shape " +
           npy_shape_string(array.shape) + " of " + std::string(npy_type_name(array.type)) + " needs " +
           std::to_string(count * size);
  return std::nullopt;
}

// The preamble and header for `array` (assumed consistent), byte for byte as numpy 1.24 writes.
std::string npy_header(const NpyArray& array) {
  std::string dict = "{'descr': '" + std::string(descr_of(array.type)) +
                     "', 'fortran_order': False, 'shape': " + npy_shape_string(array.shape) + ", }";
  if (!array.shape.empty()) dict.append(growth_axis_max_digits - std::to_string(array.shape[0]).size(), ' ');
  const std::size_t text_length = dict.size() + 1;  // with the final newline
  for (const int major : {1, 2}) {
    const std::size_t preamble = major == 1 ? 10 : 12;
    const std::size_t padding = array_align - (preamble + text_length) % array_align;
    const std::size_t header_length = text_length + padding;
    if (major == 1 && header_length > 0xffff) continue;
    std::string out(npy_magic.begin(), npy_magic.end());
    out.push_back(static_cast<char>(major));
    out.push_back('\0');
    for (std::size_t i = 0; i < preamble - 8; ++i)
      out.push_back(static_cast<char>((header_length >> (8 * i)) & 0xff));
    out += dict;
    out.append(padding, ' ');
    out.push_back('\n');
    return out;
  }
  throw std::logic_error("unreachable: a .npy 2.0 header always fits");
}

// The data of `array` in the little-endian order of the file.
std::span<const std::byte> file_order_data(const NpyArray& array, std::vector<std::byte>& scratch) {
  if constexpr (std::endian::native == std::endian::little) {
    return array.data;
  } else {
    scratch = array.data;
    swap_byte_order(scratch, npy_type_size(array.type));
    return scratch;
  }
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

}  // namespace

std::size_t npy_type_size(NpyType type) {
  switch (type) {
    case NpyType::float32: return 4;
    case NpyType::float64: return 8;
    case NpyType::uint8: return 1;
  }
  return 1;
}

std::string_view npy_type_name(NpyType type) {
  switch (type) {
    case NpyType::float32: return "float32";
    case NpyType::float64: return "float64";
    case NpyType::uint8: return "uint8";
  }
  return "?";
}

std::int64_t npy_element_count(std::span<const std::int64_t> shape) {
  if (std::any_of(shape.begin(), shape.end(), [](std::int64_t d) { return d < 0; })) return -1;
  std::int64_t count = 1;
  for (const std::int64_t d : shape) {
    if (d == 0) return 0;
    if (count > std::numeric_limits<std::int64_t>::max() / d) return -1;
    count *= d;
  }
  return count;
}

std::string npy_shape_string(std::span<const std::int64_t> shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) s += ", ";
    s += std::to_string(shape[i]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

NpyArray parse_npy(std::span<const std::byte> file_bytes, const std::string& name) {
  const std::size_t size = file_bytes.size();
  const auto byte_at = [&](std::size_t i) { return std::to_integer<unsigned>(file_bytes[i]); };

  const bool magic_ok = size >= npy_magic.size() &&
                        std::equal(npy_magic.begin(), npy_magic.end(), file_bytes.begin(),
                                   [](unsigned char m, std::byte b) { return std::byte{m} == b; });
  if (!magic_ok) fail(name, "not a .npy file (it does not start with \\x93NUMPY)");
  if (size < 8) fail(name, "file of " + std::to_string(size) + " bytes ends inside the .npy preamble");
  const unsigned major = byte_at(6), minor = byte_at(7);
  if (major < 1 || major > 3 || minor != 0)
    fail(name, "unsupported .npy format version " + std::to_string(major) + "." + std::to_string(minor) +
                   " (expected 1.0, 2.0 or 3.0)");
  const std::size_t preamble = major == 1 ? 10 : 12;
  if (size < preamble)
    fail(name, "file of " + std::to_string(size) + " bytes ends inside the .npy preamble");
  std::size_t header_length = 0;
  for (std::size_t i = preamble; i-- > 8;) header_length = (header_length << 8) | byte_at(i);
  if (header_length > size - preamble)
    fail(name, ".npy header length " + std::to_string(header_length) + " exceeds the " +
                   std::to_string(size - preamble) + " bytes after the preamble");

  std::string header(header_length, ' ');
  for (std::size_t i = 0; i < header_length; ++i) {
    const unsigned b = byte_at(preamble + i);
    if ((b < 0x20 || b > 0x7e) && b != '\t' && b != '\n' && b != '\r') {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x", b);
      fail(name, ".npy header holds byte " + std::string(hex) + " at offset " + std::to_string(preamble + i) +
                     " (only printable ASCII is supported)");
    }
    header[i] = static_cast<char>(b);
  }

  NpyArray array;
  HeaderParser(header, name).parse(array.type, array.shape);

  const std::int64_t count = npy_element_count(array.shape);
  const auto element = static_cast<std::int64_t>(npy_type_size(array.type));
  if (count < 0 || count > std::numeric_limits<std::int64_t>::max() / element)
    fail(name, "shape " + npy_shape_string(array.shape) + " of " + std::string(npy_type_name(array.type)) +
                   " needs more bytes than fit in 64 bits");
  const std::size_t data_offset = preamble + header_length;
  const std::size_t data_bytes = size - data_offset;
  const auto needed = static_cast<std::uint64_t>(count * element);
  if (data_bytes != needed)
    fail(name, "data holds " + std::to_string(data_bytes) + " bytes but shape " + npy_shape_string(array.shape) +
                   " of " + std::string(npy_type_name(array.type)) + " needs " + std::to_string(needed));
  array.data.assign(file_bytes.begin() + static_cast<std::ptrdiff_t>(data_offset), file_bytes.end());
  if constexpr (std::endian::native != std::endian::little)
    swap_byte_order(array.data, npy_type_size(array.type));
  return array;
}

NpyArray read_npy(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) fail(name, "cannot read: is a directory");
  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "rb"));
  if (!file) {
    const int error_number = errno;
    fail(name, std::string("cannot open: ") + std::strerror(error_number));
  }
  std::vector<std::byte> bytes;
  const std::uintmax_t expected = std::filesystem::file_size(path, ec);
  if (!ec) bytes.reserve(static_cast<std::size_t>(expected) + 1);
  constexpr std::size_t chunk = 1 << 20;
  for (;;) {
    const std::size_t old_size = bytes.size();
    bytes.resize(old_size + chunk);
    const std::size_t got = std::fread(bytes.data() + old_size, 1, chunk, file.get());
    bytes.resize(old_size + got);
    if (got < chunk) break;
  }
  if (std::ferror(file.get())) {
    const int error_number = errno;
    fail(name, std::string("cannot read: ") + std::strerror(error_number));
  }
  return parse_npy(bytes, name);
}

std::vector<std::byte> encode_npy(const NpyArray& array) {
  if (const auto problem = inconsistency(array)) throw std::invalid_argument("cannot encode .npy: " + *problem);
  const std::string header = npy_header(array);
  std::vector<std::byte> scratch;
  const std::span<const std::byte> data = file_order_data(array, scratch);
  std::vector<std::byte> out(header.size() + data.size());
  std::memcpy(out.data(), header.data(), header.size());
  if (!data.empty()) std::memcpy(out.data() + header.size(), data.data(), data.size());
  return out;
}

void write_npy(const std::filesystem::path& path, const NpyArray& array) {
  if (const auto problem = inconsistency(array)) fail(path.string(), "cannot write .npy: " + *problem);
  const std::string header = npy_header(array);
  std::vector<std::byte> scratch;
  const std::span<const std::byte> data = file_order_data(array, scratch);
  AtomicFile file(path);
  file.write(std::as_bytes(std::span<const char>(header)));
  file.write(data);
  file.commit();
}

}  // namespace sortlast
