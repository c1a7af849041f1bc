#include "sortlast/io/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>

namespace sortlast {

namespace {

// Distinguishes temporaries of several AtomicFiles open at once in one process.
std::atomic<unsigned long> temporary_counter{0};

std::filesystem::path temporary_name_for(const std::filesystem::path& target) {
  const std::filesystem::path name = target.filename();
  if (name.empty() || name == "." || name == "..")
    throw std::runtime_error(target.string() + ": not a file name");
  std::string temp = std::string(".") + name.string() + ".tmp." + std::to_string(::getpid()) + "." +
                     std::to_string(temporary_counter.fetch_add(1));
  return target.parent_path() / temp;
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path target)
    : target_(std::move(target)), temporary_(temporary_name_for(target_)) {
  file_ = std::fopen(temporary_.c_str(), "wb");
  if (file_ == nullptr) {
    const int e = errno;
    throw std::runtime_error(target_.string() + ": cannot create temporary file " + temporary_.string() +
                             ": " + std::strerror(e));
  }
}

AtomicFile::~AtomicFile() {
  if (!committed_) discard();
}

void AtomicFile::discard() noexcept {
  if (file_ != nullptr) {
    std::fclose(file_);
    file_ = nullptr;
  }
  std::error_code ignored;
  std::filesystem::remove(temporary_, ignored);
}

void AtomicFile::fail(const char* what, int error_number) {
  discard();
  committed_ = true;  // nothing is left to clean up
  throw std::runtime_error(target_.string() + ": " + what + ": " + std::strerror(error_number));
}

void AtomicFile::write(std::span<const std::byte> bytes) {
  if (file_ == nullptr) throw std::logic_error(target_.string() + ": write after commit");
  if (bytes.empty()) return;
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) fail("cannot write", errno);
}

void AtomicFile::commit() {
  if (file_ == nullptr) throw std::logic_error(target_.string() + ": commit called twice");
  if (std::fflush(file_) != 0 || std::ferror(file_) != 0) fail("cannot write", errno != 0 ? errno : EIO);
  if (::fsync(::fileno(file_)) != 0) fail("cannot sync", errno);
  std::FILE* f = file_;
  file_ = nullptr;
  if (std::fclose(f) != 0) fail("cannot close", errno);
  std::error_code ec;
  std::filesystem::rename(temporary_, target_, ec);
  if (ec) fail("cannot rename temporary file onto it", ec.value());
  committed_ = true;
}

void write_file_atomically(const std::filesystem::path& path, std::span<const std::byte> bytes) {
  AtomicFile file(path);
  file.write(bytes);
  file.commit();
}

}  // namespace sortlast
