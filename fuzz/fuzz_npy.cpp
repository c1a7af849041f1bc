// libFuzzer target for the .npy reader and what the composite command does with an array next:
// parse_npy must refuse malformed bytes with std::runtime_error and never read outside them; an
// array it accepts must survive encode_npy/parse_npy unchanged, convert to every pixel format or
// be refused with std::runtime_error, and pass the pixel-value check once clamped.
#include <cstdio>
#include <cstdlib>
#include <span>
#include <stdexcept>

#include "sortlast/io/image_io.hpp"
#include "sortlast/io/npy.hpp"

namespace {

[[noreturn]] void broken(const char* promise) {
  std::fprintf(stderr, "fuzz_npy: broken promise: %s\n", promise);
  std::abort();
}

template <class P>
void convert(const sortlast::NpyArray& array) {
  try {
    (void)sortlast::image_from_npy<P>(array, "fuzz.npy");
  } catch (const std::runtime_error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sortlast;
  NpyArray array;
  try {
    array = parse_npy(std::as_bytes(std::span(data, size)), "fuzz.npy");
  } catch (const std::runtime_error&) {
    return 0;
  }
  if (npy_element_count(array.shape) * static_cast<std::int64_t>(npy_type_size(array.type)) !=
      static_cast<std::int64_t>(array.data.size()))
    broken("an accepted array's data length disagrees with its shape");
  const NpyArray again = parse_npy(encode_npy(array), "again.npy");
  if (again.type != array.type || again.shape != array.shape || again.data != array.data)
    broken("encode_npy then parse_npy changed the array");
  convert<GA64>(array);
  convert<RGBA32>(array);
  convert<GA32>(array);
  convert<RGBA8>(array);
  try {
    (void)default_format_for(array, "fuzz.npy");
  } catch (const std::runtime_error&) {
  }
  if (array.shape.size() == 3 && array.shape[2] >= 1) {
    NpyArray clamped = array;
    try {
      (void)check_pixel_values(array, "fuzz.npy", false);
    } catch (const std::runtime_error&) {
    }
    (void)check_pixel_values(clamped, "fuzz.npy", true);
    if (check_pixel_values(clamped, "fuzz.npy", true) != 0) broken("clamped values still needed clamping");
  }
  return 0;
}
