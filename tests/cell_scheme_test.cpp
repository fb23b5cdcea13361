// The cell scheme (core/cell_fits.h): the table holds exactly the crossing cells, the blend of
// their fits is exact on a plane and continuous across the cells' octants, the drawn surface is
// nearer the analytic truth than the ray caster's and the slice passes', and the GPU draws what
// the CPU twin draws.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "app/render_command.h"
#include "core/cell_fits.h"
#include "core/raycast.h"
#include "core/shapes.h"
#include "gpu/pss_cell_method.h"
#include "gpu/pss_slice_method.h"
#include "gpu/raycast_method.h"
#include "gpu/renderer.h"
#include "test_support.h"
#include "volumes/load.h"

using namespace isopoint;
using isopoint::test::VolumeFixture;

namespace {

gpu::Context& context() { return test::headlessContext(); }

RenderSettings settings(int size, const std::string& method, const std::string& backend, PssScheme scheme) {
  RenderSettings s;
  s.width = s.height = size;
  s.method = method;
  s.backend = backend;
  s.countFragments = true;
  s.pss.scheme = scheme;
  // The twins are compared at f32: the CPU reads the grid itself, and an f16 texture moves the
  // march's seed by its own rounding (a noise crossing then seeds another basin).
  s.precision = gpu::TexturePrecision::F32;
  return s;
}

bool crosses(const Grid& g, int x, int y, int z, double iso) {
  int below = 0;
  for (int k = 0; k < 8; ++k) below += g.at(x + (k & 1), y + ((k >> 1) & 1), z + ((k >> 2) & 1)) < iso;
  return below > 0 && below < 8;
}

// The message of the VolumeError a render must refuse with (empty, and a failure, if it ran).
std::string refusalOf(const RenderSettings& s) {
  try {
    (void)runRender(s);
  } catch (const VolumeError& e) {
    return e.what();
  }
  ADD_FAILURE() << "a render over the budget ran";
  return {};
}

}  // namespace

TEST(CellFits, TableHoldsEveryCrossingCellAndOnlyThoseWithFitsOnTheSphere) {
  const glm::dvec3 centre(15.5, 15.5, 15.5);
  const double radius = 9.3;
  const Sphere sphere(centre, radius, 1.0);
  VolumeFixture f(test::gridFrom({32, 32, 32}, {1, 1, 1}, [&](const glm::dvec3& p) { return sphere.value(p); }), 0.5);
  const CellFitTable t = buildCellFits(f.volume(), PssParams{});
  std::uint64_t crossing = 0, withFit = 0;
  double worstRadial = 0, worstAngle = 0, sumAngle = 0;
  for (int z = 0; z < 31; ++z)
    for (int y = 0; y < 31; ++y)
      for (int x = 0; x < 31; ++x) {
        LocalPolynomial p;
        const bool has = t.fitAt({x, y, z}, p);
        const bool c = crosses(f.grid, x, y, z, 0.5);
        crossing += c;
        EXPECT_TRUE(c || !has) << "a fit in the non-crossing cell " << x << "," << y << "," << z;
        if (!has) continue;
        ++withFit;
        worstRadial = std::max(worstRadial, std::abs(glm::length(p.q - centre) - radius));
        // n follows the value's gradient: inwards, as the sphere is the bright inside.
        const double cosine = glm::dot(p.n, glm::normalize(centre - p.q));
        worstAngle = std::max(worstAngle, std::acos(std::min(1.0, cosine)) * 180 / M_PI);
        sumAngle += std::acos(std::min(1.0, cosine)) * 180 / M_PI;
        EXPECT_NEAR(glm::length(p.u), 1.0, 1e-6);
        EXPECT_NEAR(glm::dot(p.u, p.n), 0.0, 1e-6);
      }
  EXPECT_EQ(t.crossingCells, crossing);
  EXPECT_EQ(t.fitted, withFit);
  EXPECT_GE(double(withFit), 0.999 * double(crossing));  // a clean sphere: every cell's projection holds
  // The frame origins lie on the sphere and their normals point outwards (along the gradient).
  EXPECT_LT(worstRadial, 0.02);
  EXPECT_LT(worstAngle, 3.0);
  EXPECT_LT(sumAngle / double(withFit), 1.0);  // measured 0.73 on this small (r = 9.3) sphere
  EXPECT_LT(t.bytes(), 64 * t.fitted + 4 * 512 * (t.brickBase.size() + 1));
}

