// Writing a screenshot's pixels as PNG (no window: the pixels are given).
#include <crownlink/core/png.h>
#include <crownlink/viewer/screenshot.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace cv = crownlink::viewer;
namespace fs = std::filesystem;

namespace {

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

fs::path fresh_dir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("crownlink-screenshot-" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

}  // namespace

TEST(Screenshot, WritesThePixelsWithTheCorePngEncoder) {
  crownlink::RgbImage image(5, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 5; ++x)
      image.set(x, y, static_cast<std::uint8_t>(40 * x), static_cast<std::uint8_t>(70 * y), 9);
  const fs::path path = fresh_dir("ok") / "shot.png";
  std::string error = "untouched";
  ASSERT_TRUE(cv::write_png_rgb(path.string(), image.rgb, 5, 3, &error));
  EXPECT_EQ(error, "untouched");
  EXPECT_EQ(read_all(path), crownlink::encode_png(image));  // the same bytes: one encoder in the program
}

TEST(Screenshot, TooFewPixelsWriteNothing) {
  const fs::path path = fresh_dir("short") / "shot.png";
  std::string error;
  EXPECT_FALSE(cv::write_png_rgb(path.string(), std::vector<std::uint8_t>(44, 0), 5, 3, &error));  // 5 x 3 x 3 = 45
  EXPECT_EQ(error, "no pixels to write");
  EXPECT_FALSE(cv::write_png_rgb(path.string(), {}, 0, 0, &error));
  EXPECT_FALSE(fs::exists(path));
}

TEST(Screenshot, AnUnwritablePathSaysWhyAndLeavesNoFile) {
  const fs::path path = fresh_dir("missing") / "no-such-folder" / "shot.png";
  std::string error;
  EXPECT_FALSE(cv::write_png_rgb(path.string(), std::vector<std::uint8_t>(12, 255), 2, 2, &error));
  EXPECT_EQ(error.rfind("cannot write " + path.string() + ": ", 0), 0u) << error;
  EXPECT_FALSE(fs::exists(path));
}
