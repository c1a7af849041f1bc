// The rendering API from a project of its own: every rank renders its k-d brick of a synthetic
// sphere (sortlast reads its own part of it), rank 0 gets the frame, at full and at half size,
// and checks that it shows something. Run with mpirun -n 2 render_cpp.
#include <mpi.h>

#include <cstdio>

#include <sortlast/render.hpp>

namespace {

// The opacity summed over the frame's pixels (premultiplied RGBA floats).
double total_opacity(const sortlast::api::RenderedFrame& frame) {
  double total = 0;
  for (std::size_t i = 3; i < frame.pixels.size(); i += 4) total += frame.pixels[i];
  return total;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int failed = 0;
  try {
    sortlast::api::RenderSettings settings;
    settings.width = 64;
    settings.height = 48;
    settings.transfer = "cube";
    settings.threads = 1;
    sortlast::api::Renderer renderer(MPI_COMM_WORLD, sortlast::api::VolumeSource{"sphere:32", ""}, settings);
    for (const long long width : {64, 32}) {
      renderer.set_size(width, width * 3 / 4);
      const sortlast::api::RenderedFrame frame = renderer.render({30, 20, 1, false});
      if (renderer.rank() == 0) {
        const double opacity = total_opacity(frame);
        const bool sized = frame.width == width && frame.pixels.size() == static_cast<std::size_t>(width * (width * 3 / 4) * 4);
        std::printf("render_cpp: %lldx%lld on %d ranks, opacity %.1f in %.4f s\n", width, width * 3 / 4,
                    renderer.size(), opacity, renderer.stats().t_frame);
        if (!sized || opacity < 0.05 * static_cast<double>(frame.width * frame.height)) failed = 1;
      }
    }
  } catch (const sortlast::api::Error& e) {
    std::fprintf(stderr, "render_cpp: %s\n", e.what());
    failed = 1;
  }
  MPI_Allreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  MPI_Finalize();
  return failed;
}
