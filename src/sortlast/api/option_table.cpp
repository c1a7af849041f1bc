// The compositing options' table (sortlast.hpp's options_table): one row per field of Options,
// its help and its check. The Renderer's table (settings_table.cpp) starts with these rows.
#include <string>
#include <vector>

#include "sortlast/api/setting_rows.hpp"
#include "sortlast/composite/method.hpp"

namespace sortlast::api {
namespace {

using rows::Row;
using O = Options;

constexpr const char* kParts[] = {"auto", "fixed", "content"};
constexpr const char* kRemainders[] = {"telescope", "fold"};
constexpr const char* kWires[] = {"native", "half", "rgba8"};
constexpr const char* kRoundings[] = {"nearest", "down"};
#define SORTLAST_WORDS(array) rows::listed<array, std::size(array)>, rows::one_of<array, std::size(array)>

void method_check(std::string_view value, std::string_view spelled) {
  try {
    (void)parse_method(value);
  } catch (const std::exception& e) {
    throw Error(std::string(spelled) + ": " + e.what());
  }
}
void radix_check(double v, std::string_view spelled) { rows::require(v >= 1, spelled, "takes positive factors"); }
void unit_check(double v, std::string_view spelled) { rows::require(v >= 0 && v <= 1, spelled, "takes values in 0..1"); }

const std::vector<Row<O>>& table() {
  using T = SettingType;
  static const std::vector<Row<O>> rows = {
      {{"method", T::word, "compositing method: a schedule and an encoding", true, true},
       &O::method, all_method_names, method_check},
      {{"parts", T::word,
        "radixk and direct: the part of a round each rank keeps: fixed, content (the part its pixels cover most) or "
        "auto (content unless the encoding is full)",
        true, true},
       &O::parts, SORTLAST_WORDS(kParts)},
      {{"remainder", T::word, "how bs, bsi and bsir run on a process count that is not a power of two", true, true},
       &O::remainder, SORTLAST_WORDS(kRemainders)},
      {{"radix", T::integers, "radixk: the k of each round, multiplying to the number of ranks (empty: from P)", true,
        true},
       &O::radix, nullptr, nullptr, radix_check},
      {{"wire", T::word, "pixels on the wire: native, half or rgba8 (compositing stays in the format)", true, true},
       &O::wire, SORTLAST_WORDS(kWires)},
      {{"rounding", T::word, "how over rounds 8-bit pixels: nearest, or down (as compositors that truncate do)", true,
        true},
       &O::rounding, SORTLAST_WORDS(kRoundings)},
      {{"background", T::numbers, "premultiplied channel values in 0..1 composited behind the result (empty: none)",
        true, true},
       &O::background, nullptr, nullptr, unit_check},
  };
  return rows;
}
#undef SORTLAST_WORDS

const Row<O>& row(std::string_view name) {
  if (const Row<O>* r = rows::find<O>(table(), name)) return *r;
  throw Error("unknown option '" + std::string(name) + "'");
}

}  // namespace

std::span<const SettingInfo> options_table() {
  static const std::vector<SettingInfo> infos = [] {
    std::vector<SettingInfo> v;
    for (const Row<O>& r : table()) v.push_back(r.info);
    return v;
  }();
  return infos;
}

std::vector<std::string> option_choices(std::string_view name) {
  const Row<O>& r = row(name);
  return r.choices ? r.choices() : std::vector<std::string>{};
}

std::string option_text(const Options& o, std::string_view name) { return rows::text_of(row(name), o); }

void set_option(Options& o, std::string_view name, std::string_view text, std::string_view spelled) {
  rows::set_from_text(row(name), o, text, spelled);
}

}  // namespace sortlast::api
