#pragma once
/// @file tooth_shape.h
/// Analytic crown shapes of the bundled teeth. Each crown is the zero set of a smooth field built as a
/// rounded intersection (log-sum-exp) of five "faces" — buccal, lingual, mesial and distal walls and the
/// occlusal (incisal) top — each a graph surface over its coordinate plane carrying the anatomy.
/// Tooth frame: +X buccal (labial), +Y mesial, +Z occlusal; right-handed (X × Y = Z). Units: mm.
#include <crownlink/mesh/tri_mesh.h>

#include <array>
#include <memory>
#include <string>

namespace crownlink::toothgen {

/// One crown shape. The open crown is the part of {field = 0} above the margin height.
class ToothShape {
 public:
  virtual ~ToothShape() = default;
  /// < 0 inside the crown, > 0 outside; close to the signed distance (mm) near the surface.
  [[nodiscard]] virtual double field(const Vec3& p) const = 0;
  /// Height (z, mm) of the cervical margin at azimuth theta = atan2(y, x) about the z axis.
  [[nodiscard]] virtual double margin_height(double theta) const = 0;
  /// A point inside the crown from which every ray meets the surface exactly once (star centre).
  [[nodiscard]] virtual Vec3 star_centre() const = 0;
};

/// Where the landmark seeds of a tooth are looked for: for each of A (buccal bump), B (lingual bump),
/// C (mesial contact), D (distal contact) a point on the tooth's axis side and the horizontal direction in
/// which the surface is searched from it.
struct LandmarkProbe {
  Vec3 origin;
  Vec3 direction;
};

/// The description of one bundled tooth.
struct ToothSpec {
  int fdi = 0;
  std::string name;       ///< e.g. "upper right central incisor"
  std::string file_stem;  ///< e.g. "incisor-11"
  int target_vertices = 0;
  std::unique_ptr<ToothShape> shape;
  std::array<LandmarkProbe, 4> landmark_probes;  ///< A, B, C, D
};

/// Upper right central incisor (FDI 11): about 8.5 × 7 × 10.5 mm (MD × BL × crown height).
ToothSpec make_incisor_11();
/// Upper right first molar (FDI 16): about 10 × 11 × 7.5 mm (MD × BL × crown height).
ToothSpec make_molar_16();

}  // namespace crownlink::toothgen
