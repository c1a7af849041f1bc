// The public C++ rendering API (include/sortlast/render.hpp): a shell over the frame loop of
// pipeline/. It maps the public names onto the internal ones and turns every internal exception
// into api::Error; every check that can fail on some ranks only is agreed before it throws.
#include <cmath>
#include <cstring>
#include <optional>
#include <variant>

#include <nlohmann/json.hpp>

#include "sortlast/api/frame_settings.hpp"
#include "sortlast/api/translating.hpp"
#include "sortlast/base/clock.hpp"
#include "sortlast/comm/agreement.hpp"
#include "sortlast/comm/mpi_comm.hpp"
#include "sortlast/composite/method.hpp"
#include "sortlast/image/region.hpp"
#include "sortlast/io/png.hpp"
#include "sortlast/partition/read_partition.hpp"
#include "sortlast/partition/series_reader.hpp"
#include "sortlast/pipeline/frame_legend.hpp"
#include "sortlast/pipeline/frame_loop.hpp"
#include "sortlast/pipeline/value_histogram.hpp"
#include "sortlast/render.hpp"
#include "sortlast/render/threads.hpp"
#include "sortlast/volume/load.hpp"

namespace sortlast::api {
namespace {


// The volume layer's voxel type of the same name.
sortlast::VoxelType internal_type(VoxelType type) { return parse_voxel_type(voxel_type_name(type)); }

// Runs `step` on every rank and throws the first failing rank's message on all of them.
template <class F>
void agreed(Communicator& comm, F&& step) {
  const std::string error = attempt(step);
  if (const std::string first = agreed_error(comm, error); !first.empty()) throw Error(first);
}

// The transfer function of `spec` (a preset, JSON text or a file), read on rank 0 and broadcast.
TransferFunction transfer_of(Communicator& comm, const std::string& spec) {
  Bytes text;
  agreed(comm, [&] {
    if (comm.rank() != 0) return;
    const std::string json = spec.find('{') != std::string::npos ? spec : transfer_function_text(spec);
    (void)parse_transfer_function(json, "transfer " + spec);
    text.resize(json.size());
    std::memcpy(text.data(), json.data(), json.size());
  });
  comm.broadcast(text, 0);
  return parse_transfer_function(std::string_view(reinterpret_cast<const char*>(text.data()), text.size()),
                                 "transfer " + spec);
}

// The transfer function of control points in the volume's units (parsed, hence checked, as JSON).
TransferFunction transfer_of(std::span<const TransferPoint> points, bool shading) {
  nlohmann::json opacity = nlohmann::json::array(), color = nlohmann::json::array();
  for (const TransferPoint& p : points) {
    opacity.push_back({p.value, p.opacity});
    color.push_back({p.value, p.r, p.g, p.b});
  }
  nlohmann::json json = {{"domain", "value"}, {"opacity", opacity}, {"color", color}};
  if (!shading) json["shading"] = false;
  return parse_transfer_function(json.dump(), "the transfer function's control points");
}

// Whether `a` and `b` composite alike (size and compositing options; the background is the
// Renderer's own, behind the result).
bool same_compositing(const RenderSettings& a, const RenderSettings& b) {
  return a.width == b.width && a.height == b.height && a.method == b.method && a.parts == b.parts &&
         a.remainder == b.remainder && a.wire == b.wire && a.radix == b.radix;
}

// Whether frames of `a` and `b` need the same frame loop: its pixel type (format, rounding) and
// every rendering setting but those a loop changes in place (the threads) or does not hold (the
// legend, drawn on the result).
bool same_loop(const RenderSettings& a, const RenderSettings& b) {
  if (a.rounding != b.rounding) return false;
  for (const SettingInfo& info : settings_table()) {
    if (info.compositing || info.name == "threads" || info.name == "legend") continue;
    if (setting_text(a, info.name) != setting_text(b, info.name)) return false;
  }
  return true;
}

template <class T>
std::string_view bytes_of(const std::vector<T>& values) {
  return {reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T)};
}

// The hash of the settings of `s` that every rank must share (all but the threads). Each field's
// text ends in a zero byte, so that no two settings hash alike by moving bytes between fields.
std::int64_t compositing_hash(const RenderSettings& s) {
  std::string text;
  for (const SettingInfo& info : settings_table())
    if (info.name != "threads") text += setting_text(s, info.name) + '\0';
  return agreement_hash(text);
}

// Throws one agreed Error on every rank when the ranks' sizes or compositing options in `s`
// differ, or when `error` (this rank's) is not empty on some rank.
// A rank that refuses the call (`s` null) knows none of the values.
void agree_on(Communicator& comm, const RenderSettings* s, std::string_view error) {
  using Value = std::optional<std::int64_t>;
  const AgreedField fields[] = {{"the image width", s ? Value(s->width) : std::nullopt},
                                {"the image height", s ? Value(s->height) : std::nullopt},
                                {"the settings", s ? Value(compositing_hash(*s)) : std::nullopt, nullptr, true}};
  if (const std::string message = disagreement(comm, fields, error); !message.empty()) throw Error(message);
}

}  // namespace

