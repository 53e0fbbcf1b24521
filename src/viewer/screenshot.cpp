#include <crownlink/viewer/screenshot.h>

#include <cstring>

#include "gl.h"

#define STB_IMAGE_WRITE_IMPLEMENTATION
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#endif
#include <stb/stb_image_write.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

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
  if (width <= 0 || height <= 0 ||
      rgb.size() < static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3) {
    if (error != nullptr) *error = "no pixels to write";
    return false;
  }
  if (stbi_write_png(path.c_str(), width, height, 3, rgb.data(), width * 3) == 0) {
    if (error != nullptr) *error = "cannot write " + path;
    return false;
  }
  return true;
}

bool save_framebuffer_png(const std::string& path, int width, int height, std::string* error) {
  return write_png_rgb(path, read_framebuffer_rgb(width, height), width, height, error);
}

}  // namespace crownlink::viewer
