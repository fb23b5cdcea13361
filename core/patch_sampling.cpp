#include "core/patch_sampling.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <queue>
#include <stdexcept>
#include <string>
#include <utility>

#include <tbb/parallel_for.h>

namespace isopoint {

namespace {

// --- exact predicates --------------------------------------------------------------------------
// Domain samples live on the 8-bit grid, so every coordinate is an integer in 0..255. The
// orientation determinant is then at most 2 * 255^2 and the incircle determinant at most
// 3 * (2 * 255^2)^2 < 2^36 in magnitude: int64 evaluates both EXACTLY. That is the
// triangulation's robustness ("robust predicates"): no epsilon, no filtered fallback, and the
// co-circular ties the grid is full of are decided consistently (as 0).

using GridPoint = glm::ivec2;

/// > 0 when a, b, c turn counter-clockwise, 0 when collinear.
std::int64_t orient(const GridPoint& a, const GridPoint& b, const GridPoint& c) {
  return std::int64_t(b.x - a.x) * (c.y - a.y) - std::int64_t(b.y - a.y) * (c.x - a.x);
}

/// An integer linear map of the grid, (x, y) -> (xx x + xy y, yy y): the incircle test of a surface
/// metric (SampleMetric) runs on the images. Entries lie in -kMetricMax..kMetricMax with xx, yy >= 1,
/// so the determinant is positive and orient needs no map (its sign is kept). The images then differ
/// by at most 32 * 255 = 8160 in x and 16 * 255 = 4080 in y, the lifted terms of incircle stay below
/// 8.4e7, its 2 x 2 minors below 6.7e7 and the determinant below 3 * 8.4e7 * 6.7e7 < 2^54: EXACT in
/// int64 still. Only the ratios matter (a scaled circle is a circle), so 16 steps resolve them.
struct DomainMetric {
  int xx = 1, xy = 0, yy = 1;
};
constexpr int kMetricMax = 16;

GridPoint mapped(const DomainMetric& m, const GridPoint& g) { return {m.xx * g.x + m.xy * g.y, m.yy * g.y}; }

/// > 0 when d lies strictly inside the circle through the counter-clockwise a, b, c; 0 on it.
std::int64_t incircle(const GridPoint& a, const GridPoint& b, const GridPoint& c, const GridPoint& d) {
  const std::int64_t adx = a.x - d.x, ady = a.y - d.y, bdx = b.x - d.x, bdy = b.y - d.y, cdx = c.x - d.x, cdy = c.y - d.y;
  const std::int64_t al = adx * adx + ady * ady, bl = bdx * bdx + bdy * bdy, cl = cdx * cdx + cdy * cdy;
  return al * (bdx * cdy - bdy * cdx) - bl * (adx * cdy - ady * cdx) + cl * (adx * bdy - ady * bdx);
}

glm::dvec2 domainOf(const GridPoint& g) { return glm::dvec2(g) / double(kSampleGridMax); }

// --- the surface and its second-derivative bound -----------------------------------------------

/// The largest norm of a Bezier control net: a bound on the patch it defines (convex hull).
double maxNorm(const std::vector<glm::dvec3>& net) {
  double m = 0.0;
  for (const glm::dvec3& c : net) m = std::max(m, glm::length(c));
  return m;
}

/// Bounds on the norms of the second partials over a part of the domain (param units).
struct Curvature {
  double uu = 0, uv = 0, vv = 0;
  [[nodiscard]] Curvature max(const Curvature& o) const { return {std::max(uu, o.uu), std::max(uv, o.uv), std::max(vv, o.vv)}; }
  [[nodiscard]] Curvature min(const Curvature& o) const { return {std::min(uu, o.uu), std::min(uv, o.uv), std::min(vv, o.vv)}; }
};

/// The control net of the Bezier curve c_0..c_n restricted to [a, b] (de Casteljau twice).
void restrictCurve(glm::dvec3* c, int n, double a, double b) {
  // the left part at b: [0, b]
  for (int level = 1; level <= n; ++level)
    for (int k = n; k >= level; --k) c[k] = (1.0 - b) * c[k - 1] + b * c[k];
  // c[k] is now the k-th point of the [0, b] piece: split that at a / b and keep the right part
  const double t = b > 0.0 ? a / b : 0.0;
  for (int level = 1; level <= n; ++level)
    for (int k = 0; k <= n - level; ++k) c[k] = (1.0 - t) * c[k] + t * c[k + 1];
}

/// The net of the patch restricted to [a, b] in u (alongU) or in v, the other parameter whole.
BezierPatch restrictPatch(const BezierPatch& p, bool alongU, double a, double b) {
  BezierPatch r = p;
  const int m = p.degreeU, n = p.degreeV;
  glm::dvec3 c[kMaxPatchDegree + 1];
  if (alongU) {
    for (int j = 0; j <= n; ++j) {
      for (int i = 0; i <= m; ++i) c[i] = p.at(i, j);
      restrictCurve(c, m, a, b);
      for (int i = 0; i <= m; ++i) r.control[std::size_t(i) * std::size_t(n + 1) + std::size_t(j)] = c[i];
    }
  } else {
    for (int i = 0; i <= m; ++i) {
      for (int j = 0; j <= n; ++j) c[j] = p.at(i, j);
      restrictCurve(c, n, a, b);
      for (int j = 0; j <= n; ++j) r.control[std::size_t(i) * std::size_t(n + 1) + std::size_t(j)] = c[j];
    }
  }
  return r;
}

/// Bounds on |F_uu|, |F_uv|, |F_vv| over the patch: the second partials are Bezier patches whose
/// nets are scaled second differences of the control net (convex hull property). `su`, `sv` are
/// the lengths of the domain interval the net spans in u and v (its parameters are rescaled).
Curvature netCurvature(const BezierPatch& p, double su, double sv) {
  const int m = p.degreeU, n = p.degreeV;
  std::vector<glm::dvec3> uu, uv, vv;
  for (int i = 0; i + 2 <= m; ++i)
    for (int j = 0; j <= n; ++j) uu.push_back(double(m * (m - 1)) * (p.at(i + 2, j) - 2.0 * p.at(i + 1, j) + p.at(i, j)));
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j)
      uv.push_back(double(m * n) * (p.at(i + 1, j + 1) - p.at(i + 1, j) - p.at(i, j + 1) + p.at(i, j)));
  for (int i = 0; i <= m; ++i)
    for (int j = 0; j + 2 <= n; ++j) vv.push_back(double(n * (n - 1)) * (p.at(i, j + 2) - 2.0 * p.at(i, j + 1) + p.at(i, j)));
  return {maxNorm(uu) / (su * su), maxNorm(uv) / (su * sv), maxNorm(vv) / (sv * sv)};
}

// The second partials are bounded per dyadic strip of the domain (2^l strips of width 2^-l in u,
// and in v, l = 0..kStripLevels), so a small or thin triangle gets the bound of the strips it
// lies in rather than of the whole patch. That matters most along a collapsed edge, where the
// surface is a point (F_uu = 0 there) but the patch elsewhere is strongly curved.
constexpr int kStripLevels = 8;

class CurvatureStrips {
 public:
  explicit CurvatureStrips(const BezierPatch& patch) {
    for (int axis = 0; axis < 2; ++axis)
      for (int l = 0; l <= kStripLevels; ++l) {
        const int count = 1 << l;
        const double w = 1.0 / count;
        for (int k = 0; k < count; ++k) {
          const BezierPatch r = restrictPatch(patch, axis == 0, k * w, (k + 1) * w);
          strips_[axis].push_back(axis == 0 ? netCurvature(r, w, 1.0) : netCurvature(r, 1.0, w));
        }
      }
  }