std::span<const VoxelType> voxel_types() {
  static constexpr VoxelType kTypes[] = {VoxelType::uint8, VoxelType::int8, VoxelType::uint16, VoxelType::int16,
                                         VoxelType::float32};
  return kTypes;
}

std::string_view voxel_type_name(VoxelType type) {
  static constexpr std::string_view kNames[] = {"uint8", "int8", "uint16", "int16", "float32"};
  const auto at = static_cast<std::size_t>(type);
  if (at < std::size(kNames)) return kNames[at];
  std::string list;
  for (const std::string_view name : kNames) list += (list.empty() ? "" : ", ") + std::string(name);
  throw Error("unknown voxel type " + std::to_string(static_cast<int>(type)) + " (expected " + list + ")");
}

// The frame loops of the pixel types a Renderer composites in (settings' format and rounding).
using AnyLoop = std::variant<std::monostate, FrameLoop<RGBA32>, FrameLoop<RGBA8>, FrameLoop<RGBA8Floor>,
                             FrameLoop<GA32>, FrameLoop<GA64>>;

// Calls f with a pixel of the type that `s` composites in.
template <class F>
void visit_pixel_type(const RenderSettings& s, F&& f) {
  const sortlast::PixelFormat format = parse_format(s.format);
  if (format == sortlast::PixelFormat::rgba8 && s.rounding == "down") return f(RGBA8Floor{});
  if (s.rounding != "nearest" && format != sortlast::PixelFormat::rgba8)
    throw Error("rounding " + s.rounding + " is for format rgba8, not " + s.format);
  visit_format(format, [&](auto pixel) {
    using P = decltype(pixel);
    if constexpr (std::is_same_v<P, RGBAZ32>) throw Error("format rgbaz32 is for depth compositing, not rendering");
    else f(pixel);
  });
}

class Renderer::Impl {
  // (First, the helpers whose return types the calls below deduce.)
  // Calls f with the frame loop in use.
  template <class F>
  decltype(auto) with_loop(F&& f) {
    return std::visit(
        [&](auto& loop) -> decltype(f(std::get<FrameLoop<RGBA32>>(loop_))) {
          if constexpr (std::is_same_v<std::decay_t<decltype(loop)>, std::monostate>)
            throw Error("the renderer was not made");
          else return f(loop);
        },
        loop_);
  }

  // A new frame loop of settings_' pixel type over the bricks (collective; checked already).
  void make_loop() {
    loop_.emplace<std::monostate>();  // the old loop goes first, with its compositor
    visit_pixel_type(settings_, [&](auto pixel) {
      loop_.emplace<FrameLoop<decltype(pixel)>>(*comm_, *bricks_, current_tf_, checked_);
    });
  }

