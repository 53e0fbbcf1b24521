#pragma once
/// @file frame_report.h
/// The whole frame step in one call, as the CLI's `frame` verb and the design report run it: seeds ->
/// SEF picks -> frame and box -> occlusal/axial/margin labels, and its JSON (DESIGN.md, "Frame JSON").
#include <crownlink/core/json.h>
#include <crownlink/frame/auto_landmarks.h>
#include <crownlink/frame/classification.h>
#include <crownlink/frame/landmarks.h>
#include <crownlink/frame/regions.h>
#include <crownlink/frame/sef.h>
#include <crownlink/frame/tooth_frame.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/tri_mesh.h>

#include <array>
#include <string>
#include <vector>

namespace crownlink {

/// Options of the frame step.
struct FrameStepOptions {
  SefOptions sef;
  FrameOptions frame;
  ClassifyOptions classify;
};

/// Everything the frame step found.
struct FrameReport {
  Landmarks seeds;                 ///< the seeds as given (clicks, file, sidecar or automatic)
  std::array<SefResult, 4> picks;  ///< SEF result per landmark A..D
  ToothFrame frame;                ///< frame, box, Z orientation
  RegionLabels labels;             ///< per-vertex region and margin band
  RegionCounts counts;             ///< occlusal, axial, margin counts
  std::vector<std::string> notes;  ///< ambiguities and fallbacks, one line each
};

/// Seeds -> SEF (each seed named "the seed for A" .. in errors) -> frame -> labels.
/// @throws InputError for bad seeds or degenerate picks (the message names the landmark)
[[nodiscard]] FrameReport run_frame_step(const TriMesh& mesh, const MeshTopology& topology, const Landmarks& seeds,
                                         const FrameStepOptions& options = {});

/// Automatic landmarks -> frame -> labels; the automatic notes are carried over.
[[nodiscard]] FrameReport run_frame_step_auto(const TriMesh& mesh, const MeshTopology& topology,
                                              const AutoOptions& auto_options = {},
                                              const FrameStepOptions& options = {});

/// `{"landmarks": {"A": {"seed", "vertex", "point", "gaussian_curvature", "criterion", "reason"}, ..},
///   "frame": {"origin", "x", "y", "z", "bbox_min", "bbox_max", "z_flipped", "z_reason"},
///   "regions": {"occlusal", "axial", "margin"}, "notes": [..]}`; bbox in local coordinates (mm).
[[nodiscard]] json::Value frame_to_json(const FrameReport& report);

}  // namespace crownlink
