#include "sortlast/volume/file_bytes.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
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

ReadOnlyFile::ReadOnlyFile(const std::filesystem::path& path, const std::string& what) : what_(what) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw std::runtime_error(what + ": cannot open for reading: " + std::strerror(errno));
}

ReadOnlyFile::~ReadOnlyFile() {
  if (fd_ >= 0) ::close(fd_);
}

std::int64_t ReadOnlyFile::read_at(std::span<std::byte> out, std::int64_t offset) const {
  std::size_t done = 0;
  while (done < out.size()) {
    const std::size_t want = std::min<std::size_t>(out.size() - done, std::size_t{1} << 30);
    const ssize_t got = ::pread(fd_, out.data() + done, want, static_cast<off_t>(offset) + static_cast<off_t>(done));
    if (got < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(what_ + ": read failed: " + std::strerror(errno));
    }
    if (got == 0) break;
    done += static_cast<std::size_t>(got);
  }
  return static_cast<std::int64_t>(done);
}

}  // namespace sortlast::detail
