#include "sortlast/volume/file_bytes.hpp"

#include <zlib.h>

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

std::vector<std::byte> inflate_exact(std::span<const std::byte> compressed, std::int64_t expected,
                                     const std::string& what) {
  // The output grows as data arrives, so a small corrupt file claiming huge dimensions costs
  // no more memory than it really inflates to.
  std::vector<std::byte> out;
  const auto target = static_cast<std::size_t>(expected);
  constexpr std::size_t grow = std::size_t{64} << 20;
  z_stream z{};
  if (inflateInit2(&z, 15 + 32) != Z_OK)  // 15 + 32: accept gzip or zlib headers
    throw std::runtime_error(what + ": cannot start zlib");
  const std::size_t chunk = std::size_t{1} << 30;
  std::size_t in_pos = 0, out_pos = 0;
  unsigned char spare[64];
  enum { running, done, excess, truncated, corrupt } state = running;
  std::string zmsg;
  while (state == running) {
    if (z.avail_in == 0 && in_pos < compressed.size()) {
      const std::size_t n = std::min(chunk, compressed.size() - in_pos);
      z.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(compressed.data() + in_pos));
      z.avail_in = static_cast<uInt>(n);
      in_pos += n;
    }
    if (out_pos == out.size() && out.size() < target)
      out.resize(std::min(target, out.size() + std::max(grow, out.size() / 2)));
    const bool to_spare = out_pos >= out.size();
    if (to_spare) {  // every expected byte is in: anything more is excess
      z.next_out = spare;
      z.avail_out = sizeof spare;
    } else {
      z.next_out = reinterpret_cast<Bytef*>(out.data() + out_pos);
      z.avail_out = static_cast<uInt>(std::min(chunk, out.size() - out_pos));
    }
    const uInt before = z.avail_out;
    const int rc = inflate(&z, Z_NO_FLUSH);
    const std::size_t produced = before - z.avail_out;
    if (to_spare && produced > 0) {
      state = excess;
    } else {
      if (!to_spare) out_pos += produced;
      const bool input_left = z.avail_in > 0 || in_pos < compressed.size();
      if (rc == Z_STREAM_END) {
        // A gzip file may hold several members; a further member continues the data.
        if (!input_left) state = done;
        else if (inflateReset(&z) != Z_OK) state = corrupt;
      } else if (rc == Z_BUF_ERROR || (rc == Z_OK && produced == 0 && !input_left)) {
        state = input_left ? corrupt : truncated;
      } else if (rc != Z_OK) {
        state = corrupt;
        zmsg = z.msg ? z.msg : std::to_string(rc);
      }
    }
  }
  inflateEnd(&z);
  if (state == excess)
    throw std::runtime_error(what + ": compressed data holds more than the " +
                             std::to_string(expected) + " bytes the dimensions need");
  if (state == corrupt)
    throw std::runtime_error(what + ": corrupt compressed data" +
                             (zmsg.empty() ? std::string() : " (zlib: " + zmsg + ")"));
  if (state == truncated || out_pos < target)
    throw std::runtime_error(what + ": truncated compressed data: " + std::to_string(out_pos) +
                             " bytes where " + std::to_string(expected) + " are needed");
  return out;
}

}  // namespace sortlast::detail
