#include "core/pss.h"

#include <array>
#include <cmath>

namespace isopoint {

namespace {

constexpr int kMaxNeighbours = 10 * 10 * 10;  // radius <= 4: (2 radius + 2)^3 with the smooth window

struct Neighbour {
  glm::dvec3 d;  // voxel position relative to the gather origin
  double g;      // feature weight g_j(p_i) times the window w
  double w;      // spatial window weight (1 for the paper's box)
};

struct Neighbourhood {
  std::array<Neighbour, kMaxNeighbours> items;
  int count = 0;
};

glm::dvec3 trilinearGradient(const PssVolume& vol, const glm::dvec3& p) {
  const Grid& grid = vol.grid;
  glm::dvec3 idx = grid.toIndex(p);
  glm::dvec3 g;
  for (int a = 0; a < 3; ++a)
    g[a] = trilinearAt(grid.dims, idx, [&](int i, int j, int k) { return double(vol.gradient[grid.index(i, j, k)][a]); });
  return g;
}

// Feature weight of paper 001, section 4: g1 = exp(-(v - f)^2 / kappa) for iso-surfaces,
// g2 = |grad f|^2 / max |grad f|^2 for gradient surfaces.
double featureWeight(const PssVolume& vol, const PssConstants& c, std::size_t voxel) {
  if (vol.surface.kind == SurfaceKind::Iso) {
    double dv = vol.surface.iso - double(vol.grid.values[voxel]);
    return std::exp(-dv * dv / c.kappa);
  }
  const glm::vec3& g = vol.gradient[voxel];
  return vol.maxGradient > 0 ? double(glm::dot(g, g)) / (vol.maxGradient * vol.maxGradient) : 0.0;
}

// Where a voxel enters the fits: its centre (paper 001), or, for iso-surfaces with projected
// voxels (not in the paper, the default), its first-order projection onto the iso-surface
// p - (f(p) - v) grad f / |grad f|^2, shifted at most one voxel: voxel centres lie in a band
// around the surface and the lattice shows through the fits as terraces; their projections lie on it.
glm::dvec3 fitPoint(const PssVolume& vol, const PssConstants& c, const glm::dvec3& p, std::size_t id) {
  if (!c.projectVoxels || vol.surface.kind != SurfaceKind::Iso) return p;
  glm::dvec3 g(vol.gradient[id]);
  double g2 = glm::dot(g, g);
  if (!(g2 > 0)) return p;
  glm::dvec3 shift = (double(vol.grid.values[id]) - vol.surface.iso) / g2 * g;
  double len = glm::length(shift);
  if (len > c.maxShift) shift *= c.maxShift / len;
  return p - shift;
}

// The neighbours of `centre` (no spatial search, paper 001, section 5.1). The paper's box is the
// (2 radius + 1)^3 voxels around the voxel nearest to the centre; it jumps as the centre crosses a
// voxel boundary, and so do the fits (visible as contour rings in the shading). The smooth window
// (not in the paper, the default) takes every voxel within rho = (radius + 1/2) voxels of the
// centre, measured in voxel indices like the box (so anisotropic grids keep the same count per
// axis), with weight w = (1 - d^2/rho^2)^2, which vanishes where voxels enter or leave.
void gatherNeighbours(const PssVolume& vol, const PssConstants& c, const glm::dvec3& centre, const glm::dvec3& relativeTo,
                      Neighbourhood& nb) {
  const Grid& grid = vol.grid;
  glm::dvec3 idx = grid.toIndex(centre);
  glm::ivec3 lo, hi;
  if (c.windowRadius > 0) {
    lo = glm::ivec3(glm::ceil(idx - c.windowRadius));
    hi = glm::ivec3(glm::floor(idx + c.windowRadius));
  } else {
    glm::ivec3 ci = glm::ivec3(glm::floor(idx + 0.5));
    lo = ci - c.radius;
    hi = ci + c.radius;
  }
  lo = glm::max(lo, glm::ivec3(0));
  hi = glm::min(hi, grid.dims - 1);
  const double invRho2 = c.windowRadius > 0 ? 1.0 / (c.windowRadius * c.windowRadius) : 0.0;
  nb.count = 0;
  for (int z = lo.z; z <= hi.z; ++z)
    for (int y = lo.y; y <= hi.y; ++y)
      for (int x = lo.x; x <= hi.x; ++x) {
        glm::dvec3 p = grid.world(glm::dvec3(x, y, z));
        double w = 1.0;
        if (invRho2 > 0) {
          glm::dvec3 di = glm::dvec3(x, y, z) - idx;
          double u = 1.0 - glm::dot(di, di) * invRho2;
          if (u <= 0) continue;
          w = u * u;
        }
        std::size_t id = grid.index(x, y, z);
        nb.items[nb.count++] = {fitPoint(vol, c, p, id) - relativeTo, w * featureWeight(vol, c, id), w};
      }
}

glm::dmat3 outer(const glm::dvec3& a, const glm::dvec3& b) { return glm::dmat3(a * b.x, a * b.y, a * b.z); }

// An orthonormal pair (u, w) spanning the plane normal to n.
void tangentFrame(const glm::dvec3& n, glm::dvec3& u, glm::dvec3& w) {
  glm::dvec3 a = std::abs(n.x) < 0.6 ? glm::dvec3(1, 0, 0) : (std::abs(n.y) < 0.6 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1));
  u = glm::normalize(glm::cross(n, a));
  w = glm::cross(n, u);
}

// WLS fit of z = A x^2 + B y^2 + C x y + D in the frame (u, w, n) at q, coordinates scaled by
// 1/h for conditioning (paper 001, section 5.1: a 4x4 system). offsets[i] moves neighbour i from
// the gather origin to q; weights[i] are the fit weights.
LocalPolynomial fitPolynomial(const glm::dvec3& q, const glm::dvec3& n, const Neighbourhood& nb, const glm::dvec3& toQ,
                              const double* weights, double h) {
  LocalPolynomial poly;
  poly.q = q;
  poly.n = n;
  tangentFrame(n, poly.u, poly.w);
  double m[4][4] = {}, rhs[4] = {}, x4[4];
  for (int i = 0; i < nb.count; ++i) {
    double wgt = weights[i];
    if (!(wgt > 0)) continue;
    glm::dvec3 d = (nb.items[i].d - toQ) / h;
    double x = glm::dot(d, poly.u), y = glm::dot(d, poly.w), z = glm::dot(d, n);
    double a[4] = {x * x, y * y, x * y, 1.0};
    for (int r = 0; r < 4; ++r) {
      rhs[r] += wgt * a[r] * z;
      for (int s = 0; s < 4; ++s) m[r][s] += wgt * a[r] * a[s];
    }
  }
  (void)solveSymmetric<4>(m, rhs, x4);  // rank-deficient systems get the regularised solution
  poly.A = x4[0] / h;
  poly.B = x4[1] / h;
  poly.C = x4[2] / h;
  poly.D = x4[3] * h;
  return poly;
}

}  // namespace

