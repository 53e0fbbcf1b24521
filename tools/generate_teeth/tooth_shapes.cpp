// The two bundled crowns as analytic fields. All numbers are millimetres in the tooth frame
// (+X buccal/labial, +Y mesial, +Z occlusal; the labial/buccal margin at z = 0).
#include <algorithm>
#include <cmath>
#include <numbers>

#include "shape_math.h"
#include "tooth_shape.h"

namespace crownlink::toothgen {
namespace {

/// First-order signed distance to the graph surface w = g(u, v): (w - g) / sqrt(1 + |grad g|^2).
/// Normalising every face keeps the soft-max roundings the same width everywhere.
template <class Graph>
double graph_term(double w, double u, double v, const Graph& g) {
  constexpr double h = 1e-5;
  const double gu = (g(u + h, v) - g(u - h, v)) / (2.0 * h);
  const double gv = (g(u, v + h) - g(u, v - h)) / (2.0 * h);
  return (w - g(u, v)) / std::sqrt(1.0 + gu * gu + gv * gv);
}

/// A gentle local convexity (0.15 mm high) at a landmark on a face graph over (u, v): it gives the
/// application's feature picking (SEF) a clear most-protruding point at the intended spot.
double landmark_bulge(double u, double v, double u0, double v0) {
  const double a = (u - u0) / 1.3, b = (v - v0) / 1.0;
  return 0.15 * std::exp(-a * a - b * b);
}

/// The bottom far below the margin closes the field so every ray from the star centre leaves it.
double close_bottom(double f, double z) {
  return soft_max(f, -20.0 - z, 0.3);
}

// ---------------------------------------------------------------------------------------------------
// Upper central incisor
// ---------------------------------------------------------------------------------------------------

class Incisor11 final : public ToothShape {
 public:
  double field(const Vec3& p) const override {
    const double x = p.x(), y = p.y(), z = p.z();
    const double faces[4] = {
        graph_term(x, y, z, [this](double u, double v) { return labial(u, v); }),
        graph_term(-x, y, z, [this](double u, double v) { return lingual(u, v); }),
        graph_term(y, x, z, [this](double u, double v) { return mesial(u, v); }),
        graph_term(-y, x, z, [this](double u, double v) { return distal(u, v); }),
    };
    const double walls = soft_max(faces, 4, 0.42);
    const double top = graph_term(z, x, y, [this](double u, double v) { return incisal(u, v); });
    return close_bottom(soft_max(walls, top, 0.2), z);
  }

  double margin_height(double theta) const override {
    // The cemento-enamel junction of an incisor curves up on the proximal sides, more mesially.
    const double s = std::sin(theta);
    return (s > 0.0 ? 1.9 : 1.6) * s * s;
  }

  Vec3 star_centre() const override { return {0.0, 0.0, 3.6}; }

 private:
  // Labial face x = labial(y, z): convex both ways, height of contour in the cervical third, two shallow
  // developmental depressions dividing the incisal half into three lobes.
  double labial(double y, double z) const {
    const double curvature = lab_curv_(z);
    const double lobes = 0.07 * (gauss(y, 1.45, 0.55) + gauss(y, -1.45, 0.55)) * smooth_step(4.5, 9.0, z);
    return lab_(z) - curvature * y * y - lobes + landmark_bulge(y, z, 0.0, 2.0);
  }
  // Lingual face x = -lingual(y, z): cingulum bulge in the cervical third, concave fossa above it bounded
  // by the mesial and distal marginal ridges.
  double lingual(double y, double z) const {
    const double cingulum = 0.8 * gauss(z, 1.7, 1.25) * gauss(y, -0.3, 2.0);
    const double ridge_m = mr_y_m_(z), ridge_d = mr_y_d_(z);
    const double ridges = mr_height_(z) * (gauss(y, ridge_m, 0.85) + gauss(y, -ridge_d, 0.85));
    return fossa_(z) - lin_curv_(z) * y * y + cingulum + ridges;
  }
  // Proximal faces y = mesial(x, z) and y = -distal(x, z): convex labiolingually; the contact areas
  // (the widest points) in the incisal third, the distal one a little more cervical.
  double mesial(double x, double z) const {
    const double c = x - 0.25;
    return mes_(z) - 0.13 * c * c + landmark_bulge(x, z, 0.25, 8.0);
  }
  double distal(double x, double z) const {
    const double c = x - 0.2;
    return dis_(z) - 0.13 * c * c + landmark_bulge(x, z, 0.2, 7.3);
  }
  // Incisal edge z = incisal(x, y): nearly straight, faint mamelon undulation, the distal end lower.
  double incisal(double x, double y) const {
    const double mamelons = 0.05 * std::cos(2.0 * std::numbers::pi * y / 2.8) * smooth_step(-3.6, -2.6, y) *
                            (1.0 - smooth_step(2.6, 3.6, y));
    return 10.5 + 0.03 * y + mamelons - 0.15 * x * x;
  }

