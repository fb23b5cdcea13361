// The PSS of point clouds (paper 001 section 5.2; core/point_pss.h): accuracy against the
// analytic truth, the grid against brute force, the GPU pass against the CPU reference, and
// degenerate clouds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>

#include "app/extract_command.h"
#include "app/method_registry.h"
#include "app/render_command.h"
#include "core/point_pss.h"
#include "core/shading.h"
#include "core/shapes.h"
#include "gpu/context.h"
#include "gpu/point_pss_method.h"
#include "gpu/renderer.h"
#include "tests/fixtures.h"
#include "tests/test_support.h"
#include "volumes/points.h"

namespace isopoint {
namespace {

gpu::Context& context() { return test::headlessContext(); }

RenderSettings pssSettings(int size, const std::string& backend) {
  RenderSettings s;
  s.method = "pss";
  s.backend = backend;
  s.width = s.height = size;
  return s;
}

const char* kNoisySphere = "synthetic-points:sphere,n=64,radius=20,count=20000,sigma=0.1";

TEST(PointPss, NoisySphereHitsLieWithinATenthOfTheNoise) {
  RenderRun run = renderScene(Scene::points(makeSyntheticPoints(kNoisySphere)), pssSettings(128, "cpu"));
  ASSERT_TRUE(run.error);
  EXPECT_EQ(run.nanPixels, 0u);
  // The goal: 0.2 % of R RMS against the truth, where the points scatter by sigma = 0.1.
  EXPECT_LT(run.error->rmsVox, 0.04);
  EXPECT_LT(run.error->normalMeanDeg, 3.0);
  EXPECT_GE(run.error->coverage, 0.995);
  EXPECT_LT(run.error->falseHitRate, 0.01);
  EXPECT_EQ(run.counter("point_fits"), 20000u);
  // Most rays settle within epsilon in the two projections; the paper's kill is rare.
  const double drawn = double(run.counter("rays_converged") + run.counter("rays_unsettled") + run.counter("rays_initial"));
  EXPECT_EQ(std::size_t(drawn), run.hitPixels);
  EXPECT_LT(double(run.counter("rays_initial")), 0.01 * drawn);
  EXPECT_EQ(run.counter("rays_budget"), 0u);
}

TEST(PointPss, CleanSphereHitsLieOnTheTruth) {
  RenderRun run = renderScene(Scene::points(makeSyntheticPoints("synthetic-points:sphere,n=64,radius=20,count=20000")),
                              pssSettings(96, "cpu"));
  ASSERT_TRUE(run.error);
  EXPECT_LT(run.error->rmsVox, 0.01);
  EXPECT_LT(run.error->normalMeanDeg, 1.0);
  EXPECT_GE(run.error->coverage, 0.995);
}

TEST(PointPss, MoreProjectionsSettleMoreRays) {
  RenderSettings s = pssSettings(96, "cpu");
  const PointCloud cloud = makeSyntheticPoints(kNoisySphere);
  std::uint64_t settled[3];
  for (int it = 1; it <= 3; ++it) {
    s.pointIterations = it;
    settled[it - 1] = renderScene(Scene::points(cloud), s).counter("rays_converged");
  }
  EXPECT_LT(settled[0], settled[1]);
  EXPECT_LT(settled[1], settled[2]);
}

TEST(PointPss, TheGridListsEveryPointInItsCellAndEveryBallWhereItReaches) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  PointCloud cloud;
  for (int i = 0; i < 600; ++i) cloud.positions.emplace_back(u(rng), u(rng), 0.3f * u(rng));
  const double cell = 1.7, ball = 0.9;
  const PointGrid g = buildPointGrid(cloud, cell, ball);
  ASSERT_EQ(g.points.size(), cloud.size());
  std::size_t misplaced = 0, missingBalls = 0, extraBalls = 0;
  for (int z = 0; z < g.dims.z; ++z)
    for (int y = 0; y < g.dims.y; ++y)
      for (int x = 0; x < g.dims.x; ++x) {
        const std::size_t c = (std::size_t(z) * g.dims.y + y) * g.dims.x + x;
        const glm::dvec3 lo = g.origin + glm::dvec3(x, y, z) * g.cell, hi = lo + g.cell;
        for (int s = g.cellStart[c]; s < g.cellStart[c + 1]; ++s) {
          const glm::dvec3 p(g.points[std::size_t(s)]);
          misplaced += glm::any(glm::lessThan(p, lo)) || glm::any(glm::greaterThan(p, hi));
          misplaced += glm::vec3(g.points[std::size_t(s)]) != cloud.positions[g.original[std::size_t(s)]];
        }
        std::vector<bool> listed(g.points.size(), false);
        for (int k = g.ballStart[c]; k < g.ballStart[c + 1]; ++k) {
          const glm::vec4& e = g.balls[std::size_t(k)];
          const int slot = ballSlot(e);
          listed[std::size_t(slot)] = true;
          misplaced += glm::vec3(e) != glm::vec3(g.points[std::size_t(slot)]);  // the entry carries its point
        }
        for (std::size_t s = 0; s < g.points.size(); ++s) {
          const glm::dvec3 p(g.points[s]);
          const glm::dvec3 nearest = glm::clamp(p, lo, hi);
          const double d = glm::length(p - nearest);
          if (d <= ball) missingBalls += !listed[s];  // the ball reaches the cell: it must be listed
          if (glm::any(glm::greaterThan(glm::abs(p - nearest), glm::dvec3(ball + 1e-9)))) extraBalls += listed[s];
        }
      }
  EXPECT_EQ(misplaced, 0u);
  EXPECT_EQ(missingBalls, 0u);
  EXPECT_EQ(extraBalls, 0u);
}

TEST(PointPss, TheWalkSkipsOnlyCellsNoBallReachesAndFindsTheNearestPlaneOfAll) {
  // A ball of points and a flat sheet far apart across the grid's diagonal, so most cells list no
  // ball: each cell's reach is its Chebyshev distance to a listing cell (brute force), and the
  // first intersection, which crosses the empty cubes in one step, finds the nearest plane hit of
  // every point's ball (brute force over all points, the kernel's test written out). Rays graze
  // the sheet, so the cell holding a hit is often the first listing cell the walk enters sideways.
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  PointCloud cloud;
  for (int i = 0; i < 800; ++i) {
    const glm::vec3 dir = glm::normalize(glm::vec3(u(rng), u(rng), u(rng)) + glm::vec3(1e-3f));
    cloud.positions.push_back(4.0f * dir);
  }
  for (int i = 0; i < 2500; ++i) cloud.positions.emplace_back(40.0f + 12.0f * u(rng), 25.0f + 12.0f * u(rng), 30.0f);
  const PointPssModel model = buildPointPss(cloud, pointPssParams(cloud, 2.0, 2));
  const PointGrid& g = model.grid;
  int far = 0;
  for (int z = 0; z < g.dims.z; ++z)
    for (int y = 0; y < g.dims.y; ++y)
      for (int x = 0; x < g.dims.x; ++x) {
        int nearest = PointGrid::kFarCells;
        for (int cz = 0; cz < g.dims.z; ++cz)
          for (int cy = 0; cy < g.dims.y; ++cy)
            for (int cx = 0; cx < g.dims.x; ++cx) {
              const std::size_t c = (std::size_t(cz) * g.dims.y + cy) * g.dims.x + cx;
              if (g.ballStart[c + 1] > g.ballStart[c])
                nearest = std::min(nearest, std::max({std::abs(cx - x), std::abs(cy - y), std::abs(cz - z)}));
            }
        ASSERT_EQ(g.ballReach[(std::size_t(z) * g.dims.y + y) * g.dims.x + x], nearest) << x << "," << y << "," << z;
        far += nearest > 3;
      }
  ASSERT_GT(far, 100);
  const double b = model.params.ballRadius;
  auto bruteForce = [&](const Ray& ray, double& tBest) {
    tBest = 1e30;
    bool any = false;
    for (std::size_t s = 0; s < g.points.size(); ++s) {
      const glm::dvec3 n(model.fits[3 * s + 1]), q(model.fits[3 * s]), centre(g.points[s]);
      if (!(glm::dot(n, n) > 0.0)) continue;
      const double tc = glm::dot(centre - ray.origin, ray.dir);
      const glm::dvec3 rc = ray.origin + tc * ray.dir;
      if (glm::dot(rc - centre, rc - centre) > b * b) continue;
      const double dn = glm::dot(ray.dir, n);
      const double t = std::abs(dn) > kernel::POINT_GRAZING ? glm::dot(q - ray.origin, n) / dn : tc;
      const glm::dvec3 x = ray.origin + t * ray.dir;
      if (t > 0.0 && t < tBest && glm::dot(x - centre, x - centre) <= b * b) {
        tBest = t;
        any = true;
      }
    }
    return any;
  };
  int hits = 0, agreed = 0, rays = 0;
  for (int i = 0; i < 900; ++i) {
    // At the ball from afar, grazing the sheet (up to 12 degrees) from the ball's side, or
    // steeply down onto it (the walk then leaves its cubes downwards, into the listing cells).
    const int kind = i % 3;
    const glm::dvec3 eye = kind == 0 ? glm::dvec3(5.0, 0.0, 34.0 + 4.0 * u(rng))
                           : kind == 1 ? glm::dvec3(40.0 + 8.0 * u(rng), 25.0 + 8.0 * u(rng), 55.0)
                                       : glm::dvec3(-30.0, -20.0, -25.0);
    const glm::dvec3 target = kind == 2 ? 5.0 * glm::dvec3(u(rng), u(rng), u(rng))
                                        : glm::dvec3(40.0 + 10.0 * u(rng), 25.0 + 10.0 * u(rng), 30.0);
    const Ray ray{eye, glm::normalize(target - eye)};
    double tWalk = 0, tAll = 0;
    std::size_t point = 0;
    const bool walk = pointNearestPlaneHit(model, ray, tWalk, point);
    const bool all = bruteForce(ray, tAll);
    ++rays;
    ASSERT_EQ(walk, all) << "ray " << i;
    hits += all;
    agreed += walk && std::abs(tWalk - tAll) <= 1e-9 * std::max(1.0, tAll);
  }
  EXPECT_GT(hits, 400);
  EXPECT_EQ(agreed, hits);
}

// The GL pass takes each primary ray's nearest ball from rasterised tangent-plane discs
// (point_plane.vert); the CPU walks the grid (pointNearestPlane, tested against brute force
// above). Per pixel both must name the same ball, or balls whose planes the ray meets within the
// depth buffer's precision of each other. The one rule the rasteriser cannot follow: the walk
// meets a plane the ray grazes (|<d, n>| <= POINT_GRAZING) at the ray's closest approach to the
// ball's centre, where a disc seen edge-on covers no pixel (measured: 24 pixels of 10 659, at
// the silhouette). A disc's rim is decided in float (measured: one pixel, 3e-5 b inside the rim).
TEST(PointPss, RasterisedPlanesFindTheWalksNearestBall) {
  (void)context();
  const PointCloud cloud = makeSyntheticPoints(kNoisySphere);
  RenderSettings s = pssSettings(160, "gpu");
  RenderRun prep;
  const auto prepared = prepareScene(Scene::points(cloud), s, prep);
  const PointPssModel model = buildPointPss(cloud, pointPssParams(cloud, s.pointH, s.pointIterations));
  std::vector<std::size_t> slotOf(model.grid.original.size());
  for (std::size_t k = 0; k < slotOf.size(); ++k) slotOf[model.grid.original[k]] = k;
  auto planeT = [&](const Ray& ray, std::size_t slot, double& dn) {
    const glm::dvec3 n(model.fits[3 * slot + 1]), q(model.fits[3 * slot]);
    dn = glm::dot(ray.dir, n);
    return glm::dot(q - ray.origin, n) / dn;
  };
  for (double distance : {3.0, 1.6}) {  // the whole ball, then close enough for many grazing discs
    s.camera.distance = distance;
    const Camera camera = prepared->camera(s.camera, s.width, s.height);
    gpu::PointPssMethod method(model, {});
    gpu::Renderer renderer(s.width, s.height);
    (void)renderer.render(method, camera);
    const std::vector<std::int32_t> slots = method.nearestBallSlots();
    ASSERT_EQ(slots.size(), std::size_t(s.width) * s.height);
    std::size_t balls = 0, same = 0, tied = 0, grazing = 0, edge = 0, rasterOnly = 0;
    for (int y = 0; y < s.height; ++y)
      for (int x = 0; x < s.width; ++x) {
        const Ray ray = camera.ray(x, y);
        double t = 0, dnWalk = 1, dnSlot = 1;
        std::size_t point = 0;
        const bool walk = pointNearestPlaneHit(model, ray, t, point);
        const std::int32_t slot = slots[std::size_t(s.height - 1 - y) * s.width + x];
        if (!walk && slot < 0) continue;
        ++balls;
        if (!walk) {
          ++rasterOnly;
          continue;
        }
        (void)planeT(ray, slotOf[point], dnWalk);
        if (std::abs(dnWalk) <= kernel::POINT_GRAZING) {
          grazing += slot < 0 || std::size_t(slot) != slotOf[point];
          same += slot >= 0 && std::size_t(slot) == slotOf[point];
          continue;
        }
        ASSERT_GE(slot, 0) << x << "," << y << ": the walk's ball is no grazing one";
        if (std::size_t(slot) == slotOf[point]) {
          ++same;
          continue;
        }
        // Another ball: its plane must meet the ray inside it, within the depth's precision of t.
        const double tSlot = planeT(ray, std::size_t(slot), dnSlot);
        const glm::dvec3 centre(model.grid.points[std::size_t(slot)]);
        EXPECT_LE(glm::distance(ray.origin + tSlot * ray.dir, centre), model.params.ballRadius * (1 + 1e-4)) << x << "," << y;
        const double rim = glm::distance(ray.origin + t * ray.dir, glm::dvec3(model.grid.points[slotOf[point]])) / model.params.ballRadius;
        if (rim > 0.999) {  // the walk's disc at its rim, decided in float there
          ++edge;
          continue;
        }
        EXPECT_LE(std::abs(tSlot - t), 1e-5 * t) << x << "," << y;
        ++tied;
      }
    ASSERT_GT(balls, 5000u);
    EXPECT_GE(double(same), 0.995 * double(balls)) << "distance " << distance;
    EXPECT_EQ(rasterOnly, 0u) << "distance " << distance;
    EXPECT_LE(double(grazing + edge), 0.005 * double(balls)) << "distance " << distance;
    EXPECT_LE(edge, 2u) << "distance " << distance;
    std::printf("distance %.1f: %zu pixels with a ball, %zu the same, %zu tied, %zu grazing, %zu at a rim\n", distance, balls, same, tied,
                grazing, edge);
  }
}

TEST(PointPss, GpuAndCpuAgreeOnTheNoisySphere) {
  (void)context();
  const PointCloud cloud = makeSyntheticPoints(kNoisySphere);
  RenderRun gpu = renderScene(Scene::points(cloud), pssSettings(128, "gpu"), &context());
  RenderRun cpu = renderScene(Scene::points(cloud), pssSettings(128, "cpu"));
  ASSERT_EQ(gpu.hits.width, cpu.hits.width);
  std::size_t either = 0, both = 0, apart = 0;
  for (int y = 0; y < cpu.hits.height; ++y)
    for (int x = 0; x < cpu.hits.width; ++x) {
      const bool a = gpu.hits.hit(x, y), b = cpu.hits.hit(x, y);
      either += a || b;
      if (!(a && b)) continue;
      ++both;
      const std::size_t i = std::size_t(y) * cpu.hits.width + x;
      apart += glm::distance(glm::vec3(gpu.hits.position[i]), glm::vec3(cpu.hits.position[i])) > 1e-3f;
    }
  ASSERT_GT(either, 5000u);
  EXPECT_GE(double(both), 0.99 * double(either));
  EXPECT_LE(double(apart), 0.01 * double(both)) << "hits further apart than 1e-3 mm (float against double)";
  EXPECT_EQ(gpu.nanPixels, 0u);
}

// The paper's multi-pass version (discs and float targets, `--point-pss passes`) against the grid
// version and the CPU reference: the same surface from neighbour sets gathered two ways.
TEST(PointPss, TheMultiPassVersionAgreesWithTheGridAndTheCpu) {
  // Within a tenth of the noise: a quarter of the rays are still unsettled after 2 projections
  // and stop where their start leaves them, and the two start from first intersections found two
  // ways (the paper's nearest quadric, the grid's nearest tangent plane) and sum in other orders.
  // Measured: 10 % of the pixels more than 1e-3 mm apart, 2.4 % more than 3e-3, none more than 0.01.
  const float kApart = 0.01f;
  (void)context();
  const PointCloud cloud = makeSyntheticPoints(kNoisySphere);
  RenderSettings s = pssSettings(128, "gpu");
  s.pointPasses = true;
  RenderRun passes = renderScene(Scene::points(cloud), s, &context());
  s.pointPasses = false;
  RenderRun grid = renderScene(Scene::points(cloud), s, &context());
  RenderRun cpu = renderScene(Scene::points(cloud), pssSettings(128, "cpu"));
  ASSERT_TRUE(passes.error);
  EXPECT_LT(passes.error->rmsVox, 0.04);
  EXPECT_GE(passes.error->coverage, 0.995);
  EXPECT_EQ(passes.nanPixels, 0u);
  for (const RenderRun* other : {&grid, &cpu}) {
    std::size_t either = 0, both = 0, apart = 0;
    for (std::size_t i = 0; i < cpu.hits.position.size(); ++i) {
      const bool a = passes.hits.position[i].w > 0.5f, b = other->hits.position[i].w > 0.5f;
      either += a || b;
      if (!(a && b)) continue;
      ++both;
      apart += glm::distance(glm::vec3(passes.hits.position[i]), glm::vec3(other->hits.position[i])) > kApart;
    }
    ASSERT_GT(either, 5000u);
    EXPECT_GE(double(both), 0.99 * double(either)) << (other == &grid ? "grid" : "cpu");
    EXPECT_LE(double(apart), 0.01 * double(both)) << (other == &grid ? "grid " : "cpu ") << apart << " of " << both;
  }
  s.pointPasses = true;
  s.shadows = true;
  EXPECT_THROW((void)renderScene(Scene::points(cloud), s, &context()), UsageError);
}

TEST(PointPss, DegenerateCloudsRenderWhatTheyCanOrSayWhy) {
  test::TempFolder dir("point_pss");
  std::string plane, line;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) plane += std::to_string(0.5 * i) + " " + std::to_string(0.5 * j) + " 3\n";
  for (int i = 0; i < 500; ++i) line += std::to_string(0.1 * i) + " 0 0\n";
  const std::string planeFile = dir.file("plane.xyz", plane), lineFile = dir.file("line.xyz", line);
  // A plane is a surface: drawn, flat (every hit at z = 3).
  RenderSettings s = pssSettings(64, "cpu");
  s.camera.elevationDeg = 60.0;
  RenderRun run = renderScene(Scene::points(loadPoints(planeFile, {})), s);
  ASSERT_GT(run.hitPixels, 500u);
  double worst = 0;
  for (const glm::vec4& p : run.hits.position)
    if (p.w > 0.5f) worst = std::max(worst, std::abs(double(p.z) - 3.0));
  EXPECT_LT(worst, 1e-3);
  // A line has no surface: no NaN and no crash, whatever is drawn.
  for (const std::string& backend : {"cpu", "gpu"}) {
    RenderRun l = renderScene(Scene::points(loadPoints(lineFile, {})), pssSettings(64, backend), &context());
    EXPECT_EQ(l.nanPixels, 0u) << backend;
  }
  // One point repeated: no spacing to scale h by, said with the file's name.
  const std::string same = dir.file("same.xyz", "1 2 3\n1 2 3\n1 2 3\n");
  const test::CliResult r = test::runIsopoint("render " + same + " --method pss --backend cpu -o " + dir.path("same.png"));
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("same.xyz"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.path("same.png")));
  const std::string empty = dir.file("empty.xyz", "");
  const test::CliResult e = test::runIsopoint("render " + empty + " --method pss -o " + dir.path("empty.png"));
  EXPECT_EQ(e.code, 1) << e.output;
  EXPECT_NE(e.output.find("empty.xyz"), std::string::npos) << e.output;
}

