// SLIM (paper 002): the k-d tree against brute force, the local fit and the ray-surfel roots
// against exact answers, and models built from points sampled on a sphere against the sphere.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>

#include <tbb/global_control.h>

#include "core/kd_tree.h"
#include "core/slim_blend.h"
#include "core/slim_fit.h"

using namespace isopoint;

namespace {

constexpr double kR = 20.0;  // the test sphere's radius (mm)

/// N points uniformly on the sphere |x| = kR with exact outward normals, each moved along its
/// normal by Gaussian noise of deviation sigma.
PointCloud sampleSphere(int n, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss;
  PointCloud cloud;
  for (int i = 0; i < n; ++i) {
    glm::dvec3 d;
    do d = glm::dvec3(gauss(rng), gauss(rng), gauss(rng));
    while (glm::length(d) < 1e-6);
    d = glm::normalize(d);
    cloud.positions.push_back(glm::vec3(d * (kR + sigma * gauss(rng))));
    cloud.normals.push_back(glm::vec3(d));
  }
  return cloud;
}

struct Built {
  PointCloud cloud;
  SlimModel model;
  double seconds = 0.0;
};

/// One model per (degree, sigma), built once for all the tests that look at it.
const Built& sphereModel(int degree, double sigma) {
  static std::map<std::pair<int, double>, Built> cache;
  auto it = cache.find({degree, sigma});
  if (it != cache.end()) return it->second;
  Built b;
  b.cloud = sampleSphere(20000, sigma, 11);
  SlimFitParams params;
  params.degree = degree;
  params.tErr = 2.0;  // the same T_err for every degree, so their surfel counts compare (test d)
  const auto start = std::chrono::steady_clock::now();
  b.model = buildSlim(b.cloud, params);
  b.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("[slim] degree %d sigma %.2f: %zu surfels, %zu leaves, built in %.3f s (%.0f points/s)\n", degree, sigma,
              b.model.size(), b.model.leafCount(), b.seconds, double(b.cloud.size()) / b.seconds);
  return cache.emplace(std::make_pair(degree, sigma), std::move(b)).first->second;
}

/// The first intersection of a ray with the true sphere (the rays all start outside it).
bool sphereHit(const Ray& ray, double& t) {
  const double b = glm::dot(ray.origin, ray.dir), c = glm::dot(ray.origin, ray.origin) - kR * kR;
  const double disc = b * b - c;
  if (disc <= 0.0) return false;
  t = -b - std::sqrt(disc);
  return t > 0.0;
}

struct RayStats {
  int rays = 0, trueHits = 0, hits = 0;
  double rmsRadial = 0.0, meanNormalDeg = 0.0, maxNormalDeg = 0.0, meanH = 0.0, meanK = 0.0, meanKmax = 0.0;
};

/// Rays from 3R away in random directions towards random points within R/2 of the centre: all
/// of them cross the sphere well inside its silhouette.
RayStats castRays(const SlimModel& model, int count, unsigned seed) {
  const SlimIndex index(model);
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss;
  RayStats s;
  for (int i = 0; i < count; ++i) {
    const glm::dvec3 from = 3.0 * kR * glm::normalize(glm::dvec3(gauss(rng), gauss(rng), gauss(rng)));
    const glm::dvec3 to = 0.5 * kR / std::sqrt(3.0) * glm::clamp(glm::dvec3(gauss(rng), gauss(rng), gauss(rng)), -1.0, 1.0);
    const Ray ray{from, glm::normalize(to - from)};
    double tTrue;
    ++s.rays;
    if (!sphereHit(ray, tTrue)) continue;
    ++s.trueHits;
    glm::dvec3 hit, normal;
    SlimHitInfo info;
    if (!slimRayHit(model, index, ray, hit, normal, &info)) continue;
    ++s.hits;
    const double radial = glm::length(hit) - kR;
    const double angle = std::acos(std::clamp(glm::dot(normal, glm::normalize(hit)), -1.0, 1.0)) * 180.0 / M_PI;
    s.rmsRadial += radial * radial;
    s.meanNormalDeg += angle;
    s.maxNormalDeg = std::max(s.maxNormalDeg, angle);
    s.meanH += info.meanCurvature, s.meanK += info.gaussianCurvature, s.meanKmax += info.maxCurvature;
  }
  if (s.hits) {
    s.rmsRadial = std::sqrt(s.rmsRadial / s.hits);
    s.meanNormalDeg /= s.hits, s.meanH /= s.hits, s.meanK /= s.hits, s.meanKmax /= s.hits;
  }
  return s;
}

std::vector<glm::dvec3> randomPoints(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-10.0, 10.0);
  std::vector<glm::dvec3> p(static_cast<std::size_t>(n));
  for (auto& x : p) x = glm::dvec3(uni(rng), uni(rng), uni(rng));
  // Duplicates and points on one plane: the ties a median split has to get right.
  for (int i = 0; i < n / 10; ++i) p[std::size_t(i)] = p[std::size_t(n - 1 - i)];
  for (int i = n / 10; i < n / 5; ++i) p[std::size_t(i)].z = 0.0;
  return p;
}

}  // namespace

