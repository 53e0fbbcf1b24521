#pragma once
/// @file png.h
/// A minimal PNG encoder (8-bit RGB; deflate with the fixed Huffman codes and a simple LZ77, so no
/// compression library is needed) for the images the core makes without a GPU, such as the
/// benchmark's scaling plot.
#include <cstdint>
#include <string>
#include <vector>

namespace crownlink {

/// An 8-bit RGB image, rows top to bottom, width × height × 3 bytes.
struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;

  RgbImage() = default;
  /// A width × height image filled with (r, g, b).
  RgbImage(int width, int height, std::uint8_t r = 255, std::uint8_t g = 255, std::uint8_t b = 255);
  /// Sets pixel (x, y) when it lies inside the image (x right, y down).
  void set(int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t b);
};

/// The PNG file of `image` (signature, IHDR, one IDAT holding one fixed-Huffman deflate block, IEND).
/// @throws InputError when the image is empty or its pixel buffer does not match its size.
[[nodiscard]] std::string encode_png(const RgbImage& image);

/// encode_png() written atomically to `path` (core/atomic_file.h). @throws IoError when it cannot be written.
void write_png(const std::string& path, const RgbImage& image);

}  // namespace crownlink
