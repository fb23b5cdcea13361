// --method slim and `isopoint slim build` (issue 14): the model drawn from a noisy point sphere and
// from a volume's PSS samples, measured against the analytic sphere and against the volume PSS;
// the .slim file written by the CLI and read back; bad requests refused with nothing written.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>

#include "app/render_command.h"
#include "core/slim_lod.h"
#include "fixtures.h"
#include "test_support.h"
#include "volumes/points.h"
#include "volumes/slim_file.h"

using namespace isopoint;

namespace {

RenderSettings slimSettings(const std::string& input, const std::string& method = "slim") {
  RenderSettings s;
  s.input = input;
  s.method = method;
  s.width = s.height = 160;
  return s;
}

}  // namespace

TEST(SlimMethod, APointSphereComesBackAsTheSphereWithItsCurvature) {
  // Issue 14's figures: R = 20, 20 000 points; with sigma = 0.1 hits within 0.1 % of R RMS
  // (0.02 mm), normals within 1 degree, mean H = 1/R within 2 %; with sigma = 0 within 0.02 %.
  for (double sigma : {0.1, 0.0}) {
    SCOPED_TRACE(sigma);
    // The blended curvature comes from the CPU reference (the GL stages blend positions and normals).
    RenderSettings s = slimSettings("synthetic-points:sphere,n=64,radius=20,count=20000,sigma=" + std::to_string(sigma));
    s.backend = "cpu";
    const RenderRun run = runRender(s);
    ASSERT_TRUE(run.error);
    EXPECT_LT(run.error->rmsVox, sigma > 0 ? 0.02 : 0.004);
    EXPECT_LT(run.error->normalMeanDeg, 1.0);
    EXPECT_GE(run.error->coverage, 0.995);  // no holes against the true sphere's pixels
    ASSERT_TRUE(run.curvatureMeans);
    EXPECT_NEAR(run.curvatureMeans->x, 1.0 / 20.0, 0.02 / 20.0);
    EXPECT_NEAR(run.curvatureMeans->y, 1.0 / 400.0, 0.04 / 400.0);
    EXPECT_EQ(run.counter("slim_points"), 20000u);
    EXPECT_GT(run.counter("leaves"), 50u);
    EXPECT_LT(run.counter("leaves"), 2000u);  // sparse: a few hundred surfels stand for 20 000 points
    EXPECT_GT(run.timingsMs.at("build"), 0.0);
    EXPECT_EQ(run.nanPixels, 0u);
  }
}

TEST(SlimMethod, AVolumeSlimIsNearerTheTruthThanTheRayCasterAndNearThePss) {
  // The volume path: the PSS samples of every crossing cell, fitted once, against the PSS itself
  // and the ray caster on the same camera. Issue 14 asks for an error against truth <= 1.5 x the
  // PSS's: the torus 0.0053 against 0.0039 voxel at 160^2, the sphere 0.0015 against 0.0014 (with
  // the order-3 crossings, whose straight lines on some edges put a few samples 0.09 voxel off,
  // the sphere's SLIM was 0.0068: 4.9x).
  for (const char* spec : {"synthetic:sphere,n=64", "synthetic:torus,n=64"}) {
    SCOPED_TRACE(spec);
    const RenderRun slim = runRender(slimSettings(spec));
    const RenderRun pss = runRender(slimSettings(spec, "pss"));
    const RenderRun ray = runRender(slimSettings(spec, "raycast"));
    ASSERT_TRUE(slim.error && pss.error && ray.error);
    EXPECT_LT(slim.error->rmsVox, ray.error->rmsVox);
    EXPECT_LE(slim.error->rmsVox, 1.5 * pss.error->rmsVox);
    EXPECT_LE(slim.error->normalMeanDeg, 1.5 * pss.error->normalMeanDeg);
    EXPECT_GE(slim.error->coverage, pss.error->coverage - 0.005);
    EXPECT_GT(slim.counter("slim_points"), 1000u);
    EXPECT_LT(slim.counter("surfels"), slim.counter("slim_points") / 5);
    // The sampling (the volume's PSS samples) is part of the build, timed apart from the fit.
    EXPECT_GT(slim.timingsMs.at("build_samples"), 0.0);
    EXPECT_LT(slim.timingsMs.at("build_samples"), slim.timingsMs.at("build"));
  }
}

