// The SIMD renderer's entry points (raycast_simd.cpp), and its hooks for tests. Internal to the
// render library: raycast.cpp calls it for the tiles of a brick it can cast.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sortlast/image/image.hpp"
#include "sortlast/partition/brick.hpp"
#include "sortlast/render/raycast.hpp"

namespace sortlast::raycast {

struct View;

// True when the SIMD renderer can cast `brick`: at least 2 stored voxels a side and 4 in all,
// and every byte offset of its voxels fits in 32 bits (the lanes' gather offsets).
bool simd_can_cast(const Brick& brick);

// Casts the rays of the pixels of `tile` into `image` like the scalar renderer, with packets
// of samples along each ray as SIMD lanes; `shade` as the transfer function says. Adds what it
// did to `counts`. Needs simd_can_cast(*view.brick).
void cast_tile_simd(const View& view, bool shade, const Rect& tile, Image<RGBA32>& image, RayCounts& counts);

// The name of the instruction set the SIMD renderer runs on in this process ("AVX2", "SSE4").
const char* simd_target_name();

}  // namespace sortlast::raycast

namespace sortlast {

// Test hooks. The instruction sets compiled in and supported by this CPU, best first, and
// forcing one of them by name (an empty name restores the best one); throws
// std::invalid_argument for a name not in simd_targets().
std::vector<std::string> simd_targets();
void force_simd_target_for_testing(const std::string& name);

// When on, the SIMD renderer drops the last live lane of every packet (a broken lane mask),
// which the tests comparing it with the scalar renderer must catch.
void set_simd_fault_for_testing(bool on);
bool simd_fault_for_testing();

}  // namespace sortlast
