#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/metrics.h"
#include "core/occupancy.h"
#include "core/ray_extract.h"
#include "core/raycast.h"
#include "core/shapes.h"
#include "test_support.h"
#include "volumes/load.h"

using namespace isopoint;

TEST(BrickOccupancy, SphereOccupiesOnlyBricksNearItsSurface) {
  test::VolumeFixture fx(makeSynthetic("synthetic:sphere,n=64"), 0.5);
  BrickOccupancy occ(fx.grid, fx.gradient, fx.surface, fx.maxGradient);
  EXPECT_EQ(occ.brickDims(), glm::ivec3(8));
  EXPECT_GT(occ.occupiedCount(), 0u);
  EXPECT_LT(occ.occupiedCount(), occ.brickCount() / 2);
  EXPECT_FALSE(occ.occupiedAt(glm::dvec3(31.5)));             // centre: value 1, far from 0.5
  EXPECT_FALSE(occ.occupiedAt(glm::dvec3(1.0)));              // corner: value 0
  EXPECT_TRUE(occ.occupiedAt(glm::dvec3(31.5 + 21.0, 31.5, 31.5)));  // on the surface (R = 21.3)
  EXPECT_FALSE(occ.occupiedAt(glm::dvec3(-1.0, 5, 5)));       // outside the box
}

namespace {

// Brute force over every brick's voxels, as the constructor scanned them before it ran in parallel.
std::vector<std::uint8_t> referenceFlags(const Grid& grid, const std::vector<glm::vec3>& gradient,
                                         const SurfaceSpec& surface, double maxGradient, int size) {
  const glm::ivec3 dims = grid.dims;
  const glm::ivec3 bricks = (glm::max(dims - 1, glm::ivec3(1)) + size - 1) / size;
  std::vector<std::uint8_t> flags;
  const double inv = maxGradient > 0 ? 1.0 / (maxGradient * maxGradient) : 0.0;
  for (int bz = 0; bz < bricks.z; ++bz)
    for (int by = 0; by < bricks.y; ++by)
      for (int bx = 0; bx < bricks.x; ++bx) {
        const glm::ivec3 lo = glm::ivec3(bx, by, bz) * size;
        const glm::ivec3 hi = glm::min(lo + size, dims - 1);
        double vmin = INFINITY, vmax = -INFINITY, fmax = 0.0;
        for (int k = lo.z; k <= hi.z; ++k)
          for (int j = lo.y; j <= hi.y; ++j)
            for (int i = lo.x; i <= hi.x; ++i) {
              const std::size_t id = grid.index(i, j, k);
              vmin = std::min(vmin, double(grid.values[id]));
              vmax = std::max(vmax, double(grid.values[id]));
              fmax = std::max(fmax, double(glm::dot(gradient[id], gradient[id])) * inv);
            }
        flags.push_back(surface.kind == SurfaceKind::Iso
                            ? (vmin <= surface.iso + surface.threshold && vmax >= surface.iso - surface.threshold)
                            : fmax >= surface.threshold);
      }
  return flags;
}

}  // namespace

