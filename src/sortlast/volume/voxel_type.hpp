// Voxel types as stored in files, and their decoding into float32.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace sortlast {

enum class VoxelType { uint8, int8, uint16, int16, uint32, int32, float32, float64 };
enum class Endian { little, big };

// Bytes per voxel of `type` (1, 2, 4 or 8).
std::size_t voxel_bytes(VoxelType type);
// The canonical name ("uint8", "int16", ...), and the reverse; parse throws std::runtime_error
// on an unknown name, quoting it.
std::string_view voxel_type_name(VoxelType type);
VoxelType parse_voxel_type(std::string_view name);

// Decodes bytes.size() / voxel_bytes(type) voxels of `type` and byte order `endian` into float32
// at out[0..], which must have room for them. NaN stays NaN, an infinity stays infinite and so
// does a double beyond the float range (the readers count such voxels and the renderer treats
// them as transparent).
void decode_voxels_into(std::span<const std::byte> bytes, VoxelType type, Endian endian, float* out);

}  // namespace sortlast