// --- (g) the k-d tree against brute force ----------------------------------------------------

TEST(KdTree, RadiusQueriesMatchBruteForce) {
  // Enough points for the tree to build its upper levels as parallel tasks.
  const std::vector<glm::dvec3> p = randomPoints(40000, 1);
  const KdTree tree(p);
  ASSERT_EQ(tree.size(), p.size());
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> uni(-12.0, 12.0), radius(0.0, 3.0);
  std::vector<std::uint32_t> got;
  for (int q = 0; q < 300; ++q) {
    const glm::dvec3 x = q % 3 == 0 ? p[std::size_t(q)] : glm::dvec3(uni(rng), uni(rng), uni(rng));
    const double r = q == 1 ? 0.0 : radius(rng);
    std::vector<std::uint32_t> want;
    for (std::uint32_t i = 0; i < p.size(); ++i)
      if (glm::dot(p[i] - x, p[i] - x) <= r * r) want.push_back(i);
    tree.radius(x, r, got);
    std::sort(got.begin(), got.end());
    ASSERT_EQ(got, want) << "query " << q << " r " << r;
  }
}

TEST(KdTree, NearestNeighboursMatchBruteForce) {
  const std::vector<glm::dvec3> p = randomPoints(3000, 3);
  const KdTree tree(p);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> uni(-15.0, 15.0);
  std::vector<std::uint32_t> got;
  for (int q = 0; q < 300; ++q) {
    const glm::dvec3 x(uni(rng), uni(rng), uni(rng));
    const int k = 1 + q % 25;
    std::vector<double> want;
    for (const glm::dvec3& y : p) want.push_back(glm::length(y - x));
    std::sort(want.begin(), want.end());
    tree.nearest(x, k, got);
    ASSERT_EQ(got.size(), std::size_t(k));
    // Distances, not indices: duplicated points tie.
    for (int j = 0; j < k; ++j) ASSERT_DOUBLE_EQ(glm::length(p[got[std::size_t(j)]] - x), want[std::size_t(j)]) << "query " << q;
  }
}

TEST(KdTree, SmallAndEmptyTrees) {
  std::vector<std::uint32_t> out = {7};
  const KdTree empty{std::vector<glm::dvec3>{}};
  empty.radius(glm::dvec3(0.0), 1.0, out);
  EXPECT_TRUE(out.empty());
  empty.nearest(glm::dvec3(0.0), 3, out);
  EXPECT_TRUE(out.empty());
  const KdTree three(std::vector<glm::vec3>{{0, 0, 0}, {1, 0, 0}, {3, 0, 0}});
  three.nearest(glm::dvec3(2.9, 0, 0), 10, out);  // k > size: all of them, nearest first
  EXPECT_EQ(out, (std::vector<std::uint32_t>{2, 1, 0}));
}

// --- the local fit and the ray-surfel roots against exact answers ---------------------------

TEST(SlimSurfel, ThePolynomialsRangeOverTheDiscHoldsEverySampleAndLittleMore) {
  // The renderer's footprint rests on this range: every value of poly over the disc lies in it
  // (checked on 40 000 points of the disc and its rim, finer than the bound's own grid), and for
  // surfaces like a surfel's (slopes under 1, curvature radii above R / 2) it is not much wider
  // than what those points span.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coefficient(-1.0, 1.0);
  const double scale[kSlimMaxCoefficients] = {0.1, 0.5, 0.5, 0.5, 0.5, 0.5, 0.2, 0.2, 0.2, 0.2};
  for (int trial = 0; trial < 40; ++trial) {
    std::array<double, kSlimMaxCoefficients> a{};
    const double R = 0.5 + 0.25 * trial;
    for (int k = 0; k < kSlimMaxCoefficients; ++k)
      a[std::size_t(k)] = scale[k] * coefficient(rng) * std::pow(R, k == 0 ? 1 : k < 3 ? 0 : k < 6 ? -1 : -2);
    const glm::dvec2 range = slimPolyRangeOverDisc(a, R);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int i = 0; i <= 100; ++i)
      for (int j = 0; j < 400; ++j) {
        const double rho = R * std::sqrt(i / 100.0), phi = 2.0 * M_PI * j / 400.0;
        const double w = slimPoly(a, rho * std::cos(phi), rho * std::sin(phi));
        lo = std::min(lo, w), hi = std::max(hi, w);
      }
    EXPECT_LE(range.x, lo) << trial;
    EXPECT_GE(range.y, hi) << trial;
    EXPECT_LE(range.y - range.x, 1.6 * (hi - lo) + 0.02 * R) << trial;
  }
}

