#include "sortlast/volume/load.hpp"

#include <cstdlib>
#include <stdexcept>

#include "sortlast/volume/readers.hpp"
#include "sortlast/volume/synthetic.hpp"

namespace sortlast {

std::optional<std::filesystem::path> named_volume_path(const std::string& name,
                                                       const std::filesystem::path& data_dir) {
  if (name == "ct-head") return data_dir / "ct-head" / "ct-head.nhdr";
  if (name == "mri-head") return data_dir / "mri-head" / "ch2.nii.gz";
  if (name == "brainsmall") return data_dir / "brainsmall" / "brainsmall.den";
  return std::nullopt;
}

std::filesystem::path source_data_dir() {
#ifdef SORTLAST_SOURCE_DATA_DIR
  return SORTLAST_SOURCE_DATA_DIR;
#else
  return {};
#endif
}

std::filesystem::path resolve_data_dir(const std::string& explicit_dir,
                                       const std::filesystem::path& fallback) {
  if (!explicit_dir.empty()) return explicit_dir;
  if (const char* env = std::getenv("SORTLAST_DATA"); env && *env) return env;
  return fallback;
}

Volume load_volume(const std::string& spec, const std::filesystem::path& data_dir,
                   const std::optional<RawSpec>& raw) {
  if (spec.empty()) throw std::runtime_error("empty --volume");
  // Synthetic volumes: name, or name:size.
  const std::size_t colon = spec.find(':');
  const std::string base = spec.substr(0, colon);
  if (base == "cube" || base == "sphere" || base == "marschner-lobb") {
    std::optional<Dims3> dims;
    if (colon != std::string::npos) {
      try {
        dims = parse_dims(spec.substr(colon + 1));
      } catch (const std::exception& e) {
        throw std::runtime_error("--volume " + spec + ": " + e.what());
      }
    }
    if (base == "cube") return dims ? make_cube_frame(*dims) : make_cube_frame();
    if (base == "sphere") return dims ? make_sphere(*dims) : make_sphere();
    return dims ? make_marschner_lobb(*dims) : make_marschner_lobb();
  }
  if (const auto named = named_volume_path(spec, data_dir)) {
    std::error_code ec;
    if (!std::filesystem::exists(*named, ec))
      throw std::runtime_error("volume " + spec + " not found at " + named->string() +
                               " (run scripts/get-data, or pass --data-dir / set SORTLAST_DATA)");
    Volume v = read_volume_file(*named);
    v.source = spec;
    return v;
  }
  if (raw) return read_raw(spec, raw->dims, raw->type, raw->endian, raw->spacing);
  return read_volume_file(spec);
}

}  // namespace sortlast
