// `synthetic-points:SHAPE,...`: points sampled uniformly by area on the analytic surface that
// `synthetic:SHAPE,...` holds (the same frame and default sizes, from synthetic_spec.h), each moved
// along its normal by Gaussian noise; the shape is their truth.
#include <cmath>
#include <cstdio>
#include <random>

#include "volumes/load.h"
#include "volumes/point_formats.h"
#include "volumes/synthetic_spec.h"

namespace isopoint {

namespace {

const std::string kPrefix = "synthetic-points:";
constexpr double kMaxCount = 50'000'000;
constexpr double kTwoPi = 6.28318530717958647692;

/// A checked spec: what to sample and how.
struct PointSpec {
  SyntheticSpec spec;
  SyntheticSurface surface;
  double minSpacing = 1;
  std::uint64_t count = 0;
  double sigma = 0;
  std::uint64_t seed = 1;
  bool normals = true;
};

PointSpec checkPointSpec(const std::string& text) {
  if (text.rfind(kPrefix, 0) != 0) throw VolumeError(text, "not a synthetic-points: spec");
  PointSpec p;
  p.spec = parseSyntheticSpec(text, kPrefix, {"normals"});
  const std::string& shape = p.spec.shape;
  if (shape.empty()) throw VolumeError(text, "missing shape name (sphere, torus or cube)");
  if (shape == "ml" || shape == "phantom")
    throw VolumeError(text, "'" + shape + "' has no uniform surface sampler (synthetic-points takes sphere, torus or cube)");
  if (!hasSyntheticSurface(shape))
    throw VolumeError(text, "unknown synthetic-points shape '" + shape + "' (expected sphere, torus or cube)");
  std::set<std::string> allowed = {"n", "count", "sigma", "seed", "normals", "sx", "sy", "sz"};
  if (shape == "sphere") allowed.insert("radius");
  if (shape == "torus") allowed.insert({"R", "r"});
  if (shape == "cube") allowed.insert("a");
  checkSyntheticKeys(p.spec, allowed, "synthetic-points:" + shape);
  const int n = syntheticN(p.spec, 64);
  p.seed = syntheticSeed(p.spec);
  const glm::dvec3 spacing = syntheticSpacing(p.spec);
  p.minSpacing = std::min(spacing.x, std::min(spacing.y, spacing.z));
  const double count = p.spec.number("count", 10000);
  if (!(count >= 1 && count <= kMaxCount) || count != std::floor(count))
    throw VolumeError(text, "count must be a whole number in [1, 50000000]");
  p.count = std::uint64_t(count);
  p.sigma = p.spec.number("sigma", 0.0);
  if (!(p.sigma >= 0)) throw VolumeError(text, "sigma must not be negative");
  const std::string normals = p.spec.word("normals", "exact");
  if (normals != "exact" && normals != "none") throw VolumeError(text, "normals must be exact or none, not " + quoted(normals));
  p.normals = normals == "exact";
  p.surface = syntheticSurface(p.spec, n, spacing);
  // A spindle torus (r > R) passes through itself: its tube parameterisation leaves the surface.
  if (p.surface.kind == SyntheticSurface::Kind::Torus && p.surface.minorRadius > p.surface.majorRadius)
    throw VolumeError(text, "r must not exceed R: a torus with r > R has no surface sampler");
  return p;
}

std::string describe(const PointSpec& p) {
  const SyntheticSurface& s = p.surface;
  char text[256];
  switch (s.kind) {
    case SyntheticSurface::Kind::Sphere: std::snprintf(text, sizeof text, "sphere of radius %g mm", s.radius); break;
    case SyntheticSurface::Kind::Torus:
      std::snprintf(text, sizeof text, "torus of radii R %g mm and r %g mm about z", s.majorRadius, s.minorRadius);
      break;
    case SyntheticSurface::Kind::Cube: std::snprintf(text, sizeof text, "cube of half side %g mm", s.halfSide); break;
  }
  char rest[256];
  std::snprintf(rest, sizeof rest, " centred at (%g, %g, %g) mm, sigma %g mm, seed %llu", s.centre.x, s.centre.y,
                s.centre.z, p.sigma, static_cast<unsigned long long>(p.seed));
  return std::string(text) + rest;
}

/// A point uniform by area on the surface and its outward unit normal there.
struct SurfaceSample {
  glm::dvec3 position, normal;
};

class SurfaceSampler {
 public:
  SurfaceSampler(const SyntheticSurface& surface, std::uint64_t seed) : s_(surface), rng_(seed) {}
  SurfaceSample next() {
    switch (s_.kind) {
      case SyntheticSurface::Kind::Sphere: return sphere();
      case SyntheticSurface::Kind::Torus: return torus();
      case SyntheticSurface::Kind::Cube: return cube();
    }
    return {};
  }
  double gauss() { return gauss_(rng_); }

