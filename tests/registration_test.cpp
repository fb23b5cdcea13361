// Stanford .conf registration (volumes/registration.h): the parser's refusals, the transform, and
// the bunny's scans landing on each other (when ../shared/data is there).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "core/kd_tree.h"
#include "volumes/load.h"
#include "volumes/points.h"
#include "volumes/registration.h"

using namespace isopoint;

TEST(Registration, ParsesBmeshLinesAndSkipsTheRest) {
  const auto t = parseRegistration("camera 1 2 3 0 0 0 1\n\nbmesh a.ply 1 2 3 0 0 0 1\nbmesh b.ply 0 0 0 0 0 0.7071068 0.7071068\n", "x.conf");
  ASSERT_EQ(t.size(), 2u);
  // a.ply: the identity rotation and its translation.
  PointCloud c;
  c.positions = {glm::vec3(1, 0, 0)};
  c.normals = {glm::vec3(1, 0, 0)};
  applyTransform(c, t.at("a.ply"));
  EXPECT_NEAR(glm::length(glm::dvec3(c.positions[0]) - glm::dvec3(2, 2, 3)), 0.0, 1e-6);
  // b.ply: a quarter turn about z, applied as the quaternion's conjugate: x -> -y.
  c.positions = {glm::vec3(1, 0, 0)};
  applyTransform(c, t.at("b.ply"));
  EXPECT_NEAR(glm::length(glm::dvec3(c.positions[0]) - glm::dvec3(0, -1, 0)), 0.0, 1e-6);
  EXPECT_NEAR(glm::length(glm::dvec3(c.normals[0]) - glm::dvec3(0, -1, 0)), 0.0, 1e-6);  // normals turn, never move
}

TEST(Registration, RefusesMalformedLinesNamingTheFileAndTheLine) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"bmesh\n", "without a file name"},
      {"bmesh a.ply 1 2 3 0 0 0\n", "needs tx ty tz qx qy qz qw"},
      {"bmesh a.ply 1 2 nan 0 0 0 1\n", "needs tx ty tz"},  // stream extraction refuses "nan"
      {"bmesh a.ply 1 2 3 0 0 0 0\n", "quaternion of a.ply is zero"},
      {"bmesh a.ply 1 2 3 0 0 0 1 9\n", "unexpected '9'"},
      {"bmesh a.ply 0 0 0 0 0 0 1\nbmesh a.ply 0 0 0 0 0 0 1\n", "line 2: a.ply is named twice"},
      {"bmesh a.ply 1e999 0 0 0 0 0 1\n", "a.ply"},
  };
  for (const auto& [text, reason] : bad) {
    try {
      (void)parseRegistration(text, "bad.conf");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const VolumeError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind("bad.conf: ", 0), 0u) << msg;
      EXPECT_NE(msg.find(reason), std::string::npos) << text << " -> " << msg;
    }
  }
  EXPECT_THROW((void)parseRegistration(std::string((1 << 20) + 1, ' '), "big.conf"), VolumeError);
  EXPECT_THROW((void)loadRegistration("/nonexistent/bun.conf"), VolumeError);
}

TEST(Registration, TheBunnysScansLandOnEachOther) {
  const std::string dir = std::string(ISOPOINT_TEST_DATA) + "/points/bunny/";
  if (!std::filesystem::exists(dir + "bun.conf") || !std::filesystem::exists(dir + "bun045.ply"))
    GTEST_SKIP() << "no bunny scans in " << dir;
  const auto conf = loadRegistration(dir + "bun.conf");
  PointCloud a = loadPoints(dir + "bun000.ply", {}), b = loadPoints(dir + "bun045.ply", {});
  applyTransform(a, conf.at("bun000.ply"));
  applyTransform(b, conf.at("bun045.ply"));
  const KdTree tree(a.positions);
  std::vector<double> d;
  std::vector<std::uint32_t> nn;
  for (std::size_t i = 0; i < b.size(); i += 10) {
    tree.nearest(glm::dvec3(b.positions[i]), 1, nn);
    d.push_back(glm::length(glm::dvec3(b.positions[i]) - glm::dvec3(a.positions[nn[0]])));
  }
  std::nth_element(d.begin(), d.begin() + std::ptrdiff_t(d.size() / 2), d.end());
  // The scans' spacing is about 0.5 mm (the bunny is 0.15 m tall): the median gap is below it.
  EXPECT_LT(d[d.size() / 2], 0.0005);
}