  // One frame through `loop`: render, composite, the result as RGBA32 with the background.
  template <class P>
  RenderedFrame render_with(FrameLoop<P>& loop, const View& view, Target target) {
    comm_->barrier();
    const double start = seconds_now();
    Subimage* s = nullptr;
    agreed(*comm_, [&] { s = &loop.render({view.azimuth, view.elevation, view.zoom, view.perspective}); });
    stats_.rank_t_render = s->stats.seconds;
    stats_.rank_rendered = bricks_->owns_samples();
    const std::int64_t samples = s->stats.samples;
    const CompositeFrame<P>& frame = loop.composite({target.root, target.keep_distributed});
    stats_.ranks_compositing = loop.ranks_compositing();
    RenderedFrame out;
    out.width = frame.width;
    out.height = frame.height;
    std::span<const P> pixels;
    sortlast::Region region;
    if (target.keep_distributed) {
      pixels = frame.pixels;
      region = frame.piece;
    } else if (!frame.image.empty()) {
      pixels = frame.image;
      region = whole_image(frame.width, frame.height);
    }
    std::span<const RGBA32> rgba = as_rgba32(pixels, region, frame.width);
    if (!rgba.empty() && !settings_.background.empty()) rgba = behind(rgba, region, frame.width);
    if (!rgba.empty() && settings_.legend && !target.keep_distributed) rgba = with_legend(rgba, frame.width, frame.height);
    out.pixels = {reinterpret_cast<const float*>(rgba.data()), rgba.size() * 4};
    if (!rgba.empty()) out.region = {region.rect.x0, region.rect.y0, region.rect.x1, region.rect.y1, region.phase,
                                     region.stride, region.rows};
    const double t_frame = comm_->max(seconds_now() - start);
    const double t_render = comm_->max(stats_.rank_t_render);
    const double t_composite = comm_->max(frame.t_frame);
    const std::int64_t samples_all = comm_->sum(samples);
    const bool root = comm_->rank() == target.root;
    stats_.t_frame = root ? t_frame : 0;
    stats_.t_render = root ? t_render : 0;
    stats_.samples = root ? samples_all : 0;
    stats_.t_composite = root ? t_composite : 0;
    return out;
  }

 public:
  Impl(MPI_Comm base, RenderSettings settings) : comm_(make_communicator(base)), settings_(std::move(settings)) {}

  // The frame loop over `bricks`, after the settings are checked alike on every rank.
  void start(std::unique_ptr<SceneBricks> bricks, std::optional<VolumeRequest> request = std::nullopt) {
    bricks_ = std::move(bricks);
    request_ = std::move(request);
    if (request_) first_range_ = transfer_range({}, bricks_->info());
    TransferFunction tf;
    if (settings_.transfer_points.empty()) tf = transfer_of(*comm_, settings_.transfer);
    else agreed(*comm_, [&] { tf = transfer_of(settings_.transfer_points, settings_.shading); });
    current_tf_ = tf;
    const std::string error = attempt([&] { checked_ = checked_settings(settings_); });
    agree_on(*comm_, &settings_, error);
    make_loop();
  }

  RenderedFrame render(const View& view, Target target) {
    agreed(*comm_, [&] {
      if (target.root < 0 || target.root >= comm_->size())
        throw Error("root " + std::to_string(target.root) + " is not a rank of the communicator");
      if (!(view.zoom > 0) || !std::isfinite(view.zoom)) throw Error("zoom must be a positive number");
      if (!std::isfinite(view.azimuth) || !std::isfinite(view.elevation))
        throw Error("azimuth and elevation must be finite numbers of degrees");
    });
    return with_loop([&](auto& loop) { return render_with(loop, view, target); });
  }

  void update(const void* voxels) {
    if (!bricks_->callers()) throw Error("update() is for the caller's bricks; this renderer reads a volume");
    if (voxels != nullptr) voxels_ = voxels;
    agreed(*comm_, [&] {
      if (voxels_ == nullptr && !bricks_->brick().owned.empty())
        throw Error("rank " + std::to_string(comm_->rank()) + " gives its brick's voxels as a null pointer");
    });
    bricks_->reload(*comm_, voxels_);
    with_loop([&](auto& loop) { loop.prepare(current_tf_); });
  }

