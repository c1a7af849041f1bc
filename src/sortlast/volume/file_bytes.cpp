#include "sortlast/volume/file_bytes.hpp"

#include <algorithm>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <system_error>

namespace sortlast::detail {

std::int64_t file_size_checked(const std::filesystem::path& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status))
    throw std::runtime_error(path.string() + ": no such file");
  if (!std::filesystem::is_regular_file(status))
    throw std::runtime_error(path.string() + ": not a regular file");
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw std::runtime_error(path.string() + ": cannot read: " + ec.message());
  if (size > static_cast<std::uintmax_t>(std::numeric_limits<std::int64_t>::max()))
    throw std::runtime_error(path.string() + ": file too large");
  return static_cast<std::int64_t>(size);
}

std::vector<std::byte> read_bytes(const std::filesystem::path& path, std::int64_t offset,
                                  std::int64_t count) {
  const std::int64_t size = file_size_checked(path);
  if (offset < 0 || count < 0 || offset > size || count > size - offset)
    throw std::runtime_error(path.string() + ": truncated: " + std::to_string(size) +
                             " bytes, needs " + std::to_string(offset) + " + " +
                             std::to_string(count));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot open for reading");
  std::vector<std::byte> out(static_cast<std::size_t>(count));
  in.seekg(offset);
  in.read(reinterpret_cast<char*>(out.data()), static_cast<std::streamsize>(count));
  if (in.gcount() != static_cast<std::streamsize>(count))
    throw std::runtime_error(path.string() + ": read failed (truncated?)");
  return out;
}

}  // namespace sortlast::detail
