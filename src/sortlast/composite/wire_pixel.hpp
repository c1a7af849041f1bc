// The wire pixel type for a compositing pixel type and a WireFormat, and a visitor that reaches
// templated code with it.
#pragma once

#include <stdexcept>
#include <string>

#include "sortlast/composite/method.hpp"
#include "sortlast/image/half.hpp"
#include "sortlast/image/pixel.hpp"

namespace sortlast {

// Calls f(W{}) with the wire pixel of P for `wire`. Throws std::invalid_argument for a wire
// format wider than P (half floats for 8-bit pixels), and for any narrow wire format with depth
// pixels (a rounded depth could change which fragment is nearest).
template <class P, class F>
decltype(auto) visit_wire(WireFormat wire, F&& f) {
  constexpr int n = P::channels;
  using Channel = typename P::channel_type;
  if (operator_of<P> == Operator::depth && wire != WireFormat::native)
    throw std::invalid_argument("wire format '" + std::string(wire_format_name(wire)) + "' would round the depth of " +
                                std::string(format_name(FormatOf<P>::value)) +
                                " pixels: depth compositing sends them as they are (wire format native)");
  switch (wire) {
    case WireFormat::native: return f(P{});
    case WireFormat::rgba8: return f(Pixel<std::uint8_t, n>{});
    case WireFormat::half:
      if constexpr (std::is_same_v<Channel, std::uint8_t>) {
        throw std::invalid_argument("wire format 'half' is wider than the 8-bit pixels it would carry");
      } else {
        return f(Pixel<Half, n>{});
      }
    case WireFormat::count: throw std::invalid_argument("not a wire format");
  }
  return f(P{});
}

}  // namespace sortlast
