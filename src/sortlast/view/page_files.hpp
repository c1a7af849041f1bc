// The page's files (src/sortlast/view/page/), embedded into the program when it is built.
#pragma once

#include <span>
#include <string_view>

namespace sortlast::view {

struct PageFile {
  std::string_view name;          // as requested: "index.html", "viewer.js", ...
  std::string_view content_type;
  std::string_view body;
};

// Every file of the page, in no particular order.
std::span<const PageFile> page_files();

}  // namespace sortlast::view
