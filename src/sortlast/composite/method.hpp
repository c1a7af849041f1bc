// A compositing method is a schedule (who exchanges which part of the image with whom, stage by
// stage) plus an encoding (how the pixels of a part travel). The paper's four methods are points
// of that product; `serial` is the reference that gathers every image on rank 0.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "sortlast/encode/encoding_kind.hpp"
#include "sortlast/schedule/schedule_kind.hpp"

namespace sortlast {

struct Method {
  // The reference: no schedule's rounds, every image gathered to rank 0 (plan_for gives its plan).
  // Its schedule and encoding stay bs and full, so every question asked of the schedule's row
  // (parts by content, a radix) has the answer bs gives.
  bool serial = false;
  ScheduleKind schedule = ScheduleKind::halves;
  EncodingKind encoding = EncodingKind::full;
  friend bool operator==(const Method&, const Method&) = default;
};

// Accepts the paper's names (bs, bsbr, bslc, bsbrc), `serial`, and `<schedule>-<encoding>` with
// schedules bs, bsi, bsir, radixk, direct and encodings full, br, rle, brc, auto. A bare schedule name
// (radixk, direct) means its `full` encoding. Throws std::invalid_argument otherwise.
Method parse_method(std::string_view name);

// The canonical name: the paper's name where there is one (bs, bsbr, bslc, bsbrc), else the
// `<schedule>-<encoding>` form.
std::string method_name(const Method& method);

// The names parse_method accepts, as users read them: "serial, bs, bsbr, bslc, bsbrc, or
// <bs|bsi|...>-<full|br|...>", from the schedule and encoding tables.
std::string method_choices();

// Every method name parse_method accepts in canonical form: serial, the paper's four, then each
// other schedule x encoding, from the schedule and encoding tables.
std::vector<std::string> all_method_names();

WireFormat parse_wire_format(std::string_view name);  // native, half, rgba8; throws otherwise

}  // namespace sortlast
