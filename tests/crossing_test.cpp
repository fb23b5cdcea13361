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
  int count = 0;  // crossings measured
  double lo = 1e9, hi = -1e9;
  void add(double error) {
    lo = std::min(lo, error), hi = std::max(hi, error);
    worst = std::max(worst, std::abs(error));
    peakToPeak = hi - lo;
    ++count;
  }
};
Spread spreadOver(double sigma, double iso, bool falling, int order) {
  Spread out;
  for (int k = 0; k < 40; ++k) {
    const double t = (k + 0.5) / 40.0;
    out.add(crossing(blurredStep(sigma, iso, t, falling), order) - t);
  }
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
// ripple. The values do not rise throughout, so orders 2 and 3 keep the straight line (order 4
// takes the Lanczos-3 crossing, below; the thin walls' hits stay on their near face with either:
// tests/pss_test.cpp PssHardCases).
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

namespace {

// A wall of thickness `width` across x = centre, blurred by sigma: Phi((x - centre + width/2) /
// sigma) - Phi((x - centre - width/2) / sigma), a skull's bone in one dimension.
double wallValue(double x, double centre, double width, double sigma) {
  return normalCdf((x - centre + 0.5 * width) / sigma) - normalCdf((x - centre - 0.5 * width) / sigma);
}

// Peak-to-peak and largest error of a crossing order over a wall whose near face (where its value
// is iso) moves through the edge [0, 1] in 40 steps, rising into the wall and falling out of it.
// The face's offset from the wall's middle by bisection on wallValue.
Spread wallSpread(double width, double sigma, double iso, int order) {
  double a = 0, b = 10;
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (a + b);
    (wallValue(m, 0, width, sigma) > iso ? a : b) = m;
  }
  const double half = 0.5 * (a + b);
  Spread out;
  for (int k = 0; k < 40; ++k)
    for (bool falling : {false, true}) {
      const double face = (k + 0.5) / 40.0;  // on the edge
      double f[6];
      for (int i = 0; i < 6; ++i) {
        const double x = falling ? 1.0 - (i - 2) : i - 2;
        f[i] = wallValue(x, face + half, width, sigma);
      }
      const double truth = falling ? 1.0 - face : face;
      if ((f[2] < iso) == (f[3] < iso)) continue;  // both faces on the edge
      out.add(kernel::crossingAlongEdge(f[0], f[1], f[2], f[3], f[4], f[5], true, iso, order) - truth);
    }
  return out;
}

}  // namespace

