// read_raw, read_den and read_volume_file; NRRD and NIfTI have files of their own.
#include "sortlast/volume/readers.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <stdexcept>

#include "sortlast/volume/file_bytes.hpp"
#include "sortlast/volume/hdf5.hpp"
#include "sortlast/volume/voxel_layout.hpp"

namespace sortlast {

VoxelLayout raw_layout(const std::filesystem::path& path, const Dims3& dims, VoxelType type, Endian endian,
                       const Vec3d& spacing, std::int64_t header_bytes) {
  const std::string what = path.string();
  validate_geometry(dims, spacing, what);
  const std::int64_t count = dims[0] * dims[1] * dims[2];
  const std::int64_t need = count * static_cast<std::int64_t>(voxel_bytes(type));
  const std::int64_t size = detail::file_size_checked(path);
  if (header_bytes < 0 || header_bytes > size)
    throw std::runtime_error(what + ": header of " + std::to_string(header_bytes) +
                             " bytes does not fit in a file of " + std::to_string(size));
  if (size - header_bytes < need)
    throw std::runtime_error(what + ": truncated: " + std::to_string(size - header_bytes) +
                             " bytes of data where " + dims_string(dims) + " " +
                             std::string(voxel_type_name(type)) + " needs " + std::to_string(need));
  if (size - header_bytes > need)
    throw std::runtime_error(what + ": " + std::to_string(size - header_bytes) +
                             " bytes of data do not match dimensions " + dims_string(dims) + " " +
                             std::string(voxel_type_name(type)) + " (" + std::to_string(need) +
                             " bytes)");
  return VoxelLayout{.dims = dims, .spacing = spacing, .type = type, .endian = endian, .data_path = path,
                     .what = what, .data_offset = header_bytes};
}

Volume read_raw(const std::filesystem::path& path, const Dims3& dims, VoxelType type, Endian endian,
                const Vec3d& spacing, std::int64_t header_bytes) {
  return read_layout(raw_layout(path, dims, type, endian, spacing, header_bytes), path.string());
}

VoxelLayout den_layout(const std::filesystem::path& path) {
  const std::string what = path.string();
  constexpr std::int64_t header = 62;
  const std::int64_t size = detail::file_size_checked(path);
  if (size < header)
    throw std::runtime_error(what + ": truncated .den header (" + std::to_string(size) +
                             " bytes, needs 62)");
  const auto h = detail::read_bytes(path, 0, header);
  const auto u8 = [&](std::size_t i) { return static_cast<unsigned>(h[i]); };
  // The version field tells the byte order: 1 in the file's order.
  bool big = false;
  if (u8(0) == 1 && u8(1) == 0) big = false;
  else if (u8(0) == 0 && u8(1) == 1) big = true;
  else throw std::runtime_error(what + ": not a .den file (bad version field)");
  const auto short_at = [&](std::size_t i) {
    const unsigned v = big ? (u8(i) << 8 | u8(i + 1)) : (u8(i + 1) << 8 | u8(i));
    return static_cast<std::int64_t>(static_cast<std::int16_t>(static_cast<std::uint16_t>(v)));
  };
  // Fields: version, orig_min/max/len, extr_min/max/len, map_min/max/len (3 shorts each),
  // map_warps (short), map_length (32-bit).
  const std::size_t map_len = 2 + 2 * 3 * 8;
  Dims3 dims{short_at(map_len), short_at(map_len + 2), short_at(map_len + 4)};
  validate_geometry(dims, {1, 1, 1}, what);
  const std::size_t len_at = 58;
  std::uint32_t length = 0;
  for (int i = 0; i < 4; ++i) {
    const unsigned b = big ? u8(len_at + static_cast<std::size_t>(i))
                           : u8(len_at + 3 - static_cast<std::size_t>(i));
    length = length << 8 | b;
  }
  if (static_cast<std::int64_t>(length) != dims[0] * dims[1] * dims[2])
    throw std::runtime_error(what + ": inconsistent .den header: map length " +
                             std::to_string(length) + " but dimensions " + dims_string(dims));
  return raw_layout(path, dims, VoxelType::uint8, Endian::little, {1, 1, 1}, header);
}

Volume read_den(const std::filesystem::path& path) { return read_layout(den_layout(path), path.string()); }

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

VoxelLayout file_layout(const std::filesystem::path& path, const std::string& array) {
  if (const auto hdf5 = split_hdf5_name(path.string())) return hdf5_layout(hdf5->file, hdf5->dataset);
  if (has_hdf5_extension(path)) {
    detail::file_size_checked(path);
    throw std::runtime_error(path.string() + ": an HDF5 file needs the dataset to read: --volume " +
                             path.string() + ":/group/dataset");
  }
  const std::string name = lower(path.filename().string());
  if (ends_with(name, ".vti")) return vti_layout(path, array);
  if (!array.empty())
    throw std::runtime_error(path.string() + ": array \"" + array + "\" asked for, but only .vti files have named arrays");
  if (ends_with(name, ".nrrd") || ends_with(name, ".nhdr")) return nrrd_layout(path);
  if (ends_with(name, ".nii") || ends_with(name, ".nii.gz")) return nifti_layout(path);
  if (ends_with(name, ".den")) return den_layout(path);
  if (ends_with(name, ".mha") || ends_with(name, ".mhd")) return metaimage_layout(path);
  detail::file_size_checked(path);  // "no such file" before "unknown format"
  throw std::runtime_error(path.string() +
                           ": unknown volume format (expected .nrrd, .nhdr, .nii, .nii.gz, .den, .vti, .mha, .mhd or "
                           "file.h5:/dataset; a raw file needs --raw-dims and --raw-type)");
}

Volume read_volume_file(const std::filesystem::path& path) { return read_layout(file_layout(path), path.string()); }

}  // namespace sortlast
