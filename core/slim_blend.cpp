#include "core/slim_blend.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace isopoint {

namespace {

constexpr int kLeafItems = 4;

/// The ray's parameter range inside the ball (c, radius), clipped to t >= 0; false if it misses.
bool ballInterval(const Ray& ray, const glm::dvec3& c, double radius, double& t0, double& t1) {
  const glm::dvec3 oc = ray.origin - c;
  const double b = glm::dot(oc, ray.dir), cc = glm::dot(oc, oc) - radius * radius;
  const double disc = b * b - cc;
  if (!(disc > 0.0)) return false;
  const double s = std::sqrt(disc);
  t0 = std::max(-b - s, 0.0), t1 = -b + s;
  return t1 > t0;
}

bool rayMeetsBox(const Ray& ray, const glm::dvec3& lo, const glm::dvec3& hi) {
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double inv = 1.0 / ray.dir[a];  // +-inf for an axis-parallel ray: the comparisons still hold
    double near = (lo[a] - ray.origin[a]) * inv, far = (hi[a] - ray.origin[a]) * inv;
    if (near > far) std::swap(near, far);
    if (!(near <= t1 && far >= t0)) {
      // NaN from 0 * inf: the ray runs in the slab's plane; inside it unless outside the slab.
      if (ray.dir[a] == 0.0 && ray.origin[a] >= lo[a] && ray.origin[a] <= hi[a]) continue;
      return false;
    }
    t0 = std::max(t0, near), t1 = std::min(t1, far);
  }
  return t0 <= t1;
}

using Cubic = std::array<double, 4>;  // c0 + c1 t + c2 t^2 + c3 t^3

Cubic multiply(const Cubic& a, const Cubic& b) {
  Cubic r{};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; i + j < 4; ++j) r[std::size_t(i + j)] += a[std::size_t(i)] * b[std::size_t(j)];
  return r;
}

double evaluate(const Cubic& p, double t) { return ((p[3] * t + p[2]) * t + p[1]) * t + p[0]; }

/// A root of p in [a, b] where p(a) and p(b) differ in sign, by bisection to the last bit: p is
/// monotone there (the caller splits at critical points), so this is as robust as it is exact.
double bisect(const Cubic& p, double a, double b, double fa) {
  for (int it = 0; it < 200; ++it) {
    const double m = 0.5 * (a + b);
    if (m <= a || m >= b) break;
    const double fm = evaluate(p, m);
    if (fm == 0.0) return m;
    if ((fm < 0.0) == (fa < 0.0)) a = m, fa = fm;
    else b = m;
  }
  return 0.5 * (a + b);
}

/// The local frame's curvature tensor of f at (u, v): P Hess(f) P / |grad f| in world space
/// (P projects onto the tangent plane), positive for a surface curving away from n.
glm::dmat3 curvatureTensor(const Surfel& s, double u, double v, glm::dvec3& unitGradient) {
  const glm::dvec2 g = slimPolyGradient(s.coefficients, u, v);
  const glm::dvec3 h = slimPolyHessian(s.coefficients, u, v);
  const glm::dvec3 grad = s.n - g.x * s.u - g.y * s.v;
  const double len = glm::length(grad);
  unitGradient = grad / len;
  // Hess f = -Hess poly for f = w - poly(u, v).
  const glm::dmat3 hess = -(h.x * glm::outerProduct(s.u, s.u) +
                            h.y * (glm::outerProduct(s.u, s.v) + glm::outerProduct(s.v, s.u)) + h.z * glm::outerProduct(s.v, s.v));
  const glm::dmat3 p = glm::dmat3(1.0) - glm::outerProduct(unitGradient, unitGradient);
  return p * hess * p / len;
}

}  // namespace

SlimIndex::SlimIndex(const SlimModel& model) {
  for (std::size_t i = 0; i < model.surfels.size(); ++i)
    if (model.surfels[i].leaf) items_.push_back(int(i));
  nodes_.reserve(2 * items_.size() / kLeafItems + 1);
  if (!items_.empty()) build(model, 0, int(items_.size()));
}

SlimIndex::SlimIndex(const SlimModel& model, std::vector<int> surfels) : items_(std::move(surfels)) {
  nodes_.reserve(2 * items_.size() / kLeafItems + 1);
  if (!items_.empty()) build(model, 0, int(items_.size()));
}

