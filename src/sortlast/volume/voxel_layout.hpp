// Where a volume file keeps its voxels: the parsed header of every format, so that a reader can
// fetch the whole volume or only a box of it. Parsing a header is cheap and checks everything
// that can be checked without reading the voxels (for uncompressed data, the file's size too).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "sortlast/volume/volume.hpp"
#include "sortlast/volume/voxel_array.hpp"
#include "sortlast/volume/voxel_type.hpp"

namespace sortlast {

// Reads a layout's data bytes by range from an encoding (see EncodedVoxelData). Ranges come in
// increasing order; a reader keeps what it decoded last (a compressed block) for the next one.
class DataRangeReader {
 public:
  virtual ~DataRangeReader() = default;
  // Fills `out` with the data bytes [first, first + out.size()); throws std::runtime_error
  // naming the file when they are truncated or corrupt.
  virtual void read(std::int64_t first, std::span<std::byte> out) = 0;
  // After the last range of a streamed encoding: throws when data follows the voxels.
  virtual void finish() {}
};

// Data bytes kept in an encoding other than plain voxels or one gzip stream: VTK XML's base64
// text, compressed blocks and ASCII numbers (vti.cpp). Immutable, shared by copies of a layout.
class EncodedVoxelData {
 public:
  virtual ~EncodedVoxelData() = default;
  // A reader of the data bytes, with its own open file.
  virtual std::unique_ptr<DataRangeReader> open() const = 0;
  // What a rank's read of its brick does, for Partition::read.how ("zlib blocks of the brick").
  virtual std::string how() const = 0;
  // True when the bytes can only be read in order from the start (ASCII): then one rank reads
  // them as a stream (InflatedVoxelStream), as for gzip.
  virtual bool streamed() const { return false; }
};

struct VoxelLayout {
  Dims3 dims{0, 0, 0};
  Vec3d spacing{1, 1, 1};
  VoxelType type = VoxelType::uint8;
  Endian endian = Endian::little;
  VoxelScaling scaling{};            // values are x * slope + intercept (NIfTI scl_*)
  std::filesystem::path data_path;   // the file holding the voxels
  std::string what;                  // data_path as messages name it
  bool gzip = false;                 // the data is a gzip/zlib stream starting at data_offset
  std::int64_t data_offset = 0;      // uncompressed: the first voxel's byte; gzip: where the stream starts
  std::int64_t skip_inflated = 0;    // gzip: inflated bytes before the first voxel (NIfTI's header)
  Vec3d origin{0, 0, 0};             // where voxel (0, 0, 0) sits in the data's coordinates (.vti Origin, .mha Offset, HDF5 "origin")
  std::shared_ptr<const EncodedVoxelData> encoded{};  // set: the data bytes are read through it
  std::string hdf5_dataset{};        // HDF5 (hdf5.hpp): the dataset's path in data_path; "" otherwise

  // The number of voxels and of data bytes they take.
  std::int64_t voxel_count() const { return dims[0] * dims[1] * dims[2]; }
  std::int64_t data_bytes() const { return voxel_count() * static_cast<std::int64_t>(voxel_bytes(type)); }
  // Whether the data can only be read in order, by one rank: a gzip stream or streamed `encoded` data.
  bool streamed() const { return gzip || (encoded && encoded->streamed()); }
};

// The layouts of each format (see readers.hpp for what each accepts). Each throws
// std::runtime_error with the same one-line messages as the matching read_* function.
VoxelLayout raw_layout(const std::filesystem::path& path, const Dims3& dims, VoxelType type,
                       Endian endian = Endian::little, const Vec3d& spacing = {1, 1, 1},
                       std::int64_t header_bytes = 0);
VoxelLayout nrrd_layout(const std::filesystem::path& path);
VoxelLayout nifti_layout(const std::filesystem::path& path);
VoxelLayout den_layout(const std::filesystem::path& path);
// VTK XML image data: the point data array `array` (empty: the PointData's active Scalars, else
// its first DataArray). See vti.cpp for what is accepted.
VoxelLayout vti_layout(const std::filesystem::path& path, const std::string& array = {});
// MetaImage, header and data in one file (.mha) or a header naming its data file (.mhd).
VoxelLayout metaimage_layout(const std::filesystem::path& path);
// The layout of `path` by extension (.nrrd/.nhdr, .nii/.nii.gz, .den, .vti, .mha/.mhd), as
// read_volume_file picks, or "file.h5:/group/dataset" (hdf5.hpp) for an HDF5 dataset; `array`
// names a .vti array and must be empty for the other formats.
VoxelLayout file_layout(const std::filesystem::path& path, const std::string& array = {});

// Decodes bytes.size() / voxel_bytes voxels of `layout`'s type, byte order and scaling into
// `out`. NaN stays NaN, infinities stay infinite (and so does a double or a scaled value beyond
// the float range); nothing else is changed.
void decode_layout_voxels(const VoxelLayout& layout, std::span<const std::byte> bytes, float* out);
// The same voxels into out[first..] in their compact type; `out` must come from
// layout_voxel_array(layout, ...) and have room for them.
void decode_layout_voxels(const VoxelLayout& layout, std::span<const std::byte> bytes, VoxelArray& out,
                          std::int64_t first);
// `count` zero voxels stored the way `layout`'s voxels are kept in memory: the file's type for
// (u)int8 and (u)int16 (1 or 2 bytes a voxel, the scaling kept aside), float32 otherwise.
VoxelArray layout_voxel_array(const VoxelLayout& layout, std::int64_t count);

// All voxels of `layout` as a Volume (x fastest); `source` names it. Throws on any read error.
Volume read_layout(const VoxelLayout& layout, const std::string& source);

// The voxels of the box [lo, lo + size) of a layout that is not streamed, x fastest, in their
// compact type (see layout_voxel_array), read with one positioned read (or one range of
// `encoded`) per (y, z) row of the box (one per z plane when the box spans whole rows); an
// HDF5 layout's box is one hyperslab (read_hdf5_box).
// Throws std::logic_error for a streamed layout or a box outside the volume, std::runtime_error
// naming the file when a read fails.
VoxelArray read_layout_box(const VoxelLayout& layout, const Dims3& lo, const Dims3& size);

// The inflated data bytes of a gzip layout (or the bytes of a streamed `encoded` one), read in
// order through a buffer of `chunk_bytes` of compressed input (the whole data is never held). `read` fills up to n bytes and returns how
// many (fewer only at the end); `finish` throws when the stream holds more than the layout's
// data. Corrupt or short data throws std::runtime_error naming the file ("truncated compressed
// data", "corrupt compressed data", "more than the N bytes").
class InflatedVoxelStream {
 public:
  InflatedVoxelStream(const VoxelLayout& layout, std::int64_t chunk_bytes = std::int64_t{1} << 20);
  ~InflatedVoxelStream();
  InflatedVoxelStream(const InflatedVoxelStream&) = delete;
  InflatedVoxelStream& operator=(const InflatedVoxelStream&) = delete;

  // Fills `out` with the next out.size() data bytes; throws "truncated" if the stream ends first.
  void read_exact(std::span<std::byte> out);
  // Checks that nothing follows the data.
  void finish();
  // The bytes of compressed input held at once.
  std::int64_t chunk_bytes() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace sortlast
