#include <crownlink/core/exceptions.h>
#include <crownlink/core/png.h>
#include <crownlink/viewer/screenshot.h>

#include <algorithm>
#include <cstddef>
#include <cstring>

#include "gl.h"

namespace crownlink::viewer {

std::vector<std::uint8_t> read_framebuffer_rgb(int width, int height) {
  if (width <= 0 || height <= 0) return {};
  const std::size_t row = static_cast<std::size_t>(width) * 3;
  std::vector<std::uint8_t> bottom_up(row * static_cast<std::size_t>(height));
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, bottom_up.data());
  std::vector<std::uint8_t> top_down(bottom_up.size());
  for (int y = 0; y < height; ++y) {
    std::memcpy(top_down.data() + static_cast<std::size_t>(y) * row,
                bottom_up.data() + static_cast<std::size_t>(height - 1 - y) * row, row);
  }
  return top_down;
}

bool write_png_rgb(const std::string& path, const std::vector<std::uint8_t>& rgb, int width, int height,
                   std::string* error) {
  const std::size_t bytes =
      static_cast<std::size_t>(std::max(width, 0)) * static_cast<std::size_t>(std::max(height, 0)) * 3;
  if (width <= 0 || height <= 0 || rgb.size() < bytes) {
    if (error != nullptr) *error = "no pixels to write";
    return false;
  }
  RgbImage image;
  image.width = width;
  image.height = height;
  image.rgb.assign(rgb.begin(), rgb.begin() + static_cast<std::ptrdiff_t>(bytes));
  try {
    write_png(path, image);  // atomically: a failed write leaves the previous file as it was
  } catch (const Error& e) {
    if (error != nullptr) *error = e.what();
    return false;
  }
  return true;
}

bool save_framebuffer_png(const std::string& path, int width, int height, std::string* error) {
  return write_png_rgb(path, read_framebuffer_rgb(width, height), width, height, error);
}

}  // namespace crownlink::viewer
