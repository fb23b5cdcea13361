// Paper 000's pre-sampling: the stored prefix radii are conservative (every prefix's spheres cover
// the true surface, Claim 2), non-increasing and quantised upward; flat and planar patches get the
// exact answers of section 3.2; the teapot comes out at the paper's density without NaN, repeated
// samples or runaway sampling at its collapsed edges. The properties hold under every Delaunay
// metric, and the surface metrics need markedly fewer samples than the paper's domain one.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <utility>

#include "core/kd_tree.h"
#include "core/patch_sampling.h"

using namespace isopoint;

namespace {

/// F(u, v) = (u, v, 0) scaled by `side`: a flat bilinear square.
BezierPatch flatSquare(double side = 1.0) {
  BezierPatch p;
  p.degreeU = p.degreeV = 1;
  p.control = {{0, 0, 0}, {0, side, 0}, {side, 0, 0}, {side, side, 0}};
  return p;
}

/// A bicubic patch in the plane z = 1 whose points are an affine map of (u, v): F is affine.
BezierPatch affineBicubic() {
  BezierPatch p;
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; j <= 3; ++j) p.control.push_back(glm::dvec3(1, 2, 1) + double(i) / 3 * glm::dvec3(2, 0.5, 0) + double(j) / 3 * glm::dvec3(-0.3, 1.5, 0));
  return p;
}

/// A bicubic patch in the plane z = 0 with an uneven parametrisation: flat, but F is not affine.
BezierPatch warpedPlanarBicubic() {
  BezierPatch p;
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; j <= 3; ++j) p.control.push_back({i + 0.4 * (j == 1) - 0.3 * (i == 2) * j, j + 0.5 * i * (j == 2), 0.0});
  return p;
}

/// Whether one boundary row or column of the net is a single point: F is constant along that edge.
bool hasCollapsedEdge(const BezierPatch& p) {
  const auto collapsed = [&](auto point, int count) {
    for (int k = 1; k < count; ++k)
      if (point(k) != point(0)) return false;
    return true;
  };
  const int m = p.degreeU, n = p.degreeV;
  return collapsed([&](int j) { return p.at(0, j); }, n + 1) || collapsed([&](int j) { return p.at(m, j); }, n + 1) ||
         collapsed([&](int i) { return p.at(i, 0); }, m + 1) || collapsed([&](int i) { return p.at(i, n); }, m + 1);
}

glm::dvec3 samplePosition(const BezierPatch& patch, const PackedSample& s) {
  return evaluatePatch(patch, s.u / 255.0, s.v / 255.0);
}

/// The teapot at its default d0 under one metric, computed once for the tests that only read it.
struct TeapotRun {
  PatchSet set = utahTeapot();
  double d0 = defaultD0(set);
  std::vector<PatchSamples> samples;
  double seconds = 0;
  explicit TeapotRun(SampleMetric metric) {
    const auto start = std::chrono::steady_clock::now();
    samples = presamplePatches(set, PresampleOptions{d0, 65536, metric});
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  [[nodiscard]] std::size_t total() const {
    std::size_t n = 0;
    for (const PatchSamples& s : samples) n += s.samples.size();
    return n;
  }
};

const TeapotRun& teapot(SampleMetric metric = SampleMetric::Domain) {
  static const TeapotRun domain(SampleMetric::Domain), surface(SampleMetric::Surface), local(SampleMetric::Local);
  return metric == SampleMetric::Domain ? domain : metric == SampleMetric::Surface ? surface : local;
}

const char* metricName(SampleMetric metric) {
  return metric == SampleMetric::Domain ? "Domain" : metric == SampleMetric::Surface ? "Surface" : "Local";
}

/// The mean over the samples of the distance to the nearest other sample that is not the same point.
double meanNearestNeighbour(const BezierPatch& patch, const PatchSamples& s) {
  std::vector<glm::dvec3> x;
  for (const PackedSample& p : s.samples) x.push_back(samplePosition(patch, p));
  const KdTree tree(x);
  std::vector<std::uint32_t> nearest;
  double sum = 0.0;
  std::size_t count = 0;
  for (const glm::dvec3& p : x) {
    tree.nearest(p, 3, nearest);
    double d = std::numeric_limits<double>::infinity();
    for (std::uint32_t k : nearest)
      if (glm::length(x[k] - p) > 0.0) d = std::min(d, glm::length(x[k] - p));
    if (std::isfinite(d)) {
      sum += d;
      ++count;
    }
  }
  return count ? sum / double(count) : 0.0;
}

/// The largest distance from a point of the surface (a jittered grid of side x side points over the
/// whole domain plus its boundary) to the nearest of the first n samples.
double coverageGap(const BezierPatch& patch, const PatchSamples& s, std::size_t n, int side, std::mt19937& rng) {
  std::vector<glm::dvec3> prefix;
  for (std::size_t k = 0; k < n; ++k) prefix.push_back(samplePosition(patch, s.samples[k]));
  const KdTree tree(prefix);
  std::uniform_real_distribution<double> jitter(0.0, 1.0);
  std::vector<std::uint32_t> nearest;
  double gap = 0.0;
  for (int a = 0; a <= side; ++a)
    for (int b = 0; b <= side; ++b) {
      // the boundary rows exactly, the inside jittered within its cell
      const bool edgeA = a == 0 || a == side, edgeB = b == 0 || b == side;
      const double u = std::min(1.0, (a + (edgeA ? 0.0 : jitter(rng) - 0.5)) / side);
      const double v = std::min(1.0, (b + (edgeB ? 0.0 : jitter(rng) - 0.5)) / side);
      const glm::dvec3 x = evaluatePatch(patch, u, v);
      tree.nearest(x, 1, nearest);
      gap = std::max(gap, glm::length(x - prefix[nearest[0]]));
    }
  return gap;
}

}  // namespace

