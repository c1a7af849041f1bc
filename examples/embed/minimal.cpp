// mpirun -n 4 ./minimal_cpp: each rank draws a half-transparent square, rank 0 gets the composite.
#include <mpi.h>

#include <cstdio>
#include <vector>

#include <sortlast/sortlast.hpp>

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rc = 0;
  try {
    constexpr int kWidth = 64, kHeight = 48;
    sortlast::api::Compositor compositor(MPI_COMM_WORLD, kWidth, kHeight, sortlast::api::PixelFormat::rgba32,
                                         {.method = "bsbrc", .background = {0.0, 0.0, 0.0, 1.0}});
    const int rank = compositor.rank();
    std::vector<float> image(4 * kWidth * kHeight, 0.0f);  // premultiplied RGBA, blank
    for (int y = 8; y < 40; ++y)
      for (int x = 4 * rank; x < 4 * rank + 32 && x < kWidth; ++x) {
        float* p = &image[static_cast<std::size_t>(4 * (y * kWidth + x))];
        p[0] = 0.5f, p[1] = 0.1f * static_cast<float>(rank), p[2] = 0.0f, p[3] = 0.5f;
      }
    for (int frame = 0; frame < 2; ++frame) {  // the same compositor for every frame
      const sortlast::api::Frame result = compositor.composite(std::span<const float>(image), {}, {.root = 0});
      if (rank == 0) {
        const float* p = result.pixels_as<float>().data() + 4 * (20 * kWidth + 20);
        std::printf("frame %d, pixel (20, 20): %g %g %g %g, m_max %lld bytes\n", frame, p[0], p[1], p[2], p[3],
                    static_cast<long long>(compositor.stats().m_max));
      }
    }
  } catch (const sortlast::api::Error& e) {
    std::fprintf(stderr, "sortlast: %s\n", e.what());
    rc = 1;
  }
  MPI_Finalize();
  return rc;
}
