#include <crownlink/viewer/colormap.h>

#include <algorithm>
#include <cmath>

namespace crownlink::viewer {

glm::vec3 range_color(float value, float lo, float hi) {
  if (!std::isfinite(value)) return kNoValueColor;
  if (hi < lo) std::swap(lo, hi);
  const float w = std::max(hi - lo, 1e-6f);
  if (value < lo) {
    const float s = std::clamp((lo - value) / w, 0.0f, 1.0f);  // 0 at the bound, 1 a range width below
    return glm::mix(glm::vec3(0.98f, 0.45f, 0.35f), glm::vec3(0.70f, 0.02f, 0.05f), s);
  }
  if (value > hi) {
    const float s = std::clamp((value - hi) / w, 0.0f, 1.0f);
    return glm::mix(glm::vec3(0.35f, 0.55f, 1.0f), glm::vec3(0.05f, 0.12f, 0.65f), s);
  }
  const float s = (value - lo) / w;
  return glm::mix(glm::vec3(0.60f, 0.88f, 0.45f), glm::vec3(0.05f, 0.50f, 0.20f), s);
}

glm::vec3 undercut_color(float depth_mm, float full_mm) {
  const float s = std::clamp(depth_mm / std::max(full_mm, 1e-6f), 0.0f, 1.0f);
  return glm::mix(kShallowUndercutColor, kDeepUndercutColor, s);
}

}  // namespace crownlink::viewer