  /// Bounds over the domain box [lo, hi] (in [0, 1]^2): the tighter of its u strips and its v strips.
  [[nodiscard]] Curvature over(const glm::dvec2& lo, const glm::dvec2& hi) const { return along(0, lo.x, hi.x).min(along(1, lo.y, hi.y)); }

 private:
  /// The max over the (at most two) strips of the finest level that hold [a, b] on that axis.
  [[nodiscard]] Curvature along(int axis, double a, double b) const {
    int l = 0;
    while (l < kStripLevels && (b - a) * double(2 << l) <= 1.0) ++l;  // strips of level l + 1 are still as wide
    const int count = 1 << l, base = count - 1;  // levels are stored one after another: 1, 2, 4, ...
    const int k0 = std::clamp(int(std::floor(a * count)), 0, count - 1);
    const int k1 = std::clamp(int(std::floor(b * count)), 0, count - 1);
    Curvature c = strips_[axis][std::size_t(base + k0)];
    for (int k = k0 + 1; k <= k1; ++k) c = c.max(strips_[axis][std::size_t(base + k)]);
    return c;
  }

  std::array<std::vector<Curvature>, 2> strips_;
};

/// F with what the sphere bound needs about it.
class PatchSurface {
 public:
  explicit PatchSurface(const BezierPatch& patch) : patch_(patch), curvature_(patch) {
    Bounds box;
    for (const glm::dvec3& c : patch.control) box.add(c);
    coincident_ = 1e-12 * glm::length(box.hi - box.lo);
  }
  [[nodiscard]] glm::dvec3 operator()(const glm::dvec2& p) const { return evaluatePatch(patch_, p.x, p.y); }
  [[nodiscard]] const BezierPatch& patch() const { return patch_; }
  [[nodiscard]] const CurvatureStrips& curvature() const { return curvature_; }
  /// Object points closer than this are one point (case 1 of section 3.2).
  [[nodiscard]] double coincident() const { return coincident_; }

