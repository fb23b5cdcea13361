// Where the iso-value crosses a lattice edge (share/shaders/kernel/crossings.glsl, README "Beyond
// the paper"): against the analytic crossing of a blurred step, of a parabola and of walls thinner
// than the four samples; and on the demo, whose skull showed rings in the fits' normals, against
// the ray caster's normals.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <vector>

#include "app/render_command.h"
#include "core/kernel_cpp.h"
#include "core/kernel_dialect_end.h"
#include "core/pss.h"
#include "core/shapes.h"
#include "test_support.h"
#include "volumes/load.h"

using namespace isopoint;

namespace {

double normalCdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

// The step f(x) = Phi((x - mu) / sigma) (or its mirror) sampled at x = -2..3, with the iso-value
// crossing the edge [0, 1] at t: mu follows from iso by bisection on std::erfc (independent of the
// kernel's approximations).
struct Step {
  double f[6];  // at x = -2, -1, 0, 1, 2, 3
  double iso;
};

Step blurredStep(double sigma, double iso, double t, bool falling) {
  double lo = -20, hi = 20;  // z with Phi(z) = iso
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (normalCdf(mid) < iso ? lo : hi) = mid;
  }
  const double z = 0.5 * (lo + hi), mu = t - sigma * z;
  Step s{};
  s.iso = falling ? 1.0 - iso : iso;
  for (int i = 0; i < 6; ++i) {
    const double v = normalCdf((double(i - 2) - mu) / sigma);
    s.f[i] = falling ? 1.0 - v : v;
  }
  return s;
}

double crossing(const Step& s, int order) {
  return kernel::crossingAlongEdge(s.f[0], s.f[1], s.f[2], s.f[3], s.f[4], s.f[5], true, s.iso, order);
}

// Peak-to-peak and largest error of a crossing order over the phases t of the edge.
struct Spread {
  double peakToPeak = 0, worst = 0;
};
Spread spreadOver(double sigma, double iso, bool falling, int order) {
  double lo = 1e9, hi = -1e9;
  Spread out;
  for (int k = 0; k < 40; ++k) {
    const double t = (k + 0.5) / 40.0;
    const double e = crossing(blurredStep(sigma, iso, t, falling), order) - t;
    lo = std::min(lo, e), hi = std::max(hi, e);
    out.worst = std::max(out.worst, std::abs(e));
  }
  out.peakToPeak = hi - lo;
  return out;
}

}  // namespace

TEST(CrossingApproximations, ErfAndItsInverseHoldTheirPublishedBounds) {
  for (int i = 0; i <= 4000; ++i) {
    const double x = -4.0 + 8.0 * i / 4000.0;
    EXPECT_NEAR(kernel::erfApprox(x), std::erf(x), 2e-7) << x;
  }
  for (int i = 1; i < 2000; ++i) {
    const double y = -1.0 + 2.0 * i / 2000.0;
    EXPECT_NEAR(std::erf(kernel::erfinvApprox(y)), y, 1e-7) << y;
  }
}

// A CT or MR edge: the blurred step's crossing recovered to a few thousandths of a voxel at any
// phase, iso and direction (order 3), where the straight line is off by up to a quarter of a voxel
// with a phase-dependent part that shows as rings, and the quadratic lies between. Where the iso
// lies in the tail of a step sharper than the lattice (blur 0.5 at 15 %) the far values are too
// flat to place the step: there the quadratic stays, still under the straight line's ripple.
TEST(EdgeCrossing, TheBlurredStepsCrossingIsExactWhereTheStraightLineRipples) {
  for (double sigma : {0.5, 0.75, 1.0, 1.5})
    for (double iso : {0.5, 0.3, 0.15})
      for (bool falling : {false, true}) {
        const Spread linear = spreadOver(sigma, iso, falling, 1), quadratic = spreadOver(sigma, iso, falling, 2),
                     step = spreadOver(sigma, iso, falling, 3);
        SCOPED_TRACE(testing::Message() << "blur " << sigma << ", iso " << iso << (falling ? ", falling" : ", rising"));
        EXPECT_GT(linear.peakToPeak, 0.01);
        EXPECT_LT(quadratic.peakToPeak, 0.7 * linear.peakToPeak);
        EXPECT_LE(step.peakToPeak, quadratic.peakToPeak + 1e-12);
        const bool tail = sigma < 0.75 && iso < 0.2;
        EXPECT_LT(step.worst, tail ? quadratic.worst + 1e-12 : sigma >= 0.75 ? 2e-3 : 4e-3);
        EXPECT_LT(step.peakToPeak, (tail ? 0.7 : 0.1) * linear.peakToPeak);
      }
}

