#include "sortlast/view/transfer_points.hpp"

#include <algorithm>

namespace sortlast::view {

std::vector<TransferPoint> transfer_points(const TransferFunction& tf, double vmin, double vmax) {
  std::vector<double> values;
  const double scale = tf.normalized ? vmax - vmin : 1, offset = tf.normalized ? vmin : 0;
  for (const auto& p : tf.opacity) values.push_back(offset + p[0] * scale);
  for (const auto& p : tf.color) values.push_back(offset + p[0] * scale);
  std::sort(values.begin(), values.end());
  values.erase(std::unique(values.begin(), values.end()), values.end());
  if (values.size() > kMaxTransferPoints) {  // evenly spread, both ends kept (a sampled ParaView preset)
    std::vector<double> kept;
    for (std::size_t i = 0; i < kMaxTransferPoints; ++i)
      kept.push_back(values[i * (values.size() - 1) / (kMaxTransferPoints - 1)]);
    values = kept;
  }
  std::vector<TransferPoint> points;
  for (const double v : values) {
    const auto c = tf.evaluate(v, vmin, vmax);
    points.push_back({v, std::clamp(c[0], 0.0, 1.0), std::clamp(c[1], 0.0, 1.0), std::clamp(c[2], 0.0, 1.0),
                      std::clamp(c[3], 0.0, 1.0)});
  }
  return points;
}

TransferFunction with_transfer_points(TransferFunction base, const std::vector<TransferPoint>& points) {
  base.normalized = false;
  base.opacity.clear();
  base.color.clear();
  for (const auto& p : points) {
    base.opacity.push_back({p.value, p.opacity});
    base.color.push_back({p.value, p.r, p.g, p.b});
  }
  return base;
}

std::vector<TransferPreset> page_presets(double vmin, double vmax) {
  std::vector<TransferPreset> presets;
  for (const auto& name : transfer_presets()) {
    const TransferFunction tf = parse_transfer_function(transfer_function_text(name), "preset " + name);
    presets.push_back({name, transfer_points(tf, vmin, vmax), tf.normalized});
  }
  return presets;
}

}  // namespace sortlast::view