 private:
  const BezierPatch& patch_;
  CurvatureStrips curvature_;
  double coincident_ = 0;
};

// --- section 3.2: the bounding sphere of a triangle's surface piece ----------------------------

/// The barycentric coordinates (in P) of Q: the circumcentre of an acute triangle; the midpoint
/// of the longest edge when the triangle is right, obtuse or collinear (the extreme points of
/// collinear points are the longest edge's ends); the centroid when all three coincide, since
/// Q = P1 is then every convex combination and the centroid is the one that refines the triangle.
glm::dvec3 flatCentreWeights(const std::array<glm::dvec3, 3>& P, double coincident) {
  const double a = glm::dot(P[1] - P[2], P[1] - P[2]), b = glm::dot(P[2] - P[0], P[2] - P[0]),
               c = glm::dot(P[0] - P[1], P[0] - P[1]);
  const double longest = std::max({a, b, c});
  if (longest <= coincident * coincident) return glm::dvec3(1.0 / 3.0);
  const double s0 = b + c - a, s1 = c + a - b, s2 = a + b - c;
  if (s0 > 0.0 && s1 > 0.0 && s2 > 0.0) {
    // the circumcentre's barycentrics a(b + c - a) : b(c + a - b) : c(a + b - c); all positive here
    const glm::dvec3 w(a * s0, b * s1, c * s2);
    return w / (w.x + w.y + w.z);
  }
  if (a == longest) return glm::dvec3(0.0, 0.5, 0.5);
  if (b == longest) return glm::dvec3(0.5, 0.0, 0.5);
  return glm::dvec3(0.5, 0.5, 0.0);
}

/// The radius of the smallest disk holding the triangle: its circumradius when acute, else half
/// its longest edge. It also bounds sum_i w_i |x_i - p|^2 over the triangle's points p = sum_i w_i x_i.
double enclosingRadius(const std::array<glm::dvec2, 3>& t) {
  const double a = glm::dot(t[1] - t[2], t[1] - t[2]), b = glm::dot(t[2] - t[0], t[2] - t[0]),
               c = glm::dot(t[0] - t[1], t[0] - t[1]);
  const double longest = std::max({a, b, c});
  if (2.0 * longest >= a + b + c) return 0.5 * std::sqrt(longest);  // right or obtuse
  const glm::dvec2 e1 = t[1] - t[0], e2 = t[2] - t[0];
  const double area2 = std::abs(e1.x * e2.y - e1.y * e2.x);
  return std::sqrt(a * b * c) / (2.0 * area2);
}

// The farthest-point search of section 3.2 (the paper runs Powell's method) is a barycentric grid
// of N subdivisions per edge with a rigorous miss bound instead. On each of the N^2 sub-triangles
// (the triangle scaled by 1/N) F = L - e, L the linear interpolant of F at the sub-triangle's
// corners g_j: Taylor at p towards each g_j, the first-order terms cancel since p = sum_j w_j g_j,
// so |e(p)| <= 1/2 sum_j w_j |D^2 F[g_j - p, g_j - p]| (missTerm bounds that sum). As a norm is
// convex, |L(p) - R| <= max_j |F(g_j) - R|, hence max |F - R| <= (max over the grid) + missTerm:
// an upper bound, and no local refinement is needed. N is the smallest that keeps the term within
// kMissShare of the radius; kMaxSubdivisions caps the grid (2145 points), which only the first,
// domain-sized triangles reach, where the bound is then looser but still a bound.
//
// The same grid bounds how far a point of the piece can be from its nearest corner. Claim 2's
// argument (spheres at the corners with the circumsphere's radius cover the triangle) holds for
// the flat triangle, but a point of the curved piece can lie within r of R and still farther than
// r from every corner (the teapot's lid rim does it by 0.4 % at n = 5), so what a triangle asks of
// its corners' spheres is the larger of the two bounds.
constexpr double kMissShare = 0.01;
constexpr int kMinSubdivisions = 2;
constexpr int kMaxSubdivisions = 64;

/// The bound on 1/2 sum_j w_j |D^2 F[g_j - p, g_j - p]| for the triangle itself (N = 1; it scales
/// as 1 / N^2), the smaller of two: (1) |D^2 F[d, d]| <= M2 |d|^2 with M2 the largest eigenvalue of
/// [[uu, uv], [uv, vv]], and sum_j w_j |g_j - p|^2 <= enclosingRadius^2; (2) |D^2 F[d, d]| <=
/// (uu + uv) d_u^2 + (vv + uv) d_v^2, and sum_j w_j (g_j - p)_u^2 <= (u extent)^2 / 4 (the variance
/// of a distribution on an interval), which stays small for a triangle thin along an axis.
double missTerm(const PatchSurface& F, const std::array<glm::dvec2, 3>& t) {
  const glm::dvec2 lo = glm::min(t[0], glm::min(t[1], t[2])), hi = glm::max(t[0], glm::max(t[1], t[2]));
  const Curvature c = F.curvature().over(lo, hi);
  const double m2 = 0.5 * (c.uu + c.vv) + std::sqrt(0.25 * (c.uu - c.vv) * (c.uu - c.vv) + c.uv * c.uv);
  const double rho = enclosingRadius(t);
  const glm::dvec2 extent = hi - lo;
  const double isotropic = m2 * rho * rho, axial = 0.25 * ((c.uu + c.uv) * extent.x * extent.x + (c.vv + c.uv) * extent.y * extent.y);
  return 0.5 * std::min(isotropic, axial);
}

/// max over the flat triangle X of min_i |x - P_i|, exactly: on the part of X nearest to P_i the
/// convex |x - P_i| peaks at a vertex of that part, which is a vertex of X, a crossing of an edge of
/// X with a bisector plane of two P, or the point of X's plane equidistant from all three. Every
/// candidate lies in X, so testing extra ones is harmless.
double farthestFromCorners(const std::array<glm::dvec3, 3>& X, const std::array<glm::dvec3, 3>& P) {
  const auto nearest = [&](const glm::dvec3& x) {
    return std::sqrt(std::min({glm::dot(x - P[0], x - P[0]), glm::dot(x - P[1], x - P[1]), glm::dot(x - P[2], x - P[2])}));
  };
  // g > 0 where x is nearer to P[l] than to P[i]
  const auto g = [&](int i, int l, const glm::dvec3& x) { return glm::dot(x - P[i], x - P[i]) - glm::dot(x - P[l], x - P[l]); };
  double best = std::max({nearest(X[0]), nearest(X[1]), nearest(X[2])});
  constexpr int kPairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  for (int e = 0; e < 3; ++e) {
    const glm::dvec3 &x0 = X[e], &x1 = X[(e + 1) % 3];
    for (const auto& pair : kPairs) {
      const double g0 = g(pair[0], pair[1], x0), g1 = g(pair[0], pair[1], x1);
      if ((g0 < 0.0) != (g1 < 0.0) && g0 != g1) best = std::max(best, nearest(x0 + (g0 / (g0 - g1)) * (x1 - x0)));
    }
  }
  // x = X0 + a e1 + b e2 with g(0, 1) = g(0, 2) = 0: two equations linear in a and b
  const glm::dvec3 e1 = X[1] - X[0], e2 = X[2] - X[0];
  const double c1 = g(0, 1, X[0]), c2 = g(0, 2, X[0]);
  const double a11 = 2.0 * glm::dot(e1, P[1] - P[0]), a12 = 2.0 * glm::dot(e2, P[1] - P[0]);
  const double a21 = 2.0 * glm::dot(e1, P[2] - P[0]), a22 = 2.0 * glm::dot(e2, P[2] - P[0]);
  const double det = a11 * a22 - a12 * a21;
  if (std::abs(det) > 1e-300) {
    // Cramer's rule for a11 a + a12 b = -c1, a21 a + a22 b = -c2
    const double a = (-c1 * a22 + c2 * a12) / det, b = (-c2 * a11 + c1 * a21) / det;
    constexpr double kSlack = 1e-9;  // a point just outside X by rounding only makes the bound larger
    if (a >= -kSlack && b >= -kSlack && a + b <= 1.0 + kSlack) best = std::max(best, nearest(X[0] + a * e1 + b * e2));
  }
  return best;
}

/// A cheap upper bound for farthestFromCorners: min_i max_j |X_j - P_i| (each |x - P_i| is convex).
double farthestFromCornersBound(const std::array<glm::dvec3, 3>& X, const std::array<glm::dvec3, 3>& P) {
  double best = std::numeric_limits<double>::infinity();
  for (const glm::dvec3& c : P)
    best = std::min(best, std::max({glm::dot(X[0] - c, X[0] - c), glm::dot(X[1] - c, X[1] - c), glm::dot(X[2] - c, X[2] - c)}));
  return std::sqrt(best);
}

/// Upper bounds over the piece, from one barycentric grid: the farthest distance from R, and the
/// larger of that and the distance to the nearest corner.
struct PieceBounds {
  double farthest = 0, cover = 0;
};

PieceBounds searchPiece(const PatchSurface& F, const std::array<glm::dvec2, 3>& t, const std::array<glm::dvec3, 3>& P,
                        const glm::dvec3& R, double radiusSoFar) {
  const double miss = missTerm(F, t);
  int n = kMaxSubdivisions;
  if (miss == 0.0)
    n = kMinSubdivisions;  // F is affine on the triangle: the grid is exact
  else if (radiusSoFar > 0.0)
    n = int(std::clamp(std::ceil(std::sqrt(miss / (kMissShare * radiusSoFar))), double(kMinSubdivisions), double(kMaxSubdivisions)));
  // the surface is within `slack` of the interpolant, whose values the grid bounds
  const double slack = miss / (double(n) * double(n));
  // row a holds the points of weight a / n on corner 0 and b / n on corner 1, b = 0..n - a
  std::array<glm::dvec3, (kMaxSubdivisions + 1) * (kMaxSubdivisions + 2) / 2> grid;
  const auto at = [&](int a, int b) -> glm::dvec3& { return grid[std::size_t(a * (n + 1) - a * (a - 1) / 2 + b)]; };
  PieceBounds out;
  for (int a = 0; a <= n; ++a)
    for (int b = 0; a + b <= n; ++b) {
      const int c = n - a - b;
      glm::dvec3& x = at(a, b);
      x = a == n ? P[0] : b == n ? P[1] : c == n ? P[2] : F((double(a) * t[0] + double(b) * t[1] + double(c) * t[2]) / double(n));
      out.farthest = std::max(out.farthest, glm::length(x - R));
    }
  out.farthest += slack;
  out.cover = std::max(radiusSoFar, out.farthest);
  // the sub-triangles between rows a and a + 1: n - a pointing one way, n - a - 1 the other; the
  // exact search only where the cheap bound could raise the radius (rarely: small curved pieces)
  const auto cover = [&](const std::array<glm::dvec3, 3>& X) {
    if (farthestFromCornersBound(X, P) + slack > out.cover) out.cover = std::max(out.cover, farthestFromCorners(X, P) + slack);
  };
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n - a; ++b) {
      cover({at(a, b), at(a, b + 1), at(a + 1, b)});
      if (b + 1 < n - a) cover({at(a, b + 1), at(a + 1, b + 1), at(a + 1, b)});
    }
  return out;
}