  void set_volume(const std::string& volume) {
    agreed(*comm_, [&] {
      if (!request_) throw Error("set_volume() is for a renderer that reads a volume; update() reads the caller's bricks again");
    });
    if (!series_) series_ = std::make_unique<SeriesReader>(*comm_, bricks_->partition());
    VolumeRequest request = *request_;
    request.spec = volume;
    double waited = 0;
    bool overlapped = false;
    Partition next;
    try {
      next = series_->take(request, waited, overlapped);
    } catch (const std::exception& e) {
      throw Error(e.what());
    }
    bricks_->next_step(std::move(next));
    with_loop([&](auto& loop) { loop.prepare(current_tf_); });
  }

  void prefetch_volume(const std::string& volume) {
    if (!request_) throw Error("prefetch_volume() is for a renderer that reads a volume");
    if (!series_) series_ = std::make_unique<SeriesReader>(*comm_, bricks_->partition());
    VolumeRequest request = *request_;
    request.spec = volume;
    series_->prefetch(request);
  }

  void set_transfer(TransferFunction tf, const std::string& spec, std::span<const TransferPoint> points,
                    bool shading) {
    current_tf_ = tf;
    with_loop([&](auto& loop) { loop.prepare(current_tf_); });
    settings_.transfer = spec;
    settings_.transfer_points.assign(points.begin(), points.end());
    settings_.shading = shading;
  }

  // Makes the frames to come with `next` (all but its transfer function, which is kept), after
  // every rank checked it and the ranks agreed on it. On an error every rank throws it and keeps
  // the settings it had. The size, the compositing options and the threads change the frame
  // loop in place (its compositor made anew only for a new size or options); the pixel format
  // and the rendering options make a new loop.
  void reconfigure(RenderSettings next) {
    next.transfer = settings_.transfer;
    next.transfer_points = settings_.transfer_points;
    next.shading = settings_.shading;
    FrameSettings fs;
    const bool renew = !same_loop(next, settings_);
    bool reshaped = false, threaded = false;
    const std::string error = attempt([&] {
      if (next.split != settings_.split)
        throw Error("split is chosen when the renderer is made (it cuts the bricks), not between frames");
      fs = checked_settings(next);
      if (renew) return;
      with_loop([&](auto& loop) {
        if (!same_compositing(next, settings_)) {
          loop.reshape(fs.width, fs.height, fs.compositing);
          reshaped = true;
        }
        if (fs.rendering.threads != checked_.rendering.threads) {
          loop.set_threads(fs.rendering.threads);
          threaded = true;
        }
      });
    });
    try {
      agree_on(*comm_, &next, error);
    } catch (const Error&) {
      // Back to the settings before, on the ranks that had taken the new ones.
      with_loop([&](auto& loop) {
        if (reshaped) loop.reshape(checked_.width, checked_.height, checked_.compositing);
        if (threaded) loop.set_threads(checked_.rendering.threads);
      });
      throw;
    }
    settings_ = std::move(next);
    checked_ = fs;
    if (renew) make_loop();
  }

  // This rank's part in a reconfigure() of the others that it refuses, for `reason`.
  [[noreturn]] void refuse_settings(std::string_view reason) {
    agree_on(*comm_, nullptr, reason.empty() ? "a rank refused the settings" : reason);
    throw Error(std::string(reason));  // not reached: the agreement throws on a refusing rank
  }

  ValueHistogram histogram(int bins) {
    ValueHistogram h;
    agreed(*comm_, [&] {
      if (bins < 1 || bins > 65536) throw Error("a histogram needs 1..65536 bins, not " + std::to_string(bins));
    });
    h.counts = value_histogram(*comm_, *bricks_, bins);
    h.min = bricks_->info().min_value;
    h.max = bricks_->info().max_value;
    return h;
  }

