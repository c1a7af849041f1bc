#include "sortlast/io/png.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "io_test_support.hpp"

namespace sortlast {
namespace {

using test::error_of;

using test::bytes_of;
using test::TestDir;
using test::write_bytes;

TEST(Png, WrittenThenReadBackEqualForEveryChannelCount) {
  TestDir dir;
  std::mt19937 random(3);
  for (int channels = 1; channels <= 4; ++channels) {
    const std::int64_t width = 17, height = 9;
    std::vector<std::uint8_t> pixels(static_cast<std::size_t>(width * height * channels));
    for (auto& p : pixels) p = static_cast<std::uint8_t>(random());
    const auto path = dir / (std::string("c") + std::to_string(channels) + ".png");
    write_png(path, width, height, channels, pixels.data());
    const PngImage back = read_png(path);
    EXPECT_EQ(back.width, width);
    EXPECT_EQ(back.height, height);
    EXPECT_EQ(back.channels, channels);
    EXPECT_EQ(back.pixels, pixels) << channels << " channels";
  }
  EXPECT_EQ(dir.entries(), (std::set<std::string>{"c1.png", "c2.png", "c3.png", "c4.png"}));
}

TEST(Png, EncodedInMemoryReadsBackEqual) {
  TestDir dir;
  std::mt19937 random(5);
  for (int channels : {3, 4}) {
    const std::int64_t width = 23, height = 6;
    std::vector<std::uint8_t> pixels(static_cast<std::size_t>(width * height * channels));
    for (auto& p : pixels) p = static_cast<std::uint8_t>(random());
    const std::vector<std::uint8_t> bytes = encode_png(width, height, channels, pixels.data());
    const auto path = dir / "memory.png";
    write_bytes(path, bytes_of(std::string(bytes.begin(), bytes.end())));
    const PngImage back = read_png(path);
    EXPECT_EQ(back.channels, channels);
    EXPECT_EQ(back.pixels, pixels) << channels << " channels";
  }
  EXPECT_THROW(encode_png(0, 1, 3, nullptr), std::runtime_error);
  EXPECT_THROW(encode_png(1, 1, 5, nullptr), std::runtime_error);
}

// The bytes inside the IDAT chunks of the PNG `png`, in order (the chunks' CRCs checked).
std::vector<std::uint8_t> idat_bytes(const std::vector<std::uint8_t>& png) {
  std::vector<std::uint8_t> data;
  std::size_t at = 8;  // after the signature
  while (at + 12 <= png.size()) {
    const std::size_t length = std::size_t{png[at]} << 24 | std::size_t{png[at + 1]} << 16 |
                               std::size_t{png[at + 2]} << 8 | std::size_t{png[at + 3]};
    const std::string type(png.begin() + static_cast<std::ptrdiff_t>(at + 4), png.begin() + static_cast<std::ptrdiff_t>(at + 8));
    const std::uint8_t* body = png.data() + at + 8;
    const std::uint8_t* crc = body + length;
    const auto expected = static_cast<std::uint32_t>(crc32(crc32(0, png.data() + at + 4, 4), body, static_cast<uInt>(length)));
    EXPECT_EQ(std::uint32_t{crc[0]} << 24 | std::uint32_t{crc[1]} << 16 | std::uint32_t{crc[2]} << 8 | crc[3], expected) << type;
    if (type == "IDAT") data.insert(data.end(), body, body + length);
    at += 12 + length;
  }
  return data;
}

// A frame as rendered: a blank margin, a smooth disc and a noisy band, 3 bytes a pixel.
std::vector<std::uint8_t> rendered_like(std::int64_t width, std::int64_t height) {
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width * height * 3), 0);
  std::mt19937 random(11);
  for (std::int64_t y = 0; y < height; ++y)
    for (std::int64_t x = 0; x < width; ++x) {
      const double dx = static_cast<double>(x - width / 2), dy = static_cast<double>(y - height / 2);
      const double r = std::sqrt(dx * dx + dy * dy) / static_cast<double>(height / 3);
      std::uint8_t* p = &rgb[static_cast<std::size_t>((y * width + x) * 3)];
      if (r < 1)
        for (int c = 0; c < 3; ++c) p[c] = static_cast<std::uint8_t>(255 * (1 - r) * (c + 1) / 3);
      if (y > height * 3 / 4 && x < width / 2)
        for (int c = 0; c < 3; ++c) p[c] = static_cast<std::uint8_t>(random());
    }
  return rgb;
}

TEST(Png, EveryRowIsFilteredUpAtZlibsFastestLevelAndDecodesToThePixels) {
  const std::int64_t width = 96, height = 64;
  const std::vector<std::uint8_t> rgb = rendered_like(width, height);
  const std::vector<std::uint8_t> png = encode_png(width, height, 3, rgb.data());
  ASSERT_EQ(std::memcmp(png.data(), "\x89PNG\r\n\x1a\n", 8), 0);
  const std::vector<std::uint8_t> stream = idat_bytes(png);
  ASSERT_GE(stream.size(), 2u);
  EXPECT_EQ(kPngZlibLevel, 1);
  EXPECT_STREQ(kPngRowFilter, "up");
  // The zlib header's FLEVEL (the top two bits of its second byte): 0, the fastest levels (0, 1).
  EXPECT_EQ(stream[1] >> 6, 0);
  const std::size_t row_bytes = static_cast<std::size_t>(width) * 3 + 1;
  std::vector<std::uint8_t> raw(row_bytes * static_cast<std::size_t>(height));
  uLongf raw_size = static_cast<uLongf>(raw.size());
  ASSERT_EQ(uncompress(raw.data(), &raw_size, stream.data(), static_cast<uLong>(stream.size())), Z_OK);
  ASSERT_EQ(raw_size, raw.size());
  // Each row: the filter type 2 ("up"), then each byte less the byte above it (0 above row 0).
  for (std::int64_t y = 0; y < height; ++y) {
    const std::uint8_t* row = raw.data() + static_cast<std::size_t>(y) * row_bytes;
    ASSERT_EQ(row[0], 2) << "row " << y;
    for (std::size_t i = 0; i + 1 < row_bytes; ++i) {
      const std::size_t at = static_cast<std::size_t>(y * width * 3) + i;
      const std::uint8_t above = y > 0 ? rgb[at - static_cast<std::size_t>(width * 3)] : 0;
      ASSERT_EQ(static_cast<std::uint8_t>(row[i + 1] + above), rgb[at]) << "row " << y << " byte " << i;
    }
  }
  TestDir dir;
  write_png(dir / "frame.png", width, height, 3, rgb.data());
  EXPECT_EQ(read_png(dir / "frame.png").pixels, rgb);
}