TEST(RadiusQuantisation, ErrsUpwardByLessThanOneUnit) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int k = 0; k < 100000; ++k) {
    const double scale = std::exp(20.0 * unit(rng) - 10.0), radius = scale * unit(rng);
    const std::uint16_t q = quantiseRadius(radius, scale);
    ASSERT_GE(dequantiseRadius(q, scale), radius) << "scale " << scale;
    if (q > 0) {
      ASSERT_LT(dequantiseRadius(std::uint16_t(q - 1), scale), radius) << "scale " << scale;
    }
  }
  EXPECT_EQ(quantiseRadius(0.0, 2.0), 0);
  EXPECT_EQ(quantiseRadius(2.0, 2.0), 65535);
  EXPECT_EQ(dequantiseRadius(65535, 2.0), 2.0);
  EXPECT_EQ(quantiseRadius(1.0, 0.0), 0);
}

TEST(PieceSphere, FlatSquareHalfIsItsCircumcircle) {
  // A right triangle: case 3 of section 3.2, Q is the hypotenuse's midpoint, r_q half its length,
  // and F is affine, so R = Q and the sphere is that circle.
  const PieceSphere s = pieceSphere(flatSquare(2.0), {glm::dvec2(0, 0), glm::dvec2(1, 0), glm::dvec2(1, 1)});
  EXPECT_NEAR(glm::length(s.flatCentre - glm::dvec3(1, 1, 0)), 0.0, 1e-15);
  EXPECT_NEAR(s.flatRadius, std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(glm::length(s.centre - s.flatCentre), 0.0, 1e-15);
  EXPECT_NEAR(s.radius, std::sqrt(2.0), 1e-14);
  EXPECT_NEAR(glm::length(s.q - glm::dvec2(0.5, 0.5)), 0.0, 1e-15);
}

TEST(PieceSphere, PlanarPatchHasNoDeviation) {
  // Affine F: R = F(q) is Q itself, and the piece is the flat triangle, so r = r_q (acute and obtuse).
  const BezierPatch affine = affineBicubic();
  for (const auto& t : {std::array<glm::dvec2, 3>{glm::dvec2(0.1, 0.1), glm::dvec2(0.7, 0.2), glm::dvec2(0.3, 0.8)},
                        std::array<glm::dvec2, 3>{glm::dvec2(0.0, 0.0), glm::dvec2(1.0, 0.1), glm::dvec2(0.4, 0.15)}}) {
    const PieceSphere s = pieceSphere(affine, t);
    EXPECT_NEAR(glm::length(s.centre - s.flatCentre), 0.0, 1e-13);
    EXPECT_NEAR(s.radius, s.flatRadius, 1e-12 * s.flatRadius);
  }
  // Flat but unevenly parametrised: R still lies in the plane of P1 P2 P3 (no deviation off it).
  const BezierPatch warped = warpedPlanarBicubic();
  const PieceSphere s = pieceSphere(warped, {glm::dvec2(0.2, 0.1), glm::dvec2(0.9, 0.3), glm::dvec2(0.4, 0.9)});
  EXPECT_EQ(s.centre.z, 0.0);
  EXPECT_EQ(s.flatCentre.z, 0.0);
  EXPECT_GE(s.radius, s.flatRadius);
}

TEST(PieceSphere, EnclosesItsSurfacePiece) {
  // The farthest-point bound must hold at every point of the piece, not just the grid it searched:
  // random triangles of every size (slivers along the collapsed edges included), densely resampled.
  const PatchSet set = utahTeapot();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int checked = 0;
  for (std::size_t k = 0; k < set.patches.size(); ++k)
    for (int trial = 0; trial < 12; ++trial) {
      const double size = std::pow(10.0, -2.5 * unit(rng));
      const glm::dvec2 base(unit(rng) * (1 - size), trial % 3 == 0 ? 0.0 : unit(rng) * (1 - size));
      std::array<glm::dvec2, 3> t = {base, base + size * glm::dvec2(unit(rng), unit(rng) * (trial % 3 == 0 ? 0.02 : 1.0)),
                                     base + size * glm::dvec2(unit(rng), unit(rng))};
      const glm::dvec2 e1 = t[1] - t[0], e2 = t[2] - t[0];
      if (std::abs(e1.x * e2.y - e1.y * e2.x) < 1e-12) continue;
      const PieceSphere s = pieceSphere(set.patches[k], t);
      ASSERT_TRUE(std::isfinite(s.radius));
      constexpr int kSide = 80;
      for (int a = 0; a <= kSide; ++a)
        for (int b = 0; a + b <= kSide; ++b) {
          const double wa = (a + (a < kSide ? 0.5 * unit(rng) : 0.0)) / kSide, wb = std::min(1.0 - wa, double(b) / kSide);
          const glm::dvec2 p = wa * t[0] + wb * t[1] + (1.0 - wa - wb) * t[2];
          ASSERT_LE(glm::length(evaluatePatch(set.patches[k], p.x, p.y) - s.centre), s.radius) << "patch " << k << " trial " << trial;
        }
      ++checked;
    }
  EXPECT_GT(checked, 300);
}

class PresampleUnderMetric : public testing::TestWithParam<SampleMetric> {};

INSTANTIATE_TEST_SUITE_P(Metrics, PresampleUnderMetric, testing::Values(SampleMetric::Domain, SampleMetric::Surface, SampleMetric::Local),
                         [](const testing::TestParamInfo<SampleMetric>& info) { return std::string(metricName(info.param)); });

TEST_P(PresampleUnderMetric, FlatSquareNeedsOnlyItsCorners) {
  // Both halves of the first triangulation are right triangles with the square's centre as Q = R
  // and half the diagonal as radius: any d0 at or above that stops at the four corners.
  const double halfDiagonal = std::sqrt(0.5);
  const PatchSamples s = presamplePatch(flatSquare(), halfDiagonal * (1 + 1e-12), 65536, GetParam());
  ASSERT_EQ(s.samples.size(), 4u);
  EXPECT_TRUE(s.reachedD0);
  EXPECT_NEAR(s.radiusScale, halfDiagonal, 1e-14);
  EXPECT_GE(s.prefixRadius(4), halfDiagonal * (1 - 1e-15));
  const std::set<std::pair<int, int>> corners = {{0, 0}, {255, 0}, {255, 255}, {0, 255}};
  std::set<std::pair<int, int>> got;
  for (const PackedSample& p : s.samples) got.insert({p.u, p.v});
  EXPECT_EQ(got, corners);
  // a little below it the corners are not enough
  EXPECT_GT(presamplePatch(flatSquare(), 0.99 * halfDiagonal, 65536, GetParam()).samples.size(), 4u);
}

TEST_P(PresampleUnderMetric, FirstPrefixHoldsTheFirstTrianglesSpheres) {
  // Samples 0..3 are the corners, split along (0,0)-(1,1): D_3 is the larger of the two spheres,
  // and sample 4 refines that one; the stored values decode to no less than the exact radii.
  const PatchSet set = utahTeapot();
  for (std::size_t k = 0; k < set.patches.size(); k += 5) {
    const double first = std::max(pieceSphere(set.patches[k], {glm::dvec2(0, 0), glm::dvec2(1, 0), glm::dvec2(1, 1)}).cover,
                                  pieceSphere(set.patches[k], {glm::dvec2(0, 0), glm::dvec2(1, 1), glm::dvec2(0, 1)}).cover);
    const PatchSamples s = presamplePatch(set.patches[k], 0.05, 65536, GetParam());
    ASSERT_GT(s.samples.size(), 4u);
    EXPECT_GE(s.prefixRadius(4), first);
    EXPECT_GE(dequantiseRadius(s.samples[4].sphereRadius, s.radiusScale), first);
    EXPECT_LE(dequantiseRadius(s.samples[4].sphereRadius, s.radiusScale), first + s.radiusScale / 65535);
  }
}

TEST_P(PresampleUnderMetric, PointPatchNeedsOnlyItsCorners) {
  // Every control point the same: F is one point, every sphere has radius 0.
  BezierPatch point;
  point.control.assign(16, glm::dvec3(1, 2, 3));
  const PatchSamples s = presamplePatch(point, 1e-9, 65536, GetParam());
  EXPECT_EQ(s.samples.size(), 4u);
  EXPECT_TRUE(s.reachedD0);
  EXPECT_EQ(s.prefixRadius(4), 0.0);
  EXPECT_EQ(s.prefixFor(0.0), 4u);
}

TEST_P(PresampleUnderMetric, PrefixRadiiAreNonIncreasingAndEndAtD0) {
  const TeapotRun& run = teapot(GetParam());
  for (std::size_t k = 0; k < run.samples.size(); ++k) {
    const PatchSamples& s = run.samples[k];
    for (std::size_t n = 1; n < s.samples.size(); ++n) ASSERT_GE(s.samples[n - 1].prefixRadius, s.samples[n].prefixRadius) << "patch " << k;
    EXPECT_TRUE(s.reachedD0) << "patch " << k;
    // the exact D_n is <= d0; quantised upward it may exceed it by at most one unit
    if (s.reachedD0) {
      EXPECT_LE(s.prefixRadius(s.samples.size()), run.d0 + s.radiusScale / 65535) << "patch " << k;
    }
    // sample n + 1 refines the largest sphere of the triangulation of samples 0..n
    for (std::size_t n = 3; n + 1 < s.samples.size(); ++n) ASSERT_LE(s.samples[n + 1].sphereRadius, s.samples[n].prefixRadius) << "patch " << k;
  }
}

TEST_P(PresampleUnderMetric, TeapotHasNoNaNAndNoRepeatedSample) {
  const TeapotRun& run = teapot(GetParam());
  for (std::size_t k = 0; k < run.samples.size(); ++k) {
    const PatchSamples& s = run.samples[k];
    ASSERT_GE(s.samples.size(), 4u);
    EXPECT_TRUE(std::isfinite(s.radiusScale) && s.radiusScale > 0.0) << "patch " << k;
    std::set<std::pair<int, int>> seen;
    for (const PackedSample& p : s.samples) ASSERT_TRUE(seen.insert({p.u, p.v}).second) << "patch " << k << " repeats " << int(p.u) << ", " << int(p.v);
    for (std::size_t n = 4; n <= s.samples.size(); n += 97) ASSERT_TRUE(std::isfinite(s.prefixRadius(n)));
  }
}

TEST(Presample, TeapotMatchesThePapersDensity) {
  // with the paper's Delaunay criterion (the surface metrics need fewer, below)
  const TeapotRun& run = teapot(SampleMetric::Domain);
  const std::size_t total = run.total();
  std::printf("[ teapot   ] d0 %.6g: %zu samples over %zu patches in %.3f s\n", run.d0, total, run.samples.size(), run.seconds);
  EXPECT_NEAR(double(total), 129273.0, 0.2 * 129273.0);
}

TEST_P(PresampleUnderMetric, CollapsedEdgesDoNotRunAway) {
  // The lid's apex and the bottom's centre are edges along which F is constant (F_u x F_v = 0 there).
  const TeapotRun& run = teapot(GetParam());
  int degenerate = 0;
  for (std::size_t k = 0; k < run.set.patches.size(); ++k) {
    if (!hasCollapsedEdge(run.set.patches[k])) continue;
    ++degenerate;
    EXPECT_TRUE(run.samples[k].reachedD0) << "patch " << k;
    EXPECT_LT(run.samples[k].samples.size(), 65536u / 4) << "patch " << k;
  }
  EXPECT_GE(degenerate, 8);
}

TEST_P(PresampleUnderMetric, PrefixCoversTheSurface) {
  // Claim 2, what the renderer relies on: spheres of radius prefixRadius(n) at F of the first n
  // samples leave no point of the patch uncovered, for every n.
  std::mt19937 rng(11);
  const auto check = [&](const BezierPatch& patch, const PatchSamples& s, const char* what) {
    const std::size_t size = s.samples.size();
    for (std::size_t n : {std::size_t(4), std::size_t(5), std::size_t(9), std::size_t(30), size / 7, size / 2, size}) {
      if (n < 4 || n > size) continue;
      const double gap = coverageGap(patch, s, n, 64, rng);
      EXPECT_LE(gap, s.prefixRadius(n)) << what << " n " << n << " of " << size;
    }
  };
  const TeapotRun& run = teapot(GetParam());
  for (std::size_t k = 0; k < run.set.patches.size(); ++k) check(run.set.patches[k], run.samples[k], ("teapot patch " + std::to_string(k)).c_str());
  const BezierPatch square = flatSquare(3.0);
  check(square, presamplePatch(square, 0.03, 65536, GetParam()), "flat square");
}

TEST_P(PresampleUnderMetric, PrefixForIsTheSmallestPrefix) {
  const TeapotRun& run = teapot(GetParam());
  const PatchSamples& s = run.samples[5];
  const auto linear = [&](double radius) {
    for (std::size_t n = 4; n <= s.samples.size(); ++n)
      if (s.prefixRadius(n) <= radius) return n;
    return s.samples.size();
  };
  std::vector<double> radii = {0.0, 1e9, s.prefixRadius(4), s.prefixRadius(s.samples.size())};
  for (std::size_t n = 4; n <= s.samples.size(); n += 13) {
    radii.push_back(s.prefixRadius(n));
    radii.push_back(std::nextafter(s.prefixRadius(n), 0.0));
    radii.push_back(0.5 * (s.prefixRadius(n) + s.prefixRadius(n + 1)));
  }
  for (double r : radii) EXPECT_EQ(s.prefixFor(r), linear(r)) << "radius " << r;
}

TEST_P(PresampleUnderMetric, StopsAtTheSampleLimit) {
  const PatchSet set = utahTeapot();
  const PatchSamples s = presamplePatch(set.patches[0], 1e-6, 100, GetParam());
  EXPECT_EQ(s.samples.size(), 100u);
  EXPECT_FALSE(s.reachedD0);
}

TEST(Presample, ReportsProgressUpToOne) {
  PatchSet set = utahTeapot();
  set.patches.resize(6);
  std::vector<double> seen;
  const auto samples = presamplePatches(set, PresampleOptions{0.1, 65536}, [&](double f) { seen.push_back(f); });
  ASSERT_EQ(samples.size(), 6u);
  ASSERT_EQ(seen.size(), 6u);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_DOUBLE_EQ(seen.back(), 1.0);
}

TEST_P(PresampleUnderMetric, CurvePatchReachesD0) {
  // F_v = 0 everywhere: the patch is a curve, its first fundamental form singular (G = 0)
  BezierPatch curve;
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; j <= 3; ++j) curve.control.push_back({i, i * i * 0.3, 0.0});
  const PatchSamples s = presamplePatch(curve, 0.05, 65536, GetParam());
  EXPECT_TRUE(s.reachedD0);
  std::mt19937 rng(5);
  EXPECT_LE(coverageGap(curve, s, s.samples.size(), 64, rng), s.prefixRadius(s.samples.size()));
}