/// Section 3.2 with the object points P = F(t) already known. R is F at the domain point with Q's
/// barycentric coordinates in P (the paper shoots a ray from Q perpendicular to P1P2P3 and
/// intersects it with Powell's method; the barycentric lift lands on the same point when F is
/// affine on the triangle and near it when the triangle is small, and it always stays inside the
/// triangle, so R is a point of the piece and the next sample refines this triangle).
PieceSphere boundPiece(const PatchSurface& F, const std::array<glm::dvec2, 3>& t, const std::array<glm::dvec3, 3>& P) {
  PieceSphere s;
  const glm::dvec3 w = flatCentreWeights(P, F.coincident());
  s.q = w.x * t[0] + w.y * t[1] + w.z * t[2];
  s.flatCentre = w.x * P[0] + w.y * P[1] + w.z * P[2];
  // the largest corner distance: r_q in exact arithmetic, and never below it after rounding
  for (const glm::dvec3& p : P) s.flatRadius = std::max(s.flatRadius, glm::length(p - s.flatCentre));
  s.centre = F(s.q);
  const double lifted = glm::length(s.centre - s.flatCentre);
  s.radius = std::sqrt(s.flatRadius * s.flatRadius + lifted * lifted);
  const PieceBounds b = searchPiece(F, t, P, s.centre, s.radius);
  s.radius = std::max(s.radius, b.farthest);
  s.cover = std::max(s.radius, b.cover);
  return s;
}

// --- the surface metrics -----------------------------------------------------------------------
// Section 3.1 refines at the triangle with the largest sphere; the Delaunay criterion decides the
// shapes of the triangles that come out. Under the surface's metric |dF|^2 = E du^2 + 2 F du dv +
// G dv^2 (E = F_u . F_u, F = F_u . F_v, G = F_v . F_v) they are well shaped where their spheres are.

/// The integer map nearest to [[xx, xy], [0, yy]] up to scale (its largest entry kMetricMax); the
/// identity when that is zero or not finite.
DomainMetric scaledMetric(double xx, double xy, double yy) {
  const double largest = std::max({xx, std::abs(xy), yy});
  if (!(largest > 0.0) || !std::isfinite(largest)) return {};
  const double k = kMetricMax / largest;
  return {int(std::max(1.0, std::round(xx * k))), int(std::round(xy * k)), int(std::max(1.0, std::round(yy * k)))};
}

/// SampleMetric::Surface: the diagonal map of mean |F_u| : mean |F_v| over a 9 x 9 grid. Diagonal,
/// so the square's corners stay co-circular and the first split is Delaunay under it (the mean
/// first fundamental form's Cholesky factor, with its shear, took 1 % more samples on the teapot).
DomainMetric patchMetric(const BezierPatch& patch) {
  double su = 0, sv = 0;
  for (int a = 0; a <= 8; ++a)
    for (int b = 0; b <= 8; ++b) {
      glm::dvec3 du, dv;
      (void)evaluatePatch(patch, a / 8.0, b / 8.0, &du, &dv);
      su += glm::length(du);
      sv += glm::length(dv);
    }
  return scaledMetric(su, 0.0, sv);
}