// A ball of points (centre kBallCentre, radius kBallRadius) over a plane of points at z = 0
// spanning [0, kPlaneSide]^2.
const glm::dvec3 kBallCentre(20.0, 20.0, 6.0);
constexpr double kBallRadius = 4.0, kPlaneSide = 39.6;

PointCloud ballOverPlane() {
  PointCloud cloud;
  for (int i = 0; i < 100; ++i)
    for (int j = 0; j < 100; ++j) cloud.positions.emplace_back(0.4f * float(i), 0.4f * float(j), 0.0f);
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int k = 0; k < 6000; ++k) {
    const glm::dvec3 v = glm::normalize(glm::dvec3(g(rng), g(rng), g(rng)));
    cloud.positions.emplace_back(kBallCentre + kBallRadius * v);
  }
  return cloud;
}

// The ball's outline against the plane behind it: a ray that passes just outside the ball meets
// the ball's outermost balls first (their planes reach past the surface) and must go on to the
// plane (pointProjectLayers); the paper's pass kills it, which leaves a crack around the ball.
TEST(PointPss, RaysPastAnOutlineMeetTheSurfaceBehind) {
  (void)context();
  const PointCloud cloud = ballOverPlane();
  RenderSettings s = pssSettings(200, "cpu");
  s.camera.elevationDeg = 30.0;
  RenderRun prep;
  const auto prepared = prepareScene(Scene::points(cloud), s, prep);
  const Camera camera = prepared->camera(s.camera, s.width, s.height);
  const double b = pointPssParams(cloud, s.pointH, s.pointIterations).ballRadius;
  RenderRun cpu = renderScene(Scene::points(cloud), s);
  s.backend = "gpu";
  RenderRun gpu = renderScene(Scene::points(cloud), s, &context());
  std::size_t rim = 0, cpuMissed = 0, gpuMissed = 0, cpuWrong = 0;
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      const Ray ray = camera.ray(x, y);
      // Judged: rays passing the true sphere within 3 b outside it (0.02 mm clear of its noise-free
      // surface) that meet the plane inside its square (away from its edge) behind it.
      const double tc = glm::dot(kBallCentre - ray.origin, ray.dir);
      const double miss = glm::length(ray.origin + tc * ray.dir - kBallCentre);
      if (!(miss > kBallRadius + 0.02 && miss < kBallRadius + 3.0 * b) || ray.dir.z >= 0.0) continue;
      const glm::dvec3 onPlane = ray.origin + (-ray.origin.z / ray.dir.z) * ray.dir;
      if (std::min(onPlane.x, onPlane.y) < 2.0 || std::max(onPlane.x, onPlane.y) > kPlaneSide - 2.0) continue;
      ++rim;
      const std::size_t i = std::size_t(y) * s.width + x;
      cpuMissed += !(cpu.hits.position[i].w > 0.5f);
      gpuMissed += !(gpu.hits.position[i].w > 0.5f);
      cpuWrong += cpu.hits.position[i].w > 0.5f && std::abs(cpu.hits.position[i].z) > 0.1f;  // not on the plane
    }
  ASSERT_GT(rim, 300u);
  // Measured 0 and 0 of 990 (without the layers behind a failed ball: 26 on the GL pass).
  EXPECT_LE(double(cpuMissed), 0.005 * double(rim));
  EXPECT_LE(double(gpuMissed), 0.005 * double(rim));
  EXPECT_LE(double(cpuWrong), 0.005 * double(rim)) << "hits off the plane";
  std::printf("outline: %zu rays past the ball onto the plane, %zu (CPU) and %zu (GL) missed, %zu off the plane\n", rim, cpuMissed, gpuMissed,
              cpuWrong);
}

