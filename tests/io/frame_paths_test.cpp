#include "sortlast/io/frame_paths.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace sortlast {
namespace {

// The message of the std::invalid_argument that FramePaths(name, frames, "--out") throws, or "".
std::string error_of(const std::string& name, std::int64_t frames = 3) {
  try {
    FramePaths paths(name, frames, "--out");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return {};
}

TEST(FramePaths, APlainNameForOneFrameIsUsedAsItIs) {
  const FramePaths paths("out/sortlast.png", 1, "--out");
  EXPECT_FALSE(paths.numbered());
  EXPECT_EQ(paths.path(0), "out/sortlast.png");
}

TEST(FramePaths, APlainNameForSeveralFramesIsNumberedBeforeItsExtension) {
  const FramePaths paths("sortlast.png", 36, "--out");
  EXPECT_TRUE(paths.numbered());
  EXPECT_EQ(paths.path(0), "sortlast_0000.png");
  EXPECT_EQ(paths.path(35), "sortlast_0035.png");
  EXPECT_EQ(paths.path(12345), "sortlast_12345.png");
  EXPECT_EQ(FramePaths("a.b/image", 2, "--out").path(1), "a.b/image_0001");
  EXPECT_EQ(FramePaths("dir/f.nii.npy", 2, "--npy").path(1), "dir/f.nii_0001.npy");
}

TEST(FramePaths, APatternIsFormattedAsPrintfWould) {
  EXPECT_EQ(FramePaths("orbit/frame_%04d.png", 3, "--out").path(2), "orbit/frame_0002.png");
  EXPECT_EQ(FramePaths("f%d.png", 20, "--out").path(17), "f17.png");
  EXPECT_EQ(FramePaths("f%i.png", 2, "--out").path(1), "f1.png");
  EXPECT_EQ(FramePaths("f%3d.png", 2, "--out").path(7), "f  7.png");
  EXPECT_EQ(FramePaths("f%-3d.png", 2, "--out").path(7), "f7  .png");
  EXPECT_EQ(FramePaths("f%.3d.png", 2, "--out").path(7), "f007.png");
  EXPECT_EQ(FramePaths("100%%_%02d.png", 2, "--out").path(1), "100%_01.png");
  // A pattern is numbered for one frame too.
  const FramePaths one("frame_%04d.png", 1, "--out");
  EXPECT_TRUE(one.numbered());
  EXPECT_EQ(one.path(0), "frame_0000.png");
}

TEST(FramePaths, APercentSignAloneIsALiteralOnlyWhenDoubled) {
  EXPECT_EQ(FramePaths("100%%.png", 1, "--out").path(0), "100%.png");
  EXPECT_EQ(FramePaths("100%%.png", 2, "--out").path(1), "100%_0001.png");
}

TEST(FramePaths, RejectsConversionsThatAreNotOneInteger) {
  EXPECT_NE(error_of("frame_%s.png").find("'%s' is not an integer conversion"), std::string::npos);
  EXPECT_NE(error_of("frame_%04f.png").find("'%04f' is not an integer conversion"), std::string::npos);
  EXPECT_NE(error_of("frame_%ld.png").find("'%l' is not an integer conversion"), std::string::npos);
  EXPECT_NE(error_of("frame_%").find("'%' is not an integer conversion"), std::string::npos);
  EXPECT_NE(error_of("frame_%d_%d.png").find("found more than one"), std::string::npos);
  EXPECT_NE(error_of("run_%02d/frame.png").find("not in a folder name"), std::string::npos);
  EXPECT_NE(error_of("f%99999d.png").find("field width"), std::string::npos);
  EXPECT_EQ(error_of("f%d_%d.png").rfind("--out f%d_%d.png: ", 0), 0u);  // names the option and the value
}

}  // namespace
}  // namespace sortlast