/// SampleMetric::Local: the Cholesky factor L of the first fundamental form at p, L^T L =
/// [[E, F], [F, G]], so that |L d| = |dF| for a small domain step d; where F_u = 0 (a collapsed
/// edge) the diagonal map of |F_v|.
DomainMetric localMetric(const BezierPatch& patch, const glm::dvec2& p) {
  glm::dvec3 du, dv;
  (void)evaluatePatch(patch, p.x, p.y, &du, &dv);
  const double e = glm::length(du);
  if (!(e > 0.0)) return scaledMetric(0.0, 0.0, glm::length(dv));
  const double shear = glm::dot(du, dv) / e;
  return scaledMetric(e, shear, std::sqrt(std::max(0.0, glm::dot(dv, dv) - shear * shear)));
}

// --- the Delaunay triangulation of the domain samples (Bowyer-Watson, or Lawson's flips) -------

class DomainTriangulation {
 public:
  /// v counter-clockwise; next[k] is the triangle across the edge opposite v[k], -1 on the domain boundary.
  struct Triangle {
    std::array<int, 3> v;
    std::array<int, 3> next;
    bool alive = true;
  };

  /// The four corners (vertices 0..3) split along the diagonal from (0,0) to (255,255): Delaunay
  /// under a diagonal `metric` (the corners are co-circular under it), which insert() keeps.
  explicit DomainTriangulation(const DomainMetric& metric) : metric_(metric) {
    const int g = kSampleGridMax;
    points_ = {{0, 0}, {g, 0}, {g, g}, {0, g}};
    for (const GridPoint& p : points_) mappedPoints_.push_back(mapped(metric_, p));
    triangles_.push_back({{0, 1, 2}, {-1, 1, -1}, true});
    triangles_.push_back({{0, 2, 3}, {-1, -1, 0}, true});
  }

  [[nodiscard]] const Triangle& operator[](int t) const { return triangles_[std::size_t(t)]; }
  [[nodiscard]] int triangleCount() const { return int(triangles_.size()); }
  [[nodiscard]] const GridPoint& point(int v) const { return points_[std::size_t(v)]; }
  /// Whether p lies strictly inside the circumcircle of triangle t under the triangulation's
  /// metric: insert(p) then removes t.
  [[nodiscard]] bool encloses(int t, const GridPoint& p) const {
    const Triangle& tri = triangles_[std::size_t(t)];
    return incircle(mappedPoints_[std::size_t(tri.v[0])], mappedPoints_[std::size_t(tri.v[1])], mappedPoints_[std::size_t(tri.v[2])],
                    mapped(metric_, p)) > 0;
  }
  /// The same under the metric m.
  [[nodiscard]] bool encloses(int t, const GridPoint& p, const DomainMetric& m) const {
    const Triangle& tri = triangles_[std::size_t(t)];
    return incircle(mapped(m, point(tri.v[0])), mapped(m, point(tri.v[1])), mapped(m, point(tri.v[2])), mapped(m, p)) > 0;
  }
  /// > 0 when p lies on the inner side of the line of triangle t's edge opposite v[k], 0 on it.
  [[nodiscard]] std::int64_t side(int t, int k, const GridPoint& p) const {
    const Triangle& tri = triangles_[std::size_t(t)];
    return orient(point(tri.v[std::size_t((k + 1) % 3)]), point(tri.v[std::size_t((k + 2) % 3)]), p);
  }

  /// Lawson's insertion of p (not yet a vertex), which lies in the closed live triangle `at`: splits
  /// `at` in three, or in two with its neighbour when p is on an edge, then flips every edge
  /// opposite p whose far vertex lies strictly inside the circle of p's triangle under `metric`,
  /// where the two triangles form a strictly convex quadrilateral. Under one metric throughout this
  /// is the Delaunay insertion; under a changing one (SampleMetric::Local) it still ends, as each
  /// flip adds an edge at p, and makes only triangles of positive area. The triangles it makes are
  /// [first, triangleCount()), first the value before the call, some of them dead (flipped away).
  void insertFlipping(const GridPoint& p, int at, const DomainMetric& metric) {
    const int vp = addPoint(p);
    std::vector<int> fresh = split(vp, at);
    // each fresh triangle is (p, a, b): the edge to test is a-b, opposite p (next[0])
    while (!fresh.empty()) {
      const int t1 = fresh.back();
      fresh.pop_back();
      const Triangle& tri = triangles_[std::size_t(t1)];
      const int t2 = tri.next[0];
      if (!tri.alive || t2 < 0) continue;
      const int a = tri.v[1], b = tri.v[2], d = apex(t2, a, b);
      if (orient(p, point(a), point(d)) <= 0 || orient(p, point(d), point(b)) <= 0) continue;
      if (incircle(mapped(metric, p), mapped(metric, point(a)), mapped(metric, point(b)), mapped(metric, point(d))) <= 0) continue;
      const std::vector<int> flipped = replace({t1, t2}, {{vp, a, d}, {vp, d, b}});
      fresh.insert(fresh.end(), flipped.begin(), flipped.end());
    }
  }

  /// Adds p (not yet a vertex) starting the point location at the live triangle `start`; the
  /// triangles it creates are [first, triangleCount()) with first the value before the call.
  void insert(const GridPoint& p, int start) {
    const int t0 = locate(p, start);
    collectCavity(p, t0);
    const int vp = addPoint(p);
    const int first = triangleCount();
    for (const Edge& e : boundary_) {
      const int id = triangleCount();
      triangles_.push_back({{e.a, e.b, vp}, {-1, -1, e.outside}, true});
      if (e.outside >= 0) replaceNeighbour(e.outside, e.inside, id);
    }
    // the fan around p: the triangle (a, b, p) meets (b, c, p) across b-p and (z, a, p) across p-a;
    // where p lies on the domain boundary the fan is open and those edges stay -1
    for (int i = first; i < triangleCount(); ++i)
      for (int j = first; j < triangleCount(); ++j)
        if (triangles_[std::size_t(i)].v[1] == triangles_[std::size_t(j)].v[0]) {
          triangles_[std::size_t(i)].next[0] = j;
          triangles_[std::size_t(j)].next[1] = i;
        }
    for (int t : cavity_) triangles_[std::size_t(t)].alive = false;
  }

