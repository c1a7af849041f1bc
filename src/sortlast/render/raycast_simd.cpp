// The SIMD renderer: the scalar renderer's ray interval, block skipper and accumulation
// (raycast_steps.hpp), with the sample and shade steps on packets of consecutive lattice
// samples of one ray, one sample a lane. Compiled once per instruction set (Highway's
// foreach_target); the best one the CPU has is chosen at run time.
//
// Positions are floats, relative to the brick's owned box: the ray's first owned sample placed
// in double as the scalar renderer does, plus (k - k_begin) float steps; the lattice index k
// stays an exact integer, so ownership (the ray interval) is the scalar renderer's.
// Gathers read the 8 corner values, and for shaded packets the 24 further voxels that central
// differences at the corners need, as 32-bit words of two voxels for 8- and 16-bit types.
#include "sortlast/render/raycast_simd.hpp"

#include <atomic>
#include <bit>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include "sortlast/render/raycast_steps.hpp"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "sortlast/render/raycast_simd.cpp"
#include "hwy/foreach_target.h"  // IWYU pragma: keep
#include "hwy/highway.h"

static_assert(std::endian::native == std::endian::little, "the voxel pair gathers assume little-endian words");

HWY_BEFORE_NAMESPACE();
namespace sortlast::raycast {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using DU = hn::RebindToUnsigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;
using MF = hn::Mask<DF>;
using MI = hn::Mask<DI>;

// Float lanes truncated to int32, for values known to be in range (positions inside the
// brick or a few steps past it, table indices): x86's conversion alone, without the
// saturation of lanes out of range that ConvertTo adds (four more instructions each).
HWY_INLINE VI truncate_in_range(VF v) {
#if HWY_TARGET == HWY_AVX2
  return VI{_mm256_cvttps_epi32(v.raw)};
#elif HWY_TARGET == HWY_SSE4 || HWY_TARGET == HWY_SSSE3
  return VI{_mm_cvttps_epi32(v.raw)};
#else
  return hn::ConvertTo(DI(), v);
#endif
}

// Voxels i and i + 1 of every lane as floats (i + 1 must be a stored voxel): one 32-bit gather
// for 8- and 16-bit voxels, two for floats. `last4` is the voxel count minus 4, where the
// 4-byte words of 8-bit voxels start at the latest.
template <StoredVoxel T>
HWY_INLINE void load_pair(const T* vox, VI i, VI last4, VF& lo, VF& hi) {
  const DF df;
  const DI di;
  const DU du;
  if constexpr (std::is_same_v<T, float>) {
    (void)last4;
    lo = hn::GatherIndex(df, vox, i);
    hi = hn::GatherIndex(df, vox + 1, i);
  } else if constexpr (sizeof(T) == 2) {
    (void)last4;
    const VI w = hn::GatherOffset(di, reinterpret_cast<const std::int32_t*>(vox), hn::ShiftLeft<1>(i));
    if constexpr (std::is_signed_v<T>) {
      lo = hn::ConvertTo(df, hn::ShiftRight<16>(hn::ShiftLeft<16>(w)));
      hi = hn::ConvertTo(df, hn::ShiftRight<16>(w));
    } else {
      lo = hn::ConvertTo(df, hn::And(w, hn::Set(di, 0xFFFF)));
      hi = hn::ConvertTo(df, hn::BitCast(di, hn::ShiftRight<16>(hn::BitCast(du, w))));
    }
  } else {
    const VI at = hn::Min(i, last4);
    const VI w = hn::GatherOffset(di, reinterpret_cast<const std::int32_t*>(vox), at);
    const VI x = hn::BitCast(di, hn::BitCast(du, w) >> hn::BitCast(du, hn::ShiftLeft<3>(hn::Sub(i, at))));
    if constexpr (std::is_signed_v<T>) {
      lo = hn::ConvertTo(df, hn::ShiftRight<24>(hn::ShiftLeft<24>(x)));
      hi = hn::ConvertTo(df, hn::ShiftRight<24>(hn::ShiftLeft<16>(x)));
    } else {
      lo = hn::ConvertTo(df, hn::And(x, hn::Set(di, 0xFF)));
      hi = hn::ConvertTo(df, hn::And(hn::ShiftRight<8>(x), hn::Set(di, 0xFF)));
    }
  }
}

// Voxels i - 1 and i + 2 of every lane as floats (i - 1 to i + 2 must be stored voxels): the
// ends of the row of four that central differences along x need around a cell's x-pair. One
// 32-bit gather for 8-bit voxels, two 64-bit gathers of four voxels for 16-bit ones, two
// gathers for floats.
template <StoredVoxel T>
HWY_INLINE void load_row_ends(const T* vox, VI i, VF& before, VF& after) {
  const DF df;
  const DI di;
  const DU du;
  const VI first = hn::Sub(i, hn::Set(di, 1));
  if constexpr (std::is_same_v<T, float>) {
    before = hn::GatherIndex(df, vox, first);
    after = hn::GatherIndex(df, vox + 3, first);
  } else if constexpr (sizeof(T) == 1) {
    const VI w = hn::GatherOffset(di, reinterpret_cast<const std::int32_t*>(vox), first);
    if constexpr (std::is_signed_v<T>) {
      before = hn::ConvertTo(df, hn::ShiftRight<24>(hn::ShiftLeft<24>(w)));
      after = hn::ConvertTo(df, hn::ShiftRight<24>(w));
    } else {
      before = hn::ConvertTo(df, hn::And(w, hn::Set(di, 0xFF)));
      after = hn::ConvertTo(df, hn::BitCast(di, hn::ShiftRight<24>(hn::BitCast(du, w))));
    }
  } else {
#if HWY_TARGET != HWY_SCALAR
    // Words of four 16-bit voxels: the low halves hold i - 1, the high halves i + 2.
    const hn::Half<DI> dh;
    const hn::Repartition<std::int64_t, DI> d64;
    const VI bytes = hn::ShiftLeft<1>(first);
    const auto* base = reinterpret_cast<const std::int64_t*>(vox);
    const VI lo = hn::BitCast(di, hn::GatherOffset(d64, base, hn::PromoteTo(d64, hn::LowerHalf(dh, bytes))));
    const VI hi = hn::BitCast(di, hn::GatherOffset(d64, base, hn::PromoteTo(d64, hn::UpperHalf(dh, bytes))));
    const VI low_words = hn::ConcatEven(di, hi, lo), high_words = hn::ConcatOdd(di, hi, lo);
    if constexpr (std::is_signed_v<T>) {
      before = hn::ConvertTo(df, hn::ShiftRight<16>(hn::ShiftLeft<16>(low_words)));
      after = hn::ConvertTo(df, hn::ShiftRight<16>(high_words));
    } else {
      before = hn::ConvertTo(df, hn::And(low_words, hn::Set(di, 0xFFFF)));
      after = hn::ConvertTo(df, hn::BitCast(di, hn::ShiftRight<16>(hn::BitCast(du, high_words))));
    }
#else
    VF unused;
    const VI none = hn::Set(di, std::numeric_limits<std::int32_t>::max());
    load_pair(vox, first, none, before, unused);
    load_pair(vox, hn::Add(i, hn::Set(di, 1)), none, unused, after);
#endif
  }
}

// Pairs of floats per lane: (table[2 i], table[2 i + 1]) as (even, odd), through gathers of
// 8-byte words, half the lanes at a time.
HWY_INLINE void load_float_pairs(const float* table, VI i, VF& even, VF& odd) {
  const DF df;
#if HWY_TARGET != HWY_SCALAR
  const DI di;
  const hn::Half<DI> dh;
  const hn::Repartition<std::int64_t, DI> d64;
  const auto* base = reinterpret_cast<const std::int64_t*>(table);
  const VI lo = hn::BitCast(di, hn::GatherIndex(d64, base, hn::PromoteTo(d64, hn::LowerHalf(dh, i))));
  const VI hi = hn::BitCast(di, hn::GatherIndex(d64, base, hn::PromoteTo(d64, hn::UpperHalf(dh, i))));
  even = hn::BitCast(df, hn::ConcatEven(di, hi, lo));
  odd = hn::BitCast(df, hn::ConcatOdd(di, hi, lo));
#else
  const VI twice = hn::ShiftLeft<1>(i);
  even = hn::GatherIndex(df, table, twice);
  odd = hn::GatherIndex(df, table + 1, twice);
#endif
}

// What the lanes of one brick share: its strides and cell bounds as lane values.
struct BrickLanes {
  std::int32_t nx = 0, nxy = 0;
  VI last4, max_cell[3];
  VI below_interior[3], interior_end[3];  // cells in (below, end) have central differences

