#include "sortlast/pipeline/frame_legend.hpp"

#include <filesystem>

#include "sortlast/render/legend_colours.hpp"

namespace sortlast {

std::array<double, 2> transfer_range(const std::vector<double>& range, const VolumeInfo& info) {
  if (range.size() == 2) return {range[0], range[1]};
  return {static_cast<double>(info.min_value), static_cast<double>(info.max_value)};
}

LegendSpec frame_legend(const TransferFunction& tf, const std::array<double, 2>& range, const std::string& title) {
  LegendSpec spec;
  spec.lo = range[0];
  spec.hi = range[1];
  spec.colours = legend_colours(tf, spec.lo, spec.hi);
  spec.title = title;
  return spec;
}

std::string legend_title(const VolumeInfo& info, const std::string& array) {
  if (!array.empty()) return array;
  std::filesystem::path name(info.source);
  while (name.has_extension()) name = name.stem();  // step_0003.nii.gz -> step_0003
  return name.filename().string();
}

}  // namespace sortlast