glm::dvec3 LocalPolynomial::normalAt(double x, double y) const {
  glm::dvec3 local(-(2 * A * x + C * y), -(2 * B * y + C * x), 1.0);
  return glm::normalize(local.x * u + local.y * w + local.z * n);
}

PssConstants pssConstants(const PssParams& p, const Grid& grid) {
  PssConstants c;
  double unit = grid.minSpacing();
  double range = grid.nominalRange() > 0 ? grid.nominalRange() : 1.0;
  c.h = p.h * unit;
  c.b = p.k * c.h;
  c.epsilon = p.epsilon * unit;
  c.kappa = std::max(p.kappa * range * range, 1e-30);
  c.guard = p.guard * unit;
  c.band = p.band * unit;
  c.a1 = p.a1;
  c.a2 = 1.0 - p.a1;
  c.tolT = 1e-3 * c.h;
  c.radius = std::clamp(p.radius, 1, 4);
  c.projectVoxels = p.fitPoints == FitPoints::Projected;
  c.maxShift = unit;
  c.windowRadius = p.window == NeighbourWindow::Smooth ? c.radius + 0.5 : 0.0;
  c.predictorIterations = std::max(p.predictorIterations, 1);
  c.correctorInnerIterations = std::max(p.correctorInnerIterations, 1);
  return c;
}