  explicit BrickLanes(const View& view) {
    const DI di;
    const Brick& b = *view.brick;
    nx = static_cast<std::int32_t>(b.dims[0]);
    nxy = static_cast<std::int32_t>(b.dims[0] * b.dims[1]);
    last4 = hn::Set(di, static_cast<std::int32_t>(b.voxel_count() - 4));
    for (int a = 0; a < 3; ++a) {
      max_cell[a] = hn::Set(di, static_cast<std::int32_t>(b.dims[a] - 2));
      // cell >= 1, cell + 2 < dims, and the same in volume coordinates (see cell_gradients).
      below_interior[a] = hn::Set(di, static_cast<std::int32_t>(std::max<std::int64_t>(1, 1 - b.origin[a]) - 1));
      interior_end[a] =
          hn::Set(di, static_cast<std::int32_t>(std::min(b.dims[a] - 2, view.volume_dims[a] - 2 - b.origin[a])));
    }
  }
};

// One packet's samples after the sample step: cells, fractions and corner values.
struct Packet {
  VI cell[3], base;  // stored cell coordinates and the index of its voxel (0, 0, 0)
  VF f[3];           // fractions within the cell
  VF c[8];           // corner values, corner j at offset (j & 1, j >> 1 & 1, j >> 2 & 1)
  VF value;          // the trilinear value
  VI low[8], high[8];  // sample_records: each corner's record, its low and high 32-bit halves
};

// The cells and fractions of positions q (stored voxel coordinates), clamped to the stored
// voxels so that lanes past a run's end read valid voxels too.
HWY_INLINE void locate_lanes(const BrickLanes& bl, const VF q[3], Packet& p) {
  const DF df;
  const DI di;
  for (int a = 0; a < 3; ++a) {
    p.cell[a] = hn::Min(hn::Max(truncate_in_range(q[a]), hn::Zero(di)), bl.max_cell[a]);
    p.f[a] = hn::Sub(q[a], hn::ConvertTo(df, p.cell[a]));
  }
  p.base = hn::Add(p.cell[0], hn::Add(hn::Mul(p.cell[1], hn::Set(di, bl.nx)), hn::Mul(p.cell[2], hn::Set(di, bl.nxy))));
}

// The trilinear value from the corner values and fractions.
HWY_INLINE void interpolate_lanes(Packet& p) {
  const VF fx = p.f[0], fy = p.f[1], fz = p.f[2];
  const VF c00 = hn::Add(p.c[0], hn::Mul(fx, hn::Sub(p.c[1], p.c[0])));
  const VF c10 = hn::Add(p.c[2], hn::Mul(fx, hn::Sub(p.c[3], p.c[2])));
  const VF c01 = hn::Add(p.c[4], hn::Mul(fx, hn::Sub(p.c[5], p.c[4])));
  const VF c11 = hn::Add(p.c[6], hn::Mul(fx, hn::Sub(p.c[7], p.c[6])));
  const VF c0 = hn::Add(c00, hn::Mul(fy, hn::Sub(c10, c00))), c1 = hn::Add(c01, hn::Mul(fy, hn::Sub(c11, c01)));
  p.value = hn::Add(c0, hn::Mul(fz, hn::Sub(c1, c0)));
}

// The sample step: the cells and trilinear values at positions q (stored voxel coordinates).
template <StoredVoxel T>
HWY_INLINE void sample_lanes(const BrickLanes& bl, const T* vox, const VF q[3], Packet& p) {
  const DI di;
  locate_lanes(bl, q, p);
  const std::int32_t row[4] = {0, bl.nx, bl.nxy, bl.nxy + bl.nx};
  for (int r = 0; r < 4; ++r)
    load_pair(vox, hn::Add(p.base, hn::Set(di, row[r])), bl.last4, p.c[2 * r], p.c[2 * r + 1]);
  interpolate_lanes(p);
}

// A record's voxel (its low 16 bits, VoxelRecords) as a float: sign-extended, except for
// uint16 voxels.
template <StoredVoxel T>
HWY_INLINE VF record_value(VI low) {
  const DF df;
  const DI di;
  if constexpr (std::is_same_v<T, std::uint16_t>) return hn::ConvertTo(df, hn::And(low, hn::Set(di, 0xFFFF)));
  else return hn::ConvertTo(df, hn::ShiftRight<16>(hn::ShiftLeft<16>(low)));
}

// The corner gradients from the corners' records (twice stored units per voxel: shade_lanes
// takes the factor 1/2).
HWY_INLINE void record_gradients(const Packet& p, VF g[8][3]) {
  const DF df;
  for (int j = 0; j < 8; ++j) {
    g[j][0] = hn::ConvertTo(df, hn::ShiftRight<16>(p.low[j]));
    g[j][1] = hn::ConvertTo(df, hn::ShiftRight<16>(hn::ShiftLeft<16>(p.high[j])));
    g[j][2] = hn::ConvertTo(df, hn::ShiftRight<16>(p.high[j]));
  }
}

#if HWY_TARGET == HWY_AVX2
// The sample step on the brick's VoxelRecords: per lane and row of the cell, one 16-byte load of
// the records of its two voxels along x; a 4 x 4 transpose of 32-bit words per 128-bit half
// turns the eight loads of a row into each corner's low and high record halves for every lane.
// The four 32-bit words at words + stride * index[l], for the 8 lanes l: out[k] holds word k of
// every lane. Eight 16-byte loads, combined by pairs (lanes l and l + 4) into four vectors, then
// a 4 x 4 transpose of 32-bit words within each 128-bit half.
HWY_INLINE void load_quads(const std::int32_t* words, const std::int32_t index[8], std::int32_t stride, VI out[4]) {
  const DI di;
  const hn::Half<DI> d4;
  const hn::Repartition<std::int64_t, DI> d64;
  VI w[4];
  for (int l = 0; l < 4; ++l)
    w[l] = hn::Combine(di, hn::LoadU(d4, words + stride * index[l + 4]), hn::LoadU(d4, words + stride * index[l]));
  const VI t0 = hn::InterleaveLower(di, w[0], w[1]), t1 = hn::InterleaveLower(di, w[2], w[3]);
  const VI t2 = hn::InterleaveUpper(di, w[0], w[1]), t3 = hn::InterleaveUpper(di, w[2], w[3]);
  const auto u0 = hn::BitCast(d64, t0), u1 = hn::BitCast(d64, t1), u2 = hn::BitCast(d64, t2), u3 = hn::BitCast(d64, t3);
  out[0] = hn::BitCast(di, hn::InterleaveLower(d64, u0, u1));
  out[1] = hn::BitCast(di, hn::InterleaveUpper(d64, u0, u1));
  out[2] = hn::BitCast(di, hn::InterleaveLower(d64, u2, u3));
  out[3] = hn::BitCast(di, hn::InterleaveUpper(d64, u2, u3));
}

template <StoredVoxel T>
HWY_INLINE void sample_records(const BrickLanes& bl, const std::uint64_t* records, const VF q[3], Packet& p) {
  const DI di;
  locate_lanes(bl, q, p);
  HWY_ALIGN std::int32_t base[8];
  hn::Store(p.base, di, base);
  const std::int32_t row[4] = {0, bl.nx, bl.nxy, bl.nxy + bl.nx};
  for (int r = 0; r < 4; ++r) {
    // Per lane: [low, high] of voxel x, then of voxel x + 1.
    VI w[4];
    load_quads(reinterpret_cast<const std::int32_t*>(records + row[r]), base, 2, w);
    p.low[2 * r] = w[0];
    p.high[2 * r] = w[1];
    p.low[2 * r + 1] = w[2];
    p.high[2 * r + 1] = w[3];
    p.c[2 * r] = record_value<T>(w[0]);
    p.c[2 * r + 1] = record_value<T>(w[2]);
  }
  interpolate_lanes(p);
}
#else
// Other instruction sets gather the corners' records one corner at a time.
template <StoredVoxel T>
HWY_INLINE void sample_records(const BrickLanes& bl, const std::uint64_t* records, const VF q[3], Packet& p) {
  const DI di;
  locate_lanes(bl, q, p);
  for (int j = 0; j < 8; ++j) {
    const std::int32_t offset = (j & 1) + (j & 2 ? bl.nx : 0) + (j & 4 ? bl.nxy : 0);
    const VI at = hn::Add(p.base, hn::Set(di, offset));
#if HWY_TARGET != HWY_SCALAR
    const hn::Half<DI> dh;
    const hn::Repartition<std::int64_t, DI> d64;
    const auto* words = reinterpret_cast<const std::int64_t*>(records);
    const VI lo = hn::BitCast(di, hn::GatherIndex(d64, words, hn::PromoteTo(d64, hn::LowerHalf(dh, at))));
    const VI hi = hn::BitCast(di, hn::GatherIndex(d64, words, hn::PromoteTo(d64, hn::UpperHalf(dh, at))));
    p.low[j] = hn::ConcatEven(di, hi, lo);
    p.high[j] = hn::ConcatOdd(di, hi, lo);
#else
    const std::uint64_t word = records[hn::GetLane(at)];
    p.low[j] = hn::Set(di, static_cast<std::int32_t>(static_cast<std::uint32_t>(word)));
    p.high[j] = hn::Set(di, static_cast<std::int32_t>(static_cast<std::uint32_t>(word >> 32)));
#endif
    p.c[j] = record_value<T>(p.low[j]);
  }
  interpolate_lanes(p);
}
#endif

// The corner gradients of every lane's cell, g[corner][axis], in stored units per voxel:
// central differences where the cell is interior, else the scalar renderer's one-sided rule
// (cell_gradients) for the lanes of `wanted` that need it.
template <StoredVoxel T>
HWY_INLINE void corner_gradients(const View& view, const BrickLanes& bl, const T* vox, const Packet& p, MF wanted,
                                 VF g[8][3]) {
  const DF df;
  const DI di;
  MI inside = hn::And(hn::Gt(p.cell[0], bl.below_interior[0]), hn::Lt(p.cell[0], bl.interior_end[0]));
  for (int a = 1; a < 3; ++a)
    inside = hn::And(inside, hn::And(hn::Gt(p.cell[a], bl.below_interior[a]), hn::Lt(p.cell[a], bl.interior_end[a])));
  // Lanes outside read their own corner voxels instead, which are always stored.
  const auto pair_at = [&](std::int32_t delta, VF& lo, VF& hi) {
    load_pair(vox, hn::IfThenElse(inside, hn::Add(p.base, hn::Set(di, delta)), p.base), bl.last4, lo, hi);
  };
  const VF half = hn::Set(df, 0.5f);
  const std::int32_t nx = bl.nx, nxy = bl.nxy;
  VF lo, hi;
  // Along x: the rows of the cell's four x-pairs, one voxel further each way (lanes outside
  // read voxels 0 to 3 instead).
  for (int r = 0; r < 4; ++r) {
    const std::int32_t row = (r & 1 ? nx : 0) + (r & 2 ? nxy : 0);
    load_row_ends(vox, hn::IfThenElse(inside, hn::Add(p.base, hn::Set(di, row)), hn::Set(di, 1)), lo, hi);
    g[2 * r][0] = hn::Mul(half, hn::Sub(p.c[2 * r + 1], lo));
    g[2 * r + 1][0] = hn::Mul(half, hn::Sub(hi, p.c[2 * r]));
  }
  // Along y and z: the x-pairs one row or slice before and after the cell.
  for (int s = 0; s < 2; ++s) {
    const std::int32_t slice = s ? nxy : 0, row = s ? nx : 0;
    pair_at(slice - nx, lo, hi);
    g[4 * s][1] = hn::Mul(half, hn::Sub(p.c[4 * s + 2], lo));
    g[4 * s + 1][1] = hn::Mul(half, hn::Sub(p.c[4 * s + 3], hi));
    pair_at(slice + 2 * nx, lo, hi);
    g[4 * s + 2][1] = hn::Mul(half, hn::Sub(lo, p.c[4 * s]));
    g[4 * s + 3][1] = hn::Mul(half, hn::Sub(hi, p.c[4 * s + 1]));
    pair_at(row - nxy, lo, hi);
    g[2 * s][2] = hn::Mul(half, hn::Sub(p.c[2 * s + 4], lo));
    g[2 * s + 1][2] = hn::Mul(half, hn::Sub(p.c[2 * s + 5], hi));
    pair_at(row + 2 * nxy, lo, hi);
    g[2 * s + 4][2] = hn::Mul(half, hn::Sub(lo, p.c[2 * s]));
    g[2 * s + 5][2] = hn::Mul(half, hn::Sub(hi, p.c[2 * s + 1]));
  }
  const MF edge = hn::AndNot(hn::RebindMask(df, inside), wanted);
  if (hn::AllFalse(df, edge)) return;
  constexpr std::size_t kMax = hn::MaxLanes(DF());
  HWY_ALIGN float lanes[8][3][kMax];
  HWY_ALIGN std::int32_t cell[3][kMax];
  HWY_ALIGN std::uint8_t edge_bits[(kMax + 7) / 8] = {};
  hn::StoreMaskBits(df, edge, edge_bits);
  for (int j = 0; j < 8; ++j)
    for (int a = 0; a < 3; ++a) hn::Store(g[j][a], df, lanes[j][a]);
  for (int a = 0; a < 3; ++a) hn::Store(p.cell[a], di, cell[a]);
  for (std::size_t l = 0; l < hn::Lanes(df); ++l) {
    if (!(edge_bits[l / 8] >> (l % 8) & 1)) continue;
    const std::int64_t at[3] = {cell[0][l], cell[1][l], cell[2][l]};
    float one[8][3];
    cell_gradients(*view.brick, vox, view.volume_dims, at, one);
    for (int j = 0; j < 8; ++j)
      for (int a = 0; a < 3; ++a) lanes[j][a][l] = one[j][a];
  }
  for (int j = 0; j < 8; ++j)
    for (int a = 0; a < 3; ++a) g[j][a] = hn::Load(df, lanes[j][a]);
}

// The shade step on a packet: the gradient trilinear in the corner gradients (world units),
// the headlight `l` and the specular table, applied to the colours r, g, b of the lanes.
HWY_INLINE void shade_lanes(const View& view, const Packet& p, const VF g[8][3], float units, const VF l[3], VF& r,
                            VF& gr, VF& b) {
  const DF df;
  const VF fx = p.f[0], fy = p.f[1], fz = p.f[2];
  VF gv[3];
  for (int ch = 0; ch < 3; ++ch) {
    const VF g00 = hn::Add(g[0][ch], hn::Mul(fx, hn::Sub(g[1][ch], g[0][ch])));
    const VF g10 = hn::Add(g[2][ch], hn::Mul(fx, hn::Sub(g[3][ch], g[2][ch])));
    const VF g01 = hn::Add(g[4][ch], hn::Mul(fx, hn::Sub(g[5][ch], g[4][ch])));
    const VF g11 = hn::Add(g[6][ch], hn::Mul(fx, hn::Sub(g[7][ch], g[6][ch])));
    const VF h0 = hn::Add(g00, hn::Mul(fy, hn::Sub(g10, g00))), h1 = hn::Add(g01, hn::Mul(fy, hn::Sub(g11, g01)));
    // units is 1 or 1/2: scaling by a power of two changes no rounding, so both give the same
    // numbers.
    gv[ch] = hn::Mul(hn::Add(h0, hn::Mul(fz, hn::Sub(h1, h0))), hn::Set(df, units * view.inv_spacing[ch]));
  }
  const Lighting& light = *view.light;
  const VF len2 = hn::Add(hn::Add(hn::Mul(gv[0], gv[0]), hn::Mul(gv[1], gv[1])), hn::Mul(gv[2], gv[2]));
  const MF lit = hn::Gt(len2, hn::Set(df, 1e-12f));
  const VF dot = hn::Add(hn::Add(hn::Mul(gv[0], l[0]), hn::Mul(gv[1], l[1])), hn::Mul(gv[2], l[2]));
  // 1 / |gradient|: the approximate reciprocal square root and one Newton step (about 23 bits),
  // in place of a square root and a division, whose latencies the lanes' colours waited for.
  const VF y = hn::ApproximateReciprocalSqrt(len2);
  const VF inv_len = hn::Mul(y, hn::NegMulAdd(hn::Mul(hn::Set(df, 0.5f), len2), hn::Mul(y, y), hn::Set(df, 1.5f)));
  const VF ndotl = hn::IfThenElseZero(lit, hn::Mul(hn::Abs(dot), inv_len));
  const VF one = hn::Set(df, 1.0f);
  const VF factor = hn::IfThenElse(lit, hn::Add(hn::Set(df, light.ambient), hn::Mul(hn::Set(df, light.diffuse), ndotl)),
                                   hn::Set(df, light.ambient + light.diffuse));
  const VI si = truncate_in_range(
      hn::Add(hn::Mul(hn::Min(ndotl, one), hn::Set(df, static_cast<float>(Lighting::kSpecularEntries - 1))),
              hn::Set(df, 0.5f)));
  const VF spec = hn::IfThenElseZero(lit, hn::GatherIndex(df, light.specular.data(), si));
  r = hn::Min(one, hn::Add(hn::Mul(r, factor), spec));
  gr = hn::Min(one, hn::Add(hn::Mul(gr, factor), spec));
  b = hn::Min(one, hn::Add(hn::Mul(b, factor), spec));
}

// One byte of `bytes` per lane (bytes[i]), through 32-bit gathers of the word holding it;
// `last4` is the array's size minus 4 (the latest start of a word).
HWY_INLINE VI load_byte(const std::uint8_t* bytes, VI i, VI last4) {
  const DI di;
  const DU du;
  const VI at = hn::Min(i, last4);
  const VI w = hn::GatherOffset(di, reinterpret_cast<const std::int32_t*>(bytes), at);
  return hn::And(hn::BitCast(di, hn::BitCast(du, w) >> hn::BitCast(du, hn::ShiftLeft<3>(hn::Sub(i, at)))),
                 hn::Set(di, 0xFF));
}

// The block skipper per packet: for positions `own` (relative to the owned box's low corner),
// the empty-space distance (BlockGrid::distance) of every lane's block, 0 where it is not
// transparent.
struct PacketBlocks {
  const std::uint8_t* distance = nullptr;
  VI last4, n0, n01, max_block[3];