// The ball over the plane, lit from above at an angle: the plane's hits in shadow are those whose
// ray towards the light meets the true sphere (analytic), on both backends.
TEST(PointPss, ShadowsFallWhereTheLightRayMeetsTheSphere) {
  (void)context();
  const PointCloud cloud = ballOverPlane();
  const glm::dvec3 centre = kBallCentre;
  const double radius = kBallRadius;
  RenderSettings s = pssSettings(160, "cpu");
  s.shadows = true;
  s.shading.lightAzimuthDeg = 40.0;
  s.shading.lightElevationDeg = 40.0;
  s.camera.elevationDeg = 50.0;
  RenderRun prep;
  const auto prepared = prepareScene(Scene::points(cloud), s, prep);
  const glm::dvec3 l(lightDirection(s.shading, prepared->camera(s.camera, s.width, s.height)));
  RenderRun cpu = renderScene(Scene::points(cloud), s);
  s.backend = "gpu";
  RenderRun gpu = renderScene(Scene::points(cloud), s, &context());
  std::size_t plane = 0, shadowTruth = 0, wrong = 0, boundary = 0, flagsApart = 0, both = 0;
  for (std::size_t i = 0; i < cpu.hits.position.size(); ++i) {
    const glm::vec4 p = cpu.hits.position[i];
    if (p.w > 0.5f && gpu.hits.position[i].w > 0.5f) {
      ++both;
      flagsApart += (cpu.hits.normal[i].w < -0.5f) != (gpu.hits.normal[i].w < -0.5f);
    }
    if (!(p.w > 0.5f) || std::abs(p.z) > 0.05f) continue;  // the plane's hits only
    ++plane;
    // Distance from the sphere's centre to the ray x + t l, t > 0.
    const glm::dvec3 x(p), toC = centre - x;
    const double along = glm::dot(toC, l);
    const double miss = glm::length(toC - along * l);
    if (std::abs(miss - radius) < 0.3) {  // the penumbra of the sampled sphere: either is right
      ++boundary;
      continue;
    }
    const bool truth = along > 0.0 && miss < radius;
    shadowTruth += truth;
    wrong += truth != (cpu.hits.normal[i].w < -0.5f);
  }
  ASSERT_GT(plane, 5000u);
  EXPECT_GT(shadowTruth, 300u);
  EXPECT_LE(double(wrong), 0.005 * double(plane - boundary)) << wrong << " of " << plane - boundary;
  EXPECT_GE(cpu.counter("shadowed"), shadowTruth);  // and the sphere's own side away from the light
  EXPECT_LE(double(flagsApart), 0.01 * double(both)) << "GPU and CPU shadow flags";
}