Projection predictorProject(const PssVolume& vol, const PssConstants& c, const glm::dvec3& r) {
  // c.predictorIterations bounds the t / normal iteration.
  Projection out;
  glm::dvec3 g = trilinearGradient(vol, r);
  double glen = glm::length(g);
  if (!(glen > 1e-9 * vol.maxGradient) || !(vol.maxGradient > 0)) {
    out.status = PssStatus::ZeroGradient;
    return out;
  }
  glm::dvec3 n = g / glen;
  glm::dvec3 q = r;
  double t = 0.0;
  Neighbourhood nb;
  for (int it = 0; it < c.predictorIterations; ++it) {
    ++out.counts.predictor;
    gatherNeighbours(vol, c, q, r, nb);
    double W = 0;
    glm::dvec3 S1(0.0);
    glm::dmat3 S2(0.0);
    for (int i = 0; i < nb.count; ++i) {
      const Neighbour& e = nb.items[i];
      W += e.g;
      S1 += e.g * e.d;
      S2 += e.g * outer(e.d, e.d);
    }
    if (!(W > 1e-12)) {
      out.status = PssStatus::NoWeight;
      return out;
    }
    // Eq. 3 with n fixed: t = sum g <n, p_i - r> / sum g (closed form).
    double tNew = glm::dot(n, S1) / W;
    // Covariance about q = r + t n, expanded from sums relative to r.
    glm::dmat3 cov = S2 - tNew * (outer(S1, n) + outer(n, S1)) + (tNew * tNew * W) * outer(n, n);
    glm::dvec3 nNew = smallestEigenvector(cov, n);
    if (glm::dot(nNew, n) < 0) nNew = -nNew;
    q = r + tNew * n;
    bool settled = std::abs(tNew - t) < c.tolT;
    t = tNew;
    n = nNew;
    if (settled) break;
  }
  gatherNeighbours(vol, c, q, q, nb);
  double weights[kMaxNeighbours];
  double W = 0;
  for (int i = 0; i < nb.count; ++i) W += (weights[i] = nb.items[i].g);
  if (!(W > 1e-12)) {
    out.status = PssStatus::NoWeight;
    return out;
  }
  out.poly = fitPolynomial(q, n, nb, glm::dvec3(0.0), weights, c.h);
  out.point = out.poly.projection();
  out.status = PssStatus::Hit;
  return out;
}

Projection correctorProject(const PssVolume& vol, const PssConstants& c, const Projection& predicted) {
  Projection out;
  out.counts = predicted.counts;
  const glm::dvec3 P = predicted.point;
  glm::dvec3 n = predicted.poly.n;
  Neighbourhood nb;
  gatherNeighbours(vol, c, P, P, nb);
  const double invH2 = 1.0 / (c.h * c.h);
  double sqLen[kMaxNeighbours];
  for (int i = 0; i < nb.count; ++i) sqLen[i] = glm::dot(nb.items[i].d, nb.items[i].d);
  // Eq. 4: E(t) = sum Q_i(t) (<n, p_i - P> - t)^2 with Q_i = a1 g_i + a2 exp(-|p_i - (P + t n)|^2 / h^2).
  auto energy = [&](double t, double& dE) {
    double E = 0.0;
    dE = 0.0;
    for (int i = 0; i < nb.count; ++i) {
      double delta = glm::dot(n, nb.items[i].d);
      double e = delta - t;
      double g3 = std::exp(-(sqLen[i] - 2 * t * delta + t * t) * invH2);
      double Q = c.a1 * nb.items[i].g + c.a2 * nb.items[i].w * g3;
      double dQ = c.a2 * nb.items[i].w * g3 * 2.0 * e * invH2;
      E += Q * e * e;
      dE += dQ * e * e - 2.0 * Q * e;
    }
    return E;
  };
  double t = 0.0;
  for (int it = 0; it < c.correctorInnerIterations; ++it) {
    Minimum1D m = brentWithDerivative(energy, -c.b, c.b, std::clamp(t, -c.b, c.b), 1e-4 * c.h, kBrentIterations);
    ++out.counts.corrector;
    out.counts.brentEvaluations += m.evaluations;
    double tNew = m.x;
    glm::dmat3 cov(0.0);
    double W = 0.0;
    for (int i = 0; i < nb.count; ++i) {
      double delta = glm::dot(n, nb.items[i].d);
      double Q = c.a1 * nb.items[i].g + c.a2 * nb.items[i].w * std::exp(-(sqLen[i] - 2 * tNew * delta + tNew * tNew) * invH2);
      cov += Q * outer(nb.items[i].d, nb.items[i].d);  // covariance about P(r), as Amenta & Kil
      W += Q;
    }
    if (!(W > 1e-12)) {
      out.status = PssStatus::NoWeight;
      return out;
    }
    glm::dvec3 nNew = smallestEigenvector(cov, n);
    if (glm::dot(nNew, n) < 0) nNew = -nNew;
    bool settled = std::abs(tNew - t) < c.tolT;
    t = tNew;
    n = nNew;
    if (settled) break;
  }
  glm::dvec3 q = P + t * n;
  double weights[kMaxNeighbours];
  for (int i = 0; i < nb.count; ++i) {
    glm::dvec3 dq = nb.items[i].d - t * n;
    weights[i] = c.a1 * nb.items[i].g + c.a2 * nb.items[i].w * std::exp(-glm::dot(dq, dq) * invH2);
  }
  out.poly = fitPolynomial(q, n, nb, t * n, weights, c.h);
  out.point = out.poly.projection();
  out.status = PssStatus::Hit;
  return out;
}

