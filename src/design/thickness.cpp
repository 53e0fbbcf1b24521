// Crown–abutment thickness fields and their per-region summary. See docs/algorithms/thickness.md.
#include <crownlink/core/exceptions.h>
#include <crownlink/design/thickness.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <exception>
#include <limits>
#include <string>
#include <thread>
#include <utility>

namespace crownlink {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Which side of the other surface is the wrong one for the measured mesh.
enum class WrongSide { Inside /* crown vertices must not be inside the abutment */,
                       Outside /* abutment vertices must not be outside the crown */ };

ThicknessField empty_field(size_t n, ThicknessMethod method) {
  ThicknessField f;
  f.value.assign(n, kNaN);
  f.closest.assign(n, Vec3::Constant(kNaN));
  f.closest_vertex.assign(n, -1);
  f.inside.assign(n, 0);
  f.method = method;
  return f;
}

void measure_one(ThicknessField& f, const std::vector<Vec3>& points, int i, const SurfaceDistance& other,
                 WrongSide wrong) {
  const Vec3& p = points[i];
  double distance = 0.0;
  bool outside = true;
  if (f.method == ThicknessMethod::NearestVertex) {
    const Neighbor n = other.nearest_vertex(p);
    distance = n.distance;
    f.closest[i] = other.positions()[n.index];
    f.closest_vertex[i] = n.index;
    outside = other.outside_of_vertex(p, n.index);
  } else {
    const bool shared = static_cast<int>(points.size()) == other.num_vertices();
    const SurfaceHit hit = shared ? other.closest_from_hint(p, i) : other.closest(p);
    distance = hit.distance;
    f.closest[i] = hit.point;
    f.closest_vertex[i] = hit.nearest_vertex;
    outside = hit.outside;
  }
  const bool bad = distance > 0.0 && (wrong == WrongSide::Inside ? !outside : outside);
  f.inside[i] = bad ? 1 : 0;
  f.value[i] = bad ? -distance : distance;
}

/// Runs body(i) for i in [0, n) on up to 8 hardware threads when n is large (each vertex is independent
/// and SurfaceDistance queries are thread safe, so the result does not depend on the thread count).
template <class Body>
void parallel_for(int n, const Body& body) {
  constexpr int kMinPerThread = 2048;
  const int hw = static_cast<int>(std::thread::hardware_concurrency());
  const int threads = std::clamp(std::min(hw, n / kMinPerThread), 1, 8);
  if (threads == 1) {
    for (int i = 0; i < n; ++i) body(i);
    return;
  }
  std::vector<std::thread> pool;
  std::vector<std::exception_ptr> errors(threads);
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      try {
        for (int i = static_cast<int>(static_cast<long>(n) * t / threads);
             i < static_cast<int>(static_cast<long>(n) * (t + 1) / threads); ++i)
          body(i);
      } catch (...) {
        errors[t] = std::current_exception();
      }
    });
  for (std::thread& th : pool) th.join();
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

/// Measures the listed vertices (in parallel when they are many and distinct).
void measure_subset(ThicknessField& f, const std::vector<Vec3>& points, std::span<const int> subset,
                    const SurfaceDistance& other, WrongSide wrong) {
  std::vector<char> seen(points.size(), 0);
  bool distinct = true;
  for (int i : subset) {
    if (seen[i]) distinct = false;
    seen[i] = 1;
  }
  if (distinct) {
    parallel_for(static_cast<int>(subset.size()), [&](int k) { measure_one(f, points, subset[k], other, wrong); });
  } else {
    for (int i : subset) measure_one(f, points, i, other, wrong);
  }
}

void check_points(const std::vector<Vec3>& points, const char* what) {
  for (size_t i = 0; i < points.size(); ++i)
    if (!points[i].allFinite())
      throw InputError(std::string(what) + ": vertex " + std::to_string(i) + " has a non-finite coordinate");
}

void check_subset(std::span<const int> subset, size_t n, const char* what) {
  for (int v : subset)
    if (v < 0 || static_cast<size_t>(v) >= n)
      throw InputError(std::string(what) + ": vertex " + std::to_string(v) + " out of range [0, " +
                       std::to_string(n) + ")");
}

ThicknessField measure(const std::vector<Vec3>& points, const SurfaceDistance& other, ThicknessMethod method,
                       std::span<const int> subset, WrongSide wrong, const char* what) {
  if (other.empty()) throw InputError(std::string(what) + ": the other surface has no triangles");
  check_points(points, what);
  check_subset(subset, points.size(), what);
  ThicknessField f = empty_field(points.size(), method);
  // Each vertex writes only its own entries (a subset with repeats is measured on one thread).
  if (subset.empty()) {
    parallel_for(static_cast<int>(points.size()), [&](int i) { measure_one(f, points, i, other, wrong); });
  } else {
    measure_subset(f, points, subset, other, wrong);
  }
  return f;
}

}  // namespace

const char* to_string(ThicknessMethod method) {
  switch (method) {
    case ThicknessMethod::PointToSurface: return "point-to-surface";
    case ThicknessMethod::NearestVertex: return "nearest-vertex";
  }
  return "unknown";
}

ThicknessField crown_thickness(const TriMesh& crown, const TriMesh& abutment, ThicknessMethod method) {
  const SurfaceDistance other(abutment);
  return crown_thickness(crown.vertices, other, method);
}

ThicknessField abutment_thickness(const TriMesh& abutment, const TriMesh& crown, ThicknessMethod method) {
  const SurfaceDistance other(crown);
  return abutment_thickness(abutment.vertices, other, method);
}