TEST(SlimMethod, TheGlStagesDrawWhatTheCpuReferenceDraws) {
  // Issue 14: GPU and CPU agree on >= 99 % of hit pixels, positions within 1e-3 of the bounding
  // radius (float against double: root bracketing, the weights, the blend).
  // Both cameras: the footprints follow each projection (share/shaders/slim.vert); degree 2
  // meets the ray in a quadratic solved in closed form, degree 3 in a bracketed cubic. Small
  // footprints are drawn as point sprites, large ones and those at the window's edge as quads:
  // the close view draws both (and says so in its counters), the others almost only points.
  struct Case {
    const char* spec;
    bool ortho;
    int degree;
    double distance;
    double pointShareLo, pointShareHi;  // the share of the drawn surfels that are point sprites
  };
  const char* sphere = "synthetic-points:sphere,n=64,radius=20,count=20000,sigma=0.1";
  for (const Case& k : {Case{sphere, false, 2, 3.0, 0.9, 1.0}, Case{sphere, false, 3, 3.0, 0.9, 1.0}, Case{sphere, false, 2, 1.3, 0.05, 0.5},
                        Case{"synthetic:torus,n=64", false, 2, 3.0, 0.9, 1.0}, Case{"synthetic:torus,n=64", true, 2, 3.0, 0.9, 1.0}}) {
    SCOPED_TRACE(std::string(k.spec) + (k.ortho ? " ortho" : " perspective") + " degree " + std::to_string(k.degree) +
                 " distance " + std::to_string(k.distance));
    RenderSettings s = slimSettings(k.spec);
    s.camera.ortho = k.ortho;
    s.camera.distance = k.distance;
    s.slim.degree = k.degree;
    s.backend = "gpu";
    const RenderRun g = runRender(s);
    s.backend = "cpu";
    const RenderRun c = runRender(s);
    ASSERT_EQ(g.hits.position.size(), c.hits.position.size());
    Bounds drawn;  // the bounding radius of what was drawn
    for (const glm::vec4& p : c.hits.position)
      if (p.w > 0.5f) drawn.add(glm::dvec3(p));
    const double radius = 0.5 * glm::length(drawn.hi - drawn.lo);
    // Float against double leaves most hits far closer than the 1e-3: 2e-5 catches a
    // footprint that misses part of a surfel's surface (its blend then lacks that surfel's weight
    // near the rim: 99th percentile 1.5e-4 with the orthographic footprint shrunk to 0.7 of it).
    std::size_t either = 0, both = 0, close = 0, veryClose = 0;
    for (std::size_t i = 0; i < g.hits.position.size(); ++i) {
      const bool hg = g.hits.position[i].w > 0.5f, hc = c.hits.position[i].w > 0.5f;
      either += hg || hc;
      if (!(hg && hc)) continue;
      ++both;
      const double apart = glm::length(glm::vec3(g.hits.position[i]) - glm::vec3(c.hits.position[i]));
      close += apart <= 1e-3 * radius;
      veryClose += apart <= 2e-5 * radius;
    }
    EXPECT_GT(both, 2000u);
    EXPECT_GE(double(both), 0.99 * double(either));
    EXPECT_GE(double(close), 0.99 * double(both));
    EXPECT_GE(double(veryClose), 0.99 * double(both));
    EXPECT_EQ(g.nanPixels, 0u);
    const std::uint64_t points = g.counter("drawn_points"), surfelsDrawn = g.counter("drawn");
    EXPECT_GE(double(points), k.pointShareLo * double(surfelsDrawn));
    EXPECT_LE(double(points), k.pointShareHi * double(surfelsDrawn));
  }
}

