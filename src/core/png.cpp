// A minimal PNG encoder: 8-bit RGB, no filtering, a zlib stream of one deflate block with the fixed
// Huffman codes and a simple LZ77 (RFC 1950, 1951).
#include <crownlink/core/atomic_file.h>
#include <crownlink/core/exceptions.h>
#include <crownlink/core/png.h>

#include <array>
#include <vector>

namespace crownlink {
namespace {

std::uint32_t crc32(const std::string& bytes, size_t begin) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t n = 0; n < 256; ++n) {
      std::uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[n] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFu;
  for (size_t i = begin; i < bytes.size(); ++i) c = table[(c ^ static_cast<std::uint8_t>(bytes[i])) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

void put32(std::string& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<char>((v >> s) & 0xFFu));
}

/// Appends a chunk: length, type, data, CRC of type + data.
void chunk(std::string& out, const char* type, const std::string& data) {
  put32(out, static_cast<std::uint32_t>(data.size()));
  const size_t start = out.size();
  out.append(type, 4);
  out += data;
  put32(out, crc32(out, start));
}

/// Appends bits LSB first, as deflate packs them.
struct BitWriter {
  std::string& out;
  std::uint64_t buffer = 0;
  int count = 0;
  void put(std::uint32_t bits, int n) {
    buffer |= static_cast<std::uint64_t>(bits) << count;
    count += n;
    while (count >= 8) {
      out.push_back(static_cast<char>(buffer & 0xFFu));
      buffer >>= 8;
      count -= 8;
    }
  }
  /// A Huffman code, defined most significant bit first.
  void put_code(std::uint32_t code, int n) {
    std::uint32_t reversed = 0;
    for (int i = 0; i < n; ++i) reversed |= ((code >> i) & 1u) << (n - 1 - i);
    put(reversed, n);
  }
  void flush() {
    if (count > 0) out.push_back(static_cast<char>(buffer & 0xFFu));
    buffer = 0;
    count = 0;
  }
};

/// Literal/length symbol s (0-287) in the fixed Huffman code of RFC 1951, 3.2.6.
void put_symbol(BitWriter& w, int s) {
  if (s < 144)
    w.put_code(0x30u + static_cast<std::uint32_t>(s), 8);
  else if (s < 256)
    w.put_code(0x190u + static_cast<std::uint32_t>(s - 144), 9);
  else if (s < 280)
    w.put_code(static_cast<std::uint32_t>(s - 256), 7);
  else
    w.put_code(0xC0u + static_cast<std::uint32_t>(s - 280), 8);
}

constexpr int kLengthBase[29] = {3,  4,  5,  6,  7,  8,  9,  10, 11,  13,  15,  17,  19,  23, 27,
                                 31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
constexpr int kLengthExtra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                  2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
constexpr int kDistBase[30] = {1,   2,   3,   4,   5,   7,    9,    13,   17,   25,   33,   49,   65,    97,    129,
                               193, 257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577};
constexpr int kDistExtra[30] = {0, 0, 0, 0, 1, 1, 2, 2,  3,  3,  4,  4,  5,  5,  6,
                                6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13};

/// One final deflate block of `raw` with the fixed codes. Matches (LZ77) are looked for at the last
/// position with the same three bytes and at the pixel to the left and the one above (`row` bytes
/// back): a plot is mostly long runs, which this shrinks about a hundredfold.
void deflate_fixed(const std::string& raw, size_t row, std::string& out) {
  BitWriter w{out};
  w.put(1, 1);  // BFINAL
  w.put(1, 2);  // BTYPE = 01, fixed Huffman codes
  constexpr size_t kWindow = 32768, kMaxMatch = 258;
  std::vector<int> head(1u << 15, -1);
  auto hash = [&](size_t i) {
    const auto b = [&](size_t k) { return static_cast<std::uint32_t>(static_cast<std::uint8_t>(raw[k])); };
    return ((b(i) << 10) ^ (b(i + 1) << 5) ^ b(i + 2)) & 0x7FFFu;
  };
  const size_t n = raw.size();
  size_t i = 0;
  while (i < n) {
    size_t best_len = 0, best_dist = 0;
    if (i + 3 <= n) {
      const std::uint32_t h = hash(i);
      const size_t candidates[3] = {head[h] >= 0 ? static_cast<size_t>(head[h]) : i, i >= 3 ? i - 3 : i,
                                    i >= row ? i - row : i};
      for (size_t c : candidates) {
        if (c >= i || i - c > kWindow) continue;
        size_t len = 0;
        while (len < kMaxMatch && i + len < n && raw[c + len] == raw[i + len]) ++len;
        if (len > best_len) {
          best_len = len;
          best_dist = i - c;
        }
      }
      head[h] = static_cast<int>(i);
    }
    if (best_len < 3) {
      put_symbol(w, static_cast<std::uint8_t>(raw[i]));
      ++i;
      continue;
    }
    int l = 28;
    while (kLengthBase[l] > static_cast<int>(best_len)) --l;
    put_symbol(w, 257 + l);
    w.put(static_cast<std::uint32_t>(static_cast<int>(best_len) - kLengthBase[l]), kLengthExtra[l]);
    int d = 29;
    while (kDistBase[d] > static_cast<int>(best_dist)) --d;
    w.put_code(static_cast<std::uint32_t>(d), 5);
    w.put(static_cast<std::uint32_t>(static_cast<int>(best_dist) - kDistBase[d]), kDistExtra[d]);
    for (size_t k = 1; k < best_len && i + k + 3 <= n; ++k) head[hash(i + k)] = static_cast<int>(i + k);
    i += best_len;
  }
  put_symbol(w, 256);  // end of block
  w.flush();
}

}  // namespace

RgbImage::RgbImage(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b) : width(w), height(h) {
  if (w <= 0 || h <= 0) throw InputError("image: width and height must be positive");
  rgb.resize(static_cast<size_t>(w) * static_cast<size_t>(h) * 3);
  for (size_t i = 0; i < rgb.size(); i += 3) {
    rgb[i] = r;
    rgb[i + 1] = g;
    rgb[i + 2] = b;
  }
}

void RgbImage::set(int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  const size_t i = 3 * (static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x));
  rgb[i] = r;
  rgb[i + 1] = g;
  rgb[i + 2] = b;
}

std::string encode_png(const RgbImage& image) {
  if (image.width <= 0 || image.height <= 0) throw InputError("PNG: the image is empty");
  const size_t row = static_cast<size_t>(image.width) * 3;
  if (image.rgb.size() != row * static_cast<size_t>(image.height))
    throw InputError("PNG: the pixel buffer does not match " + std::to_string(image.width) + " x " +
                     std::to_string(image.height));
  // The filtered scanlines: filter type 0 (none) before each row.
  std::string raw;
  raw.reserve((row + 1) * static_cast<size_t>(image.height));
  for (int y = 0; y < image.height; ++y) {
    raw.push_back('\0');
    raw.append(reinterpret_cast<const char*>(image.rgb.data()) + static_cast<size_t>(y) * row, row);
  }
  // zlib: header (deflate, 32K window, no dictionary), one deflate block with the fixed Huffman codes,
  // Adler-32.
  std::string z = {'\x78', '\x01'};
  deflate_fixed(raw, row + 1, z);
  std::uint32_t a = 1, b = 0;
  for (char c : raw) {
    a = (a + static_cast<std::uint8_t>(c)) % 65521u;
    b = (b + a) % 65521u;
  }
  put32(z, (b << 16) | a);

  std::string png = "\x89PNG\r\n\x1a\n";
  std::string ihdr;
  put32(ihdr, static_cast<std::uint32_t>(image.width));
  put32(ihdr, static_cast<std::uint32_t>(image.height));
  ihdr += std::string{'\x08', '\x02', '\x00', '\x00', '\x00'};  // 8 bits, RGB, deflate, no filter set, no interlace
  chunk(png, "IHDR", ihdr);
  chunk(png, "IDAT", z);
  chunk(png, "IEND", "");
  return png;
}

void write_png(const std::string& path, const RgbImage& image) {
  write_file_atomically(path, encode_png(image));
}

}  // namespace crownlink
