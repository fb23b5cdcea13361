// The spline mode (issue 16, paper 000): the per-frame choice within a point budget, checked on
// an orbit against the paper's guarantees, and the drawn points against the dense tessellation of
// the same patches with the same camera: no holes at the chosen size, holes one size smaller.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include "app/render_command.h"
#include "core/metrics.h"
#include "core/patch_sampling.h"
#include "core/spline_select.h"
#include "test_support.h"
#include "volumes/load.h"
#include "volumes/patch_files.h"

using namespace isopoint;

namespace {

Camera orbitCamera(const PatchSet& set, double azimuth, int size = 512) {
  CameraSpec spec;
  spec.azimuthDeg = azimuth;
  spec.elevationDeg = 25.0;
  const Bounds b = Scene::patches(set).bounds();
  return Camera(spec, b.lo, b.hi, size, size);
}

RenderSettings splineSettings(const std::string& input, const std::string& method) {
  RenderSettings s;
  s.input = input;
  s.method = method;
  s.width = s.height = 384;
  return s;
}

}  // namespace

TEST(PixelScale, MovingAPointByTheScaleMovesItsImageByOnePixelAtLeast) {
  // Paper 000 eq. 1: g is the shortest object length whose projection is one pixel. Check it by
  // projecting p and p + g t for many directions t: the longest image step is one pixel.
  CameraSpec spec;
  const Camera camera(spec, glm::dvec3(-1.0), glm::dvec3(1.0), 400, 300);
  const glm::dmat4 vp = camera.projection() * camera.view();
  auto pixel = [&](const glm::dvec3& q) {
    const glm::dvec4 c = vp * glm::dvec4(q, 1.0);
    return glm::dvec2((c.x / c.w * 0.5 + 0.5) * camera.width(), (c.y / c.w * 0.5 + 0.5) * camera.height());
  };
  for (const glm::dvec3& p : {glm::dvec3(0.0), glm::dvec3(0.8, -0.6, 0.5), glm::dvec3(-0.9, 0.9, -0.9)}) {
    const double g = pixelScale(camera, p);
    double longest = 0.0;
    for (int a = 0; a < 24; ++a)
      for (int b = 0; b < 12; ++b) {
        const double th = M_PI * (b + 0.5) / 12, ph = 2.0 * M_PI * a / 24;
        const glm::dvec3 t(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
        longest = std::max(longest, glm::length(pixel(p + 1e-3 * g * t) - pixel(p)) / 1e-3);
      }
    EXPECT_NEAR(longest, 1.0, 0.02) << p.x << " " << p.y << " " << p.z;
  }
}

TEST(ReferenceError, AGapThatShowsAFartherSurfaceIsAHoleAndAnOverhangIsNot) {
  // Two planes facing the camera, the reference showing the near one on every pixel. The image
  // shows the near plane except: one pixel empty (a hole), one pixel the far plane (a gap seen
  // through: a hole), and one pixel a splat standing in front of the near plane (an overhang, no
  // hole).
  CameraSpec spec;
  const Camera camera(spec, glm::dvec3(-1.0), glm::dvec3(1.0), 16, 16);
  const auto planeAt = [&](double t) {
    HitImage img = HitImage::empty(16, 16);
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 16; ++x) {
        const Ray r = camera.ray(x + 0.5, y + 0.5);
        const double along = t / glm::dot(r.dir, camera.forward());
        img.position[std::size_t(y) * 16 + x] = glm::vec4(glm::vec3(r.origin + along * r.dir), 1.0f);
      }
    return img;
  };
  const double nearDepth = camera.depth(glm::dvec3(0.0));
  const HitImage reference = planeAt(nearDepth), farPlane = planeAt(nearDepth + 1.5), inFront = planeAt(nearDepth - 0.02);
  HitImage image = reference;
  image.position[3 * 16 + 3] = glm::vec4(0.0f);
  image.position[8 * 16 + 8] = farPlane.position[8 * 16 + 8];
  image.position[12 * 16 + 5] = inFront.position[12 * 16 + 5];
  const ReferenceError e = compareWithReference(image, reference, camera, 1);
  EXPECT_EQ(e.referencePixels, 256u);
  EXPECT_EQ(e.holes, 2u);
  EXPECT_EQ(e.seeThrough, 1u);
  EXPECT_NEAR(e.coverage, 1.0 - 2.0 / 256.0, 1e-12);
}

