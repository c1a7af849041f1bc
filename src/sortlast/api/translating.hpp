// What the public C++ API does with the internal layers' exceptions: one helper for every call.
#pragma once

#include <exception>
#include <utility>

#include "sortlast/sortlast.hpp"

namespace sortlast::api {

// Runs `f`, turning any exception other than Error into an Error with the same message.
template <class F>
decltype(auto) translating(F&& f) {
  try {
    return std::forward<F>(f)();
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(e.what());
  }
}

}  // namespace sortlast::api