 private:
  struct Edge {
    int a, b, inside, outside;
  };

  /// The visibility walk: with exact predicates it ends in the triangle holding p (inside or on
  /// its boundary) on any Delaunay triangulation.
  [[nodiscard]] int locate(const GridPoint& p, int t) const {
    for (int steps = 0;; ++steps) {
      const Triangle& tri = triangles_[std::size_t(t)];
      int across = -1;
      for (int i = 0; i < 3 && across < 0; ++i) {
        const int k = (i + steps) % 3;  // rotate the first edge tried: no cycling between two choices
        if (orient(points_[std::size_t(tri.v[(k + 1) % 3])], points_[std::size_t(tri.v[(k + 2) % 3])], p) < 0) across = k;
      }
      if (across < 0) return t;
      t = tri.next[std::size_t(across)];
      if (t < 0) throw std::logic_error("patch sampling: domain point (" + std::to_string(p.x) + ", " + std::to_string(p.y) + ") outside the domain");
    }
  }

  /// The triangles whose circumcircle holds p strictly (connected, star-shaped from p) and their
  /// boundary. A point on an edge is strictly inside both triangles' circles, so an interior edge
  /// through p never bounds the cavity; a domain boundary edge through p is dropped, so no
  /// triangle of zero area is made.
  void collectCavity(const GridPoint& p, int t0) {
    cavity_.assign(1, t0);
    ++stamp_;
    mark_.resize(triangles_.size(), 0);
    mark_[std::size_t(t0)] = stamp_;
    boundary_.clear();
    for (std::size_t i = 0; i < cavity_.size(); ++i) {
      const int t = cavity_[i];
      for (int k = 0; k < 3; ++k) {
        const Triangle& tri = triangles_[std::size_t(t)];
        const int o = tri.next[std::size_t(k)];
        if (o >= 0 && mark_[std::size_t(o)] == stamp_) continue;
        if (o >= 0 && encloses(o, p)) {
          mark_[std::size_t(o)] = stamp_;
          cavity_.push_back(o);
          continue;
        }
        const Edge e{tri.v[std::size_t((k + 1) % 3)], tri.v[std::size_t((k + 2) % 3)], t, o};
        const std::int64_t side = orient(points_[std::size_t(e.a)], points_[std::size_t(e.b)], p);
        if (side == 0 && o < 0) continue;
        if (side <= 0)
          throw std::logic_error("patch sampling: cavity edge not visible from (" + std::to_string(p.x) + ", " + std::to_string(p.y) + ")");
        boundary_.push_back(e);
      }
    }
  }

  int addPoint(const GridPoint& p) {
    points_.push_back(p);
    mappedPoints_.push_back(mapped(metric_, p));
    return int(points_.size()) - 1;
  }

  /// The vertex of triangle t other than a and b.
  [[nodiscard]] int apex(int t, int a, int b) const {
    for (int v : triangles_[std::size_t(t)].v)
      if (v != a && v != b) return v;
    throw std::logic_error("patch sampling: a triangle without a third vertex");
  }

  /// Splits the live triangle `at` at its point vp: in three when vp is inside, else the edge vp
  /// lies on (with the neighbour across it, if any) in two each; the new triangles, vp first.
  std::vector<int> split(int vp, int at) {
    const Triangle t = triangles_[std::size_t(at)];
    const GridPoint& p = point(vp);
    const auto v = [&](int k) { return t.v[std::size_t(k % 3)]; };
    for (int k = 0; k < 3; ++k) {
      if (side(at, k, p) != 0) continue;
      // p on the edge v(k + 1) v(k + 2)
      const int o = t.next[std::size_t(k)];
      if (o < 0) return replace({at}, {{vp, v(k), v(k + 1)}, {vp, v(k + 2), v(k)}});
      const int d = apex(o, v(k + 1), v(k + 2));
      return replace({at, o}, {{vp, v(k), v(k + 1)}, {vp, v(k + 2), v(k)}, {vp, v(k + 1), d}, {vp, d, v(k + 2)}});
    }
    return replace({at}, {{vp, v(0), v(1)}, {vp, v(1), v(2)}, {vp, v(2), v(0)}});
  }

  /// Kills the live triangles `old` and makes `parts` (counter-clockwise, tiling the same region)
  /// in their place, linked to each other and to the old ones' outside neighbours; their ids. An
  /// edge of a part that is neither shared nor an old edge is a piece of a domain boundary edge.
  std::vector<int> replace(const std::vector<int>& old, const std::vector<std::array<int, 3>>& parts) {
    boundary_.clear();
    for (int t : old)
      for (int k = 0; k < 3; ++k) {
        const Triangle& tri = triangles_[std::size_t(t)];
        const int o = tri.next[std::size_t(k)];
        if (std::find(old.begin(), old.end(), o) == old.end())
          boundary_.push_back({tri.v[std::size_t((k + 1) % 3)], tri.v[std::size_t((k + 2) % 3)], t, o});
      }
    for (int t : old) triangles_[std::size_t(t)].alive = false;
    std::vector<int> ids;
    for (const auto& v : parts) {
      ids.push_back(triangleCount());
      triangles_.push_back({v, {-1, -1, -1}, true});
    }
    for (int i : ids)
      for (int k = 0; k < 3; ++k) {
        const int a = triangles_[std::size_t(i)].v[std::size_t((k + 1) % 3)], b = triangles_[std::size_t(i)].v[std::size_t((k + 2) % 3)];
        int& next = triangles_[std::size_t(i)].next[std::size_t(k)];
        for (int j : ids)
          for (int l = 0; l < 3; ++l)
            if (triangles_[std::size_t(j)].v[std::size_t((l + 1) % 3)] == b && triangles_[std::size_t(j)].v[std::size_t((l + 2) % 3)] == a) next = j;
        for (const Edge& e : boundary_)
          if (e.a == a && e.b == b && e.outside >= 0) {
            next = e.outside;
            replaceNeighbour(e.outside, e.inside, i);
          }
      }
    return ids;
  }