// Order 4, the cell scheme's default: where no blurred step fits the six values (a wall thinner than five
// voxels), the crossing of their Lanczos-3 interpolant, which follows a blurred wall's profile
// where the straight line rings (a two-voxel skull at 70 % of its rise: 0.014 voxel peak to peak
// against 0.55), and the blurred step still holds on steps. Where order 3 keeps the quadratic (a
// wall three voxels thick at half its rise) the quadratic is closer: 0.012 against 0.033, both
// under the straight line's 0.057.
TEST(EdgeCrossing, ThinWallsCrossingsFollowTheirProfileWhereTheStraightLineRings) {
  // Each wall with the most order 4's peak to peak may be of order 3's: well under it above the
  // wall's middle, where order 3 keeps the straight line (measured 0.02-0.24x); at its middle
  // about order 3's or, on the three-voxel wall whose quadratic order 3 keeps, up to 2.7x it.
  struct Wall {
    double width, sigma, iso, ofOrder3;
  };
  for (const Wall& w : {Wall{1.5, 0.75, 0.5, 0.3}, Wall{1.5, 1.0, 0.5, 0.1}, Wall{2.0, 0.75, 0.5, 0.3}, Wall{2.0, 0.75, 0.7, 0.1},
                        Wall{2.0, 1.0, 0.5, 0.2}, Wall{3.0, 0.75, 0.5, 3.0}, Wall{3.0, 0.75, 0.7, 0.3}, Wall{3.0, 1.0, 0.5, 1.2},
                        Wall{3.0, 1.0, 0.7, 0.1}}) {
    const Spread linear = wallSpread(w.width, w.sigma, w.iso, 1), step = wallSpread(w.width, w.sigma, w.iso, 3),
                 lanczos = wallSpread(w.width, w.sigma, w.iso, 4);
    std::printf("wall %.1f, blur %.2f, iso %.1f: peak to peak linear %.4f, order 3 %.4f, order 4 %.4f (worst %.4f, %d crossings)\n",
                w.width, w.sigma, w.iso, linear.peakToPeak, step.peakToPeak, lanczos.peakToPeak, lanczos.worst, lanczos.count);
    SCOPED_TRACE(testing::Message() << "wall " << w.width << ", blur " << w.sigma << ", iso " << w.iso);
    EXPECT_GE(lanczos.count, 40);  // the near face crosses the edge in most of the 80 placements
    EXPECT_LT(lanczos.peakToPeak, 0.65 * linear.peakToPeak);  // measured 0.02-0.57x
    EXPECT_LT(lanczos.worst, 0.035);                           // measured 0.002-0.030
    EXPECT_LT(lanczos.peakToPeak, w.ofOrder3 * step.peakToPeak);
  }
  for (double sigma : {0.75, 1.0})
    for (double iso : {0.5, 0.3}) {
      const Spread step = spreadOver(sigma, iso, false, 3), lanczos = spreadOver(sigma, iso, false, 4);
      EXPECT_LE(lanczos.peakToPeak, step.peakToPeak + 1e-12) << sigma << " " << iso;
    }
}

// The Lanczos-3 interpolant passes through the samples, and its crossing is a root of it on the
// edge, also where the six values are a ripple or noise. Order 4 takes it there, but not on a
// single voxel rising from flat ground (a binary volume's sheet or wire: the straight line stays)
// nor on values along a line (a plane: the quadratic, exact there, stays).
TEST(EdgeCrossing, TheLanczosCrossingIsARootOfTheInterpolantOnTheEdge) {
  struct Case {
    double f[6];
    double iso;
    bool spike;
  };
  for (const Case& c : {Case{{0, 0, 0, 1, 0, 0}, 0.9, true}, Case{{0, 0, 1, 0, 0, 0}, 0.9, true}, Case{{0, 0.1, 0.3, 0.8, 0.7, 0.2}, 0.5, false},
                        Case{{0.5, 0.2, 0.1, 0.6, 0.9, 0.3}, 0.4, false}, Case{{0.9, -0.4, 0.45, 0.55, -0.3, 1.2}, 0.5, false}}) {
    const double* f = c.f;
    EXPECT_NEAR(kernel::lanczosValue(f[0], f[1], f[2], f[3], f[4], f[5], 0.0), f[2], 1e-12);
    EXPECT_NEAR(kernel::lanczosValue(f[0], f[1], f[2], f[3], f[4], f[5], 1.0), f[3], 1e-12);
    const double root = kernel::lanczosCrossing(f[0], f[1], f[2], f[3], f[4], f[5], c.iso);
    EXPECT_GE(root, 0.0);
    EXPECT_LE(root, 1.0);
    EXPECT_NEAR(kernel::lanczosValue(f[0], f[1], f[2], f[3], f[4], f[5], root), c.iso, 2e-4 * std::abs(f[3] - f[2])) << f[2] << "," << f[3];
    const double t = kernel::crossingAlongEdge(f[0], f[1], f[2], f[3], f[4], f[5], true, c.iso, 4);
    EXPECT_DOUBLE_EQ(t, c.spike ? (c.iso - f[2]) / (f[3] - f[2]) : root) << f[2] << "," << f[3];
  }
  const auto line = [](double x) { return 0.3 + 0.2 * x; };
  EXPECT_NEAR(kernel::crossingAlongEdge(line(-2), line(-1), line(0), line(1), line(2), line(3), true, line(0.37), 4), 0.37, 1e-12);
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
                                                  all, 0.5, resolvedCrossingOrder(params));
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