  Communicator& comm() { return *comm_; }
  const RenderStats& stats() const { return stats_; }
  const RenderSettings& settings() const { return settings_; }
  int threads() const { return checked_.rendering.threads; }
  const VolumeInfo& volume_info() const { return bricks_->info(); }
  void keep_voxels(const void* voxels) { voxels_ = voxels; }

 private:
  // The frame loop's settings for `s`, checked on this rank: every setting's value, the size,
  // the compositing options on this communicator, the background, the pixel type and what the
  // ray caster checks. Throws Error naming what is wrong.
  FrameSettings checked_settings(const RenderSettings& s) const {
    RenderSettings copy = s;
    for (const SettingInfo& info : settings_table())
      set_setting(copy, info.name, setting_text(s, info.name));  // each value's own check
    if (s.width < 1 || s.width > kMostPixels || s.height < 1 || s.height > kMostPixels)
      throw Error("image size " + std::to_string(s.width) + "x" + std::to_string(s.height) + " is not in 1.." +
                  std::to_string(kMostPixels) + " each way");
    if (!s.background.empty() && s.background.size() != 4)
      throw Error("background has " + std::to_string(s.background.size()) +
                  " values but the rendered pixels have 4 channels (premultiplied r, g, b, opacity)");
    visit_pixel_type(s, [](auto) {});
    FrameSettings fs = frame_settings_of(s, bricks_->info());
    // A volume the ranks read keeps the range of its first step (set_volume reads the next).
    if (!fs.rendering.value_range && first_range_) fs.rendering.value_range = *first_range_;
    (void)plan_for(fs.compositing, comm_->size(), comm_->rank(), fs.width, fs.height, parse_format(s.format));
    (void)BrickRenderer(Brick{}, bricks_->info(), current_tf_, fs.rendering);
    if (s.legend)  // its font, on every rank, so that a frame's root cannot fail alone
      (void)legend_layout(s.width, s.height, frame_legend(current_tf_, transfer_range(s.range, bricks_->info()), ""));
    return fs;
  }

  // `pixels` (width wide) as RGBA32 where `region` is: themselves, or converted into a buffer of
  // the Renderer's (made again only when the image size changes).
  template <class P>
  std::span<const RGBA32> as_rgba32(std::span<const P> pixels, const sortlast::Region& region, std::int64_t width) {
    if constexpr (std::is_same_v<P, RGBA32>) {
      return pixels;
    } else {
      if (pixels.empty()) return {};
      if (converted_.size() != pixels.size()) converted_ = PixelBuffer<RGBA32>(pixels.size());
      for_each_span(region, region.rect, width, [&](const Span& sp) {
        for (std::int64_t i = 0; i < sp.count; ++i) {
          const auto at = static_cast<std::size_t>(sp.start + i * sp.step);
          converted_[at] = rgba32_of(pixels[at]);
        }
      });
      return converted_;
    }
  }

  // The whole image `pixels` with the colour legend drawn on it, in a buffer of the Renderer's.
  std::span<const RGBA32> with_legend(std::span<const RGBA32> pixels, std::int64_t width, std::int64_t height) {
    if (legend_image_.size() != pixels.size()) legend_image_ = PixelBuffer<RGBA32>(pixels.size());
    std::copy(pixels.begin(), pixels.end(), legend_image_.begin());
    const LegendSpec spec =
        frame_legend(current_tf_, checked_.rendering.value_range.value_or(transfer_range(settings_.range, bricks_->info())),
                     legend_title(bricks_->info(), request_ ? request_->array : ""));
    draw_legend(reinterpret_cast<float*>(legend_image_.data()), width, height, spec);
    return legend_image_;
  }

