#include "sortlast/io/frame_paths.hpp"

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace sortlast {

namespace {

constexpr char kExample[] = "a frame pattern takes exactly one integer conversion such as %04d";

}  // namespace

FramePaths::FramePaths(const std::string& name, std::int64_t frames, const std::string& option) {
  const std::string what = option + " " + name + ": ";
  std::string literal;
  int conversions = 0;
  std::size_t conversion_end = 0;
  for (std::size_t i = 0; i < name.size(); ++i) {
    if (name[i] != '%') {
      literal += name[i];
      continue;
    }
    if (i + 1 < name.size() && name[i + 1] == '%') {
      literal += '%';
      ++i;
      continue;
    }
    // %[flags][width][.precision](d|i)
    std::size_t j = i + 1;
    while (j < name.size() && std::strchr("-+ 0#", name[j]) != nullptr) ++j;
    const std::size_t width_start = j;
    while (j < name.size() && name[j] >= '0' && name[j] <= '9') ++j;
    if (j - width_start > 3) throw std::invalid_argument(what + "the field width of a frame number is at most 999");
    if (j < name.size() && name[j] == '.') {
      const std::size_t precision_start = ++j;
      while (j < name.size() && name[j] >= '0' && name[j] <= '9') ++j;
      if (j - precision_start > 3) throw std::invalid_argument(what + "the precision of a frame number is at most 999");
    }
    if (j >= name.size() || (name[j] != 'd' && name[j] != 'i'))
      throw std::invalid_argument(what + "'" + name.substr(i, j + 1 - i) + "' is not an integer conversion; " +
                                  kExample + " (write %% for a literal %)");
    if (++conversions > 1) throw std::invalid_argument(what + kExample + ", found more than one");
    prefix_ = literal;
    literal.clear();
    conversion_ = name.substr(i, j + 1 - i);
    conversion_end = j + 1;
    i = j;
  }
  if (conversions == 1) {
    suffix_ = literal;
    if (name.find('/', conversion_end) != std::string::npos)
      throw std::invalid_argument(what + "the frame number must be in the file name, not in a folder name");
    return;
  }
  prefix_ = literal;
  if (frames <= 1) return;
  // A plain name: the number goes before the extension, as sortlast_0000.png.
  const std::filesystem::path plain(literal);
  const std::string extension = plain.extension().string();
  prefix_ = literal.substr(0, literal.size() - extension.size()) + "_";
  conversion_ = "%04d";
  suffix_ = extension;
}

std::string FramePaths::path(std::int64_t index) const {
  if (conversion_.empty()) return prefix_;
  if (index < 0 || index > INT32_MAX) throw std::out_of_range("frame index out of range");
  // The conversion was checked in the constructor: one %d-like conversion taking an int.
  char number[2048];
  const int length = std::snprintf(number, sizeof number, conversion_.c_str(), static_cast<int>(index));
  if (length < 0 || static_cast<std::size_t>(length) >= sizeof number)
    throw std::runtime_error("frame number does not fit its field");
  return prefix_ + number + suffix_;
}

}  // namespace sortlast