TEST(SlimLocalFit, PlaneIsFittedExactlyAtEveryDegree) {
  // Points on the plane through p0 with normal nrm: every degree fits it with zero residual.
  const glm::dvec3 nrm = glm::normalize(glm::dvec3(1, 2, 2)), p0(3, -1, 2);
  glm::dvec3 a = glm::normalize(glm::cross(nrm, glm::dvec3(0, 0, 1))), b = glm::cross(nrm, a);
  PointCloud cloud;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(-5.0, 5.0);
  for (int i = 0; i < 2000; ++i) {
    cloud.positions.push_back(glm::vec3(p0 + uni(rng) * a + uni(rng) * b));
    cloud.normals.push_back(glm::vec3(nrm));
  }
  const KdTree tree(cloud.positions);
  std::vector<std::uint32_t> scratch;
  for (int degree = 1; degree <= 3; ++degree) {
    const SlimLocalFit f = fitSlimSurfel(cloud, tree, glm::dvec3(cloud.positions[0]), 2.0, degree, scratch);
    ASSERT_EQ(f.status, FitStatus::Ok) << "degree " << degree;
    EXPECT_NEAR(glm::dot(f.surfel.n, nrm), 1.0, 1e-6);
    EXPECT_LT(f.error, 1e-5);  // float positions: ~1e-6 mm of rounding
    const glm::dvec3 onSurface = f.surfel.centre + f.surfel.coefficients[0] * f.surfel.n;
    EXPECT_NEAR(glm::dot(onSurface - p0, nrm), 0.0, 1e-5);
    for (int k = 1; k < kSlimMaxCoefficients; ++k) EXPECT_NEAR(f.surfel.coefficients[std::size_t(k)], 0.0, 1e-5) << k;
    const SlimLocalFit tiny = fitSlimSurfel(cloud, tree, glm::dvec3(cloud.positions[0]), 0.05, degree, scratch);
    EXPECT_EQ(tiny.status, FitStatus::TooFewNeighbours);
  }
}

TEST(SlimLocalFit, SphereCapGivesTheCurvature) {
  // Noise-free sphere: a quadratic fit at a point has poly ~ -(u^2 + v^2) / (2R) (the sphere
  // curves away from its outward normal) and a residual far below the cap's height.
  const PointCloud cloud = sampleSphere(20000, 0.0, 6);
  const KdTree tree(cloud.positions);
  std::vector<std::uint32_t> scratch;
  const SlimLocalFit f = fitSlimSurfel(cloud, tree, glm::dvec3(cloud.positions[0]), 4.0, 2, scratch);
  ASSERT_EQ(f.status, FitStatus::Ok);
  EXPECT_NEAR(f.surfel.coefficients[3], -1.0 / (2.0 * kR), 0.02 / (2.0 * kR));
  EXPECT_NEAR(f.surfel.coefficients[5], -1.0 / (2.0 * kR), 0.02 / (2.0 * kR));
  EXPECT_NEAR(f.surfel.coefficients[4], 0.0, 0.02 / (2.0 * kR));
  EXPECT_LT(f.error, 1e-3 * 16.0 / (2.0 * kR));
}

TEST(SlimSurfelRoots, CubicAlongTheRayHasItsThreeRoots) {
  // f = w - (u^3 - u) on the line w = 0 along u: roots at u = -1, 0, 1.
  Surfel s;
  s.coefficients[1] = -1.0, s.coefficients[6] = 1.0;
  const Ray ray{{-2.0, 0.0, 0.0}, {1.0, 0.0, 0.0}};
  double roots[3];
  ASSERT_EQ(slimSurfelRoots(s, ray, 0.0, 4.0, roots), 3);
  EXPECT_NEAR(roots[0], 1.0, 1e-12);
  EXPECT_NEAR(roots[1], 2.0, 1e-12);
  EXPECT_NEAR(roots[2], 3.0, 1e-12);
  ASSERT_EQ(slimSurfelRoots(s, ray, 1.5, 2.5, roots), 1);  // only the interval's root
  EXPECT_NEAR(roots[0], 2.0, 1e-12);
  // A slanted ray through a paraboloid: one root, where the ray meets w = 0.1 (u^2 + v^2).
  s = Surfel{};
  s.centre = glm::dvec3(1, 2, 3);
  s.coefficients[3] = s.coefficients[5] = 0.1;
  const glm::dvec3 dir = glm::normalize(glm::dvec3(0.2, -0.1, -1.0));
  const Ray slanted{s.centre + glm::dvec3(0.5, 0.4, 5.0), dir};
  ASSERT_EQ(slimSurfelRoots(s, slanted, 0.0, 20.0, roots), 1);
  const glm::dvec3 x = slanted.origin + roots[0] * dir - s.centre;
  EXPECT_NEAR(x.z, 0.1 * (x.x * x.x + x.y * x.y), 1e-12);
}