  // `pixels` (width wide) with the background composited behind those of `region`, in a buffer
  // of the Renderer's, made again only when the image size changes.
  std::span<const RGBA32> behind(std::span<const RGBA32> pixels, const sortlast::Region& region, std::int64_t width) {
    RGBA32 b;
    for (int c = 0; c < 4; ++c) b.c[c] = static_cast<float>(settings_.background[static_cast<std::size_t>(c)]);
    if (with_background_.size() != pixels.size()) with_background_ = PixelBuffer<RGBA32>(pixels.size());
    for_each_span(region, region.rect, width, [&](const Span& sp) {
      for (std::int64_t i = 0; i < sp.count; ++i) {
        const auto at = static_cast<std::size_t>(sp.start + i * sp.step);
        with_background_[at] = over(pixels[at], b);
      }
    });
    return with_background_;
  }

  static constexpr std::int64_t kMostPixels = 16384;  // each way

  std::unique_ptr<Communicator> comm_;
  RenderSettings settings_;
  FrameSettings checked_;
  std::unique_ptr<SceneBricks> bricks_;
  AnyLoop loop_;
  TransferFunction current_tf_;
  const void* voxels_ = nullptr;
  RenderStats stats_;
  PixelBuffer<RGBA32> converted_, with_background_, legend_image_;
  std::optional<VolumeRequest> request_;             // the volume the ranks read (none: the caller's bricks)
  std::optional<std::array<double, 2>> first_range_;  // its first step's values
  std::unique_ptr<SeriesReader> series_;              // its steps after the first
};

Renderer::Renderer(MPI_Comm comm, const BrickSource& brick, RenderSettings settings) {
  translating([&] {
    impl_ = std::make_unique<Impl>(comm, std::move(settings));
    Communicator& c = impl_->comm();
    CallerBrickSpec spec;
    agreed(c, [&] { spec.type = internal_type(brick.type); });
    for (int a = 0; a < 3; ++a) {
      spec.dims[a] = brick.global_dims[static_cast<std::size_t>(a)];
      spec.spacing[a] = brick.spacing[static_cast<std::size_t>(a)];
      spec.voxels.lo[a] = brick.box.lo[static_cast<std::size_t>(a)];
      spec.voxels.hi[a] = brick.box.hi[static_cast<std::size_t>(a)];
    }
    spec.ghost = brick.ghost;
    impl_->keep_voxels(brick.voxels);
    impl_->start(std::make_unique<SceneBricks>(c, spec, brick.voxels));
  });
}

Renderer::Renderer(MPI_Comm comm, const VolumeSource& volume, RenderSettings settings) {
  translating([&] {
    impl_ = std::make_unique<Impl>(comm, std::move(settings));
    Communicator& c = impl_->comm();
    const VolumeRequest request{volume.volume, resolve_data_dir(volume.data_dir, source_data_dir()), std::nullopt,
                                volume.array};
    ReadOptions options;
    agreed(c, [&] {
      for (const double along : volume.rays_along)
        if (!(along >= 0 && along <= 1))
          throw Error("VolumeSource::rays_along must be 3 values in [0, 1] (rank " + std::to_string(c.rank()) + ")");
    });
    for (int a = 0; a < 3; ++a) {
      const double along = volume.rays_along[static_cast<std::size_t>(a)];
      // Every rank must cut the same tree.
      if (c.max(along) != c.min(along)) throw Error("the ranks give different VolumeSource::rays_along");
      options.rays_along[a] = along;
    }
    impl_->start(std::make_unique<SceneBricks>(read_partition(c, request, options)), request);
  });
}

Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

RenderedFrame Renderer::render(const View& view, Target target) {
  return translating([&] { return impl_->render(view, target); });
}

void Renderer::update(const void* voxels) {
  translating([&] { impl_->update(voxels); });
}

void Renderer::set_volume(const std::string& volume) {
  translating([&] { impl_->set_volume(volume); });
}

void Renderer::prefetch_volume(const std::string& volume) {
  translating([&] { impl_->prefetch_volume(volume); });
}

void Renderer::set_transfer(const std::string& transfer) {
  translating([&] { impl_->set_transfer(transfer_of(impl_->comm(), transfer), transfer, {}, true); });
}

