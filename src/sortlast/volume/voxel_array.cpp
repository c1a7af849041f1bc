#include "sortlast/volume/voxel_array.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

namespace sortlast {

namespace {

template <class T>
constexpr VoxelType type_of() {
  if constexpr (std::is_same_v<T, std::uint8_t>) return VoxelType::uint8;
  else if constexpr (std::is_same_v<T, std::int8_t>) return VoxelType::int8;
  else if constexpr (std::is_same_v<T, std::uint16_t>) return VoxelType::uint16;
  else if constexpr (std::is_same_v<T, std::int16_t>) return VoxelType::int16;
  else return VoxelType::float32;
}

// Every value of the integer type T, scaled, is finite in float.
template <class T>
bool scaled_range_fits(const VoxelScaling& s) {
  constexpr double top = std::numeric_limits<float>::max();
  const double a = static_cast<double>(std::numeric_limits<T>::lowest()) * s.slope + s.intercept;
  const double b = static_cast<double>(std::numeric_limits<T>::max()) * s.slope + s.intercept;
  return std::isfinite(a) && std::isfinite(b) && std::fabs(a) <= top && std::fabs(b) <= top;
}

template <class T>
float scaled(T stored, const VoxelScaling& s) {
  if (s.identity()) return static_cast<float>(stored);
  return static_cast<float>(static_cast<double>(stored) * s.slope + s.intercept);
}

}  // namespace

VoxelType stored_voxel_type(VoxelType file_type, const VoxelScaling& scaling) {
  switch (file_type) {
    case VoxelType::uint8: return scaled_range_fits<std::uint8_t>(scaling) ? file_type : VoxelType::float32;
    case VoxelType::int8: return scaled_range_fits<std::int8_t>(scaling) ? file_type : VoxelType::float32;
    case VoxelType::uint16: return scaled_range_fits<std::uint16_t>(scaling) ? file_type : VoxelType::float32;
    case VoxelType::int16: return scaled_range_fits<std::int16_t>(scaling) ? file_type : VoxelType::float32;
    case VoxelType::uint32:
    case VoxelType::int32:
    case VoxelType::float32:
    case VoxelType::float64: return VoxelType::float32;
  }
  return VoxelType::float32;
}

VoxelArray VoxelArray::zeros(VoxelType file_type, std::int64_t count, const VoxelScaling& scaling) {
  VoxelArray a;
  const auto n = static_cast<std::size_t>(count);
  switch (stored_voxel_type(file_type, scaling)) {
    case VoxelType::uint8: a.storage_ = std::vector<std::uint8_t>(n); break;
    case VoxelType::int8: a.storage_ = std::vector<std::int8_t>(n); break;
    case VoxelType::uint16: a.storage_ = std::vector<std::uint16_t>(n); break;
    case VoxelType::int16: a.storage_ = std::vector<std::int16_t>(n); break;
    default: a.storage_ = std::vector<float>(n); break;
  }
  if (a.stored_type() != VoxelType::float32) a.scaling_ = scaling;
  return a;
}

VoxelType VoxelArray::stored_type() const {
  return visit([](auto v) { return type_of<std::remove_const_t<typename decltype(v)::element_type>>(); });
}

std::int64_t VoxelArray::size() const {
  return visit([](auto v) { return static_cast<std::int64_t>(v.size()); });
}

float VoxelArray::value(std::int64_t i) const {
  return visit([&](auto v) { return scaled(v[static_cast<std::size_t>(i)], scaling_); });
}

std::vector<float> VoxelArray::to_floats() const {
  return visit([&](auto v) {
    std::vector<float> out(v.size());
    std::transform(v.begin(), v.end(), out.begin(), [&](auto x) { return scaled(x, scaling_); });
    return out;
  });
}

void scale_in_place(std::span<float> values, const VoxelScaling& scaling) {
  if (scaling.identity()) return;
  constexpr double top = std::numeric_limits<float>::max();
  for (float& v : values) {
    const double y = static_cast<double>(v) * scaling.slope + scaling.intercept;
    if (std::isnan(y)) v = std::numeric_limits<float>::quiet_NaN();
    else if (std::fabs(y) > top) v = y > 0 ? std::numeric_limits<float>::infinity() : -std::numeric_limits<float>::infinity();
    else v = static_cast<float>(y);
  }
}

void decode_voxels_into(std::span<const std::byte> bytes, VoxelType type, Endian endian,
                        const VoxelScaling& file_scaling, VoxelArray& out, std::int64_t first) {
  const auto count = static_cast<std::int64_t>(bytes.size() / voxel_bytes(type));
  if (first < 0 || first + count > out.size()) throw std::logic_error("decode_voxels_into: past the end of the array");
  if (stored_voxel_type(type, file_scaling) != out.stored_type())
    throw std::logic_error("decode_voxels_into: the array does not store this file type");
  out.visit([&](auto v) {
    using T = typename decltype(v)::element_type;
    T* dst = v.data() + first;
    if constexpr (std::is_same_v<T, float>) {
      decode_voxels_into(bytes, type, endian, dst);
      scale_in_place(std::span(dst, static_cast<std::size_t>(count)), file_scaling);
    } else {
      std::memcpy(dst, bytes.data(), static_cast<std::size_t>(count) * sizeof(T));
      const bool swap = sizeof(T) > 1 && (endian == Endian::big) != (std::endian::native == std::endian::big);
      if constexpr (sizeof(T) == 2)
        if (swap)
          for (std::int64_t i = 0; i < count; ++i)
            {
            const auto u = std::bit_cast<std::uint16_t>(dst[i]);
            dst[i] = std::bit_cast<T>(static_cast<std::uint16_t>((u >> 8) | (u << 8)));
          }
    }
  });
}

}  // namespace sortlast
