// `isopoint extract`: a volume's surface as oriented points (issue 15), checked against the
// analytic truth, against the renderer's own surface on a real CT, and through the independent
// PLY reader.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "app/extract_command.h"
#include "app/method_registry.h"
#include "core/cell_fits.h"
#include "core/shapes.h"
#include "tests/fixtures.h"
#include "tests/test_support.h"
#include "volumes/points.h"
#include "volumes/scenes.h"
#include "volumes/writers.h"

namespace isopoint {
namespace {

struct TruthError {
  double rms = 0, meanAngleDeg = 0;
  std::size_t count = 0;
};

TruthError errorAgainstTruth(const PointCloud& cloud) {
  TruthError e;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const glm::dvec3 p(cloud.positions[i]);
    const double d = cloud.truth->distance(p);
    e.rms += d * d;
    const double c = glm::clamp(glm::dot(glm::dvec3(cloud.normals[i]), cloud.truth->normal(p)), -1.0, 1.0);
    e.meanAngleDeg += std::acos(c) * 180.0 / M_PI;  // signed: an inward normal counts 180 degrees
    ++e.count;
  }
  e.rms = std::sqrt(e.rms / double(e.count));
  e.meanAngleDeg /= double(e.count);
  return e;
}

PointCloud extracted(const std::string& input, bool fromMesh = false, double spacing = 0.0) {
  ExtractSettings s;
  s.render.input = input;
  s.fromMesh = fromMesh;
  s.spacing = spacing;
  std::ostringstream notes;
  return extractSurfacePoints(s, notes);
}

TEST(Extract, SphereAndTorusPointsLieOnTheTruthWithItsNormals) {
  for (const char* input : {"synthetic:sphere,n=64,radius=20", "synthetic:torus,n=64"}) {
    const PointCloud cloud = extracted(input);
    ASSERT_TRUE(cloud.truth) << input;
    // One sample per crossing cell: the sphere's area in voxel faces is 4 pi R^2 = 5027 mm^2.
    EXPECT_GT(cloud.size(), 1000u) << input;
    const TruthError e = errorAgainstTruth(cloud);
    EXPECT_LT(e.rms, 0.03) << input << ": voxels RMS";
    EXPECT_LT(e.meanAngleDeg, 1.0) << input;
    ASSERT_EQ(cloud.values.size(), cloud.size()) << input;
    double worstValue = 0;
    for (const float v : cloud.values) worstValue = std::max(worstValue, std::abs(double(v) - 0.5));
    EXPECT_LT(worstValue, 0.05) << input << ": the trilinear value at a surface point is near the iso-value 0.5";
    std::printf("%s: %zu PSS samples, %.4f voxel RMS from the truth, normals %.2f deg off\n", input, cloud.size(), e.rms,
                e.meanAngleDeg);  // the README's figures
  }
  EXPECT_GT(extracted("synthetic:sphere,n=64,radius=20").size(), 5000u);
}

TEST(Extract, MeshVerticesLieOnTheTruthFacingOut) {
  const PointCloud cloud = extracted("synthetic:sphere,n=64,radius=20", true);
  ASSERT_TRUE(cloud.truth);
  EXPECT_GT(cloud.size(), 5000u);
  const TruthError e = errorAgainstTruth(cloud);
  // Marching-cubes vertices lie on the trilinear iso-surface, within a tenth of a voxel of the truth.
  EXPECT_LT(e.rms, 0.1);
  EXPECT_LT(e.meanAngleDeg, 2.0);
  std::printf("marching-cubes vertices: %zu, %.4f voxel RMS from the truth, normals %.2f deg off\n", cloud.size(), e.rms,
              e.meanAngleDeg);
}

// The gradient surface of the synthetic sphere: |grad f| peaks where the profile crosses 0.5, on
// the true sphere, so the samples of --gradient lie on it too.
TEST(Extract, GradientSurfacePointsLieOnTheSphere) {
  ExtractSettings s;
  s.render.input = "synthetic:sphere,n=64,radius=20";
  s.render.gradientThreshold = 0.5;
  std::ostringstream notes;
  const PointCloud cloud = extractSurfacePoints(s, notes);
  ASSERT_TRUE(cloud.truth);
  EXPECT_GT(cloud.size(), 5000u);
  const TruthError e = errorAgainstTruth(cloud);
  EXPECT_LT(e.rms, 0.1) << "voxels RMS";
  EXPECT_LT(e.meanAngleDeg, 2.0) << "normals turned outward, down the gradient";
  std::printf("gradient surface: %zu samples, %.4f voxel RMS from the truth, normals %.2f deg off\n", cloud.size(), e.rms,
              e.meanAngleDeg);
}

TEST(Extract, ThinnedPointsKeepTheirDistanceAndCoverTheDropped) {
  const PointCloud all = extracted("synthetic:sphere,n=48,radius=15");
  const double spacing = 2.0;
  const PointCloud thin = thinPoints(all, spacing);
  ASSERT_GT(thin.size(), 100u);
  ASSERT_LT(thin.size(), all.size() / 3);
  ASSERT_EQ(thin.normals.size(), thin.size());
  double closest = 1e30;
  for (std::size_t i = 0; i < thin.size(); ++i)
    for (std::size_t j = i + 1; j < thin.size(); ++j)
      closest = std::min(closest, double(glm::distance(thin.positions[i], thin.positions[j])));
  EXPECT_GE(closest, spacing);
  double worstGap = 0;
  for (const glm::vec3& p : all.positions) {
    double nearest = 1e30;
    for (const glm::vec3& q : thin.positions) nearest = std::min(nearest, double(glm::distance(p, q)));
    worstGap = std::max(worstGap, nearest);
  }
  EXPECT_LT(worstGap, spacing);
}

TEST(Extract, ThePlyReadsBackThroughTheReader) {
  const PointCloud cloud = extracted("synthetic:sphere,n=32,radius=10");
  test::TempFolder dir("extract");
  const std::string path = dir.path("points.ply");
  writePointsPly(cloud, path);
  PointFileInfo info;
  const PointCloud back = loadPoints(path, {}, &info);
  EXPECT_EQ(info.format, "PLY binary little-endian");
  ASSERT_EQ(back.size(), cloud.size());
  ASSERT_EQ(back.normals.size(), cloud.size());
  ASSERT_EQ(back.values.size(), cloud.size());
  std::size_t positions = 0, values = 0;
  double normalShift = 0;  // the reader renormalises normals in double: the last float bit may move
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    positions += back.positions[i] != cloud.positions[i];
    values += back.values[i] != cloud.values[i];
    normalShift = std::max(normalShift, double(glm::length(back.normals[i] - cloud.normals[i])));
  }
  EXPECT_EQ(positions, 0u);
  EXPECT_EQ(values, 0u);
  EXPECT_LT(normalShift, 1e-6);
}

