// libFuzzer target for the .vti reader (VTK XML image data). The input is written as f.vti and
// read whole, then its first array again by name "v" (the seeds' name) when it has one.
// read_vti must accept a valid volume or throw std::runtime_error; anything else is a crash.
#include <stdexcept>

#include "fuzz_files.hpp"
#include "fuzz_volume_check.hpp"
#include "sortlast/volume/readers.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sortlast;
  const auto path = fuzz::write_input("f.vti", data, size);
  for (const char* array : {"", "v"}) {
    try {
      fuzz::check_volume(read_vti(path, array), "fuzz_vti");
    } catch (const std::runtime_error&) {
    }
  }
  return 0;
}
