#pragma once
/// @file linkage.h
/// The linkage of L-FFD (paper Sec. 4.2, Eq. 4.6, Fig. 8): how far the abutment point q under a dragged
/// crown point Q moves when Q moves by D.
///
/// The printed bounds on Δd = D − d mix D_axial with 2·D_occlusion and cannot all be right (DESIGN.md).
/// Their intent, which we implement: after the drag the thickness at Q must stay inside its region's
/// range. To first order the thickness at Q changes by Δd·n, n the unit vector from q's surface point to
/// Q, so the limited linkage clamps the normal component of Δd to [lo − t_Q, hi − t_Q] shrunk by a small
/// safety margin, and leaves the tangential part of d = s ⊙ D as Eq. 4.6 gives it.
#include <crownlink/design/design_params.h>
#include <crownlink/frame/local_frame.h>

namespace crownlink {

/// What the linkage decided for one drag.
struct LinkageResult {
  Vec3 d = Vec3::Zero();           ///< the abutment displacement (world mm)
  double predicted_thickness = 0;  ///< t_Q + Δd·n, mm
  bool limited = false;            ///< the limit changed d (the proportional d would leave the range)
};

/// Computes d for a crown drag D (world mm) at a point of thickness t_Q whose unit direction from the
/// abutment to the crown is n (world), in a region with range `range`.
/// @param scale the paper's s_x, s_y, s_z (Eq. 3.1), applied in the tooth frame (Eq. 4.6)
/// @param safety how far inside the range the limited mode aims (mm, e.g. 0.05); at most a quarter of the
///   range's width, so that a narrow range keeps a band to aim at
LinkageResult linkage_displacement(const Vec3& D, const LocalFrame& frame, const Vec3& scale, LinkageMode mode,
                                   double t_Q, const Vec3& n, const ThicknessRange& range, double safety = 0.05);

}  // namespace crownlink
