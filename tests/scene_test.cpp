// Scenes, the method registry and the frame lifecycle: point clouds render end to end, methods
// compose by depth, and the registry turns requests it cannot honour into usage errors.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <optional>
#include <random>

#include "app/method_registry.h"
#include "app/render_command.h"
#include "core/shapes.h"
#include "gpu/renderer.h"
#include "tests/test_support.h"
#include "volumes/load.h"

using namespace isopoint;

namespace {

gpu::Context& context() { return test::headlessContext(); }

// Points uniform on a sphere (normalised Gaussian vectors), with their exact outward normals.
PointCloud spherePoints(const glm::dvec3& centre, double radius, int count, bool normals, unsigned seed = 7) {
  PointCloud c;
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int i = 0; i < count; ++i) {
    glm::dvec3 d(g(rng), g(rng), g(rng));
    d = glm::normalize(d);
    c.positions.emplace_back(centre + radius * d);
    if (normals) c.normals.emplace_back(d);
  }
  c.truth = std::make_shared<Sphere>(centre, radius, 1.0);
  return c;
}

// The first crossing of a ray with a sphere, analytically.
std::optional<double> raySphere(const Ray& ray, const glm::dvec3& centre, double radius) {
  glm::dvec3 o = ray.origin - centre;
  double b = glm::dot(o, ray.dir), c = glm::dot(o, o) - radius * radius, disc = b * b - c;
  if (disc < 0) return std::nullopt;
  double t = -b - std::sqrt(disc);
  return t > 0 ? std::optional<double>(t) : std::nullopt;
}

RenderSettings pointSettings(int size) {
  RenderSettings s;
  s.width = s.height = size;
  return s;
}

}  // namespace


namespace {

// Each point's mean distance to its six nearest others, averaged over the points, over every pair.
/// The mean over every `stride`-th point of its mean distance to its six nearest others, by
/// brute force over every pair.
double bruteForceSpacing(const PointCloud& cloud, std::size_t stride = 1) {
  double sum = 0;
  std::size_t queries = 0;
  for (std::size_t i = 0; i < cloud.size(); i += stride) {
    std::vector<double> d;
    for (std::size_t j = 0; j < cloud.size(); ++j)
      if (j != i) d.push_back(glm::length(glm::dvec3(cloud.positions[i]) - glm::dvec3(cloud.positions[j])));
    std::partial_sort(d.begin(), d.begin() + 6, d.end());
    sum += (d[0] + d[1] + d[2] + d[3] + d[4] + d[5]) / 6;
    ++queries;
  }
  return sum / double(queries);
}

}  // namespace

TEST(PointScene, BoundsAreThePointsBoxAndDefaultsGiveTheirSpacing) {
  PointCloud c;
  c.positions = {{1, 2, 3}, {4, -1, 3}, {2, 2, 9}};
  Scene s = Scene::points(c);
  EXPECT_EQ(s.kind(), SceneKind::Points);
  EXPECT_EQ(s.bounds().lo, glm::dvec3(1, -1, 3));
  EXPECT_EQ(s.bounds().hi, glm::dvec3(4, 2, 9));
  // k is capped at the two other points: (1,2,3) to (4,-1,3) sqrt 18 and to (2,2,9) sqrt 37;
  // (4,-1,3) to (2,2,9): sqrt(4 + 9 + 36) = 7.
  const double a = std::sqrt(18.0), b = std::sqrt(37.0), c2 = 7.0;
  EXPECT_NEAR(s.defaults().pointSpacing, ((a + b) / 2 + (a + c2) / 2 + (b + c2) / 2) / 3, 1e-9);
  // A square lattice of step 2 (inside, the six nearest are four at 2 and two at 2 sqrt 2) against
  // brute force over every pair.
  PointCloud grid;
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j) grid.positions.emplace_back(2.0f * i, 2.0f * j, 0.1f * float((i * 7 + j * 3) % 5));
  const double expected = bruteForceSpacing(grid);
  EXPECT_NEAR(meanPointSpacing(grid), expected, 1e-9);
  EXPECT_GT(expected, 2.27);  // the lattice's own six-neighbour mean, raised at the border
  // Collinear points (a box of zero area): a uniform grid sized from the area once scanned
  // billions of empty cells here; the spacing is exact and immediate. 2001 points 0.5 apart.
  PointCloud line;
  for (int i = 0; i <= 2000; ++i) line.positions.emplace_back(0.5f * float(i), 0.0f, 0.0f);
  const double lineExpected = bruteForceSpacing(line);
  EXPECT_NEAR(meanPointSpacing(line, 6, std::size_t(1) << 20), lineExpected, 1e-9);
  EXPECT_NEAR(lineExpected, 1.0, 0.002);  // inside: 0.5, 0.5, 1, 1, 1.5, 1.5
  EXPECT_THROW((void)s.grid(), std::logic_error);
}