TEST(SlimBlend, TwoPlanesBlendWithTheirWeights) {
  // Planes z = 0 (surfel at the origin) and z = 0.1 (surfel at x = 1), radius 3, normal +z. A ray
  // straight down at x = 0.4: stage 1 meets the upper plane first, inside its alpha-ball; both
  // balls hold that point, so eq. 6 averages the two hits with G(|q_i - c_i| / (alpha r)).
  SlimModel m;
  Surfel a, b;
  a.radius = b.radius = 3.0;
  b.centre = glm::dvec3(1.0, 0.0, 0.0);
  b.coefficients[0] = 0.1;
  m.surfels = {a, b};
  const SlimIndex index(m);
  const Ray ray{{0.4, 0.0, 10.0}, {0.0, 0.0, -1.0}};
  glm::dvec3 hit, normal;
  SlimHitInfo info;
  ASSERT_TRUE(slimRayHit(m, index, ray, hit, normal, &info));
  const double wa = slimWeight(0.4, kSlimAlpha * 3.0), wb = slimWeight(std::sqrt(0.36 + 0.01), kSlimAlpha * 3.0);
  EXPECT_EQ(info.stage1Surfel, 1);
  EXPECT_NEAR(info.stage1T, 9.9, 1e-12);
  EXPECT_EQ(info.blended, 2);
  EXPECT_NEAR(info.weightSum, wa + wb, 1e-12);
  EXPECT_NEAR(hit.z, 0.1 * wb / (wa + wb), 1e-12);
  EXPECT_NEAR(hit.x, 0.4, 1e-12);
  EXPECT_NEAR(normal.z, 1.0, 1e-12);
  EXPECT_NEAR(info.meanCurvature, 0.0, 1e-12);
  // A ray beside both balls misses.
  EXPECT_FALSE(slimRayHit(m, index, Ray{{10.0, 0.0, 10.0}, {0.0, 0.0, -1.0}}, hit, normal, &info));
}

TEST(SlimBlend, CurvatureOfAnEllipticApexIsExact) {
  // w = -(u^2 / (2a) + v^2 / (2b)): at the apex the principal curvatures are 1/a and 1/b, positive
  // because the surface curves away from its normal n = +z (a convex cap).
  const double ra = 4.0, rb = 10.0;
  SlimModel m;
  Surfel s;
  s.radius = 2.0;
  s.coefficients[3] = -1.0 / (2.0 * ra);
  s.coefficients[5] = -1.0 / (2.0 * rb);
  m.surfels = {s};
  const SlimIndex index(m);
  glm::dvec3 hit, normal;
  SlimHitInfo info;
  ASSERT_TRUE(slimRayHit(m, index, Ray{{0.0, 0.0, 5.0}, {0.0, 0.0, -1.0}}, hit, normal, &info));
  EXPECT_NEAR(glm::length(hit), 0.0, 1e-12);
  EXPECT_NEAR(info.meanCurvature, 0.5 * (1.0 / ra + 1.0 / rb), 1e-12);
  EXPECT_NEAR(info.gaussianCurvature, 1.0 / (ra * rb), 1e-12);
  EXPECT_NEAR(info.maxCurvature, 1.0 / ra, 1e-12);
}

// --- models of a sphere ----------------------------------------------------------------------

class SlimSphere : public ::testing::TestWithParam<int> {};

TEST_P(SlimSphere, EveryPointIsGammaCoveredByLeaves) {  // (a)
  const Built& b = sphereModel(GetParam(), 0.1);
  std::vector<const Surfel*> leaves;
  for (const Surfel& s : b.model.surfels)
    if (s.leaf) leaves.push_back(&s);
  int uncovered = 0;
  for (const glm::vec3& p : b.cloud.positions) {
    double o = 0.0;  // o(p) = sum_j G(|p - c_j| / (alpha r_j)), brute force over the leaves
    for (const Surfel* s : leaves) o += slimWeight(glm::length(glm::dvec3(p) - s->centre), kSlimAlpha * s->radius);
    uncovered += o < kSlimGamma;
  }
  EXPECT_EQ(uncovered, 0);
}