TEST(CellSurface, ATiltedPlaneIsDrawnExactlyAndItsNormalIsExact) {
  const glm::dvec3 n = glm::normalize(glm::dvec3(0.3, -0.5, 0.8));
  const double offset = 10.2;
  VolumeFixture f(test::gridFrom({24, 24, 24}, {1, 1, 1}, [&](const glm::dvec3& p) { return glm::dot(n, p) - offset; }), 0.0);
  const PssParams params;
  const CellFitTable t = buildCellFits(f.volume(), params);
  ASSERT_GT(t.fitted, 300u);
  const PssConstants c = pssConstants(params, f.grid);
  int hits = 0;
  for (double a = 6; a < 16; a += 1.37)
    for (double b = 6; b < 14; b += 1.61) {
      Ray ray{{a, b, -5.0}, glm::normalize(glm::dvec3(0.1, 0.2, 1.0))};
      // The exact crossing moved by half a voxel: Newton must find the plane from there.
      const double tTrue = (offset - glm::dot(n, ray.origin)) / glm::dot(n, ray.dir);
      glm::dvec3 hit, normal;
      ASSERT_TRUE(cellRayHit(f.grid, t, c, ray, tTrue + 0.5, hit, normal)) << a << "," << b;
      ++hits;
      EXPECT_NEAR(glm::dot(n, hit) - offset, 0.0, 1e-4) << a << "," << b;
      EXPECT_NEAR(std::abs(glm::dot(normal, n)), 1.0, 1e-6);
      EXPECT_LT(glm::dot(normal, ray.dir), 0.0);  // facing the ray
    }
  EXPECT_GT(hits, 30);
  // Far from every fit there is no surface to find.
  glm::dvec3 hit, normal;
  EXPECT_FALSE(cellRayHit(f.grid, t, c, Ray{{2, 2, -5}, {0, 0, 1}}, 6.0, hit, normal));
}

TEST(CellSurface, TheBlendIsContinuousAcrossTheCellsOctants) {
  // A torus: curved in two directions, so neighbouring fits differ. Rays a micrometre either side
  // of the planes through cell centres (where the eight blended cells change) hit within a
  // micrometre-scale distance of each other; a jump between fits would show as ~1e-3 voxel.
  const glm::dvec3 centre(19.5, 19.5, 19.5);
  const Torus torus(centre, 11.0, 4.0, 1.0);
  VolumeFixture f(test::gridFrom({40, 40, 40}, {1, 1, 1}, [&](const glm::dvec3& p) { return torus.value(p); }), 0.5);
  const PssParams params;
  const CellFitTable t = buildCellFits(f.volume(), params);
  const PssConstants c = pssConstants(params, f.grid);
  const glm::dvec3 dir = glm::normalize(glm::dvec3(0.05, 0.1, -1.0));
  const BrickOccupancy occ(f.grid, f.gradient, f.surface, f.maxGradient);
  double worstJump = 0;
  int pairs = 0;
  for (int cx = 10; cx < 30; ++cx)
    for (double y = 9.13; y < 30; y += 0.77) {
      const double x = cx + 0.5;  // a plane of cell centres (index = world here)
      glm::dvec3 h0, h1, n0, n1;
      const Ray r0{{x - 1e-6, y, 40.0}, dir}, r1{{x + 1e-6, y, 40.0}, dir};
      glm::dvec3 seedHit, seedNormal;
      if (!raycastFirstHit(f.grid, f.gradient, occ, 0.5, RaycastParams{}, r0, seedHit, seedNormal)) continue;
      const double tSeed = glm::dot(seedHit - r0.origin, dir);
      if (!cellRayHit(f.grid, t, c, r0, tSeed, h0, n0) || !cellRayHit(f.grid, t, c, r1, tSeed, h1, n1)) continue;
      ++pairs;
      worstJump = std::max(worstJump, glm::length(h1 - h0));
      EXPECT_GT(glm::dot(n0, n1), std::cos(0.01 * M_PI / 180)) << x << "," << y;
    }
  EXPECT_GT(pairs, 100);
  EXPECT_LT(worstJump, 1e-4);
}

