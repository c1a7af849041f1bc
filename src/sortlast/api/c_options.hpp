// The C API's options object (sl_options of include/sortlast/sortlast.h), shared by the
// compositor's functions (c_api.cpp) and the renderer's (c_renderer.cpp).
#pragma once

#include <string>

#include "sortlast/sortlast.h"
#include "sortlast/sortlast.hpp"

struct sl_options {
  sortlast::api::Options options;
  std::string problem;  // the first setter's refusal, given by the compositor these options make
};
