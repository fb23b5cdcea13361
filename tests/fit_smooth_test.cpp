// The smoothed fits (`--fit-smooth`, README "Beyond the paper"): the shrink a binomial filter
// causes is the mean curvature flow of the surface (prefilterShrink, checked against its closed
// forms), the fits of a smoothed sphere stand where the unsmoothed sphere does once it is undone,
// linear borders keep a surface the box cuts in place, the profile sharpness follows its closed
// form, and on noisy and on sharp inputs the defaults meet issue 12's goals against the ray casters.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "app/render_command.h"
#include "core/cell_fits.h"
#include "core/fields.h"
#include "core/noise.h"
#include "core/shapes.h"
#include "test_support.h"
#include "volumes/load.h"

using namespace isopoint;
using isopoint::test::VolumeFixture;

namespace {

gpu::Context& context() { return test::headlessContext(); }

LocalPolynomial frameAt(double A, double B, double C, double turn) {
  LocalPolynomial p;
  p.u = glm::dvec3(std::cos(turn), std::sin(turn), 0.0);
  p.w = glm::dvec3(-std::sin(turn), std::cos(turn), 0.0);
  p.n = glm::dvec3(0, 0, 1);
  p.A = A;
  p.B = B;
  p.C = C;
  return p;
}

// Mean signed distance (mm, positive outside) of the fits' surface points to the sphere.
double meanRadialOffset(const CellFitTable& t, const glm::dvec3& centre, double radius) {
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t f = 0; f < t.fits.size() / 3; ++f) {
    sum += glm::length(glm::dvec3(t.fits[3 * f]) - centre) - radius;
    ++n;
  }
  return n ? sum / double(n) : 0.0;
}

// The hard-case comparison at 160^2 (the README's 256^2 camera): the defaults, the same with
// --fit-smooth off, the ray caster and the ray caster on the smoothed volume.
struct Versus {
  RenderRun pss, unsmoothed, plain, smooth;
};
// The hard-case camera at 160^2.
RenderSettings hardCaseSettings() {
  RenderSettings s;
  s.width = s.height = 160;
  s.camera.view = ViewPreset::Orbit;
  s.camera.distance = 3;
  s.camera.fitDistance = false;
  return s;
}

Versus renderVersus(const Grid& grid) {
  RenderSettings s = hardCaseSettings();
  s.countFragments = true;
  Versus v;
  v.pss = renderGrid(grid, s, &context());
  RenderSettings off = s;
  off.fitSmooth = FitSmooth::Off;
  v.unsmoothed = renderGrid(grid, off, &context());
  RenderSettings ray = s;
  ray.method = "raycast";
  v.plain = renderGrid(grid, ray, &context());
  ray.smooth = true;
  v.smooth = renderGrid(grid, ray, &context());
  return v;
}

}  // namespace

TEST(PrefilterShrink, IsTheMeanCurvatureFlowOfSpheresAndCylinders) {
  const double s2 = 0.7;  // mm^2 per axis
  // A sphere of radius R bending away from n (h = -(x^2 + y^2) / 2R) moves by s^2 / R towards its
  // centre, against n; a cylinder of radius R by half that.
  for (double R : {3.0, 10.0, 40.0}) {
    EXPECT_NEAR(prefilterShrink(frameAt(-0.5 / R, -0.5 / R, 0, 0), glm::dvec3(s2)), -s2 / R, 1e-12);
    EXPECT_NEAR(prefilterShrink(frameAt(0.5 / R, 0.5 / R, 0, 0), glm::dvec3(s2)), s2 / R, 1e-12);  // n inwards
    EXPECT_NEAR(prefilterShrink(frameAt(-0.5 / R, 0, 0, 0), glm::dvec3(s2)), -0.5 * s2 / R, 1e-12);
  }
  // A saddle of equal and opposite curvatures has no mean curvature: it stays.
  EXPECT_NEAR(prefilterShrink(frameAt(0.2, -0.2, 0, 0), glm::dvec3(s2)), 0.0, 1e-12);
  // The same surface described in a frame turned by t about n (A, B, C rotate as a quadratic form)
  // gives the same shrink under an isotropic filter, and the anisotropic one weighs each direction
  // by its own variance.
  const double A = -0.1, B = -0.03;
  for (double t : {0.3, 1.1, 2.0}) {
    const double c = std::cos(t), s = std::sin(t);
    const double At = A * c * c + B * s * s, Bt = A * s * s + B * c * c, Ct = 2 * (B - A) * s * c;
    EXPECT_NEAR(prefilterShrink(frameAt(At, Bt, Ct, t), glm::dvec3(s2)), s2 * (A + B), 1e-12) << t;
    const glm::dvec3 aniso(0.5, 2.0, 9.0);
    EXPECT_NEAR(prefilterShrink(frameAt(At, Bt, Ct, t), aniso), A * aniso.x + B * aniso.y, 1e-12) << t;
  }
}

