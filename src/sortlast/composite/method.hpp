// A compositing method is a schedule (who exchanges which part of the image with whom, stage by
// stage) plus an encoding (how the pixels of a part travel). The paper's four methods are points
// of that product; `serial` is the reference that gathers every image on rank 0.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace sortlast {

enum class ScheduleKind {
  halves,       // `bs`: binary-swap, the owned rectangle split in two halves at every stage
  interleaved,  // `bsi`: binary-swap over interleaved pixels (static load balance)
  radix_k,      // `radixk`: rounds of k partners, each owning 1/k of the group's rectangle
  direct,       // `direct`: direct-send, one round in which every rank owns 1/P of the image
};

enum class EncodingKind {
  full,            // every pixel of the region
  rect,            // the bounding rectangle of the non-blank pixels, then every pixel inside it
  run_length,      // blank/non-blank run lengths, then the non-blank pixels
  rect_run_length,  // bounding rectangle, then run lengths inside it, then the non-blank pixels
  adaptive          // `auto`: per message the smaller of rect and rect_run_length
};

// How pixels travel: as the compositing format itself, or narrower (compositing stays in the
// compositing format; only the wire is narrowed, and its rounding is the price).
enum class WireFormat {
  native,  // the compositing pixel as it is
  half,    // 16-bit IEEE half floats per channel
  rgba8,   // 8-bit channels (for GA images too: intensity and opacity as 8 bits)
};

struct Method {
  bool serial = false;
  ScheduleKind schedule = ScheduleKind::halves;
  EncodingKind encoding = EncodingKind::full;
  friend bool operator==(const Method&, const Method&) = default;
};

// Accepts the paper's names (bs, bsbr, bslc, bsbrc), `serial`, and `<schedule>-<encoding>` with
// schedules bs, bsi, radixk, direct and encodings full, br, rle, brc, auto. A bare schedule name
// (radixk, direct) means its `full` encoding. Throws std::invalid_argument otherwise.
Method parse_method(std::string_view name);

// The canonical name: the paper's name where there is one (bs, bsbr, bslc, bsbrc), else the
// `<schedule>-<encoding>` form.
std::string method_name(const Method& method);

std::string_view encoding_name(EncodingKind encoding);
std::string_view schedule_name(ScheduleKind schedule);

// Every method name parse_method accepts in canonical form: serial, the paper's four, then each
// other schedule x encoding.
std::vector<std::string> all_method_names();

std::string_view wire_format_name(WireFormat wire);
WireFormat parse_wire_format(std::string_view name);  // native, half, rgba8; throws otherwise

}  // namespace sortlast