ThicknessField crown_thickness(const std::vector<Vec3>& crown_vertices, const SurfaceDistance& abutment,
                               ThicknessMethod method, std::span<const int> subset) {
  return measure(crown_vertices, abutment, method, subset, WrongSide::Inside, "crown_thickness");
}

ThicknessField abutment_thickness(const std::vector<Vec3>& abutment_vertices, const SurfaceDistance& crown,
                                  ThicknessMethod method, std::span<const int> subset) {
  return measure(abutment_vertices, crown, method, subset, WrongSide::Outside, "abutment_thickness");
}

void update_abutment_thickness(ThicknessField& field, const std::vector<Vec3>& abutment_vertices,
                               const SurfaceDistance& crown, std::span<const int> vertices) {
  const size_t n = abutment_vertices.size();
  if (field.value.size() != n || field.closest.size() != n || field.closest_vertex.size() != n ||
      field.inside.size() != n)
    throw InputError("update_abutment_thickness: the field does not have " + std::to_string(n) + " entries");
  if (crown.empty()) throw InputError("update_abutment_thickness: the crown surface has no triangles");
  check_subset(vertices, n, "update_abutment_thickness");
  for (int i : vertices)
    if (!abutment_vertices[i].allFinite())
      throw InputError("update_abutment_thickness: vertex " + std::to_string(i) + " has a non-finite coordinate");
  measure_subset(field, abutment_vertices, vertices, crown, WrongSide::Outside);
}

// ---- ranges and summary ---------------------------------------------------------------------------------

const ThicknessRange& ThicknessRanges::of(Region region) const {
  return region == Region::Occlusal ? occlusal : axial;
}

void ThicknessRanges::validate() const {
  auto check = [](const ThicknessRange& r, const char* name) {
    if (!std::isfinite(r.lo) || !std::isfinite(r.hi))
      throw InputError(std::string(name) + " thickness range has a non-finite bound");
    if (r.lo < 0.0 || r.hi < 0.0) throw InputError(std::string(name) + " thickness range has a negative bound");
    if (r.lo > r.hi)
      throw InputError(std::string(name) + " thickness range [" + std::to_string(r.lo) + ", " + std::to_string(r.hi) +
                       "] has lo > hi");
  };
  check(axial, "axial");
  check(occlusal, "occlusal");
}

namespace {

/// Accumulates one RegionStats; `violation` of a vertex = how far outside its range it is (0 inside).
struct Accumulator {
  RegionStats stats;
  double sum = 0.0;
  int in_range = 0;
  std::vector<std::pair<double, int>> out;  // (violation, vertex)

  void add(int v, double t, const ThicknessRange& range) {
    if (stats.count == 0) {
      stats.min = stats.max = t;
    } else {
      stats.min = std::min(stats.min, t);
      stats.max = std::max(stats.max, t);
    }
    ++stats.count;
    sum += t;
    if (t < range.lo) {
      ++stats.below;
      out.emplace_back(range.lo - t, v);
    } else if (t > range.hi) {
      ++stats.above;
      out.emplace_back(t - range.hi, v);
    } else {
      ++in_range;
    }
  }

  RegionStats finish(int worst_count) {
    if (stats.count > 0) {
      stats.mean = sum / stats.count;
      stats.in_range_fraction = static_cast<double>(in_range) / stats.count;
    }
    const size_t n = std::min(out.size(), static_cast<size_t>(worst_count));
    std::partial_sort(out.begin(), out.begin() + static_cast<long>(n), out.end(),
                      [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
    stats.worst.clear();
    for (size_t i = 0; i < n; ++i) stats.worst.push_back(out[i].second);
    return std::move(stats);
  }
};

}  // namespace

ThicknessReport summarize(const ThicknessField& field, const RegionLabels& labels, const ThicknessRanges& ranges,
                          int worst_count) {
  ranges.validate();
  if (worst_count < 0) throw InputError("summarize: worst_count must be >= 0");
  const size_t n = field.value.size();
  if (labels.region.size() != n)
    throw InputError("summarize: " + std::to_string(labels.region.size()) + " region labels for " + std::to_string(n) +
                     " thickness values");
  if (!labels.in_margin_band.empty() && labels.in_margin_band.size() != n)
    throw InputError("summarize: " + std::to_string(labels.in_margin_band.size()) + " margin-band flags for " +
                     std::to_string(n) + " thickness values");

  Accumulator axial, occlusal, margin;
  for (size_t i = 0; i < n; ++i) {
    const double t = field.value[i];
    if (std::isnan(t)) continue;  // not measured
    const Region region = labels.region[i];
    const ThicknessRange& range = ranges.of(region);
    const int v = static_cast<int>(i);
    if (!labels.in_margin_band.empty() && labels.in_margin_band[i])
      margin.add(v, t, range);
    else if (region == Region::Occlusal)
      occlusal.add(v, t, range);
    else
      axial.add(v, t, range);
  }

  ThicknessReport report;
  report.axial = axial.finish(worst_count);
  report.occlusal = occlusal.finish(worst_count);
  report.margin = margin.finish(worst_count);
  report.margin_excluded = report.margin.count;
  report.all_in_range = report.axial.below + report.axial.above + report.occlusal.below + report.occlusal.above == 0;
  report.method = field.method;
  return report;
}

json::Value stats_to_json(const RegionStats& s) {
  json::Value o = json::Value::object();
  o["count"] = s.count;
  o["min"] = s.min;
  o["max"] = s.max;
  o["mean"] = s.mean;
  o["in_range_fraction"] = s.in_range_fraction;
  o["below"] = s.below;
  o["above"] = s.above;
  json::Value worst = json::Value::array();
  for (int v : s.worst) worst.push_back(v);
  o["worst_vertices"] = std::move(worst);
  return o;
}

}  // namespace crownlink
