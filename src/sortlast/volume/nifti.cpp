// NIfTI-1 reader for single files (.nii, .nii.gz). zlib's gzread reads both: a file without a
// gzip header passes through unchanged. Offsets below are those of the 348-byte nifti_1_header.
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "sortlast/volume/file_bytes.hpp"
#include "sortlast/volume/readers.hpp"
#include "sortlast/volume/voxel_layout.hpp"

namespace sortlast {
namespace {

class GzFile {
 public:
  GzFile(const std::filesystem::path& path, const std::string& what) : what_(what) {
    file_ = gzopen(path.string().c_str(), "rb");
    if (!file_) throw std::runtime_error(what + ": cannot open for reading");
  }
  ~GzFile() { gzclose(file_); }
  // True when the file is not gzip-compressed (gzread passes it through).
  bool direct() { return gzdirect(file_) != 0; }
  GzFile(const GzFile&) = delete;
  GzFile& operator=(const GzFile&) = delete;

  // Reads up to `n` bytes into `out`; returns how many were read (fewer at the end of the data).
  std::int64_t read(std::byte* out, std::int64_t n) {
    std::int64_t done = 0;
    while (done < n) {
      const auto want = static_cast<unsigned>(std::min<std::int64_t>(n - done, 1 << 30));
      const int got = gzread(file_, out + done, want);
      if (got < 0) {
        int errnum = 0;
        const char* msg = gzerror(file_, &errnum);
        throw std::runtime_error(what_ + ": corrupt compressed data (zlib: " +
                                 std::string(msg ? msg : "?") + ")");
      }
      if (got == 0) break;
      done += got;
    }
    return done;
  }

