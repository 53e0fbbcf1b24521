#pragma once
/// @file landmarks.h
/// The four landmarks of the tooth frame (paper Sec. 2): A buccal bump, B lingual bump, C mesial contact,
/// D distal contact, in mesh coordinates (mm); and reading them from JSON.
#include <crownlink/core/json.h>
#include <crownlink/mesh/tri_mesh.h>

#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace crownlink {

/// A, B, C, D in mesh coordinates, mm.
struct Landmarks {
  Vec3 A = Vec3::Zero();  ///< buccal bump (height of contour)
  Vec3 B = Vec3::Zero();  ///< lingual bump
  Vec3 C = Vec3::Zero();  ///< mesial contact convexity
  Vec3 D = Vec3::Zero();  ///< distal contact convexity

  /// Landmark i (0..3 = A..D).
  [[nodiscard]] Vec3& operator[](int i) { return i == 0 ? A : i == 1 ? B : i == 2 ? C : D; }
  [[nodiscard]] const Vec3& operator[](int i) const { return i == 0 ? A : i == 1 ? B : i == 2 ? C : D; }
  /// "A".."D" for i = 0..3.
  [[nodiscard]] static const char* name(int i) { return i == 0 ? "A" : i == 1 ? "B" : i == 2 ? "C" : "D"; }
};

/// Landmarks from a parsed JSON value: either `{"A": [x,y,z], "B": .., "C": .., "D": ..}` or an object
/// with such a "landmarks" member (the bundled teeth's sidecar files).
/// @throws InputError naming `source` and the missing or malformed member
[[nodiscard]] Landmarks landmarks_from_json(const json::Value& value, std::string_view source = "landmarks");

/// Reads a landmarks file (either format above). @throws InputError (missing file, bad JSON, bad member)
[[nodiscard]] Landmarks read_landmarks(const std::string& path);

/// The sidecar file of a mesh: same folder and stem, extension .json ("teeth/molar-16.stl" ->
/// "teeth/molar-16.json").
[[nodiscard]] std::string sidecar_path(const std::string& mesh_path);

/// The sidecar's landmarks when the sidecar exists and has a "landmarks" member; std::nullopt when there
/// is no sidecar or it has no "landmarks". @throws InputError when the sidecar exists but is malformed
[[nodiscard]] std::optional<Landmarks> read_sidecar_landmarks(const std::string& mesh_path);

/// `{"A": [..], "B": [..], "C": [..], "D": [..]}`.
[[nodiscard]] json::Value landmarks_to_json(const Landmarks& landmarks);

}  // namespace crownlink
