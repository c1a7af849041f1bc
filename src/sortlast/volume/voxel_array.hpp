// Voxel values as a rank keeps them in memory: in the file's own type where that is compact
// (8- and 16-bit integers: 1 or 2 bytes a voxel) and as float32 otherwise, with the file's
// linear scaling (value = stored * slope + intercept) kept beside the stored values instead of
// applied to each of them.
//
// What a caller may rely on: value(i) and to_floats() give exactly the float32 values that
// decode_layout_voxels gives for the same file bytes, so that code reading the compact values
// and code reading decoded floats see the same volume.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <type_traits>
#include <variant>
#include <vector>

#include "sortlast/volume/voxel_type.hpp"

namespace sortlast {

// The C++ types voxels are stored as.
template <class T>
concept StoredVoxel = std::is_same_v<T, std::uint8_t> || std::is_same_v<T, std::int8_t> ||
                      std::is_same_v<T, std::uint16_t> || std::is_same_v<T, std::int16_t> ||
                      std::is_same_v<T, float>;

// value = stored * slope + intercept; the identity unless a file says otherwise (NIfTI scl_*).
struct VoxelScaling {
  double slope = 1, intercept = 0;
  bool identity() const { return slope == 1.0 && intercept == 0.0; }
};

// The type a file's voxels of `file_type` with `scaling` are stored as: the file type itself for
// (u)int8 and (u)int16 when every scaled value of the type fits in a float, float32 otherwise.
VoxelType stored_voxel_type(VoxelType file_type, const VoxelScaling& scaling = {});

class VoxelArray {
 public:
  using Storage = std::variant<std::vector<std::uint8_t>, std::vector<std::int8_t>, std::vector<std::uint16_t>,
                               std::vector<std::int16_t>, std::vector<float>>;

  // No voxels, stored as float32.
  VoxelArray() = default;
  // Stored values as given, whose values are stored * scaling.slope + scaling.intercept. Float
  // values are taken as values: a scaling other than the identity throws std::invalid_argument.
  template <StoredVoxel T>
  explicit VoxelArray(std::vector<T> stored, const VoxelScaling& scaling = {})
      : storage_(std::move(stored)), scaling_(scaling) {
    if (std::is_same_v<T, float> && !scaling.identity())
      throw std::invalid_argument("VoxelArray: float voxels carry their values, not a scaling");
  }
  // `count` voxels of value 0 stored as stored_voxel_type(file_type, scaling); integer storage
  // keeps `scaling`, float storage holds values with the scaling already applied.
  static VoxelArray zeros(VoxelType file_type, std::int64_t count, const VoxelScaling& scaling = {});

  // uint8, int8, uint16, int16 or float32.
  VoxelType stored_type() const;
  std::int64_t size() const;
  std::size_t bytes_per_voxel() const { return voxel_bytes(stored_type()); }
  std::int64_t bytes() const { return size() * static_cast<std::int64_t>(bytes_per_voxel()); }
  // What the stored values are multiplied by and offset by to give values (the identity for
  // float storage made from a file, whose scaling is applied while decoding).
  const VoxelScaling& scaling() const { return scaling_; }

  // Voxel i in the file's units (no bounds check), and all of them.
  float value(std::int64_t i) const;
  std::vector<float> to_floats() const;

  // The stored values as a span of their type: f(std::span<const T>) or f(std::span<T>).
  template <class F>
  decltype(auto) visit(F&& f) const {
    return std::visit([&](const auto& v) -> decltype(auto) { return f(std::span(v)); }, storage_);
  }
  template <class F>
  decltype(auto) visit(F&& f) {
    return std::visit([&](auto& v) -> decltype(auto) { return f(std::span(v)); }, storage_);
  }
  // The stored values when they are of type T; throws std::logic_error otherwise.
  template <StoredVoxel T>
  std::span<const T> values() const {
    if (const auto* v = std::get_if<std::vector<T>>(&storage_)) return *v;
    throw std::logic_error("VoxelArray: voxels are not stored as the type asked for");
  }
  template <StoredVoxel T>
  std::span<T> values() {
    if (auto* v = std::get_if<std::vector<T>>(&storage_)) return *v;
    throw std::logic_error("VoxelArray: voxels are not stored as the type asked for");
  }

 private:
  Storage storage_;
  VoxelScaling scaling_;
};

// Applies `scaling` to float values in place, as decode_layout_voxels does: a NaN stays NaN and a
// value beyond the float range becomes an infinity.
void scale_in_place(std::span<float> values, const VoxelScaling& scaling);

// Decodes bytes.size() / voxel_bytes(type) voxels of `type` and byte order `endian` into
// out[first..], which must be stored as stored_voxel_type(type, out.scaling()) and have room.
// Integer storage takes the values as they are (byte-swapped if need be); float storage gets
// them decoded and scaled by `file_scaling` as decode_layout_voxels does.
void decode_voxels_into(std::span<const std::byte> bytes, VoxelType type, Endian endian,
                        const VoxelScaling& file_scaling, VoxelArray& out, std::int64_t first);

}  // namespace sortlast