TEST(BinomialSmooth, LinearBordersKeepALinearFieldWhereClampedOnesBendIt) {
  const Grid ramp = test::gridFrom({9, 7, 5}, {1.0, 0.5, 2.0}, [](const glm::dvec3& p) { return 0.3 * p.x - 0.7 * p.y + 0.2 * p.z + 1.0; });
  const Grid linear = binomialSmooth(ramp, SmoothBorder::Linear), clamped = binomialSmooth(ramp, SmoothBorder::Clamp);
  double worstLinear = 0, worstClamped = 0;
  for (std::size_t i = 0; i < ramp.values.size(); ++i) {
    worstLinear = std::max(worstLinear, double(std::abs(linear.values[i] - ramp.values[i])));
    worstClamped = std::max(worstClamped, double(std::abs(clamped.values[i] - ramp.values[i])));
  }
  EXPECT_LT(worstLinear, 1e-5);
  EXPECT_GT(worstClamped, 0.1);  // a quarter of a voxel step on every axis that meets a border (0.26 at the corners)
}

TEST(FitSmooth, TheFitsOfASmoothedSphereStandOnTheSphereOnceItsShrinkIsUndone) {
  const glm::dvec3 centre(23.5, 23.5, 23.5);
  const double radius = 14.0;
  const Sphere sphere(centre, radius, 1.0);
  const Grid raw = test::gridFrom({48, 48, 48}, {1, 1, 1}, [&](const glm::dvec3& p) { return sphere.value(p); });
  for (int passes : {1, 2}) {
    Grid smoothed = binomialSmooth(raw, SmoothBorder::Linear);
    for (int k = 1; k < passes; ++k) smoothed = binomialSmooth(smoothed, SmoothBorder::Linear);
    VolumeFixture f(std::move(smoothed), 0.5);
    PssVolume plain = f.volume();
    PssVolume corrected = f.volume();
    const double variance = passes * kBinomialVariance;
    corrected.prefilterVariance = glm::dvec3(variance);
    const double before = meanRadialOffset(buildCellFits(plain, PssParams{}), centre, radius);
    const double after = meanRadialOffset(buildCellFits(corrected, PssParams{}), centre, radius);
    // Uncorrected, the smoothed sphere is the flow's s^2 / R smaller (0.036 mm for one pass)...
    EXPECT_NEAR(before, -variance / radius, 0.3 * variance / radius) << passes;
    // ... and the correction leaves a fifth of that at most.
    EXPECT_LT(std::abs(after), 0.2 * variance / radius) << passes;
  }
}