// Order 2 is the mean of the parabolas through (fm, f0, f1) and (f0, f1, f2): on a parabola that
// rises across all four samples it is that parabola, so its root is exact.
TEST(EdgeCrossing, TheQuadraticCrossingOfAParabolaIsItsRoot) {
  for (double a : {-0.2, 0.05, 0.3}) {
    const auto p = [&](double x) { return a * x * x + x; };  // rises on [-1, 2] for these a
    const double iso = p(0.37);
    const double t = kernel::crossingAlongEdge(p(-2), p(-1), p(0), p(1), p(2), p(3), false, iso, 2);
    EXPECT_NEAR(t, 0.37, 1e-12) << a;
    const double linear = kernel::crossingAlongEdge(p(-2), p(-1), p(0), p(1), p(2), p(3), false, iso, 1);
    EXPECT_NEAR(linear, (iso - p(0)) / (p(1) - p(0)), 1e-15) << a;
  }
}

// Walls thinner than the samples: a one-voxel sheet, a shell whose far wall is two voxels on, a
// ripple. The values do not rise throughout, so every order keeps the straight line (the thin
// walls' hits stay on their near face: tests/pss_test.cpp PssHardCases).
TEST(EdgeCrossing, WallsThinnerThanTheSamplesKeepTheStraightLine) {
  struct Case {
    double f[6];
    double iso;
  };
  for (const Case& c : {Case{{0, 0, 0, 1, 0, 0}, 0.9}, Case{{0, 0, 1, 0, 0, 0}, 0.9}, Case{{0, 0.1, 0.3, 0.8, 0.7, 0.2}, 0.5},
                        Case{{0.5, 0.2, 0.1, 0.6, 0.9, 0.3}, 0.4}})
    for (int order : {2, 3}) {
      const double linear = (c.iso - c.f[2]) / (c.f[3] - c.f[2]);
      EXPECT_DOUBLE_EQ(kernel::crossingAlongEdge(c.f[0], c.f[1], c.f[2], c.f[3], c.f[4], c.f[5], true, c.iso, order), linear)
          << c.f[2] << "," << c.f[3] << " order " << order;
    }
  // A monotone edge whose values two voxels out leave the step (a shell 2.5 voxels thick seen from
  // outside): no blurred step fits, the quadratic stays.
  const Step shell = blurredStep(0.6, 0.3, 0.4, false);
  const double f3 = 0.4;  // the far wall's fall, where the step would be ~1
  EXPECT_LT(kernel::profileCrossing(shell.f[0], shell.f[1], shell.f[2], shell.f[3], shell.f[4], f3, shell.iso), 0.0);
  EXPECT_EQ(kernel::crossingAlongEdge(shell.f[0], shell.f[1], shell.f[2], shell.f[3], shell.f[4], f3, true, shell.iso, 3),
            kernel::crossingAlongEdge(shell.f[0], shell.f[1], shell.f[2], shell.f[3], shell.f[4], f3, true, shell.iso, 2));
}

// The CPU build tables each crossing edge of the crossing cells' bricks once
// (tabulateEdgeCrossings): every entry is the crossing of the values along its edge's line, with
// six of them where the grid holds them, four at one voxel from the border and the straight line at
// the border; edges that do not cross read -1; and a fit that reads the table lands where one that
// computes every crossing does. Grids of 40 and 41 voxels a side: the second has one brick more
// of voxels than of cells.
TEST(EdgeCrossingTable, HoldsEachEdgesCrossingAsTheFitsWouldComputeIt) {
  for (int n : {40, 41}) {
    const Sphere sphere(glm::dvec3(0.45 * n), 0.38 * n, 0.8);
    test::VolumeFixture fx(test::gridFrom({n, n, n}, glm::dvec3(1.0), [&](const glm::dvec3& p) { return sphere.value(p); }), 0.5);
    const PssVolume vol = fx.volume();
    PssParams params;
    const glm::ivec3 bricks = (fx.grid.dims + 7) / 8;
    const EdgeCrossingTable table = tabulateEdgeCrossings(vol, params, std::vector<char>(std::size_t(bricks.x) * bricks.y * bricks.z, 1));
    std::size_t crossing = 0, six = 0;
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x)
          for (int axis = 0; axis < 3; ++axis) {
            const glm::ivec3 v(x, y, z);
            const auto value = [&](int offset) {
              glm::ivec3 w = v;
              w[axis] += offset;
              return double(fx.grid.at(w.x, w.y, w.z));
            };
            const double got = table.at(v, axis);
            if (v[axis] + 1 >= n || (value(0) < 0.5) == (value(1) < 0.5)) {
              EXPECT_EQ(got, -1.0);
              continue;
            }
            ++crossing;
            const bool four = v[axis] >= 1 && v[axis] + 2 < n, all = v[axis] >= 2 && v[axis] + 3 < n;
            six += all;
            const double expected =
                !four ? (0.5 - value(0)) / (value(1) - value(0))
                      : kernel::crossingAlongEdge(all ? value(-2) : 0.0, value(-1), value(0), value(1), value(2), all ? value(3) : 0.0,
                                                  all, 0.5, 3);
            EXPECT_NEAR(got, expected, 1e-6) << x << "," << y << "," << z << " axis " << axis;
          }
    EXPECT_GT(crossing, 1000u);
    EXPECT_GT(six, crossing / 2);
    PssVolume tabled = vol;
    tabled.edgeCrossings = &table;
    const PssConstants c = pssConstants(params, fx.grid);
    for (double dx : {0.0, 3.3, -7.1}) {
      const glm::dvec3 r = glm::dvec3(0.45 * n) + glm::dvec3(0.38 * n + 0.3, dx, 0.5 * dx);
      const Projection a = pssProject(vol, params, c, r), b = pssProject(tabled, params, c, r);
      ASSERT_EQ(a.status, PssStatus::Hit) << dx;
      ASSERT_EQ(b.status, PssStatus::Hit) << dx;
      EXPECT_LT(glm::length(a.point - b.point), 1e-5) << dx;
    }
  }
}