 private:
  gzFile file_ = nullptr;
  std::string what_;
};

template <class T>
T field(const std::vector<std::byte>& h, std::size_t offset, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, h.data() + offset, sizeof b);
  if (swap)
    for (std::size_t i = 0; i < sizeof b / 2; ++i) std::swap(b[i], b[sizeof b - 1 - i]);
  T t;
  std::memcpy(&t, b, sizeof t);
  return t;
}

VoxelType nifti_type(std::int16_t datatype, const std::string& what) {
  switch (datatype) {
    case 2: return VoxelType::uint8;
    case 4: return VoxelType::int16;
    case 8: return VoxelType::int32;
    case 16: return VoxelType::float32;
    case 64: return VoxelType::float64;
    case 256: return VoxelType::int8;
    case 512: return VoxelType::uint16;
    case 768: return VoxelType::uint32;
    default: break;
  }
  throw std::runtime_error(what + ": unknown or unsupported NIfTI datatype " +
                           std::to_string(datatype));
}

// Whether the 348-byte header `h` of file `what` is in the other byte order than this machine's;
// throws unless it is a single-file NIfTI-1 header (sizeof_hdr 348, magic "n+1").
bool header_swapped(const std::vector<std::byte>& h, const std::string& what) {
  const std::int32_t sizeof_hdr = field<std::int32_t>(h, 0, false);
  bool swap = false;
  if (sizeof_hdr == 348) swap = false;
  else if (field<std::int32_t>(h, 0, true) == 348) swap = true;
  else if (sizeof_hdr == 540 || field<std::int32_t>(h, 0, true) == 540)
    throw std::runtime_error(what + ": NIfTI-2 files are not supported");
  else throw std::runtime_error(what + ": not a NIfTI-1 file (sizeof_hdr is not 348)");
  if (std::memcmp(h.data() + 344, "n+1\0", 4) != 0) {
    if (std::memcmp(h.data() + 344, "ni1\0", 4) == 0)
      throw std::runtime_error(what + ": a NIfTI .hdr/.img pair is not supported (only .nii)");
    throw std::runtime_error(what + ": not a NIfTI-1 file (bad magic)");
  }
  return swap;
}

// The voxel counts of dim[1..3] (1 for an axis past dim[0]); throws on a bad dim[0], a dim below 1,
// or a fourth or later dim other than 1.
Dims3 nifti_dims(const std::vector<std::byte>& h, bool swap, const std::string& what) {
  const auto dim0 = field<std::int16_t>(h, 40, swap);
  if (dim0 < 1 || dim0 > 7)
    throw std::runtime_error(what + ": bad NIfTI dim[0] " + std::to_string(dim0));
  Dims3 dims{1, 1, 1};
  for (int i = 1; i <= dim0; ++i) {
    const auto d = field<std::int16_t>(h, 40 + 2 * static_cast<std::size_t>(i), swap);
    if (d < 1)
      throw std::runtime_error(what + ": NIfTI dim[" + std::to_string(i) + "] is " +
                               std::to_string(d));
    if (i <= 3) dims[static_cast<std::size_t>(i - 1)] = d;
    else if (d != 1)
      throw std::runtime_error(what + ": NIfTI volume has " + std::to_string(dim0) +
                               " dimensions; only 3 are supported");
  }
  return dims;
}

// The voxel type of "datatype"; throws when it is unsupported or "bitpix" does not match it.
VoxelType nifti_voxel_type(const std::vector<std::byte>& h, bool swap, const std::string& what) {
  const VoxelType type = nifti_type(field<std::int16_t>(h, 70, swap), what);
  const auto bitpix = field<std::int16_t>(h, 72, swap);
  if (bitpix != static_cast<std::int16_t>(8 * voxel_bytes(type)))
    throw std::runtime_error(what + ": NIfTI bitpix " + std::to_string(bitpix) +
                             " does not match the datatype");
  return type;
}

// The voxel spacing of pixdim[1..3], absolute, 0 read as 1; throws on a non-finite one.
Vec3d nifti_spacing(const std::vector<std::byte>& h, bool swap, const std::string& what) {
  Vec3d spacing{1, 1, 1};
  for (int a = 0; a < 3; ++a) {
    const float p = field<float>(h, 76 + 4 * static_cast<std::size_t>(a + 1), swap);
    if (!std::isfinite(p)) throw std::runtime_error(what + ": non-finite NIfTI pixdim");
    spacing[a] = p == 0.0f ? 1.0 : std::fabs(static_cast<double>(p));
  }
  return spacing;
}

// Where the voxels start in the (inflated) file: vox_offset, which must be a whole number of bytes
// from 348 to 1e9.
std::int64_t nifti_vox_offset(const std::vector<std::byte>& h, bool swap, const std::string& what) {
  const float vox_offset = field<float>(h, 108, swap);
  if (!std::isfinite(vox_offset) || vox_offset < 348.0f || vox_offset > 1e9f ||
      vox_offset != std::floor(vox_offset))
    throw std::runtime_error(what + ": bad NIfTI vox_offset " + std::to_string(vox_offset));
  return static_cast<std::int64_t>(vox_offset);
}

// The scaling of scl_slope and scl_inter, or none when they are the identity, not finite, or the
// slope is 0 (NIfTI's "no scaling").
VoxelScaling nifti_scaling(const std::vector<std::byte>& h, bool swap) {
  const float slope = field<float>(h, 112, swap);
  const float inter = field<float>(h, 116, swap);
  const bool scaled = std::isfinite(slope) && slope != 0.0f && std::isfinite(inter) && (slope != 1.0f || inter != 0.0f);
  return scaled ? VoxelScaling{slope, inter} : VoxelScaling{};
}

// Reads `file` past its header up to `offset` (the extensions); throws, naming `what`, when the
// data ends before it.
void skip_to(GzFile& file, std::int64_t offset, const std::string& what) {
  std::vector<std::byte> skip(std::size_t{1} << 16);
  std::int64_t skipped = 0;
  while (skipped < offset - 348) {
    const std::int64_t want = std::min<std::int64_t>(offset - 348 - skipped, static_cast<std::int64_t>(skip.size()));
    const std::int64_t got = file.read(skip.data(), want);
    skipped += got;
    if (got < want) break;
  }
  if (skipped != offset - 348)
    throw std::runtime_error(what + ": truncated before vox_offset " + std::to_string(offset));
}

// Throws, naming `what`, unless an uncompressed file `size` bytes long holds exactly the `need`
// bytes of `dims` voxels of `type` after `offset`.
void check_data_size(const std::string& what, std::int64_t size, std::int64_t offset, std::int64_t need,
                     const Dims3& dims, VoxelType type) {
  if (size - offset < need)
    throw std::runtime_error(what + ": truncated: " + std::to_string(size - offset) +
                             " bytes of data where " + dims_string(dims) + " " +
                             std::string(voxel_type_name(type)) + " needs " + std::to_string(need));
  if (size - offset > need)
    throw std::runtime_error(what + ": more data than dimensions " + dims_string(dims) + " " +
                             std::string(voxel_type_name(type)) + " need (" + std::to_string(need) +
                             " bytes)");
}

}  // namespace

VoxelLayout nifti_layout(const std::filesystem::path& path) {
  const std::string what = path.string();
  detail::file_size_checked(path);
  GzFile file(path, what);
  std::vector<std::byte> h(348);
  if (file.read(h.data(), 348) != 348)
    throw std::runtime_error(what + ": truncated NIfTI header (fewer than 348 bytes)");

  const bool swap = header_swapped(h, what);
  const bool native_little = std::endian::native == std::endian::little;
  const Endian endian = (native_little != swap) ? Endian::little : Endian::big;
  const Dims3 dims = nifti_dims(h, swap, what);
  const VoxelType type = nifti_voxel_type(h, swap, what);
  const Vec3d spacing = nifti_spacing(h, swap, what);
  validate_geometry(dims, spacing, what);
  const std::int64_t offset = nifti_vox_offset(h, swap, what);

  skip_to(file, offset, what);
  const std::int64_t count = dims[0] * dims[1] * dims[2];
  const std::int64_t need = count * static_cast<std::int64_t>(voxel_bytes(type));
  VoxelLayout layout{.dims = dims, .spacing = spacing, .type = type, .endian = endian,
                     .scaling = nifti_scaling(h, swap), .data_path = path, .what = what};
  if (file.direct()) {
    check_data_size(what, detail::file_size_checked(path), offset, need, dims, type);
    layout.data_offset = offset;
  } else {
    layout.gzip = true;
    layout.data_offset = 0;
    layout.skip_inflated = offset;
  }
  return layout;
}

Volume read_nifti(const std::filesystem::path& path) { return read_layout(nifti_layout(path), path.string()); }

}  // namespace sortlast