TEST(ProfileSharpness, GrowsAsTheStepNarrowsAndSeparatesSharpProfilesFromSmoothOnes) {
  // The closed form for a step Phi(-d / sigma) across the lattice (an axis-aligned plane through a
  // voxel's middle): the crossing edge's jump 2 Phi(1 / 2 sigma) - 1 over it plus its neighbours'
  // 2 (Phi(3 / 2 sigma) - Phi(1 / 2 sigma)).
  auto phi = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  double previous = 0.0;
  for (double sigma : {1.5, 1.0, 0.6, 0.3, 0.15}) {
    const Grid plane = test::gridFrom({24, 24, 24}, {1, 1, 1}, [&](const glm::dvec3& p) { return phi(-(p.x - 11.5) / sigma); });
    const double centre = 2 * phi(0.5 / sigma) - 1, side = phi(1.5 / sigma) - phi(0.5 / sigma);
    const double sharp = profileSharpness(plane, 0.5);
    EXPECT_NEAR(sharp, centre / (centre + 2 * side), 1e-4) << sigma;
    EXPECT_GT(sharp, previous) << sigma;
    previous = sharp;
  }
  // The rule's threshold falls between the sharp hard cases and the default blur of 1 voxel.
  EXPECT_GT(profileSharpness(makeSynthetic("synthetic:sphere,n=48,radius=15,blur=0.3"), 0.5), kFitSmoothSharpness);
  EXPECT_LT(profileSharpness(makeSynthetic("synthetic:sphere,n=48,radius=15"), 0.5), kFitSmoothSharpness);
  EXPECT_EQ(profileSharpness(makeSynthetic("synthetic:sphere,n=48,radius=15"), 2.0), 0.0);  // no crossing
}

TEST(FitSmooth, AutoTurnsOnWithTheNoiseAndReportsItsPassesWindowAndRadius) {
  RenderSettings s;
  s.width = s.height = 64;
  s.backend = "cpu";
  for (const auto& [spec, smoothed, radius] :
       {std::tuple{"synthetic:sphere,n=40", false, 2}, std::tuple{"synthetic:sphere,n=40,noise=0.05", true, 4},
        std::tuple{"synthetic:sphere,n=40,noise=0.05,sz=3", true, 2}, std::tuple{"synthetic:sphere,n=40,blur=0.2", true, 4},
        std::tuple{"synthetic:ml,n=41", false, 2}}) {
    const RenderRun run = renderGrid(makeSynthetic(spec), s);
    EXPECT_EQ(run.fitSmoothed, smoothed) << spec;
    EXPECT_EQ(run.pss.radius, radius) << spec;
    EXPECT_EQ(run.pss.window, NeighbourWindow::Smooth) << spec;  // the box never goes with the smoothed fits
    EXPECT_EQ(run.fitSourceBytes > 0, smoothed) << spec;
  }
  EXPECT_EQ(fitSmoothPasses(0.05, glm::dvec3(1.0)), 1);
  EXPECT_EQ(fitSmoothPasses(0.10, glm::dvec3(1.0)), 2);
  EXPECT_EQ(fitSmoothPasses(0.10, glm::dvec3(0.5, 0.5, 1.5)), 1);
  // --fit-smooth off on a noisy input keeps the noise-aware box; --radius given is kept.
  s.fitSmooth = FitSmooth::Off;
  EXPECT_EQ(renderGrid(makeSynthetic("synthetic:sphere,n=40,noise=0.05"), s).pss.window, NeighbourWindow::Box);
  s.fitSmooth = FitSmooth::On;
  s.autoRadius = false;
  s.pss.radius = 3;
  const RenderRun given = renderGrid(makeSynthetic("synthetic:sphere,n=40,noise=0.05"), s);
  EXPECT_TRUE(given.fitSmoothed);
  EXPECT_EQ(given.pss.radius, 3);
}

