// libFuzzer target for the NIfTI-1 reader, plain and gzip-compressed (read_nifti goes through
// zlib's gzread, which passes uncompressed files through). It must accept a valid volume or throw
// std::runtime_error; anything else is a crash.
#include <stdexcept>

#include "fuzz_files.hpp"
#include "fuzz_volume_check.hpp"
#include "sortlast/volume/readers.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sortlast;
  const auto path = fuzz::write_input("f.nii", data, size);
  try {
    fuzz::check_volume(read_nifti(path), "fuzz_nifti");
  } catch (const std::runtime_error&) {
  }
  return 0;
}
