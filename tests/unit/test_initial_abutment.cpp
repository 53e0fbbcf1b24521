// The initial abutment (paper Sec. 3): Eq. 3.1/3.2 on a box, the paper variant's fixed margin loop,
// and the offset variant's margin line (its depth, and smooth under a ragged crown margin).
#include <crownlink/design/initial_abutment.h>
#include <crownlink/design/thickness_solve.h>
#include <crownlink/frame/tooth_frame.h>
#include <crownlink/mesh/mesh_topology.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "test_helpers.h"

namespace crownlink {
namespace {

LocalBox box_of(const TriMesh& m, const LocalFrame& f) {
  return local_bounding_box(m, f);
}

TEST(InitialAbutment, Eq32OnABoxGivesTheExpectedExtents) {
  const TriMesh b = test::box(Vec3(-5, -4, -1), Vec3(5, 4, 6.5), 3);  // 10 x 8 x 7.5 mm about O = 0
  const LocalFrame frame;
  const LocalBox box = box_of(b, frame);
  const AbutmentScale s = abutment_scale(box, 1.25, 1.75, InitialScaling::Paper);
  EXPECT_DOUBLE_EQ(s.paper.x(), (10.0 - 1.25) / 10.0);  // Eq. 3.1
  EXPECT_DOUBLE_EQ(s.paper.z(), (7.5 - 1.75) / 7.5);
  const LocalBox scaled = box_of(TriMesh{scale_about_origin(b.vertices, frame, s), b.faces}, frame);
  const Vec3 e = scaled.extent();
  EXPECT_NEAR(e.x(), 10.0 - 1.25, 1e-12);
  EXPECT_NEAR(e.y(), 8.0 - 1.25, 1e-12);
  EXPECT_NEAR(e.z(), 7.5 - 1.75, 1e-12);
  // Per side: every side moves in by D, except the bottom (Z below O keeps the margin's height).
  const AbutmentScale p = abutment_scale(box, 1.25, 1.75, InitialScaling::PerSide);
  const LocalBox per_side = box_of(TriMesh{scale_about_origin(b.vertices, frame, p), b.faces}, frame);
  EXPECT_NEAR(per_side.max.x(), 5.0 - 1.25, 1e-12);
  EXPECT_NEAR(per_side.min.x(), -5.0 + 1.25, 1e-12);
  EXPECT_NEAR(per_side.max.y(), 4.0 - 1.25, 1e-12);
  EXPECT_NEAR(per_side.min.y(), -4.0 + 1.25, 1e-12);
  EXPECT_NEAR(per_side.max.z(), 6.5 - 1.75, 1e-12);
  EXPECT_NEAR(per_side.min.z(), -1.0, 1e-12);
}

TEST(InitialAbutment, PaperVariantScalesThenSmoothsWithTheMarginLoopHeld) {
  const TriMesh crown = test::hemisphere(5.0, 16, 64);
  const MeshTopology topology(crown);
  LocalFrame frame;
  frame.origin = Vec3(0, 0, 1.0);
  DesignParams params;
  params.initial_scaling = InitialScaling::Paper;
  const LocalBox box = box_of(crown, frame);
  const TriMesh a = initial_abutment(crown, topology, frame, box, params);
  EXPECT_EQ(a.faces, crown.faces);  // C' = C
  // The margin loop is where Eq. 3.2 put it (smoothing holds it); every other vertex moved by both.
  const std::vector<Vec3> scaled = scale_about_origin(
      crown.vertices, frame, abutment_scale(box, params.d_axial, params.d_occlusion, params.initial_scaling));
  int smoothed = 0;
  for (int v = 0; v < crown.num_vertices(); ++v) {
    if (topology.is_boundary_vertex(v)) {
      EXPECT_EQ(a.vertices[v], scaled[v]);
    } else {
      smoothed += a.vertices[v] != scaled[v];
    }
  }
  EXPECT_GT(smoothed, crown.num_vertices() / 2);
}

/// Mean |second difference| along the crown's boundary loop of `x` (mm): how ragged that line is.
double raggedness(const MeshTopology& topology, const std::vector<Vec3>& x) {
  const std::vector<int>& loop = topology.boundary_loops().front();
  const size_t n = loop.size();
  double sum = 0.0;
  for (size_t k = 0; k < n; ++k) sum += (x[loop[(k + n - 1) % n]] - 2.0 * x[loop[k]] + x[loop[(k + 1) % n]]).norm();
  return sum / static_cast<double>(n);
}

TEST(InitialAbutment, TheMarginLineLiesAtTheMarginDepth) {
  const TriMesh crown = test::hemisphere(5.0, 24, 96);
  const MeshTopology topology(crown);
  const LocalFrame frame;
  const DesignParams params;  // InitialScaling::Offset
  const std::vector<Vec3> a = offset_abutment(crown, topology, frame, box_of(crown, frame), params);
  const double depth = margin_line_depth(params.ranges);
  // The line's own smoothing shrinks it by sigma^2 / (2 R), about 0.01 mm here.
  for (int v : topology.boundary_loops().front()) EXPECT_NEAR((a[v] - crown.vertices[v]).norm(), depth, 0.02);
}

TEST(InitialAbutment, TheOffsetVariantLeavesEachRegionsDepthAndTheSharedBoundAtTheirBoundary) {
  // A hemisphere about O: the box rule calls a point occlusal where z >= max(|x|, |y|) (35-45 deg of
  // elevation). Deep in each region the abutment lies D_axial / D_occlusion under the crown; where the
  // regions meet, at the bound the two ranges share (axial maximum = occlusal minimum, 1.5 mm), so that
  // neither side starts out of its range. (Toward the margin the depth falls to the margin line's: 1.19
  // mm at 7.5 deg, so the axial band looked at is 14-20 deg; 5 - |a| is the exact distance to the sphere.)
  const TriMesh crown = test::hemisphere(5.0, 24, 96);
  const MeshTopology topology(crown);
  const LocalFrame frame;
  const DesignParams params;  // InitialScaling::Offset, D_axial 1.25, D_occlusion 1.75
  const std::vector<Vec3> a = offset_abutment(crown, topology, frame, box_of(crown, frame), params);
  const double shared = 0.5 * (params.ranges.axial.hi + params.ranges.occlusal.lo);
  ASSERT_DOUBLE_EQ(shared, 1.5);
  int deep_axial = 0, deep_occlusal = 0, at_boundary = 0;
  double boundary_sum = 0;
  for (int v = 0; v < crown.num_vertices(); ++v) {
    const Vec3& c = crown.vertices[v];
    const double elevation = std::asin(std::clamp(c.z() / 5.0, -1.0, 1.0)) * 180.0 / M_PI;
    const double depth = 5.0 - a[v].norm();
    if (elevation > 14.0 && elevation < 20.0) {
      EXPECT_NEAR(depth, params.d_axial, 0.03) << "vertex " << v;
      ++deep_axial;
    } else if (elevation > 70.0) {
      EXPECT_NEAR(depth, params.d_occlusion, 0.01) << "vertex " << v;
      ++deep_occlusal;
    } else if (std::abs(c.z() - std::max(std::abs(c.x()), std::abs(c.y()))) < 0.1) {
      // 1.48-1.53 mm here; meeting at D_axial instead of the shared bound would give 1.42-1.48.
      EXPECT_NEAR(depth, shared, 0.04) << "vertex " << v;
      boundary_sum += depth;
      ++at_boundary;
    }
  }
  EXPECT_GT(deep_axial, 100);
  EXPECT_GT(deep_occlusal, 100);
  EXPECT_GT(at_boundary, 20);
  EXPECT_NEAR(boundary_sum / at_boundary, shared, 0.025);
}

TEST(InitialAbutment, ARaggedCrownMarginGivesASmoothMarginLine) {
  // The rim zigzags 0.12 mm up and down every 0.33 mm, as a scan's gum line: the abutment's margin line
  // (the crown's offset inward) must not, or the first rows of the abutment and the crown solid's band
  // fold over each other.
  const TriMesh crown = test::jagged_rim_hemisphere(5.0, 24, 96, 0.12);
  const MeshTopology topology(crown);
  const LocalFrame frame;
  const DesignParams params;
  const std::vector<Vec3> a = offset_abutment(crown, topology, frame, box_of(crown, frame), params);
  const double crown_ragged = raggedness(topology, crown.vertices), line_ragged = raggedness(topology, a);
  EXPECT_GT(crown_ragged, 0.4);
  EXPECT_LT(line_ragged, 0.05 * crown_ragged) << crown_ragged << " -> " << line_ragged;
  const double depth = margin_line_depth(params.ranges);
  for (int v : topology.boundary_loops().front()) EXPECT_NEAR((a[v] - crown.vertices[v]).norm(), depth, 0.15);
}

}  // namespace
}  // namespace crownlink
