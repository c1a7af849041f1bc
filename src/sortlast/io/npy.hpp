// NumPy .npy files: arrays of float32, float64 or uint8 in C (row-major) order.
//
// Reading accepts format versions 1.0, 2.0 and 3.0 and trusts nothing in the file: every field is
// checked and every error is a std::runtime_error whose one-line message starts with the name of
// the file. Writing produces the bytes numpy.save would (version 1.0, or 2.0 for a header too long
// for 1.0), through an AtomicFile.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace sortlast {

enum class NpyType { float32, float64, uint8 };

// An array as stored in a .npy file. `data` holds the elements in C order and in the byte order
// of this machine; its size is the product of `shape` times the element size.
struct NpyArray {
  NpyType type = NpyType::float64;
  std::vector<std::int64_t> shape;
  std::vector<std::byte> data;
};

// Bytes per element (4, 8 or 1) and the NumPy name of the type ("float32", "float64", "uint8").
std::size_t npy_type_size(NpyType type);
std::string_view npy_type_name(NpyType type);

// The product of the dimensions of `shape` (1 for a scalar), or -1 when a dimension is negative or
// the product does not fit in int64.
std::int64_t npy_element_count(std::span<const std::int64_t> shape);

// `shape` written as Python writes a tuple: "(16, 16, 4)", "(5,)", "()".
std::string npy_shape_string(std::span<const std::int64_t> shape);

// Reads and checks the .npy file at `path`. Throws std::runtime_error whose message names `path`
// and what is wrong: unreadable file, bad magic or version, bad header, unsupported dtype or
// order, or data of the wrong length.
NpyArray read_npy(const std::filesystem::path& path);

// Parses the complete contents of a .npy file held in memory; `name_for_messages` starts every
// error message. Never reads outside `file_bytes`, whatever they hold.
NpyArray parse_npy(std::span<const std::byte> file_bytes, const std::string& name_for_messages);

// The complete .npy file for `array` as numpy.save would write it. Throws std::invalid_argument
// when the shape has a negative dimension or disagrees with the size of `array.data`.
std::vector<std::byte> encode_npy(const NpyArray& array);

// Writes `array` to `path` atomically (see atomic_file.hpp). Throws std::runtime_error naming
// `path` when the array is inconsistent or the file cannot be written; no file is left then.
void write_npy(const std::filesystem::path& path, const NpyArray& array);

}  // namespace sortlast