  explicit PacketBlocks(const BlockGrid& blocks) {
    const DI di;
    if (blocks.distance.size() < 4) return;  // too few blocks for word gathers: no skipping
    distance = blocks.distance.data();
    last4 = hn::Set(di, static_cast<std::int32_t>(blocks.distance.size() - 4));
    n0 = hn::Set(di, static_cast<std::int32_t>(blocks.n[0]));
    n01 = hn::Set(di, static_cast<std::int32_t>(blocks.n[0] * blocks.n[1]));
    for (int a = 0; a < 3; ++a) {
      max[a] = static_cast<std::int32_t>(blocks.n[a] - 1);
      max_block[a] = hn::Set(di, max[a]);
    }
    n[0] = static_cast<std::int32_t>(blocks.n[0]);
    n[1] = static_cast<std::int32_t>(blocks.n[1]);
  }

  VI reach(const VF own[3]) const {
    const DF df;
    const DI di;
    const VF inv_block = hn::Set(df, 1.0f / static_cast<float>(kBlock));
    VI b[3];
    for (int a = 0; a < 3; ++a)
      b[a] = hn::Min(hn::Max(truncate_in_range(hn::Mul(own[a], inv_block)), hn::Zero(di)), max_block[a]);
    const VI index = hn::Add(b[0], hn::Add(hn::Mul(b[1], n0), hn::Mul(b[2], n01)));
    return load_byte(distance, index, last4);
  }

