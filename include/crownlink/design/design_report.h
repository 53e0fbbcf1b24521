#pragma once
/// @file design_report.h
/// report.json (DESIGN.md): what a design is and whether its exports can be made. One builder for
/// `crownlink-cli design` and the GUI's export, which add only what is theirs (the edit log, the history).
#include <crownlink/core/json.h>
#include <crownlink/design/design_session.h>

namespace crownlink {

/// The report of the session's current design and the files `outputs` names: input, vertex and
/// triangle counts, landmarks, frame with the local box and region counts, params, per-region
/// thickness with forced_too_thick, all_in_range, the last update's iterations and timings (ms),
/// warnings, outputs, and the checks of the exported solids: "watertight" (abutment, crown_solid) and
/// "self_intersections" (abutment, inner_crown, crown_solid; see mesh/self_intersection.h), and the
/// abutment's "undercuts" along the frame's z (undercuts_to_json). Parts the session does not have yet
/// (no frame, no abutment) are left out.
[[nodiscard]] json::Value design_report(const DesignSession& session, const ExportPaths& outputs);

/// report.json's "undercuts" of an open abutment seated along `axis` (geometry/undercut.h): the axis, the
/// area and the undercut area (mm², faces pointing below the plane normal to the axis), the largest
/// depth (mm) and where it is, the vertices deeper than 0, 0.1, 0.25 and 0.5 mm, and the axis within
/// 20° along which the least area is undercut.
[[nodiscard]] json::Value undercuts_to_json(const TriMesh& abutment, const Vec3& axis);

/// {"dmffd_crown", "dmffd_abutment", "thickness", "smoothing", "total"}, ms (the paper's Table 1 rows).
[[nodiscard]] json::Value timings_to_json(const StageTimings& timings);

}  // namespace crownlink
