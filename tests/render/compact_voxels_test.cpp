// Compact voxels: which type VoxelArray keeps a file's voxels in, that its values are exactly the
// decoded floats, and the ray caster on compact bricks against the same bricks widened to
// float32: bit for bit when unscaled, within 1/255 when the file is scaled (the stored values are
// interpolated and then scaled, the floats were scaled and then interpolated).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "render_helpers.hpp"
#include "sortlast/render/camera.hpp"
#include "sortlast/render/raycast.hpp"
#include "sortlast/render/transfer_function.hpp"
#include "sortlast/volume/synthetic.hpp"
#include "sortlast/volume/voxel_layout.hpp"

namespace sortlast {
namespace {

using test::max_difference;

TEST(VoxelArray, StoredTypes) {
  for (VoxelType t : {VoxelType::uint8, VoxelType::int8, VoxelType::uint16, VoxelType::int16})
    EXPECT_EQ(stored_voxel_type(t), t);
  for (VoxelType t : {VoxelType::uint32, VoxelType::int32, VoxelType::float32, VoxelType::float64})
    EXPECT_EQ(stored_voxel_type(t), VoxelType::float32);
  EXPECT_EQ(stored_voxel_type(VoxelType::int16, {2.0, -1000.0}), VoxelType::int16);
  EXPECT_EQ(stored_voxel_type(VoxelType::uint8, {-0.5, 3.0}), VoxelType::uint8);
  // A scaling that takes some stored values beyond the float range: kept as floats (infinities).
  EXPECT_EQ(stored_voxel_type(VoxelType::int16, {1e36, 0.0}), VoxelType::float32);
  EXPECT_EQ(stored_voxel_type(VoxelType::uint8, {1e38, 0.0}), VoxelType::float32);
  EXPECT_EQ(stored_voxel_type(VoxelType::uint8, {1.0, std::numeric_limits<double>::infinity()}), VoxelType::float32);

  const VoxelArray a = VoxelArray::zeros(VoxelType::uint16, 10, {0.25, 1.0});
  EXPECT_EQ(a.stored_type(), VoxelType::uint16);
  EXPECT_EQ(a.size(), 10);
  EXPECT_EQ(a.bytes(), 20);
  EXPECT_EQ(a.scaling().slope, 0.25);
  EXPECT_EQ(a.value(3), 1.0f);
  // Float storage holds values: the file's scaling is applied while decoding, not kept.
  const VoxelArray f = VoxelArray::zeros(VoxelType::int32, 4, {0.25, 1.0});
  EXPECT_EQ(f.stored_type(), VoxelType::float32);
  EXPECT_TRUE(f.scaling().identity());
  EXPECT_THROW(VoxelArray(std::vector<float>{1.0f}, {2.0, 0.0}), std::invalid_argument);
}

template <class T>
std::vector<std::byte> file_bytes(std::int64_t count, bool big) {
  std::vector<std::byte> out;
  for (std::int64_t i = 0; i < count; ++i) {
    const auto v = static_cast<T>(i * 7919 % 65536);  // wraps through the whole range of T
    std::byte b[sizeof(T)];
    std::memcpy(b, &v, sizeof b);
    if (big) std::reverse(b, b + sizeof b);
    out.insert(out.end(), b, b + sizeof b);
  }
  return out;
}

template <class T>
void check_decoding(VoxelType type) {
  const std::int64_t count = 1000;
  for (const bool big : {false, true})
    for (const VoxelScaling scaling : {VoxelScaling{}, VoxelScaling{0.5, -3.0}, VoxelScaling{-2.5, 400.0}}) {
      SCOPED_TRACE(std::string(voxel_type_name(type)) + (big ? " big" : " little") + " slope " +
                   std::to_string(scaling.slope));
      VoxelLayout layout;
      layout.type = type;
      layout.endian = big ? Endian::big : Endian::little;
      layout.scaling = scaling;
      const auto bytes = file_bytes<T>(count, big);
      std::vector<float> floats(static_cast<std::size_t>(count));
      decode_layout_voxels(layout, bytes, floats.data());
      // Decoded in two pieces, at an offset, as the slab path does.
      VoxelArray compact = layout_voxel_array(layout, count);
      ASSERT_EQ(compact.stored_type(), type);
      const std::size_t half = static_cast<std::size_t>(count / 2) * sizeof(T);
      decode_layout_voxels(layout, std::span(bytes).first(half), compact, 0);
      decode_layout_voxels(layout, std::span(bytes).subspan(half), compact, count / 2);
      const std::vector<float> values = compact.to_floats();
      ASSERT_EQ(values.size(), floats.size());
      EXPECT_EQ(std::memcmp(values.data(), floats.data(), floats.size() * sizeof(float)), 0);
      for (std::int64_t i = 0; i < count; i += 97) EXPECT_EQ(compact.value(i), floats[static_cast<std::size_t>(i)]);
      VoxelCensus of_compact, of_floats;
      of_compact.add(compact, 0, count);
      of_floats.add(floats);
      EXPECT_EQ(of_compact.min_value, of_floats.min_value);
      EXPECT_EQ(of_compact.max_value, of_floats.max_value);
      EXPECT_EQ(of_compact.nan_voxels + of_compact.infinite_voxels, 0);
    }
}

TEST(VoxelArray, ValuesAreTheDecodedFloats) {
  check_decoding<std::uint8_t>(VoxelType::uint8);
  check_decoding<std::int8_t>(VoxelType::int8);
  check_decoding<std::uint16_t>(VoxelType::uint16);
  check_decoding<std::int16_t>(VoxelType::int16);
}

// A smooth test field stored as T: marschner-lobb mapped onto [lo, hi] and rounded.
template <class T>
std::vector<T> quantised_field(const Dims3& dims, double lo, double hi) {
  const Volume ml = make_marschner_lobb(dims);
  std::vector<T> out(ml.voxels.size());
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = static_cast<T>(std::lround(lo + (hi - lo) * (ml.voxels[i] - ml.min_value) / (ml.max_value - ml.min_value)));
  return out;
}

// The stored values as a float Volume of their values, for the reference renderer.
Volume float_volume(const Dims3& dims, const VoxelArray& voxels) {
  Volume v;
  v.dims = dims;
  v.spacing = {1.0, 1.2, 0.9};
  v.voxels = voxels.to_floats();
  update_value_range(v);
  return v;
}

// The brick of `whole` (stored compactly) that owns `owned`, cut as extract_brick cuts floats.
template <class T>
Brick compact_brick(const Volume& reference, const std::vector<T>& whole, const VoxelScaling& scaling,
                    const Box3& owned) {
  Brick b = extract_brick(reference, owned);
  std::vector<T> part;
  part.reserve(static_cast<std::size_t>(b.voxel_count()));
  for (std::int64_t z = 0; z < b.dims[2]; ++z)
    for (std::int64_t y = 0; y < b.dims[1]; ++y)
      for (std::int64_t x = 0; x < b.dims[0]; ++x)
        part.push_back(whole[static_cast<std::size_t>(reference.index(b.origin[0] + x, b.origin[1] + y, b.origin[2] + z))]);
  b.voxels = VoxelArray(std::move(part), scaling);
  return b;
}

// Renders the volume in `bricks` k-d bricks both ways, composited, shaded and unshaded, and
// returns the largest difference; checks that the pictures are not blank.
template <class T>
double compact_against_float(const std::vector<T>& stored, const VoxelScaling& scaling, int bricks,
                             bool skip_empty_space = true) {
  const Dims3 dims{33, 29, 25};
  const Volume reference = float_volume(dims, VoxelArray(stored, scaling));
  const KdTree tree = KdTree::build(dims, bricks, reference.spacing);
  const VolumeFrame frame{dims, reference.spacing};
  double worst = 0;
  for (const char* preset : {"mri", "cube"}) {
    const TransferFunction tf = parse_transfer_function(transfer_function_text(preset), preset);
    for (const ViewSpec& view : {ViewSpec{30, 20, 1, false}, ViewSpec{200, -35, 1.3, true}}) {
      const Camera camera = make_camera(view, frame, 48, 40);
      RenderOptions options;
      options.skip_empty_space = skip_empty_space;
      std::vector<Image<RGBA32>> compact, widened;
      for (int b = 0; b < bricks; ++b) {
        compact.push_back(render_brick(compact_brick(reference, stored, scaling, tree.brick(b)),
                                       volume_info(reference), tf, camera, options));
        widened.push_back(render_brick(extract_brick(reference, tree.brick(b)), volume_info(reference), tf, camera, options));
      }
      const auto order = visibility_order(tree, camera, frame);
      const Image<RGBA32> a = test::composite_in_order(compact, order), b = test::composite_in_order(widened, order);
      std::int64_t lit = 0;
      for (std::int64_t p = 0; p < a.pixel_count(); ++p) lit += a.data()[p].c[3] > 0.05f;
      EXPECT_GT(lit, a.pixel_count() / 10) << preset;
      worst = std::max(worst, max_difference(a, b));
    }
  }
  return worst;
}

TEST(CompactRender, UnscaledBricksRenderBitForBitAsFloats) {
  const Dims3 dims{33, 29, 25};
  for (const int bricks : {1, 3}) {
    EXPECT_EQ(compact_against_float(quantised_field<std::uint8_t>(dims, 0, 255), {}, bricks), 0.0);
    EXPECT_EQ(compact_against_float(quantised_field<std::int8_t>(dims, -128, 127), {}, bricks), 0.0);
    EXPECT_EQ(compact_against_float(quantised_field<std::uint16_t>(dims, 0, 60000), {}, bricks), 0.0);
    EXPECT_EQ(compact_against_float(quantised_field<std::int16_t>(dims, -1000, 3000), {}, bricks), 0.0);
  }
}

TEST(CompactRender, ScaledBricksStayWithinOneLevel) {
  const Dims3 dims{33, 29, 25};
  const auto field = quantised_field<std::int16_t>(dims, -1000, 3000);
  for (const VoxelScaling scaling : {VoxelScaling{0.37, -50.0}, VoxelScaling{-2.5, 400.0}})
    for (const int bricks : {1, 3}) {
      SCOPED_TRACE("slope " + std::to_string(scaling.slope) + ", " + std::to_string(bricks) + " bricks");
      EXPECT_LE(compact_against_float(field, scaling, bricks), 1.0 / 255);
      // Empty-space skipping on a negative slope (the table is walked backwards) skips nothing visible.
      EXPECT_LE(compact_against_float(field, scaling, bricks, false), 1.0 / 255);
    }
}

// One byte a voxel for uint8 and two for int16, plus one byte per 4^3 block; the SIMD renderer's
// voxel records for shading (on unless turned off) add 8 bytes a voxel.
TEST(CompactRender, BrickBytesPerVoxel) {
  const Dims3 dims{64, 64, 64};
  const TransferFunction tf = parse_transfer_function(transfer_function_text("mri"), "mri");
  const VoxelArray u8(quantised_field<std::uint8_t>(dims, 0, 255));
  const VoxelArray i16(quantised_field<std::int16_t>(dims, -1000, 3000));
  for (const VoxelArray* voxels : {&u8, &i16}) {
    const Volume reference = float_volume(dims, *voxels);
    const KdTree tree = KdTree::build(dims, 1, reference.spacing);
    Brick brick = extract_brick(reference, tree.brick(0));
    brick.voxels = *voxels;
    RenderOptions compact;
    compact.voxel_records = false;
    const BrickRenderer renderer(brick, volume_info(reference), tf, compact);
    const std::int64_t blocks = 16 * 16 * 16;  // the owned box [0, 63)^3 in blocks of 4
    EXPECT_EQ(renderer.bytes(), brick.voxel_count() * static_cast<std::int64_t>(voxels->bytes_per_voxel()) + blocks +
                                    16 * renderer.hull_boxes());
    const BrickRenderer fast(brick, volume_info(reference), tf);
    EXPECT_EQ(fast.bytes(), renderer.bytes() + 8 * brick.voxel_count());
  }
}

}  // namespace
}  // namespace sortlast