  // The distance of the block of one position, as reach() for one lane, and the block.
  int reach_at(const float own[3], std::int32_t b[3]) const {
    for (int a = 0; a < 3; ++a)
      b[a] = std::clamp(static_cast<std::int32_t>(own[a] * (1.0f / static_cast<float>(kBlock))), 0, max[a]);
    return distance[static_cast<std::size_t>(b[0] + b[1] * n[0] + b[2] * n[0] * n[1])];
  }
  std::int32_t n[2] = {0, 0}, max[3] = {0, 0, 0};
};

// Products over the lanes of a vector, lane 0 first: inclusive(x) holds x_0 * ... * x_j in
// lane j, exclusive(y) the lane before's value of y and 1 in lane 0. log2(lanes) steps of a lane
// shift and a multiplication.
struct LaneScan {
  static constexpr std::size_t kMaxSteps = 8;  // enough for 256 lanes
  std::size_t steps = 0;
  decltype(hn::IndicesFromVec(DF(), hn::Zero(DI()))) from[kMaxSteps];  // lane j takes lane j - 2^s (0 below)
  MF head[kMaxSteps];               // lanes j < 2^s, which take 1

  LaneScan() {
    const DF df;
    const DI di;
    const VI iota = hn::Iota(di, 0);
    for (std::size_t s = 1; s < hn::Lanes(df) && steps < kMaxSteps; s *= 2, ++steps) {
      const VI shift = hn::Set(di, static_cast<std::int32_t>(s));
      from[steps] = hn::IndicesFromVec(df, hn::Max(hn::Sub(iota, shift), hn::Zero(di)));
      head[steps] = hn::RebindMask(df, hn::Lt(iota, shift));
    }
  }

