// A compositing method is a schedule (who exchanges which part of the image with whom, stage by
// stage) plus an encoding (how the pixels of a part travel). The paper's four methods are points
// of that product; `serial` is the reference that gathers every image on rank 0.
#pragma once

#include <string>
#include <string_view>

namespace sortlast {

enum class ScheduleKind {
  halves,       // binary-swap: split the owned rectangle in two halves at every stage
  interleaved,  // binary-swap over interleaved pixels (static load balance)
};

enum class EncodingKind {
  full,            // every pixel of the region
  rect,            // the bounding rectangle of the non-blank pixels, then every pixel inside it
  run_length,      // blank/non-blank run lengths, then the non-blank pixels
  rect_run_length  // bounding rectangle, then run lengths inside it, then the non-blank pixels
};

struct Method {
  bool serial = false;
  ScheduleKind schedule = ScheduleKind::halves;
  EncodingKind encoding = EncodingKind::full;
  friend bool operator==(const Method&, const Method&) = default;
};

// Accepts the paper's names (bs, bsbr, bslc, bsbrc), `serial`, and `<schedule>-<encoding>` with
// schedules bs, bsi and encodings full, br, rle, brc. Throws std::invalid_argument otherwise.
Method parse_method(std::string_view name);

// The canonical name: the paper's name where there is one (bs, bsbr, bslc, bsbrc), else the
// `<schedule>-<encoding>` form.
std::string method_name(const Method& method);

std::string_view encoding_name(EncodingKind encoding);
std::string_view schedule_name(ScheduleKind schedule);

}  // namespace sortlast
