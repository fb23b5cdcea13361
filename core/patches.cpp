#include "core/patches.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

namespace isopoint {

Bounds PatchSet::bounds() const {
  Bounds b;
  for (const BezierPatch& p : patches)
    for (const glm::dvec3& c : p.control) b.add(c);
  return b;
}

std::size_t PatchSet::controlPointCount() const {
  std::size_t n = 0;
  for (const BezierPatch& p : patches) n += p.control.size();
  return n;
}

double PatchSet::memoryBytes() const { return double(controlPointCount()) * sizeof(glm::dvec3); }

namespace {

/// De Casteljau on `n + 1` points in place: the curve point at t in pts[0] and, when asked, the
/// derivative n (b1 - b0) of the last level in *d.
glm::dvec3 deCasteljau(glm::dvec3* pts, int n, double t, glm::dvec3* d) {
  for (int level = n; level > 0; --level) {
    if (level == 1 && d) *d = double(n) * (pts[1] - pts[0]);
    for (int k = 0; k < level; ++k) pts[k] = (1.0 - t) * pts[k] + t * pts[k + 1];
  }
  if (n == 0 && d) *d = glm::dvec3(0.0);
  return pts[0];
}

}  // namespace

glm::dvec3 evaluatePatch(const BezierPatch& patch, double u, double v, glm::dvec3* du, glm::dvec3* dv) {
  const int m = patch.degreeU, n = patch.degreeV;
  glm::dvec3 row[kMaxPatchDegree + 1], rowDv[kMaxPatchDegree + 1], col[kMaxPatchDegree + 1];
  // each u-row of control points reduced in v: the curve points C_i(v) and their v-derivatives
  for (int i = 0; i <= m; ++i) {
    for (int j = 0; j <= n; ++j) col[j] = patch.at(i, j);
    row[i] = deCasteljau(col, n, v, dv ? &rowDv[i] : nullptr);
  }
  glm::dvec3 p = deCasteljau(row, m, u, du);
  if (dv) *dv = deCasteljau(rowDv, m, u, nullptr);
  return p;
}

glm::dvec3 patchNormal(const BezierPatch& patch, double u, double v) {
  // Where the cross product vanishes the normal is its limit: step towards the domain centre by
  // growing amounts until the tangents span a plane (a collapsed edge is degenerate only on the edge).
  glm::dvec3 du, dv;
  double step = 0.0;
  for (int attempt = 0; attempt < 8; ++attempt) {
    const double su = u + step * (0.5 - u), sv = v + step * (0.5 - v);
    static_cast<void>(evaluatePatch(patch, su, sv, &du, &dv));
    const glm::dvec3 c = glm::cross(du, dv);
    const double len = glm::length(c), scale = glm::length(du) * glm::length(dv);
    if (len > 1e-10 * scale && len > 0.0 && std::isfinite(len)) return c / len;
    step = step == 0.0 ? 1e-6 : step * 10.0;
  }
  return glm::dvec3(0.0);
}

void flipPatch(BezierPatch& patch) {
  for (int i = 0; i < (patch.degreeU + 1) / 2; ++i)
    for (int j = 0; j <= patch.degreeV; ++j)
      std::swap(patch.control[std::size_t(i) * std::size_t(patch.degreeV + 1) + std::size_t(j)],
                patch.control[std::size_t(patch.degreeU - i) * std::size_t(patch.degreeV + 1) + std::size_t(j)]);
}

double signedVolume(const PatchSet& set) {
  const glm::dvec3 c = set.bounds().centre();
  constexpr int kSteps = 16;
  double volume = 0.0;
  for (const BezierPatch& p : set.patches)
    for (int a = 0; a < kSteps; ++a)
      for (int b = 0; b < kSteps; ++b) {
        glm::dvec3 du, dv;
        const glm::dvec3 f = evaluatePatch(p, (a + 0.5) / kSteps, (b + 0.5) / kSteps, &du, &dv);
        volume += glm::dot(f - c, glm::cross(du, dv)) / (3.0 * kSteps * kSteps);
      }
  return volume;
}

bool orientOutward(PatchSet& set) {
  if (signedVolume(set) >= 0.0) return false;
  for (BezierPatch& p : set.patches) flipPatch(p);
  return true;
}

PatchTessellation tessellatePatches(const PatchSet& set, int steps) {
  if (steps < 1) throw std::invalid_argument("a tessellation needs at least one step");
  PatchTessellation t;
  const std::size_t side = std::size_t(steps) + 1;
  t.mesh.positions.reserve(set.patches.size() * side * side);
  t.normals.reserve(t.mesh.positions.capacity());
  for (const BezierPatch& p : set.patches) {
    const auto first = std::uint32_t(t.mesh.positions.size());
    for (int a = 0; a <= steps; ++a)
      for (int b = 0; b <= steps; ++b) {
        const double u = double(a) / steps, v = double(b) / steps;
        t.mesh.positions.emplace_back(evaluatePatch(p, u, v));
        t.normals.emplace_back(patchNormal(p, u, v));
      }
    for (std::uint32_t a = 0; a < std::uint32_t(steps); ++a)
      for (std::uint32_t b = 0; b < std::uint32_t(steps); ++b) {
        const std::uint32_t k = first + a * std::uint32_t(side) + b;
        t.mesh.triangles.emplace_back(k, k + side, k + side + 1);
        t.mesh.triangles.emplace_back(k, k + side + 1, k + 1);
      }
  }
  return t;
}

namespace {

// The domain point of edge e at t (0: v = 0, 1: u = 1, 2: v = 1, 3: u = 0).
glm::dvec2 edgePoint(int edge, double t) {
  switch (edge) {
    case 0: return {t, 0.0};
    case 1: return {1.0, t};
    case 2: return {t, 1.0};
    default: return {0.0, t};
  }
}

}  // namespace

PatchSeams::PatchSeams(const PatchSet& set) : set_(set), links_(set.patches.size()) {
  const Bounds box = set.bounds();
  const double tol = 1e-6 * std::max(glm::length(box.hi - box.lo), 1e-300);
  struct EdgeKey {
    glm::dvec3 a, m, b;
  };
  std::vector<EdgeKey> keys(set.patches.size() * 4);
  for (std::size_t i = 0; i < set.patches.size(); ++i)
    for (int e = 0; e < 4; ++e) {
      auto at = [&](double t) { const glm::dvec2 d = edgePoint(e, t); return evaluatePatch(set.patches[i], d.x, d.y); };
      keys[i * 4 + std::size_t(e)] = {at(0.0), at(0.5), at(1.0)};
    }
  // Edges sorted by their midpoint's x: a match lies within tol of it, so each search is a short run.
  std::vector<std::size_t> order(keys.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return keys[a].m.x < keys[b].m.x; });
  auto near = [&](const glm::dvec3& p, const glm::dvec3& q) { return glm::length(p - q) <= tol; };
  for (std::size_t s = 0; s < order.size(); ++s) {
    const EdgeKey& ka = keys[order[s]];
    if (near(ka.a, ka.b) && near(ka.a, ka.m)) continue;  // a collapsed edge meets nothing
    for (std::size_t r = s + 1; r < order.size() && keys[order[r]].m.x - ka.m.x <= tol; ++r) {
      const EdgeKey& kb = keys[order[r]];
      const std::size_t pa = order[s] / 4, pb = order[r] / 4;
      if (pa == pb || !near(ka.m, kb.m)) continue;
      const bool same = near(ka.a, kb.a) && near(ka.b, kb.b), reversed = near(ka.a, kb.b) && near(ka.b, kb.a);
      if (!same && !reversed) continue;
      const int ea = int(order[s] % 4), eb = int(order[r] % 4);
      if (links_[pa][std::size_t(ea)].patch < 0) links_[pa][std::size_t(ea)] = {int(pb), eb, !same};
      if (links_[pb][std::size_t(eb)].patch < 0) links_[pb][std::size_t(eb)] = {int(pa), ea, !same};
    }
  }
}

