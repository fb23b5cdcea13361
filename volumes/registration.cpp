#include "volumes/registration.h"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "volumes/input_file.h"
#include "volumes/load.h"

namespace isopoint {

namespace {

constexpr std::size_t kMaxConfBytes = std::size_t(1) << 20;

}  // namespace

std::map<std::string, RigidTransform> parseRegistration(const std::string& text, const std::string& name) {
  if (text.size() > kMaxConfBytes) throw VolumeError(name, "is larger than 1 MiB: not a registration file");
  std::map<std::string, RigidTransform> out;
  std::istringstream lines(text);
  std::string line;
  int number = 0;
  while (std::getline(lines, line)) {
    ++number;
    std::istringstream words(line);
    std::string keyword;
    if (!(words >> keyword) || keyword != "bmesh") continue;
    std::string file;
    double v[7];
    const std::string where = "line " + std::to_string(number);
    if (!(words >> file)) throw VolumeError(name, where + ": bmesh without a file name");
    for (double& x : v)
      if (!(words >> x)) throw VolumeError(name, where + ": bmesh " + file + " needs tx ty tz qx qy qz qw");
    std::string extra;
    if (words >> extra) throw VolumeError(name, where + ": unexpected '" + extra + "' after the quaternion");
    for (double x : v)
      if (!std::isfinite(x)) throw VolumeError(name, where + ": a number of bmesh " + file + " is not finite");
    const glm::dquat q(v[6], v[3], v[4], v[5]);
    const double len = glm::length(q);
    if (!(len > 1e-9)) throw VolumeError(name, where + ": the quaternion of " + file + " is zero");
    // The file's quaternion turns the common frame into the scan's: a scan point p lands at
    // conj(q) p + t (measured: the bunny's bun045 then lies on bun000 within 0.3 mm at the median,
    // against 29 mm with q itself).
    if (!out.emplace(file, RigidTransform{glm::dvec3(v[0], v[1], v[2]), glm::conjugate(q / len)}).second)
      throw VolumeError(name, where + ": " + file + " is named twice");
  }
  return out;
}

std::map<std::string, RigidTransform> loadRegistration(const std::string& path) {
  const std::uint64_t size = requireRegularFile(path);
  if (size > kMaxConfBytes) throw VolumeError(path, "is larger than 1 MiB: not a registration file");
  const std::vector<std::uint8_t> bytes = readFileBytes(path);
  return parseRegistration(std::string(bytes.begin(), bytes.end()), path);
}

void applyTransform(PointCloud& cloud, const RigidTransform& t) {
  const glm::dmat3 r = glm::mat3_cast(t.rotation);
  for (glm::vec3& p : cloud.positions) p = glm::vec3(r * glm::dvec3(p) + t.translation);
  for (glm::vec3& n : cloud.normals) n = glm::vec3(glm::normalize(r * glm::dvec3(n)));
}

}  // namespace isopoint