TEST(Png, OnePixelAndWideImages) {
  TestDir dir;
  const std::vector<std::uint8_t> one = {1, 2, 3};
  write_png(dir / "one.png", 1, 1, 3, one.data());
  EXPECT_EQ(read_png(dir / "one.png").pixels, one);
  std::vector<std::uint8_t> wide(769 * 2);
  for (std::size_t i = 0; i < wide.size(); ++i) wide[i] = static_cast<std::uint8_t>(i * 7);
  write_png(dir / "wide.png", 769, 2, 1, wide.data());
  EXPECT_EQ(read_png(dir / "wide.png").pixels, wide);
}

TEST(Png, ImageIsWrittenAsItsDisplayColours) {
  TestDir dir;
  Image<GA64> image(4, 3);
  image.at(0, 0) = GA64{{0.5, 0.5}};
  image.at(3, 2) = GA64{{0.9, 1.0}};
  write_png(dir / "ga.png", image, {0.0, 0.0, 1.0});
  const PngImage back = read_png(dir / "ga.png");
  EXPECT_EQ(back.width, 4);
  EXPECT_EQ(back.height, 3);
  EXPECT_EQ(back.channels, 3);
  EXPECT_EQ(back.pixels, display_rgb(image, {0.0, 0.0, 1.0}));
  EXPECT_EQ(std::vector<std::uint8_t>(back.pixels.begin(), back.pixels.begin() + 3),
            (std::vector<std::uint8_t>{128, 128, 255}));  // row 0 is the top row of the picture
}

TEST(Png, BadArgumentsAreRefusedAndLeaveNoFile) {
  TestDir dir;
  const std::vector<std::uint8_t> pixels(64, 0);
  const auto path = dir / "bad.png";
  EXPECT_NE(error_of([&] { write_png(path, 4, 4, 5, pixels.data()); }).find(path.string() + ": "),
            std::string::npos);
  EXPECT_NE(error_of([&] { write_png(path, 0, 4, 1, pixels.data()); }).find("between 1 and"), std::string::npos);
  EXPECT_NE(error_of([&] { write_png(path, 4, -1, 1, pixels.data()); }).find("between 1 and"), std::string::npos);
  EXPECT_NE(error_of([&] { write_png(path, 1LL << 31, 1, 1, pixels.data()); }).find("between 1 and"),
            std::string::npos);
  EXPECT_NE(error_of([&] { write_png(path, 4, 4, 1, nullptr); }).find("without pixels"), std::string::npos);
  EXPECT_NE(error_of([&] { write_png(path, Image<RGBA32>(0, 0)); }).find("between 1 and"), std::string::npos);
  EXPECT_TRUE(dir.entries().empty());
}

TEST(Png, LibpngErrorsBecomeExceptionsAndLeaveNoFile) {
  TestDir dir;
  // libpng refuses widths above its default limit of 1,000,000 from inside png_set_IHDR.
  const std::vector<std::uint8_t> row(2'000'000, 0);
  const std::string message = error_of([&] { write_png(dir / "huge.png", 2'000'000, 1, 1, row.data()); });
  EXPECT_EQ(message.rfind((dir / "huge.png").string() + ": cannot write PNG: ", 0), 0u) << message;
  EXPECT_NE(message.find("width exceeds"), std::string::npos) << message;
  EXPECT_TRUE(dir.entries().empty());
}

TEST(Png, MissingDirectoryIsAnErrorNamingThePath) {
  TestDir dir;
  const std::vector<std::uint8_t> pixels(3, 0);
  const auto path = dir / "nowhere" / "out.png";
  EXPECT_NE(error_of([&] { write_png(path, 1, 1, 3, pixels.data()); }).find(path.string()), std::string::npos);
  EXPECT_TRUE(dir.entries().empty());
}

TEST(Png, ReadingSomethingElseIsAnErrorNamingThePath) {
  TestDir dir;
  write_bytes(dir / "not.png", bytes_of("this is not a PNG file at all"));
  EXPECT_EQ(error_of([&] { read_png(dir / "not.png"); }).rfind((dir / "not.png").string() + ": cannot read PNG: ", 0),
            0u);
  const std::vector<std::uint8_t> pixels(3 * 4 * 4, 9);
  write_png(dir / "cut.png", 4, 4, 3, pixels.data());
  std::filesystem::resize_file(dir / "cut.png", 60);
  EXPECT_EQ(error_of([&] { read_png(dir / "cut.png"); }).rfind((dir / "cut.png").string() + ": ", 0), 0u);
  EXPECT_EQ(error_of([&] { read_png(dir / "absent.png"); }),
            (dir / "absent.png").string() + ": cannot open: No such file or directory");
}

}  // namespace
}  // namespace sortlast