void IterationCounts::takeMax(const IterationCounts& o) {
  predictor = std::max(predictor, o.predictor);
  corrector = std::max(corrector, o.corrector);
  brentEvaluations = std::max(brentEvaluations, o.brentEvaluations);
}

Projection pssProject(const PssVolume& vol, const PssParams& params, const PssConstants& c, const glm::dvec3& r) {
  Projection p = predictorProject(vol, c, r);
  if (params.method == PssMethod::Predictor || p.status != PssStatus::Hit) return p;
  for (int i = 0; i < params.correctorIterations && p.status == PssStatus::Hit; ++i) p = correctorProject(vol, c, p);
  return p;
}

bool intersectRayPolynomial(const LocalPolynomial& poly, const glm::dvec3& r, const glm::dvec3& dir, double& s) {
  glm::dvec3 o = r - poly.q;
  double x0 = glm::dot(o, poly.u), y0 = glm::dot(o, poly.w), z0 = glm::dot(o, poly.n);
  double dx = glm::dot(dir, poly.u), dy = glm::dot(dir, poly.w), dz = glm::dot(dir, poly.n);
  double a2 = poly.A * dx * dx + poly.B * dy * dy + poly.C * dx * dy;
  double a1 = 2 * poly.A * x0 * dx + 2 * poly.B * y0 * dy + poly.C * (x0 * dy + y0 * dx) - dz;
  double a0 = poly.A * x0 * x0 + poly.B * y0 * y0 + poly.C * x0 * y0 + poly.D - z0;
  if (std::abs(a2) <= 1e-12 * (std::abs(a1) + 1e-30)) {
    if (!(std::abs(a1) > 1e-30)) return false;
    s = -a0 / a1;
    return std::isfinite(s);
  }
  double disc = a1 * a1 - 4 * a2 * a0;
  if (disc < 0) return false;
  double qq = -0.5 * (a1 + std::copysign(std::sqrt(disc), a1));
  double s1 = qq / a2;
  double s2 = qq != 0 ? a0 / qq : s1;
  s = std::abs(s1) < std::abs(s2) ? s1 : s2;
  return std::isfinite(s);
}

RayStep pssRayStep(const PssVolume& vol, const PssParams& params, const PssConstants& c, const glm::dvec3& r0,
                   const glm::dvec3& dir) {
  RayStep out;
  glm::dvec3 r = r0;
  for (int attempt = 0; attempt <= params.reintersections; ++attempt) {
    Projection p = pssProject(vol, params, c, r);
    out.worst.takeMax(p.counts);
    if (p.status != PssStatus::Hit) {
      out.status = p.status;
      return out;
    }
    ++out.projections;
    if (glm::length(p.point - r) <= c.epsilon) {
      // Consistency guard (not in paper 001): a fit through a few noise voxels in empty space can
      // pass epsilon; require the volume itself to agree that r is near the surface.
      glm::dvec3 g = trilinearGradient(vol, r);
      bool consistent;
      if (vol.surface.kind == SurfaceKind::Iso) {
        double dv = std::abs(vol.grid.trilinear(r) - vol.surface.iso);
        consistent = dv <= c.guard * glm::length(g);
      } else {
        consistent = featureAt(vol.surface, 0.0, g, vol.maxGradient) >= 0.5 * vol.surface.threshold;
      }
      if (!consistent) {
        out.status = PssStatus::GuardRejected;
        return out;
      }
      // Polish (not in paper 001): the accepted r lies on a slice, and a fit depends a little on
      // where its start point was, so hits and normals taken at r follow the slice phase (contour
      // rings in the shading). Move r onto the ray-polynomial intersection and fit once more there.
      double sPolish;
      if (params.polish && intersectRayPolynomial(p.poly, r, dir, sPolish) && std::abs(sPolish) <= c.epsilon) {
        Projection again = pssProject(vol, params, c, r + sPolish * dir);
        out.worst.takeMax(again.counts);
        if (again.status == PssStatus::Hit) {
          ++out.projections;
          r += sPolish * dir;
          p = again;
        }
      }
      glm::dvec3 o = r - p.poly.q;
      glm::dvec3 nrm = p.poly.normalAt(glm::dot(o, p.poly.u), glm::dot(o, p.poly.w));
      out.status = PssStatus::Hit;
      out.hit = r;
      out.normal = glm::dot(nrm, dir) > 0 ? -nrm : nrm;
      return out;
    }
    double s;
    if (!intersectRayPolynomial(p.poly, r, dir, s)) {
      out.status = PssStatus::NoIntersection;
      return out;
    }
    if (std::abs(s) > c.b) {
      out.status = PssStatus::LeftBall;
      return out;
    }
    r += s * dir;
  }
  out.status = PssStatus::Exhausted;
  return out;
}

}  // namespace isopoint
