#pragma once
/// @file auto_landmarks.h
/// Automatic seeds for the four landmarks, from the mesh alone in any pose (no clicks). The rules, and
/// how well they did on the real crowns, are in docs/algorithms/frame.md:
///  1. occlusal direction n: the normal of the margin loop (its vector area, Newell's method), oriented
///     from the margin toward the crown's bulk (surface centroid);
///  2. the outline: principal axes of the vertices projected along n (area-weighted), major and minor;
///  3. which of the two is buccolingual: anatomy puts the buccal/lingual heights of contour in the
///     cervical/middle third and the proximal contacts in the occlusal/incisal third, and the cervical
///     line rises on the proximal sides. So the axis whose extreme points and margin sectors lie lower
///     (closer to the margin along n) is buccolingual. When the two cues together differ by less than
///     `ambiguity_mm`, the tooth type decides: anterior (height/width >= 0.95) -> buccolingual is the
///     shorter axis; posterior -> the longer (upper molars; lower molars are the other way round);
///  4. A, B: the extreme points along ±buccolingual; C, D: along ∓(n × AB) so that AB × CD points
///     occlusal; vertices within `margin_clearance` of the margin are not candidates; each pair is then
///     levelled: both ends are the extremes among vertices within `level_band` of the pair's mean
///     height, so that AB and CD lie across n and Z = AB × CD stays close to n;
///  5. Optionally SEF refines each seed (options.refine, off by default: measured to tilt the frame,
///     docs/algorithms/frame.md Sec. 5).
/// Shape alone cannot tell buccal from lingual or mesial from distal: A may be lingual and C distal. The
/// frame is still valid (X and Y may point the other way); the notes say so.
#include <crownlink/frame/landmarks.h>
#include <crownlink/frame/sef.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/tri_mesh.h>

#include <array>
#include <string>
#include <vector>

namespace crownlink {

/// Anterior (incisors, canines) or posterior (premolars, molars), from the crown's proportions.
enum class ToothKind { Anterior, Posterior };

/// Options of auto_landmarks.
struct AutoOptions {
  SefOptions sef;                 ///< refinement of each seed
  bool refine = false;            ///< run SEF on the seeds (false, the default: points = the seeds, which
                                  ///< are vertices). SEF moved the picks in height and tilted Z on 5 of
                                  ///< 6 teeth (frame.md Sec. 5), so it is opt-in.
  double margin_clearance = 1.0;  ///< mm; seeds keep at least this far from the margin loop
  double ambiguity_mm = 0.2;      ///< below this the buccolingual cue defers to the tooth kind
  double anterior_ratio = 0.95;   ///< height / outline width at or above which the tooth is anterior
  double level_band = 0.5;        ///< mm; each pair's ends are the extremes within this of the pair's mean
                                  ///< height (0 = the plain extremes)
};

/// Automatic landmarks and the evidence behind them.
struct AutoLandmarks {
  Landmarks seeds;                    ///< extreme points (mesh vertices) before SEF
  Landmarks points;                   ///< after SEF (equal to seeds when refine is false)
  std::array<SefResult, 4> picks;     ///< SEF result per landmark A..D (vertex, curvature, reason)
  Vec3 occlusal = Vec3::UnitZ();      ///< unit, from the margin toward the bulk
  Vec3 buccolingual = Vec3::UnitX();  ///< unit ⟂ occlusal; A is the extreme along +, B along −
  Vec3 mesiodistal = Vec3::UnitY();   ///< buccolingual × occlusal; D is the extreme along +, C along −
  ToothKind kind = ToothKind::Posterior;
  double height = 0;                  ///< extent along occlusal, mm
  double bl_width = 0, md_width = 0;  ///< outline extents, mm
  double bl_score = 0;                ///< mm by which the buccolingual features lie lower (> 0 = confident)
  std::vector<std::string> notes;     ///< what the user should know (ambiguities, fallbacks)
};

/// Finds A, B, C, D on `mesh` without user input.
/// @throws InputError for an empty mesh or one too small or flat to have an outline
[[nodiscard]] AutoLandmarks auto_landmarks(const TriMesh& mesh, const MeshTopology& topology,
                                           const AutoOptions& options = {});

/// "anterior" / "posterior".
[[nodiscard]] const char* to_string(ToothKind kind);

}  // namespace crownlink
