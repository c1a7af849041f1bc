// Small HDF5 files for the HDF5 reader's tests, written through the HDF5 C library.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace sortlast::test {

// The HDF5 memory type of T.
template <class T>
hid_t native_hdf5_type() {
  if constexpr (std::is_same_v<T, std::uint8_t>) return H5T_NATIVE_UINT8;
  else if constexpr (std::is_same_v<T, std::int8_t>) return H5T_NATIVE_INT8;
  else if constexpr (std::is_same_v<T, std::uint16_t>) return H5T_NATIVE_UINT16;
  else if constexpr (std::is_same_v<T, std::int16_t>) return H5T_NATIVE_INT16;
  else if constexpr (std::is_same_v<T, std::uint32_t>) return H5T_NATIVE_UINT32;
  else if constexpr (std::is_same_v<T, std::int32_t>) return H5T_NATIVE_INT32;
  else if constexpr (std::is_same_v<T, std::int64_t>) return H5T_NATIVE_INT64;
  else if constexpr (std::is_same_v<T, float>) return H5T_NATIVE_FLOAT;
  else return H5T_NATIVE_DOUBLE;
}

struct Hdf5DatasetOptions {
  hid_t file_type = -1;            // how the file stores the values; -1: as in memory
  std::vector<hsize_t> chunk{};    // chunk shape; empty: contiguous storage
  int gzip_level = -1;             // 0..9: deflate-compressed chunks
  std::vector<std::pair<std::string, std::vector<double>>> attributes{};  // numeric, on the dataset
  bool add = false;                // add to an existing file instead of making a new one
  bool leave_unwritten = false;    // create the dataset but write no values (no storage is allocated)
};

// Writes `values`, in C order of `shape`, as dataset `name` of `file` (creating the groups on its
// path). Throws std::runtime_error when HDF5 fails.
template <class T>
void write_hdf5(const std::filesystem::path& file, const std::string& name, const std::vector<hsize_t>& shape,
                const std::vector<T>& values, const Hdf5DatasetOptions& options = {}) {
  const auto check = [&](auto rc) {
    if (rc < 0) throw std::runtime_error("writing " + file.string() + ":" + name + " failed");
    return rc;
  };
  const hid_t f = check(options.add ? H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT)
                                    : H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
  const hid_t space = check(H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr));
  const hid_t links = check(H5Pcreate(H5P_LINK_CREATE));
  check(H5Pset_create_intermediate_group(links, 1));
  const hid_t create = check(H5Pcreate(H5P_DATASET_CREATE));
  if (!options.chunk.empty()) check(H5Pset_chunk(create, static_cast<int>(options.chunk.size()), options.chunk.data()));
  if (options.gzip_level >= 0) check(H5Pset_deflate(create, static_cast<unsigned>(options.gzip_level)));
  const hid_t file_type = options.file_type >= 0 ? options.file_type : native_hdf5_type<T>();
  const hid_t d = check(H5Dcreate2(f, name.c_str(), file_type, space, links, create, H5P_DEFAULT));
  if (!options.leave_unwritten) check(H5Dwrite(d, native_hdf5_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()));
  for (const auto& [attribute, numbers] : options.attributes) {
    const hsize_t n = numbers.size();
    const hid_t a_space = check(H5Screate_simple(1, &n, nullptr));
    const hid_t a = check(H5Acreate2(d, attribute.c_str(), H5T_IEEE_F64LE, a_space, H5P_DEFAULT, H5P_DEFAULT));
    check(H5Awrite(a, H5T_NATIVE_DOUBLE, numbers.data()));
    H5Aclose(a);
    H5Sclose(a_space);
  }
  H5Dclose(d);
  H5Pclose(create);
  H5Pclose(links);
  H5Sclose(space);
  check(H5Fclose(f));
}

}  // namespace sortlast::test
