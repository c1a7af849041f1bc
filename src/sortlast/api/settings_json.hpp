// The settings of a table as JSON, typed by their rows (words as strings, numbers, flags as
// booleans, lists as arrays), and back: for the statistics files and the viewer's messages.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "sortlast/api/setting_rows.hpp"
#include "sortlast/render.hpp"

namespace sortlast::api {

// The value of setting `name` of `s` as JSON.
inline nlohmann::json setting_json(const RenderSettings& s, const SettingInfo& info) {
  const std::string text = setting_text(s, info.name);
  switch (info.type) {
    case SettingType::word: return text;
    case SettingType::flag: return text == "true";
    case SettingType::integer: return std::stoll(text);
    case SettingType::number: return std::stod(text);
    case SettingType::integers:
    case SettingType::numbers: {
      nlohmann::json list = nlohmann::json::array();
      std::size_t at = 0;
      while (at < text.size()) {
        const std::size_t comma = std::min(text.find(',', at), text.size());
        const std::string item = text.substr(at, comma - at);
        if (info.type == SettingType::integers) list.push_back(std::stoll(item));
        else list.push_back(std::stod(item));
        at = comma + 1;
      }
      return list;
    }
  }
  return text;
}

// Every setting of `s` as one JSON object, by name.
inline nlohmann::json settings_json(const RenderSettings& s) {
  nlohmann::json out = nlohmann::json::object();
  for (const SettingInfo& info : settings_table()) out[std::string(info.name)] = setting_json(s, info);
  return out;
}

// The text set_setting takes for a JSON `value` of the type of `info`, or "" with `error` set
// to why it is not one ("method must be a string").
inline std::string setting_text_of_json(const SettingInfo& info, const nlohmann::json& value, std::string& error) {
  const auto fail = [&](const char* what) {
    error = std::string(info.name) + " must be " + what;
    return std::string();
  };
  switch (info.type) {
    case SettingType::word:
      return value.is_string() ? value.get<std::string>() : fail("a string");
    case SettingType::flag:
      return value.is_boolean() ? (value.get<bool>() ? "true" : "false") : fail("true or false");
    case SettingType::integer:
      return value.is_number_integer() ? std::to_string(value.get<long long>()) : fail("an integer");
    case SettingType::number:
      return value.is_number() ? rows::number_text(value.get<double>()) : fail("a number");
    case SettingType::integers:
    case SettingType::numbers: {
      if (!value.is_array()) return fail("an array");
      std::string text;
      for (const nlohmann::json& v : value) {
        if (info.type == SettingType::integers ? !v.is_number_integer() : !v.is_number())
          return fail(info.type == SettingType::integers ? "an array of integers" : "an array of numbers");
        text += (text.empty() ? "" : ",") + (info.type == SettingType::integers ? std::to_string(v.get<long long>())
                                                                                 : rows::number_text(v.get<double>()));
      }
      return text;
    }
  }
  return fail("a value");
}

}  // namespace sortlast::api
