// HDF5 datasets as volumes, through the HDF5 C library: the layout from the file's metadata, and
// boxes read as hyperslabs straight into the brick's compact voxel type (HDF5 converts).
#include "sortlast/volume/hdf5.hpp"

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <stdexcept>
#include <system_error>
#include <type_traits>

namespace sortlast {

static_assert(std::is_same_v<hid_t, std::int64_t>, "Hdf5Access keeps hid_t values as std::int64_t");

namespace {

// An HDF5 identifier, closed with `close` when the object goes; invalid (negative) ids are kept
// so that the caller can test them.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  operator hid_t() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

// HDF5 prints its error stack to stderr by default; our errors are one line of our own.
void silence_hdf5_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// The innermost message of HDF5's error stack (the most specific cause), then cleared; "" when
// the stack is empty.
std::string hdf5_reason() {
  std::string reason;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* e, void* out) -> herr_t {
        if (n == 0 && e->desc) *static_cast<std::string*>(out) = e->desc;
        return 0;
      },
      &reason);
  H5Eclear2(H5E_DEFAULT);
  return reason.empty() ? reason : " (HDF5: " + reason + ")";
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool ends_hdf5(const std::string& name) {
  const std::string low = lower(name);
  for (const char* ext : {".h5", ".hdf5", ".he5"}) {
    const std::string e = ext;
    if (low.size() > e.size() && low.compare(low.size() - e.size(), e.size(), e) == 0) return true;
  }
  return false;
}

const char* class_name(H5T_class_t c) {
  switch (c) {
    case H5T_INTEGER: return "integer";
    case H5T_FLOAT: return "float";
    case H5T_STRING: return "string";
    case H5T_BITFIELD: return "bitfield";
    case H5T_OPAQUE: return "opaque";
    case H5T_COMPOUND: return "compound";
    case H5T_REFERENCE: return "reference";
    case H5T_ENUM: return "enum";
    case H5T_VLEN: return "variable-length";
    case H5T_ARRAY: return "array";
    default: return "unknown";
  }
}

// The voxel type of the HDF5 datatype `type`; throws naming `what` for any other type.
VoxelType voxel_type_of(hid_t type, const std::string& what) {
  const H5T_class_t c = H5Tget_class(type);
  const std::size_t size = H5Tget_size(type);
  if (c == H5T_INTEGER) {
    const bool is_signed = H5Tget_sign(type) == H5T_SGN_2;
    if (size == 1) return is_signed ? VoxelType::int8 : VoxelType::uint8;
    if (size == 2) return is_signed ? VoxelType::int16 : VoxelType::uint16;
    if (size == 4) return is_signed ? VoxelType::int32 : VoxelType::uint32;
  }
  if (c == H5T_FLOAT && (size == 4 || size == 8)) return size == 4 ? VoxelType::float32 : VoxelType::float64;
  throw std::runtime_error(what + ": unsupported voxel type (" + std::to_string(size) + "-byte " + class_name(c) +
                           "); expected integers of 1, 2 or 4 bytes or floats of 4 or 8 bytes");
}

// The HDF5 memory type of voxels stored as `stored`.
hid_t memory_type(VoxelType stored) {
  switch (stored) {
    case VoxelType::uint8: return H5T_NATIVE_UINT8;
    case VoxelType::int8: return H5T_NATIVE_INT8;
    case VoxelType::uint16: return H5T_NATIVE_UINT16;
    case VoxelType::int16: return H5T_NATIVE_INT16;
    default: return H5T_NATIVE_FLOAT;
  }
}

// The 3 numbers of attribute `name` of `object` as doubles, in the attribute's order; nullopt
// when there is no such attribute. Throws naming `what` when it is not 3 numbers.
std::optional<Vec3d> read_triple(hid_t object, const char* name, const std::string& what) {
  const htri_t exists = H5Aexists(object, name);
  if (exists < 0) throw std::runtime_error(what + ": cannot read attribute " + name + hdf5_reason());
  if (exists == 0) return std::nullopt;
  const Handle attribute(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  const Handle space(attribute.valid() ? H5Aget_space(attribute) : -1, H5Sclose);
  const Handle type(attribute.valid() ? H5Aget_type(attribute) : -1, H5Tclose);
  if (!space.valid() || !type.valid())
    throw std::runtime_error(what + ": cannot read attribute " + name + hdf5_reason());
  const H5T_class_t c = H5Tget_class(type);
  if ((c != H5T_INTEGER && c != H5T_FLOAT) || H5Sget_simple_extent_npoints(space) != 3)
    throw std::runtime_error(what + ": attribute " + name + " must hold 3 numbers");
  Vec3d values{};
  if (H5Aread(attribute, H5T_NATIVE_DOUBLE, values.data()) < 0)
    throw std::runtime_error(what + ": cannot read attribute " + name + hdf5_reason());
  return values;
}

// The dataset `dataset` of the open file `file`; throws naming `what` when there is none.
hid_t open_dataset(hid_t file, const std::string& dataset, const std::string& what) {
  const Handle object(H5Oopen(file, dataset.c_str(), H5P_DEFAULT), H5Oclose);
  if (!object.valid()) {
    H5Eclear2(H5E_DEFAULT);
    throw std::runtime_error(what + ": no such dataset in the file");
  }
  if (H5Iget_type(object) != H5I_DATASET) throw std::runtime_error(what + ": not a dataset (a group?)");
  const hid_t opened = H5Dopen2(file, dataset.c_str(), H5P_DEFAULT);
  if (opened < 0) throw std::runtime_error(what + ": cannot open the dataset" + hdf5_reason());
  return opened;
}

// The dataset's dims as {nx, ny, nz} from its C-order extent (nz, ny, nx); throws naming `what`
// unless it is 3-D. A side too large for int64 is given as -1 (refused as absurd afterwards).
Dims3 dataset_dims(hid_t space, const std::string& what) {
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0) throw std::runtime_error(what + ": cannot read the dataset's shape" + hdf5_reason());
  if (rank != 3)
    throw std::runtime_error(what + ": a " + std::to_string(rank) + "-D dataset; a volume needs a 3-D one");
  std::array<hsize_t, 3> extent{};
  H5Sget_simple_extent_dims(space, extent.data(), nullptr);
  const auto side = [](hsize_t n) { return n > static_cast<hsize_t>(kMaxSide) ? std::int64_t{-1} : static_cast<std::int64_t>(n); };
  return {side(extent[2]), side(extent[1]), side(extent[0])};
}

std::string name_of(const std::filesystem::path& file, const std::string& dataset) {
  return file.string() + ":" + dataset;
}

}  // namespace

