#include "core/slim_lod.h"

#include <algorithm>
#include <cmath>

namespace isopoint {

void sampleSlimLeaf(const Surfel& s, PointCloud& out) {
  const double rho = 0.5 * kSlimAlpha * s.radius;
  for (std::uint32_t k = 0; k < kSlimLeafSamples; ++k) {
    const double a = 2.0 * 3.14159265358979323846 * double(k) / double(kSlimLeafSamples - 1);
    const double du = k == 0 ? 0.0 : rho * std::cos(a), dv = k == 0 ? 0.0 : rho * std::sin(a);
    const glm::dvec2 g = slimPolyGradient(s.coefficients, du, dv);
    out.positions.emplace_back(s.centre + du * s.u + dv * s.v + slimPoly(s.coefficients, du, dv) * s.n);
    out.normals.emplace_back(glm::normalize(s.n - g.x * s.u - g.y * s.v));
  }
}

std::vector<double> slimCoverDeviations(const SlimModel& model) {
  const std::size_t n = model.surfels.size();
  std::vector<double> deviation(n, 0.0);
  // Each leaf's samples, measured against every cover above it (its ancestors through parent links).
  PointCloud samples;
  for (std::size_t i = 0; i < n; ++i) {
    const Surfel& leaf = model.surfels[i];
    if (!leaf.leaf) continue;
    samples.positions.clear(), samples.normals.clear();
    sampleSlimLeaf(leaf, samples);
    for (std::int32_t a = leaf.parent, guard = 0; a >= 0 && std::size_t(a) < n && guard < 64; a = model.surfels[std::size_t(a)].parent, ++guard) {
      const Surfel& c = model.surfels[std::size_t(a)];
      if (!c.cover) continue;
      for (const glm::vec3& p : samples.positions) {
        const glm::dvec3 d = glm::dvec3(p) - c.centre;
        const double w = glm::dot(d, c.n) - slimPoly(c.coefficients, glm::dot(d, c.u), glm::dot(d, c.v));
        deviation[std::size_t(a)] = std::max(deviation[std::size_t(a)], std::abs(w));
      }
    }
  }
  return deviation;
}

bool slimCoverStands(const Camera& camera, const glm::dvec3& centre, double deviation, double pixels) {
  return pixels > 0.0 && deviation <= pixels * pixelScale(camera, centre);
}

std::vector<int> slimLodCut(const SlimModel& model, const std::vector<double>& deviations, const Camera& camera, double pixels) {
  std::vector<int> cut;
  if (model.root < 0) {
    for (std::size_t i = 0; i < model.surfels.size(); ++i)
      if (model.surfels[i].leaf) cut.push_back(int(i));
    return cut;
  }
  std::vector<int> stack = {model.root};
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    const Surfel& s = model.surfels[std::size_t(i)];
    if (s.leaf || (s.cover && slimCoverStands(camera, s.centre, deviations[std::size_t(i)], pixels))) {
      cut.push_back(i);
      continue;
    }
    for (int c = s.firstChild + s.childCount; c-- > s.firstChild;) stack.push_back(c);
  }
  return cut;
}

}  // namespace isopoint
