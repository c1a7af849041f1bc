#include "sortlast/io/png.hpp"

#include <gtest/gtest.h>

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
