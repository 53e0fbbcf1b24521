// crownlink-requirement-feasibility FILE...: can the design engine's thickness requirement be met at all
// on these crowns, under the paper's occlusal/axial classification and under alternatives?
//
// For every judged crown vertex (outside the margin band) it computes the least thickness any abutment
// keeping every region minimum could give it (thickness_bound.h: the nearest point inside the crown
// outside every ball B(c_k, lo_k)), and counts the vertices whose least thickness is above their region's
// maximum: too thick whatever the solver does ("forced"). When a region has more than 1 % forced, the
// requirement (at least 99 % in range) cannot be met there. Rules compared (docs/algorithms/lffd.md,
// "Can the requirement be met"):
//   box       the paper's classification (DESIGN.md step 4), what the product uses by default;
//   box+n60   box-occlusal vertices whose outward normal is more than 60 degrees from Z become axial
//             (the labial and lingual faces of an incisor's incisal third; params steep_occlusal_angle);
//   box+n45   the same at 45 degrees;
// each also with the vertices within 0.5 or 1.0 mm (Euclidean) of a vertex of the other region judged
// apart (params transition_band; their lower bounds still count). The labels are the product's own
// (classify_regions with classify_options). Landmarks automatic, as `design --auto`.
// The box rule's "seated" rows add a path of insertion along the frame's Z, with walls converging by 0,
// 3 or 6 degrees (insertion_bound.h: the nearest point inside the crown whose downward cone meets no
// minimum ball), every judged vertex counted; "max" is the largest such least thickness in the region
// (docs/open-decisions.md section 3).
#include <crownlink/design/design_params.h>
#include <crownlink/design/design_session.h>
#include <crownlink/design/insertion_bound.h>
#include <crownlink/design/thickness_bound.h>
#include <crownlink/frame/classification.h>
#include <crownlink/geometry/direction_field.h>
#include <crownlink/mesh/mesh_topology.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <string>
#include <vector>

using namespace crownlink;

namespace {

struct Rule {
  const char* name;
  double max_angle_deg;  // box-occlusal vertices whose normal is farther from Z than this become axial
};

void report(const std::string& path) {
  DesignSession session;
  session.load_tooth(path);
  session.auto_landmarks();
  const TriMesh& crown = session.crown();
  const MeshTopology topology(crown);
  const ThicknessRanges ranges = session.params().ranges;
  const std::vector<Vec3> field = smoothed_normal_field(crown, topology);  // the rays' directions, as the loop
  std::vector<Vec3> inward(field.size());
  for (size_t i = 0; i < field.size(); ++i) inward[i] = -field[i];

  std::printf("%s (%d vertices)\n", path.c_str(), crown.num_vertices());
  std::printf("  %-8s %-13s %16s %16s\n", "rule", "judged", "axial forced", "occlusal forced");
  for (const Rule rule : {Rule{"box", 180.0}, Rule{"box+n60", 60.0}, Rule{"box+n45", 45.0}}) {
    // The product's classification with this rule (design params steep_occlusal_angle, transition_band).
    DesignParams params = session.params();
    params.steep_occlusal_angle = rule.max_angle_deg;
    const RegionLabels labels =
        classify_regions(crown, topology, session.frame(), session.box(), classify_options(params));
    std::vector<double> lower(crown.vertices.size(), std::numeric_limits<double>::infinity());
    std::vector<int> judged;
    for (size_t i = 0; i < lower.size(); ++i) {
      if (labels.in_margin_band[i]) continue;
      lower[i] = ranges.of(labels.region[i]).lo;
      judged.push_back(static_cast<int>(i));
    }
    // The balls do not depend on the band (its vertices keep their minima): one bound per rule.
    ThicknessBoundOptions bound;
    bound.columns_axis = session.frame().z;  // as the design session's forced_too_thick()
    const std::vector<double> least = least_possible_thickness(crown, topology, lower, inward, judged, bound);
    for (const double band : {0.0, 0.5, 1.0}) {
      params.transition_band = band;
      const RegionLabels banded =
          classify_regions(crown, topology, session.frame(), session.box(), classify_options(params));
      int count[2] = {0, 0}, forced[2] = {0, 0};
      for (size_t k = 0; k < judged.size(); ++k) {
        const size_t i = static_cast<size_t>(judged[k]);
        const int r = labels.region[i] == Region::Occlusal;
        if (banded.judged_apart(i)) continue;
        ++count[r];
        if (std::isfinite(least[k]) && least[k] > ranges.of(labels.region[i]).hi + 0.005) ++forced[r];
      }
      char judged_label[32];
      std::snprintf(judged_label, sizeof judged_label, band > 0 ? "band %.1f apart" : "all", band);
      auto cell = [](int f, int n) {
        char buf[40];
        std::snprintf(buf, sizeof buf, "%5.1f %% of %5d", n > 0 ? 100.0 * f / n : 0.0, n);
        return std::string(buf);
      };
      std::printf("  %-8s %-13s %16s %16s\n", rule.name, judged_label, cell(forced[0], count[0]).c_str(),
                  cell(forced[1], count[1]).c_str());
    }
    if (rule.max_angle_deg < 180.0) continue;
    // The same minima with a path of insertion along the frame's Z (insertion_bound.h), every judged
    // vertex of the box rule: what seating the crown would force on top of the minima.
    for (const double taper : {0.0, 3.0, 6.0}) {
      InsertionBoundOptions io;
      io.taper_deg = taper;
      const std::vector<double> seated =
          least_insertable_thickness(crown, topology, lower, session.frame().z, judged, io);
      int count[2] = {0, 0}, forced[2] = {0, 0};
      double most[2] = {0.0, 0.0};
      for (size_t k = 0; k < judged.size(); ++k) {
        const size_t i = static_cast<size_t>(judged[k]);
        const int r = labels.region[i] == Region::Occlusal;
        ++count[r];
        if (seated[k] > ranges.of(labels.region[i]).hi + 0.005) ++forced[r];
        if (std::isfinite(seated[k])) most[r] = std::max(most[r], seated[k]);
      }
      auto cell = [](int f, int n, double m) {
        char buf[48];
        std::snprintf(buf, sizeof buf, "%5.1f %% (max %.2f)", n > 0 ? 100.0 * f / n : 0.0, m);
        return std::string(buf);
      };
      char label[32];
      std::snprintf(label, sizeof label, "seated, %.0f deg", taper);
      std::printf("  %-8s %-13s %16s %16s\n", rule.name, label, cell(forced[0], count[0], most[0]).c_str(),
                  cell(forced[1], count[1], most[1]).c_str());
    }
  }
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: crownlink-requirement-feasibility FILE... (STL/PLY/OBJ crowns, mm)\n");
    return 2;
  }
  int status = 0;
  for (int a = 1; a < argc; ++a) {
    try {
      report(argv[a]);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", argv[a], e.what());
      status = 2;
    }
  }
  return status;
}