  Profile lab_{{-1.0, 2.8}, {0.0, 3.05}, {1.0, 3.25}, {2.0, 3.33}, {3.0, 3.28}, {4.5, 3.08},
               {6.0, 2.78}, {7.5, 2.35}, {9.0, 1.8},  {10.5, 1.0}, {11.5, 0.4}};
  Profile lab_curv_{{0.0, 0.085}, {3.0, 0.075}, {7.0, 0.05}, {10.5, 0.045}};
  Profile fossa_{{-1.0, 2.75}, {0.0, 2.9}, {1.0, 2.95}, {2.0, 2.8},  {3.0, 2.4},  {4.0, 1.95},
                 {5.0, 1.62},  {6.0, 1.4}, {7.5, 1.17}, {9.0, 0.97}, {10.5, 0.7}, {11.5, 0.5}};
  Profile lin_curv_{{0.0, 0.11}, {2.0, 0.1}, {4.0, 0.05}, {6.0, 0.03}, {10.5, 0.025}};
  Profile mr_height_{{1.5, 0.0}, {3.5, 0.38}, {6.0, 0.45}, {9.0, 0.4}, {10.2, 0.12}, {11.0, 0.0}};
  Profile mr_y_m_{{2.0, 1.8}, {4.0, 2.8}, {7.0, 3.2}, {10.5, 3.2}};
  Profile mr_y_d_{{2.0, 1.8}, {4.0, 2.75}, {7.0, 3.1}, {10.5, 2.9}};
  Profile mes_{{-1.0, 3.3}, {0.0, 3.45}, {2.6, 3.72},  {5.0, 4.08}, {7.0, 4.3},
               {8.0, 4.34}, {9.2, 4.28}, {10.5, 4.15}, {11.5, 3.95}};
  Profile dis_{{-1.0, 3.3}, {0.0, 3.45}, {2.1, 3.68},  {5.0, 4.02}, {7.3, 4.2},
               {8.5, 4.1},  {9.6, 3.83}, {10.5, 3.35}, {11.5, 2.6}};
};

// ---------------------------------------------------------------------------------------------------
// Upper first molar
// ---------------------------------------------------------------------------------------------------

struct Vec2 {
  double x, y;
};

/// A cusp: a rounded four-sided pyramid. Its four ridges run from the tip toward the fossa (the
/// triangular ridge), along the occlusal outline on either side (the cusp ridges, gentlest, meeting the
/// neighbouring cusps' ridges in the notches) and down the outer surface; between the ridges the slope is
/// steeper. Slopes are heights per mm of horizontal distance.
struct Cusp {
  Vec2 tip;
  double height;
  double toward;  ///< azimuth (rad) of the triangular ridge, from the tip toward the fossa
  double slope_triangular, slope_rim, slope_outer, slope_between, roundness;

  double operator()(double x, double y) const {
    const double dx = x - tip.x, dy = y - tip.y;
    const double r = std::hypot(dx, dy);
    const double phi = std::atan2(dy, dx) - toward;
    const double ridge_slopes[4] = {slope_triangular, slope_rim, slope_outer, slope_rim};
    double slope = slope_between;
    for (int k = 0; k < 4; ++k) {
      const double d = std::remainder(phi - k * std::numbers::pi / 2.0, 2.0 * std::numbers::pi);
      slope += (ridge_slopes[k] - slope_between) * std::exp(-(d * d) / (0.6 * 0.6));
    }
    // Steepening with distance makes the cusp a rounded dome, as on library crowns, not a cone.
    const double q = std::sqrt(r * r + roundness * roundness) - roundness;
    return height - slope * q * (1.0 + q / 1.8);
  }
};

/// A ridge along the segment a–b (marginal ridges, the oblique ridge), sagging in its middle.
struct Ridge {
  Vec2 a, b;
  double height_a, height_b, sag;
  double slope_left, slope_right, slope_end, roundness;

