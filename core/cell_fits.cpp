#include "core/cell_fits.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>

#include <tbb/parallel_for.h>

#include "core/kernel_cpp.h"
#include "core/raycast.h"

namespace isopoint::kernel {
namespace {

// share/shaders/kernel/cell_surface.glsl compiled as C++; its fit provider reads the table.
struct CellSurface {
  vec3 uOrigin, uSpacing;
  ivec3 uDims;
  const CellFitTable* table;

  bool cellFitAt(ivec3 cell, LocalPolynomial& p) const {
    isopoint::LocalPolynomial poly;
    if (!table->fitAt(cell, poly)) return false;
    p.q = poly.q;
    p.n = poly.n;
    p.u = poly.u;
    p.w = poly.w;
    p.coeff = vec4(poly.A, poly.B, poly.C, poly.D);
    return true;
  }

#include "share/shaders/kernel/cell_surface.glsl"
};

}  // namespace
#include "core/kernel_dialect_end.h"
}  // namespace isopoint::kernel

namespace isopoint {

namespace {
constexpr int kBrick = kernel::CELL_BRICK;

bool crossesIso(const Grid& g, int x, int y, int z, double iso) {
  bool below = false, above = false;
  for (int k = 0; k < 8; ++k) {
    const bool b = double(g.at(x + (k & 1), y + ((k >> 1) & 1), z + ((k >> 2) & 1))) < iso;
    below |= b;
    above |= !b;
  }
  return below && above;
}

// A cell of a gradient surface: a corner's feature |grad f|^2 / max^2 passes the threshold.
bool touchesGradientSurface(const PssVolume& v, int x, int y, int z) {
  for (int k = 0; k < 8; ++k) {
    const int i = x + (k & 1), j = y + ((k >> 1) & 1), l = z + ((k >> 2) & 1);
    const glm::dvec3 grad(v.gradient.at(v.grid, i, j, l));
    if (featurePasses(featureAt(v.surface, 0.0, grad, v.maxGradient), v.surface)) return true;
  }
  return false;
}

// One brick's fits, in the order of its cells (x fastest).
struct BrickFits {
  std::vector<std::pair<int, LocalPolynomial>> fits;  // local cell index, polynomial
  std::uint64_t crossing = 0, away = 0;
  std::array<std::uint64_t, kernel::STATUS_COUNT> outcomes{};
  std::array<std::uint64_t, kernel::EVENT_COUNT> events{};
};
}  // namespace

std::size_t CellFitTable::bytes() const {
  return brickBase.size() * sizeof(std::int32_t) + slots.size() * sizeof(std::int32_t) + fits.size() * sizeof(glm::vec4);
}

bool CellFitTable::fitAt(const glm::ivec3& c, LocalPolynomial& poly) const {
  if (c.x < 0 || c.y < 0 || c.z < 0 || c.x >= cells.x || c.y >= cells.y || c.z >= cells.z) return false;
  const glm::ivec3 b = c / kBrick, l = c % kBrick;
  const std::int32_t base = brickBase[(std::size_t(b.z) * bricks.y + b.y) * bricks.x + b.x];
  if (base < 0) return false;
  const std::int32_t s = slots[std::size_t(base) + (l.z * kBrick + l.y) * kBrick + l.x];
  if (s < 0) return false;
  const glm::vec4 *f = &fits[std::size_t(s) * 3];
  poly.q = glm::dvec3(f[0]);
  poly.n = glm::dvec3(f[1]);
  poly.u = glm::dvec3(f[2]);
  poly.w = glm::cross(poly.n, poly.u);
  poly.A = f[0].w;
  poly.B = f[1].w;
  poly.C = f[2].w;
  poly.D = 0.0;
  return true;
}

bool cellSchemeApplies(const PssParams& params, const PssVolume& volume) {
  return params.scheme == PssScheme::Cells && volume.surface.kind == SurfaceKind::Iso && volume.maxGradient > 0.0;
}

double cellTolerance(const PssConstants& c) { return kernel::CELL_TOLERANCE * c.h; }
double cellMaxShift(const PssConstants& c) { return c.fallbackSlack; }

double prefilterShrink(const LocalPolynomial& poly, const glm::dvec3& variance) {
  const glm::dvec3 su = variance * poly.u, sw = variance * poly.w;
  return poly.A * glm::dot(poly.u, su) + poly.B * glm::dot(poly.w, sw) + poly.C * glm::dot(poly.u, sw);
}

CellFitTable buildCellFits(const PssVolume& vol, const PssParams& params, const ProgressFn& progress) {
  const Grid& g = vol.grid;
  CellFitTable t;
  t.cells = glm::max(g.dims - 1, glm::ivec3(0));
  t.bricks = (t.cells + kBrick - 1) / kBrick;
  const std::size_t brickCount = std::size_t(t.bricks.x) * t.bricks.y * t.bricks.z;
  t.brickBase.assign(brickCount, -1);
  if (brickCount == 0 || (vol.surface.kind == SurfaceKind::Gradient && !(vol.maxGradient > 0.0))) return t;
  const bool iso = vol.surface.kind == SurfaceKind::Iso;
  const PssConstants c = pssConstants(params, g);
  const bool prefiltered = vol.prefilterVariance != glm::dvec3(0.0);
  const double maxShrink = kMaxPrefilterShift * g.minSpacing();
  std::vector<BrickFits> perBrick(brickCount);
  // The cells to fit, brick by brick (local index, x fastest).
  std::vector<std::vector<std::uint16_t>> toFit(brickCount);
  tbb::parallel_for(std::size_t(0), brickCount, [&](std::size_t bi) {
    const glm::ivec3 b(int(bi % t.bricks.x), int((bi / t.bricks.x) % t.bricks.y), int(bi / (std::size_t(t.bricks.x) * t.bricks.y)));
    const glm::ivec3 lo = b * kBrick, hi = glm::min(lo + kBrick, t.cells);
    for (int z = lo.z; z < hi.z; ++z)
      for (int y = lo.y; y < hi.y; ++y)
        for (int x = lo.x; x < hi.x; ++x)
          if (iso ? crossesIso(g, x, y, z, vol.surface.iso) : touchesGradientSurface(vol, x, y, z))
            toFit[bi].push_back(std::uint16_t(((z - lo.z) * kBrick + (y - lo.y)) * kBrick + (x - lo.x)));
  });
  // The fits read each crossing edge of their windows in every gather: its crossing is tabled once
  // for the bricks of crossing cells (a cell brick is a voxel brick of the same origin), where the
  // blurred-step crossing costs enough to matter (the 128^3 demo's build 1.7x without the table).
  const bool tableCrossings = iso && c.fitCrossings && c.crossingOrder >= 3;
  EdgeCrossingTable crossings;
  PssVolume fitVol = vol;
  if (tableCrossings) {
    static_assert(EdgeCrossingTable::kBrick == kBrick, "the edge table's bricks are the cell table's");
    // the same bricks in the voxels' brick grid (one more brick along an axis of 8 k + 1 voxels)
    const glm::ivec3 voxelBricks = (g.dims + kBrick - 1) / kBrick;
    std::vector<char> wanted(std::size_t(voxelBricks.x) * voxelBricks.y * voxelBricks.z, 0);
    for (std::size_t bi = 0; bi < brickCount; ++bi) {
      const glm::ivec3 b(int(bi % t.bricks.x), int((bi / t.bricks.x) % t.bricks.y), int(bi / (std::size_t(t.bricks.x) * t.bricks.y)));
      wanted[(std::size_t(b.z) * voxelBricks.y + b.y) * voxelBricks.x + b.x] = !toFit[bi].empty();
    }
    crossings = tabulateEdgeCrossings(vol, params, wanted);
    fitVol.edgeCrossings = &crossings;
  }
  std::atomic<std::size_t> done{0};
  std::mutex progressMutex;
  tbb::parallel_for(std::size_t(0), brickCount, [&](std::size_t bi) {
    const glm::ivec3 lo(int(bi % t.bricks.x) * kBrick, int((bi / t.bricks.x) % t.bricks.y) * kBrick,
                        int(bi / (std::size_t(t.bricks.x) * t.bricks.y)) * kBrick);
    BrickFits& out = perBrick[bi];
    for (std::uint16_t local : toFit[bi]) {
      const int x = lo.x + local % kBrick, y = lo.y + (local / kBrick) % kBrick, z = lo.z + local / (kBrick * kBrick);
      ++out.crossing;
      const glm::dvec3 centreIndex = glm::dvec3(x, y, z) + 0.5;
      const glm::dvec3 centre = g.origin + centreIndex * g.spacing;
      Projection p = pssProject(fitVol, params, c, centre);
      ++out.outcomes[std::size_t(p.status)];
      for (int e = 0; e < kernel::EVENT_COUNT; ++e) out.events[std::size_t(e)] += (p.counts.events >> e) & 1;
      if (p.status != PssStatus::Hit) continue;
      const glm::dvec3 away = glm::abs(g.toIndex(p.point) - centreIndex);
      if (!(std::max(away.x, std::max(away.y, away.z)) <= kMaxCellProjection)) {
        ++out.away;
        continue;
      }
      if (prefiltered) {
        // The shrink is undone along n: q moves by minus the filter's displacement (D keeps the height).
        const double shrink = std::clamp(prefilterShrink(p.poly, vol.prefilterVariance), -maxShrink, maxShrink);
        p.poly.q -= shrink * p.poly.n;
      }
      const glm::ivec3 l = glm::ivec3(x, y, z) - lo;
      out.fits.emplace_back((l.z * kBrick + l.y) * kBrick + l.x, p.poly);
    }
    const std::size_t n = ++done;
    if (progress && (n % 64 == 0 || n == brickCount)) {
      std::lock_guard<std::mutex> lock(progressMutex);
      progress(double(n) / double(brickCount));
    }
  });
  for (std::size_t bi = 0; bi < brickCount; ++bi) {
    const BrickFits& bf = perBrick[bi];
    t.crossingCells += bf.crossing;
    t.projectedAway += bf.away;
    for (int i = 0; i < kernel::STATUS_COUNT; ++i) t.outcomes[std::size_t(i)] += bf.outcomes[std::size_t(i)];
    for (int i = 0; i < kernel::EVENT_COUNT; ++i) t.events[std::size_t(i)] += bf.events[std::size_t(i)];
    if (bf.fits.empty()) continue;
    t.brickBase[bi] = std::int32_t(t.slots.size());
    const std::size_t first = t.slots.size();
    t.slots.resize(first + std::size_t(kBrick) * kBrick * kBrick, -1);
    for (const auto& [local, poly] : bf.fits) {
      t.slots[first + std::size_t(local)] = std::int32_t(t.fits.size() / 3);
      // The frame's origin moved onto the surface: q + D n, where the local height is 0.
      const glm::dvec3 q = poly.q + poly.D * poly.n;
      t.fits.emplace_back(glm::vec3(q), float(poly.A));
      t.fits.emplace_back(glm::vec3(poly.n), float(poly.B));
      t.fits.emplace_back(glm::vec3(poly.u), float(poly.C));
      ++t.fitted;
    }
  }
  return t;
}

bool cellRayHit(const Grid& grid, const CellFitTable& table, const PssConstants& c, const Ray& ray, double tSeed,
                glm::dvec3& hit, glm::dvec3& normal) {
  return cellRayOutcome(grid, table, c, ray, tSeed, hit, normal) == kernel::CELL_HIT;
}

namespace {
kernel::CellSurface cellSurfaceKernel(const Grid& grid, const CellFitTable& table, const PssConstants& c) {
  kernel::CellSurface k;
  k.uOrigin = grid.origin;
  k.uSpacing = grid.spacing;
  k.uDims = grid.dims;
  k.uCellTolerance = cellTolerance(c);
  k.uCellMaxShift = cellMaxShift(c);
  k.table = &table;
  return k;
}
}  // namespace

int cellRayOutcome(const Grid& grid, const CellFitTable& table, const PssConstants& c, const Ray& ray, double tSeed,
                   glm::dvec3& hit, glm::dvec3& normal) {
  return cellSurfaceKernel(grid, table, c).cellSurfaceHit(ray.origin, ray.dir, tSeed, hit, normal);
}

int cellSilhouetteOutcome(const Grid& grid, const CellFitTable& table, const PssConstants& c, const Ray& ray,
                          double tClosest, double across, glm::dvec3& hit, glm::dvec3& normal) {
  return cellSurfaceKernel(grid, table, c).cellSilhouetteHit(ray.origin, ray.dir, tClosest, across, hit, normal);
}

namespace {
// pss_cells.frag writeCellHit: a hit of the fits' blend, its normal the gradient's where asked.
void writeCellHit(HitImage& img, std::size_t id, const PssVolume& vol, const PssParams& params, const Ray& ray,
                  const glm::dvec3& hit, glm::dvec3 normal) {
  if (params.gradientNormals) {
    const glm::dvec3 g = trilinearGradientAt(vol.grid, vol.gradient, hit);
    if (glm::dot(g, g) > 0.0) normal = glm::normalize(g);
    if (glm::dot(normal, ray.dir) > 0.0) normal = -normal;
  }
  img.position[id] = glm::vec4(glm::vec3(hit), 1.0f);
  img.normal[id] = glm::vec4(glm::vec3(normal), 0.0f);
}
}  // namespace

HitImage extractCellsCpu(const PssVolume& vol, const PssParams& params, const CellFitTable& table, const Camera& camera,
                         const BrickOccupancy& occupancy, CellExtractStats& stats) {
  HitImage img = HitImage::empty(camera.width(), camera.height());
  stats = CellExtractStats{};
  const PssConstants c = pssConstants(params, vol.grid);
  const double step = RaycastParams{}.step * vol.grid.minSpacing();  // the march's (the GPU's uStep)
  std::atomic<std::uint64_t> seeded{0}, blended{0}, fallback{0};
  tbb::parallel_for(0, img.height, [&](int y) {
    std::uint64_t rowSeeded = 0, rowBlended = 0, rowFallback = 0;
    for (int x = 0; x < img.width; ++x) {
      const Ray ray = camera.ray(x, y);
      glm::dvec3 p, n;
      RayApproach closest;
      const std::size_t id = std::size_t(y) * img.width + x;
      glm::dvec3 hit, normal, seed, ignored;
      if (!raycastFirstHit(vol.grid, vol.gradient, occupancy, vol.surface.iso, RaycastParams{}, ray, p, n, 1e300, &closest)) {
        // pss_cells.frag: the fits' surface beside the sample nearest the iso-value
        if (!params.fitSilhouettes || !std::isfinite(closest.absValue)) continue;
        const glm::dvec3 g = trilinearGradientAt(vol.grid, vol.gradient, ray.origin + closest.t * ray.dir);
        const double across = glm::dot(g, g) > 0.0 ? closest.absValue / glm::length(g) : 1e30;
        if (cellSilhouetteOutcome(vol.grid, table, c, ray, closest.t, across, hit, normal) != kernel::CELL_HIT) continue;
        ++rowBlended;
        writeCellHit(img, id, vol, params, ray, hit, normal);
        continue;
      }
      ++rowSeeded;
      seed = p;
      bool found = false;
      for (int attempt = 0; attempt < kernel::CELL_SEED_ATTEMPTS; ++attempt) {
        if (attempt > 0 && !raycastFirstHit(vol.grid, vol.gradient, occupancy, vol.surface.iso, RaycastParams{},
                                            Ray{seed + step * ray.dir, ray.dir}, seed, ignored))
          break;
        const int outcome = cellRayOutcome(vol.grid, table, c, ray, glm::dot(seed - ray.origin, ray.dir), hit, normal);
        found = outcome == kernel::CELL_HIT;
        if (outcome != kernel::CELL_NO_FITS) break;
      }
      if (found) {
        ++rowBlended;
        writeCellHit(img, id, vol, params, ray, hit, normal);
      } else if (params.fallback) {
        ++rowFallback;
        img.position[id] = glm::vec4(glm::vec3(p), 1.0f);
        img.normal[id] = glm::vec4(glm::vec3(n), 1.0f);
      }
    }
    seeded += rowSeeded;
    blended += rowBlended;
    fallback += rowFallback;
  });
  stats.seeded = seeded;
  stats.blended = blended;
  stats.fallback = fallback;
  return img;
}

}  // namespace isopoint