// Sharp profiles (the hard cases' blur 0.1 and 0.3 spheres and blur 0.2 between them, 256^2 in the
// README, 160^2 here): the defaults' normals and RMS are better than the ray caster's (issue 12's
// "no lattice showing through"), all with the smoothed fits. Up to blur 0.2 their normals beat
// the unsmoothed ones', which at blur 0.1 lose to the ray caster; at 0.3 the blurred-step crossings
// beat the ray caster unsmoothed too (0.25 against 1.34 degrees), and the smoothed fits stay for the
// 3 : 1 and 5 : 1 tori's coverage (whose coarse axis reads as sharp: CellSilhouette below).
TEST(FitSmooth, OnSharpProfilesTheNormalsBeatTheRayCasters) {
  std::vector<Versus> v;
  for (const char* blur : {"0.1", "0.2", "0.3"}) {
    v.push_back(renderVersus(makeSynthetic(std::string("synthetic:sphere,n=64,radius=20,blur=") + blur)));
    const RenderRun &pss = v.back().pss, &unsmoothed = v.back().unsmoothed, &plain = v.back().plain;
    ASSERT_TRUE(pss.error && unsmoothed.error && plain.error) << blur;
    EXPECT_LE(pss.error->normalMeanDeg, plain.error->normalMeanDeg) << blur;
    EXPECT_LE(pss.error->rmsVox, plain.error->rmsVox) << blur;
    EXPECT_GE(pss.error->coverage, plain.error->coverage - 1e-4) << blur;
  }
  for (const Versus& one : v) EXPECT_TRUE(one.pss.fitSmoothed);
  EXPECT_LT(v[0].pss.error->normalMeanDeg, v[0].unsmoothed.error->normalMeanDeg);
  EXPECT_LT(v[1].pss.error->normalMeanDeg, v[1].unsmoothed.error->normalMeanDeg);
  EXPECT_GT(v[0].unsmoothed.error->normalMeanDeg, v[0].plain.error->normalMeanDeg);
  EXPECT_LT(v[2].unsmoothed.error->normalMeanDeg, v[2].plain.error->normalMeanDeg);
}

// Issue 12's goals under noise, on the hard-case inputs (README "Hard cases", 256^2 there; 160^2
// here): RMS at most 0.8x the smoothed ray caster's and 0.6x the plain one's, the fallback on at
// most 1 % of the hit pixels, coverage that of the plain ray caster; and the smoothed fits
// themselves are the reason (the same render with --fit-smooth off misses).
TEST(FitSmooth, UnderNoiseThePssBeatsBothRayCasters) {
  for (const char* shape : {"sphere,n=64,radius=12", "torus,n=64,R=12,r=4"})
    for (const char* noise : {"0.05", "0.1"}) {
      const std::string spec = std::string("synthetic:") + shape + ",sx=0.5,sy=0.5,sz=0.5,noise=" + noise;
      const Versus v = renderVersus(makeSynthetic(spec));
      const RenderRun &pss = v.pss, &unsmoothed = v.unsmoothed, &plain = v.plain, &smooth = v.smooth;
      ASSERT_TRUE(pss.error && unsmoothed.error && plain.error && smooth.error) << spec;
      EXPECT_TRUE(pss.fitSmoothed) << spec;
      EXPECT_LE(pss.error->rmsVox, 0.8 * smooth.error->rmsVox) << spec;
      EXPECT_LE(pss.error->rmsVox, 0.6 * plain.error->rmsVox) << spec;
      EXPECT_GT(unsmoothed.error->rmsVox, 0.8 * smooth.error->rmsVox) << spec;
      EXPECT_LE(double(pss.counter("fallback")), 0.01 * double(pss.hitPixels)) << spec;
      EXPECT_GE(pss.error->coverage, plain.error->coverage - 1e-4) << spec;
      EXPECT_EQ(pss.nanPixels, 0u);
    }
}

