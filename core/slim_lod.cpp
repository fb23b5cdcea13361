#include "core/slim_lod.h"

#include <algorithm>
#include <cmath>
#include <limits>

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
  // The leaves below each cover (every leaf listed under each of its cover ancestors).
  std::vector<std::vector<int>> below(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!model.surfels[i].leaf) continue;
    for (std::int32_t a = model.surfels[i].parent, guard = 0; a >= 0 && std::size_t(a) < n && guard < 64;
         a = model.surfels[std::size_t(a)].parent, ++guard)
      if (model.surfels[std::size_t(a)].cover) below[std::size_t(a)].push_back(int(i));
  }
  auto implicit = [](const Surfel& s, const glm::dvec3& x) {
    const glm::dvec3 d = x - s.centre;
    return glm::dot(d, s.n) - slimPoly(s.coefficients, glm::dot(d, s.u), glm::dot(d, s.v));
  };
  PointCloud samples;
  for (std::size_t c = 0; c < n; ++c) {
    const Surfel& cover = model.surfels[c];
    if (!cover.cover || below[c].empty()) continue;
    double worst = 0.0;
    // One way: the leaves' own samples off the cover's surface.
    for (int leaf : below[c]) {
      samples.positions.clear(), samples.normals.clear();
      sampleSlimLeaf(model.surfels[std::size_t(leaf)], samples);
      for (const glm::vec3& p : samples.positions) worst = std::max(worst, std::abs(implicit(cover, glm::dvec3(p))));
    }
    // The other: points of the cover's surface over its alpha-ball, off the leaves' surfaces (a
    // leaf whose alpha-ball holds the point), or past every leaf's alpha-ball by as much (where
    // the cover reaches beyond the surface it stands for, as at a silhouette).
    const double reach = model.alpha * cover.radius;
    for (int ring = 0; ring <= 3; ++ring)
      for (int k = 0, count = ring == 0 ? 1 : 6 * ring; k < count; ++k) {
        const double rho = reach * ring / 3.0, a = 2.0 * 3.14159265358979323846 * k / count;
        const double du = rho * std::cos(a), dv = rho * std::sin(a);
        const glm::dvec3 x = cover.centre + du * cover.u + dv * cover.v + slimPoly(cover.coefficients, du, dv) * cover.n;
        if (glm::length(x - cover.centre) > reach) continue;  // the surface leaves the ball before rho
        double inside = std::numeric_limits<double>::infinity(), outside = std::numeric_limits<double>::infinity();
        for (int leaf : below[c]) {
          const Surfel& l = model.surfels[std::size_t(leaf)];
          const double past = glm::length(x - l.centre) - model.alpha * l.radius;
          if (past < 0.0) inside = std::min(inside, std::abs(implicit(l, x)));
          else outside = std::min(outside, past);
        }
        worst = std::max(worst, std::isfinite(inside) ? inside : outside);
      }
    deviation[c] = worst;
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
