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
#include "hwy/contrib/math/math-inl.h"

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

// A packet's gradients in value units per world unit: trilinear in the corner gradients g
// (in `units` of stored values per voxel: 1, or 1/2 for records).
HWY_INLINE void gradient_lanes(const View& view, const Packet& p, const VF g[8][3], float units, VF gv[3]) {
  const DF df;
  const VF fx = p.f[0], fy = p.f[1], fz = p.f[2];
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
}

// The squared length of the lanes' gradients gv.
HWY_INLINE VF squared_length(const VF gv[3]) {
  return hn::Add(hn::Add(hn::Mul(gv[0], gv[0]), hn::Mul(gv[1], gv[1])), hn::Mul(gv[2], gv[2]));
}

// The shade step on a packet: the gradients gv (world units), the headlight `l` and the
// specular table, applied to the colours r, g, b of the lanes.
HWY_INLINE void shade_lanes(const View& view, const VF gv[3], const VF l[3], VF& r, VF& gr, VF& b) {
  const DF df;
  const Lighting& light = *view.light;
  const VF len2 = squared_length(gv);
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

// GradientOpacity::factor on the lanes' gradient magnitudes.
HWY_INLINE VF gradient_factor_lanes(const GradientOpacity& go, VF magnitude) {
  const DF df;
  const VF m = hn::IfThenZeroElse(hn::IsNaN(magnitude), magnitude);
  VF f = hn::Set(df, go.first);
  for (const GradientOpacity::Ramp& r : go.ramps) {
    const VF along = hn::Min(hn::Max(hn::Sub(m, hn::Set(df, r.start)), hn::Zero(df)), hn::Set(df, r.width));
    f = hn::Add(f, hn::Mul(along, hn::Set(df, r.slope)));
  }
  return hn::Min(hn::Max(f, hn::Zero(df)), hn::Set(df, 1.0f));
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

// What the packets of one tile share: the brick's lanes, the block skipper, the transfer
// table's constants as lane values and the lane scan.
struct TileLanes {
  const View& view;
  const Table& table;
  BrickLanes bl;
  PacketBlocks blocks;
  const std::uint64_t* records;  // the brick's VoxelRecords when samples read their gradients, else null
  VF iota, vmin, scale, last_entry;
  VF stored_from_owned[3];  // own_lo - origin: 0, or 1 where a ghost layer is stored below
  float t_stop;             // the transmittance at which a ray stops
  LaneScan scan;

  HWY_INLINE TileLanes(const View& v, bool gradients)
      : view(v),
        table(*v.table),
        bl(v),
        blocks(*v.blocks),
        // Integer bricks whose samples need gradients (shaded, or with gradient opacity) sample
        // their VoxelRecords (voxels with gradients), when made.
        records(gradients && v.records && !v.records->empty() ? v.records->records.data() : nullptr),
        t_stop(1.0f - v.termination) {
    const DF df;
    iota = hn::Iota(df, 0.0f);
    vmin = hn::Set(df, table.vmin);
    scale = hn::Set(df, table.scale);
    last_entry = hn::Set(df, static_cast<float>(table.last));
    for (int a = 0; a < 3; ++a) stored_from_owned[a] = hn::Set(df, static_cast<float>(v.own_lo[a] - v.org[a]));
  }
};

// One ray's packets: the run of samples the hull leaves, and the position of sample k
// relative to the owned box, own_begin + (k - k_begin) step, as lanes and for one lane.
struct RayLanes {
  const Ray& ray;
  Run run;
  VF own_begin[3], step[3], light[3];
  float own_begin_1[3], step_1[3];
  // A packet's lanes lie in blocks at most `crossed` blocks from its first lane's on every axis
  // (with a margin for the rounding of the positions), so when the first lane's block is at
  // distance `crossed` + 1 or more from any block that is not transparent, so are they all:
  // one lookup tests the packet.
  int crossed;

  // Sample k at own_begin + (k - k_begin) step, a function of k alone: the packets may start
  // anywhere and every sample is the same (with skipping or without). Only the accumulate
  // step's rounding follows where the packets start (a few units in the last place): aligning
  // them to a fixed grid of k made the CT head 8 % slower.
  HWY_INLINE RayLanes(const View& view, const Ray& r, Run samples) : ray(r), run(samples) {
    const DF df;
    float span = 0;
    const double t_begin = ray.t0 + static_cast<double>(ray.k_begin) * view.dt;
    for (int a = 0; a < 3; ++a) {
      own_begin_1[a] = static_cast<float>(ray.o[a] + t_begin * ray.d[a] - view.own_lo[a]);
      step_1[a] = static_cast<float>(ray.d[a] * view.dt);
      own_begin[a] = hn::Set(df, own_begin_1[a]);
      step[a] = hn::Set(df, step_1[a]);
      light[a] = hn::Set(df, ray.light[a]);
      span = std::max(span, static_cast<float>(hn::Lanes(df) - 1) * std::abs(step_1[a]));
    }
    crossed = 1 + static_cast<int>((span + 0.02f) / static_cast<float>(kBlock));
  }

  // Sample k's position on axis a, as the lane of any packet holding it computes it (the index
  // k - k_begin is exact as a float).
  HWY_INLINE float position(int a, std::int64_t k) const { return own_begin_1[a] + static_cast<float>(k - ray.k_begin) * step_1[a]; }

  // The block of sample k and its distance (PacketBlocks::reach_at).
  HWY_INLINE int reach_at(const PacketBlocks& blocks, std::int64_t k, std::int32_t block[3]) const {
    const float at[3] = {position(0, k), position(1, k), position(2, k)};
    return blocks.reach_at(at, block);
  }

  // The jump from sample k in `block`, at distance `reach` > 1 from any block that is not
  // transparent: over the cube of transparent blocks around it (reach - 1 blocks each way),
  // left where the first axis reaches its far face. Returns the sample after the last one whose
  // position, as the packets compute it, is still inside the cube by a margin for rounding, and
  // at least `after_packet` (the end of a packet known to be transparent).
  HWY_INLINE std::int64_t jump(std::int64_t k, int reach, const std::int32_t block[3], std::int64_t after_packet) const {
    const float around = static_cast<float>(reach - 1);
    float exit = std::numeric_limits<float>::infinity(), lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = (static_cast<float>(block[a]) - around) * static_cast<float>(kBlock);
      hi[a] = (static_cast<float>(block[a]) + around + 1.0f) * static_cast<float>(kBlock);
      if (step_1[a] != 0.0f) exit = std::min(exit, ((step_1[a] > 0.0f ? hi[a] : lo[a]) - position(a, k)) / step_1[a]);
    }
    if (!(exit > static_cast<float>(after_packet - k) && exit < 1.0e9f)) return after_packet;
    const std::int64_t resume = std::min(k + static_cast<std::int64_t>(exit), run.last + 1);
    for (int a = 0; a < 3; ++a) {
      const float last = position(a, resume - 1);
      if (!(last >= lo[a] + 1e-3f && last <= hi[a] - 1e-3f)) return after_packet;
    }
    return std::max(after_packet, resume);
  }
};

// The positions of the packet of samples first.. (relative to the owned box, and stored
// voxel coordinates).
HWY_INLINE void packet_positions(const TileLanes& tl, const RayLanes& rl, std::int64_t first, VF own[3], VF q[3]) {
  const DF df;
  const VF index = hn::Add(hn::Set(df, static_cast<float>(first - rl.ray.k_begin)), tl.iota);
  for (int a = 0; a < 3; ++a) {
    own[a] = hn::Add(rl.own_begin[a], hn::Mul(index, rl.step[a]));
    q[a] = hn::Add(own[a], tl.stored_from_owned[a]);
  }
}

// The block test and jump on the packet first..after - 1, first on its first lane: far
// enough into empty space, the packet and the cube of transparent blocks around it are
// skipped; in a block that is not transparent, every lane is sampled (a lane in a transparent
// block then adds nothing, and counts as a sample); in between, every lane's block is looked
// up and `taken` loses the lanes in transparent blocks. True when the packet is skipped: then
// `first` is the sample to go on from, and the samples passed over are counted.
HWY_INLINE bool skip_blocks(const TileLanes& tl, const RayLanes& rl, const VF own[3], std::int64_t& first,
                            std::int64_t after, MF& taken, RayCounts& n) {
  const DF df;
  const DI di;
  if (!tl.blocks.distance) return false;
  std::int32_t block[3];
  const int first_reach = rl.reach_at(tl.blocks, first, block);
  if (first_reach == 0) return false;
  std::int64_t next;
  if (first_reach > rl.crossed) {
    next = rl.jump(first, first_reach, block, after);
  } else {
    taken = hn::And(taken, hn::RebindMask(df, hn::Eq(tl.blocks.reach(own), hn::Zero(di))));
    if (!hn::AllFalse(df, taken)) return false;
    // Deep in empty space: the cube of transparent blocks around the last lane.
    const int last_reach = rl.reach_at(tl.blocks, after - 1, block);
    next = last_reach > 1 ? rl.jump(after - 1, last_reach, block, after) : after;
  }
  n.skipped_empty += next - first;
  first = next;
  return true;
}

// A packet's transfer lookup: each lane's entry (Table::index) and its opacity and colour;
// with gradient opacity, log(1 - f a) of each lane's scaled opacity per unit.
struct Lookup {
  VI entry;
  VF alpha, r, g, b;
  VF log_transmit;
};

// The transfer lookup's first part: the entries of the trilinear values and their opacities
// (and colours where one load holds them all). Entry e is (alpha, r, g, b) at 4 e of the table:
// on AVX2 one 16-byte load a lane, elsewhere the pairs (alpha, r) here and (g, b) in
// lookup_colours, only when a lane shows.
HWY_INLINE void lookup_opacities(const TileLanes& tl, VF value, Lookup& s) {
  const DF df;
  VF at = hn::Add(hn::Mul(hn::Sub(value, tl.vmin), tl.scale), hn::Set(df, 0.5f));
  at = hn::Min(hn::IfThenElseZero(hn::Gt(at, hn::Zero(df)), at), tl.last_entry);
  s.entry = truncate_in_range(at);
#if HWY_TARGET == HWY_AVX2
  const DI di;
  HWY_ALIGN std::int32_t entries[8];
  hn::Store(s.entry, di, entries);
  VI w[4];
  load_quads(reinterpret_cast<const std::int32_t*>(tl.table.opacity_rgb.data()), entries, 4, w);
  s.alpha = hn::BitCast(df, w[0]);
  s.r = hn::BitCast(df, w[1]);
  s.g = hn::BitCast(df, w[2]);
  s.b = hn::BitCast(df, w[3]);
#else
  load_float_pairs(tl.table.opacity_rgb.data(), hn::ShiftLeft<1>(s.entry), s.alpha, s.r);
#endif
}

// The transfer lookup's second part: the colours lookup_opacities left (none on AVX2).
HWY_INLINE void lookup_colours(const TileLanes& tl, Lookup& s) {
#if HWY_TARGET != HWY_AVX2
  const DI di;
  load_float_pairs(tl.table.opacity_rgb.data(), hn::Add(hn::ShiftLeft<1>(s.entry), hn::Set(di, 1)), s.g, s.b);
#else
  (void)tl;
  (void)s;
#endif
}

// The first `live` lanes whose opacity is not zero (and whose value is a number).
template <StoredVoxel T>
HWY_INLINE MF visible_lanes(const TileLanes& tl, const Packet& p, const Lookup& s, std::size_t live) {
  const DF df;
  MF visible = hn::And(hn::FirstN(df, tl.view.simd_fault ? live - 1 : live), hn::Gt(s.alpha, hn::Zero(df)));
  if constexpr (std::is_floating_point_v<T>) visible = hn::AndNot(hn::IsNaN(p.value), visible);
  return visible;
}

// The gradients of a packet (world units): from the voxel records, or from the voxels (the
// one-sided rule for the lanes of `visible` at the brick's faces).
template <StoredVoxel T>
HWY_INLINE void packet_gradients(const TileLanes& tl, const T* vox, const Packet& p, MF visible, VF gv[3]) {
  VF grad[8][3];
  if (tl.records) {
    record_gradients(p, grad);
    gradient_lanes(tl.view, p, grad, 0.5f, gv);
  } else {
    corner_gradients(tl.view, tl.bl, vox, p, visible, grad);
    gradient_lanes(tl.view, p, grad, 1.0f, gv);
  }
}

// The gradient opacity step: each lane's full-step opacity becomes 1 - (1 - f a)^(dt / unit),
// with f the gradient factor of |gv| and a the lane's opacity per unit; s.log_transmit gets
// log(1 - f a) (for a shorter final step). The logarithm's argument is kept above 0.
HWY_INLINE void scale_by_gradient(const TileLanes& tl, const VF gv[3], Lookup& s) {
  const DF df;
  const GradientOpacity& go = *tl.view.gradient_opacity;
  const VF f = gradient_factor_lanes(go, hn::Sqrt(squared_length(gv)));
  const VF unit_alpha = hn::GatherIndex(df, tl.table.unit_alpha.data(), s.entry);
  const VF transmit = hn::Max(hn::NegMulAdd(f, unit_alpha, hn::Set(df, 1.0f)), hn::Set(df, 1e-30f));
  s.log_transmit = hn::Log(df, transmit);
  s.alpha = hn::Neg(hn::Expm1(df, hn::Mul(s.log_transmit, hn::Set(df, go.exponent))));
}

// The opacities the packet first..after - 1 adds: zero where a lane is not visible (its colours
// are zeroed too: a NaN voxel's gradient would make them NaN), and for the ray's last sample in
// the domain only the part of its step inside it (last_step_alpha).
template <bool ByGradient>
HWY_INLINE VF packet_opacities(const TileLanes& tl, const Ray& ray, std::int64_t first, std::int64_t after,
                               MF visible, Lookup& s) {
  const DF df;
  const DI di;
  VF av = hn::IfThenElseZero(visible, s.alpha);
  s.r = hn::IfThenElseZero(visible, s.r);
  s.g = hn::IfThenElseZero(visible, s.g);
  s.b = hn::IfThenElseZero(visible, s.b);
  if (ray.k_last >= first && ray.k_last < after) {
    constexpr std::size_t kMax = hn::MaxLanes(DF());
    HWY_ALIGN float a_lane[kMax];
    HWY_ALIGN std::int32_t entry_lane[kMax];
    const auto j = static_cast<std::size_t>(ray.k_last - first);
    hn::Store(av, df, a_lane);
    hn::Store(s.entry, di, entry_lane);
    if (a_lane[j] > 0.0f) {
      float kappa = tl.table.kappa[static_cast<std::size_t>(entry_lane[j])];
      if constexpr (ByGradient) {
        HWY_ALIGN float log_lane[kMax];
        hn::Store(s.log_transmit, df, log_lane);
        kappa = static_cast<float>(std::min(-static_cast<double>(log_lane[j]) / tl.view.gradient_opacity->unit, 1e30));
      }
      a_lane[j] = last_step_alpha(tl.view, ray, kappa);
      av = hn::Load(df, a_lane);
    }
  }
  return av;
}

// A ray's colour so far, per lane (reduced once at the ray's end), and its transmittance.
struct Accumulator {
  VF r, g, b;
  float t = 1;
};

// The accumulate step, front to back, across the lanes at once: lane j's sample weighs
// t * alpha_j * prod_{i<j} (1 - alpha_i), and the transmittance after it is
// t * prod_{i<=j} (1 - alpha_i), a product scan over the lanes that does not wait for the
// previous packet (only the final multiplication by t does). The ray stops at the first lane
// whose transmittance after it reaches t_stop, as the scalar renderer does. The rounding differs
// from the scalar renderer's running opacity by far less than the tolerance of 1/255. Returns
// the lanes taken, up to the termination sample (`live` when the ray goes on); `terminated` says
// whether it stopped.
HWY_INLINE std::size_t accumulate(const TileLanes& tl, VF av, const Lookup& s, std::size_t live, Accumulator& acc,
                                  bool& terminated) {
  const DF df;
  const VF one = hn::Set(df, 1.0f);
  const VF after_lane = tl.scan.inclusive(hn::Sub(one, av));
  const VF t_now = hn::Set(df, acc.t);
  const VF t_after = hn::Mul(t_now, after_lane);
  const MF stops = hn::And(hn::FirstN(df, live), hn::Le(t_after, hn::Set(df, tl.t_stop)));
  const intptr_t stop_lane = hn::FindFirstTrue(df, stops);
  terminated = stop_lane >= 0;
  const std::size_t end = terminated ? static_cast<std::size_t>(stop_lane) + 1 : live;
  const VF weight = hn::IfThenElseZero(hn::FirstN(df, end), hn::Mul(hn::Mul(t_now, tl.scan.exclusive(after_lane)), av));
  acc.r = hn::MulAdd(weight, s.r, acc.r);
  acc.g = hn::MulAdd(weight, s.g, acc.g);
  acc.b = hn::MulAdd(weight, s.b, acc.b);
  acc.t = hn::ExtractLane(t_after, end - 1);
  return end;
}

// Counts the first `end` lanes of a packet, of which `taken_end` (a mask within them) are
// samples: the others were in transparent blocks.
HWY_INLINE void count_lanes(MF taken_end, std::size_t end, RayCounts& n) {
  const auto taken_count = static_cast<std::int64_t>(hn::CountTrue(DF(), taken_end));
  n.samples += taken_count;
  n.skipped_empty += static_cast<std::int64_t>(end) - taken_count;
}

// One packet of the ray, from sample `first` on: block test and jump, sample, transfer lookup,
// where a lane is visible the gradient (when shaded or with gradient opacity), shade and
// gradient opacity, accumulate. Moves `first` past what it took or skipped; true when the ray
// stopped (its samples after the termination counted).
template <bool Shade, bool ByGradient, StoredVoxel T>
HWY_INLINE bool cast_packet(const TileLanes& tl, const T* vox, const RayLanes& rl, std::int64_t& first,
                            Accumulator& acc, RayCounts& n) {
  const DF df;
  const std::size_t lanes = hn::Lanes(df);
  const auto live = static_cast<std::size_t>(std::min<std::int64_t>(static_cast<std::int64_t>(lanes), rl.run.last - first + 1));
  const std::int64_t after = first + static_cast<std::int64_t>(live);
  VF own[3], q[3];
  packet_positions(tl, rl, first, own, q);
  MF taken = hn::FirstN(df, live);  // live lanes outside transparent blocks (or all of them)
  if (skip_blocks(tl, rl, own, first, after, taken, n)) return false;
  n.lanes += static_cast<std::int64_t>(lanes);
  Packet p;
  if ((Shade || ByGradient) && tl.records) sample_records<T>(tl.bl, tl.records, q, p);
  else sample_lanes(tl.bl, vox, q, p);
  Lookup s;
  lookup_opacities(tl, p.value, s);
  const MF visible = visible_lanes<T>(tl, p, s, live);
  if (hn::AllFalse(df, visible)) {
    count_lanes(taken, live, n);
    first = after;
    return false;
  }
  lookup_colours(tl, s);
  if constexpr (Shade || ByGradient) {
    VF gv[3];
    packet_gradients(tl, vox, p, visible, gv);
    if constexpr (Shade) shade_lanes(tl.view, gv, rl.light, s.r, s.g, s.b);
    if constexpr (ByGradient) scale_by_gradient(tl, gv, s);
  }
  const VF av = packet_opacities<ByGradient>(tl, rl.ray, first, after, visible, s);
  bool terminated = false;
  const std::size_t end = accumulate(tl, av, s, live, acc, terminated);
  const MF done = hn::FirstN(df, end);
  n.shaded += static_cast<std::int64_t>(hn::CountTrue(df, hn::And(visible, done)));
  count_lanes(hn::And(taken, done), end, n);
  if (terminated) {
    n.skipped_terminated += rl.ray.k_end - (first + static_cast<std::int64_t>(end) - 1);
    return true;
  }
  first = after;
  return false;
}

// One ray's samples `run` (what the hull leaves of its interval) in packets of Lanes(DF)
// consecutive lattice samples; writes its pixel when it gathered any opacity.
template <bool Shade, bool ByGradient, StoredVoxel T>
HWY_INLINE void cast_ray_lanes(const TileLanes& tl, const T* vox, const Ray& ray, Run run, RGBA32& pixel,
                               RayCounts& n) {
  const DF df;
  const RayLanes rl(tl.view, ray, run);
  Accumulator acc{hn::Zero(df), hn::Zero(df), hn::Zero(df)};
  bool stopped = false;  // by the termination
  for (std::int64_t first = run.first; first <= run.last;)
    if (cast_packet<Shade, ByGradient>(tl, vox, rl, first, acc, n)) {
      stopped = true;
      break;
    }
  if (!stopped) count_outside_hull(n, ray.k_end - run.last);
  if (acc.t < 1.0f)
    pixel = RGBA32{{hn::GetLane(hn::SumOfLanes(df, acc.r)), hn::GetLane(hn::SumOfLanes(df, acc.g)),
                    hn::GetLane(hn::SumOfLanes(df, acc.b)), 1.0f - acc.t}};
}

// The SIMD renderer's tile loop on voxels of type T. Per ray: the scalar renderer's interval,
// the hull clip, then the ray's packets (cast_ray_lanes).
template <bool Shade, bool ByGradient, StoredVoxel T>
void cast_tile_lanes(const View& view, const T* vox, const Rect& tile, Image<RGBA32>& image, RayCounts& counts) {
  const TileLanes tl(view, Shade || ByGradient);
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
      Run run{ray.k_begin, ray.k_end};
      if (view.hull) {
        const auto i = static_cast<std::size_t>((py - tile.y0) * tile.width() + (px - tile.x0));
        run = hull_run(view, ray, hull_near[i], hull_far[i], n);
        if (run.first > run.last) continue;
      }
      cast_ray_lanes<Shade, ByGradient>(tl, vox, ray, run, row[px], n);
    }
  }
  counts += n;
}

// cast_tile_simd for this target: one instantiation for each of shaded or not, with gradient
// opacity (view.gradient_opacity) or not, so that neither costs a test per packet.
void CastTile(const View& view, bool shade, const Rect& tile, Image<RGBA32>& image, RayCounts& counts) {
  const bool by_gradient = view.gradient_opacity != nullptr;
  view.brick->voxels.visit([&](auto voxels) {
    const auto* vox = voxels.data();
    if (shade && by_gradient) cast_tile_lanes<true, true>(view, vox, tile, image, counts);
    else if (shade) cast_tile_lanes<true, false>(view, vox, tile, image, counts);
    else if (by_gradient) cast_tile_lanes<false, true>(view, vox, tile, image, counts);
    else cast_tile_lanes<false, false>(view, vox, tile, image, counts);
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
