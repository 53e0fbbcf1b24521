#pragma once
/// @file edits.h
/// Scripted crown edits (the edits file of `crownlink-cli design --edits`, DESIGN.md):
/// a list applied in order, e.g. [{"at":"A","normal":0.5},{"at":"D","normal":0.3,"radius":1.5}].
#include <crownlink/core/json.h>
#include <crownlink/mesh/tri_mesh.h>

#include <string>
#include <vector>

namespace crownlink {

/// One drag of the crown surface.
struct Edit {
  enum class Anchor { Landmark, Occlusal, Point };
  enum class Kind { Normal, Move };
  Anchor anchor = Anchor::Occlusal;
  char landmark = 'A';        ///< 'A'..'D' when anchor == Landmark
  Vec3 point = Vec3::Zero();  ///< mm, mesh coordinates, when anchor == Point (nearest crown vertex)
  Kind kind = Kind::Normal;
  double normal = 0.0;               ///< mm along the vertex's outward normal (negative presses in)
  Vec3 move = Vec3::Zero();          ///< mm, when kind == Move
  bool move_in_local_frame = false;  ///< "frame": "local" (X, Y, Z of the tooth) or "world"
  double radius = 0.0;               ///< mm; > 0 drags every vertex within it with a smooth falloff

  /// "A +0.50 mm normal", "occlusal move [0,0,0.3] local r=1.5" — for history and warnings.
  [[nodiscard]] std::string describe() const;
};

/// @throws InputError naming the entry and what is wrong ("edits[2].at: unknown landmark \"E\"").
std::vector<Edit> edits_from_json(const json::Value& v, const std::string& source = "edits");
json::Value edits_to_json(const std::vector<Edit>& edits);
std::vector<Edit> read_edits_file(const std::string& path);

}  // namespace crownlink