TEST(BudgetSelector, AnOrbitNeverExceedsTheBudgetAndKeepsThePapersGuarantees) {
  // Section 4.2: every frame within the budget C; any two point sizes within one (Claim 3); and
  // with the previous frame's sizes as the start, sizes move by at most one a frame. The choice
  // is also the tightest the round-robin allows: one step smaller overshoots the budget.
  const PatchSet set = utahTeapot();
  PresampleOptions options;
  options.d0 = defaultD0(set, options.metric);
  const std::vector<PatchSamples> samples = presamplePatches(set, options);
  const SampleRegions regions = sampleRegions(set, samples);
  BudgetSelector selector(samples, regions);
  struct Record {
    std::vector<int> sizes;
    int walked = 0, spread = 0, level = 0;
    std::uint64_t oneBelow = 0;
  };
  auto orbit = [&](std::uint64_t budget) {
    SCOPED_TRACE(budget);
    std::vector<Record> records;
    for (int frame = 0; frame < 120; ++frame) {
      const Camera camera = orbitCamera(set, 3.0 * frame);
      const SplineFrame& f = selector.select(camera, budget);
      EXPECT_TRUE(f.budgetMet);
      std::uint64_t total = 0;
      for (std::size_t r = 0; r < regions.regions.size(); ++r) {
        total += f.counts[r];
        const std::size_t patch = regions.regions[r].patch;
        EXPECT_EQ(f.pointSizes[r], f.patchSizes[patch]);
        // each region's prefix meets its size: its covering radius is within the pixel scale's share
        const std::size_t prefix = selector.regionPrefix(r, f.patchSizes[patch]);
        if (prefix > 0 && prefix < samples[patch].samples.size())
          EXPECT_LE(samples[patch].prefixRadius(prefix), 0.5 * selector.regionScale(r) * f.patchSizes[patch] * (1 + 1e-9));
        // and the count is that prefix's share of the region's samples, counted here by hand
        std::uint32_t inPrefix = 0;
        for (std::uint32_t k : regions.regions[r].samples) inPrefix += k < prefix;
        EXPECT_EQ(f.counts[r], inPrefix);
      }
      EXPECT_EQ(total, f.total);
      EXPECT_LE(total, budget);
      // a patch held up by its floor (its whole list too coarse for the view) draws at least that
      // size; the others are the ones the budget sets
      Record rec;
      rec.sizes = f.patchSizes;
      int lo = BudgetSelector::kMaxPointSize, hi = 0;
      for (std::size_t i = 0; i < f.patchSizes.size(); ++i) {
        EXPECT_GE(f.patchSizes[i], selector.patchFloor(i));
        const bool held = f.patchSizes[i] == selector.patchFloor(i) && selector.patchFloor(i) > 1;
        rec.walked += !held;
        lo = std::min(lo, f.patchSizes[i]), hi = std::max(hi, f.patchSizes[i]);
      }
      rec.spread = hi - lo;
      rec.level = f.level;
      rec.oneBelow = selector.totalAtLevel(std::max(f.level - 1, 0));
      records.push_back(std::move(rec));
    }
    return records;
  };
  // Where pre-sampling outruns the budget (90 000 points here): within the budget, floors respected.
  (void)orbit(90000);
  // Where the budget binds on every patch (20 000): Claim 3 on every frame, the tightest level
  // (one size smaller overshoots), and sizes that move by at most one a frame on this smooth orbit.
  const std::vector<Record> bound = orbit(20000);
  for (std::size_t frame = 0; frame < bound.size(); ++frame) {
    EXPECT_EQ(bound[frame].walked, int(set.patches.size())) << "frame " << frame;
    EXPECT_LE(bound[frame].spread, 1) << "frame " << frame;
    EXPECT_GT(bound[frame].level, 0) << "frame " << frame;
    EXPECT_GT(bound[frame].oneBelow, 20000u) << "frame " << frame;
  }
  for (std::size_t frame = 1; frame < bound.size(); ++frame)
    for (std::size_t i = 0; i < set.patches.size(); ++i)
      EXPECT_LE(std::abs(bound[frame].sizes[i] - bound[frame - 1].sizes[i]), 1) << "frame " << frame << " patch " << i;
}