int SlimIndex::build(const SlimModel& model, int first, int count) {
  const int id = int(nodes_.size());
  nodes_.push_back({});
  Node node;
  node.lo = glm::dvec3(std::numeric_limits<double>::infinity());
  node.hi = -node.lo;
  glm::dvec3 clo = node.lo, chi = node.hi;
  for (int k = first; k < first + count; ++k) {
    const Surfel& s = model.surfels[std::size_t(items_[std::size_t(k)])];
    node.lo = glm::min(node.lo, s.centre - s.radius), node.hi = glm::max(node.hi, s.centre + s.radius);
    clo = glm::min(clo, s.centre), chi = glm::max(chi, s.centre);
  }
  if (count <= kLeafItems) {
    node.first = first, node.count = count;
  } else {
    // Median split of the centres along the box's longest side.
    const glm::dvec3 e = chi - clo;
    const int a = e.x >= e.y && e.x >= e.z ? 0 : e.y >= e.z ? 1 : 2;
    const int half = count / 2;
    std::nth_element(items_.begin() + first, items_.begin() + first + half, items_.begin() + first + count, [&](int i, int j) {
      return model.surfels[std::size_t(i)].centre[a] < model.surfels[std::size_t(j)].centre[a];
    });
    build(model, first, half);
    node.right = build(model, first + half, count - half);
  }
  nodes_[std::size_t(id)] = node;
  return id;
}

template <class Meets, class Visit>
void SlimIndex::walk(Meets meets, Visit visit) const {
  if (nodes_.empty()) return;
  std::vector<int> stack = {0};
  while (!stack.empty()) {
    const int id = stack.back();
    stack.pop_back();
    const Node& node = nodes_[std::size_t(id)];
    if (!meets(node.lo, node.hi)) continue;
    if (node.count == 0) {
      stack.push_back(node.right), stack.push_back(id + 1);
      continue;
    }
    for (int k = node.first; k < node.first + node.count; ++k) visit(items_[std::size_t(k)]);
  }
}

void SlimIndex::alongRay(const SlimModel& model, const Ray& ray, double scale, std::vector<int>& out) const {
  out.clear();
  walk([&](const glm::dvec3& lo, const glm::dvec3& hi) { return rayMeetsBox(ray, lo, hi); },
       [&](int i) {
         const Surfel& s = model.surfels[std::size_t(i)];
         double t0, t1;
         if (ballInterval(ray, s.centre, scale * s.radius, t0, t1)) out.push_back(i);
       });
}

void SlimIndex::containing(const SlimModel& model, const glm::dvec3& x, std::vector<int>& out) const {
  out.clear();
  walk([&](const glm::dvec3& lo, const glm::dvec3& hi) {
         return !(glm::any(glm::lessThan(x, lo)) || glm::any(glm::greaterThan(x, hi)));
       },
       [&](int i) {
         const Surfel& s = model.surfels[std::size_t(i)];
         if (glm::length(x - s.centre) < s.radius) out.push_back(i);
       });
}

int slimSurfelRoots(const Surfel& s, const Ray& ray, double t0, double t1, double roots[3]) {
  // The ray in the surfel frame: u(t), v(t), w(t) are linear, so f(t) = w(t) - poly(u(t), v(t))
  // is a polynomial of degree <= 3 in t, expanded exactly.
  const glm::dvec3 o = ray.origin - s.centre;
  const Cubic u{glm::dot(o, s.u), glm::dot(ray.dir, s.u), 0, 0}, v{glm::dot(o, s.v), glm::dot(ray.dir, s.v), 0, 0};
  const Cubic uu = multiply(u, u), uv = multiply(u, v), vv = multiply(v, v);
  const Cubic* terms[kSlimMaxCoefficients] = {nullptr, &u, &v, &uu, &uv, &vv, nullptr, nullptr, nullptr, nullptr};
  const Cubic uuu = multiply(uu, u), uuv = multiply(uu, v), uvv = multiply(uv, v), vvv = multiply(vv, v);
  terms[6] = &uuu, terms[7] = &uuv, terms[8] = &uvv, terms[9] = &vvv;
  Cubic f{glm::dot(o, s.n) - s.coefficients[0], glm::dot(ray.dir, s.n), 0, 0};
  for (int k = 1; k < kSlimMaxCoefficients; ++k)
    for (int j = 0; j < 4; ++j) f[std::size_t(j)] -= s.coefficients[std::size_t(k)] * (*terms[k])[std::size_t(j)];
  // Split [t0, t1] at the critical points (roots of f', a quadratic): f is monotone between them.
  double cuts[4] = {t0, 0, 0, 0};
  int cutCount = 1;
  const double qa = 3.0 * f[3], qb = 2.0 * f[2], qc = f[1];
  double crit[2];
  int critCount = 0;
  if (qa != 0.0) {
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc >= 0.0) {
      // The cancellation-free pair of roots (Numerical Recipes 5.6).
      const double q = -0.5 * (qb + std::copysign(std::sqrt(disc), qb));
      crit[critCount++] = q / qa;
      if (q != 0.0) crit[critCount++] = qc / q;
    }
  } else if (qb != 0.0) {
    crit[critCount++] = -qc / qb;
  }
  std::sort(crit, crit + critCount);
  for (int k = 0; k < critCount; ++k)
    if (crit[k] > t0 && crit[k] < t1) cuts[cutCount++] = crit[k];
  cuts[cutCount++] = t1;
  int found = 0;
  for (int k = 0; k + 1 < cutCount; ++k) {
    const double a = cuts[k], b = cuts[k + 1];
    const double fa = evaluate(f, a), fb = evaluate(f, b);
    if (fa == 0.0) {
      if (found == 0 || roots[found - 1] < a) roots[found++] = a;
    } else if (fb == 0.0 || (fa < 0.0) != (fb < 0.0)) {
      roots[found++] = fb == 0.0 ? b : bisect(f, a, b, fa);
    }
  }
  return found;
}

