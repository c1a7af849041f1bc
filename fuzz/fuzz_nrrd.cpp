// libFuzzer target for the NRRD reader. The input is written both as f.nrrd and as d.raw in the
// same folder, so a header that says "data file: d.raw" reads the input itself as detached data.
// read_nrrd must accept a valid volume or throw std::runtime_error; anything else is a crash.
#include <stdexcept>

#include "fuzz_files.hpp"
#include "fuzz_volume_check.hpp"
#include "sortlast/volume/readers.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sortlast;
  const auto path = fuzz::write_input("f.nrrd", data, size);
  fuzz::write_input("d.raw", data, size);
  try {
    fuzz::check_volume(read_nrrd(path), "fuzz_nrrd");
  } catch (const std::runtime_error&) {
  }
  return 0;
}
