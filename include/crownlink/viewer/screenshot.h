#pragma once
/// @file screenshot.h
/// Saving what the GL context has drawn as a PNG.
#include <cstdint>
#include <string>
#include <vector>

namespace crownlink::viewer {

/// Reads the current read buffer (the back buffer before swapping) of `width`×`height` pixels with
/// glReadPixels, as RGB rows from top to bottom.
std::vector<std::uint8_t> read_framebuffer_rgb(int width, int height);

/// Writes top-to-bottom RGB pixels as PNG (core/png.h, atomically: a failed write leaves the previous file). Returns
/// false (and fills `error`) when the file cannot be written.
bool write_png_rgb(const std::string& path, const std::vector<std::uint8_t>& rgb, int width, int height,
                   std::string* error = nullptr);

/// read_framebuffer_rgb + write_png_rgb.
bool save_framebuffer_png(const std::string& path, int width, int height, std::string* error = nullptr);

}  // namespace crownlink::viewer
