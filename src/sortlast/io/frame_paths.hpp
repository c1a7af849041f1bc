// The file names of the frames of one run: a printf-style pattern with one integer conversion
// (`orbit/frame_%04d.png`), or a plain name that is numbered beside itself when there are
// several frames (`sortlast.png` -> `sortlast_0000.png`, `sortlast_0001.png`, ...).
#pragma once

#include <cstdint>
#include <string>

namespace sortlast {

class FramePaths {
 public:
  FramePaths() = default;
  // Takes the user's `name` as given to `option` (for messages) and the number of frames.
  // A name with one %d-like conversion (flags, width and precision allowed; %% is a literal %)
  // is a pattern, numbered from 0 even for one frame; a name without one is used as it is for one
  // frame and gets "_%04d" before its extension for more. Throws std::invalid_argument naming
  // `option` and `name` for a bad conversion, more than one, or one in a folder name.
  FramePaths(const std::string& name, std::int64_t frames, const std::string& option);

  // The path of frame `index` (0-based).
  std::string path(std::int64_t index) const;
  // Whether frame numbers appear in the names (false only for a plain name and one frame).
  bool numbered() const { return !conversion_.empty(); }

 private:
  std::string prefix_, conversion_, suffix_;  // literal text (%% undone) around the conversion
};

}  // namespace sortlast