// On a real CT the points lie on the surface the PSS render draws: a ray from 2 voxels out along
// each point's normal finds the cell scheme's surface (core/cell_fits.h) at the point.
TEST(Extract, ToothPointsLieOnThePssRenderSurface) {
  const std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  RenderSettings r;
  r.input = data + "/volumes/tooth/tooth.nhdr";
  r.method = "pss";
  LoadOptions load = r.load;
  load.bytesPerVoxel = renderBytesPerVoxel(r);
  RenderRun run;
  const auto prepared = prepareScene(loadScene(r.input, load, renderBytesPerPoint(r)), r, run);
  ExtractSettings s;
  s.render = r;
  std::ostringstream notes;
  const PointCloud cloud = extractSurfacePoints(s, notes);
  ASSERT_GT(cloud.size(), 10000u);
  const PreparedVolume& v = *prepared->volume;
  PssParams params = r.pss;
  params.scheme = PssScheme::Cells;
  const CellFitTable table = buildCellFits(v.volume(), params);
  const PssConstants c = pssConstants(params, v.grid);
  std::size_t found = 0, tried = 0;
  double sum2 = 0;
  for (std::size_t i = 0; i < cloud.size(); i += 7) {
    const glm::dvec3 p(cloud.positions[i]), n(cloud.normals[i]);
    const Ray ray{p + 2.0 * n, -n};
    glm::dvec3 hit, normal;
    ++tried;
    if (!cellRayHit(v.grid, table, c, ray, 2.0, hit, normal)) continue;
    ++found;
    sum2 += glm::dot(hit - p, hit - p);
  }
  EXPECT_GT(double(found), 0.98 * double(tried));
  EXPECT_LT(std::sqrt(sum2 / double(found)), 0.05) << "voxels RMS between a point and the rendered surface";
}

TEST(Extract, BadRequestsExitWithTheReasonAndWriteNothing) {
  test::TempFolder dir("extract_cli");
  const std::string out = dir.path("p.ply");
  const test::CliResult wrongExt = test::runIsopoint("extract synthetic:sphere,n=32 -o " + dir.path("p.xyz"));
  EXPECT_EQ(wrongExt.code, 2) << wrongExt.output;
  EXPECT_NE(wrongExt.output.find(".ply"), std::string::npos) << wrongExt.output;
  const test::CliResult points = test::runIsopoint("extract synthetic-points:sphere,n=32 -o " + out);
  EXPECT_EQ(points.code, 2) << points.output;
  const test::CliResult missing = test::runIsopoint("extract " + dir.path("none.nrrd") + " -o " + out);
  EXPECT_EQ(missing.code, 1) << missing.output;
  EXPECT_NE(missing.output.find("none.nrrd"), std::string::npos) << missing.output;
  const test::CliResult constant = test::runIsopoint("extract synthetic:sphere,n=16,radius=0.1 --iso 0.9 -o " + out);
  EXPECT_EQ(constant.code, 1) << constant.output;
  EXPECT_FALSE(std::filesystem::exists(out));
  const test::CliResult ok = test::runIsopoint("extract synthetic:sphere,n=32,radius=10 --point-spacing 1.5 -o " + out);
  EXPECT_EQ(ok.code, 0) << ok.output;
  EXPECT_TRUE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace isopoint