// Past 65 536 points the spacing's neighbours are bounded through a subsample and found in one
// pass over the cloud: still exact, on a noisy sphere with a dense cluster, exact duplicates
// (a scanner's repeated returns) and far outliers.
TEST(PointScene, SpacingOfALargeCloudIsExactWithDuplicatesAndOutliers) {
  PointCloud cloud;
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int i = 0; i < 150000; ++i) {
    const glm::dvec3 d = glm::normalize(glm::dvec3(g(rng), g(rng), g(rng)));
    cloud.positions.emplace_back(d * (30.0 + 0.2 * g(rng)));
  }
  for (int i = 0; i < 20000; ++i) cloud.positions.emplace_back(30.0 + 0.05 * g(rng), 0.05 * g(rng), 0.05 * g(rng));
  for (int i = 0; i < 20000; ++i) cloud.positions.push_back(cloud.positions[std::size_t(i) * 7]);
  for (int i = 0; i < 50; ++i) cloud.positions.emplace_back(500.0 + 40.0 * i, -300.0, 90.0 * (i % 3));
  std::shuffle(cloud.positions.begin(), cloud.positions.end(), rng);
  const std::size_t stride = cloud.size() / 2000;
  EXPECT_NEAR(meanPointSpacing(cloud), bruteForceSpacing(cloud, stride), 1e-9);
}

TEST(PointSplats, OrientedDiscsCoverTheSphereAndLieOnIt) {
  (void)context();
  const glm::dvec3 centre(31.5);
  RenderRun run = renderScene(Scene::points(spherePoints(centre, 20.0, 20000, true)), pointSettings(128), &context());
  EXPECT_EQ(run.method, "points");
  ASSERT_TRUE(run.error);
  EXPECT_EQ(run.nanPixels, 0u);
  EXPECT_GE(run.error->coverage, 0.995);
  // Discs tangent to the sphere, blended: within a few hundredths of a mm of it.
  EXPECT_LT(run.error->rmsVox, 0.05);
  EXPECT_LT(run.error->normalMeanDeg, 3.0);
  EXPECT_EQ(run.counter("points"), 20000u);
}

TEST(PointSplats, SpritesWithoutNormalsCoverTheSphereAndFaceTheViewer) {
  (void)context();
  RenderRun run = renderScene(Scene::points(spherePoints(glm::dvec3(0.0), 10.0, 20000, false)), pointSettings(96), &context());
  ASSERT_TRUE(run.error);
  EXPECT_GE(run.error->coverage, 0.99);
  // Opaque sprites stand up to one splat radius (1.5 spacings) off the surface.
  EXPECT_LT(run.error->maxVox, 1.5 * 1.5 * run.pointSpacing + 0.05);
  const HitImage& h = run.hits;
  for (int y = 0; y < h.height; ++y)
    for (int x = 0; x < h.width; ++x) {
      if (!h.hit(x, y)) continue;
      glm::dvec3 p(h.position[std::size_t(y) * h.width + x]), n(h.normal[std::size_t(y) * h.width + x]);
      ASSERT_LE(glm::dot(n, glm::normalize(p - run.camera->eye())), 1e-4) << "normal facing away at " << x << "," << y;
    }
}