void Renderer::set_transfer(std::span<const TransferPoint> points, bool shading) {
  translating([&] {
    std::string error = attempt([&] { (void)transfer_of(points, shading); });
    if (const std::string first = agreed_error(impl_->comm(), error); !first.empty()) throw Error(first);
    impl_->set_transfer(transfer_of(points, shading), impl_->settings().transfer, points, shading);
  });
}

ValueHistogram Renderer::histogram(int bins) {
  return translating([&] { return impl_->histogram(bins); });
}

void Renderer::set_size(std::int64_t width, std::int64_t height) {
  translating([&] {
    RenderSettings next = impl_->settings();
    next.width = width;
    next.height = height;
    impl_->reconfigure(std::move(next));
  });
}

void Renderer::set_method(const std::string& method) {
  translating([&] {
    RenderSettings next = impl_->settings();
    next.method = method;
    impl_->reconfigure(std::move(next));
  });
}

void Renderer::set_options(const Options& options) {
  translating([&] { impl_->reconfigure(with_options(impl_->settings(), options)); });
}

void Renderer::set_settings(const RenderSettings& settings) {
  translating([&] { impl_->reconfigure(settings); });
}

void Renderer::set(std::string_view name, std::string_view text) {
  translating([&] {
    RenderSettings next = impl_->settings();
    const std::string error = attempt([&] { set_setting(next, name, text); });
    if (!error.empty()) impl_->refuse_settings(error);
    impl_->reconfigure(std::move(next));
  });
}

void Renderer::set_threads(int threads) {
  translating([&] {
    RenderSettings next = impl_->settings();
    next.threads = threads;
    impl_->reconfigure(std::move(next));
  });
}

void Renderer::refuse_settings(std::string_view reason) {
  translating([&] { impl_->refuse_settings(reason); });
  throw Error(std::string(reason));  // not reached
}

const RenderStats& Renderer::stats() const { return impl_->stats(); }
const RenderSettings& Renderer::settings() const { return impl_->settings(); }

Options Renderer::options() const { return options_of(impl_->settings()); }

int Renderer::threads() const { return impl_->threads(); }
int Renderer::rank() const { return impl_->comm().rank(); }
int Renderer::size() const { return impl_->comm().size(); }
std::int64_t Renderer::width() const { return impl_->settings().width; }
std::int64_t Renderer::height() const { return impl_->settings().height; }
std::array<double, 6> Renderer::bounds() const { return impl_->volume_info().bounds(); }
std::array<double, 3> Renderer::spacing() const {
  const Vec3d& s = impl_->volume_info().spacing;
  return {s[0], s[1], s[2]};
}

void write_png(const std::string& path, const RenderedFrame& frame) {
  const std::size_t pixels = static_cast<std::size_t>(frame.width) * static_cast<std::size_t>(frame.height);
  const Region& r = frame.region;
  const bool whole = r.x0 == 0 && r.y0 == 0 && r.x1 == frame.width && r.y1 == frame.height && r.stride == 1;
  if (frame.width <= 0 || frame.height <= 0 || frame.pixels.size() != pixels * 4 || frame.pixels.data() == nullptr ||
      !whole)
    throw Error("cannot write " + path + ": the frame holds no whole image (it is on the root alone, and not kept "
                "distributed)");
  write_png(path, frame.pixels.data(), frame.width, frame.height);
}

void write_png(const std::string& path, const float* rgba, std::int64_t width, std::int64_t height) {
  if (rgba == nullptr) throw Error("cannot write " + path + ": the pixels are NULL");
  if (width <= 0 || height <= 0) throw Error("cannot write " + path + ": an image of no pixels");
  const auto pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  const std::span<const RGBA32> image(reinterpret_cast<const RGBA32*>(rgba), pixels);
  try {
    const std::vector<std::uint8_t> rgb = display_rgb(image);
    sortlast::write_png(path, width, height, 3, rgb.data());
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(e.what());
  }
}

}  // namespace sortlast::api