TEST_P(SlimSphere, LeafCentresAndTheirSurfacesLieOnTheSphere) {  // (b)
  const Built& b = sphereModel(GetParam(), 0.1);
  double worstCentre = 0.0, rmsSurface = 0.0;
  int leaves = 0;
  for (const Surfel& s : b.model.surfels) {
    if (!s.leaf) continue;
    ++leaves;
    worstCentre = std::max(worstCentre, std::abs(glm::length(s.centre) - kR));
    // The fitted surface above the centre, c + poly(0, 0) n: the noise averaged over the ball.
    const double e = glm::length(s.centre + s.coefficients[0] * s.n) - kR;
    rmsSurface += e * e;
    EXPECT_GT(glm::dot(s.n, glm::normalize(s.centre)), 0.99);  // the outward normal
  }
  rmsSurface = std::sqrt(rmsSurface / leaves);
  std::printf("[slim] degree %d: leaf centres within %.3f of R, their surfaces %.4f RMS\n", GetParam(), worstCentre, rmsSurface);
  EXPECT_LT(worstCentre, 5.0 * 0.1);  // centres are input points: within 5 sigma
  // The fit averages the noise over tens of points (sigma / sqrt(N) < 0.35 sigma); a plane also
  // sags below the sphere by a share of r^2 / (2R).
  EXPECT_LT(rmsSurface, (GetParam() >= 2 ? 0.35 : 0.6) * 0.1);
}

TEST_P(SlimSphere, RaysHitTheSphere) {  // (c)
  const int degree = GetParam();
  for (double sigma : {0.1, 0.0}) {
    const RayStats s = castRays(sphereModel(degree, sigma).model, 2000, 21);
    std::printf("[slim] degree %d sigma %.1f: %d/%d hits, radial RMS %.5f (%.4f%% of R), normal %.3f deg mean %.3f max, "
                "H %.5f K %.6f kmax %.5f (1/R %.5f)\n",
                degree, sigma, s.hits, s.trueHits, s.rmsRadial, 100.0 * s.rmsRadial / kR, s.meanNormalDeg, s.maxNormalDeg,
                s.meanH, s.meanK, s.meanKmax, 1.0 / kR);
    EXPECT_EQ(s.hits, s.trueHits);
    if (degree >= 2) {
      EXPECT_LT(s.rmsRadial, (sigma > 0.0 ? 1e-3 : 2e-4) * kR);
      EXPECT_LT(s.meanNormalDeg, 1.0);
      EXPECT_NEAR(s.meanH, 1.0 / kR, 0.02 / kR);
      EXPECT_NEAR(s.meanK, 1.0 / (kR * kR), 0.04 / (kR * kR));
    } else {
      // Planes cannot follow the curvature: a plane over a ball of radius r sags by about
      // r^2 / (2R) and tilts by r / R at its rim, and linear surfels have no second derivatives
      // (H = K = 0). Only bounds a few times looser hold (paper 002 figure 2: linear SLIMs need
      // many more surfels for the same look).
      EXPECT_LT(s.rmsRadial, (sigma > 0.0 ? 3e-3 : 1e-3) * kR);
      EXPECT_LT(s.meanNormalDeg, 3.0);
    }
  }
}

/// The tree's invariants: one root first, parents before children, children contiguous and
/// one level down, a child's centre in its parent's ball, every ball inside the root's.
void expectAWellFormedTree(const SlimModel& m) {
  ASSERT_EQ(m.root, 0);
  ASSERT_GT(m.size(), 1u);
  const Surfel& root = m.surfels[0];
  EXPECT_EQ(root.level, 0);
  EXPECT_EQ(root.parent, -1);
  EXPECT_FALSE(root.leaf);
  std::size_t linked = 0;
  for (std::size_t i = 0; i < m.size(); ++i) {
    const Surfel& s = m.surfels[i];
    if (i > 0) {
      ASSERT_GE(s.parent, 0);
      ASSERT_LT(std::size_t(s.parent), i) << "parents come first";
      const Surfel& p = m.surfels[std::size_t(s.parent)];
      EXPECT_EQ(p.level + 1, s.level);
      EXPECT_FALSE(p.leaf);
      EXPECT_GE(std::int32_t(i), p.firstChild);
      EXPECT_LT(std::int32_t(i), p.firstChild + p.childCount);
      if (s.parent != 0) {
        EXPECT_LT(glm::length(s.centre - p.centre), p.radius) << "a child's centre lies in its parent's ball";
      }
      EXPECT_GE(s.level, m.surfels[i - 1].level) << "ordered by level";
      EXPECT_LE(glm::length(s.centre - root.centre) + s.radius, root.radius * (1.0 + 1e-12));
    }
    if (s.leaf) {
      EXPECT_EQ(s.childCount, 0);
    }
    EXPECT_GT(s.radius, 0.0);
    linked += std::size_t(s.childCount);
  }
  EXPECT_EQ(linked, m.size() - 1);  // every surfel but the root is exactly one surfel's child
}