TEST(SplineMethod, TheTeasetsPointsCoverTheTessellationAtTheirSizeAndNotTwoBelow) {
  // The chosen size d leaves no holes against the dense tessellation drawn with the same camera.
  std::vector<std::string> inputs = {kPatchDemoInput};
  if (const std::string data = test::dataDir(); !data.empty())
    for (const char* f : {"teacup.bpt", "teaspoon.bpt", "sphere.bpt"}) inputs.push_back(data + "/bezier/bpt/" + f);
  std::vector<std::uint64_t> holesOneSmaller;
  for (const std::string& input : inputs) {
    SCOPED_TRACE(input);
    const RenderRun reference = runRender(splineSettings(input, "tessellate"));
    RenderSettings s = splineSettings(input, "spline");
    s.budget = 60000;
    const RenderRun points = runRender(s);
    ASSERT_TRUE(points.spline);
    EXPECT_LE(points.spline->pointsDrawn, s.budget);
    EXPECT_EQ(points.counter("points_drawn"), points.spline->pointsDrawn);
    EXPECT_EQ(points.nanPixels, 0u);
    // Holes are the reference's pixels the points leave empty or let a farther surface show through
    // (the render's own comparison with its tessellation, core/metrics.h).
    const std::size_t referencePixels = reference.hitPixels;
    ASSERT_GT(referencePixels, 5000u);
    EXPECT_GE(points.spline->referenceCoverage, 0.999) << points.spline->referenceHoles << " holes";
    // and the splats stand on the surface: within the point size of the reference surface
    EXPECT_LE(points.spline->screenErrorMeanPx, 0.5 * points.spline->pointSizeMax);
    // The paper's Fig. 9 has holes at d - 1. Here the teapot, teacup and teaspoon show a few there
    // (mostly a model's inside through gaps in its wall), the sphere first at d - 2 (README).
    auto holesAt = [&](int offset) {
      s.pointSizeOffset = offset;
      const RenderRun smaller = runRender(s);
      return smaller.spline ? smaller.spline->referenceHoles : 0;
    };
    const std::uint64_t oneSmaller = holesAt(-1), twoSmaller = holesAt(-2);
    std::printf("[ spline   ] %s: d %d-%d leaves %llu holes of %zu reference pixels, d - 1 %llu, d - 2 %llu\n", input.c_str(),
                points.spline->pointSizeMin, points.spline->pointSizeMax, (unsigned long long)points.spline->referenceHoles,
                referencePixels, (unsigned long long)oneSmaller, (unsigned long long)twoSmaller);
    holesOneSmaller.push_back(oneSmaller);
    EXPECT_GT(twoSmaller, 0u);
  }
  // the embedded teapot (always the first input) already leaves holes one size smaller
  ASSERT_FALSE(holesOneSmaller.empty());
  EXPECT_GT(holesOneSmaller.front(), 0u);
}

TEST(SplineMethod, RoundPointsCoverOnlyPixelsTheirSquaresCoverAndFewer) {
  // --point-shape round (its own shader variant, ROUND_POINTS) draws the same samples at the same
  // sizes as discs of diameter d: every pixel a disc covers its square covers too, and the square's
  // corners beyond d/2 are left out. Larger points (offset 2) make the corners several pixels.
  RenderSettings s = splineSettings(kPatchDemoInput, "spline");
  s.budget = 20000;
  s.pointSizeOffset = 2;
  const RenderRun square = runRender(s);
  s.roundPoints = true;
  const RenderRun round = runRender(s);
  ASSERT_TRUE(square.spline && round.spline);
  EXPECT_EQ(round.spline->pointsDrawn, square.spline->pointsDrawn);
  EXPECT_EQ(round.spline->pointSizeMax, square.spline->pointSizeMax);
  std::size_t roundOnly = 0, squareHits = 0, roundHits = 0;
  for (std::size_t i = 0; i < square.hits.position.size(); ++i) {
    const bool sq = square.hits.position[i].w > 0.5f, rd = round.hits.position[i].w > 0.5f;
    squareHits += sq, roundHits += rd, roundOnly += rd && !sq;
  }
  ASSERT_GT(squareHits, 5000u);
  EXPECT_EQ(roundOnly, 0u);
  EXPECT_LT(roundHits, squareHits);
  EXPECT_EQ(round.nanPixels, 0u);
}

TEST(PatchSeams, EveryEdgeOfAClosedModelIsSharedAndBothSidesShadeAlike) {
  // The BPT sphere is closed: every edge that does not collapse to a point meets another patch's,
  // and on a shared edge the blended normals of the two sides are the same vector.
  const std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "no ../shared/data";
  const PatchSet set = loadPatches(data + "/bezier/bpt/sphere.bpt", 0);
  const PatchSeams seams(set);
  std::size_t edges = 0;
  for (const BezierPatch& p : set.patches)
    for (int e = 0; e < 4; ++e) {
      const glm::dvec2 a = e == 0 ? glm::dvec2(0, 0) : e == 1 ? glm::dvec2(1, 0) : e == 2 ? glm::dvec2(0, 1) : glm::dvec2(0, 0);
      const glm::dvec2 b = e == 0 ? glm::dvec2(1, 0) : e == 1 ? glm::dvec2(1, 1) : e == 2 ? glm::dvec2(1, 1) : glm::dvec2(0, 1);
      const glm::dvec2 m = 0.5 * (a + b);
      const glm::dvec3 pa = evaluatePatch(p, a.x, a.y), pm = evaluatePatch(p, m.x, m.y);
      edges += glm::length(pa - pm) > 1e-9;  // a collapsed edge (a pole) is a point
    }
  EXPECT_EQ(seams.linkCount(), edges);
  // on every patch boundary point, the normal from this patch equals the normal from the neighbour
  // found by position: the sphere's outward radial direction
  for (std::size_t i = 0; i < set.patches.size(); ++i)
    for (double t : {0.1, 0.37, 0.5, 0.81})
      for (const glm::dvec2& d : {glm::dvec2(t, 0.0), glm::dvec2(1.0, t), glm::dvec2(t, 1.0), glm::dvec2(0.0, t)}) {
        const glm::dvec3 p = evaluatePatch(set.patches[i], d.x, d.y);
        const glm::dvec3 n = seams.normal(i, d.x, d.y);
        EXPECT_GT(glm::dot(n, glm::normalize(p)), 0.999) << i << " " << d.x << " " << d.y;
      }
}