TEST(CellScheme, SphereAndTorusAreNearerTheTruthThanTheRayCasterAndTheSlices) {
  for (const char* spec : {"synthetic:sphere,n=48,radius=15", "synthetic:torus,n=48,R=13,r=5",
                           "synthetic:sphere,n=48,radius=9,sx=0.5,sy=0.5,sz=1.5"}) {
    Grid grid = makeSynthetic(spec);
    RenderRun cells = renderGrid(grid, settings(128, "pss", "cpu", PssScheme::Cells));
    RenderRun slices = renderGrid(grid, settings(128, "pss", "cpu", PssScheme::Slices));
    RenderRun ray = renderGrid(grid, settings(128, "raycast", "cpu", PssScheme::Cells));
    ASSERT_TRUE(cells.error && slices.error && ray.error) << spec;
    EXPECT_LT(cells.error->rmsVox, ray.error->rmsVox) << spec;
    EXPECT_LE(cells.error->rmsVox, slices.error->rmsVox) << spec;
    // The normals are the fits' (the slice passes' on the same fits; against the ray caster's: README).
    EXPECT_LE(cells.error->normalMeanDeg, 1.1 * slices.error->normalMeanDeg) << spec;
    EXPECT_GE(cells.error->coverage, ray.error->coverage - 1e-3) << spec;
    EXPECT_EQ(cells.nanPixels, 0u);
    // The PSS draws nearly all of it; the trilinear fallback takes silhouette pixels, a larger
    // share of a 128^2 image than of the README's 256^2.
    EXPECT_LE(double(cells.counter("fallback")), 0.02 * double(cells.hitPixels)) << spec;
  }
}

TEST(CellScheme, GpuDrawsWhatTheCpuDraws) {
  // The noisy inputs take the smoothed fits (one pass at 0.05, two at 0.10); on 5:1 voxels Newton
  // often fails from the crossing and the scan along the ray finds the zero.
  for (const char* spec : {"synthetic:sphere,n=40", "synthetic:torus,n=40,R=12,r=5,noise=0.05", "synthetic:sphere,n=40,noise=0.1",
                           "synthetic:sphere,n=40,radius=8,sx=0.5,sy=0.5,sz=2.5"}) {
    Grid grid = makeSynthetic(spec);
    const int size = grid.spacing.z > 2.0 * grid.spacing.x ? 200 : 80;  // the long 5:1 box leaves the sphere small
    for (const char* m : {"predictor", "pss", "raycast"}) {  // the march they seed from is the ray caster's
      RenderRun g = renderGrid(grid, settings(size, m, "gpu", PssScheme::Cells), &context());
      RenderRun c = renderGrid(grid, settings(size, m, "cpu", PssScheme::Cells));
      int differ = 0, both = 0, flagDiffers = 0, apart = 0;
      double worstPos = 0, worstAngle = 0;
      for (int y = 0; y < g.hits.height; ++y)
        for (int x = 0; x < g.hits.width; ++x) {
          if (g.hits.hit(x, y) != c.hits.hit(x, y)) {
            ++differ;
            continue;
          }
          if (!g.hits.hit(x, y)) continue;
          ++both;
          const std::size_t i = std::size_t(y) * g.hits.width + x;
          if ((g.hits.normal[i].w > 0.5f) != (c.hits.normal[i].w > 0.5f)) {
            ++flagDiffers;
            continue;
          }
          const double distance = glm::length(glm::vec3(g.hits.position[i]) - glm::vec3(c.hits.position[i]));
          const double cosine = glm::dot(glm::vec3(g.hits.normal[i]), glm::vec3(c.hits.normal[i]));
          const double angle = std::acos(std::min(cosine, 1.0)) * 180 / M_PI;
          // Under noise a seed that float moves across a noise crossing starts Newton in
          // another basin: counted, and bounded below.
          if (distance > 2e-3 || angle > 0.05) {
            ++apart;
            continue;
          }
          worstPos = std::max(worstPos, distance);
          worstAngle = std::max(worstAngle, angle);
        }
      // Stated tolerance: float against double may flip a silhouette pixel or a fallback decision;
      // elsewhere the same fits (computed once in double) are blended, so hits agree to float
      // rounding of the march's seed and of the fits' storage.
      EXPECT_GT(both, 1000) << spec << " " << m;
      EXPECT_LE(differ, both / 200) << spec << " " << m;
      EXPECT_LE(flagDiffers, both / 200) << spec << " " << m;
      EXPECT_LE(apart, both / 200) << spec << " " << m;
      EXPECT_LT(worstPos, 2e-3) << spec << " " << m;
      EXPECT_LT(worstAngle, 0.05) << spec << " " << m;
      EXPECT_EQ(g.nanPixels, 0u);
    }
  }
}

