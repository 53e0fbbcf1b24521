// The PNG encoder: the file decodes back to the pixels (stored deflate blocks read by hand here), every
// chunk's CRC checks, bad images are InputErrors, writing is atomic.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/png.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace crownlink;

namespace {

std::uint32_t be32(const std::string& s, size_t at) {
  return (std::uint32_t{static_cast<std::uint8_t>(s[at])} << 24) |
         (std::uint32_t{static_cast<std::uint8_t>(s[at + 1])} << 16) |
         (std::uint32_t{static_cast<std::uint8_t>(s[at + 2])} << 8) |
         std::uint32_t{static_cast<std::uint8_t>(s[at + 3])};
}

// Bitwise CRC-32 (no table: independent of the encoder's).
std::uint32_t crc(const std::string& s, size_t begin, size_t end) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (size_t i = begin; i < end; ++i) {
    c ^= static_cast<std::uint8_t>(s[i]);
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

struct Decoded {
  int width = 0, height = 0;
  std::string pixels;  // rows with their filter bytes stripped
};

Decoded decode(const std::string& png) {
  Decoded d;
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  std::string z;
  for (size_t at = 8; at < png.size();) {
    const std::uint32_t len = be32(png, at);
    const std::string type = png.substr(at + 4, 4);
    EXPECT_EQ(be32(png, at + 8 + len), crc(png, at + 4, at + 8 + len)) << type;
    if (type == "IHDR") {
      d.width = static_cast<int>(be32(png, at + 8));
      d.height = static_cast<int>(be32(png, at + 12));
      EXPECT_EQ(png[at + 16], 8);  // bit depth
      EXPECT_EQ(png[at + 17], 2);  // RGB
    } else if (type == "IDAT") {
      z += png.substr(at + 8, len);
    }
    at += 12 + len;
  }
  // zlib header, stored blocks, Adler-32.
  EXPECT_EQ(static_cast<std::uint8_t>(z[0]), 0x78);
  std::string raw;
  size_t at = 2;
  for (;;) {
    const bool last = z[at] & 1;
    EXPECT_EQ(z[at] & 6, 0);  // stored
    const size_t n =
        static_cast<std::uint8_t>(z[at + 1]) | (static_cast<size_t>(static_cast<std::uint8_t>(z[at + 2])) << 8);
    const size_t nn =
        static_cast<std::uint8_t>(z[at + 3]) | (static_cast<size_t>(static_cast<std::uint8_t>(z[at + 4])) << 8);
    EXPECT_EQ(n ^ 0xFFFFu, nn);
    raw += z.substr(at + 5, n);
    at += 5 + n;
    if (last) break;
  }
  std::uint32_t a = 1, b = 0;
  for (char c : raw) {
    a = (a + static_cast<std::uint8_t>(c)) % 65521u;
    b = (b + a) % 65521u;
  }
  EXPECT_EQ(be32(z, at), (b << 16) | a);
  const size_t row = static_cast<size_t>(d.width) * 3;
  for (int y = 0; y < d.height; ++y) {
    EXPECT_EQ(raw[static_cast<size_t>(y) * (row + 1)], 0);  // filter: none
    d.pixels += raw.substr(static_cast<size_t>(y) * (row + 1) + 1, row);
  }
  return d;
}

}  // namespace

TEST(Png, DecodesBackToThePixels) {
  RgbImage img(3, 2, 10, 20, 30);
  img.set(2, 1, 255, 0, 128);
  img.set(5, 5, 1, 2, 3);  // outside: ignored
  const Decoded d = decode(encode_png(img));
  EXPECT_EQ(d.width, 3);
  EXPECT_EQ(d.height, 2);
  EXPECT_EQ(d.pixels, std::string(img.rgb.begin(), img.rgb.end()));
}

TEST(Png, LargeImagesSpanSeveralStoredBlocks) {
  RgbImage img(300, 200);  // 180,200 bytes of scanlines: three blocks
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 300; ++x) img.set(x, y, static_cast<std::uint8_t>(x), static_cast<std::uint8_t>(y), 7);
  const Decoded d = decode(encode_png(img));
  EXPECT_EQ(d.pixels, std::string(img.rgb.begin(), img.rgb.end()));
}

TEST(Png, BadImagesAreInputErrorsAndWritesAreAtomic) {
  EXPECT_THROW(RgbImage(0, 5), InputError);
  RgbImage broken(2, 2);
  broken.rgb.pop_back();
  EXPECT_THROW((void)encode_png(broken), InputError);
  EXPECT_THROW((void)encode_png(RgbImage{}), InputError);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "crownlink-test-png";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "a.png").string();
  const RgbImage written(4, 4, 1, 2, 3);
  write_png(path, written);
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(decode(ss.str()).pixels, std::string(written.rgb.begin(), written.rgb.end()));
  EXPECT_THROW(write_png((dir / "missing" / "b.png").string(), RgbImage(1, 1)), IoError);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator{}), 1);
  std::filesystem::remove_all(dir);
}