  void replaceNeighbour(int t, int from, int to) {
    for (int& n : triangles_[std::size_t(t)].next)
      if (n == from) n = to;
  }

  DomainMetric metric_;                           // insert()'s (a diagonal one)
  std::vector<GridPoint> points_, mappedPoints_;  // per vertex: its grid point, and that under metric_
  std::vector<Triangle> triangles_;
  std::vector<int> cavity_;
  std::vector<Edge> boundary_;
  std::vector<unsigned> mark_;
  unsigned stamp_ = 0;
};

// --- section 3.1: the refinement loop ----------------------------------------------------------

class Presampler {
 public:
  Presampler(const BezierPatch& patch, double d0, std::size_t maxSamples, SampleMetric metric)
      : F_(patch), d0_(d0), maxSamples_(std::max<std::size_t>(maxSamples, 4)), local_(metric == SampleMetric::Local),
        mesh_(metric == SampleMetric::Surface ? patchMetric(patch) : DomainMetric{}),
        taken_(std::size_t(kSampleGridMax + 1) * (kSampleGridMax + 1), false) {
    for (int v = 0; v < 4; ++v) addVertex(mesh_.point(v), 0.0);
    for (int t = 0; t < mesh_.triangleCount(); ++t) bound(t);
  }

  PatchSamples run() {
    for (;;) {
      const double largest = std::max(top(open_), top(stuck_));
      exact_.back() = largest;  // the triangulation is that of samples 0..n until the next insertion
      if (exact_.size() >= maxSamples_ || open_.empty() || top(open_) <= d0_) break;
      const int t = open_.top().second;
      open_.pop();
      GridPoint g;
      int at = t;
      if (!gridSample(t, g, at)) {
        // the 8-bit grid cannot refine this triangle: it stays, and so does its radius
        stuck_.push({radii_[std::size_t(t)], t});
        continue;
      }
      const int first = mesh_.triangleCount();
      if (local_)
        mesh_.insertFlipping(g, at, metrics_[std::size_t(t)]);
      else
        mesh_.insert(g, t);
      if (mesh_[t].alive) throw std::logic_error("patch sampling: an insertion left the triangle it refines");
      addVertex(g, radii_[std::size_t(t)]);
      for (int n = first; n < mesh_.triangleCount(); ++n)
        if (mesh_[n].alive) bound(n);
    }
    return pack();
  }

 private:
  using Queue = std::priority_queue<std::pair<double, int>>;

  static std::size_t index(const GridPoint& g) { return std::size_t(g.y) * (kSampleGridMax + 1) + std::size_t(g.x); }

  void addVertex(const GridPoint& g, double sphereRadius) {
    taken_[index(g)] = true;
    positions_.push_back(F_(domainOf(g)));
    grid_.push_back(g);
    sphere_.push_back(sphereRadius);
    exact_.push_back(exact_.empty() ? 0.0 : exact_.back());
  }

  void bound(int t) {
    const auto& tri = mesh_[t];
    const std::array<glm::dvec2, 3> domain = {domainOf(mesh_.point(tri.v[0])), domainOf(mesh_.point(tri.v[1])),
                                              domainOf(mesh_.point(tri.v[2]))};
    const std::array<glm::dvec3, 3> P = {positions_[std::size_t(tri.v[0])], positions_[std::size_t(tri.v[1])],
                                         positions_[std::size_t(tri.v[2])]};
    const PieceSphere s = boundPiece(F_, domain, P);
    radii_.resize(std::size_t(mesh_.triangleCount()));
    targets_.resize(radii_.size());
    radii_[std::size_t(t)] = s.cover;
    targets_[std::size_t(t)] = s.q;
    if (local_) {
      metrics_.resize(radii_.size());
      metrics_[std::size_t(t)] = localMetric(F_.patch(), s.q);
    }
    open_.push({s.cover, t});
  }

  /// Where triangle t's next sample goes on the 8-bit grid: of the four grid points around its q,
  /// nearest first, the first that is not yet a sample and whose insertion removes t, which is what
  /// refining t means; `at` is the triangle to insert it into. Plain rounding would often land on a
  /// vertex: q is an edge midpoint (cases 2 and 3 of section 3.2) and so a half-integer whenever
  /// that edge spans an odd number of grid steps. False when no candidate qualifies.
  bool gridSample(int t, GridPoint& out, int& at) const {
    const glm::dvec2 q = targets_[std::size_t(t)] * double(kSampleGridMax);
    const int x0 = std::clamp(int(std::floor(q.x)), 0, kSampleGridMax - 1), y0 = std::clamp(int(std::floor(q.y)), 0, kSampleGridMax - 1);
    std::array<GridPoint, 4> around = {GridPoint{x0, y0}, GridPoint{x0 + 1, y0}, GridPoint{x0, y0 + 1}, GridPoint{x0 + 1, y0 + 1}};
    const auto distance = [&](const GridPoint& g) { return glm::dot(glm::dvec2(g) - q, glm::dvec2(g) - q); };
    std::stable_sort(around.begin(), around.end(), [&](const GridPoint& a, const GridPoint& b) { return distance(a) < distance(b); });
    for (const GridPoint& g : around) {
      if (taken_[index(g)]) continue;
      at = local_ ? holder(t, g) : mesh_.encloses(t, g) ? t : -1;  // Bowyer-Watson removes every triangle whose circle holds g
      if (at >= 0) {
        out = g;
        return true;
      }
    }
    return false;
  }

