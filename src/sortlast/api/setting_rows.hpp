// The machinery of the option tables (option_table.cpp over Options, settings_table.cpp over
// RenderSettings): a row ties a name, help and check to a field, and reads and writes the field
// as text, the one form that every front end (flags, C strings, Python values, JSON) turns into.
#pragma once

#include <charconv>
#include <cmath>
#include <iterator>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include "sortlast/sortlast.hpp"

namespace sortlast::api::rows {

// Throws Error "<spelled> <what>" unless `ok`.
inline void require(bool ok, std::string_view spelled, const std::string& what) {
  if (!ok) throw Error(std::string(spelled) + " " + what);
}

// Checks of a value alone; checks across fields belong to the layer that uses them.
using WordCheck = void (*)(std::string_view value, std::string_view spelled);
using NumberCheck = void (*)(double value, std::string_view spelled);
// A check of a whole list of numbers (its length, its order), after each value passed its own.
using ListCheck = void (*)(const std::vector<double>& values, std::string_view spelled);

// One row of a table over the fields of S.
template <class S>
struct Row {
  using Field = std::variant<std::string S::*, int S::*, double S::*, bool S::*, std::vector<int> S::*,
                             std::vector<double> S::*>;
  SettingInfo info;
  Field field;
  std::vector<std::string> (*choices)() = nullptr;
  WordCheck word_check = nullptr;
  NumberCheck number_check = nullptr;
  ListCheck list_check = nullptr;
};

// A fixed list of words: its choices, and the check that a value is one of them.
template <const char* const* words, std::size_t count>
std::vector<std::string> listed() {
  return {words, words + count};
}
template <const char* const* words, std::size_t count>
void one_of(std::string_view value, std::string_view spelled) {
  std::string list;
  for (std::size_t i = 0; i < count; ++i) {
    if (value == words[i]) return;
    list += (i == 0 ? "" : i + 1 == count ? " or " : ", ") + std::string(words[i]);
  }
  throw Error(std::string(spelled) + " must be " + list + ", not '" + std::string(value) + "'");
}

// The shortest text of `v` that reads back equal.
inline std::string number_text(double v) {
  char buffer[32];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof buffer, v);
  return error == std::errc{} ? std::string(buffer, end) : std::to_string(v);
}

template <class V>
V number_of(std::string_view text, std::string_view spelled) {
  V v{};
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), v);
  bool ok = !text.empty() && error == std::errc{} && end == text.data() + text.size();
  if constexpr (std::is_floating_point_v<V>) ok = ok && std::isfinite(v);
  require(ok, spelled,
          std::string(std::is_integral_v<V> ? "takes an integer" : "takes a number") + ", not '" + std::string(text) + "'");
  return v;
}

inline bool flag_of(std::string_view text, std::string_view spelled) {
  for (const char* yes : {"true", "1", "yes", "on"})
    if (text == yes) return true;
  for (const char* no : {"false", "0", "no", "off"})
    if (text == no) return false;
  throw Error(std::string(spelled) + " takes true or false, not '" + std::string(text) + "'");
}

// The comma-separated items of `text` ("" is none).
inline std::vector<std::string_view> items_of(std::string_view text) {
  std::vector<std::string_view> items;
  while (!text.empty()) {
    const std::size_t comma = text.find(',');
    items.push_back(text.substr(0, comma));
    if (comma == std::string_view::npos) break;
    text.remove_prefix(comma + 1);
  }
  return items;
}

// The row called `name` of `table`, or null.
template <class S>
const Row<S>* find(std::span<const Row<S>> table, std::string_view name) {
  for (const Row<S>& r : table)
    if (r.info.name == name) return &r;
  return nullptr;
}

// The field of `row` in `s` as text.
template <class S>
std::string text_of(const Row<S>& row, const S& s) {
  return std::visit(
      [&](auto field) -> std::string {
        const auto& v = s.*field;
        using V = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<V, std::string>) {
          return v;
        } else if constexpr (std::is_same_v<V, bool>) {
          return v ? "true" : "false";
        } else if constexpr (std::is_same_v<V, int>) {
          return std::to_string(v);
        } else if constexpr (std::is_same_v<V, double>) {
          return number_text(v);
        } else {
          std::string out;
          for (std::size_t i = 0; i < v.size(); ++i) out += (i ? "," : "") + number_text(static_cast<double>(v[i]));
          return out;
        }
      },
      row.field);
}

// A value of type V read from `text` and checked by `row`.
template <class V, class S>
V checked_value(const Row<S>& row, std::string_view text, std::string_view spelled) {
  if constexpr (std::is_same_v<V, std::string>) {
    if (row.word_check) row.word_check(text, spelled);
    return std::string(text);
  } else if constexpr (std::is_same_v<V, bool>) {
    return flag_of(text, spelled);
  } else if constexpr (std::is_arithmetic_v<V>) {
    const V x = number_of<V>(text, spelled);
    try {
      if (row.number_check) row.number_check(static_cast<double>(x), spelled);
    } catch (const Error& e) {
      throw Error(std::string(e.what()) + ", not " + std::string(text));
    }
    return x;
  } else {
    V values;
    for (std::string_view item : items_of(text)) values.push_back(checked_value<typename V::value_type>(row, item, spelled));
    if constexpr (std::is_same_v<V, std::vector<double>>)
      if (row.list_check) row.list_check(values, spelled);
    return values;
  }
}

// Sets the field of `row` in `s` from `text`.
template <class S>
void set_from_text(const Row<S>& row, S& s, std::string_view text, std::string_view spelled) {
  if (spelled.empty()) spelled = row.info.name;
  std::visit(
      [&](auto field) {
        using V = std::decay_t<decltype(s.*field)>;
        s.*field = checked_value<V>(row, text, spelled);
      },
      row.field);
}

}  // namespace sortlast::api::rows