 private:
  // A normalised Gaussian vector is uniform on the unit sphere.
  SurfaceSample sphere() {
    glm::dvec3 u;
    double length = 0;
    do {
      u = {gauss(), gauss(), gauss()};
      length = glm::length(u);
    } while (length < 1e-12);
    u /= length;
    return {s_.centre + s_.radius * u, u};
  }
  // Area element (R + r cos t) dt dphi: tube angles t kept with probability (R + r cos t) / (R + r).
  SurfaceSample torus() {
    const double R = s_.majorRadius, r = s_.minorRadius;
    double t = 0;
    do {
      t = kTwoPi * uniform_(rng_);
    } while (uniform_(rng_) * (R + r) > R + r * std::cos(t));
    const double phi = kTwoPi * uniform_(rng_);
    const glm::dvec3 radial(std::cos(phi), std::sin(phi), 0.0);
    const glm::dvec3 normal = std::cos(t) * radial + glm::dvec3(0, 0, std::sin(t));
    return {s_.centre + R * radial + r * normal, normal};
  }
  // Six faces of equal area: one chosen with probability 1/6, then a uniform point on it.
  SurfaceSample cube() {
    const int face = std::min(5, int(6 * uniform_(rng_)));
    const int axis = face / 2;
    const double a = s_.halfSide;
    glm::dvec3 normal(0.0), position(0.0);
    normal[axis] = face % 2 ? -1.0 : 1.0;
    position[axis] = a * normal[axis];
    position[(axis + 1) % 3] = a * (2 * uniform_(rng_) - 1);
    position[(axis + 2) % 3] = a * (2 * uniform_(rng_) - 1);
    return {s_.centre + position, normal};
  }

  SyntheticSurface s_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
};

}  // namespace

PointFileInfo inspectSyntheticPoints(const std::string& spec) {
  const PointSpec p = checkPointSpec(spec);
  PointFileInfo info;
  info.format = "synthetic-points";
  info.count = p.count;
  info.properties = {"x", "y", "z"};
  if (p.normals) info.properties.insert(info.properties.end(), {"nx", "ny", "nz"});
  info.normals = p.normals;
  info.notes.push_back(describe(p));
  return info;
}

PointCloud makeSyntheticPoints(const std::string& spec) {
  const PointSpec p = checkPointSpec(spec);
  PointCloud cloud;
  cloud.positions.reserve(std::size_t(p.count));
  if (p.normals) cloud.normals.reserve(std::size_t(p.count));
  SurfaceSampler sampler(p.surface, p.seed);
  for (std::uint64_t i = 0; i < p.count; ++i) {
    const SurfaceSample s = sampler.next();
    // Drawn even when sigma is 0, so that one seed gives the same surface points at every sigma.
    const double offset = p.sigma * sampler.gauss();
    const glm::vec3 position(s.position + offset * s.normal);
    if (!(std::isfinite(position.x) && std::isfinite(position.y) && std::isfinite(position.z)))
      throw VolumeError(spec, "the points lie beyond the float range (a size or sigma is too large)");
    cloud.positions.push_back(position);
    if (p.normals) cloud.normals.push_back(glm::vec3(s.normal));
  }
  cloud.truth = makeSyntheticShape(p.surface, p.minSpacing);  // the CT profile of the volume spec's default blur
  return cloud;
}

}  // namespace isopoint
