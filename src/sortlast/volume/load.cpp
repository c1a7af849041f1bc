#include "sortlast/volume/load.hpp"

#include <cstdlib>
#include <stdexcept>

#include "sortlast/volume/readers.hpp"
#include "sortlast/volume/synthetic.hpp"
#include "sortlast/volume/voxel_layout.hpp"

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

VolumeSource resolve_volume(const std::string& spec, const std::filesystem::path& data_dir,
                            const std::optional<RawSpec>& raw, const std::string& array) {
  if (spec.empty()) throw std::runtime_error("empty --volume");
  VolumeSource out;
  // Synthetic volumes: name, or name:size.
  const std::size_t colon = spec.find(':');
  const std::string base = spec.substr(0, colon);
  if (base == "cube" || base == "sphere" || base == "marschner-lobb") {
    SyntheticSpec synthetic;
    synthetic.kind = base == "cube" ? SyntheticKind::cube : base == "sphere" ? SyntheticKind::sphere : SyntheticKind::marschner_lobb;
    synthetic.dims = base == "cube" ? Dims3{256, 256, 110} : base == "sphere" ? Dims3{128, 128, 128} : Dims3{41, 41, 41};
    if (colon != std::string::npos) {
      try {
        synthetic.dims = parse_dims(spec.substr(colon + 1));
      } catch (const std::exception& e) {
        throw std::runtime_error("--volume " + spec + ": " + e.what());
      }
    }
    out.source = synthetic_source(synthetic);
    validate_geometry(synthetic.dims, {1, 1, 1}, out.source);
    out.synthetic = synthetic;
    return out;
  }
  if (const auto named = named_volume_path(spec, data_dir)) {
    std::error_code ec;
    if (!std::filesystem::exists(*named, ec))
      throw std::runtime_error("volume " + spec + " not found at " + named->string() +
                               " (run scripts/get-data, or pass --data-dir / set SORTLAST_DATA)");
    out.layout = file_layout(*named);
    out.source = spec;
    return out;
  }
  out.layout = raw ? raw_layout(spec, raw->dims, raw->type, raw->endian, raw->spacing) : file_layout(spec, array);
  out.source = spec;
  return out;
}

Volume load_volume(const std::string& spec, const std::filesystem::path& data_dir,
                   const std::optional<RawSpec>& raw, const std::string& array) {
  const VolumeSource resolved = resolve_volume(spec, data_dir, raw, array);
  if (resolved.synthetic) return make_synthetic(*resolved.synthetic);
  return read_layout(resolved.layout, resolved.source);
}

}  // namespace sortlast