TEST_P(SlimSphere, HierarchyIsOrderedLinkedAndEnclosed) {  // (e)
  expectAWellFormedTree(sphereModel(GetParam(), 0.1).model);
}

INSTANTIATE_TEST_SUITE_P(Degrees, SlimSphere, ::testing::Values(1, 2, 3));

// The levels above the leaves are coarse covers (for level of detail): each level is a third
// smaller or more than the one below, every input point lies in a ball of every level, and the
// covers' surfaces lie on the sphere within a small share of their radius.
TEST_P(SlimSphere, CoarseCoversStandAboveTheLeaves) {
  const Built& b = sphereModel(GetParam(), 0.1);
  const SlimModel& m = b.model;
  int deepest = 0;
  for (const Surfel& s : m.surfels) deepest = std::max(deepest, s.level);
  std::vector<std::vector<const Surfel*>> byLevel(std::size_t(deepest) + 1);
  for (const Surfel& s : m.surfels) byLevel[std::size_t(s.level)].push_back(&s);
  for (const Surfel* s : byLevel[std::size_t(deepest)]) EXPECT_TRUE(s->leaf && !s->cover);
  ASSERT_GE(deepest, 2) << "at least one cover above the leaves";
  std::printf("[slim] degree %d levels:", GetParam());
  for (int level = 1; level <= deepest; ++level) std::printf(" %zu", byLevel[std::size_t(level)].size());
  std::printf("\n");
  for (int level = 1; level < deepest; ++level) {
    const auto& cover = byLevel[std::size_t(level)];
    EXPECT_LE(3 * cover.size(), 2 * byLevel[std::size_t(level) + 1].size());
    double worst = 0.0;
    for (const Surfel* s : cover) {
      EXPECT_TRUE(s->cover && !s->leaf);
      worst = std::max(worst, std::abs(glm::length(s->centre + s->coefficients[0] * s->n) - kR) / s->radius);
    }
    // A plane sags below the sphere by r^2 / (2R) over its ball.
    EXPECT_LT(worst, GetParam() == 1 ? 0.15 : 0.05) << "level " << level;
    int outside = 0;
    for (const glm::vec3& p : b.cloud.positions) {
      bool in = false;
      for (const Surfel* s : cover) in = in || glm::length(glm::dvec3(p) - s->centre) < s->radius;
      outside += !in;
    }
    EXPECT_EQ(outside, 0) << "level " << level;
  }
}

TEST(SlimBuild, LinearNeedsSeveralTimesMoreSurfelsThanQuadraticAndCubicAboutAsMany) {  // (d)
  const std::size_t linear = sphereModel(1, 0.1).model.leafCount(), quadratic = sphereModel(2, 0.1).model.leafCount(),
                    cubic = sphereModel(3, 0.1).model.leafCount();
  std::printf("[slim] leaves at T_err 2 mm, sigma 0.1: linear %zu, quadratic %zu, cubic %zu\n", linear, quadratic, cubic);
  EXPECT_GT(linear, 3 * quadratic);
  EXPECT_LT(double(cubic), 1.5 * double(quadratic));
  EXPECT_GT(double(cubic), double(quadratic) / 1.5);
}

TEST(SlimBuild, IsDeterministicForASeed) {
  const PointCloud cloud = sampleSphere(3000, 0.1, 8);
  SlimFitParams params;
  params.seed = 5;
  const SlimModel a = buildSlim(cloud, params), b = buildSlim(cloud, params);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.surfels[i].centre, b.surfels[i].centre);
    EXPECT_EQ(a.surfels[i].radius, b.surfels[i].radius);
    EXPECT_EQ(a.surfels[i].coefficients, b.surfels[i].coefficients);
  }
  {
    // One worker thread: the parallel fits give what a serial build gives.
    const tbb::global_control serial(tbb::global_control::max_allowed_parallelism, 1);
    const SlimModel one = buildSlim(cloud, params);
    ASSERT_EQ(one.size(), a.size());
    for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(one.surfels[i].coefficients, a.surfels[i].coefficients);
  }
  params.seed = 6;
  const SlimModel c = buildSlim(cloud, params);
  EXPECT_FALSE(c.size() == a.size() && c.surfels[1].centre == a.surfels[1].centre) << "another seed, other centres";
}

TEST(SlimBuild, ReportsProgressUpToFullCoverage) {
  const PointCloud cloud = sampleSphere(3000, 0.1, 10);
  std::vector<double> reported;
  (void)buildSlim(cloud, {}, [&](double f) { reported.push_back(f); });
  ASSERT_FALSE(reported.empty());
  EXPECT_TRUE(std::is_sorted(reported.begin(), reported.end()));
  EXPECT_DOUBLE_EQ(reported.back(), 1.0);
}

