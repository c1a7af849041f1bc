// An MP4 movie made by Debian's ffmpeg from frames piped to it as raw RGB, written the way every
// output file is: to a hidden temporary beside the target, renamed onto it only when complete.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>

namespace sortlast {

// The full path of `program` found on $PATH (or `program` itself when it names a folder), or nothing.
std::optional<std::filesystem::path> find_on_path(const std::string& program);

// The ffmpeg a movie is made with: $SORTLAST_FFMPEG when set and not empty, else "ffmpeg", looked
// up as find_on_path does. Throws std::runtime_error saying what was looked for when it is missing.
std::filesystem::path find_ffmpeg();

class MovieWriter {
 public:
  // Starts find_ffmpeg()'s ffmpeg (H.264, yuv420p, `fps` frames per second) writing a temporary
  // next to `target` for frames of width x height. Throws std::runtime_error naming `target` when
  // ffmpeg is missing or cannot be started, std::invalid_argument for a bad size or rate.
  MovieWriter(std::filesystem::path target, std::int64_t width, std::int64_t height, double fps);
  MovieWriter(const MovieWriter&) = delete;
  MovieWriter& operator=(const MovieWriter&) = delete;
  // Without a successful commit(), stops ffmpeg and removes the temporary; the target is untouched.
  ~MovieWriter();

  // Appends one frame: width * height * 3 bytes of 8-bit RGB, top row first. Throws
  // std::runtime_error naming the target (with ffmpeg's last message) when ffmpeg has failed.
  void add_frame(std::span<const std::uint8_t> rgb);
  // Ends the stream, waits for ffmpeg, syncs the temporary and renames it onto the target. Throws
  // std::runtime_error naming the target and ffmpeg's last message on failure. Call once.
  void commit();

  const std::filesystem::path& target() const { return target_; }
  std::int64_t frames() const { return frames_; }

 private:
  [[noreturn]] void fail(const std::string& what);
  int wait_for_ffmpeg() noexcept;
  std::string ffmpeg_message() const;
  void discard() noexcept;

  std::filesystem::path target_, temporary_, log_;
  std::int64_t width_ = 0, height_ = 0, frames_ = 0;
  int pipe_ = -1;
  pid_t child_ = -1;
  bool done_ = false;
  void (*old_sigpipe_)(int) = nullptr;
};

}  // namespace sortlast