  double operator()(double x, double y) const {
    const double ex = b.x - a.x, ey = b.y - a.y;
    const double length = std::hypot(ex, ey);
    const double ux = ex / length, uy = ey / length;
    const double px = x - a.x, py = y - a.y;
    const double along = px * ux + py * uy;
    const double side = ux * py - uy * px;  // > 0 on the left of a -> b
    const double clamped = std::clamp(along, 0.0, length);
    const double over = along - clamped;
    const double t = clamped / length;
    const double crest = height_a + (height_b - height_a) * t - 4.0 * sag * t * (1.0 - t);
    const double s = side * (side > 0.0 ? slope_left : slope_right);
    const double e = over * slope_end;
    return crest - (std::sqrt(s * s + e * e + roundness * roundness) - roundness);
  }
};

Vec2 unit_toward(Vec2 from, Vec2 to) {
  const double dx = to.x - from.x, dy = to.y - from.y, n = std::hypot(dx, dy);
  return {dx / n, dy / n};
}

class Molar16 final : public ToothShape {
 public:
  Molar16() {
    // Layout (top view): the central fossa mesial of the oblique ridge, the distal fossa distal of it.
    const Vec2 central_fossa{0.4, 0.9}, distal_fossa{-0.5, -2.2};
    auto cusp = [](Vec2 tip, double h, Vec2 toward, double triangular, double between, double round) {
      const Vec2 u = unit_toward(tip, toward);
      return Cusp{tip, h, std::atan2(u.y, u.x), triangular, 0.28, 0.55, between, round};
    };
    cusps_[kMB] = cusp({2.6, 2.4}, 7.3, central_fossa, 0.42, 0.55, 0.6);
    cusps_[kDB] = cusp({2.75, -2.3}, 7.0, {0.2, -0.9}, 0.42, 0.55, 0.55);
    cusps_[kML] = cusp({-2.4, 1.45}, 7.5, central_fossa, 0.38, 0.5, 0.8);                    // the largest cusp
    cusps_[kDL] = cusp({-2.95, -2.9}, 6.4, distal_fossa, 0.46, 0.6, 0.5);                    // the smallest
    ridges_[0] = Ridge{{2.4, 3.75}, {-2.1, 3.4}, 6.35, 6.45, 0.25, 1.3, 1.0, 1.0, 0.35};     // mesial marginal
    ridges_[1] = Ridge{{-2.5, -3.95}, {2.45, -3.65}, 5.95, 6.05, 0.2, 1.3, 1.0, 1.0, 0.35};  // distal marginal
    ridges_[2] = Ridge{{-2.4, 1.45}, {2.75, -2.3}, 7.2, 6.7, 1.0, 1.0, 1.0, 1.0, 0.6};       // oblique ridge
    // Fissure depth between each pair of elements whose slopes meet in a valley (0 = a continuous ridge).
    depth_[kMB][kDB] = 0.59;  // buccal groove
    depth_[kMB][kML] = 0.65;  // central groove, mesial part
    depth_[kMB][kOR] = 0.59;  // central fossa
    depth_[kDL][kOR] = 0.59;  // distal oblique groove
    depth_[kML][kDL] = 0.59;  // distolingual (lingual) groove
    depth_[kDB][kDL] = 0.45;
    depth_[kMB][kMMR] = depth_[kML][kMMR] = 0.45;                      // mesial triangular fossa
    depth_[kDB][kDMR] = depth_[kDL][kDMR] = depth_[kOR][kDMR] = 0.45;  // distal fossa
  }

  double field(const Vec3& p) const override {
    const double x = p.x(), y = p.y(), z = p.z();
    const double faces[4] = {
        graph_term(x, y, z, [this](double u, double v) { return buccal(u, v); }),
        graph_term(-x, y, z, [this](double u, double v) { return lingual(u, v); }),
        graph_term(y, x, z, [this](double u, double v) { return mesial(u, v); }),
        graph_term(-y, x, z, [this](double u, double v) { return distal(u, v); }),
    };
    const double walls = soft_max(faces, 4, 0.9);
    const double top = graph_term(z, x, y, [this](double u, double v) { return occlusal(u, v); });
    return close_bottom(soft_max(walls, top, 0.38), z);
  }

  double margin_height(double theta) const override {
    const double s = std::sin(theta);
    return (s > 0.0 ? 0.55 : 0.45) * s * s;
  }

  Vec3 star_centre() const override { return {0.0, 0.0, -9.0}; }

 private:
  enum { kMB, kDB, kML, kDL, kMMR, kDMR, kOR, kCount };

  // Occlusal table z = occlusal(x, y): the soft maximum of cusps and ridges; where two of them meet, a
  // fissure of the pair's depth is cut along the valley (the two heights nearly equal and on top).
  double occlusal(double x, double y) const {
    double h[kCount];
    for (int i = 0; i < 4; ++i) h[i] = cusps_[i](x, y);
    for (int i = 0; i < 3; ++i) h[kMMR + i] = ridges_[i](x, y);
    const double top = soft_max(h, kCount, 0.12);
    double fissures = 0.0;
    for (int i = 0; i < kCount; ++i)
      for (int j = i + 1; j < kCount; ++j) {
        const double d = depth_[i][j] + depth_[j][i];
        if (d <= 0.0) continue;
        const double gap = (h[i] - h[j]) / 0.3;
        fissures += d * std::exp(-gap * gap) * std::exp(-(top - 0.5 * (h[i] + h[j])) / 0.25);
      }
    // Fissures fade out over the rim of the occlusal table (the walls carry their own grooves).
    const double rim = std::hypot(x / 4.4, y / 4.1);
    // Where several fissures meet (the pits) their depths saturate instead of adding up.
    const double depth = 0.75 * std::tanh(fissures / 0.75);
    return top - depth * (1.0 - smooth_step(0.8, 1.05, rim));
  }

