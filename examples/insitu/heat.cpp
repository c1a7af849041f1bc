// In-situ rendering of a small simulation: the 3-D heat equation on an MPI_Cart block grid,
// each rank owning one block of the field and no ghost layer (neighbours' faces travel in
// buffers of their own). Every N steps each rank hands its own block to a sortlast::api::Renderer
// made once; rank 0 writes the frame as heat_NNNN.png.
//   mpirun -n 4 heat [steps=60] [every=20] [folder=.]
#include <mpi.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <sortlast/render.hpp>

namespace {

constexpr std::array<std::int64_t, 3> kGlobal{48, 40, 36};  // the whole field's voxels (x, y, z)

// This rank's block of the field: u[(z * ny + y) * nx + x] over [lo, hi), with the faces its
// neighbours send before each step.
struct Block {
  std::array<std::int64_t, 3> lo{}, hi{}, n{};
  std::vector<float> u, next;
  std::array<std::vector<float>, 6> faces;  // received: -x, +x, -y, +y, -z, +z (empty: outside)
  std::array<int, 6> neighbour{};

  std::int64_t at(std::int64_t x, std::int64_t y, std::int64_t z) const { return (z * n[1] + y) * n[0] + x; }

  // The value at local (x, y, z), which may lie one layer outside the block (then a neighbour's
  // face, or 0 beyond the domain: the walls are held cold).
  float value(std::int64_t x, std::int64_t y, std::int64_t z) const {
    const std::int64_t p[3] = {x, y, z};
    for (int a = 0; a < 3; ++a)
      if (p[a] < 0 || p[a] >= n[a]) {
        const auto& face = faces[static_cast<std::size_t>(2 * a + (p[a] < 0 ? 0 : 1))];
        if (face.empty()) return 0.0f;
        const int b = (a + 1) % 3, c = (a + 2) % 3;  // the face's axes, b fastest
        return face[static_cast<std::size_t>(p[c] * n[b] + p[b])];
      }
    return u[static_cast<std::size_t>(at(x, y, z))];
  }
};

// Sends each neighbour the block's face towards it and receives its face back.
void exchange_faces(Block& blk, MPI_Comm cart) {
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    for (int side = 0; side < 2; ++side) {
      std::vector<float> mine(static_cast<std::size_t>(blk.n[b] * blk.n[c]));
      for (std::int64_t j = 0; j < blk.n[c]; ++j)
        for (std::int64_t i = 0; i < blk.n[b]; ++i) {
          std::int64_t p[3];
          p[a] = side == 0 ? 0 : blk.n[a] - 1;
          p[b] = i;
          p[c] = j;
          mine[static_cast<std::size_t>(j * blk.n[b] + i)] = blk.u[static_cast<std::size_t>(blk.at(p[0], p[1], p[2]))];
        }
      // My face on `side` goes to that neighbour; the opposite neighbour's comes into faces[opposite].
      const int to = blk.neighbour[static_cast<std::size_t>(2 * a + side)];
      const int from = blk.neighbour[static_cast<std::size_t>(2 * a + 1 - side)];
      auto& in = blk.faces[static_cast<std::size_t>(2 * a + 1 - side)];
      in.assign(from == MPI_PROC_NULL ? 0 : mine.size(), 0.0f);
      MPI_Sendrecv(mine.data(), to == MPI_PROC_NULL ? 0 : static_cast<int>(mine.size()), MPI_FLOAT, to, a, in.data(),
                   static_cast<int>(in.size()), MPI_FLOAT, from, a, cart, MPI_STATUS_IGNORE);
    }
  }
}

