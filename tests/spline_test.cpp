// The spline mode (issue 16, paper 000): the per-frame choice within a point budget, checked on
// an orbit against the paper's guarantees, and the drawn points against the dense tessellation of
// the same patches with the same camera: no holes at the chosen size, holes one size smaller.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "app/render_command.h"
#include "core/patch_sampling.h"
#include "core/spline_select.h"
#include "test_support.h"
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
  for (std::uint64_t budget : {std::uint64_t(20000), std::uint64_t(90000)}) {
    SCOPED_TRACE(budget);
    std::vector<int> previous;
    for (int frame = 0; frame < 120; ++frame) {
      const Camera camera = orbitCamera(set, 3.0 * frame);
      const SplineFrame& f = selector.select(camera, budget);
      ASSERT_TRUE(f.budgetMet);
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
      const auto [lo, hi] = std::minmax_element(f.patchSizes.begin(), f.patchSizes.end());
      for (std::size_t i = 0; i < f.patchSizes.size() && !previous.empty(); ++i)
        EXPECT_LE(std::abs(f.patchSizes[i] - previous[i]), 1) << "frame " << frame;
      EXPECT_EQ(total, f.total);
      EXPECT_LE(total, budget);
      EXPECT_LE(*hi - *lo, 1);
      if (f.level > 0) EXPECT_GT(selector.totalAtLevel(f.level - 1), budget) << "frame " << frame;  // no smaller size fits
      previous = f.patchSizes;
    }
  }
}

TEST(SplineMethod, TheTeapotsPointsCoverTheTessellatedTeapotAtTheirSizeAndNotOneBelow) {
  // The paper's Fig. 9 as a test: the chosen size d leaves no holes against the dense
  // tessellation drawn with the same camera; d - 1 does.
  std::vector<std::string> inputs = {kPatchDemoInput};
  if (const std::string data = test::dataDir(); !data.empty())
    for (const char* f : {"teacup.bpt", "teaspoon.bpt", "sphere.bpt"}) inputs.push_back(data + "/bezier/bpt/" + f);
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
    std::size_t covered = 0, referencePixels = 0;
    for (std::size_t i = 0; i < reference.hits.position.size(); ++i)
      if (reference.hits.position[i].w > 0.5f) ++referencePixels, covered += points.hits.position[i].w > 0.5f;
    ASSERT_GT(referencePixels, 5000u);
    EXPECT_GE(double(covered) / double(referencePixels), 0.999) << covered << " of " << referencePixels;
    // and the splats stand on the surface: within the point size of the reference surface
    EXPECT_LE(points.spline->screenErrorMeanPx, 0.5 * points.spline->pointSizeMax);
    s.pointSizeOffset = -1;
    const RenderRun smaller = runRender(s);
    std::size_t coveredSmaller = 0;
    for (std::size_t i = 0; i < reference.hits.position.size(); ++i)
      coveredSmaller += reference.hits.position[i].w > 0.5f && smaller.hits.position[i].w > 0.5f;
    EXPECT_LT(double(coveredSmaller) / double(referencePixels), 0.999) << coveredSmaller << " of " << referencePixels;
  }
}
