#include "sortlast/composite/method.hpp"

#include <array>
#include <stdexcept>

namespace sortlast {
namespace {

struct Alias {
  std::string_view name;
  ScheduleKind schedule;
  EncodingKind encoding;
};

constexpr std::array<Alias, 4> kPaperNames{{
    {"bs", ScheduleKind::halves, EncodingKind::full},
    {"bsbr", ScheduleKind::halves, EncodingKind::rect},
    {"bslc", ScheduleKind::interleaved, EncodingKind::run_length},
    {"bsbrc", ScheduleKind::halves, EncodingKind::rect_run_length},
}};

constexpr std::array<ScheduleKind, 2> kSchedules{ScheduleKind::halves, ScheduleKind::interleaved};
constexpr std::array<EncodingKind, 4> kEncodings{EncodingKind::full, EncodingKind::rect, EncodingKind::run_length,
                                                 EncodingKind::rect_run_length};

}  // namespace

std::string_view schedule_name(ScheduleKind schedule) {
  switch (schedule) {
    case ScheduleKind::halves: return "bs";
    case ScheduleKind::interleaved: return "bsi";
  }
  return "?";
}

std::string_view encoding_name(EncodingKind encoding) {
  switch (encoding) {
    case EncodingKind::full: return "full";
    case EncodingKind::rect: return "br";
    case EncodingKind::run_length: return "rle";
    case EncodingKind::rect_run_length: return "brc";
  }
  return "?";
}

Method parse_method(std::string_view name) {
  if (name == "serial") return Method{true, ScheduleKind::halves, EncodingKind::full};
  for (const Alias& a : kPaperNames)
    if (a.name == name) return Method{false, a.schedule, a.encoding};
  for (ScheduleKind s : kSchedules)
    for (EncodingKind e : kEncodings)
      if (name == std::string(schedule_name(s)) + "-" + std::string(encoding_name(e))) return Method{false, s, e};
  throw std::invalid_argument("unknown method '" + std::string(name) +
                              "' (expected serial, bs, bsbr, bslc, bsbrc, or <bs|bsi>-<full|br|rle|brc>)");
}

std::string method_name(const Method& method) {
  if (method.serial) return "serial";
  for (const Alias& a : kPaperNames)
    if (a.schedule == method.schedule && a.encoding == method.encoding) return std::string(a.name);
  return std::string(schedule_name(method.schedule)) + "-" + std::string(encoding_name(method.encoding));
}

}  // namespace sortlast
