#include "sortlast/volume/voxel_type.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>
#include <stdexcept>

namespace sortlast {

std::size_t voxel_bytes(VoxelType type) {
  switch (type) {
    case VoxelType::uint8:
    case VoxelType::int8: return 1;
    case VoxelType::uint16:
    case VoxelType::int16: return 2;
    case VoxelType::uint32:
    case VoxelType::int32:
    case VoxelType::float32: return 4;
    case VoxelType::float64: return 8;
  }
  return 1;
}

std::string_view voxel_type_name(VoxelType type) {
  switch (type) {
    case VoxelType::uint8: return "uint8";
    case VoxelType::int8: return "int8";
    case VoxelType::uint16: return "uint16";
    case VoxelType::int16: return "int16";
    case VoxelType::uint32: return "uint32";
    case VoxelType::int32: return "int32";
    case VoxelType::float32: return "float32";
    case VoxelType::float64: return "float64";
  }
  return "?";
}

VoxelType parse_voxel_type(std::string_view name) {
  for (VoxelType t : {VoxelType::uint8, VoxelType::int8, VoxelType::uint16, VoxelType::int16,
                      VoxelType::uint32, VoxelType::int32, VoxelType::float32, VoxelType::float64})
    if (name == voxel_type_name(t)) return t;
  throw std::runtime_error("unknown voxel type \"" + std::string(name) +
                           "\" (known: uint8 int8 uint16 int16 uint32 int32 float32 float64)");
}

namespace {

template <class U>
U load(const std::byte* p, bool swap) {
  unsigned char b[sizeof(U)];
  std::memcpy(b, p, sizeof b);
  if (swap)
    for (std::size_t i = 0; i < sizeof b / 2; ++i) std::swap(b[i], b[sizeof b - 1 - i]);
  U u;
  std::memcpy(&u, b, sizeof u);
  return u;
}

template <class T, class U>
void decode(const std::byte* src, std::int64_t count, bool swap, float* out) {
  static_assert(sizeof(T) == sizeof(U));
  for (std::int64_t i = 0; i < count; ++i) {
    const U u = load<U>(src + i * static_cast<std::int64_t>(sizeof(U)), swap);
    const T t = std::bit_cast<T>(u);
    if constexpr (std::is_floating_point_v<T>) {
      // NaN stays NaN; infinities, and doubles beyond the float range, become infinities.
      if (std::isnan(t)) out[i] = std::numeric_limits<float>::quiet_NaN();
      else if (std::fabs(t) > T(std::numeric_limits<float>::max()))
        out[i] = t > 0 ? std::numeric_limits<float>::infinity() : -std::numeric_limits<float>::infinity();
      else out[i] = static_cast<float>(t);
    } else {
      out[i] = static_cast<float>(t);
    }
  }
}

}  // namespace

void decode_voxels_into(std::span<const std::byte> bytes, VoxelType type, Endian endian, float* out) {
  const auto count = static_cast<std::int64_t>(bytes.size() / voxel_bytes(type));
  const bool swap = (endian == Endian::big) != (std::endian::native == std::endian::big);
  const std::byte* s = bytes.data();
  float* o = out;
  switch (type) {
    case VoxelType::uint8: decode<std::uint8_t, std::uint8_t>(s, count, false, o); break;
    case VoxelType::int8: decode<std::int8_t, std::uint8_t>(s, count, false, o); break;
    case VoxelType::uint16: decode<std::uint16_t, std::uint16_t>(s, count, swap, o); break;
    case VoxelType::int16: decode<std::int16_t, std::uint16_t>(s, count, swap, o); break;
    case VoxelType::uint32: decode<std::uint32_t, std::uint32_t>(s, count, swap, o); break;
    case VoxelType::int32: decode<std::int32_t, std::uint32_t>(s, count, swap, o); break;
    case VoxelType::float32: decode<float, std::uint32_t>(s, count, swap, o); break;
    case VoxelType::float64: decode<double, std::uint64_t>(s, count, swap, o); break;
  }
}

}  // namespace sortlast
