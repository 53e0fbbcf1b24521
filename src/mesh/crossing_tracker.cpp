// Self-intersections of a moving mesh, searched again only where it moved. See crossing_tracker.h.
#include <crownlink/core/exceptions.h>
#include <crownlink/mesh/crossing_tracker.h>

#include <algorithm>
#include <iterator>
#include <string>

namespace crownlink {
namespace {

using Pairs = std::vector<std::pair<int, int>>;

/// The pairs of `old` with no moved face, merged with `fresh` (all of whose pairs have one), sorted.
Pairs merge(const Pairs& old, const Pairs& fresh, const std::vector<char>& moved_face) {
  Pairs kept;
  kept.reserve(old.size());
  for (const auto& p : old)
    if (!moved_face[static_cast<size_t>(p.first)] && !moved_face[static_cast<size_t>(p.second)]) kept.push_back(p);
  Pairs out;
  out.reserve(kept.size() + fresh.size());
  std::merge(kept.begin(), kept.end(), fresh.begin(), fresh.end(), std::back_inserter(out));
  return out;
}

}  // namespace

CrossingTracker::CrossingTracker(std::vector<Triangle> faces, int num_vertices, const CrossingTrackerOptions& options)
    : options_(options) {
  for (size_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k)
      if (faces[f][k] < 0 || faces[f][k] >= num_vertices)
        throw InputError("crossing tracker: face " + std::to_string(f) + " indexes a missing vertex");
  mesh_.faces = std::move(faces);
  mesh_.vertices.assign(static_cast<size_t>(std::max(num_vertices, 0)), Vec3::Zero());
  moved_vertex_.assign(mesh_.vertices.size(), 0);
  moved_face_.assign(mesh_.faces.size(), 0);
}

const SelfIntersections& CrossingTracker::update(std::span<const Vec3> vertices) {
  if (vertices.size() != mesh_.vertices.size())
    throw InputError("crossing tracker: " + std::to_string(vertices.size()) + " vertices for a mesh of " +
                     std::to_string(mesh_.vertices.size()));
  int moved = 0;
  for (size_t i = 0; i < vertices.size(); ++i) {
    // Exact comparison: a pair's answer depends on nothing but its six corners.
    moved_vertex_[i] = !valid_ || vertices[i] != mesh_.vertices[i];
    moved += moved_vertex_[i];
  }
  if (valid_ && moved == 0) {
    ++reused_;
    return last_;
  }
  std::copy(vertices.begin(), vertices.end(), mesh_.vertices.begin());
  int moved_faces = 0;
  for (size_t f = 0; f < mesh_.faces.size(); ++f) {
    const Triangle& t = mesh_.faces[f];
    moved_face_[f] = moved_vertex_[t[0]] || moved_vertex_[t[1]] || moved_vertex_[t[2]];
    moved_faces += moved_face_[f];
  }
  // A truncated answer cannot be merged (its missing pairs are unknown): search everything then.
  const bool full =
      !valid_ || last_.truncated || moved_faces > options_.full_search_share * static_cast<double>(mesh_.faces.size());
  valid_ = false;  // until the new answer is complete (a throw leaves the tracker to search in full)
  if (full) {
    last_ = find_self_intersections(mesh_, options_.search, &scratch_);
    ++full_;
  } else {
    SelfIntersections fresh = find_self_intersections_moved(mesh_, moved_face_, options_.search, scratch_);
    SelfIntersections next;
    next.pairs = merge(last_.pairs, fresh.pairs, moved_face_);
    next.folded_pairs = merge(last_.folded_pairs, fresh.folded_pairs, moved_face_);
    next.folded_edges = static_cast<int>(next.folded_pairs.size());
    if (fresh.truncated || static_cast<int>(next.pairs.size()) > options_.search.max_pairs) {
      // Which pairs a truncated answer lists depends on the search order: answer as a full search does.
      last_ = find_self_intersections(mesh_, options_.search, &scratch_);
      ++full_;
      valid_ = true;
      return last_;
    }
    for (const auto* list : {&next.pairs, &next.folded_pairs})
      for (const auto& [f, g] : *list) {
        next.faces.push_back(f);
        next.faces.push_back(g);
      }
    std::sort(next.faces.begin(), next.faces.end());
    next.faces.erase(std::unique(next.faces.begin(), next.faces.end()), next.faces.end());
    last_ = std::move(next);
    ++partial_;
  }
  valid_ = true;
  return last_;
}

}  // namespace crownlink