TEST(Composition, EachPixelShowsTheNearerOfAVolumeAndAPointCloud) {
  (void)context();
  // A PSS sphere (radius 12 about (31.5,31.5,31.5)) and a point sphere (radius 8) poking out of
  // its front right, seen from -y (azimuth 0): where both are crossed the nearer crossing wins.
  const glm::dvec3 volumeCentre(31.5), pointCentre(40.0, 27.0, 31.5);
  RenderSettings s;
  s.width = s.height = 96;
  s.camera.azimuthDeg = 0;
  s.camera.elevationDeg = 10;
  RenderRun volumeRun, pointRun;
  auto volume = prepareScene(Scene::volume(makeSynthetic("synthetic:sphere,n=64,radius=12")), s, volumeRun);
  auto points = prepareScene(Scene::points(spherePoints(pointCentre, 8.0, 20000, true)), s, pointRun);
  auto pss = makeSceneMethod(*volume, s, volumeRun);
  auto splats = makeSceneMethod(*points, s, pointRun);
  Bounds both = volume->bounds;
  both.add(points->bounds.lo);
  both.add(points->bounds.hi);
  Camera camera(s.camera, both.lo, both.hi, s.width, s.height);
  for (bool pssFirst : {true, false}) {
    gpu::Renderer renderer(s.width, s.height);
    std::vector<gpu::SceneMethod*> layers = pssFirst ? std::vector<gpu::SceneMethod*>{pss.get(), splats.get()}
                                                     : std::vector<gpu::SceneMethod*>{splats.get(), pss.get()};
    gpu::FrameResult f = renderer.render(layers, camera);
    int checked = 0, pointsWon = 0, volumeWon = 0;
    for (int y = 0; y < s.height; ++y)
      for (int x = 0; x < s.width; ++x) {
        Ray ray = camera.ray(x, y);
        auto tv = raySphere(ray, volumeCentre, 12.0);
        auto tp = raySphere(ray, pointCentre, 8.0);
        if (!tv || !tp || std::abs(*tv - *tp) < 1.0) continue;  // both crossed, clearly apart
        std::size_t i = std::size_t(y) * s.width + x;
        if (f.hits.position[i].w < 0.5f) continue;  // silhouette pixels of either method
        double t = glm::dot(glm::dvec3(f.hits.position[i]) - ray.origin, ray.dir);
        ++checked;
        EXPECT_NEAR(t, std::min(*tv, *tp), 0.3) << "pixel " << x << "," << y << (pssFirst ? " pss first" : " points first");
        (*tp < *tv ? pointsWon : volumeWon) += 1;
      }
    std::printf("composition (%s first): %d pixels checked, points nearer on %d, the volume on %d\n",
                pssFirst ? "pss" : "points", checked, pointsWon, volumeWon);
    EXPECT_GT(checked, 100);
    EXPECT_GT(pointsWon, 20);  // the configuration has both orders of depth
    EXPECT_GT(volumeWon, 20);
  }
}

TEST(MethodRegistry, EveryKindHasItsDefaultAndRefusalsNameTheMethodsThatWork) {
  EXPECT_EQ(resolveMethod("", SceneKind::Volume).name, "pss");
  EXPECT_EQ(resolveMethod("", SceneKind::Points).name, "points");
  EXPECT_EQ(resolveMethod("", SceneKind::Slim).name, "slim");
  for (const MethodEntry& e : methodRegistry()) {
    EXPECT_FALSE(e.kinds.empty()) << e.name;
    EXPECT_TRUE(bool(e.makeGpu)) << e.name;
    EXPECT_EQ(findMethod(e.name), &e);
  }
  try {
    (void)resolveMethod("raycast", SceneKind::Points);
    FAIL() << "raycast accepted a point scene";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("methods that do: pss, points, slim"), std::string::npos) << e.what();
  }
  try {
    (void)resolveMethod("points", SceneKind::Volume);
    FAIL() << "points accepted a volume";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("predictor, pss, raycast, mesh"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)resolveMethod("nosuch", SceneKind::Volume), UsageError);
  // A method without a CPU twin refuses the CPU backend before any work.
  RenderSettings s;
  s.backend = "cpu";
  s.method = "mesh";
  EXPECT_THROW((void)renderGrid(makeSynthetic("synthetic:sphere,n=16"), s), UsageError);
  s.method = "raycast";
  s.gradientThreshold = 0.1;
  EXPECT_THROW((void)renderGrid(makeSynthetic("synthetic:sphere,n=16"), s), UsageError);
}