  VF inclusive(VF x) const {
    const VF one = hn::Set(DF(), 1.0f);
    for (std::size_t s = 0; s < steps; ++s) x = hn::Mul(x, hn::IfThenElse(head[s], one, hn::TableLookupLanes(x, from[s])));
    return x;
  }

  VF exclusive(VF y) const {
    if (steps == 0) return hn::Set(DF(), 1.0f);
    return hn::IfThenElse(head[0], hn::Set(DF(), 1.0f), hn::TableLookupLanes(y, from[0]));
  }
};

// The SIMD renderer's tile loop on voxels of type T. Per ray: the scalar renderer's interval;
// then packets of Lanes(DF) consecutive lattice samples: the block test of every lane (a
// packet wholly in transparent blocks is skipped, and where it lies deep in empty space the
// scalar block skipper jumps the cube around it), the sample step, the transfer lookup, the
// shade step where a lane is visible, and the accumulate step across the lanes (a product
// scan), which stops at the scalar renderer's termination sample.
template <bool Shade, StoredVoxel T>
void cast_tile_lanes(const View& view, const T* vox, const Rect& tile, Image<RGBA32>& image, RayCounts& counts) {
  const DF df;
  const DI di;
  const std::size_t lanes = hn::Lanes(df);
  constexpr std::size_t kMax = hn::MaxLanes(DF());
  const Table& table = *view.table;
  const BrickLanes bl(view);
  const PacketBlocks blocks(*view.blocks);
  const bool skipping = blocks.distance != nullptr;
  // Shaded integer bricks sample their VoxelRecords (voxels with gradients), when made.
  const std::uint64_t* records =
      Shade && view.records && !view.records->empty() ? view.records->records.data() : nullptr;
  const VF iota = hn::Iota(df, 0.0f);
  const VF zero = hn::Zero(df);
  const VF vmin = hn::Set(df, table.vmin), scale = hn::Set(df, table.scale), half = hn::Set(df, 0.5f);
  const VF last_entry = hn::Set(df, static_cast<float>(table.last));
  const float t_stop = 1.0f - view.termination;  // the transmittance at which a ray stops
  VF stored_from_owned[3];  // own_lo - origin: 0, or 1 where a ghost layer is stored below
  for (int a = 0; a < 3; ++a) stored_from_owned[a] = hn::Set(df, static_cast<float>(view.own_lo[a] - view.org[a]));
  const LaneScan scan;
  const VF one = hn::Set(df, 1.0f);
  HWY_ALIGN float a_lane[kMax];
  HWY_ALIGN std::int32_t entry_lane[kMax];
  // The occupied hull's bounds for each ray of the tile (raycast_steps.hpp).
  double hull_near[kTile * kTile], hull_far[kTile * kTile];
  if (view.hull) tile_hull(*view.hull, tile, hull_near, hull_far);
  RayCounts n;
  for (std::int64_t py = tile.y0; py < tile.y1; ++py) {
    RGBA32* row = image.data() + py * image.width();
    for (std::int64_t px = tile.x0; px < tile.x1; ++px) {
      Ray ray;
      if (!ray_interval(view, px, py, ray)) continue;
      ++n.rays;
      // The samples k_from..k_to that the hull leaves: those before and after it are in
      // transparent blocks. A sample more each way covers the rounding of the parameters.
      std::int64_t k_from = ray.k_begin, k_to = ray.k_end;
      if (view.hull) {
        const std::size_t i = static_cast<std::size_t>((py - tile.y0) * tile.width() + (px - tile.x0));
        const double lo = static_cast<double>(ray.k_begin), hi = static_cast<double>(ray.k_end);
        if (hull_near[i] <= hull_far[i]) {
          k_from = static_cast<std::int64_t>(std::clamp(std::floor((hull_near[i] - ray.t0) * view.inv_dt) - 1.0, lo, hi + 1.0));
          k_to = static_cast<std::int64_t>(std::clamp(std::ceil((hull_far[i] - ray.t0) * view.inv_dt) + 1.0, lo - 1.0, hi));
        } else {
          k_from = ray.k_end + 1;
        }
        if (k_from > k_to) {
          n.skipped_empty += ray.k_end - ray.k_begin + 1;
          n.skipped_hull += ray.k_end - ray.k_begin + 1;
          continue;
        }
        n.skipped_empty += k_from - ray.k_begin;
        n.skipped_hull += k_from - ray.k_begin;
      }
      // Sample k at own_begin + (k - k_begin) step, a function of k alone: the packets may
      // start anywhere and every sample is the same (with skipping or without). Only the
      // accumulate step's rounding follows where the packets start (a few units in the last
      // place): aligning them to a fixed grid of k made the CT head 8 % slower.
      VF own_begin[3], step[3], l[3];
      float own_begin_1[3], step_1[3], span = 0;  // the same for one lane
      const double t_begin = ray.t0 + static_cast<double>(ray.k_begin) * view.dt;
      for (int a = 0; a < 3; ++a) {
        own_begin_1[a] = static_cast<float>(ray.o[a] + t_begin * ray.d[a] - view.own_lo[a]);
        step_1[a] = static_cast<float>(ray.d[a] * view.dt);
        own_begin[a] = hn::Set(df, own_begin_1[a]);
        step[a] = hn::Set(df, step_1[a]);
        l[a] = hn::Set(df, ray.light[a]);
        span = std::max(span, static_cast<float>(lanes - 1) * std::abs(step_1[a]));
      }
      // A packet's lanes lie in blocks at most `crossed` blocks from its first lane's on every
      // axis (with a margin for the rounding of the positions), so when the first lane's block
      // is at distance `crossed` + 1 or more from any block that is not transparent, so are
      // they all: one lookup tests the packet.
      const int crossed = 1 + static_cast<int>((span + 0.02f) / static_cast<float>(kBlock));
      // Sample k's position on axis a relative to the owned box, as lane k - first of the
      // packet starting at `first` computes it (index k - k_begin exact as a float).
      const auto position = [&](int a, std::int64_t k) {
        return own_begin_1[a] + static_cast<float>(k - ray.k_begin) * step_1[a];
      };
      // From sample k in `block`, at distance `reach` > 1 from any block that is not
      // transparent: the cube of transparent blocks around it (reach - 1 blocks each way), left
      // where the first axis reaches its far face. The jump goes up to the last sample whose
      // position, as the packets compute it, is still inside the cube by a margin for rounding,
      // and at least to `after` (the end of a packet known to be transparent).
      const auto jump = [&](std::int64_t k, int reach, const std::int32_t block[3], std::int64_t after_packet) {
        const float around = static_cast<float>(reach - 1);
        float exit = std::numeric_limits<float>::infinity(), lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
          lo[a] = (static_cast<float>(block[a]) - around) * static_cast<float>(kBlock);
          hi[a] = (static_cast<float>(block[a]) + around + 1.0f) * static_cast<float>(kBlock);
          if (step_1[a] != 0.0f) exit = std::min(exit, ((step_1[a] > 0.0f ? hi[a] : lo[a]) - position(a, k)) / step_1[a]);
        }
        if (!(exit > static_cast<float>(after_packet - k) && exit < 1.0e9f)) return after_packet;
        const std::int64_t resume = std::min(k + static_cast<std::int64_t>(exit), k_to + 1);
        for (int a = 0; a < 3; ++a) {
          const float last = position(a, resume - 1);
          if (!(last >= lo[a] + 1e-3f && last <= hi[a] - 1e-3f)) return after_packet;
        }
        return std::max(after_packet, resume);
      };
      float t = 1;  // the transmittance left
      bool stopped = false;  // by the termination
      VF acc_r = zero, acc_g = zero, acc_b = zero;  // colour so far, per lane
      for (std::int64_t first = k_from; first <= k_to;) {
        const auto live = static_cast<std::size_t>(std::min<std::int64_t>(static_cast<std::int64_t>(lanes), k_to - first + 1));
        const std::int64_t after = first + static_cast<std::int64_t>(live);
        const VF index = hn::Add(hn::Set(df, static_cast<float>(first - ray.k_begin)), iota);
        VF own[3], q[3];
        for (int a = 0; a < 3; ++a) {
          own[a] = hn::Add(own_begin[a], hn::Mul(index, step[a]));
          q[a] = hn::Add(own[a], stored_from_owned[a]);
        }
        MF taken = hn::FirstN(df, live);  // live lanes outside transparent blocks (or all of them)
        // The block test, first on the first lane: far enough into empty space, the packet
        // (and the cube of transparent blocks around it) is skipped; in a block that is not
        // transparent, every lane is sampled (a lane in a transparent block then adds nothing,
        // and counts as a sample); in between, every lane's block is looked up.
        std::int32_t first_block[3] = {0, 0, 0};
        const int first_reach = [&] {
          if (!skipping) return 0;
          const float at[3] = {position(0, first), position(1, first), position(2, first)};
          return blocks.reach_at(at, first_block);
        }();
        if (first_reach > crossed) {
          const std::int64_t next = jump(first, first_reach, first_block, after);
          n.skipped_empty += next - first;
          first = next;
          continue;
        }
        if (first_reach > 0) {
          const VI reach = blocks.reach(own);
          taken = hn::And(taken, hn::RebindMask(df, hn::Eq(reach, hn::Zero(di))));
          if (hn::AllFalse(df, taken)) {
            // Deep in empty space: the cube of transparent blocks around the last lane.
            const std::int64_t last = after - 1;
            const float at[3] = {position(0, last), position(1, last), position(2, last)};
            std::int32_t block[3];
            const int last_reach = blocks.reach_at(at, block);
            const std::int64_t next = last_reach > 1 ? jump(last, last_reach, block, after) : after;
            n.skipped_empty += next - first;
            first = next;
            continue;
          }
        }
        n.lanes += static_cast<std::int64_t>(lanes);
        Packet p;
        if (records) sample_records<T>(bl, records, q, p);
        else sample_lanes(bl, vox, q, p);
        // The transfer lookup: Table::index on every lane, then the opacities.
        VF at = hn::Add(hn::Mul(hn::Sub(p.value, vmin), scale), half);
        at = hn::Min(hn::IfThenElseZero(hn::Gt(at, zero), at), last_entry);
        const VI entry = truncate_in_range(at);
        // Entry e is (alpha, r, g, b) at 4 e of the table: on AVX2 one 16-byte load a lane,
        // elsewhere the pairs (alpha, r) and (g, b) gathered, the second only when a lane shows.
        VF alpha, r, g, b;
#if HWY_TARGET == HWY_AVX2
        {
          HWY_ALIGN std::int32_t entries[8];
          hn::Store(entry, di, entries);
          VI w[4];
          load_quads(reinterpret_cast<const std::int32_t*>(table.opacity_rgb.data()), entries, 4, w);
          alpha = hn::BitCast(df, w[0]);
          r = hn::BitCast(df, w[1]);
          g = hn::BitCast(df, w[2]);
          b = hn::BitCast(df, w[3]);
        }
#else
        const VI pair = hn::ShiftLeft<1>(entry);
        load_float_pairs(table.opacity_rgb.data(), pair, alpha, r);
#endif
        MF visible = hn::And(hn::FirstN(df, view.simd_fault ? live - 1 : live), hn::Gt(alpha, zero));
        if constexpr (std::is_floating_point_v<T>) visible = hn::AndNot(hn::IsNaN(p.value), visible);
        if (hn::AllFalse(df, visible)) {
          const auto taken_count = static_cast<std::int64_t>(hn::CountTrue(df, taken));
          n.samples += taken_count;
          n.skipped_empty += static_cast<std::int64_t>(live) - taken_count;
          first = after;
          continue;
        }
#if HWY_TARGET != HWY_AVX2
        load_float_pairs(table.opacity_rgb.data(), hn::Add(pair, hn::Set(di, 1)), g, b);
#endif
        if constexpr (Shade) {
          VF grad[8][3];
          if (records) {
            record_gradients(p, grad);
            shade_lanes(view, p, grad, 0.5f, l, r, g, b);
          } else {
            corner_gradients(view, bl, vox, p, visible, grad);
            shade_lanes(view, p, grad, 1.0f, l, r, g, b);
          }
        }
        // Lanes that are not visible add nothing (their colours are zeroed too: a NaN voxel's
        // gradient would make them NaN).
        VF av = hn::IfThenElseZero(visible, alpha);
        r = hn::IfThenElseZero(visible, r);
        g = hn::IfThenElseZero(visible, g);
        b = hn::IfThenElseZero(visible, b);
        // The ray's last owned sample weighs only the part of its step inside the brick.
        if (ray.k_last >= first && ray.k_last < after) {
          const auto j = static_cast<std::size_t>(ray.k_last - first);
          hn::Store(av, df, a_lane);
          hn::Store(entry, di, entry_lane);
          if (a_lane[j] > 0.0f) {
            a_lane[j] = partial_step_alpha(table.kappa[static_cast<std::size_t>(entry_lane[j])],
                                           ray.t_exit - (ray.t0 + static_cast<double>(ray.k_last) * view.dt));
            av = hn::Load(df, a_lane);
          }
        }
        // The accumulate step, front to back, across the lanes at once: lane j's sample weighs
        // t * alpha_j * prod_{i<j} (1 - alpha_i), and the transmittance after it is
        // t * prod_{i<=j} (1 - alpha_i), a product scan over the lanes that does not wait for
        // the previous packet (only the final multiplication by t does). The ray stops at the
        // first lane whose transmittance after it reaches t_stop, as the scalar renderer does;
        // its colour is summed per lane and reduced once at the ray's end. The rounding differs
        // from the scalar renderer's running opacity by far less than the tolerance of 1/255.
        const VF after_lane = scan.inclusive(hn::Sub(one, av));
        const VF t_now = hn::Set(df, t);
        const VF t_after = hn::Mul(t_now, after_lane);
        const MF stops = hn::And(hn::FirstN(df, live), hn::Le(t_after, hn::Set(df, t_stop)));
        const intptr_t stop_lane = hn::FindFirstTrue(df, stops);
        const bool terminated = stop_lane >= 0;
        const std::size_t end = terminated ? static_cast<std::size_t>(stop_lane) + 1 : live;  // lanes up to the termination sample
        const MF done = hn::FirstN(df, end);
        const VF weight = hn::IfThenElseZero(done, hn::Mul(hn::Mul(t_now, scan.exclusive(after_lane)), av));
        acc_r = hn::MulAdd(weight, r, acc_r);
        acc_g = hn::MulAdd(weight, g, acc_g);
        acc_b = hn::MulAdd(weight, b, acc_b);
        t = hn::ExtractLane(t_after, end - 1);
        n.shaded += static_cast<std::int64_t>(hn::CountTrue(df, hn::And(visible, done)));
        const auto taken_count = static_cast<std::int64_t>(hn::CountTrue(df, hn::And(taken, done)));
        n.samples += taken_count;
        n.skipped_empty += static_cast<std::int64_t>(end) - taken_count;
        if (terminated) {
          n.skipped_terminated += ray.k_end - (first + static_cast<std::int64_t>(end) - 1);
          stopped = true;
          break;
        }
        first = after;
      }
      if (!stopped) {  // the samples after the hull
        n.skipped_empty += ray.k_end - k_to;
        n.skipped_hull += ray.k_end - k_to;
      }
      if (t < 1.0f)
        row[px] = RGBA32{{hn::GetLane(hn::SumOfLanes(df, acc_r)), hn::GetLane(hn::SumOfLanes(df, acc_g)),
                          hn::GetLane(hn::SumOfLanes(df, acc_b)), 1.0f - t}};
    }
  }
  counts += n;
}

