#pragma once
/// @file preview.h
/// A small software rasterizer for the tooth previews: orthographic views, z-buffer, per-pixel
/// interpolated normals, Lambert + a little Blinn specular, 2x2 supersampling, PNG via stb_image_write.
#include <crownlink/mesh/tri_mesh.h>

#include <string>
#include <vector>

namespace crownlink::toothgen {

/// One view: the camera sits on the side `toward_camera` points to, `up` is the image's up direction.
struct PreviewView {
  std::string label;
  Vec3 toward_camera;
  Vec3 up;
};

/// The standard views of a crown in the tooth frame: occlusal, buccal, lingual, mesial and two isometric.
std::vector<PreviewView> standard_views();

/// Renders the views in a grid (3 columns) of view_px square cells, a title on top, and writes a PNG.
/// The scale is the same in every cell. Inner (back-facing) surfaces are drawn in a darker tint.
/// @throws IoError when the PNG cannot be written.
void render_preview(const TriMesh& mesh, const std::vector<PreviewView>& views, int view_px, const std::string& title,
                    const std::string& png_path);

}  // namespace crownlink::toothgen