// Issue 12's normal goal on anisotropic voxels (README "Hard cases"): on clean 3 : 1 and 5 : 1 tori
// the fits' normals were 1.9x and 1.6x the ray caster's, so `--normals auto` takes the volume's
// gradient at the PSS's hits there (at most 1.5x the ray caster's, and better than the fits'
// normals), while under noise, where the fits' normals are far better than the gradient's, it keeps
// them.
TEST(GradientNormals, AutoTakesTheGradientOnCleanAnisotropicVoxelsAndTheFitsUnderNoise) {
  RenderSettings s = hardCaseSettings();
  s.countFragments = false;
  const auto render = [&](const Grid& grid, const char* method, NormalSource normals) {
    RenderSettings r = s;
    r.method = method;
    r.normals = normals;
    return renderGrid(grid, r, &context());
  };
  for (const char* sz : {"1.5", "2.5"}) {
    const Grid grid = makeSynthetic(std::string("synthetic:torus,n=64,R=12,r=4,sx=0.5,sy=0.5,sz=") + sz);
    const RenderRun pss = render(grid, "pss", NormalSource::Auto), fits = render(grid, "pss", NormalSource::Fit),
                    ray = render(grid, "raycast", NormalSource::Auto);
    ASSERT_TRUE(pss.error && fits.error && ray.error) << sz;
    EXPECT_TRUE(pss.pss.gradientNormals) << sz;
    EXPECT_FALSE(fits.pss.gradientNormals) << sz;
    EXPECT_LE(pss.error->normalMeanDeg, 1.5 * ray.error->normalMeanDeg) << sz;
    EXPECT_LT(pss.error->normalMeanDeg, fits.error->normalMeanDeg) << sz;
    EXPECT_EQ(pss.error->rmsVox, fits.error->rmsVox) << sz << ": the normals change, the hits do not";
    EXPECT_FALSE(ray.pss.gradientNormals) << sz << ": only the cell scheme reads it";
  }
  const Grid noisy = makeSynthetic("synthetic:sphere,n=64,radius=12,sx=0.5,sy=0.5,sz=1.5,noise=0.05");
  const RenderRun pss = render(noisy, "pss", NormalSource::Auto), gradient = render(noisy, "pss", NormalSource::Gradient);
  ASSERT_TRUE(pss.error && gradient.error);
  EXPECT_FALSE(pss.pss.gradientNormals);
  EXPECT_LT(pss.error->normalMeanDeg, gradient.error->normalMeanDeg);
  // Isotropic voxels keep the fits' normals (better than the gradient's on the clean sphere too).
  const Grid iso = makeSynthetic("synthetic:sphere,n=64,radius=12,sx=0.5,sy=0.5,sz=0.5");
  EXPECT_FALSE(render(iso, "pss", NormalSource::Auto).pss.gradientNormals);
}

// Issue 12's RMS goal on anisotropic voxels (README "Hard cases"): at 3 : 1 and 5 : 1, clean and at
// noise 0.05, the defaults' RMS is at most the ray caster's, their normals at most 1.5x its, their
// coverage its; on the 5 : 1 torus, whose tube (8 mm across) spans about three 2.5 mm slices, the
// weights by interpolation error take the RMS at least 15 % below that of the crossings weighed
// alike (--crossing-error 0; with linear crossings those were further off than the ray caster).
TEST(CrossingWeights, OnAnisotropicVoxelsThePssIsNearerTheTruthThanTheRayCaster) {
  RenderSettings s = hardCaseSettings();
  s.countFragments = false;
  for (const char* shape : {"sphere,n=64,radius=12", "torus,n=64,R=12,r=4"})
    for (const char* sz : {"1.5", "2.5"})
      for (const char* noise : {"0", "0.05"}) {
        const std::string spec = std::string("synthetic:") + shape + ",sx=0.5,sy=0.5,sz=" + sz + ",noise=" + noise;
        const Grid grid = makeSynthetic(spec);
        RenderSettings ray = s;
        ray.method = "raycast";
        const RenderRun pss = renderGrid(grid, s, &context()), plain = renderGrid(grid, ray, &context());
        ASSERT_TRUE(pss.error && plain.error) << spec;
        EXPECT_LE(pss.error->rmsVox, plain.error->rmsVox) << spec;
        EXPECT_LE(pss.error->normalMeanDeg, 1.5 * plain.error->normalMeanDeg) << spec;
        EXPECT_GE(pss.error->coverage, plain.error->coverage - 1e-4) << spec;
        EXPECT_EQ(pss.nanPixels, 0u) << spec;
      }
  for (const char* noise : {"0", "0.05"}) {
    const std::string spec = std::string("synthetic:torus,n=64,R=12,r=4,sx=0.5,sy=0.5,sz=2.5,noise=") + noise;
    const Grid grid = makeSynthetic(spec);
    RenderSettings ray = s, alike = s;
    ray.method = "raycast";
    alike.pss.crossingError = 0;
    const RenderRun pss = renderGrid(grid, s, &context()), plain = renderGrid(grid, ray, &context()),
                    uniform = renderGrid(grid, alike, &context());
    ASSERT_TRUE(pss.error && plain.error && uniform.error) << spec;
    EXPECT_LT(pss.error->rmsVox, 0.85 * uniform.error->rmsVox) << spec;
  }
}

