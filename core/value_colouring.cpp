#include "core/value_colouring.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace isopoint {

namespace {

bool inside(const Grid& g, const glm::dvec3& p) {
  const glm::dvec3 idx = g.toIndex(p);
  for (int a = 0; a < 3; ++a)
    if (!(idx[a] >= -0.5 && idx[a] <= double(g.dims[a]) - 0.5)) return false;
  return true;
}

}  // namespace

std::int64_t labelAt(const Grid& labels, const glm::dvec3& p) {
  if (!inside(labels, p)) return 0;
  const glm::dvec3 idx = labels.toIndex(p);
  const glm::ivec3 lo(glm::floor(idx));
  // The majority over the block of side `side` whose corner voxel is `first`.
  auto majority = [&labels](const glm::ivec3& first, int side) -> std::int64_t {
    std::array<std::int64_t, 64> found{};
    std::array<int, 64> votes{};
    int kinds = 0;
    for (int c = 0; c < side * side * side; ++c) {
      const float v = labels.atClamped(first.x + c % side, first.y + c / side % side, first.z + c / (side * side));
      if (!std::isfinite(v) || std::abs(v) > 9.0e15f) continue;
      const std::int64_t label = std::llround(double(v));
      if (label == 0) continue;
      int k = 0;
      while (k < kinds && found[std::size_t(k)] != label) ++k;
      if (k == kinds) found[std::size_t(kinds++)] = label;
      ++votes[std::size_t(k)];
    }
    int best = -1;
    for (int k = 0; k < kinds; ++k)
      if (best < 0 || votes[std::size_t(k)] > votes[std::size_t(best)]) best = k;
    return best < 0 ? 0 : found[std::size_t(best)];
  };
  const std::int64_t near = majority(lo, 2);
  return near != 0 ? near : majority(lo - 1, 4);
}

std::vector<double> hitValues(const HitImage& hits, const Camera& camera, const ValueColouring& c) {
  std::vector<double> out(hits.position.size(), std::nan(""));
  if (!c.volume) return out;
  for (std::size_t i = 0; i < hits.position.size(); ++i) {
    if (hits.position[i].w < 0.5f) continue;
    const glm::dvec3 p(hits.position[i]);
    const glm::dvec3 dir = camera.ortho() ? camera.forward() : glm::normalize(p - camera.eye());
    glm::dvec3 q = p + c.depth * dir;
    if (c.hitsToWorld) q = c.hitsToWorld->point(q);
    if (c.volumeToWorld) q = c.volumeToWorld->toScene(q);
    if (c.mode == ValueColouring::Mode::Labels) out[i] = double(labelAt(*c.volume, q));
    else if (inside(*c.volume, q)) out[i] = c.volume->trilinear(q);
  }
  return out;
}

glm::dvec2 robustRange(const std::vector<double>& values) {
  std::vector<double> v;
  for (double x : values)
    if (std::isfinite(x)) v.push_back(x);
  if (v.empty()) return {0.0, 1.0};
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) { return v[std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5))]; };
  glm::dvec2 r(at(0.02), at(0.98));
  if (!(r.y > r.x)) r = {v.front(), v.back() > v.front() ? v.back() : v.front() + 1.0};
  return r;
}

std::vector<glm::vec3> valueBaseColours(const HitImage& hits, const Camera& camera, const ValueColouring& c,
                                        const glm::vec3& fallback) {
  const std::vector<double> values = hitValues(hits, camera, c);
  std::vector<glm::vec3> out(values.size(), fallback);
  const LabelPalette defaults;
  const LabelPalette& palette = c.palette ? *c.palette : defaults;
  const double span = c.range.y - c.range.x;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (std::isnan(values[i])) continue;
    if (c.mode == ValueColouring::Mode::Labels) {
      if (values[i] != 0) out[i] = palette.colour(std::int64_t(values[i]));
    } else {
      out[i] = colourMapAt(c.map, span > 0 ? (values[i] - c.range.x) / span : 0.5);
    }
  }
  return out;
}

}  // namespace isopoint
