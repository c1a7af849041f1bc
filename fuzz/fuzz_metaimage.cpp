// libFuzzer target for the MetaImage reader. The input is written both as f.mha and as d.raw in
// the same folder, so a header that says "ElementDataFile = d.raw" reads the input itself as its
// data file. read_metaimage must accept a valid volume or throw std::runtime_error; anything else
// is a crash.
#include <stdexcept>

#include "fuzz_files.hpp"
#include "fuzz_volume_check.hpp"
#include "sortlast/volume/readers.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sortlast;
  const auto path = fuzz::write_input("f.mha", data, size);
  fuzz::write_input("d.raw", data, size);
  try {
    fuzz::check_volume(read_metaimage(path), "fuzz_metaimage");
  } catch (const std::runtime_error&) {
  }
  return 0;
}