TEST(BrickOccupancy, FlagsEqualABruteForcePerBrickReference) {
  std::size_t mixed = 0;
  const glm::ivec3 sizes[] = {{37, 41, 23}, {17, 9, 33}, {1, 7, 5}, {2, 2, 2}, {1, 1, 1}, {70, 3, 40}};
  unsigned seed = 11;
  for (const glm::ivec3& dims : sizes) {
    // Smooth values with a little noise, so bricks far from the iso are empty and others are not.
    std::mt19937 rng(seed++);
    std::uniform_real_distribution<double> u(-0.05, 0.05);
    Grid g = test::gridFrom(dims, glm::dvec3(0.7, 1.3, 2.9), [&](const glm::dvec3& p) {
      return 0.5 + 0.4 * std::sin(0.25 * p.x + 0.1 * p.y) * std::cos(0.15 * p.z) + u(rng);
    });
    const std::vector<glm::vec3> gradient = sobelGradient(g);
    const double maxGradient = maxGradientNorm(gradient);
    for (int brick : {8, 4, 3, 1})
      for (const SurfaceSpec& s : {SurfaceSpec{SurfaceKind::Iso, 0.5, 0.02}, SurfaceSpec{SurfaceKind::Iso, 0.8, 0.05},
                                   SurfaceSpec{SurfaceKind::Gradient, 0, 0.3}, SurfaceSpec{SurfaceKind::Gradient, 0, 0.8}}) {
        const BrickOccupancy occ(g, gradient, s, maxGradient, brick);
        const std::vector<std::uint8_t> want = referenceFlags(g, gradient, s, maxGradient, brick);
        ASSERT_EQ(occ.flags(), want) << dims.x << "x" << dims.y << "x" << dims.z << " brick " << brick;
        if (occ.occupiedCount() > 0 && occ.occupiedCount() < occ.brickCount()) ++mixed;
      }
  }
  EXPECT_GT(mixed, 40u);  // the comparison is not between all-empty or all-full grids
  // A flat grid has no gradient: the gradient surface is empty unless the threshold is 0.
  Grid flat = test::gridFrom({9, 9, 9}, glm::dvec3(1.0), [](const glm::dvec3&) { return 0.25; });
  const std::vector<glm::vec3> zero = sobelGradient(flat);
  for (double t : {0.0, 0.5}) {
    const SurfaceSpec s{SurfaceKind::Gradient, 0, t};
    EXPECT_EQ(BrickOccupancy(flat, zero, s, 0.0, 4).flags(), referenceFlags(flat, zero, s, 0.0, 4)) << t;
  }
}

TEST(BrickOccupancy, EveryCandidatePointLiesInAnOccupiedBrick) {
  // The property the slice passes rely on: a point whose trilinear value passes the threshold is
  // never in a skipped brick.
  test::VolumeFixture fx(makeSynthetic("synthetic:torus,n=48,noise=0.05"), 0.5);
  BrickOccupancy occ(fx.grid, fx.gradient, fx.surface, fx.maxGradient, 4);
  int checked = 0;
  for (double z = 0; z <= 47; z += 0.37)
    for (double y = 0; y <= 47; y += 0.53)
      for (double x = 0; x <= 47; x += 0.71) {
        glm::dvec3 p(x, y, z);
        if (!featurePasses(featureAt(fx.surface, fx.grid.trilinear(p), {}, fx.maxGradient), fx.surface)) continue;
        ++checked;
        ASSERT_TRUE(occ.occupiedAt(p)) << x << "," << y << "," << z;
      }
  EXPECT_GT(checked, 1000);
}

TEST(SliceTriangles, AreFrontToBackAndInsideTheBox) {
  test::VolumeFixture fx(makeSynthetic("synthetic:sphere,n=32"), 0.5);
  BrickOccupancy occ(fx.grid, fx.gradient, fx.surface, fx.maxGradient);
  Camera cam(CameraSpec{}, fx.grid.boxMin(), fx.grid.boxMax(), 64, 64);
  SlicePlan plan = makeSlicePlan(cam, fx.grid, 0.75);
  EXPECT_GT(plan.count, 40);
  std::vector<glm::vec3> tris = sliceTriangles(plan, occ);
  ASSERT_FALSE(tris.empty());
  ASSERT_EQ(tris.size() % 3, 0u);
  double last = -1e30;
  for (const glm::vec3& v : tris) {
    double d = cam.depth(glm::dvec3(v));
    EXPECT_GE(d, last - 0.75 * 0.51);  // never more than half a slice back
    last = std::max(last, d);
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(v[a], -1e-4);
      EXPECT_LE(v[a], 31.0 + 1e-4);
    }
  }
}

