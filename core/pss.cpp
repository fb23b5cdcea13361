#include "core/pss.h"

#include <cmath>

#include <tbb/parallel_for.h>

#include "core/kernel_cpp.h"

namespace isopoint::kernel {
namespace {

// share/shaders/kernel/pss_lattice.glsl compiled as C++: the shader's globals and uniforms become
// members, so one instance is one fragment's state. The lattice provider it needs is the grid
// and its Sobel gradient in double.
struct LatticePss {
  ivec3 uDims;
  vec3 uOrigin, uSpacing;
  real uMaxGradient;
  bool kSurfaceGradient, kMethodCorrector;
  const Grid* grid;
  GradientView gradient;
  const EdgeCrossingTable* crossings = nullptr;

  real tabledEdgeCrossing(ivec3 v, int axis) const { return crossings ? crossings->at(v, axis) : -1.0; }

  vec4 latticeTexel(ivec3 v) const {
    std::size_t id = grid->index(v.x, v.y, v.z);
    return vec4(double(grid->values[id]), glm::dvec3(gradient.at(*grid, v.x, v.y, v.z)));
  }

  // Trilinear value and gradient, clamped at the border (as the GPU's CLAMP_TO_EDGE texture).
  vec4 latticeSample(vec3 p) const {
    const glm::dvec3 idx = glm::clamp(grid->toIndex(p), glm::dvec3(0.0), glm::dvec3(uDims - 1));
    const glm::ivec3 i0 = glm::min(glm::ivec3(glm::floor(idx)), glm::max(uDims - 2, glm::ivec3(0)));
    const glm::dvec3 f = idx - glm::dvec3(i0);
    const glm::ivec3 i1 = glm::min(i0 + 1, uDims - 1);
    vec4 out(0.0);
    for (int dz = 0; dz < 2; ++dz)
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          double w = (dx ? f.x : 1 - f.x) * (dy ? f.y : 1 - f.y) * (dz ? f.z : 1 - f.z);
          if (w == 0.0) continue;
          out += w * latticeTexel(ivec3(dx ? i1.x : i0.x, dy ? i1.y : i0.y, dz ? i1.z : i0.z));
        }
    return out;
  }

#include "share/shaders/kernel/pss_lattice.glsl"
};

using KernelCounts = LatticePss::KernelCounts;
using RayStepResult = LatticePss::RayStepResult;

LatticePss makeKernel(const PssVolume& vol, const PssParams& p, const PssConstants& c) {
  LatticePss k;
  k.grid = &vol.grid;
  k.gradient = vol.gradient;
  k.uDims = vol.grid.dims;
  k.uOrigin = vol.grid.origin;
  k.uSpacing = vol.grid.spacing;
  k.uMaxGradient = vol.maxGradient;
  k.crossings = vol.edgeCrossings;
  k.kSurfaceGradient = vol.surface.kind == SurfaceKind::Gradient;
  k.kMethodCorrector = p.method == PssMethod::PredictorCorrector;
  k.uIso = vol.surface.iso;
  k.uThreshold = vol.surface.threshold;
  k.uKappa = c.kappa;
  k.uH = c.h;
  k.uB = c.b;
  k.uEpsilon = c.epsilon;
  k.uGuard = c.guard;
  k.uBand = c.band;
  k.uA1 = c.a1;
  k.uWindowAxes = c.windowAxes;
  k.uMaxShift = c.maxShift;
  k.uBoxHalf = c.boxHalf;
  k.uProjectVoxels = c.projectVoxels ? 1 : 0;
  k.uFitCrossings = c.fitCrossings ? 1 : 0;
  k.uCrossingErrorScale = c.crossingErrorScale;
  k.uCrossingOrder = c.crossingOrder;
  k.uPredictorIterations = c.predictorIterations;
  k.uCorrectorIterations = std::max(p.correctorIterations, 0);
  k.uCorrectorInnerIterations = c.correctorInnerIterations;
  k.uReintersections = std::max(p.reintersections, 0);
  k.uPolish = p.polish ? 1 : 0;
  k.nbCount = 0;
  k.kernelWork = 0;
  return k;
}

}  // namespace
}  // namespace isopoint::kernel
#include "core/kernel_dialect_end.h"