std::size_t PatchSeams::linkCount() const {
  std::size_t n = 0;
  for (const auto& l : links_)
    for (const Link& e : l) n += e.patch >= 0;
  return n;
}

glm::dvec3 PatchSeams::normal(std::size_t patch, double u, double v, double eps) const {
  const glm::dvec3 own = patchNormal(set_.patches[patch], u, v);
  glm::dvec3 sum = own;
  double weight = 1.0;
  const double distance[4] = {v, 1.0 - u, 1.0 - v, u};
  const double along[4] = {u, v, u, v};
  for (int e = 0; e < 4; ++e) {
    const Link& link = links_[patch][std::size_t(e)];
    if (link.patch < 0 || distance[e] >= eps) continue;
    const double t = link.reversed ? 1.0 - along[e] : along[e];
    const glm::dvec2 d = edgePoint(link.edge, t);
    glm::dvec3 other = patchNormal(set_.patches[std::size_t(link.patch)], d.x, d.y);
    if (glm::dot(other, own) < 0.0) other = -other;  // a neighbour stored the other way round
    const double w = 1.0 - distance[e] / eps;         // 1 on the edge: the two sides then agree
    sum += w * other;
    weight += w;
  }
  const double len = glm::length(sum);
  return len > 0.0 && weight > 1.0 ? sum / len : own;
}

void validatePatchSet(const PatchSet& set) {
  if (set.patches.empty()) throw std::invalid_argument("no patches");
  for (std::size_t k = 0; k < set.patches.size(); ++k) {
    const BezierPatch& p = set.patches[k];
    const std::string which = "patch " + std::to_string(k + 1);
    if (p.degreeU < 1 || p.degreeU > kMaxPatchDegree || p.degreeV < 1 || p.degreeV > kMaxPatchDegree)
      throw std::invalid_argument(which + " has degree " + std::to_string(p.degreeU) + " x " + std::to_string(p.degreeV) +
                                  " (1.." + std::to_string(kMaxPatchDegree) + " allowed)");
    if (p.control.size() != std::size_t(p.degreeU + 1) * std::size_t(p.degreeV + 1))
      throw std::invalid_argument(which + " has " + std::to_string(p.control.size()) + " control points, not " +
                                  std::to_string((p.degreeU + 1) * (p.degreeV + 1)));
    for (const glm::dvec3& c : p.control)
      if (!(std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z)))
        throw std::invalid_argument(which + " has a control point that is not finite");
  }
}

}  // namespace isopoint
