// The PNG encoder: the file decodes back to the pixels (inflated by hand here, stored and fixed-Huffman
// blocks), every chunk's CRC checks, runs compress, bad images are InputErrors, writing is atomic.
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
  // zlib header, then deflate (stored or fixed-Huffman blocks, RFC 1951), then Adler-32.
  EXPECT_EQ(static_cast<std::uint8_t>(z[0]), 0x78);
  std::string raw;
  size_t bitpos = 16;  // after the two header bytes
  auto bit = [&]() {
    const int v = (static_cast<std::uint8_t>(z[bitpos / 8]) >> (bitpos % 8)) & 1;
    ++bitpos;
    return v;
  };
  auto bits = [&](int n) {  // an integer, least significant bit first
    int v = 0;
    for (int i = 0; i < n; ++i) v |= bit() << i;
    return v;
  };
  auto code = [&](int n, int start_value) {  // n more Huffman bits, most significant first
    int v = start_value;
    for (int i = 0; i < n; ++i) v = (v << 1) | bit();
    return v;
  };
  static const int lbase[29] = {3,  4,  5,  6,  7,  8,  9,  10, 11,  13,  15,  17,  19,  23, 27,
                                31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
  static const int lextra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
  static const int dbase[30] = {1,   2,   3,   4,   5,   7,    9,    13,   17,   25,   33,   49,   65,    97,    129,
                                193, 257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577};
  static const int dextra[30] = {0, 0, 0, 0, 1, 1, 2, 2,  3,  3,  4,  4,  5,  5,  6,
                                 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13};
  for (bool last = false; !last;) {
    last = bit() == 1;
    const int type = bits(2);
    if (type == 0) {
      bitpos = (bitpos + 7) / 8 * 8;
      const size_t at = bitpos / 8;
      const size_t n =
          static_cast<std::uint8_t>(z[at]) | (static_cast<size_t>(static_cast<std::uint8_t>(z[at + 1])) << 8);
      const size_t nn =
          static_cast<std::uint8_t>(z[at + 2]) | (static_cast<size_t>(static_cast<std::uint8_t>(z[at + 3])) << 8);
      EXPECT_EQ(n ^ 0xFFFFu, nn);
      raw += z.substr(at + 4, n);
      bitpos = 8 * (at + 4 + n);
      continue;
    }
    EXPECT_EQ(type, 1) << "only stored and fixed-Huffman blocks are expected";
    if (type != 1) break;
    for (;;) {
      int sym = code(7, 0);  // 7-bit codes: 256-279
      if (sym <= 23) {
        sym += 256;
      } else {
        sym = code(1, sym);  // 8 bits
        if (sym >= 0x30 && sym <= 0xBF)
          sym -= 0x30;
        else if (sym >= 0xC0 && sym <= 0xC7)
          sym = sym - 0xC0 + 280;
        else
          sym = code(1, sym) - 0x190 + 144;  // 9 bits
      }
      if (sym < 256) {
        raw.push_back(static_cast<char>(sym));
      } else if (sym == 256) {
        break;
      } else {
        const int l = sym - 257;
        const int len = lbase[l] + bits(lextra[l]);
        const int d = code(5, 0);
        const size_t dist = static_cast<size_t>(dbase[d]) + static_cast<size_t>(bits(dextra[d]));
        EXPECT_LE(dist, raw.size());
        for (int k = 0; k < len; ++k) raw.push_back(raw[raw.size() - dist]);
      }
    }
  }
  size_t at = (bitpos + 7) / 8;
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

TEST(Png, LargeImagesRoundTripAndRunsCompress) {
  RgbImage img(300, 200);  // 180,200 bytes of scanlines
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 300; ++x) img.set(x, y, static_cast<std::uint8_t>(x), static_cast<std::uint8_t>(y), 7);
  const Decoded d = decode(encode_png(img));
  EXPECT_EQ(d.pixels, std::string(img.rgb.begin(), img.rgb.end()));
  // A white image with a few lines (what a plot is): the matches of the pixel left and above shrink it.
  RgbImage plot(300, 200);
  for (int x = 0; x < 300; ++x) plot.set(x, 100, 30, 120, 180);
  for (int y = 0; y < 200; ++y) plot.set(150, y, 230, 110, 20);
  const std::string png = encode_png(plot);
  EXPECT_LT(png.size(), plot.rgb.size() / 50);
  EXPECT_EQ(decode(png).pixels, std::string(plot.rgb.begin(), plot.rgb.end()));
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