TEST(SlimBuild, OneLevelMakesEveryFittedSurfelALeafAndStillCovers) {
  const PointCloud cloud = sampleSphere(3000, 0.1, 12);
  SlimFitParams params;
  params.levels = 1;
  const SlimModel m = buildSlim(cloud, params);
  ASSERT_GT(m.size(), 1u);
  // Below the root only covers (for level of detail) and, on the deepest level, the leaves.
  int deepest = 0;
  for (const Surfel& s : m.surfels) deepest = std::max(deepest, s.level);
  for (std::size_t i = 1; i < m.size(); ++i) EXPECT_EQ(m.surfels[i].leaf, m.surfels[i].level == deepest);
  for (std::size_t i = 1; i < m.size(); ++i) EXPECT_EQ(m.surfels[i].cover, !m.surfels[i].leaf);
  int uncovered = 0;
  for (const glm::vec3& p : cloud.positions) {
    double o = 0.0;
    for (const Surfel& s : m.surfels)
      if (s.leaf) o += slimWeight(glm::length(glm::dvec3(p) - s.centre), kSlimAlpha * s.radius);
    uncovered += o < kSlimGamma;
  }
  EXPECT_EQ(uncovered, 0);
}

TEST(SlimBuild, DefaultTErrIsThreePointSpacings) {
  const PointCloud cloud = sampleSphere(3000, 0.0, 9);
  const SlimModel m = buildSlim(cloud, {});
  EXPECT_NEAR(m.tErr, 3.0 * meanPointSpacing(cloud), 0.03 * m.tErr);  // that one samples 2000 of the points
}

// The paper's David statue was built in slabs because its points did not fit in memory at once.
// In 4 slabs across x the sphere keeps every property of the whole build: lambda and T_err are
// the whole cloud's, every point is covered, the rays meet the sphere as closely, also where they
// cross a seam (x = -10, 0, 10), and the slabs' leaves link into one tree.
TEST(SlimBuild, SlabsAcrossTheLongestAxisKeepTheWholeBuildsSurface) {
  const PointCloud cloud = sampleSphere(20000, 0.1, 11);
  SlimFitParams params;  // T_err from the spacing, so the slabs' sums are what decides it
  const SlimModel whole = buildSlim(cloud, params);
  params.slabs = 4;
  const SlimModel slabs = buildSlim(cloud, params);
  EXPECT_NEAR(slabs.tErr, whole.tErr, 1e-9 * whole.tErr);
  expectAWellFormedTree(slabs);
  std::printf("[slim] whole: %zu leaves; 4 slabs: %zu leaves\n", whole.leafCount(), slabs.leafCount());
  // A slab starts from the coverage of the previous slab's leaves, so the seams add few.
  EXPECT_GE(double(slabs.leafCount()), 0.8 * double(whole.leafCount()));
  EXPECT_LE(double(slabs.leafCount()), 1.2 * double(whole.leafCount()));
  int uncovered = 0;
  for (const glm::vec3& p : cloud.positions) {
    double o = 0.0;
    for (const Surfel& s : slabs.surfels)
      if (s.leaf) o += slimWeight(glm::length(glm::dvec3(p) - s.centre), kSlimAlpha * s.radius);
    uncovered += o < kSlimGamma;
  }
  EXPECT_EQ(uncovered, 0);
  const RayStats a = castRays(whole, 2000, 21), b = castRays(slabs, 2000, 21);
  std::printf("[slim] radial RMS whole %.5f, slabs %.5f; normals %.3f / %.3f deg\n", a.rmsRadial, b.rmsRadial, a.meanNormalDeg,
              b.meanNormalDeg);
  EXPECT_EQ(b.hits, b.trueHits);
  EXPECT_LT(b.rmsRadial, 1e-3 * kR);
  EXPECT_LT(b.rmsRadial, 1.25 * a.rmsRadial);  // a build of other centres varies by about 10 %
  EXPECT_LT(b.meanNormalDeg, 1.25 * a.meanNormalDeg);
  EXPECT_NEAR(b.meanH, 1.0 / kR, 0.02 / kR);
  // Rays at the seams: aimed at the centre through points of the sphere near the planes x = -10,
  // 0, 10, where a slab's fits lack the samples beyond its overlap.
  auto seamRms = [](const SlimModel& m, int& hits) {
    const SlimIndex index(m);
    double sum2 = 0.0;
    hits = 0;
    for (double x : {-10.0, 0.0, 10.0})
      for (double dx : {-1.0, 0.0, 1.0})
        for (int k = 0; k < 60; ++k) {
          const double phi = 2.0 * M_PI * k / 60.0, rho = std::sqrt(kR * kR - (x + dx) * (x + dx));
          const glm::dvec3 on(x + dx, rho * std::cos(phi), rho * std::sin(phi));
          glm::dvec3 hit, normal;
          if (!slimRayHit(m, index, Ray{2.0 * on, -glm::normalize(on)}, hit, normal)) continue;
          ++hits;
          sum2 += (glm::length(hit) - kR) * (glm::length(hit) - kR);
        }
    return std::sqrt(sum2 / std::max(hits, 1));
  };
  int wholeHits = 0, slabHits = 0;
  const double wholeSeam = seamRms(whole, wholeHits), slabSeam = seamRms(slabs, slabHits);
  std::printf("[slim] at the seams: radial RMS whole %.5f, slabs %.5f\n", wholeSeam, slabSeam);
  EXPECT_EQ(slabHits, 3 * 3 * 60);
  EXPECT_LT(slabSeam, 1.2 * wholeSeam);
}