// Newton from the trilinear crossing fails on 5:1 voxels and at grazing silhouettes (it left the
// fallback 1.5-3.6 % of the 5:1 sphere's pixels and 1.4 % of the noisy sphere's: README "A scan
// where Newton fails"); the scan along the ray finds the blend's zero there, nearer the truth than
// the crossing it replaces.
TEST(CellScheme, TheScanFindsTheBlendWhereNewtonFails) {
  for (const char* spec : {"synthetic:sphere,n=64,radius=12,sx=0.5,sy=0.5,sz=2.5", "synthetic:sphere,n=64,radius=12,sx=0.5,sy=0.5,sz=0.5,noise=0.1"}) {
    RenderSettings s = settings(256, "pss", "cpu", PssScheme::Cells);
    s.camera.view = ViewPreset::Orbit;
    s.camera.distance = 3;
    const RenderRun cells = renderGrid(makeSynthetic(spec), s);
    RenderSettings ray = s;
    ray.method = "raycast";
    const RenderRun plain = renderGrid(makeSynthetic(spec), ray);
    ASSERT_TRUE(cells.error && plain.error) << spec;
    EXPECT_LE(double(cells.counter("fallback")), 0.004 * double(cells.hitPixels)) << spec;
    EXPECT_LT(cells.error->rmsVox, plain.error->rmsVox) << spec;
    EXPECT_GE(cells.error->coverage, plain.error->coverage - 1e-4) << spec;
  }
}

TEST(CellScheme, GradientSurfacesKeepTheSlicePasses) {
  Grid grid = makeSynthetic("synthetic:sphere,n=32");
  RenderSettings s = settings(48, "pss", "cpu", PssScheme::Cells);
  s.gradientThreshold = 0.5;
  RenderRun run = renderGrid(grid, s);
  EXPECT_GT(run.counter("generated"), 0u);  // slice fragments: the slice passes ran
  EXPECT_GT(run.hitPixels, 200u);
}

