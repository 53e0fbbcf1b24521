// PointIndex: a pimpl around nanoflann's KDTreeSingleIndexAdaptor. This is the only file of CrownLink
// that includes <nanoflann.hpp>.
#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/spatial_index.h>

#include <nanoflann.hpp>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>

namespace crownlink {
namespace {

/// nanoflann's dataset interface over the owned point array.
struct PointCloudAdaptor {
  const std::vector<Vec3>* points = nullptr;
  [[nodiscard]] size_t kdtree_get_point_count() const { return points->size(); }
  [[nodiscard]] double kdtree_get_pt(size_t i, size_t dim) const { return (*points)[i][static_cast<int>(dim)]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox& /*bb*/) const {
    return false;
  }
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloudAdaptor>,
                                                   PointCloudAdaptor, 3, std::uint32_t>;

/// Radius result set over the closed ball: nanoflann's own set keeps dist < r^2 only.
class ClosedBallResultSet {
 public:
  using DistanceType = double;
  using IndexType = std::uint32_t;

  ClosedBallResultSet(double r2, std::vector<Neighbor>& out)
      : r2_(r2), bound_(std::nextafter(r2, std::numeric_limits<double>::infinity())), out_(out) {}
  void init() { out_.clear(); }
  void clear() { out_.clear(); }
  [[nodiscard]] size_t size() const { return out_.size(); }
  [[nodiscard]] bool full() const { return true; }
  bool addPoint(double dist2, std::uint32_t index) {
    if (dist2 <= r2_) out_.push_back({static_cast<int>(index), std::sqrt(dist2)});
    return true;
  }
  /// Slightly above r^2 so leaves test points at exactly r (nanoflann compares with <).
  [[nodiscard]] double worstDist() const { return bound_; }

 private:
  double r2_, bound_;
  std::vector<Neighbor>& out_;
};

void check_finite(const std::vector<Vec3>& points) {
  for (size_t i = 0; i < points.size(); ++i)
    if (!points[i].allFinite())
      throw InputError("PointIndex: point " + std::to_string(i) + " has a non-finite coordinate");
}

}  // namespace

struct PointIndex::Impl {
  std::vector<Vec3> points;
  PointCloudAdaptor adaptor;
  std::unique_ptr<KdTree> tree;

  Impl(std::vector<Vec3> pts, int leaf_size) : points(std::move(pts)) {
    adaptor.points = &points;
    if (!points.empty())
      tree = std::make_unique<KdTree>(3, adaptor,
                                      nanoflann::KDTreeSingleIndexAdaptorParams(static_cast<size_t>(leaf_size)));
  }
};

PointIndex::PointIndex() : impl_(std::make_unique<Impl>(std::vector<Vec3>{}, 10)) {}

PointIndex::PointIndex(std::vector<Vec3> points, const PointIndexOptions& options) : options_(options) {
  if (options_.leaf_size < 1) throw InputError("PointIndex: leaf_size must be at least 1");
  check_finite(points);
  if (points.size() > static_cast<size_t>(std::numeric_limits<int>::max()))
    throw InputError("PointIndex: too many points");
  impl_ = std::make_unique<Impl>(std::move(points), options_.leaf_size);
}

PointIndex::~PointIndex() = default;

PointIndex::PointIndex(const PointIndex& other)
    : impl_(std::make_unique<Impl>(other.points(), other.options_.leaf_size)), options_(other.options_) {}

PointIndex& PointIndex::operator=(const PointIndex& other) {
  if (this != &other) {
    options_ = other.options_;
    impl_ = std::make_unique<Impl>(other.points(), options_.leaf_size);
  }
  return *this;
}

// The Impl lives on the heap, so moving the unique_ptr keeps the adaptor's pointer to `points` valid.
PointIndex::PointIndex(PointIndex&& other) noexcept = default;
PointIndex& PointIndex::operator=(PointIndex&& other) noexcept = default;

void PointIndex::rebuild(std::vector<Vec3> points) {
  try {
    check_finite(points);
  } catch (...) {
    impl_ = std::make_unique<Impl>(std::vector<Vec3>{}, options_.leaf_size);
    throw;
  }
  impl_ = std::make_unique<Impl>(std::move(points), options_.leaf_size);
}

const std::vector<Vec3>& PointIndex::points() const {
  static const std::vector<Vec3> none;
  return impl_ ? impl_->points : none;  // a moved-from index behaves as empty
}

int PointIndex::size() const {
  return static_cast<int>(points().size());
}

Neighbor PointIndex::nearest(const Vec3& p) const {
  if (!impl_ || !impl_->tree) return {};
  std::uint32_t index = 0;
  double dist2 = 0.0;
  nanoflann::KNNResultSet<double, std::uint32_t> result(1);
  result.init(&index, &dist2);
  impl_->tree->findNeighbors(result, p.data(), nanoflann::SearchParams());
  assert(result.size() == 1);
  return {static_cast<int>(index), std::sqrt(dist2)};
}

std::vector<Neighbor> PointIndex::k_nearest(const Vec3& p, int k) const {
  std::vector<Neighbor> out;
  if (k <= 0 || !impl_ || !impl_->tree) return out;
  const size_t n = std::min(static_cast<size_t>(k), impl_->points.size());
  std::vector<std::uint32_t> indices(n);
  std::vector<double> dist2(n);
  nanoflann::KNNResultSet<double, std::uint32_t> result(n);
  result.init(indices.data(), dist2.data());
  impl_->tree->findNeighbors(result, p.data(), nanoflann::SearchParams());
  out.reserve(result.size());
  for (size_t i = 0; i < result.size(); ++i) out.push_back({static_cast<int>(indices[i]), std::sqrt(dist2[i])});
  return out;  // KNNResultSet keeps its entries sorted by distance
}

void PointIndex::radius_neighbors(const Vec3& p, double r, std::vector<Neighbor>& out, bool sorted) const {
  out.clear();
  if (!(r >= 0.0) || !impl_ || !impl_->tree) return;
  ClosedBallResultSet result(r * r, out);
  impl_->tree->findNeighbors(result, p.data(), nanoflann::SearchParams(32, 0.0F, false));
  if (sorted)
    std::sort(out.begin(), out.end(), [](const Neighbor& a, const Neighbor& b) {
      return a.distance < b.distance || (a.distance == b.distance && a.index < b.index);
    });
}

std::vector<int> PointIndex::radius_search(const Vec3& p, double r) const {
  std::vector<Neighbor> found;
  radius_neighbors(p, r, found, true);
  std::vector<int> out;
  out.reserve(found.size());
  for (const Neighbor& n : found) out.push_back(n.index);
  return out;
}

}  // namespace crownlink
