#include "sortlast/render/legend_colours.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace sortlast {

std::vector<std::array<float, 4>> legend_colours(const TransferFunction& tf, double lo, double hi, int samples) {
  if (samples < 2) throw std::invalid_argument("legend colours: " + std::to_string(samples) + " samples, need 2 or more");
  if (!std::isfinite(lo) || !std::isfinite(hi))
    throw std::invalid_argument("legend colours: range " + std::to_string(lo) + ", " + std::to_string(hi) +
                                " is not finite");
  std::vector<std::array<float, 4>> colours(static_cast<std::size_t>(samples));
  for (int i = 0; i < samples; ++i) {
    const double t = static_cast<double>(i) / (samples - 1);
    const std::array<double, 4> c = tf.evaluate(i + 1 == samples ? hi : lo + t * (hi - lo), lo, hi);
    for (std::size_t k = 0; k < 4; ++k) colours[static_cast<std::size_t>(i)][k] = static_cast<float>(c[k]);
  }
  return colours;
}

}  // namespace sortlast
