// A settings table of the library (sortlast.hpp's options_table or render.hpp's
// settings_table) as Python dicts, for sortlast/_settings.py: both extension modules use it.
#pragma once

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <span>
#include <string>
#include <vector>

#include <sortlast/sortlast.hpp>

namespace sortlast_python {

// [{"name", "type", "help", "compositing", "per_frame", "choices"}] of `rows`, with the choices
// that `choices(name)` gives.
template <class Choices>
pybind11::list table_of(std::span<const sortlast::api::SettingInfo> rows, Choices choices) {
  static const char* const kTypes[] = {"word", "integer", "number", "flag", "integers", "numbers"};
  pybind11::list out;
  for (const sortlast::api::SettingInfo& info : rows) {
    pybind11::dict row;
    row["name"] = std::string(info.name);
    row["type"] = kTypes[static_cast<int>(info.type)];
    row["help"] = std::string(info.help);
    row["compositing"] = info.compositing;
    row["per_frame"] = info.per_frame;
    row["choices"] = choices(info.name);
    out.append(row);
  }
  return out;
}

}  // namespace sortlast_python