TEST(Camera, CentreRayLooksAtTheVolumeCentre) {
  Camera cam(CameraSpec{45, 30, 3, 30, false}, glm::dvec3(0), glm::dvec3(10, 20, 30), 101, 51);
  Ray r = cam.ray(50, 25);
  glm::dvec3 centre(5, 10, 15);
  glm::dvec3 toCentre = glm::normalize(centre - r.origin);
  EXPECT_NEAR(glm::dot(toCentre, r.dir), 1.0, 1e-9);
  EXPECT_NEAR(glm::length(cam.eye() - centre), 3 * 0.5 * glm::length(glm::dvec3(10, 20, 30)), 1e-9);
  // Elevation 30 degrees above the xy plane; the top edge of the frame is half the 30 degree
  // vertical field of view above the centre ray.
  EXPECT_NEAR(cam.eye().z - centre.z, glm::length(cam.eye() - centre) * 0.5, 1e-9);
  EXPECT_NEAR(std::acos(glm::dot(cam.ray(50, -0.5).dir, r.dir)) * 180 / M_PI, 15.0, 1e-9);
  CameraSpec ortho;
  ortho.ortho = true;
  Camera o(ortho, glm::dvec3(0), glm::dvec3(10), 8, 8);
  EXPECT_EQ(o.ray(0, 0).dir, o.ray(7, 7).dir);
  // Parallel rays from a frame of the perspective framing's height at the centre's distance:
  // 2 d tan(15 deg), d = 3 radii; pixel centres 0 and 7 of 8 are 7/8 of it apart on each axis.
  const double frame = 2 * 3 * 0.5 * glm::length(glm::dvec3(10)) * std::tan(15 * M_PI / 180);
  EXPECT_NEAR(glm::length(o.ray(7, 7).origin - o.ray(0, 0).origin), std::sqrt(2.0) * 7.0 / 8.0 * frame, 1e-9);
}

TEST(Raycast, BinomialSmoothKeepsConstantsAndSoftensSteps) {
  Grid g = test::gridFrom({6, 6, 6}, glm::dvec3(1.0), [](const glm::dvec3& p) { return p.x < 2.5 ? 0.0 : 1.0; });
  Grid s = binomialSmooth(g);
  EXPECT_FLOAT_EQ(s.at(0, 3, 3), 0.0f);
  EXPECT_FLOAT_EQ(s.at(2, 3, 3), 0.25f);
  EXPECT_FLOAT_EQ(s.at(3, 3, 3), 0.75f);
  EXPECT_FLOAT_EQ(s.at(5, 0, 5), 1.0f);
}