// The first intersection t > 0 of the ray o + t d (d unit) with the true sphere, or -1.
double sphereEntry(const glm::dvec3& o, const glm::dvec3& d) {
  const glm::dvec3 oc = o - kBallCentre;
  const double b = glm::dot(oc, d), c = glm::dot(oc, oc) - kBallRadius * kBallRadius, disc = b * b - c;
  if (disc < 0.0) return -1.0;
  const double t = -b - std::sqrt(disc);
  return t > 0.0 ? t : -1.0;
}

// One mirror bounce, against the analytic scene: the plane's mirror rays meet the true sphere
// where they should and the sphere's meet the plane where they should, on both backends; a mirror
// ray that leaves the scene mixes in the background by exactly the reflectivity.
TEST(PointPss, MirrorRaysMeetTheTrueSceneAndMixByTheReflectivity) {
  (void)context();
  const PointCloud cloud = ballOverPlane();
  RenderSettings s = pssSettings(160, "cpu");
  s.camera.elevationDeg = 35.0;
  s.reflect = true;
  s.reflectivity = 0.4;
  RenderRun prep;
  const auto prepared = prepareScene(Scene::points(cloud), s, prep);
  const Camera camera = prepared->camera(s.camera, s.width, s.height);
  RenderRun cpu = renderScene(Scene::points(cloud), s);
  s.backend = "gpu";
  RenderRun gpu = renderScene(Scene::points(cloud), s, &context());
  ASSERT_TRUE(cpu.hits.hasReflection());
  ASSERT_TRUE(gpu.hits.hasReflection());
  std::size_t judged = 0, wrong = 0, offTruth = 0, planeInBall = 0, ballInPlane = 0, both = 0, apart = 0;
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      const std::size_t i = std::size_t(y) * s.width + x;
      const glm::vec4 p = cpu.hits.position[i];
      if (!(p.w > 0.5f)) continue;
      const bool cpuMirror = cpu.hits.reflectedPosition[i].w > 0.5f;
      if (gpu.hits.position[i].w > 0.5f) {
        ++both;
        const bool gpuMirror = gpu.hits.reflectedPosition[i].w > 0.5f;
        apart += gpuMirror != cpuMirror ||
                 (cpuMirror && glm::distance(glm::vec3(gpu.hits.reflectedPosition[i]), glm::vec3(cpu.hits.reflectedPosition[i])) > 0.1f);
      }
      // The truth: the mirror ray about the hit's normal (whose own error, tested above, would
      // swing a reflection many millimetres away by twice its angle) met with the true scene.
      const glm::dvec3 x0(p), d = camera.ray(x, y).dir, n(cpu.hits.normal[i]);
      const bool onPlane = std::abs(x0.z) < 0.05;
      const bool onBall = std::abs(glm::distance(x0, kBallCentre) - kBallRadius) < 0.1;
      if (!onPlane && !onBall) continue;  // where the ball meets the plane
      const glm::dvec3 r = d - 2.0 * glm::dot(d, n) * n;
      glm::dvec3 truth;
      bool meets = false, edge = false;
      if (onPlane) {
        const double t = sphereEntry(x0, r);
        meets = t > 0.0;
        truth = x0 + t * r;
        // Grazing the ball's outline: either answer is right.
        const glm::dvec3 toC = kBallCentre - x0;
        edge = std::abs(glm::length(toC - glm::dot(toC, r) * r) - kBallRadius) < 0.3;
        planeInBall += meets;
      } else if (r.z < 0.0) {
        const double t = -x0.z / r.z;
        truth = x0 + t * r;
        meets = truth.x > 0.0 && truth.y > 0.0 && truth.x < kPlaneSide && truth.y < kPlaneSide;
        edge = std::min({truth.x, truth.y, kPlaneSide - truth.x, kPlaneSide - truth.y}) < 1.0 || std::abs(r.z) < 0.1;
        ballInPlane += meets;
      }
      if (edge) continue;
      ++judged;
      wrong += meets != cpuMirror;
      if (meets && cpuMirror) offTruth += glm::distance(glm::dvec3(cpu.hits.reflectedPosition[i]), truth) > 0.1;
    }
  EXPECT_GT(planeInBall, 300u);
  EXPECT_GT(ballInPlane, 100u);
  ASSERT_GT(judged, 5000u);
  EXPECT_LE(double(wrong), 0.005 * double(judged)) << wrong << " of " << judged;
  EXPECT_LE(double(offTruth), 0.005 * double(planeInBall + ballInPlane)) << offTruth;
  EXPECT_EQ(cpu.counter("reflected"),
            std::size_t(std::count_if(cpu.hits.reflectedPosition.begin(), cpu.hits.reflectedPosition.end(),
                                      [](const glm::vec4& q) { return q.w > 0.5f; })));
  EXPECT_LE(double(apart), 0.01 * double(both)) << "GPU and CPU mirror hits: " << apart << " of " << both;

  // The mix: where the mirror ray leaves the scene the colour is (1 - rho) lit + rho background,
  // against the same hits rendered without mirror rays (one count of rounding either way).
  for (const std::string& backend : {"cpu", "gpu"}) {
    s.backend = backend;
    s.reflect = true;
    const RenderRun mirrored = renderScene(Scene::points(cloud), s, &context());
    s.reflect = false;
    const RenderRun plain = renderScene(Scene::points(cloud), s, &context());
    std::size_t open = 0, off = 0;
    for (std::size_t i = 0; i < mirrored.hits.position.size(); ++i) {
      if (!(mirrored.hits.position[i].w > 0.5f) || mirrored.hits.reflectedPosition[i].w > 0.5f) continue;
      if (glm::distance(glm::vec3(mirrored.hits.position[i]), glm::vec3(plain.hits.position[i])) > 1e-4f) continue;
      ++open;
      for (int a = 0; a < 3; ++a) {
        const double expected = (1.0 - s.reflectivity) * plain.rgba[4 * i + a] + s.reflectivity * 255.0 * kBackground[a];
        off += std::abs(double(mirrored.rgba[4 * i + a]) - expected) > 1.01;
      }
    }
    EXPECT_GT(open, 5000u) << backend;
    EXPECT_EQ(off, 0u) << backend;
  }
}