// Far from the eye, t is large, and in float Newton's step along the ray falls below its
// resolution: the step and the shift bound are taken from the crossing and across the surface, so
// a sphere seen from a hundred bounding radii (a narrow field of view keeps its size) is still the
// PSS's and not the fallback's (measured before that: the 512^3 sphere at the default distance
// fell back on 1.8 % of its pixels).
TEST(CellScheme, AFarCameraStillConverges) {
  Grid grid = makeSynthetic("synthetic:sphere,n=48,radius=15");
  RenderSettings s = settings(96, "pss", "gpu", PssScheme::Cells);
  s.precision = gpu::TexturePrecision::F16;  // the default texture
  s.camera.distance = 100;
  s.camera.fovDeg = 1;
  RenderRun run = renderGrid(grid, s, &context());
  ASSERT_TRUE(run.error);
  EXPECT_GT(run.hitPixels, 1000u);
  EXPECT_LE(double(run.counter("fallback")), 0.01 * double(run.hitPixels));
  EXPECT_LT(run.error->rmsVox, 0.01);
  EXPECT_GE(run.error->coverage, 0.995);
}

// A volume whose texture takes several 16 MB slabs (140^3 at 8 bytes a texel: two) is uploaded
// whole: the ray caster on the GPU draws what its CPU twin draws, for every precision.
TEST(VolumeUpload, SeveralSlabsDrawWhatTheCpuDraws) {
  Grid grid = makeSynthetic("synthetic:sphere,n=140,radius=60");
  RenderSettings s = settings(64, "raycast", "cpu", PssScheme::Cells);
  s.camera.elevationDeg = 60;  // the sphere's top and bottom lie in different slabs
  const RenderRun cpu = renderGrid(grid, s);
  for (gpu::TexturePrecision p : {gpu::TexturePrecision::F32, gpu::TexturePrecision::F16, gpu::TexturePrecision::U8}) {
    s.backend = "gpu";
    s.precision = p;
    const RenderRun g = renderGrid(grid, s, &context());
    int differ = 0, both = 0;
    double worst = 0;
    for (std::size_t i = 0; i < g.hits.position.size(); ++i) {
      const bool a = g.hits.position[i].w > 0.5f, b = cpu.hits.position[i].w > 0.5f;
      differ += a != b;
      if (!(a && b)) continue;
      ++both;
      worst = std::max(worst, double(glm::length(glm::vec3(g.hits.position[i]) - glm::vec3(cpu.hits.position[i]))));
    }
    EXPECT_GT(both, 1000) << gpu::precisionName(p);
    EXPECT_LE(differ, both / 100) << gpu::precisionName(p);
    // A slab at the wrong depth or left empty moves hits by voxels; u8 rounds values to 1/255.
    EXPECT_LT(worst, p == gpu::TexturePrecision::U8 ? 0.5 : 0.05) << gpu::precisionName(p);
  }
}

// The report's memory figures: the process holds at least the grid, and the cell table holds at
// least its fits (48 bytes each); the ray caster builds none.
TEST(CellScheme, TheReportCountsTheBuildAndTheMemory) {
  Grid grid = makeSynthetic("synthetic:sphere,n=48,radius=15");
  const std::size_t voxels = grid.voxelCount();
  RenderSettings s = settings(48, "pss", "gpu", PssScheme::Cells);
  const RenderRun pss = renderGrid(grid, s, &context());
  EXPECT_GE(pss.cellFitBytes, 48 * pss.counter("cell_fits"));
  EXPECT_GT(pss.counter("cell_fits"), 1000u);
  EXPECT_GT(pss.timingsMs.at("build"), 0.0);
  const std::string json = renderReportJson(s, pss);
  const std::size_t at = json.find("\"peak_rss_bytes\"");
  ASSERT_NE(at, std::string::npos) << json;
  const double peak = std::stod(json.substr(json.find(':', at) + 1));
  EXPECT_GE(peak, 4.0 * double(voxels));
  s.method = "raycast";
  const RenderRun ray = renderGrid(grid, s, &context());
  EXPECT_EQ(ray.cellFitBytes, 0u);
  EXPECT_EQ(ray.timingsMs.count("build"), 0u);
}