TEST(BrickOccupancy, EachBricksDistanceIsItsChebyshevDistanceToACrossedOneAndTheSkipStaysUncrossed) {
  // Odd brick counts (9 x 5 x 13 bricks), so the cubes are clipped at every face; a soft profile,
  // so the band's occupied bricks are more than the crossed ones (the march skips the others).
  const Sphere ball(glm::dvec3(30, 18, 50), 12.0, 4.0);
  test::VolumeFixture fx(test::gridFrom({70, 38, 100}, {1, 1, 1}, [&](const glm::dvec3& p) { return ball.value(p); }), 0.5);
  const BrickOccupancy occ(fx.grid, fx.gradient, fx.surface, fx.maxGradient);
  const glm::ivec3 bricks = occ.brickDims();
  ASSERT_EQ(bricks, glm::ivec3(9, 5, 13));
  ASSERT_EQ(occ.emptyDistances().size(), occ.brickCount());
  // Crossed: the brick's voxels (its cells' corners) hold values on both sides of 0.5 or at it.
  auto crossed = [&](int bx, int by, int bz) {
    float lo = INFINITY, hi = -INFINITY;
    for (int k = bz * 8; k <= std::min(bz * 8 + 8, fx.grid.dims.z - 1); ++k)
      for (int j = by * 8; j <= std::min(by * 8 + 8, fx.grid.dims.y - 1); ++j)
        for (int i = bx * 8; i <= std::min(bx * 8 + 8, fx.grid.dims.x - 1); ++i) {
          lo = std::min(lo, fx.grid.at(i, j, k));
          hi = std::max(hi, fx.grid.at(i, j, k));
        }
    return lo <= 0.5f && hi >= 0.5f;
  };
  int far = 0, bandOnly = 0;
  for (int z = 0; z < bricks.z; ++z)
    for (int y = 0; y < bricks.y; ++y)
      for (int x = 0; x < bricks.x; ++x) {
        int nearest = 1 << 20;  // brute force over every crossed brick
        for (int bz = 0; bz < bricks.z; ++bz)
          for (int by = 0; by < bricks.y; ++by)
            for (int bx = 0; bx < bricks.x; ++bx)
              if (crossed(bx, by, bz)) nearest = std::min(nearest, std::max({std::abs(bx - x), std::abs(by - y), std::abs(bz - z)}));
        const int got = occ.emptyDistances()[(std::size_t(z) * bricks.y + y) * bricks.x + x];
        ASSERT_EQ(got, nearest) << x << "," << y << "," << z;
        far += got > 2;
        bandOnly += occ.occupied(x, y, z) && got > 0;
      }
  EXPECT_GT(far, 20);
  EXPECT_GT(bandOnly, 10);
  // A volume with nothing to draw: every brick is as far as the table says.
  test::VolumeFixture empty(test::gridFrom({20, 20, 20}, {1, 1, 1}, [](const glm::dvec3&) { return 0.0; }), 0.5);
  const BrickOccupancy none(empty.grid, empty.gradient, empty.surface, empty.maxGradient);
  for (const std::uint8_t d : none.emptyDistances()) ASSERT_EQ(d, BrickOccupancy::kFarEmpty);
  // From points in empty bricks, along random directions: everything short of the skip is empty,
  // and from bricks two or more from an occupied one the cube reaches past the point's own brick.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int coarse = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const glm::dvec3 p = fx.grid.boxMin() + glm::dvec3(u(rng), u(rng), u(rng)) * (fx.grid.boxMax() - fx.grid.boxMin());
    if (occ.crossedBrickAt(p)) continue;
    const glm::dvec3 dir = glm::normalize(glm::dvec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5));
    int reach = -1;
    const double d = occ.emptyExitDistance(p, dir, &reach);
    ASSERT_GE(d, 0.0);
    coarse += reach > 1;
    for (double s = 0; s < d - 1e-9; s += 0.25) {
      const glm::dvec3 q = p + s * dir;
      if (glm::any(glm::lessThan(q, fx.grid.boxMin())) || glm::any(glm::greaterThan(q, fx.grid.boxMax()))) break;
      const glm::ivec3 b = glm::ivec3(glm::floor(fx.grid.toIndex(q) / 8.0));
      ASSERT_FALSE(crossed(b.x, b.y, b.z)) << "trial " << trial << " reach " << reach << " at " << s << " of " << d;
    }
  }
  EXPECT_GT(coarse, 100);
}

namespace {

// The march with no skipping at all, written out apart: every step of dt from the box entry, the
// first sign change bisected as raycastFirstHit does.
bool referenceFirstHit(const Grid& grid, double iso, const Ray& ray, double& tHit) {
  double t0, t1;
  if (!rayBox(ray, grid.boxMin(), grid.boxMax(), t0, t1) || !(t1 > t0)) return false;
  const RaycastParams params;
  const double dt = params.step * grid.minSpacing();
  double tPrev = t0, sPrev = grid.trilinear(ray.origin + t0 * ray.dir) - iso;
  for (double t = std::min(t0 + dt, t1);; t = std::min(t + dt, t1)) {
    const double s = grid.trilinear(ray.origin + t * ray.dir) - iso;
    if ((sPrev < 0) != (s < 0) || s == 0) {
      double a = tPrev, b = t, sa = sPrev;
      for (int i = 0; i < params.bisections; ++i) {
        const double m = 0.5 * (a + b), sm = grid.trilinear(ray.origin + m * ray.dir) - iso;
        if ((sm < 0) == (sa < 0)) a = m, sa = sm;
        else b = m;
      }
      tHit = 0.5 * (a + b);
      return true;
    }
    if (t >= t1) return false;
    tPrev = t, sPrev = s;
  }
}

}  // namespace