TEST(PointPss, MirrorRaysAreRefusedWhereNoneAreTraced) {
  RenderSettings s = pssSettings(32, "cpu");
  s.reflect = true;
  s.method = "points";
  const PointCloud cloud = makeSyntheticPoints("synthetic-points:sphere,count=500");
  EXPECT_THROW((void)renderScene(Scene::points(cloud), s), UsageError);
  s.method = "pss";
  s.backend = "gpu";
  s.pointPasses = true;
  EXPECT_THROW((void)renderScene(Scene::points(cloud), s, &context()), UsageError);
  const test::CliResult r = test::runIsopoint("render synthetic-points:sphere,count=500 --reflectivity 0.5 -o /dev/null");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--reflect"), std::string::npos) << r.output;
}

TEST(PointPss, ShadowsAreRefusedWhereNoShadowRaysAreTraced) {
  RenderSettings s = pssSettings(32, "cpu");
  s.shadows = true;
  s.method = "points";
  EXPECT_THROW((void)renderScene(Scene::points(makeSyntheticPoints("synthetic-points:sphere,count=500")), s), UsageError);
}

// The bunny has no analytic truth: the point PSS is checked against a second method on the same
// points, the SLIM fitted to them (paper 002), pixel by pixel in one camera.
TEST(PointPss, TheBunnyLiesWhereItsSlimLies) {
  const std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  const PointCloud cloud = loadPoints(data + "/points/bunny/bun_zipper.ply", {});
  RenderSettings s = pssSettings(128, "cpu");
  RenderRun pss = renderScene(Scene::points(cloud), s);
  s.method = "slim";
  RenderRun slim = renderScene(Scene::points(cloud), s);
  const Bounds box = cloud.bounds();
  const double diagonal = glm::length(box.hi - box.lo);
  std::size_t either = 0, both = 0;
  double sum2 = 0;
  std::vector<double> dists;
  for (std::size_t i = 0; i < pss.hits.position.size(); ++i) {
    const bool a = pss.hits.position[i].w > 0.5f, b = slim.hits.position[i].w > 0.5f;
    either += a || b;
    if (!(a && b)) continue;
    ++both;
    const glm::dvec3 d = glm::dvec3(pss.hits.position[i]) - glm::dvec3(slim.hits.position[i]);
    sum2 += glm::dot(d, d);
    dists.push_back(glm::length(d) / diagonal);
  }
  ASSERT_GT(both, 2000u);
  std::sort(dists.begin(), dists.end());
  const double median = dists[dists.size() / 2];
  const double within = double(std::upper_bound(dists.begin(), dists.end(), 0.001) - dists.begin()) / double(both);
  EXPECT_GE(double(both), 0.97 * double(either)) << "the silhouettes agree";
  EXPECT_LT(median, 0.0005) << "of the bounding diagonal";
  // Measured 0.937: the two smooth at different scales (h = 2 spacings, SLIM by MDL radii), and a
  // few pixels see different layers (the holes under the bunny, rims; p99 1.8 % of the diagonal).
  EXPECT_GE(within, 0.9) << "common pixels within 0.1 % of the diagonal";
  std::printf("bunny: point PSS and SLIM on %zu common pixels of %zu: median %.5f of the diagonal apart, %.3f within 0.001, RMS %.4f\n",
              both, either, median, within, std::sqrt(sum2 / double(both)) / diagonal);
}

