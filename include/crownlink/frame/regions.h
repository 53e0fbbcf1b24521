#pragma once
/// @file regions.h
/// Per-vertex region labels (paper Sec. 2, Fig. 1): the thickness range depends on the region.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace crownlink {

/// Occlusal vertices need 1.5–2.0 mm of ceramic, axial ones 1.0–1.5 mm.
enum class Region : std::uint8_t { Axial = 0, Occlusal = 1 };

/// Region of every vertex plus the margin band (vertices near the cervical margin, whose thickness is
/// reported apart because the crown ends in a shoulder there) and the optional transition band (vertices
/// at the occlusal/axial boundary judged apart; classification.h).
struct RegionLabels {
  std::vector<Region> region;            ///< #V
  std::vector<char> in_margin_band;      ///< #V, 1 when within margin_band mm of the margin loop
  std::vector<char> in_transition_band;  ///< #V or empty (= none), 1 when judged apart at the boundary

  /// True when vertex v's thickness is reported apart (margin or transition band), not judged by its region.
  [[nodiscard]] bool judged_apart(size_t v) const {
    return (v < in_margin_band.size() && in_margin_band[v]) || (v < in_transition_band.size() && in_transition_band[v]);
  }
};

}  // namespace crownlink