TEST(Raycast, EmptyBrickSkippingFindsTheHitOfAMarchWithoutSkipping) {
  // The noisy torus's rays enter the box through occupied bricks at grazing angles, where the
  // entry point lies a rounding error outside the box.
  for (const char* spec : {"synthetic:torus,n=40,R=12,r=5,noise=0.05", "synthetic:sphere,n=96,radius=30,noise=0.02"}) {
    SCOPED_TRACE(spec);
    test::VolumeFixture fx(makeSynthetic(spec), 0.5);
    const BrickOccupancy occ(fx.grid, fx.gradient, fx.surface, fx.maxGradient);
    ASSERT_LT(occ.occupiedCount(), occ.brickCount());
    const Camera cam(CameraSpec{}, fx.grid.boxMin(), fx.grid.boxMax(), 64, 64);
    int hits = 0;
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x) {
        const Ray ray = cam.ray(x, y);
        glm::dvec3 h, n;
        double tRef = 0;
        const bool a = raycastFirstHit(fx.grid, fx.gradient, occ, 0.5, {}, ray, h, n);
        const bool b = referenceFirstHit(fx.grid, 0.5, ray, tRef);
        ASSERT_EQ(a, b) << x << "," << y;
        if (!a) continue;
        ++hits;
        EXPECT_NEAR(glm::dot(h - ray.origin, ray.dir), tRef, 1e-9) << x << "," << y;
      }
    EXPECT_GT(hits, 400);
  }
}

TEST(Raycast, EmptyBrickSkippingFindsTheSameHitAsMarchingEverywhere) {
  for (const char* spec : {"synthetic:torus,n=48", "synthetic:sphere,n=128,radius=36"}) {
  SCOPED_TRACE(spec);
  test::VolumeFixture fx(makeSynthetic(spec), 0.5);
  BrickOccupancy occ(fx.grid, fx.gradient, fx.surface, fx.maxGradient);
  SurfaceSpec all = fx.surface;
  all.threshold = 10.0;  // every brick occupied: no skipping
  BrickOccupancy full(fx.grid, fx.gradient, all, fx.maxGradient);
  ASSERT_EQ(full.occupiedCount(), full.brickCount());
  ASSERT_LT(occ.occupiedCount(), occ.brickCount());
  Camera cam(CameraSpec{}, fx.grid.boxMin(), fx.grid.boxMax(), 40, 40);
  int hits = 0;
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) {
      glm::dvec3 h1, n1, h2, n2;
      bool a = raycastFirstHit(fx.grid, fx.gradient, occ, 0.5, {}, cam.ray(x, y), h1, n1);
      bool b = raycastFirstHit(fx.grid, fx.gradient, full, 0.5, {}, cam.ray(x, y), h2, n2);
      ASSERT_EQ(a, b) << x << "," << y;
      if (!a) continue;
      ++hits;
      EXPECT_LT(glm::length(h1 - h2), 1e-6);
    }
  EXPECT_GT(hits, 150);
  }
}

TEST(CandidateTest, DistanceBandSkipsFlatRegionsWithinTauOfTheIso) {
  // A gentle ramp whose values stay within tau of the iso over many voxels, with a steep step at
  // x = 20: far from the step the first-order distance |v - f| / |grad f| is large.
  Grid g = test::gridFrom({32, 16, 16}, glm::dvec3(1.0), [](const glm::dvec3& p) {
    return 0.3 + 0.002 * p.x + 0.4 * ctProfile(20.0 - p.x, 1.0);
  });
  test::VolumeFixture fx(std::move(g), 0.5);
  PssParams params;
  PssConstants withBand = pssConstants(params, fx.grid);
  params.band = 0;
  PssConstants paper = pssConstants(params, fx.grid);
  glm::dvec3 flat(5.0, 8.0, 8.0), nearStep(19.8, 8.0, 8.0);
  EXPECT_TRUE(isCandidate(fx.volume(), paper, flat));      // |v - f| = 0.19 <= tau = 0.35
  EXPECT_FALSE(isCandidate(fx.volume(), withBand, flat));  // but 95 voxels away to first order
  EXPECT_TRUE(isCandidate(fx.volume(), withBand, nearStep));
}