// The hard-case table's camera (README "Hard cases"): orbit view at 3 bounding radii, size n x n.
RenderSettings orbitSettings(int n) {
  RenderSettings s;
  s.width = s.height = n;
  s.camera.view = ViewPreset::Orbit;
  s.camera.distance = 3;
  s.camera.fitDistance = false;
  return s;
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
  RenderSettings s = orbitSettings(256);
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
  EXPECT_EQ(pss.pss.crossingOrder, 4);
}

// Thin walls cut above half their rise ("Known weak spots" before order 4: the 64^3 phantom's
// two-voxel skull showed rings where the ray caster showed none). synthetic:shell, a two-voxel wall
// blurred by 0.75 voxel cut at 70 % of its peak: with the straight line that orders 1-3 keep on
// such walls the fits' normals ring (1.75 degrees mean against the truth); with the Lanczos-3
// crossings they follow it (0.23 degrees), under the ray caster's 2.05, and so does the RMS.
TEST(EdgeCrossing, AThinWallCutAboveItsMiddleNoLongerRings) {
  RenderSettings s = orbitSettings(192);
  const Grid shell = makeSynthetic("synthetic:shell,n=64,radius=20,thickness=2,blur=0.75,level=0.7");
  RenderSettings step = s, ray = s;
  step.pss.crossingOrder = 3;
  ray.method = "raycast";
  const RenderRun pss = renderGrid(shell, s, &test::headlessContext()), stepped = renderGrid(shell, step, &test::headlessContext()),
                  caster = renderGrid(shell, ray, &test::headlessContext());
  ASSERT_TRUE(pss.error && stepped.error && caster.error);
  std::printf("shell at 70 %%: normals %.2f / %.2f / %.2f degrees, RMS %.4f / %.4f / %.4f voxel (order 4 / order 3 / ray caster)\n",
              pss.error->normalMeanDeg, stepped.error->normalMeanDeg, caster.error->normalMeanDeg, pss.error->rmsVox,
              stepped.error->rmsVox, caster.error->rmsVox);
  EXPECT_EQ(pss.pss.crossingOrder, 4);
  EXPECT_LT(pss.error->normalMeanDeg, 0.3 * stepped.error->normalMeanDeg);
  EXPECT_LT(pss.error->normalMeanDeg, 0.3 * caster.error->normalMeanDeg);
  EXPECT_LT(pss.error->rmsVox, caster.error->rmsVox);
  EXPECT_GE(pss.error->coverage, caster.error->coverage - 1e-4);
}

// Issue 12's Marschner-Lobb goal (README "Hard cases", 256^2): the PSS's RMS against the truth at
// most the ray caster's, at its coverage. At 41^3 the field's ripples are two to three voxels long:
// the four values along an edge rarely rise throughout, and the straight line that order 3 keeps
// there left the PSS at 1.01x the ray caster's (0.2881 against 0.2847); the Lanczos-3 crossings
// take it to 0.2802. At 64^3 0.141 against 0.261.
TEST(EdgeCrossing, MarschnerLobbIsNearerTheTruthThanTheRayCaster) {
  RenderSettings s = orbitSettings(256);
  s.countFragments = false;
  RenderSettings ray = s;
  ray.method = "raycast";
  for (const char* spec : {"synthetic:ml,n=41", "synthetic:ml,n=64"}) {
    const Grid ml = makeSynthetic(spec);
    const RenderRun pss = renderGrid(ml, s, &test::headlessContext()), caster = renderGrid(ml, ray, &test::headlessContext());
    ASSERT_TRUE(pss.error && caster.error) << spec;
    std::printf("%s: RMS %.4f against the ray caster's %.4f, coverage %.4f (%.4f)\n", spec, pss.error->rmsVox, caster.error->rmsVox,
                pss.error->coverage, caster.error->coverage);
    EXPECT_LE(pss.error->rmsVox, caster.error->rmsVox) << spec;
    EXPECT_GE(pss.error->coverage, caster.error->coverage - 1e-4) << spec;
  }
}
