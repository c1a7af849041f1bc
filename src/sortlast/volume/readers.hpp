// Whole-volume readers, the serial path (the P = 1 reference, tests, distribute_volume): each reads
// one file format into a Volume of float32 values in the file's units. The ranks of `sortlast
// render` never call them: each reads only its brick, in the file's compact voxel type, through
// the header's VoxelLayout (voxel_layout.hpp, partition/read_partition.hpp). Each reader
// validates everything it reads and throws std::runtime_error with a one-line message that names
// the file and the problem: missing or unreadable file, bad header, unknown voxel type,
// dimensions zero, absurd or not matching the data size, truncated or excess data.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "sortlast/volume/volume.hpp"
#include "sortlast/volume/voxel_type.hpp"

namespace sortlast {

// Raw voxels: `header_bytes` bytes to skip, then exactly dims product voxels of `type` in byte
// order `endian`, x fastest. The file size must be header_bytes + the data size exactly.
Volume read_raw(const std::filesystem::path& path, const Dims3& dims, VoxelType type,
                Endian endian = Endian::little, const Vec3d& spacing = {1, 1, 1},
                std::int64_t header_bytes = 0);

// NRRD, attached (.nrrd) or detached (.nhdr with "data file:" relative to the header's folder).
// Three dimensions; types (u)int8/16/32, float, double; encodings raw and gzip; "endian";
// "byte skip" (>= 0, or -1 for raw); "line skip"; spacing from "spacings" or the lengths of
// "space directions" (1 when neither is given).
Volume read_nrrd(const std::filesystem::path& path);

// NIfTI-1 single file (.nii, or .nii.gz read through zlib), either byte order. Three dimensions
// (trailing dimensions of size 1 allowed); datatypes uint8, int8, int16, uint16, int32, uint32,
// float32, float64; data at vox_offset; spacing from |pixdim[1..3]| (0 is taken as 1);
// values scaled by scl_slope/scl_inter when scl_slope is non-zero.
Volume read_nifti(const std::filesystem::path& path);

// VolPack's .den density file (e.g. brainsmall.den): a 62-byte header of 16-bit fields (version
// 1, either byte order) giving the map dimensions, then one uint8 per voxel.
Volume read_den(const std::filesystem::path& path);

// VTK XML image data (.vti): one piece, point data, the array named `array` (empty: the active
// scalars, else the first); ascii, inline base64 or appended (raw or base64) data, uncompressed or
// in zlib or LZ4 blocks; UInt32 or UInt64 headers; either byte order. See vti.cpp.
Volume read_vti(const std::filesystem::path& path, const std::string& array = {});

// MetaImage: .mha (header and data) or .mhd (header naming one data file); ElementType
// MET_(U)CHAR/(U)SHORT/(U)INT/FLOAT/DOUBLE, either byte order, raw or zlib-compressed data.
// See metaimage.cpp.
Volume read_metaimage(const std::filesystem::path& path);

// Picks the reader from the file name: .nrrd/.nhdr, .nii/.nii.gz, .den, .vti, .mha/.mhd. Throws
// for any other extension (raw files need their dimensions: use read_raw).
Volume read_volume_file(const std::filesystem::path& path);

}  // namespace sortlast