// Paper 001's knee pipeline on a real CT: the tooth -> extract (the volume PSS's samples, which lie
// on the volume PSS's surface: extract_test) -> the point PSS. A ray from 2 voxels out along each
// sample's normal meets the point PSS at the sample: the two surfaces agree.
TEST(PointPss, ToothSamplesLieOnThePointPssOfThemselves) {
  const std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  ExtractSettings s;
  s.render.input = data + "/volumes/tooth/tooth.nhdr";
  std::ostringstream notes;
  const PointCloud cloud = extractSurfacePoints(s, notes);
  ASSERT_GT(cloud.size(), 10000u);
  RenderSettings r;
  const PointPssModel model = buildPointPss(cloud, pointPssParams(cloud, r.pointH, r.pointIterations));
  // A ray whose own sheet's ball fails there (a thin wall, a sharp rim) goes on to the layer
  // behind (pointProjectLayers) and meets the surface there, voxels beyond its sample: counted
  // apart, not in the RMS of the sheet the sample lies on.
  std::size_t tried = 0, found = 0, beyond = 0;
  double sum2 = 0;
  for (std::size_t i = 0; i < cloud.size(); i += 11) {
    const glm::dvec3 p(cloud.positions[i]), n(cloud.normals[i]);
    glm::dvec3 hit, normal;
    ++tried;
    const int outcome = pointRayOutcome(model, Ray{p + 2.0 * n, -n}, hit, normal);
    if (outcome == kernel::POINT_MISSED || outcome == kernel::POINT_BUDGET) continue;
    ++found;
    if (glm::distance(hit, p) > 1.0) {
      ++beyond;
      continue;
    }
    sum2 += glm::dot(hit - p, hit - p);
  }
  EXPECT_GT(double(found), 0.98 * double(tried));
  // Measured 33 of 5 848 (0.6 %), 30 of them 1-2.4 voxels behind, 3 at 6-9.
  EXPECT_LT(double(beyond), 0.01 * double(tried)) << "rays that met the surface more than a voxel from their sample";
  const double rms = std::sqrt(sum2 / double(found - beyond));
  // The point PSS smooths over 2h = 4 sample spacings (about 3.6 voxels), the volume PSS over 1 voxel:
  // measured 0.069 voxel RMS apart at the default h over the rays that met the sample's own sheet.
  EXPECT_LT(rms, 0.2) << "voxels RMS between the volume PSS samples and the point PSS";
  std::printf("tooth: %zu samples, point PSS within %.4f voxel RMS of them (%zu of %zu rays, %zu beyond a voxel)\n", cloud.size(), rms,
              found, tried, beyond);
}

}  // namespace
}  // namespace isopoint
