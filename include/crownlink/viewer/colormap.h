#pragma once
/// @file colormap.h
/// Colours for scalar fields against a target range, e.g. crown thickness against its region's clinical
/// range: below the range red (darker the further below), inside the range greens (light at the low
/// end, deep at the high end), above the range blue (darker the further above). NaN is grey.
#include <glm/glm.hpp>

namespace crownlink::viewer {

/// Colour of `value` against the range [lo, hi]. Outside the range the colour saturates at one range
/// width (hi − lo) beyond the bound.
glm::vec3 range_color(float value, float lo, float hi);

/// Colour of an undercut `depth_mm` > 0 (how far the surface above overhangs it): orange just under the
/// height of contour to magenta at `full_mm` and deeper. Distinct from range_color's families.
glm::vec3 undercut_color(float depth_mm, float full_mm = 0.5f);
inline constexpr glm::vec3 kShallowUndercutColor{1.00f, 0.62f, 0.05f};
inline constexpr glm::vec3 kDeepUndercutColor{0.80f, 0.05f, 0.80f};

/// The three families of range_color, for legends.
inline constexpr glm::vec3 kTooThinColor{0.85f, 0.10f, 0.10f};
inline constexpr glm::vec3 kTooThickColor{0.12f, 0.30f, 0.90f};
inline constexpr glm::vec3 kInRangeColor{0.20f, 0.70f, 0.30f};
inline constexpr glm::vec3 kNoValueColor{0.55f, 0.55f, 0.55f};

}  // namespace crownlink::viewer