// One explicit step of du/dt = laplacian(u) + heat from three fixed sources.
void step(Block& blk, int t) {
  const float dt = 0.12f;
  for (std::int64_t z = 0; z < blk.n[2]; ++z)
    for (std::int64_t y = 0; y < blk.n[1]; ++y)
      for (std::int64_t x = 0; x < blk.n[0]; ++x) {
        const float c = blk.value(x, y, z);
        const float lap = blk.value(x - 1, y, z) + blk.value(x + 1, y, z) + blk.value(x, y - 1, z) +
                          blk.value(x, y + 1, z) + blk.value(x, y, z - 1) + blk.value(x, y, z + 1) - 6 * c;
        const double gx = static_cast<double>(blk.lo[0] + x), gy = static_cast<double>(blk.lo[1] + y),
                     gz = static_cast<double>(blk.lo[2] + z);
        double source = 0;
        const double centres[3][3] = {{12, 10, 10}, {34, 28, 18}, {24, 16 + 8 * std::sin(0.05 * t), 28}};
        for (const auto& s : centres)
          source += std::exp(-((gx - s[0]) * (gx - s[0]) + (gy - s[1]) * (gy - s[1]) + (gz - s[2]) * (gz - s[2])) / 8.0);
        blk.next[static_cast<std::size_t>(blk.at(x, y, z))] = c + dt * (lap + static_cast<float>(0.6 * source));
      }
  blk.u.swap(blk.next);
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  const int steps = argc > 1 ? std::atoi(argv[1]) : 60, every = argc > 2 ? std::atoi(argv[2]) : 20;
  const std::string folder = argc > 3 ? argv[3] : ".";
  int size = 1, rank = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  int dims[3] = {0, 0, 0}, periodic[3] = {0, 0, 0}, coords[3];
  MPI_Dims_create(size, 3, dims);
  MPI_Comm cart;
  MPI_Cart_create(MPI_COMM_WORLD, 3, dims, periodic, 1, &cart);
  MPI_Comm_rank(cart, &rank);
  MPI_Cart_coords(cart, rank, 3, coords);
  Block blk;
  for (int a = 0; a < 3; ++a) {
    const auto s = static_cast<std::size_t>(a);
    blk.lo[s] = kGlobal[s] * coords[a] / dims[a];
    blk.hi[s] = kGlobal[s] * (coords[a] + 1) / dims[a];
    blk.n[s] = blk.hi[s] - blk.lo[s];
    MPI_Cart_shift(cart, a, 1, &blk.neighbour[2 * s], &blk.neighbour[2 * s + 1]);
  }
  blk.u.assign(static_cast<std::size_t>(blk.n[0] * blk.n[1] * blk.n[2]), 0.0f);
  blk.next = blk.u;

  // The renderer over this rank's own block, made once; update() before each frame.
  sortlast::api::BrickSource brick;
  brick.voxels = blk.u.data();
  brick.type = sortlast::api::VoxelType::float32;
  brick.box = {blk.lo, blk.hi};
  brick.global_dims = kGlobal;
  sortlast::api::RenderSettings settings;
  settings.width = 320;
  settings.height = 320;
  settings.threads = 1;
  settings.transfer_points = {{0.0, 0.0, 0.0, 0.5, 0.0}, {0.15, 0.1, 0.3, 1.0, 0.03}, {0.6, 1.0, 0.8, 0.1, 0.25},
                              {1.5, 1.0, 0.2, 0.0, 0.8}};
  try {
    sortlast::api::Renderer renderer(cart, brick, settings);
    for (int t = 1; t <= steps; ++t) {
      exchange_faces(blk, cart);
      step(blk, t);
      if (t % every != 0) continue;
      renderer.update(blk.u.data());  // step() swaps buffers, so the voxels move
      const sortlast::api::RenderedFrame frame = renderer.render({30.0 + t, 25, 1, false});
      if (rank == 0) {
        char name[32];
        std::snprintf(name, sizeof name, "/heat_%04d.png", t);
        sortlast::api::write_png(folder + name, frame);
        std::printf("step %d: heat_%04d.png in %.3f s\n", t, t, renderer.stats().t_frame);
      }
    }
  } catch (const sortlast::api::Error& e) {
    std::fprintf(stderr, "heat: %s\n", e.what());
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  MPI_Comm_free(&cart);
  MPI_Finalize();
  return 0;
}