TEST(SlimMethod, ACloudWithoutNormalsGetsEstimatedOutwardNormals) {
  // The points of the sphere without their normals: PCA and propagation give them back, outward,
  // so the model is the sphere's (its curvature positive) and the run says what was estimated.
  RenderSettings s = slimSettings("synthetic-points:sphere,n=64,radius=20,count=20000,sigma=0,normals=none");
  s.backend = "cpu";
  const RenderRun run = runRender(s);
  ASSERT_TRUE(run.error && run.curvatureMeans);
  EXPECT_LT(run.error->rmsVox, 0.02);
  EXPECT_LT(run.error->normalMeanDeg, 1.0);
  EXPECT_NEAR(run.curvatureMeans->x, 1.0 / 20.0, 0.02 / 20.0);
  bool noted = false;
  for (const std::string& n : run.notes) noted = noted || n.find("normals estimated") != std::string::npos;
  EXPECT_TRUE(noted);
}

TEST(SlimMethod, SlimBuildWritesAModelThatInfoAndTheReaderOpen) {
  test::TempFolder dir("slim_build");
  const std::string model = dir.path("sphere.slim");
  const test::CliResult built =
      test::runIsopoint("slim build synthetic-points:sphere,n=64,radius=20,count=5000,sigma=0.05 --degree 3 -o " + model);
  ASSERT_EQ(built.code, 0) << built.output;
  const SlimModel m = loadSlim(model, 0);
  EXPECT_EQ(m.degree, 3);
  EXPECT_GT(m.leafCount(), 10u);
  EXPECT_NE(built.output.find(std::to_string(m.size()) + " surfels"), std::string::npos) << built.output;
  // Every leaf centre lies near the sphere it was fitted to (a property of the file's content).
  std::size_t leaves = 0;
  double worstCentre = 0;
  for (const Surfel& s : m.surfels) {
    if (!s.leaf) continue;
    ++leaves;
    worstCentre = std::max(worstCentre, std::abs(glm::length(s.centre - glm::dvec3(31.5)) - 20.0));
  }
  EXPECT_EQ(leaves, m.leafCount());
  EXPECT_LT(worstCentre, 0.3);
  // A .slim is a scene: rendered as it is, without a fit, by the default method of its kind.
  RenderSettings r = slimSettings(model, "");
  const RenderRun drawn = runRender(r);
  EXPECT_EQ(drawn.method, "slim");
  EXPECT_EQ(drawn.sceneKind, SceneKind::Slim);
  EXPECT_EQ(drawn.counter("surfels"), m.size());
  EXPECT_EQ(drawn.timingsMs.count("build"), 0u);  // no fit ran
  EXPECT_EQ(drawn.counter("slim_points"), 0u);
  EXPECT_GT(drawn.hitPixels, 2000u);
  // Every hit lies on the sphere the model was fitted to.
  std::size_t hits = 0;
  double worstHit = 0;
  for (const glm::vec4& p : drawn.hits.position) {
    if (!(p.w > 0.5f)) continue;
    ++hits;
    worstHit = std::max(worstHit, std::abs(glm::length(glm::dvec3(p) - glm::dvec3(31.5)) - 20.0));
  }
  EXPECT_EQ(hits, drawn.hitPixels);
  EXPECT_LT(worstHit, 0.3);
  const test::CliResult info = test::runIsopoint("info " + model);
  EXPECT_EQ(info.code, 0) << info.output;
  EXPECT_NE(info.output.find("SLIM model"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("degree       3"), std::string::npos) << info.output;
}

// A budget too small for the whole build makes `slim build` run in slabs (and say how many), and
// the model it writes is still the sphere.
TEST(SlimMethod, SlimBuildRunsInSlabsWithinTheMemoryBudget) {
  test::TempFolder dir("slim_slabs");
  const std::string model = dir.path("sphere.slim");
  // 200 000 points: 10.4 MB held as a cloud (52 B a point, render_command.cpp renderBytesPerPoint)
  // and 11.2 MB for the whole build; 17 MB leaves 7.4, where a slab may take 0.46 - 0.2 of the
  // 16 MB it needs with its copy: 4 slabs (core/slim_fit.h slimSlabsFor).
  const test::CliResult built =
      test::runIsopoint("slim build synthetic-points:sphere,n=64,radius=20,count=200000,sigma=0.05 --max-memory 17M -o " + model);
  ASSERT_EQ(built.code, 0) << built.output;
  const int expected = 4;
  EXPECT_NE(built.output.find("(" + std::to_string(expected) + " slabs)"), std::string::npos) << built.output;
  const SlimModel m = loadSlim(model, 0);
  double worstCentre = 0;
  for (const Surfel& s : m.surfels)
    if (s.leaf) worstCentre = std::max(worstCentre, std::abs(glm::length(s.centre - glm::dvec3(31.5)) - 20.0));
  EXPECT_LT(worstCentre, 0.3);
  // --slabs says it outright.
  const test::CliResult three =
      test::runIsopoint("slim build synthetic-points:sphere,n=64,radius=20,count=5000 --slabs 3 -o " + model);
  ASSERT_EQ(three.code, 0) << three.output;
  EXPECT_NE(three.output.find("(3 slabs)"), std::string::npos) << three.output;
}

TEST(SlimMethod, BadRequestsAreRefusedAndWriteNothing) {
  test::TempFolder dir("slim_refusals");
  const std::string model = dir.path("m.slim");
  // Too few points to fit: exit 1 with the input named.
  const test::CliResult few = test::runIsopoint("slim build synthetic-points:sphere,n=32,count=5 -o " + model);
  EXPECT_EQ(few.code, 1) << few.output;
  EXPECT_NE(few.output.find("synthetic-points:sphere,n=32,count=5"), std::string::npos) << few.output;
  // Usage errors: exit 2.
  EXPECT_EQ(test::runIsopoint("slim build synthetic-points:sphere,n=32 -o " + dir.path("m.txt")).code, 2);
  EXPECT_EQ(test::runIsopoint("slim build synthetic-points:sphere,n=32 --degree 4 -o " + model).code, 2);
  EXPECT_FALSE(std::filesystem::exists(model));
  EXPECT_FALSE(std::filesystem::exists(dir.path("m.txt")));
  // It samples iso-surfaces: a gradient surface is a usage error.
  const test::CliResult gradient = test::runIsopoint("render synthetic:sphere,n=32 --method slim --gradient 0.5");
  EXPECT_EQ(gradient.code, 2) << gradient.output;
}

TEST(SlimMethod, CurvatureMapsShowTheBlendedCurvaturesSigns) {
  // Issue 14's colour maps, on GPU frames (the curvature from the CPU blend at each hit pixel's
  // ray), through coolwarm: convex red, concave blue. The torus's Gaussian curvature is positive
  // on its outer half and negative on its inner half; the point sphere's mean curvature is 1/R
  // everywhere, which the symmetric range (+-the 90th percentile of |H|) reports.
  RenderSettings s = slimSettings("synthetic:torus,n=64");
  s.shading.colourMap = ColourMap::GaussianCurvature;
  const RenderRun torus = runRender(s);
  ASSERT_TRUE(torus.colourRange);
  const glm::dvec3 centre(31.5);
  const double R = 16.0, r = 6.4;
  std::size_t outer = 0, outerRed = 0, inner = 0, innerBlue = 0;
  for (std::size_t i = 0; i < torus.hits.position.size(); ++i) {
    if (torus.hits.position[i].w < 0.5f) continue;
    const glm::dvec3 p = glm::dvec3(torus.hits.position[i]) - centre;
    const double rho = std::hypot(p.x, p.y);
    const std::uint8_t* c = &torus.rgba[4 * i];
    if (rho > R + 0.6 * r) ++outer, outerRed += c[0] > c[2] + 10;
    if (rho < R - 0.6 * r) ++inner, innerBlue += c[2] > c[0] + 10;
  }
  ASSERT_GT(outer, 500u);
  ASSERT_GT(inner, 100u);
  EXPECT_GT(double(outerRed), 0.95 * double(outer));
  EXPECT_GT(double(innerBlue), 0.95 * double(inner));
  // The range is the 90th percentile of |K| at the hits: the same statistic of the torus's true
  // K = cos(v) / (r (R + r cos v)), cos v = (rho - R) / r, at the same hits.
  std::vector<double> trueK;
  for (std::size_t i = 0; i < torus.hits.position.size(); ++i) {
    if (torus.hits.position[i].w < 0.5f) continue;
    const glm::dvec3 p = glm::dvec3(torus.hits.position[i]) - centre;
    const double cosv = std::clamp((std::hypot(p.x, p.y) - R) / r, -1.0, 1.0);
    trueK.push_back(std::abs(cosv / (r * (R + r * cosv))));
  }
  std::sort(trueK.begin(), trueK.end());
  const double want = trueK[std::size_t(0.9 * double(trueK.size() - 1))];
  EXPECT_NEAR(torus.colourRange->y, want, 0.1 * want);

  RenderSettings sphere = slimSettings("synthetic-points:sphere,n=64,radius=20,count=20000,sigma=0");
  sphere.shading.colourMap = ColourMap::MeanCurvature;
  const RenderRun h = runRender(sphere);
  ASSERT_TRUE(h.colourRange);
  EXPECT_NEAR(h.colourRange->y, 1.0 / 20.0, 0.05 / 20.0);
  std::size_t hits = 0, red = 0;
  for (std::size_t i = 0; i < h.hits.position.size(); ++i)
    if (h.hits.position[i].w > 0.5f) ++hits, red += h.rgba[4 * i] > h.rgba[4 * i + 2] + 10;
  EXPECT_GT(double(red), 0.95 * double(hits));
  // Only the SLIM has blended curvature.
  RenderSettings pss = slimSettings("synthetic:torus,n=32", "pss");
  pss.shading.colourMap = ColourMap::MaxCurvature;
  EXPECT_THROW((void)runRender(pss), UsageError);
}

TEST(SlimMethod, FrustumCullingDrawsFewerSurfelsAndKeepsTheImage) {
  // Issue 14's per-frame choice of surfels: close up, the balls outside the view are not drawn,
  // and the image is still the CPU reference's (which casts every pixel against every leaf).
  RenderSettings s = slimSettings("synthetic:phantom,n=64");
  s.camera.distance = 1.3;
  s.slimLod = 0;  // culling alone: every leaf in view is drawn
  s.backend = "gpu";
  const RenderRun g = runRender(s);
  s.backend = "cpu";
  const RenderRun c = runRender(s);
  EXPECT_LT(g.counter("drawn"), g.counter("leaves") * 9 / 10);
  std::size_t either = 0, both = 0;
  for (std::size_t i = 0; i < g.hits.position.size(); ++i) {
    const bool hg = g.hits.position[i].w > 0.5f, hc = c.hits.position[i].w > 0.5f;
    either += hg || hc, both += hg && hc;
  }
  EXPECT_GT(both, 20000u);
  EXPECT_GE(double(both), 0.99 * double(either));
  // From afar every leaf is in view.
  s.backend = "gpu";
  s.camera.distance = 4;
  const RenderRun far = runRender(s);
  EXPECT_EQ(far.counter("drawn"), far.counter("leaves"));
}

// Level of detail (paper 002 section 3's per-frame cut): from afar the coarse covers whose
// surfaces depart from their leaves' by at most the threshold on screen stand for them, fewer
// surfels are drawn, and the image keeps the leaves' pixels and, within the threshold and the
// sampling, their depth; the CPU reference draws the same cut.
TEST(SlimMethod, LevelOfDetailDrawsCoversFromAfarAndKeepsTheSurface) {
  RenderSettings s = slimSettings("synthetic:phantom,n=64");
  s.width = s.height = 200;
  s.camera.distance = 8;
  s.backend = "gpu";
  s.slimLod = 0;
  const RenderRun leaves = runRender(s);
  s.slimLod = 1.0;
  const RenderRun lod = runRender(s);
  s.backend = "cpu";
  const RenderRun cpu = runRender(s);
  std::printf("[slim lod] drawn %llu of %llu leaves\n", static_cast<unsigned long long>(lod.counter("drawn")),
              static_cast<unsigned long long>(leaves.counter("drawn")));
  EXPECT_EQ(leaves.counter("drawn"), leaves.counter("leaves"));
  EXPECT_LT(double(lod.counter("drawn")), 0.9 * double(leaves.counter("drawn")));
  EXPECT_EQ(cpu.counter("drawn"), lod.counter("drawn"));  // every ball is in view from afar
  auto agree = [](const RenderRun& a, const RenderRun& b, std::size_t& both) {
    std::size_t either = 0;
    both = 0;
    for (std::size_t i = 0; i < a.hits.position.size(); ++i) {
      const bool ha = a.hits.position[i].w > 0.5f, hb = b.hits.position[i].w > 0.5f;
      either += ha || hb, both += ha && hb;
    }
    return double(both) / double(std::max<std::size_t>(either, 1));
  };
  std::size_t both = 0;
  EXPECT_GE(agree(lod, cpu, both), 0.99) << "GL and CPU draw the same cut";
  EXPECT_GE(agree(leaves, lod, both), 0.995) << "the covers close the surface the leaves close";
  ASSERT_GT(both, 1000u);
  ASSERT_TRUE(lod.camera);
  std::vector<double> apart;  // where both hit, in pixels at the hit
  for (std::size_t i = 0; i < lod.hits.position.size(); ++i) {
    if (!(lod.hits.position[i].w > 0.5f && leaves.hits.position[i].w > 0.5f)) continue;
    const glm::dvec3 a(lod.hits.position[i]), b(leaves.hits.position[i]);
    apart.push_back(glm::distance(a, b) / pixelScale(*lod.camera, b));
  }
  std::sort(apart.begin(), apart.end());
  const double p99 = apart[std::size_t(0.99 * double(apart.size() - 1))];
  std::printf("[slim lod] hits apart: median %.3f px, 99th percentile %.3f px\n", apart[apart.size() / 2], p99);
  // The deviation is along the normal; along a grazing ray it stretches, hence the slack.
  EXPECT_LT(apart[apart.size() / 2], 0.5);
  EXPECT_LT(p99, 3.0);
}

// Issue 14: on a real CT (the tooth at its default iso and the CLI's default camera), the SLIM
// fitted once to the volume's PSS samples draws the PSS's own surface: within 0.1 voxel RMS of the
// PSS image where both hit, at 256^2 and 512^2, and nearer it than the ray caster's image is.
// Pixels on the PSS image's contours (a 4-neighbour missing or more than 2 voxels away) are left
// out of the RMS, for both methods alike: there a shift of the contour by a fraction of a pixel
// moves the hit to another sheet tens of voxels behind, whatever the method (measured over all
// pixels both hit, the SLIM's RMS reads 0.5 voxel from a few dozen such pixels, at a median of
// 0.03).
TEST(SlimMethod, TheToothsSlimLiesOnThePssImageWhereBothHit) {
  const std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  for (int size : {256, 512}) {
    SCOPED_TRACE(size);
    RenderSettings s = slimSettings(data + "/volumes/tooth/tooth.nhdr");
    s.width = s.height = size;
    s.camera.fitDistance = true;  // the CLI's default framing
    const RenderRun slim = runRender(s);
    s.method = "pss";
    const RenderRun pss = runRender(s);
    s.method = "raycast";
    const RenderRun ray = runRender(s);
    const HitImage& ref = pss.hits;
    auto onContour = [&](int x, int y) {
      const glm::dvec3 p(ref.position[std::size_t(y) * size + x]);
      for (auto [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        const int X = x + dx, Y = y + dy;
        if (X < 0 || Y < 0 || X >= size || Y >= size || !ref.hit(X, Y)) return true;
        if (glm::length(glm::dvec3(ref.position[std::size_t(Y) * size + X]) - p) > 2.0) return true;
      }
      return false;
    };
    struct Apart {
      std::size_t both = 0, either = 0, contour = 0, inside = 0;
      double sum2 = 0;
    };
    auto apart = [&](const HitImage& img) {
      Apart a;
      for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
          a.either += img.hit(x, y) || ref.hit(x, y);
          if (!(img.hit(x, y) && ref.hit(x, y))) continue;
          ++a.both;
          if (onContour(x, y)) {
            ++a.contour;
            continue;
          }
          const std::size_t i = std::size_t(y) * size + x;
          const glm::dvec3 d = glm::dvec3(img.position[i]) - glm::dvec3(ref.position[i]);  // mm, = voxels here
          a.sum2 += glm::dot(d, d);
          ++a.inside;
        }
      return a;
    };
    const Apart a = apart(slim.hits), b = apart(ray.hits);
    const double slimRms = std::sqrt(a.sum2 / double(a.inside)), rayRms = std::sqrt(b.sum2 / double(b.inside));
    std::printf("tooth %d^2: %zu of %zu pixels both hit, %zu on the contours; off them the SLIM lies %.4f voxel RMS from the "
                "PSS, the ray caster %.4f\n", size, a.both, a.either, a.contour, slimRms, rayRms);
    EXPECT_GE(double(a.both), 0.99 * double(a.either));
    EXPECT_LT(double(a.contour), 0.2 * double(a.both));  // the contours are a thin share of the image
    EXPECT_LT(slimRms, 0.1);
    EXPECT_LT(slimRms, rayRms);
  }
}

// --ridges (paper 002 Fig. 12: ridges of kmax maxima, ravines of kmin minima, in the image plane):
// on a cube's points the ridges follow the cube's edges and there are hardly any ravines (it is
// convex); a sphere and a torus, whose principal curvatures are even, have no crests at all.
TEST(SlimMethod, RidgesFollowACubesEdgesAndEvenBodiesHaveNone) {
  const std::string cube = "synthetic-points:cube,count=20000";
  RenderSettings s = slimSettings(cube);
  s.width = s.height = 256;
  s.slimCrests = true;
  const RenderRun run = runRender(s);
  ASSERT_TRUE(run.crests);
  // The cube from its own points: they lie on its faces.
  const Bounds box = makeSyntheticPoints(cube).bounds();
  const glm::dvec3 c = box.centre(), half = 0.5 * (box.hi - box.lo);
  auto edgeDistance = [&](const glm::dvec3& p) {  // to the nearest of the 12 edges
    glm::dvec3 gap = half - glm::abs(p - c);     // per axis, how far inside the faces' planes
    std::array<double, 3> g{std::max(gap.x, 0.0), std::max(gap.y, 0.0), std::max(gap.z, 0.0)};
    std::sort(g.begin(), g.end());
    return std::hypot(g[0], g[1]);               // the two nearest faces meet at that edge
  };
  // Ridge pixels per distance from the edges, and the truth's edge pixels that have one near.
  std::vector<glm::ivec2> ridges;
  std::size_t nearEdge = 0, truthEdge = 0, truthFound = 0;
  const double edgeBand = 0.05 * half.x;
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      const std::size_t i = std::size_t(y) * s.width + x;
      const bool ridge = run.rgba[4 * i + 2] == 230 && run.rgba[4 * i] == 30;
      if (ridge) ridges.push_back({x, y}), nearEdge += edgeDistance(glm::dvec3(run.hits.position[i])) < edgeBand;
    }
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      const std::size_t i = std::size_t(y) * s.width + x;
      if (!run.hits.hit(x, y) || edgeDistance(glm::dvec3(run.hits.position[i])) > 0.01 * half.x) continue;
      ++truthEdge;
      truthFound += std::any_of(ridges.begin(), ridges.end(), [&](glm::ivec2 r) { return std::abs(r.x - x) <= 2 && std::abs(r.y - y) <= 2; });
    }
  std::printf("cube: %zu ridge and %zu ravine pixels (threshold %.4g /mm); %zu ridges within %.2f mm of an edge; %zu of %zu edge pixels "
              "have a ridge within 2 pixels\n", run.crests->ridges, run.crests->ravines, run.crests->threshold, nearEdge, edgeBand,
              truthFound, truthEdge);
  EXPECT_EQ(ridges.size(), run.crests->ridges);
  EXPECT_GT(double(nearEdge), 0.8 * double(ridges.size()));
  EXPECT_GT(double(truthFound), 0.8 * double(truthEdge));
  EXPECT_LT(double(run.crests->ravines), 0.1 * double(run.crests->ridges));
  for (const char* even : {"synthetic-points:sphere,count=20000", "synthetic-points:torus,count=20000"}) {
    SCOPED_TRACE(even);
    RenderSettings e = slimSettings(even);
    e.slimCrests = true;
    const RenderRun r = runRender(e);
    ASSERT_TRUE(r.crests);
    EXPECT_EQ(r.crests->ridges + r.crests->ravines, 0u);
    EXPECT_GT(r.hitPixels, 5000u);
  }
  s.method = "pss";
  EXPECT_THROW((void)runRender(s), UsageError);
}

