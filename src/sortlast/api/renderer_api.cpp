// The public C++ rendering API (include/sortlast/render.hpp): a shell over the frame loop of
// pipeline/. It maps the public names onto the internal ones and turns every internal exception
// into api::Error; every check that can fail on some ranks only is agreed before it throws.
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>

#include <nlohmann/json.hpp>

#include "sortlast/api/translating.hpp"
#include "sortlast/comm/mpi_comm.hpp"
#include "sortlast/partition/read_partition.hpp"
#include "sortlast/pipeline/frame_loop.hpp"
#include "sortlast/pipeline/value_histogram.hpp"
#include "sortlast/render.hpp"
#include "sortlast/render/threads.hpp"
#include "sortlast/volume/load.hpp"

namespace sortlast::api {
namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}


sortlast::VoxelType internal_type(VoxelType type) {
  switch (type) {
    case VoxelType::uint8: return sortlast::VoxelType::uint8;
    case VoxelType::int8: return sortlast::VoxelType::int8;
    case VoxelType::uint16: return sortlast::VoxelType::uint16;
    case VoxelType::int16: return sortlast::VoxelType::int16;
    case VoxelType::float32: return sortlast::VoxelType::float32;
  }
  throw Error("unknown voxel type " + std::to_string(static_cast<int>(type)) +
              " (expected uint8, int8, uint16, int16 or float32)");
}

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

}  // namespace

class Renderer::Impl {
 public:
  Impl(MPI_Comm base, RenderSettings settings) : comm_(make_communicator(base)), settings_(std::move(settings)) {}

  // The frame loop over `bricks`, after the settings are checked alike on every rank.
  void start(std::unique_ptr<SceneBricks> bricks) {
    bricks_ = std::move(bricks);
    TransferFunction tf;
    if (settings_.transfer_points.empty()) tf = transfer_of(*comm_, settings_.transfer);
    else agreed(*comm_, [&] { tf = transfer_of(settings_.transfer_points, settings_.shading); });
    current_tf_ = tf;
    agreed(*comm_, [&] {
      if (settings_.width < 1 || settings_.width > 16384 || settings_.height < 1 || settings_.height > 16384)
        throw Error("image size " + std::to_string(settings_.width) + "x" + std::to_string(settings_.height) +
                    " is not in 1..16384 each way");
      FrameSettings fs;
      fs.width = settings_.width;
      fs.height = settings_.height;
      fs.compositing.method = parse_method(settings_.method);
      fs.rendering.step = settings_.step;
      fs.skip_empty_ranks = settings_.skip_empty_ranks;
      fs.rendering.threads = settings_.threads > 0 ? settings_.threads : default_render_threads(ranks_on_this_node());
      if (!fs.compositing.method.serial)
        (void)plan_for(fs.compositing, comm_->size(), comm_->rank(), fs.width, fs.height, sortlast::PixelFormat::rgba32);
      // Checks what the renderer checks, before the collective compositor is made.
      (void)BrickRenderer(Brick{}, bricks_->info(), tf, fs.rendering);
      settings_checked_ = fs;
    });
    loop_.emplace(*comm_, *bricks_, tf, settings_checked_);
  }

  RenderedFrame render(const View& view, Target target) {
    agreed(*comm_, [&] {
      if (target.root < 0 || target.root >= comm_->size())
        throw Error("root " + std::to_string(target.root) + " is not a rank of the communicator");
      if (!(view.zoom > 0) || !std::isfinite(view.zoom)) throw Error("zoom must be a positive number");
      if (!std::isfinite(view.azimuth) || !std::isfinite(view.elevation))
        throw Error("azimuth and elevation must be finite numbers of degrees");
    });
    comm_->barrier();
    const double start = now();
    Subimage* s = nullptr;
    agreed(*comm_, [&] { s = &loop_->render({view.azimuth, view.elevation, view.zoom, view.perspective}); });
    stats_.rank_t_render = s->stats.seconds;
    stats_.rank_rendered = bricks_->owns_samples();
    const std::int64_t samples = s->stats.samples;
    const CompositeFrame<RGBA32>& frame =
        loop_->composite({target.root, target.keep_distributed});
    stats_.ranks_compositing = loop_->ranks_compositing();
    const double t_frame = comm_->max(now() - start);
    const double t_render = comm_->max(stats_.rank_t_render);
    const std::int64_t samples_all = comm_->sum(samples);
    const bool root = comm_->rank() == target.root;
    stats_.t_frame = root ? t_frame : 0;
    stats_.t_render = root ? t_render : 0;
    stats_.samples = root ? samples_all : 0;
    stats_.t_composite = root ? frame.t_frame : 0;
    RenderedFrame out;
    out.width = frame.width;
    out.height = frame.height;
    if (target.keep_distributed) {
      out.pixels = {reinterpret_cast<const float*>(frame.pixels.data()), frame.pixels.size() * 4};
      const sortlast::Region& r = frame.piece;
      out.region = {r.rect.x0, r.rect.y0, r.rect.x1, r.rect.y1, r.phase, r.stride};
    } else if (!frame.image.empty()) {
      out.pixels = {reinterpret_cast<const float*>(frame.image.data()), frame.image.size() * 4};
      out.region = {0, 0, frame.width, frame.height, 0, 1};
    }
    return out;
  }

  void update(const void* voxels) {
    if (!bricks_->callers()) throw Error("update() is for the caller's bricks; this renderer reads a volume");
    if (voxels != nullptr) voxels_ = voxels;
    agreed(*comm_, [&] {
      if (voxels_ == nullptr && !bricks_->brick().owned.empty())
        throw Error("rank " + std::to_string(comm_->rank()) + " gives its brick's voxels as a null pointer");
    });
    bricks_->reload(*comm_, voxels_);
    loop_->prepare(current_tf_);
  }

  void set_transfer(TransferFunction tf) {
    current_tf_ = tf;
    loop_->prepare(current_tf_);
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
  void keep_voxels(const void* voxels) { voxels_ = voxels; }

 private:
  std::unique_ptr<Communicator> comm_;
  RenderSettings settings_;
  FrameSettings settings_checked_;
  std::unique_ptr<SceneBricks> bricks_;
  std::optional<FrameLoop<RGBA32>> loop_;
  TransferFunction current_tf_;
  const void* voxels_ = nullptr;
  RenderStats stats_;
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
    const VolumeRequest request{volume.volume, resolve_data_dir(volume.data_dir, source_data_dir()), std::nullopt};
    impl_->start(std::make_unique<SceneBricks>(read_partition(c, request)));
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

void Renderer::set_transfer(const std::string& transfer) {
  translating([&] { impl_->set_transfer(transfer_of(impl_->comm(), transfer)); });
}

void Renderer::set_transfer(std::span<const TransferPoint> points, bool shading) {
  translating([&] {
    std::string error = attempt([&] { (void)transfer_of(points, shading); });
    if (const std::string first = agreed_error(impl_->comm(), error); !first.empty()) throw Error(first);
    impl_->set_transfer(transfer_of(points, shading));
  });
}

ValueHistogram Renderer::histogram(int bins) {
  return translating([&] { return impl_->histogram(bins); });
}

const RenderStats& Renderer::stats() const { return impl_->stats(); }
int Renderer::rank() const { return impl_->comm().rank(); }
int Renderer::size() const { return impl_->comm().size(); }
std::int64_t Renderer::width() const { return impl_->settings().width; }
std::int64_t Renderer::height() const { return impl_->settings().height; }

}  // namespace sortlast::api