TEST(CellFits, TheNearSurfaceGradientDrawsWhatTheDenseOneDraws) {
  // Every read of the projection, the march and the normals lies near the occupied bricks, so a
  // gradient kept only there gives the same images, bit for bit, as the dense field (the cell
  // scheme, the slice passes and the ray caster on the CPU, on a noisy anisotropic sphere).
  VolumeFixture dense(makeSynthetic("synthetic:sphere,n=64,radius=17,noise=0.04,sz=1.3"), 0.5);
  const BrickOccupancy occupancy(dense.grid, {}, dense.surface, 0.0);
  const GradientField nearField = GradientField::nearSurface(dense.grid, occupancy);
  ASSERT_LT(nearField.storedFraction(), 1.0);
  ASSERT_EQ(nearField.maxNorm(), dense.maxGradient);
  const PssVolume nearVolume{dense.grid, nearField, dense.maxGradient, dense.surface};
  const Camera camera(CameraSpec{}, dense.grid.boxMin(), dense.grid.boxMax(), 64, 64);
  auto same = [](const HitImage& a, const HitImage& b) {
    ASSERT_EQ(a.position.size(), b.position.size());
    for (std::size_t i = 0; i < a.position.size(); ++i) {
      ASSERT_EQ(a.position[i], b.position[i]) << i;
      ASSERT_EQ(a.normal[i], b.normal[i]) << i;
    }
  };
  const PssParams params;
  const CellFitTable withDense = buildCellFits(dense.volume(), params), withNear = buildCellFits(nearVolume, params);
  CellExtractStats s1, s2;
  const HitImage cellsDense = extractCellsCpu(dense.volume(), params, withDense, camera, occupancy, s1);
  EXPECT_GT(cellsDense.hitCount(), 300u);
  same(cellsDense, extractCellsCpu(nearVolume, params, withNear, camera, occupancy, s2));
  const SlicePlan plan = makeSlicePlan(camera, dense.grid, pssConstants(params, dense.grid).b);
  ExtractStats e1, e2;
  same(extractCpu(dense.volume(), params, camera, occupancy, plan, e1), extractCpu(nearVolume, params, camera, occupancy, plan, e2));
  same(raycastCpu(dense.grid, dense.gradient, occupancy, 0.5, RaycastParams{}, camera),
       raycastCpu(dense.grid, nearField, occupancy, 0.5, RaycastParams{}, camera));
}

namespace {

// Two GL methods draw the same hits, bit for bit, and more than `atLeast` of them.
void expectSameImage(gpu::Renderer& renderer, const Camera& camera, gpu::SceneMethod& a, gpu::SceneMethod& b,
                     std::size_t atLeast) {
  const HitImage ha = renderer.render(a, camera).hits, hb = renderer.render(b, camera).hits;
  ASSERT_EQ(ha.position.size(), hb.position.size());
  EXPECT_GT(ha.hitCount(), atLeast);
  for (std::size_t i = 0; i < ha.position.size(); ++i) {
    ASSERT_EQ(ha.position[i], hb.position[i]) << i;
    ASSERT_EQ(ha.normal[i], hb.normal[i]) << i;
  }
}

}  // namespace

TEST(CellFits, AReleasedHostGradientUploadsTheSameTexture) {
  // `render` releases the host gradient once the fits are built and the texture computes it again
  // (README "Memory"): the GL images of the cell scheme and the ray caster equal, bit for bit,
  // those made while the field is held.
  VolumeFixture fx(makeSynthetic("synthetic:sphere,n=48,radius=13,noise=0.03,sz=1.4"), 0.5);
  const BrickOccupancy occupancy(fx.grid, {}, fx.surface, 0.0);
  const GradientField held = GradientField::nearSurface(fx.grid, occupancy);
  GradientField released = GradientField::nearSurface(fx.grid, occupancy);
  released.release();
  const PssVolume heldVolume{fx.grid, held, fx.maxGradient, fx.surface}, releasedVolume{fx.grid, released, fx.maxGradient, fx.surface};
  const Camera camera(CameraSpec{}, fx.grid.boxMin(), fx.grid.boxMax(), 64, 64);
  (void)context();
  gpu::Renderer renderer(64, 64);
  gpu::RaycastMethod rayHeld(heldVolume, occupancy, RaycastParams{}, gpu::TexturePrecision::F16);
  gpu::RaycastMethod rayReleased(releasedVolume, occupancy, RaycastParams{}, gpu::TexturePrecision::F16);
  expectSameImage(renderer, camera, rayHeld, rayReleased, 300);
  const PssParams params;
  const CellFitTable table = buildCellFits(heldVolume, params);
  gpu::PssCellMethod cellsHeld(heldVolume, occupancy, params, table, {}, gpu::TexturePrecision::F16);
  gpu::PssCellMethod cellsReleased(releasedVolume, occupancy, params, table, {}, gpu::TexturePrecision::F16);
  expectSameImage(renderer, camera, cellsHeld, cellsReleased, 300);
}

