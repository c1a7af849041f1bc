// File access shared by the volume readers (internal to the volume library).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace sortlast::detail {

// The size of the regular file at `path`; throws std::runtime_error "<path>: no such file" or
// "<path>: not a regular file" / "cannot read".
std::int64_t file_size_checked(const std::filesystem::path& path);

// `count` bytes of the file at `path` from `offset` (the file must be at least that long).
std::vector<std::byte> read_bytes(const std::filesystem::path& path, std::int64_t offset,
                                  std::int64_t count);

// A file opened for reading at any offset, closed when the object goes. `what` names it in
// messages ("<what>: cannot open for reading: ...", "<what>: read failed: ...").
class ReadOnlyFile {
 public:
  ReadOnlyFile(const std::filesystem::path& path, const std::string& what);
  ~ReadOnlyFile();
  ReadOnlyFile(const ReadOnlyFile&) = delete;
  ReadOnlyFile& operator=(const ReadOnlyFile&) = delete;

  // Reads up to out.size() bytes at `offset`; returns how many (fewer only at the end of the file).
  std::int64_t read_at(std::span<std::byte> out, std::int64_t offset) const;

 private:
  int fd_ = -1;
  std::string what_;
};

}  // namespace sortlast::detail