// On isotropic voxels every edge is the finest, so the weights change nothing: the same hits.
TEST(CrossingWeights, IsotropicVoxelsWeighEveryCrossingAlike) {
  RenderSettings s = hardCaseSettings();
  s.countFragments = false;
  const Grid grid = makeSynthetic("synthetic:ml,n=41");
  RenderSettings alike = s;
  alike.pss.crossingError = 0;
  const RenderRun weighed = renderGrid(grid, s, &context()), uniform = renderGrid(grid, alike, &context());
  ASSERT_TRUE(weighed.error && uniform.error);
  EXPECT_EQ(weighed.error->rmsVox, uniform.error->rmsVox);
  EXPECT_EQ(weighed.error->normalMeanDeg, uniform.error->normalMeanDeg);
  EXPECT_EQ(weighed.hitPixels, uniform.hitPixels);
}

// Issue 12's coverage goal (README "Hard cases"): where a ray finds no trilinear crossing, the fits'
// surface beside its sample nearest the iso-value is drawn when it crosses the ray
// (cellSilhouetteHit; --silhouette fits, the default on anisotropic voxels). The trilinear silhouette of these tori and spheres falls short of the truth,
// so the ray caster covers less than 0.999 of the truth's pixels on some; the PSS covers at least
// 0.999 on every one at 256^2, with false hits (a hit off the true surface or on a ray that misses
// it) at most half a percent of the pixels above the ray caster's.
TEST(CellSilhouette, TheFitsReachPastTheTrilinearSilhouette) {
  RenderSettings s = hardCaseSettings();
  s.countFragments = false;
  s.width = s.height = 256;  // the README's table: at 160^2 the silhouettes' share of the pixels is larger
  for (const char* spec : {"synthetic:torus,n=64,R=12,r=4,sx=0.5,sy=0.5,sz=0.5", "synthetic:torus,n=64,R=12,r=4,sx=0.5,sy=0.5,sz=1.5",
                           "synthetic:torus,n=64,R=12,r=4,sx=0.5,sy=0.5,sz=2.5", "synthetic:sphere,n=64,radius=12,sx=0.5,sy=0.5,sz=2.5",
                           "synthetic:torus,n=64,R=12,r=4,sx=0.5,sy=0.5,sz=2.5,noise=0.05"}) {
    const Grid grid = makeSynthetic(spec);
    RenderSettings ray = s, fits = s;
    ray.method = "raycast";
    fits.silhouette = RenderSettings::Silhouette::Fits;
    const bool anisotropic = spacingIsAnisotropic(grid.spacing);
    // auto takes it on 2 : 1 voxels and more only (each ray beside the surface pays for the look)
    EXPECT_EQ(renderGrid(grid, s, &context()).pss.fitSilhouettes, anisotropic) << spec;
    const RenderRun pss = renderGrid(grid, fits, &context()), plain = renderGrid(grid, ray, &context());
    ASSERT_TRUE(pss.error && plain.error) << spec;
    std::printf("[ cells    ] %s: coverage %.4f (ray caster %.4f), false hits %.4f (%.4f)\n", spec, pss.error->coverage,
                plain.error->coverage, pss.error->falseHitRate, plain.error->falseHitRate);
    EXPECT_GE(pss.error->coverage, 0.999) << spec;
    EXPECT_GE(pss.error->coverage, plain.error->coverage) << spec;
    EXPECT_LE(pss.error->falseHitRate, plain.error->falseHitRate + 0.005) << spec;
    EXPECT_LE(pss.error->rmsVox, plain.error->rmsVox) << spec;
    RenderSettings trilinear = s;
    trilinear.silhouette = RenderSettings::Silhouette::Trilinear;
    const RenderRun without = renderGrid(grid, trilinear, &context());
    ASSERT_TRUE(without.error) << spec;
    EXPECT_LT(without.error->coverage, pss.error->coverage) << spec << ": the fits' silhouette is what covers them";
  }
}