TEST(CellFits, AnUploadThatGivesBackTheValuesDrawsTheSameImageAndFreesTheSlicesItPassed) {
  // `render` lets the texture upload give the grid's pages back slab by slab (README "Memory"):
  // the GL images equal, bit for bit, those of an upload that keeps the grid, and the slices no
  // later slab reads are gone (zero pages) where the kept grid's signed distances are not.
  Grid grid;
  // 200 KiB of f16 texels a slice: 81 slices in the first 16 MiB slab, and the sphere across its end.
  grid.dims = {160, 160, 120};
  grid.values.resize(grid.voxelCount());
  for (int k = 0; k < grid.dims.z; ++k)
    for (int j = 0; j < grid.dims.y; ++j)
      for (int i = 0; i < grid.dims.x; ++i)
        grid.values[grid.index(i, j, k)] = float(30.0 - glm::length(glm::dvec3(i - 79.5, j - 79.5, k - 72.0)));
  VolumeFixture held(grid, 0.0);
  const BrickOccupancy occupancy(held.grid, {}, held.surface, 0.0);
  // As in `render`: the host gradient released, so each slab's Sobel rows read the grid as it goes.
  Grid givenGrid = grid;
  GradientField released = GradientField::nearSurface(givenGrid, occupancy);
  released.release();
  PssVolume given{givenGrid, released, held.maxGradient, held.surface};
  given.uploadGivesBackValues = true;
  const Camera camera(CameraSpec{}, held.grid.boxMin(), held.grid.boxMax(), 64, 64);
  (void)context();
  gpu::Renderer renderer(64, 64);
  // Slices 1-78 lie wholly inside pages the first slab passed (it ends at 81, the next reads 80).
  const std::size_t slice = std::size_t(grid.dims.x) * grid.dims.y;
  auto absSum = [&](const Grid& g) {
    double sum = 0;
    for (std::size_t v = slice; v < 79 * slice; ++v) sum += std::abs(double(g.values[v]));
    return sum;
  };
  const PssParams params;
  const CellFitTable table = buildCellFits(held.volume(), params);
  gpu::PssCellMethod cellsHeld(held.volume(), occupancy, params, table, {}, gpu::TexturePrecision::F16);
  gpu::PssCellMethod cellsGiven(given, occupancy, params, table, {}, gpu::TexturePrecision::F16);
  EXPECT_GT(absSum(held.grid), 1e6);
  EXPECT_EQ(absSum(givenGrid), 0.0);
  expectSameImage(renderer, camera, cellsHeld, cellsGiven, 200);
  givenGrid.values = grid.values;
  gpu::RaycastMethod rayHeld(held.volume(), occupancy, RaycastParams{}, gpu::TexturePrecision::F16);
  gpu::RaycastMethod rayGiven(given, occupancy, RaycastParams{}, gpu::TexturePrecision::F16);
  EXPECT_EQ(absSum(givenGrid), 0.0);
  expectSameImage(renderer, camera, rayHeld, rayGiven, 200);
}