  // Buccal face: height of contour in the cervical third, two lobes and the buccal groove running down
  // into the occlusal half.
  double buccal(double y, double z) const {
    const double lobes = 0.12 * (gauss(y, 2.4, 1.3) + gauss(y, -2.3, 1.3)) * smooth_step(2.5, 5.5, z);
    const double groove = 0.28 * gauss(y, 0.05, 0.5) * smooth_step(3.5, 6.5, z);
    return buc_(z) - 0.045 * y * y + lobes - groove + landmark_bulge(y, z, 1.6, 2.2);
  }
  // Lingual face: height of contour in the middle third, the large mesiolingual lobe, the lingual groove.
  double lingual(double y, double z) const {
    const double lobe = 0.15 * gauss(y, 1.4, 1.8) * smooth_step(2.0, 5.0, z);
    const double groove = 0.28 * gauss(y, -0.95, 0.55) * smooth_step(2.5, 6.0, z);
    return lin_(z) - 0.05 * y * y + lobe - groove + landmark_bulge(y, z, 1.6, 3.0);
  }
  // Proximal faces: contact convexities near the occlusal/middle third junction, buccal of the centre;
  // the 0.07 x terms skew the outline into the rhomboid of an upper molar (acute mesiobuccal angle).
  double mesial(double x, double z) const {
    const double c = x - 0.8;
    return mes_(z) + 0.07 * x - 0.035 * c * c + landmark_bulge(x, z, 0.8, 5.0);
  }
  double distal(double x, double z) const {
    const double c = x - 0.3;
    return dis_(z) - 0.07 * x - 0.035 * c * c + landmark_bulge(x, z, 0.3, 4.6);
  }

  Cusp cusps_[4]{};
  Ridge ridges_[3]{};
  double depth_[kCount][kCount] = {};
  Profile buc_{{-1.0, 4.65}, {0.0, 4.95}, {1.0, 5.26}, {2.2, 5.4}, {3.2, 5.32},
               {4.5, 5.0},   {6.0, 4.45}, {7.5, 3.65}, {9.0, 2.7}};
  Profile lin_{{-1.0, 4.75}, {0.0, 5.0}, {1.5, 5.4}, {3.0, 5.6}, {4.5, 5.42}, {6.5, 4.65}, {7.8, 3.75}, {9.0, 2.8}};
  Profile mes_{{-1.0, 3.7}, {0.0, 4.0}, {2.0, 4.45}, {3.5, 4.8}, {5.0, 5.0}, {6.2, 4.8}, {7.5, 4.2}, {9.0, 3.4}};
  Profile dis_{{-1.0, 3.7}, {0.0, 4.0}, {2.0, 4.4}, {3.3, 4.8}, {4.6, 5.0}, {5.8, 4.75}, {7.0, 4.2}, {8.5, 3.4}};
};

}  // namespace

ToothSpec make_incisor_11() {
  ToothSpec spec;
  spec.fdi = 11;
  spec.name = "upper right central incisor";
  spec.file_stem = "incisor-11";
  spec.target_vertices = 9000;
  spec.shape = std::make_unique<Incisor11>();
  spec.landmark_probes = {{
      {{0.0, 0.0, 2.0}, {1.0, 0.0, 0.0}},    // A: labial height of contour (cervical third)
      {{0.0, -0.3, 1.7}, {-1.0, 0.0, 0.0}},  // B: cingulum
      {{0.25, 0.0, 8.0}, {0.0, 1.0, 0.0}},   // C: mesial contact (incisal third)
      {{0.2, 0.0, 7.3}, {0.0, -1.0, 0.0}},   // D: distal contact
  }};
  return spec;
}

ToothSpec make_molar_16() {
  ToothSpec spec;
  spec.fdi = 16;
  spec.name = "upper right first molar";
  spec.file_stem = "molar-16";
  spec.target_vertices = 13000;
  spec.shape = std::make_unique<Molar16>();
  spec.landmark_probes = {{
      {{0.0, 1.6, 2.2}, {1.0, 0.0, 0.0}},   // A: buccal height of contour (cervical third)
      {{0.0, 1.6, 3.0}, {-1.0, 0.0, 0.0}},  // B: lingual height of contour (middle third)
      {{0.8, 0.0, 5.0}, {0.0, 1.0, 0.0}},   // C: mesial contact
      {{0.3, 0.0, 4.6}, {0.0, -1.0, 0.0}},  // D: distal contact
  }};
  return spec;
}

}  // namespace crownlink::toothgen
