// What the public C++ API does with the internal layers' exceptions, and with its compositing
// options: one helper each for every call.
#pragma once

#include <exception>
#include <utility>

#include "sortlast/composite/compositor.hpp"
#include "sortlast/composite/method.hpp"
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

// The internal compositing options of `options`: method, parts, remainder, wire format and radix (the
// operator is the caller's, from its pixel type). Throws Error for an unknown name (through the
// parsers' std::invalid_argument, see translating) or a radix without a radixk method.
inline CompositeOptions compositing_options(const Options& options) {
  CompositeOptions o{parse_method(options.method)};
  o.remainder = parse_remainder(options.remainder);
  o.wire = parse_wire_format(options.wire);
  o.parts = parse_part_choice(options.parts);
  if (!options.radix.empty() && o.method.schedule != ScheduleKind::radix_k)
    throw Error("a radix is for the radixk methods, not for method '" + method_name(o.method) + "'");
  o.radix = options.radix;
  return o;
}

}  // namespace sortlast::api