TEST(Presample, SurfaceMetricsNeedFewerSamples) {
  // Measured at the default d0: Domain 129,771, Surface 94,813 (73 %), Local 78,592 (61 %); the
  // bounds leave a margin for changes to the sphere bound, not for losing the metric.
  const std::size_t domain = teapot(SampleMetric::Domain).total(), surface = teapot(SampleMetric::Surface).total(),
                    local = teapot(SampleMetric::Local).total();
  for (SampleMetric m : {SampleMetric::Domain, SampleMetric::Surface, SampleMetric::Local})
    std::printf("[ teapot   ] %-7s %zu samples in %.3f s\n", metricName(m), teapot(m).total(), teapot(m).seconds);
  EXPECT_LE(double(surface), 0.78 * double(domain));
  EXPECT_LE(double(local), 0.66 * double(domain));
  EXPECT_LT(local, surface);
}

TEST(Presample, LocalMetricSpreadsTheSamplesOnTheSurface) {
  // D / (mean nearest-neighbour distance): what the point size pays for the triangles' shapes. The
  // domain metric reaches 3.4 on the rim (samples 3 times closer than D); the local one stays near 1.
  double worstDomain = 0.0, worstLocal = 0.0;
  for (std::size_t k = 0; k < teapot().set.patches.size(); ++k) {
    const BezierPatch& patch = teapot().set.patches[k];
    const PatchSamples &d = teapot(SampleMetric::Domain).samples[k], &l = teapot(SampleMetric::Local).samples[k];
    worstDomain = std::max(worstDomain, d.prefixRadius(d.samples.size()) / meanNearestNeighbour(patch, d));
    const double local = l.prefixRadius(l.samples.size()) / meanNearestNeighbour(patch, l);
    EXPECT_LE(local, 1.5) << "patch " << k;
    worstLocal = std::max(worstLocal, local);
  }
  std::printf("[ teapot   ] worst D / mean nearest neighbour: Domain %.2f, Local %.2f\n", worstDomain, worstLocal);
  EXPECT_GT(worstDomain, 2.5);
}