namespace isopoint {

namespace {

LocalPolynomial fromKernel(const kernel::LocalPolynomial& k) {
  LocalPolynomial p;
  p.q = k.q;
  p.u = k.u;
  p.w = k.w;
  p.n = k.n;
  p.A = k.coeff.x;
  p.B = k.coeff.y;
  p.C = k.coeff.z;
  p.D = k.coeff.w;
  return p;
}

kernel::LocalPolynomial toKernel(const LocalPolynomial& p) {
  kernel::LocalPolynomial k;
  k.q = p.q;
  k.u = p.u;
  k.w = p.w;
  k.n = p.n;
  k.coeff = glm::dvec4(p.A, p.B, p.C, p.D);
  return k;
}

IterationCounts fromKernel(const kernel::KernelCounts& k) {
  IterationCounts c;
  c.predictor = k.predictor;
  c.corrector = k.corrector;
  c.brentEvaluations = k.brentEvaluations;
  c.events = k.events;
  return c;
}

Projection projection(int status, const kernel::LocalPolynomial& poly, const kernel::KernelCounts& counts) {
  Projection out;
  out.status = PssStatus(status);
  out.poly = fromKernel(poly);
  out.point = out.poly.projection();
  out.counts = fromKernel(counts);
  return out;
}

// The parameters a bare projection runs with (the ray logic's bounds come from PssParams).
PssParams paramsFor(const PssConstants& c, PssMethod method) {
  PssParams p;
  p.method = method;
  p.predictorIterations = c.predictorIterations;
  p.correctorInnerIterations = c.correctorInnerIterations;
  p.correctorIterations = 1;
  return p;
}

}  // namespace

glm::dvec3 LocalPolynomial::normalAt(double x, double y) const { return kernel::polynomialNormalAt(toKernel(*this), x, y); }

const char* fitPointsName(FitPoints f) {
  switch (f) {
    case FitPoints::Centres: return "centres";
    case FitPoints::Projected: return "projected";
    case FitPoints::Crossings: return "crossings";
  }
  return "crossings";
}

int resolvedCrossingOrder(const PssParams& p) {
  if (p.crossingOrder > 0) return std::clamp(p.crossingOrder, 1, 4);
  return p.scheme == PssScheme::Slices ? 3 : 4;
}

PssConstants pssConstants(const PssParams& p, const Grid& grid) {
  PssConstants c;
  const glm::dvec3 s = grid.spacing;
  double unit = grid.minSpacing();
  if (p.lengthUnit == PssParams::LengthUnit::MeanSpacing) unit = std::cbrt(s.x * s.y * s.z);
  if (p.lengthUnit == PssParams::LengthUnit::MaxSpacing) unit = std::max(s.x, std::max(s.y, s.z));
  c.lengthUnit = unit;
  double range = grid.nominalRange() > 0 ? grid.nominalRange() : 1.0;
  c.h = p.h * unit;
  c.b = p.k * c.h;
  c.epsilon = p.epsilon * unit;
  c.kappa = std::max(p.kappa * range * range, 1e-30);
  c.guard = p.guard * unit;
  c.band = p.band * unit;
  c.a1 = p.a1;
  c.a2 = 1.0 - p.a1;
  c.radius = std::clamp(p.radius, 1, kernel::PSS_MAX_RADIUS);
  c.projectVoxels = p.fitPoints == FitPoints::Projected;
  c.fitCrossings = p.fitPoints == FitPoints::Crossings;
  c.crossingErrorScale = std::max(p.crossingError, 0.0) * grid.minSpacing();
  c.crossingOrder = resolvedCrossingOrder(p);
  c.fallbackSlack = std::max(c.b, unit);
  c.maxShift = unit;
  // The window's semi-axes in mm: (r + 1/2) length units, and never under r + 1/2 voxels along an
  // axis coarser than the unit (so a coarse axis keeps neighbours on both sides of the surface),
  // at most PSS_MAX_RADIUS + 1/2 voxels along any axis (the neighbour arrays hold
  // (2 PSS_MAX_RADIUS + 2)^3 voxels).
  glm::dvec3 axes;
  for (int a = 0; a < 3; ++a)
    axes[a] = std::min((c.radius + 0.5) * std::max(s[a], unit), (kernel::PSS_MAX_RADIUS + 0.5) * s[a]);
  c.windowAxes = p.window == NeighbourWindow::Smooth ? axes : glm::dvec3(0.0);
  c.neighbourRadius = 1;
  for (int a = 0; a < 3; ++a) {
    c.boxHalf[a] = std::clamp(int(std::lround(axes[a] / s[a] - 0.5)), 1, kernel::PSS_MAX_RADIUS);
    c.neighbourRadius = std::max(c.neighbourRadius, std::clamp(int(std::ceil(axes[a] / s[a] - 0.5)), 1, kernel::PSS_MAX_RADIUS));
  }
  c.predictorIterations = std::max(p.predictorIterations, 1);
  c.correctorInnerIterations = std::max(p.correctorInnerIterations, 1);
  return c;
}

Projection predictorProject(const PssVolume& vol, const PssConstants& c, const glm::dvec3& r) {
  kernel::LatticePss k = kernel::makeKernel(vol, paramsFor(c, PssMethod::Predictor), c);
  kernel::LocalPolynomial poly;
  kernel::KernelCounts counts;
  k.countsInit(counts);
  int status = k.predictorProject(r, poly, counts);
  return projection(status, poly, counts);
}

Projection correctorProject(const PssVolume& vol, const PssConstants& c, const Projection& predicted) {
  kernel::LatticePss k = kernel::makeKernel(vol, paramsFor(c, PssMethod::PredictorCorrector), c);
  // The corrector starts from P = predicted.point with the predicted normal.
  kernel::LocalPolynomial poly = toKernel(predicted.poly);
  poly.q = predicted.point;
  poly.coeff.w = 0.0;
  kernel::KernelCounts counts;
  k.countsInit(counts);
  int status = k.correctorProject(poly, counts);
  Projection out = projection(status, poly, counts);
  IterationCounts before = predicted.counts;
  out.counts.predictor = before.predictor;
  out.counts.corrector += before.corrector;
  out.counts.brentEvaluations += before.brentEvaluations;
  out.counts.events |= before.events;
  return out;
}

void IterationCounts::takeMax(const IterationCounts& o) {
  predictor = std::max(predictor, o.predictor);
  corrector = std::max(corrector, o.corrector);
  brentEvaluations = std::max(brentEvaluations, o.brentEvaluations);
  events |= o.events;
}

Projection pssProject(const PssVolume& vol, const PssParams& params, const PssConstants& c, const glm::dvec3& r) {
  kernel::LatticePss k = kernel::makeKernel(vol, params, c);
  kernel::LocalPolynomial poly;
  kernel::KernelCounts counts;
  k.countsInit(counts);
  int status = k.pssProject(r, poly, counts);
  return projection(status, poly, counts);
}

bool intersectRayPolynomial(const LocalPolynomial& poly, const glm::dvec3& r, const glm::dvec3& dir, double& s) {
  return kernel::intersectRayPolynomial(toKernel(poly), r, dir, s);
}

bool isCandidate(const PssVolume& vol, const PssConstants& c, const glm::dvec3& r) {
  return kernel::makeKernel(vol, PssParams{}, c).pssIsCandidate(r);
}

RayStep pssRayStep(const PssVolume& vol, const PssParams& params, const PssConstants& c, const glm::dvec3& r,
                   const glm::dvec3& dir) {
  kernel::LatticePss k = kernel::makeKernel(vol, params, c);
  kernel::RayStepResult res = k.pssRayStep(r, dir);
  RayStep out;
  out.status = PssStatus(res.status);
  out.hit = res.hit;
  out.normal = res.normal;
  out.projections = res.projections;
  out.worst = fromKernel(res.worst);
  return out;
}

EdgeCrossingTable tabulateEdgeCrossings(const PssVolume& vol, const PssParams& params, const std::vector<char>& wanted) {
  constexpr int B = EdgeCrossingTable::kBrick;
  const Grid& g = vol.grid;
  EdgeCrossingTable table;
  table.dims = g.dims;
  table.bricks = (g.dims + B - 1) / B;
  const std::size_t brickCount = std::size_t(table.bricks.x) * table.bricks.y * table.bricks.z;
  table.brickBase.assign(brickCount, -1);
  std::vector<std::size_t> tabled;
  for (std::size_t b = 0; b < brickCount && b < wanted.size(); ++b)
    if (wanted[b]) {
      table.brickBase[b] = std::int32_t(tabled.size() * B * B * B * 3);
      tabled.push_back(b);
    }
  table.t.assign(tabled.size() * B * B * B * 3, -1.0f);
  const PssConstants c = pssConstants(params, g);
  const double iso = vol.surface.iso;
  tbb::parallel_for(std::size_t(0), tabled.size(), [&](std::size_t i) {
    // its own kernel: the table is not read while it is made
    PssVolume plain = vol;
    plain.edgeCrossings = nullptr;
    kernel::LatticePss k = kernel::makeKernel(plain, params, c);
    const std::size_t b = tabled[i];
    const glm::ivec3 lo = B * glm::ivec3(int(b % table.bricks.x), int((b / table.bricks.x) % table.bricks.y),
                                         int(b / (std::size_t(table.bricks.x) * table.bricks.y)));
    float* out = &table.t[std::size_t(table.brickBase[b])];
    for (int z = 0; z < B; ++z)
      for (int y = 0; y < B; ++y)
        for (int x = 0; x < B; ++x) {
          const glm::ivec3 v = lo + glm::ivec3(x, y, z);
          if (glm::any(glm::greaterThanEqual(v, g.dims))) continue;
          const double f0 = g.at(v.x, v.y, v.z);
          for (int axis = 0; axis < 3; ++axis) {
            glm::ivec3 v1 = v;
            v1[axis] += 1;
            if (v1[axis] >= g.dims[axis]) continue;
            const double f1 = g.at(v1.x, v1.y, v1.z);
            if ((f0 < iso) == (f1 < iso)) continue;
            out[((z * B + y) * B + x) * 3 + axis] = float(k.edgeCrossingParameter(v, axis, f0, f1));
          }
        }
  });
  return table;
}

}  // namespace isopoint