  /// For Lawson's insertion, the triangle holding g (closed) when inserting g there removes t: t
  /// itself; or the neighbour across the one edge of t that g lies beyond, when g is strictly inside
  /// t's circle under t's metric (g is then in the circular segment beyond that edge, so the two
  /// form a strictly convex quadrilateral and the edge flips). -1 when neither.
  [[nodiscard]] int holder(int t, const GridPoint& g) const {
    int beyond = -1;
    for (int k = 0; k < 3; ++k) {
      if (mesh_.side(t, k, g) >= 0) continue;
      if (beyond >= 0) return -1;
      beyond = k;
    }
    if (beyond < 0) return t;
    const int o = mesh_[t].next[std::size_t(beyond)];
    if (o < 0 || !mesh_.encloses(t, g, metrics_[std::size_t(t)])) return -1;
    for (int k = 0; k < 3; ++k)
      if (mesh_.side(o, k, g) < 0) return -1;
    return o;
  }

  /// The largest radius of a live triangle in q (dead ones are dropped lazily); 0 when none.
  double top(Queue& q) const {
    while (!q.empty() && !mesh_[q.top().second].alive) q.pop();
    return q.empty() ? 0.0 : q.top().first;
  }

  PatchSamples pack() const {
    PatchSamples out;
    out.reachedD0 = exact_.back() <= d0_;
    // D_n for n < 3 is D_3; then the suffix maximum: where a sample raised the deviation
    // (section 3.1, Figure 5) the samples up to the one that brings it back are taken together
    std::vector<double> d(exact_);
    for (std::size_t n = 0; n < 3 && n < d.size(); ++n) d[n] = d[3];
    for (std::size_t n = d.size() - 1; n-- > 0;) d[n] = std::max(d[n], d[n + 1]);
    out.radiusScale = std::max(d.front(), *std::max_element(sphere_.begin(), sphere_.end()));
    out.samples.resize(d.size());
    for (std::size_t n = 0; n < d.size(); ++n)
      out.samples[n] = {std::uint8_t(grid_[n].x), std::uint8_t(grid_[n].y), quantiseRadius(d[n], out.radiusScale),
                        quantiseRadius(sphere_[n], out.radiusScale)};
    return out;
  }

  PatchSurface F_;
  double d0_;
  std::size_t maxSamples_;
  bool local_;                        // SampleMetric::Local: Lawson's insertion under metrics_
  DomainTriangulation mesh_;
  std::vector<DomainMetric> metrics_; // per triangle, Local only: localMetric at its q
  std::vector<bool> taken_;           // per grid point: already a sample
  std::vector<glm::dvec3> positions_; // F at each vertex (= sample) of mesh_
  std::vector<GridPoint> grid_;
  std::vector<double> sphere_, exact_;  // per sample: the sphere it refined, D_n unquantised
  std::vector<double> radii_;         // per triangle: what it asks of its corners (PieceSphere::cover)
  std::vector<glm::dvec2> targets_;   // per triangle: q, its next sample before quantisation
  Queue open_, stuck_;                // live triangles that can / cannot be refined
};

}  // namespace

std::uint16_t quantiseRadius(double radius, double scale) {
  if (!(scale > 0.0) || !(radius > 0.0)) return 0;
  double v = std::clamp(std::ceil(radius / scale * kRadiusUnitsMax), 0.0, double(kRadiusUnitsMax));
  // the product in dequantiseRadius may round down: step up until it does not
  while (v < kRadiusUnitsMax && dequantiseRadius(std::uint16_t(v), scale) < radius) v += 1.0;
  return std::uint16_t(v);
}

double dequantiseRadius(std::uint16_t value, double scale) { return double(value) / kRadiusUnitsMax * scale; }

double PatchSamples::prefixRadius(std::size_t n) const {
  if (samples.empty()) return 0.0;
  n = std::clamp<std::size_t>(n, std::min<std::size_t>(4, samples.size()), samples.size());
  return dequantiseRadius(samples[n - 1].prefixRadius, radiusScale);
}

std::size_t PatchSamples::prefixFor(double radius) const {
  if (samples.size() <= 4) return samples.size();
  // the stored radii are non-increasing: the first n >= 4 at or below radius
  const auto first = samples.begin() + 3;
  const auto it = std::partition_point(first, samples.end(), [&](const PackedSample& s) {
    return dequantiseRadius(s.prefixRadius, radiusScale) > radius;
  });
  return it == samples.end() ? samples.size() : std::size_t(it - samples.begin()) + 1;
}

PieceSphere pieceSphere(const BezierPatch& patch, const std::array<glm::dvec2, 3>& domain) {
  const PatchSurface F(patch);
  return boundPiece(F, domain, {F(domain[0]), F(domain[1]), F(domain[2])});
}

PatchSamples presamplePatch(const BezierPatch& patch, double d0, std::size_t maxSamples, SampleMetric metric) {
  validatePatchSet(PatchSet{{patch}});
  return Presampler(patch, d0, maxSamples, metric).run();
}

std::vector<PatchSamples> presamplePatches(const PatchSet& set, const PresampleOptions& options,
                                           const std::function<void(double)>& progress) {
  if (set.patches.empty()) return {};
  validatePatchSet(set);
  const double d0 = options.d0 > 0.0 ? options.d0 : defaultD0(set);
  std::vector<PatchSamples> out(set.patches.size());
  std::mutex progressMutex;
  std::size_t done = 0;
  tbb::parallel_for(std::size_t(0), set.patches.size(), [&](std::size_t k) {
    out[k] = presamplePatch(set.patches[k], d0, options.maxSamplesPerPatch, options.metric);
    if (progress) {
      std::lock_guard<std::mutex> lock(progressMutex);
      progress(double(++done) / double(set.patches.size()));
    }
  });
  return out;
}

double defaultD0(const PatchSet& set) {
  const Bounds b = set.bounds();
  return b.empty() ? 0.0 : kDefaultD0Fraction * glm::length(b.hi - b.lo);
}

double defaultD0(const PatchSet& set, SampleMetric metric) {
  // sample counts grow as 1 / d0^2: the fractions are kDefaultD0Fraction * sqrt(count at it / 129,273)
  const double scale = metric == SampleMetric::Domain ? 1.0 : metric == SampleMetric::Surface ? 0.8564 : 0.7797;
  return scale * defaultD0(set);
}

}  // namespace isopoint
