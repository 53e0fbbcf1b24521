// Crown–abutment thickness fields and their per-region summary. See docs/algorithms/thickness.md.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/parallel.h>
#include <crownlink/design/thickness.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <utility>

namespace crownlink {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Which side of the other surface is the wrong one for the measured mesh.
enum class WrongSide {
  Inside /* crown vertices must not be inside the abutment */,
  Outside /* abutment vertices must not be outside the crown */
};

ThicknessField empty_field(size_t n, ThicknessMethod method) {
  ThicknessField f;
  f.value.assign(n, kNaN);
  f.closest.assign(n, Vec3::Constant(kNaN));
  f.inside.assign(n, 0);
  f.method = method;
  return f;
}

/// Writes one vertex's entries from its distance, closest point and side.
void store(ThicknessField& f, int i, double distance, const Vec3& point, bool outside, WrongSide wrong) {
  const bool bad = distance > 0.0 && (wrong == WrongSide::Inside ? !outside : outside);
  f.closest[i] = point;
  f.inside[i] = bad ? 1 : 0;
  f.value[i] = bad ? -distance : distance;
}

/// NearestVertex: the kd-tree's nearest vertex and its pseudonormal.
void measure_nearest(ThicknessField& f, const std::vector<Vec3>& points, int i, const SurfaceDistance& other,
                     WrongSide wrong) {
  const Vec3& p = points[i];
  const Neighbor n = other.vertex_index().nearest(p);
  const Vec3& x = other.positions()[n.index];
  store(f, i, n.distance, x, (p - x).dot(other.vertex_normals()[n.index]) >= 0.0, wrong);
}

/// Measures the listed vertices (all when `subset` is empty): PointToSurface as one batch query (in
/// parallel, crown vertex i starting at vertex i of the other surface when the vertex counts match),
/// NearestVertex vertex by vertex. A subset may repeat vertices.
void measure_subset(ThicknessField& f, const std::vector<Vec3>& points, std::span<const int> subset,
                    const SurfaceDistance& other, WrongSide wrong) {
  const bool all = subset.empty();
  const int n = all ? static_cast<int>(points.size()) : static_cast<int>(subset.size());
  auto index = [&](int k) { return all ? k : subset[k]; };
  if (f.method == ThicknessMethod::NearestVertex) {
    (void)other.vertex_index();  // build the lazy caches once, before the threads
    (void)other.vertex_normals();
    if (all) {
      parallel_for(n, [&](int k) { measure_nearest(f, points, k, other, wrong); });
    } else {
      for (int k = 0; k < n; ++k) measure_nearest(f, points, index(k), other, wrong);
    }
    return;
  }
  const bool shared = static_cast<int>(points.size()) == other.num_vertices();
  std::vector<Vec3> batch;
  std::vector<int> hints;
  if (!all) batch.reserve(static_cast<size_t>(n));
  if (shared) hints.reserve(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    if (!all) batch.push_back(points[index(k)]);
    if (shared) hints.push_back(index(k));
  }
  std::vector<SurfaceHit> hits;
  ClosestQuery q;
  q.hint_vertices = hints;
  q.nearest_vertex = false;  // not part of a thickness field
  other.closest_all(all ? std::span<const Vec3>(points) : std::span<const Vec3>(batch), hits, q);
  for (int k = 0; k < n; ++k) {
    const SurfaceHit& h = hits[static_cast<size_t>(k)];
    store(f, index(k), h.distance, h.point, h.outside, wrong);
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
      throw InputError(std::string(what) + ": vertex " + std::to_string(v) + " out of range [0, " + std::to_string(n) +
                       ")");
}

ThicknessField measure(const std::vector<Vec3>& points, const SurfaceDistance& other, ThicknessMethod method,
                       std::span<const int> subset, WrongSide wrong, const char* what) {
  if (other.empty()) throw InputError(std::string(what) + ": the other surface has no triangles");
  check_points(points, what);
  check_subset(subset, points.size(), what);
  ThicknessField f = empty_field(points.size(), method);
  measure_subset(f, points, subset, other, wrong);
  return f;
}

}  // namespace

const char* to_string(ThicknessMethod method) {
  switch (method) {
    case ThicknessMethod::PointToSurface:
      return "point-to-surface";
    case ThicknessMethod::NearestVertex:
      return "nearest-vertex";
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
  if (field.value.size() != n || field.closest.size() != n || field.inside.size() != n)
    throw InputError("update_abutment_thickness: the field does not have " + std::to_string(n) + " entries");
  if (crown.empty()) throw InputError("update_abutment_thickness: the crown surface has no triangles");
  check_subset(vertices, n, "update_abutment_thickness");
  for (int i : vertices)
    if (!abutment_vertices[i].allFinite())
      throw InputError("update_abutment_thickness: vertex " + std::to_string(i) + " has a non-finite coordinate");
  measure_subset(field, abutment_vertices, vertices, crown, WrongSide::Outside);
}

// ---- CrownThicknessMeter --------------------------------------------------------------------------------

CrownThicknessMeter::CrownThicknessMeter(std::span<const Vec3> abutment_vertices, std::vector<Triangle> faces,
                                         const MeshTopology& topology, const CrownThicknessMeterOptions& options)
    : surface_(std::vector<Vec3>(abutment_vertices.begin(), abutment_vertices.end()), std::move(faces), topology),
      options_(options) {
  identity_.resize(abutment_vertices.size());
  for (size_t i = 0; i < identity_.size(); ++i) identity_[i] = static_cast<int>(i);
}

namespace {

void check_crown_size(std::span<const Vec3> crown_vertices, size_t n) {
  if (crown_vertices.size() != n)
    throw InputError("CrownThicknessMeter: " + std::to_string(crown_vertices.size()) + " crown vertices for " +
                     std::to_string(n) + " abutment vertices");
}

}  // namespace

const ThicknessField& CrownThicknessMeter::measure(std::span<const Vec3> crown_vertices,
                                                   std::span<const Vec3> abutment_vertices) {
  check_crown_size(crown_vertices, identity_.size());  // before the refit: a bad call changes nothing
  surface_.refit(abutment_vertices);  // throws InputError on a size mismatch or a non-finite coordinate
  return measure(crown_vertices);
}

const ThicknessField& CrownThicknessMeter::measure(std::span<const Vec3> crown_vertices) {
  const size_t n = identity_.size();
  check_crown_size(crown_vertices, n);
  ClosestQuery q;
  q.hint_vertices = identity_;
  const bool warm = options_.warm_start && previous_faces_.size() == n;
  if (warm) q.hint_faces = previous_faces_;
  q.nearest_vertex = options_.nearest_vertex;
  q.max_threads = options_.max_threads;
  if (has_seeds_) {
    measure_from_seeds(crown_vertices, q);
  } else {
    surface_.closest_all(crown_vertices, hits_, q);
  }

  if (field_.value.size() != n) field_ = empty_field(n, ThicknessMethod::PointToSurface);
  previous_faces_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const SurfaceHit& h = hits_[i];
    store(field_, static_cast<int>(i), h.distance, h.point, h.outside, WrongSide::Inside);
    previous_faces_[i] = h.face;
  }
  return field_;
}

void CrownThicknessMeter::seed(std::span<const int> vertices, std::span<const SurfaceHit> hits,
                               std::span<const Vec3> crown_vertices, const SurfaceDistance* surface,
                               std::uint64_t generation) {
  const size_t n = identity_.size();
  check_crown_size(crown_vertices, n);
  if (vertices.size() != hits.size())
    throw InputError("CrownThicknessMeter::seed: " + std::to_string(hits.size()) + " hits for " +
                     std::to_string(vertices.size()) + " vertices");
  if (surface != &surface_) return;  // answers of another surface say nothing about this one
  if (generation > surface_.generation())
    throw InputError("CrownThicknessMeter::seed: generation " + std::to_string(generation) +
                     " is later than the surface's " + std::to_string(surface_.generation()));
  const int nf = static_cast<int>(surface_.faces().size());
  for (size_t k = 0; k < vertices.size(); ++k) {
    if (vertices[k] < 0 || static_cast<size_t>(vertices[k]) >= n)
      throw InputError("CrownThicknessMeter::seed: crown vertex " + std::to_string(vertices[k]) + " out of range");
    if (hits[k].face < 0 || hits[k].face >= nf)
      throw InputError("CrownThicknessMeter::seed: the hit of crown vertex " + std::to_string(vertices[k]) +
                       " has face " + std::to_string(hits[k].face) + " out of range");
  }
  seeded_.assign(n, 0);
  seed_points_.resize(n);
  hits_.resize(n);
  for (size_t k = 0; k < vertices.size(); ++k) {
    const size_t v = static_cast<size_t>(vertices[k]);
    seeded_[v] = 1;
    seed_points_[v] = crown_vertices[v];
    hits_[v] = hits[k];
  }
  seed_generation_ = generation;
  has_seeds_ = true;
}

void CrownThicknessMeter::measure_from_seeds(std::span<const Vec3> crown_vertices, const ClosestQuery& query) {
  // Group 0: seeded crown vertices that have not moved (from their seeds, since the seeds' generation);
  // group 1: the others (in full, with their hints). Each group is one batch on compact arrays.
  has_seeds_ = false;
  const size_t n = identity_.size();
  for (std::vector<int>& g : group_) g.clear();
  for (size_t i = 0; i < n; ++i) {
    // Bitwise on purpose: the same bits give the same answers (a value compare would call -0 and 0 equal).
    bool reuse = seeded_[i] != 0;
    // NOLINTNEXTLINE(bugprone-suspicious-memory-comparison)
    if (reuse) reuse = std::memcmp(seed_points_[i].data(), crown_vertices[i].data(), sizeof(double) * 3) == 0;
    group_[reuse ? 0 : 1].push_back(static_cast<int>(i));
  }
  hits_.resize(n);
  for (int g = 0; g < 2; ++g) {
    const std::vector<int>& members = group_[g];
    if (members.empty()) continue;
    group_points_.resize(members.size());
    group_hits_.resize(members.size());
    group_hints_.resize(members.size());
    group_faces_.resize(members.size());
    for (size_t k = 0; k < members.size(); ++k) {
      const size_t i = static_cast<size_t>(members[k]);
      group_points_[k] = crown_vertices[i];
      group_hits_[k] = hits_[i];
      group_hints_[k] = query.hint_vertices.empty() ? -1 : query.hint_vertices[i];
      group_faces_[k] = query.hint_faces.empty() ? -1 : query.hint_faces[i];
    }
    ClosestQuery q = query;
    q.hint_vertices = group_hints_;
    q.hint_faces = query.hint_faces.empty() ? std::span<const int>{} : std::span<const int>(group_faces_);
    if (g == 0)
      surface_.closest_all_since(group_points_, group_hits_, seed_generation_, q);
    else
      surface_.closest_all(group_points_, group_hits_, q);
    for (size_t k = 0; k < members.size(); ++k) hits_[static_cast<size_t>(members[k])] = group_hits_[k];
  }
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
    std::partial_sort(out.begin(), out.begin() + static_cast<long>(n), out.end(), [](const auto& a, const auto& b) {
      return a.first > b.first || (a.first == b.first && a.second < b.second);
    });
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

  if (!labels.in_transition_band.empty() && labels.in_transition_band.size() != n)
    throw InputError("summarize: " + std::to_string(labels.in_transition_band.size()) + " transition-band flags for " +
                     std::to_string(n) + " thickness values");

  Accumulator axial, occlusal, margin, transition;
  for (size_t i = 0; i < n; ++i) {
    const double t = field.value[i];
    if (std::isnan(t)) continue;  // not measured
    const Region region = labels.region[i];
    const ThicknessRange& range = ranges.of(region);
    const int v = static_cast<int>(i);
    if (!labels.in_margin_band.empty() && labels.in_margin_band[i])
      margin.add(v, t, range);
    else if (!labels.in_transition_band.empty() && labels.in_transition_band[i])
      transition.add(v, t, range);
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
  report.transition = transition.finish(worst_count);
  // The transition band is exempt from the maximum only: no vertex outside the margin band may be thin.
  report.all_in_range = report.axial.below + report.axial.above + report.occlusal.below + report.occlusal.above +
                            report.transition.below ==
                        0;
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
