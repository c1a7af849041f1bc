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
    {"bslc", ScheduleKind::interleaved_rows, EncodingKind::run_length},
    {"bsbrc", ScheduleKind::halves, EncodingKind::rect_run_length},
}};

std::string composed_name(const ScheduleTraits& s, const EncodingTraits& e) {
  return std::string(s.name) + "-" + std::string(e.name);
}

// The names of a table's rows, separated by `separator` and the last two by `last_separator`.
template <class Table>
std::string listed(const Table& table, std::string_view separator, std::string_view last_separator) {
  std::string out;
  for (std::size_t i = 0; i < table.size(); ++i) {
    if (i > 0) out += i + 1 == table.size() ? last_separator : separator;
    out += table[i].name;
  }
  return out;
}

}  // namespace

Method parse_method(std::string_view name) {
  if (name == "serial") return Method{true, ScheduleKind::halves, EncodingKind::full};
  for (const Alias& a : kPaperNames)
    if (a.name == name) return Method{false, a.schedule, a.encoding};
  for (const ScheduleTraits& s : kScheduleTraits) {
    if (name == s.name) return Method{false, s.kind, EncodingKind::full};
    for (const EncodingTraits& e : kEncodingTraits)
      if (name == composed_name(s, e)) return Method{false, s.kind, e.kind};
  }
  throw std::invalid_argument("unknown method '" + std::string(name) + "' (expected " + method_choices() + ")");
}

std::string method_choices() {
  return "serial, " + listed(kPaperNames, ", ", ", ") + ", or <" + listed(kScheduleTraits, "|", "|") + ">-<" +
         listed(kEncodingTraits, "|", "|") + ">";
}

std::string method_name(const Method& method) {
  if (method.serial) return "serial";
  for (const Alias& a : kPaperNames)
    if (a.schedule == method.schedule && a.encoding == method.encoding) return std::string(a.name);
  return composed_name(traits(method.schedule), traits(method.encoding));
}

std::vector<std::string> all_method_names() {
  std::vector<std::string> names{"serial"};
  for (const Alias& a : kPaperNames) names.emplace_back(a.name);
  for (const ScheduleTraits& s : kScheduleTraits)
    for (const EncodingTraits& e : kEncodingTraits) {
      const std::string name = method_name(Method{false, s.kind, e.kind});
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
  return names;
}

WireFormat parse_wire_format(std::string_view name) {
  for (const WireFormatTraits& w : kWireFormatTraits)
    if (w.name == name) return w.format;
  throw std::invalid_argument("unknown wire format '" + std::string(name) + "' (expected " +
                              listed(kWireFormatTraits, ", ", " or ") + ")");
}

}  // namespace sortlast