TEST(CellFits, TheSlicePassesRgbaTextureFromAReleasedGradientAndGivenBackValuesDrawsTheSameImage) {
  // The slice passes still upload value and gradient (RGBA): with the host gradient released and
  // the values given back slab by slab, as `render` does, each slab's gradient is computed again
  // from grid rows not yet given back. The image equals, bit for bit, that of a held field and
  // grid: 400 KiB of f16 RGBA texels a slice, 40 slices a slab, a sphere across three slabs.
  Grid grid;
  grid.dims = {160, 160, 120};
  grid.spacing = {1.0, 1.0, 1.4};
  grid.values.resize(grid.voxelCount());
  for (int k = 0; k < grid.dims.z; ++k)
    for (int j = 0; j < grid.dims.y; ++j)
      for (int i = 0; i < grid.dims.x; ++i)
        grid.values[grid.index(i, j, k)] = float(40.0 - glm::length(glm::dvec3(i - 79.5, j - 79.5, (k - 60.0) * 1.4)));
  VolumeFixture held(grid, 0.0);
  const BrickOccupancy occupancy(held.grid, {}, held.surface, 0.0);
  Grid givenGrid = grid;
  GradientField released = GradientField::nearSurface(givenGrid, occupancy);
  released.release();
  PssVolume given{givenGrid, released, held.maxGradient, held.surface};
  given.uploadGivesBackValues = true;
  const Camera camera(CameraSpec{}, held.grid.boxMin(), held.grid.boxMax(), 48, 48);
  (void)context();
  gpu::Renderer renderer(48, 48);
  PssParams params;
  params.scheme = PssScheme::Slices;
  gpu::PssSliceMethod slicesHeld(held.volume(), occupancy, params, gpu::TexturePrecision::F16);
  gpu::PssSliceMethod slicesGiven(given, occupancy, params, gpu::TexturePrecision::F16);
  const std::size_t slice = std::size_t(grid.dims.x) * grid.dims.y;
  EXPECT_NE(held.grid.values[2 * slice], 0.0f);
  EXPECT_EQ(givenGrid.values[2 * slice], 0.0f);  // the first slab's pages are given back
  expectSameImage(renderer, camera, slicesHeld, slicesGiven, 200);
}

TEST(CellFits, TheBudgetCountsTheNearSurfaceGradientOnceTheOccupancyIsKnown) {
  // Heavy noise puts every brick near the surface: the load's check (grid, texture, table) passes
  // a 45 MiB budget, the kept gradient (12 B for each of the 128^3 voxels, 24 MiB) does not, and
  // the refusal names the input and the reason before any image is written.
  const std::string out = (std::filesystem::temp_directory_path() / "isopoint_budget_gradient.png").string();
  std::filesystem::remove(out);
  RenderSettings s;
  s.input = "synthetic:sphere,n=128,noise=0.2";
  s.width = s.height = 32;
  s.output = out;
  s.load.maxMemory = std::uint64_t(45) << 20;
  {
    const std::string msg = refusalOf(s);
    EXPECT_NE(msg.find(s.input), std::string::npos) << msg;
    EXPECT_NE(msg.find("of them the gradient near the surface"), std::string::npos) << msg;
    EXPECT_NE(msg.find("memory budget of 45.0 MiB"), std::string::npos) << msg;
  }
  EXPECT_FALSE(std::filesystem::exists(out));
  // At this noise the fits see a smoothed copy (8 MiB and its own 24 MiB gradient): 64 MiB is too
  // little for it, and the refusal says so ...
  s.load.maxMemory = std::uint64_t(64) << 20;
  EXPECT_NE(refusalOf(s).find("the smoothed copy the fits see"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(out));
  s.fitSmooth = FitSmooth::Off;  // ... and without the copy the same render runs
  EXPECT_GT(runRender(s).hitPixels, 0u);
  EXPECT_TRUE(std::filesystem::exists(out));
  std::filesystem::remove(out);
}