bool slimRayHit(const SlimModel& model, const SlimIndex& index, const Ray& ray, glm::dvec3& hit, glm::dvec3& normal,
                SlimHitInfo* info) {
  const double alpha = model.alpha;
  std::vector<int> candidates;
  // Stage 1: the nearest intersection with a leaf surface inside its alpha-shrunk ball.
  index.alongRay(model, ray, alpha, candidates);
  double tHat = std::numeric_limits<double>::infinity();
  int first = -1;
  for (int i : candidates) {
    const Surfel& s = model.surfels[std::size_t(i)];
    double t0, t1, roots[3];
    if (!ballInterval(ray, s.centre, alpha * s.radius, t0, t1) || t0 >= tHat) continue;
    if (slimSurfelRoots(s, ray, t0, std::min(t1, tHat), roots) > 0 && roots[0] < tHat) tHat = roots[0], first = i;
  }
  if (first < 0) return false;
  const glm::dvec3 gHat = ray.origin + tHat * ray.dir;
  // Stage 2: blend over the leaves whose full ball holds g^ (eq. 6-8).
  index.containing(model, gHat, candidates);
  double weightSum = 0.0, tSum = 0.0;
  glm::dvec3 gradientSum(0.0);
  glm::dmat3 tensorSum(0.0);
  int blended = 0;
  for (int i : candidates) {
    const Surfel& s = model.surfels[std::size_t(i)];
    double t0, t1, roots[3];
    if (!ballInterval(ray, s.centre, s.radius, t0, t1)) continue;
    const int count = slimSurfelRoots(s, ray, t0, t1, roots);
    if (count == 0) continue;
    double t = roots[0];
    for (int k = 1; k < count; ++k)
      if (std::abs(roots[k] - tHat) < std::abs(t - tHat)) t = roots[k];
    const glm::dvec3 q = ray.origin + t * ray.dir;
    // Beyond the paper: a surfel whose surface meets the ray only far from g^ (a quarter of its
    // radius) estimates another sheet or its own rim, not this hit; blended, it pulls silhouette
    // pixels off the surface (the 64^3 sphere's RMS 0.018 -> 0.0027 voxel, README "SLIM").
    if (std::abs(t - tHat) > 0.25 * s.radius) continue;
    const double w = slimWeight(glm::length(q - s.centre), alpha * s.radius);
    if (w <= 0.0) continue;
    glm::dvec3 unitGradient;
    const glm::dvec3 d = q - s.centre;
    const glm::dmat3 tensor = curvatureTensor(s, glm::dot(d, s.u), glm::dot(d, s.v), unitGradient);
    weightSum += w, tSum += w * t, gradientSum += w * unitGradient, tensorSum += w * tensor;
    ++blended;
  }
  if (!(weightSum > 0.0)) return false;  // g^ lies on the rim of every ball: nothing supports it
  const double t = tSum / weightSum;
  hit = ray.origin + t * ray.dir;
  normal = glm::normalize(gradientSum);  // each unit gradient has n_i . grad = 1 > 0: outward already
  if (info) {
    // The blended tensor restricted to the blended tangent plane: its trace and determinant there.
    const glm::dmat3 tensor = tensorSum / weightSum;
    const glm::dvec3 a = std::abs(normal.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 e1 = glm::normalize(glm::cross(a, normal)), e2 = glm::cross(normal, e1);
    const double s11 = glm::dot(e1, tensor * e1), s12 = glm::dot(e1, tensor * e2), s22 = glm::dot(e2, tensor * e2);
    info->t = t;
    info->stage1T = tHat;
    info->stage1Surfel = first;
    info->blended = blended;
    info->weightSum = weightSum;
    info->meanCurvature = 0.5 * (s11 + s22);
    info->gaussianCurvature = s11 * s22 - s12 * s12;
    const double spread = std::sqrt(0.25 * (s11 - s22) * (s11 - s22) + s12 * s12);
    info->maxCurvature = info->meanCurvature + spread;
    info->minCurvature = info->meanCurvature - spread;
    // The eigenvector of [[s11, s12], [s12, s22]] for kmax, from whichever row is better conditioned.
    const double k = info->maxCurvature;
    glm::dvec2 e = std::abs(s11 - k) > std::abs(s22 - k) ? glm::dvec2(s12, k - s11) : glm::dvec2(k - s22, s12);
    if (!(glm::length(e) > 1e-12 * (std::abs(k) + 1e-300))) e = glm::dvec2(1.0, 0.0);  // umbilic: every direction
    e = glm::normalize(e);
    info->maxDirection = e.x * e1 + e.y * e2;
  }
  return true;
}

}  // namespace isopoint