std::optional<Hdf5Name> split_hdf5_name(const std::string& spec) {
  for (std::size_t at = spec.find(":/"); at != std::string::npos; at = spec.find(":/", at + 1))
    if (ends_hdf5(spec.substr(0, at))) return Hdf5Name{spec.substr(0, at), spec.substr(at + 1)};
  return std::nullopt;
}

bool has_hdf5_extension(const std::filesystem::path& path) { return ends_hdf5(path.filename().string()); }

VoxelLayout hdf5_layout(const std::filesystem::path& file, const std::string& dataset) {
  const std::string what = name_of(file, dataset);
  std::error_code ec;
  const auto status = std::filesystem::status(file, ec);
  if (ec || !std::filesystem::exists(status)) throw std::runtime_error(what + ": no such file");
  if (!std::filesystem::is_regular_file(status)) throw std::runtime_error(what + ": not a regular file");
  silence_hdf5_errors();
  if (H5Fis_hdf5(file.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw std::runtime_error(what + ": not an HDF5 file");
  }
  const Handle f(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.valid()) throw std::runtime_error(what + ": cannot open the HDF5 file" + hdf5_reason());
  const Handle d(open_dataset(f, dataset, what), H5Dclose);
  const Handle space(H5Dget_space(d), H5Sclose);
  const Handle type(H5Dget_type(d), H5Tclose);
  if (!space.valid() || !type.valid()) throw std::runtime_error(what + ": cannot read the dataset" + hdf5_reason());

  VoxelLayout layout;
  layout.dims = dataset_dims(space, what);
  layout.type = voxel_type_of(type, what);
  if (const auto spacing = read_triple(d, "spacing", what)) {
    layout.spacing = *spacing;
  } else if (const auto zyx = read_triple(d, "element_size_um", what)) {
    layout.spacing = {(*zyx)[2], (*zyx)[1], (*zyx)[0]};
  }
  if (const auto origin = read_triple(d, "origin", what)) {
    if (!std::isfinite((*origin)[0]) || !std::isfinite((*origin)[1]) || !std::isfinite((*origin)[2]))
      throw std::runtime_error(what + ": attribute origin must hold 3 finite numbers");
    layout.origin = *origin;
  }
  validate_geometry(layout.dims, layout.spacing, what);
  layout.endian = std::endian::native == std::endian::big ? Endian::big : Endian::little;
  layout.data_path = file;
  layout.what = what;
  layout.hdf5_dataset = dataset;
  return layout;
}

VoxelArray read_hdf5_box(const VoxelLayout& layout, const Dims3& lo, const Dims3& size, const Hdf5Access& access) {
  for (int a = 0; a < 3; ++a)
    if (lo[a] < 0 || size[a] < 0 || lo[a] + size[a] > layout.dims[a])
      throw std::logic_error("read_hdf5_box: box outside the volume");
  const std::int64_t count = size[0] * size[1] * size[2];
  VoxelArray out = layout_voxel_array(layout, count);
  if (count == 0 && !access.collective) return out;
  const std::string& what = layout.what;
  silence_hdf5_errors();
  const Handle f(H5Fopen(layout.data_path.c_str(), H5F_ACC_RDONLY, access.file_access), H5Fclose);
  if (!f.valid()) throw std::runtime_error(what + ": cannot open the HDF5 file" + hdf5_reason());
  const Handle d(open_dataset(f, layout.hdf5_dataset, what), H5Dclose);
  const Handle file_space(H5Dget_space(d), H5Sclose);
  if (!file_space.valid() || dataset_dims(file_space, what) != layout.dims)
    throw std::runtime_error(what + ": the dataset changed since its header was read");
  const auto n = static_cast<hsize_t>(std::max<std::int64_t>(count, 1));
  const Handle memory_space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  herr_t selected = 0;
  if (count > 0) {
    const std::array<hsize_t, 3> start{static_cast<hsize_t>(lo[2]), static_cast<hsize_t>(lo[1]), static_cast<hsize_t>(lo[0])};
    const std::array<hsize_t, 3> extent{static_cast<hsize_t>(size[2]), static_cast<hsize_t>(size[1]), static_cast<hsize_t>(size[0])};
    selected = H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start.data(), nullptr, extent.data(), nullptr);
  } else {
    // A rank with nothing to read still takes part in a collective read, selecting nothing.
    selected = std::min(H5Sselect_none(file_space), H5Sselect_none(memory_space));
  }
  if (selected < 0 || !memory_space.valid()) throw std::runtime_error(what + ": cannot select the box" + hdf5_reason());
  std::byte nothing{};
  void* into = out.visit([&](auto values) -> void* { return values.empty() ? static_cast<void*>(&nothing) : values.data(); });
  if (H5Dread(d, memory_type(out.stored_type()), memory_space, file_space, access.transfer, into) < 0)
    throw std::runtime_error(what + ": cannot read the voxels" + hdf5_reason());
  return out;
}

}  // namespace sortlast