// slim.vert's point footprints (sprites, or the legacy rule's whole-pixel squares where the
// context has it: gpu/point_rule.h) must hold every pixel whose ray meets the surfel's surface in
// its alpha-ball. Isolated flat surfels leave no neighbour to hide a short footprint: GL and the
// CPU reference (which has no footprint) must hit the same pixels but for float ties at the rims.
TEST(SlimMethod, PointFootprintsHoldEveryPixelOfIsolatedSurfels) {
  SlimModel model;
  model.degree = 2;
  for (int j = 0; j < 5; ++j)
    for (int i = 0; i < 5; ++i) {
      Surfel s;
      s.centre = glm::dvec3(4.0 * i + 0.37 * j, 4.0 * j + 0.23 * i, 0.0);  // sub-pixel offsets vary
      s.radius = 1.0 + 0.05 * (i + j);
      s.level = 1;
      model.surfels.push_back(s);
    }
  std::vector<HitImage> images;
  std::vector<std::uint64_t> points;
  for (const char* backend : {"gpu", "cpu"}) {
    RenderSettings s = slimSettings("");
    s.backend = backend;
    const RenderRun run = renderScene(Scene::slim(model), s);
    images.push_back(run.hits);
    points.push_back(run.counter("drawn_points"));
  }
  EXPECT_GE(points[0], 20u);  // the GL frame drew most surfels as points (not those at the window's edge)
  std::size_t cpuHits = 0, differ = 0;
  for (std::size_t i = 0; i < images[0].position.size(); ++i) {
    const bool g = images[0].position[i].w > 0.5f, c = images[1].position[i].w > 0.5f;
    cpuHits += c, differ += g != c;
  }
  std::printf("isolated surfels: %zu CPU hit pixels, %zu differ on the GL side\n", cpuHits, differ);
  EXPECT_GT(cpuHits, 25u * 20u);
  EXPECT_LT(double(differ), 0.01 * double(cpuHits));
}
