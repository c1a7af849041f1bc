// The colours a transfer function gives over a value range, sampled for the colour legend
// (annotate/legend.hpp's LegendSpec::colours), which knows nothing of transfer functions.
#pragma once

#include <array>
#include <vector>

#include "sortlast/render/transfer_function.hpp"

namespace sortlast {

// `samples` (>= 2) unpremultiplied RGBA colours of `tf`, evenly spaced over [lo, hi], the first at
// lo and the last at hi. [lo, hi] is also the range a "normalized" tf is scaled to (the data's,
// or --range). Throws std::invalid_argument for fewer than 2 samples or lo, hi not finite.
std::vector<std::array<float, 4>> legend_colours(const TransferFunction& tf, double lo, double hi, int samples = 256);

}  // namespace sortlast