// cast_tile_simd for this target.
void CastTile(const View& view, bool shade, const Rect& tile, Image<RGBA32>& image, RayCounts& counts) {
  view.brick->voxels.visit([&](auto voxels) {
    if (shade) cast_tile_lanes<true>(view, voxels.data(), tile, image, counts);
    else cast_tile_lanes<false>(view, voxels.data(), tile, image, counts);
  });
}

// simd_target_name for this target.
const char* TargetName() { return hwy::TargetName(HWY_TARGET); }

}  // namespace HWY_NAMESPACE
}  // namespace sortlast::raycast
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace sortlast {
namespace raycast {

HWY_EXPORT(CastTile);
HWY_EXPORT(TargetName);

bool simd_can_cast(const Brick& brick) {
  for (int a = 0; a < 3; ++a)
    if (brick.dims[a] < 2) return false;
  const std::int64_t bytes = brick.voxel_count() * static_cast<std::int64_t>(brick.voxels.bytes_per_voxel());
  return brick.voxel_count() >= 4 && bytes < (std::int64_t{1} << 31) - 16;
}

void cast_tile_simd(const View& view, bool shade, const Rect& tile, Image<RGBA32>& image, RayCounts& counts) {
  HWY_DYNAMIC_DISPATCH(CastTile)(view, shade, tile, image, counts);
}

const char* simd_target_name() { return HWY_DYNAMIC_DISPATCH(TargetName)(); }

}  // namespace raycast

namespace {
std::atomic<bool> simd_fault{false};
}  // namespace

std::vector<std::string> simd_targets() {
  std::vector<std::string> names;
  for (const std::int64_t target : hwy::SupportedAndGeneratedTargets()) names.emplace_back(hwy::TargetName(target));
  return names;
}

void force_simd_target_for_testing(const std::string& name) {
  hwy::SetSupportedTargetsForTest(0);
  if (name.empty()) return;
  for (const std::int64_t target : hwy::SupportedAndGeneratedTargets())
    if (name == hwy::TargetName(target)) {
      hwy::SetSupportedTargetsForTest(target);
      return;
    }
  throw std::invalid_argument("SIMD target " + name + " is not compiled in or not supported here");
}

void set_simd_fault_for_testing(bool on) { simd_fault = on; }
bool simd_fault_for_testing() { return simd_fault; }

}  // namespace sortlast
#endif  // HWY_ONCE
