// Named volumes and the --volume argument of `sortlast render`.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "sortlast/volume/synthetic.hpp"
#include "sortlast/volume/volume.hpp"
#include "sortlast/volume/voxel_layout.hpp"
#include "sortlast/volume/voxel_type.hpp"

namespace sortlast {

// Where `name` (ct-head, mri-head, brainsmall) is stored below a data folder, as written by
// scripts/get-data; nullopt for a name that is not one of them.
std::optional<std::filesystem::path> named_volume_path(const std::string& name,
                                                       const std::filesystem::path& data_dir);

// The data/ folder of the source tree this library was built from (the CMake variable
// SORTLAST_SOURCE_DATA_DIR); empty when the build did not define it.
std::filesystem::path source_data_dir();

// The data folder: `explicit_dir` when not empty, else $SORTLAST_DATA when set, else `fallback`.
std::filesystem::path resolve_data_dir(const std::string& explicit_dir,
                                       const std::filesystem::path& fallback);

// Parameters for a headerless raw file given as --volume.
struct RawSpec {
  Dims3 dims{0, 0, 0};
  VoxelType type = VoxelType::uint8;
  Endian endian = Endian::little;
  Vec3d spacing{1, 1, 1};
};

// What a --volume names, found without reading its voxels: a synthetic recipe, or a file's
// layout. `source` is the name messages and statistics use.
struct VolumeSource {
  std::optional<SyntheticSpec> synthetic;  // set for cube, sphere, marschner-lobb
  VoxelLayout layout;                      // otherwise: where the file keeps its voxels
  std::string source;

  Dims3 dims() const { return synthetic ? synthetic->dims : layout.dims; }
  Vec3d spacing() const { return synthetic ? Vec3d{1, 1, 1} : layout.spacing; }
  // Where voxel (0, 0, 0) sits in world units: the file's origin (.vti, .mha), else 0.
  Vec3d origin() const { return synthetic ? Vec3d{0, 0, 0} : layout.origin; }
};

// A --volume argument with what it needs to be found: the data folder and a raw file's layout.
struct VolumeRequest {
  std::string spec;
  std::filesystem::path data_dir;
  std::optional<RawSpec> raw;
  std::string array{};  // a .vti file's point data array; empty: its active scalars, else its first
};

// Resolves `spec` as load_volume does (same arguments, same errors), reading only headers.
VolumeSource resolve_volume(const std::string& spec, const std::filesystem::path& data_dir,
                            const std::optional<RawSpec>& raw = std::nullopt, const std::string& array = {});

// Loads `spec`: a named volume (looked up in `data_dir`), a synthetic one (cube, sphere,
// marschner-lobb, optionally ":N" or ":XxYxZ" for its size), or a file path (raw when `raw` is
// given, else by extension; `array` picks a .vti file's array). Throws std::runtime_error naming
// the input on any failure; a named volume that is missing says to run scripts/get-data.
Volume load_volume(const std::string& spec, const std::filesystem::path& data_dir,
                   const std::optional<RawSpec>& raw = std::nullopt, const std::string& array = {});

}  // namespace sortlast