TEST(SplineMethod, TheUniformBaselineStaysWithinTheBudgetAndLeavesNoHoles) {
  // --spline-sampling uniform: equal (u, v) grids per patch in view, sized to close their cells.
  const RenderRun reference = runRender(splineSettings(kPatchDemoInput, "tessellate"));
  RenderSettings s = splineSettings(kPatchDemoInput, "spline");
  s.uniformSampling = true;
  s.budget = 30000;
  const RenderRun uniform = runRender(s);
  ASSERT_TRUE(uniform.spline);
  EXPECT_LE(uniform.spline->pointsDrawn, s.budget);
  EXPECT_GT(uniform.spline->pointsDrawn, s.budget * 3 / 4);  // k x k a patch, k as large as fits
  std::size_t covered = 0, referencePixels = 0;
  for (std::size_t i = 0; i < reference.hits.position.size(); ++i)
    if (reference.hits.position[i].w > 0.5f) ++referencePixels, covered += uniform.hits.position[i].w > 0.5f;
  EXPECT_GE(double(covered) / double(referencePixels), 0.999) << covered << " of " << referencePixels;
}

TEST(SplineMethod, ABudgetBelowTheCornersIsDrawnWholeAndACloseCameraLeavesNoHoles) {
  // Fewer points than the patches' corners: the prefixes are cut, and the cut hands out the whole
  // budget rather than rounding most regions down to nothing.
  RenderSettings s = splineSettings(kPatchDemoInput, "spline");
  s.budget = 100;
  const RenderRun few = runRender(s);
  ASSERT_TRUE(few.spline);
  EXPECT_FALSE(few.spline->budgetMet);
  EXPECT_EQ(few.spline->pointsDrawn, 100u);
  // A camera inside the model's bounding sphere, closer than the pre-sampling serves: the patches
  // next to the camera grow their points (their floor), the others keep small ones, no holes.
  s.budget = 90000;
  s.camera.distance = 0.3;
  const RenderRun close = runRender(s);
  s.method = "tessellate";
  const RenderRun reference = runRender(s);
  ASSERT_TRUE(close.spline);
  EXPECT_LT(close.spline->pointSizeMin, 4);
  std::size_t covered = 0, referencePixels = 0;
  for (std::size_t i = 0; i < reference.hits.position.size(); ++i)
    if (reference.hits.position[i].w > 0.5f) ++referencePixels, covered += close.hits.position[i].w > 0.5f;
  EXPECT_GE(double(covered) / double(referencePixels), 0.999) << covered << " of " << referencePixels;
  EXPECT_EQ(close.nanPixels, 0u);
}

TEST(PatchFiles, ProjectiveTransformsAndCoordinatesPastTheDoubleRangeAreRefused) {
  const std::string projective = "ConcatTransform [1 0 0 0.5  0 1 0 0  0 0 1 0  0 0 0 1]\n"
                                 "Patch \"bilinear\" \"P\" [0 0 0 1 0 0 0 1 0 1 1 0]\n";
  EXPECT_THROW((void)parsePatches("rib", reinterpret_cast<const std::uint8_t*>(projective.data()), projective.size(), "p.rib", 0),
               VolumeError);
  const std::string huge = "1\n1 1\n0 0 0\n3e307 0 0\n0 3e307 0\n1 1 3e307\n";
  try {
    (void)parsePatches("bpt", reinterpret_cast<const std::uint8_t*>(huge.data()), huge.size(), "huge.bpt", 0);
    ADD_FAILURE() << "a patch spanning 3e307 was read";
  } catch (const VolumeError& e) {
    EXPECT_NE(std::string(e.what()).find("huge.bpt"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1e100"), std::string::npos) << e.what();
  }
}
