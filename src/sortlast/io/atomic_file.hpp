// Output files that appear whole or not at all.
//
// Bytes go to a temporary file in the target's directory (".<name>.tmp.<pid>.<n>"), which is
// flushed, synced and closed, then renamed onto the target. A reader of the target therefore sees
// either its old contents or the complete new ones; a failure removes the temporary and leaves the
// target as it was.
#pragma once

#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <span>

namespace sortlast {

class AtomicFile {
 public:
  // Creates the temporary file next to `target` and opens it for binary writing.
  // Throws std::runtime_error naming `target` and the OS error (e.g. the directory is missing).
  explicit AtomicFile(std::filesystem::path target);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  // Without a successful commit(), closes and removes the temporary; the target is untouched.
  ~AtomicFile();

  // The open temporary file, for writers such as libpng that want a FILE*; valid until commit().
  std::FILE* handle() const { return file_; }
  // Appends `bytes` to the temporary file; throws std::runtime_error naming the target on failure.
  void write(std::span<const std::byte> bytes);
  // Flushes, syncs and closes the temporary, then renames it onto the target. On any failure the
  // temporary is removed and std::runtime_error names the target and the OS error. Call once.
  void commit();

  // The final path, and the hidden temporary the bytes go to until commit().
  const std::filesystem::path& target() const { return target_; }
  const std::filesystem::path& temporary() const { return temporary_; }

 private:
  [[noreturn]] void fail(const char* what, int error_number);
  void discard() noexcept;

  std::filesystem::path target_;
  std::filesystem::path temporary_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
};

// Writes `bytes` as the whole contents of `path` through an AtomicFile.
// Throws std::runtime_error naming `path` and the OS error; on failure no new file is left.
void write_file_atomically(const std::filesystem::path& path, std::span<const std::byte> bytes);

}  // namespace sortlast