namespace {

// The normals' ripple at each pixel whose 7 x 7 neighbourhood is all hit and within `reach` mm of
// its own hit (one smooth piece of surface: no rim, no hole, no wall behind): the distance of its
// normal to the neighbourhood's mean; -1 elsewhere. Rings in the shading are this, a few pixels wide.
std::vector<double> normalRipple(const HitImage& h, double reach) {
  std::vector<double> out(std::size_t(h.width) * h.height, -1.0);
  for (int y = 3; y + 3 < h.height; ++y)
    for (int x = 3; x + 3 < h.width; ++x) {
      glm::dvec3 mean(0.0);
      const glm::dvec3 centre(h.position[std::size_t(y) * h.width + x]);
      double far = 0;
      bool all = true;
      for (int dy = -3; dy <= 3 && all; ++dy)
        for (int dx = -3; dx <= 3; ++dx) {
          if (!h.hit(x + dx, y + dy)) {
            all = false;
            break;
          }
          const std::size_t i = std::size_t(y + dy) * h.width + (x + dx);
          mean += glm::dvec3(h.normal[i]);
          far = std::max(far, glm::length(glm::dvec3(h.position[i]) - centre));
        }
      if (!all || far > reach) continue;
      out[std::size_t(y) * h.width + x] = glm::length(glm::dvec3(h.normal[std::size_t(y) * h.width + x]) - mean / 49.0);
    }
  return out;
}

// The RMS of a ripple image over the pixels `where` is at most `limit` (and both are measured).
double rmsWhere(const std::vector<double>& ripple, const std::vector<double>& where, double limit) {
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < ripple.size(); ++i)
    if (ripple[i] >= 0 && where[i] >= 0 && where[i] <= limit) sum += ripple[i] * ripple[i], ++n;
  return n ? std::sqrt(sum / double(n)) : 0.0;
}

}  // namespace

// Issue 12: "no visible rings on the demo". The demo's skull (a 0.75-voxel blur, sharper than the
// synthetic shapes' 1 voxel) showed concentric rings in the PSS's shading where the ray caster's
// Sobel normals showed none: the fits inherited the straight-line crossings' phase error. Where the
// ray caster's normals are smooth, the straight-line crossings' ripple 11 times as much as its,
// the blurred-step crossings 1.4 times (0.08 degrees; at 384^2 the shading's high-pass on the
// skull's right side reads 1.39 grey levels against the ray caster's 1.41 and 2.08 with straight
// lines).
TEST(EdgeCrossing, TheDemosNormalsRippleNoMoreThanTheRayCastersWhereStraightLinesRing) {
  RenderSettings s;
  s.width = s.height = 256;
  s.camera.view = ViewPreset::Orbit;
  s.camera.distance = 3;
  s.camera.fitDistance = false;
  const Grid demo = makeSynthetic(kDemoInput);
  RenderSettings linear = s, ray = s;
  linear.pss.crossingOrder = 1;
  ray.method = "raycast";
  const double reach = 6.0 * demo.spacing.x;
  const RenderRun pss = renderGrid(demo, s, &test::headlessContext()), straight = renderGrid(demo, linear, &test::headlessContext()),
                  caster = renderGrid(demo, ray, &test::headlessContext());
  ASSERT_GT(caster.hitPixels, 10000u);
  const std::vector<double> pr = normalRipple(pss.hits, reach), sr = normalRipple(straight.hits, reach),
                            cr = normalRipple(caster.hits, reach);
  // Where the ray caster's normals are smooth (its ripple at most its median: away from the orbits'
  // rims and the silhouette, where both follow real detail).
  std::vector<double> sorted;
  for (double v : cr)
    if (v >= 0) sorted.push_back(v);
  ASSERT_GT(sorted.size(), 5000u);
  std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(sorted.size() / 2), sorted.end());
  const double median = sorted[sorted.size() / 2];
  const double ripple = rmsWhere(pr, cr, median), straightRipple = rmsWhere(sr, cr, median), casterRipple = rmsWhere(cr, cr, median);
  std::printf("demo normals' ripple where the ray caster's is at most its median: PSS %.5f, straight-line crossings %.5f, ray caster %.5f\n",
              ripple, straightRipple, casterRipple);
  EXPECT_LE(ripple, 1.6 * casterRipple);  // measured 1.4x
  EXPECT_GT(straightRipple, 5.0 * casterRipple);  // measured 11x: the rings
  EXPECT_LT(ripple, 0.2 * straightRipple);
  EXPECT_EQ(pss.pss.crossingOrder, 3);
}
