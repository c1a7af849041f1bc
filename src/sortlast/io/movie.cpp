#include "sortlast/io/movie.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <system_error>
#include <vector>

extern char** environ;

namespace sortlast {

std::optional<std::filesystem::path> find_on_path(const std::string& program) {
  if (program.find('/') != std::string::npos) {
    if (::access(program.c_str(), X_OK) == 0 && !std::filesystem::is_directory(program)) return program;
    return std::nullopt;
  }
  const char* path = std::getenv("PATH");
  std::string folders = path != nullptr ? path : "/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= folders.size()) {
    const std::size_t end = std::min(folders.find(':', start), folders.size());
    const std::string folder = end > start ? folders.substr(start, end - start) : ".";
    const std::filesystem::path candidate = std::filesystem::path(folder) / program;
    if (::access(candidate.c_str(), X_OK) == 0 && !std::filesystem::is_directory(candidate)) return candidate;
    start = end + 1;
  }
  return std::nullopt;
}

std::filesystem::path find_ffmpeg() {
  const char* chosen = std::getenv("SORTLAST_FFMPEG");
  const std::string program = chosen != nullptr && *chosen != '\0' ? chosen : "ffmpeg";
  if (std::optional<std::filesystem::path> found = find_on_path(program)) return *found;
  if (program == "ffmpeg") throw std::runtime_error("needs ffmpeg, which is not on PATH (apt-get install ffmpeg)");
  throw std::runtime_error("needs ffmpeg: $SORTLAST_FFMPEG " + program + " is not an executable program");
}

MovieWriter::MovieWriter(std::filesystem::path target, std::int64_t width, std::int64_t height, double fps)
    : target_(std::move(target)), width_(width), height_(height) {
  if (width < 1 || height < 1) throw std::invalid_argument("movie frames must be at least 1x1 pixels");
  if (!(fps > 0) || fps > 1000) throw std::invalid_argument("movie frame rate must be in (0, 1000]");
  std::filesystem::path ffmpeg;
  try {
    ffmpeg = find_ffmpeg();
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(target_.string() + ": " + e.what());
  }
  const std::string name = target_.filename().string();
  if (name.empty() || name == "." || name == "..") throw std::runtime_error(target_.string() + ": not a file name");
  const std::string tag = ".tmp." + std::to_string(::getpid());
  temporary_ = target_.parent_path() / ("." + name + tag);
  log_ = target_.parent_path() / ("." + name + tag + ".log");

  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error(target_.string() + ": cannot make a pipe: " + std::strerror(errno));
  ::fcntl(fds[1], F_SETFD, FD_CLOEXEC);
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  char rate[32];
  std::snprintf(rate, sizeof rate, "%.6g", fps);
  // Odd sizes are padded by one black row or column: yuv420p needs even ones.
  std::vector<std::string> argv_text = {
      "ffmpeg", "-nostdin", "-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24",
      "-s", size, "-r", rate, "-i", "pipe:0", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264",
      "-preset", "veryfast", "-crf", "18", "-pix_fmt", "yuv420p", "-movflags", "+faststart", "-f", "mp4",
      temporary_.string()};
  std::vector<char*> argv;
  for (std::string& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[0], 0);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  const int spawned = ::posix_spawn(&child_, ffmpeg.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[0]);
  if (spawned != 0) {
    ::close(fds[1]);
    child_ = -1;
    std::error_code ignored;
    std::filesystem::remove(log_, ignored);
    throw std::runtime_error(target_.string() + ": cannot start " + ffmpeg.string() + ": " + std::strerror(spawned));
  }
  pipe_ = fds[1];
  // A write to an ffmpeg that has died must fail with EPIPE, not end this process.
  old_sigpipe_ = std::signal(SIGPIPE, SIG_IGN);
}

MovieWriter::~MovieWriter() {
  if (!done_) discard();
  if (old_sigpipe_ != SIG_ERR) std::signal(SIGPIPE, old_sigpipe_);
}

void MovieWriter::discard() noexcept {
  if (pipe_ >= 0) ::close(pipe_);
  pipe_ = -1;
  if (child_ > 0) {
    ::kill(child_, SIGTERM);
    wait_for_ffmpeg();
  }
  std::error_code ignored;
  std::filesystem::remove(temporary_, ignored);
  std::filesystem::remove(log_, ignored);
  done_ = true;
}

int MovieWriter::wait_for_ffmpeg() noexcept {
  int status = 0;
  while (::waitpid(child_, &status, 0) < 0 && errno == EINTR) {
  }
  child_ = -1;
  return status;
}

std::string MovieWriter::ffmpeg_message() const {
  std::ifstream in(log_);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last.empty() ? std::string() : ": ffmpeg says: " + last;
}

void MovieWriter::fail(const std::string& what) {
  if (pipe_ >= 0) ::close(pipe_);
  pipe_ = -1;
  if (child_ > 0) wait_for_ffmpeg();
  const std::string message = target_.string() + ": " + what + ffmpeg_message();
  discard();
  throw std::runtime_error(message);
}

void MovieWriter::add_frame(std::span<const std::uint8_t> rgb) {
  if (done_) throw std::logic_error("MovieWriter::add_frame after commit");
  if (static_cast<std::int64_t>(rgb.size()) != width_ * height_ * 3)
    throw std::invalid_argument(target_.string() + ": a movie frame must have width * height * 3 bytes");
  std::size_t written = 0;
  while (written < rgb.size()) {
    const ssize_t n = ::write(pipe_, rgb.data() + written, rgb.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail("ffmpeg stopped reading frames");
    written += static_cast<std::size_t>(n);
  }
  ++frames_;
}

void MovieWriter::commit() {
  if (done_) throw std::logic_error("MovieWriter::commit called twice");
  ::close(pipe_);
  pipe_ = -1;
  const int status = wait_for_ffmpeg();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) fail("ffmpeg failed");
  const int fd = ::open(temporary_.c_str(), O_RDONLY);
  if (fd < 0 || ::fsync(fd) != 0) {
    const int e = errno;
    if (fd >= 0) ::close(fd);
    fail(std::string("cannot sync the movie: ") + std::strerror(e));
  }
  ::close(fd);
  if (std::rename(temporary_.c_str(), target_.c_str()) != 0)
    fail(std::string("cannot rename the movie into place: ") + std::strerror(errno));
  std::error_code ignored;
  std::filesystem::remove(log_, ignored);
  done_ = true;
}

}  // namespace sortlast