TEST(SlimBuild, SlabsForAMemoryBudget) {
  EXPECT_EQ(slimSlabsFor(1000, 1e9), 1);
  // 10 M points: the whole build (56 B a point) fits in 600 MB. In 400 MB a slab may hold half
  // of the 80 B a point it needs with its copy, less the overlap's fifth: 0.3, so 4 slabs.
  EXPECT_EQ(slimSlabsFor(10'000'000, 6e8), 1);
  EXPECT_EQ(slimSlabsFor(10'000'000, 4e8), 4);
  EXPECT_EQ(slimSlabsFor(10'000'000, 1e8), 64);   // not even the overlap fits: the most there are
  EXPECT_EQ(slimSlabsFor(10'000'000, -5.0), 64);  // the cloud alone is over the budget
}

TEST(SlimNeighbourhood, LambdaAndSpacingOfAPlanarGrid) {
  // A unit square grid on a plane: no spread across it (lambda = 0); the six nearest others of an
  // inner point lie at 1, 1, 1, 1, sqrt 2, sqrt 2.
  PointCloud cloud;
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 60; ++j) cloud.positions.emplace_back(float(i), float(j), 0.0f), cloud.normals.emplace_back(0, 0, 1);
  const SlimNeighbourhood s = slimNeighbourhood(cloud, KdTree(cloud.positions));
  EXPECT_NEAR(s.lambda, 0.0, 1e-9);
  EXPECT_NEAR(s.spacing, (4.0 + 2.0 * std::sqrt(2.0)) / 6.0, 0.02);  // border points sit a little farther
}

TEST(SlimBuild, DegenerateInputIsRejectedWithAReason) {  // (f)
  auto rejects = [](const PointCloud& cloud, const SlimFitParams& params, const char* why) {
    try {
      (void)buildSlim(cloud, params);
      ADD_FAILURE() << "accepted: " << why;
    } catch (const std::invalid_argument& e) {
      std::printf("[slim] %s: %s\n", why, e.what());
      EXPECT_GT(std::string(e.what()).size(), 10u);
    }
  };
  const SlimFitParams defaults;
  rejects(PointCloud{}, defaults, "empty cloud");
  PointCloud two;
  two.positions = {{0, 0, 0}, {1, 0, 0}};
  two.normals = {{0, 0, 1}, {0, 0, 1}};
  rejects(two, defaults, "two points");
  PointCloud same;
  same.positions.assign(50, glm::vec3(1, 2, 3));
  same.normals.assign(50, glm::vec3(0, 0, 1));
  rejects(same, defaults, "coincident points");
  PointCloud line;  // finite, distinct and oriented, but no surface: every fit is singular
  for (int i = 0; i < 50; ++i) line.positions.emplace_back(0.1f * float(i), 0.0f, 0.0f), line.normals.emplace_back(0, 0, 1);
  rejects(line, defaults, "collinear points");
  PointCloud nan = sampleSphere(100, 0.0, 1);
  nan.positions[17].y = std::numeric_limits<float>::quiet_NaN();
  rejects(nan, defaults, "NaN position");
  PointCloud nanNormal = sampleSphere(100, 0.0, 1);
  nanNormal.normals[3].x = std::numeric_limits<float>::quiet_NaN();
  rejects(nanNormal, defaults, "NaN normal");
  PointCloud noNormals = sampleSphere(100, 0.0, 1);
  noNormals.normals.clear();
  rejects(noNormals, defaults, "no normals");
  const PointCloud fine = sampleSphere(100, 0.0, 1);
  SlimFitParams bad;
  bad.degree = 4;
  rejects(fine, bad, "degree 4");
  bad = {};
  bad.tErr = -1.0;
  rejects(fine, bad, "negative T_err");
  bad = {};
  bad.levels = 0;
  rejects(fine, bad, "no levels");
}
