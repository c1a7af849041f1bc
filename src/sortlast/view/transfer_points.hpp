// Between the page's transfer points ([value, r, g, b, opacity] in the volume's units) and the
// renderer's TransferFunction (separate opacity and colour curves, maybe normalized). Every rank
// applies a page's transfer request with these.
#pragma once

#include <string>
#include <vector>

#include "sortlast/render/transfer_function.hpp"
#include "sortlast/view/messages.hpp"
#include "sortlast/view/view_server.hpp"

namespace sortlast::view {

// The page's points for `tf` over a volume of values [vmin, vmax]: a point at every value where
// either curve has a control point (256 of them, evenly spread, when there are more), both
// curves evaluated there.
std::vector<TransferPoint> transfer_points(const TransferFunction& tf, double vmin, double vmax);

// `base` (its shading and opacity unit kept) with both curves replaced by `points`, in the
// volume's units.
TransferFunction with_transfer_points(TransferFunction base, const std::vector<TransferPoint>& points);

// The renderer's presets (render/transfer_function.hpp) as the page edits them, for a volume
// of values [vmin, vmax].
std::vector<TransferPreset> page_presets(double vmin, double vmax);

}  // namespace sortlast::view
