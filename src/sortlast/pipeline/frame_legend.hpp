// The colour legend of a run's frames (--legend, RenderSettings::legend): what it shows, from the
// transfer function, the value range it spans and the volume's name.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "sortlast/annotate/legend.hpp"
#include "sortlast/partition/brick.hpp"
#include "sortlast/render/transfer_function.hpp"

namespace sortlast {

// The range a run's transfer function spans: `range` (lo, hi) when given, else the volume's values.
std::array<double, 2> transfer_range(const std::vector<double>& range, const VolumeInfo& info);

// The legend of `tf` over `range`, titled `title` (empty: none), with the transfer function's NaN colour.
LegendSpec frame_legend(const TransferFunction& tf, const std::array<double, 2>& range, const std::string& title);

// The title a volume's legend takes: the array's name when one was chosen, else the volume's
// name without its folder and extension ("ct-head", "step_0003").
std::string legend_title(const VolumeInfo& info, const std::string& array);

}  // namespace sortlast
