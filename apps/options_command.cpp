// `sortlast options`: the settings table (api::settings_table) that every front end reads its
// options from, as text or as the Markdown table of docs/options.md.
#include <cstdio>
#include <memory>
#include <string>

#include "command.hpp"
#include "sortlast/render.hpp"

namespace sortlast::app {
namespace {

const char* type_word(api::SettingType type) {
  switch (type) {
    case api::SettingType::word: return "word";
    case api::SettingType::integer: return "integer";
    case api::SettingType::number: return "number";
    case api::SettingType::flag: return "flag";
    case api::SettingType::integers: return "integers";
    case api::SettingType::numbers: return "numbers";
  }
  return "?";
}

// The words of a row, or "" for a row that takes any value of its type; methods are many, so
// they are named by their pattern.
std::string choices_of(const api::SettingInfo& info) {
  if (info.name == "method") return "serial, bs, bsbr, bslc, bsbrc, <bs|bsi|bsir|radixk|direct>-<full|br|rle|brc|auto>";
  std::string out;
  for (const std::string& c : api::setting_choices(info.name)) out += (out.empty() ? "" : ", ") + c;
  return out;
}

// `text` with its pipes escaped, for a cell of a Markdown table.
std::string cell(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

// The Markdown table: one row per setting, with how each front end spells it.
std::string markdown_table() {
  const api::RenderSettings defaults;
  std::string out =
      "| name | flag | type | default | values | changes between frames | Compositor option | what it does |\n"
      "|---|---|---|---|---|---|---|---|\n";
  for (const api::SettingInfo& info : api::settings_table()) {
    std::string flag = "--" + std::string(info.name);
    for (char& c : flag)
      if (c == '_') c = '-';
    const std::string value = api::setting_text(defaults, info.name);
    out += "| `" + std::string(info.name) + "` | `" + flag + "` | " + type_word(info.type) + " | " +
           (value.empty() ? "(none)" : "`" + value + "`") + " | " + cell(choices_of(info)) + " | " +
           (info.per_frame ? "yes" : "no") + " | " + (info.compositing ? "yes" : "no") + " | " + std::string(info.help) +
           " |\n";
  }
  return out;
}

}  // namespace

void add_options_command(CLI::App& app, CommandRunner& runner) {
  auto markdown = std::make_shared<bool>(false);
  CLI::App* sub = app.add_subcommand("options", "list the settings every front end takes (docs/options.md)");
  sub->add_flag("--markdown", *markdown, "as the Markdown table of docs/options.md");
  sub->callback([markdown, &runner] {
    runner = [markdown](Communicator& comm) {
      if (comm.rank() != 0) return 0;
      if (*markdown) {
        std::fputs(markdown_table().c_str(), stdout);
        return 0;
      }
      const api::RenderSettings defaults;
      for (const api::SettingInfo& info : api::settings_table())
        std::printf("%-18s %-9s %-14s %s\n", std::string(info.name).c_str(), type_word(info.type),
                    ("=" + api::setting_text(defaults, info.name)).c_str(), std::string(info.help).c_str());
      return 0;
    };
  });
}

}  // namespace sortlast::app
