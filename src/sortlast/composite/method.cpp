#include "sortlast/composite/method.hpp"

#include <algorithm>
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

constexpr std::array<ScheduleKind, 4> kSchedules{ScheduleKind::halves, ScheduleKind::interleaved, ScheduleKind::radix_k,
                                                 ScheduleKind::direct};
constexpr std::array<EncodingKind, 5> kEncodings{EncodingKind::full, EncodingKind::rect, EncodingKind::run_length,
                                                 EncodingKind::rect_run_length, EncodingKind::adaptive};

}  // namespace

std::string_view schedule_name(ScheduleKind schedule) {
  switch (schedule) {
    case ScheduleKind::halves: return "bs";
    case ScheduleKind::interleaved: return "bsi";
    case ScheduleKind::radix_k: return "radixk";
    case ScheduleKind::direct: return "direct";
  }
  return "?";
}

std::string_view encoding_name(EncodingKind encoding) {
  switch (encoding) {
    case EncodingKind::full: return "full";
    case EncodingKind::rect: return "br";
    case EncodingKind::run_length: return "rle";
    case EncodingKind::rect_run_length: return "brc";
    case EncodingKind::adaptive: return "auto";
  }
  return "?";
}

Method parse_method(std::string_view name) {
  if (name == "serial") return Method{true, ScheduleKind::halves, EncodingKind::full};
  for (const Alias& a : kPaperNames)
    if (a.name == name) return Method{false, a.schedule, a.encoding};
  for (ScheduleKind s : kSchedules) {
    if (name == schedule_name(s) && s != ScheduleKind::halves) return Method{false, s, EncodingKind::full};
    for (EncodingKind e : kEncodings)
      if (name == std::string(schedule_name(s)) + "-" + std::string(encoding_name(e))) return Method{false, s, e};
  }
  throw std::invalid_argument("unknown method '" + std::string(name) +
                              "' (expected serial, bs, bsbr, bslc, bsbrc, or <bs|bsi|radixk|direct>-<full|br|rle|brc|auto>)");
}

std::string method_name(const Method& method) {
  if (method.serial) return "serial";
  for (const Alias& a : kPaperNames)
    if (a.schedule == method.schedule && a.encoding == method.encoding) return std::string(a.name);
  return std::string(schedule_name(method.schedule)) + "-" + std::string(encoding_name(method.encoding));
}

std::vector<std::string> all_method_names() {
  std::vector<std::string> names{"serial"};
  for (const Alias& a : kPaperNames) names.emplace_back(a.name);
  for (ScheduleKind s : kSchedules)
    for (EncodingKind e : kEncodings) {
      const std::string name = method_name(Method{false, s, e});
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
  return names;
}

std::string_view wire_format_name(WireFormat wire) {
  switch (wire) {
    case WireFormat::native: return "native";
    case WireFormat::half: return "half";
    case WireFormat::rgba8: return "rgba8";
  }
  return "?";
}

WireFormat parse_wire_format(std::string_view name) {
  for (WireFormat w : {WireFormat::native, WireFormat::half, WireFormat::rgba8})
    if (wire_format_name(w) == name) return w;
  throw std::invalid_argument("unknown wire format '" + std::string(name) + "' (expected native, half or rgba8)");
}

}  // namespace sortlast
