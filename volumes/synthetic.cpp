// `synthetic:NAME[,key=value...]`: analytic shapes sampled onto a grid, carrying their truth; and
// the spec syntax and shapes that `synthetic-points:` shares with it (synthetic_spec.h).
#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include <tbb/parallel_for.h>

#include "core/phantom.h"
#include "core/shapes.h"
#include "volumes/load.h"
#include "volumes/synthetic_spec.h"

namespace isopoint {

double SyntheticSpec::number(const std::string& key, double fallback) const {
  auto it = numbers.find(key);
  return it == numbers.end() ? fallback : it->second;
}

std::string SyntheticSpec::word(const std::string& key, const std::string& fallback) const {
  auto it = words.find(key);
  return it == words.end() ? fallback : it->second;
}

SyntheticSpec parseSyntheticSpec(const std::string& spec, const std::string& prefix, const std::set<std::string>& wordKeys) {
  SyntheticSpec out;
  out.text = spec;
  std::string rest = spec.substr(prefix.size());
  std::stringstream ss(rest);
  std::string item;
  bool first = true;
  while (std::getline(ss, item, ',')) {
    if (first) {
      out.shape = item;
      first = false;
      continue;
    }
    std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) throw VolumeError(spec, "expected key=value, got '" + item + "'");
    std::string key = item.substr(0, eq), val = item.substr(eq + 1);
    if (wordKeys.count(key)) {
      if (out.words.count(key)) throw VolumeError(spec, "key '" + key + "' given twice");
      out.words[key] = val;
      continue;
    }
    char* end = nullptr;
    double v = std::strtod(val.c_str(), &end);
    if (val.empty() || *end != '\0' || !std::isfinite(v)) throw VolumeError(spec, "value of '" + key + "' is not a number: '" + val + "'");
    if (out.numbers.count(key)) throw VolumeError(spec, "key '" + key + "' given twice");
    out.numbers[key] = v;
  }
  return out;
}

void checkSyntheticKeys(const SyntheticSpec& spec, const std::set<std::string>& allowed, const std::string& family) {
  for (const auto& [key, value] : spec.numbers)
    if (!allowed.count(key)) throw VolumeError(spec.text, "unknown key '" + key + "' for " + family);
  for (const auto& [key, value] : spec.words)
    if (!allowed.count(key)) throw VolumeError(spec.text, "unknown key '" + key + "' for " + family);
}

int syntheticN(const SyntheticSpec& spec, double fallback) {
  const double nValue = spec.number("n", fallback);
  if (!(nValue >= 4 && nValue <= 1024) || nValue != std::floor(nValue)) throw VolumeError(spec.text, "n must be a whole number in [4, 1024]");
  return int(nValue);
}

std::uint64_t syntheticSeed(const SyntheticSpec& spec) {
  const double seed = spec.number("seed", 1.0);
  if (!(seed >= 0 && seed < 1e18) || seed != std::floor(seed)) throw VolumeError(spec.text, "seed must be a whole number >= 0");
  return std::uint64_t(seed);
}

glm::dvec3 syntheticSpacing(const SyntheticSpec& spec) {
  glm::dvec3 spacing(spec.number("sx", 1.0), spec.number("sy", 1.0), spec.number("sz", 1.0));
  if (!(spacing.x > 0 && spacing.y > 0 && spacing.z > 0)) throw VolumeError(spec.text, "spacing must be positive");
  return spacing;
}

bool hasSyntheticSurface(const std::string& shape) { return shape == "sphere" || shape == "torus" || shape == "cube"; }

SyntheticSurface syntheticSurface(const SyntheticSpec& spec, int n, const glm::dvec3& spacing) {
  SyntheticSurface s;
  s.centre = 0.5 * (glm::dvec3(n - 1) * spacing);  // the grid's box centre (origin 0)
  const double unit = std::min(spacing.x, std::min(spacing.y, spacing.z));
  if (spec.shape == "sphere") {
    s.kind = SyntheticSurface::Kind::Sphere;
    s.radius = spec.number("radius", n / 3.0 * unit);
    if (!(s.radius > 0)) throw VolumeError(spec.text, "radius must be positive");
  } else if (spec.shape == "torus") {
    s.kind = SyntheticSurface::Kind::Torus;
    s.majorRadius = spec.number("R", n / 4.0 * unit);
    s.minorRadius = spec.number("r", n / 10.0 * unit);
    if (!(s.majorRadius > 0 && s.minorRadius > 0)) throw VolumeError(spec.text, "R and r must be positive");
  } else if (spec.shape == "cube") {
    s.kind = SyntheticSurface::Kind::Cube;
    s.halfSide = spec.number("a", n / 4.0 * unit);
    if (!(s.halfSide > 0)) throw VolumeError(spec.text, "a (the half side) must be positive");
  } else {
    throw VolumeError(spec.text, "'" + spec.shape + "' has no analytic surface (sphere, torus or cube)");
  }
  return s;
}

std::shared_ptr<const Shape> makeSyntheticShape(const SyntheticSurface& s, double blur) {
  switch (s.kind) {
    case SyntheticSurface::Kind::Sphere: return std::make_shared<Sphere>(s.centre, s.radius, blur);
    case SyntheticSurface::Kind::Torus: return std::make_shared<Torus>(s.centre, s.majorRadius, s.minorRadius, blur);
    case SyntheticSurface::Kind::Cube: return std::make_shared<Cube>(s.centre, s.halfSide, blur);
  }
  return nullptr;
}

namespace {

// synthetic:shell: mid radius (default n/3) and thickness (default 2), in the smallest spacing's
// units like the blur, and the level of its surface (default 0.5; a skull's bone rendered above
// the middle of its rise is 0.7).
std::shared_ptr<const Shape> makeShell(const SyntheticSpec& spec, int n, double blur) {
  const glm::dvec3 spacing = syntheticSpacing(spec);
  const double unit = std::min(spacing.x, std::min(spacing.y, spacing.z));
  const double radius = spec.number("radius", n / 3.0 * unit), thickness = spec.number("thickness", 2.0 * unit);
  if (!(radius > 0 && thickness > 0)) throw VolumeError(spec.text, "radius and thickness must be positive");
  if (!(thickness < 2 * radius)) throw VolumeError(spec.text, "thickness must be less than twice the radius");
  try {
    return std::make_shared<Shell>(0.5 * (glm::dvec3(n - 1) * spacing), radius, thickness, blur * unit, spec.number("level", 0.5));
  } catch (const std::invalid_argument& e) {
    throw VolumeError(spec.text, e.what());
  }
}

struct Spec {
  SyntheticSpec parsed;
  int n = 0;
};

Spec checkSpec(const std::string& specText) {
  Spec spec{parseSyntheticSpec(specText, "synthetic:"), 0};
  const SyntheticSpec& s = spec.parsed;
  if (s.shape.empty()) throw VolumeError(specText, "missing shape name (sphere, torus, cube, shell, ml or phantom)");
  static const std::map<std::string, std::set<std::string>> allowed = {
      {"sphere", {"n", "noise", "seed", "blur", "radius", "sx", "sy", "sz"}},
      {"torus", {"n", "noise", "seed", "blur", "R", "r", "sx", "sy", "sz"}},
      {"cube", {"n", "noise", "seed", "blur", "a", "sx", "sy", "sz"}},
      {"shell", {"n", "noise", "seed", "blur", "radius", "thickness", "level", "sx", "sy", "sz"}},
      {"ml", {"n", "noise", "seed"}},
      {"phantom", {"n", "noise", "seed", "blur"}}};
  auto shapeKeys = allowed.find(s.shape);
  if (shapeKeys == allowed.end())
    throw VolumeError(specText, "unknown synthetic shape '" + s.shape + "' (expected sphere, torus, cube, shell, ml or phantom)");
  checkSyntheticKeys(s, shapeKeys->second, "synthetic:" + s.shape);
  spec.n = syntheticN(s, s.shape == "ml" ? 41 : s.shape == "phantom" ? 128 : 64);
  (void)syntheticSeed(s);
  const double noise = s.number("noise", 0.0), blur = s.number("blur", s.shape == "phantom" ? 0.75 : 1.0);
  if (noise < 0) throw VolumeError(specText, "noise must not be negative");
  if (!(blur > 0)) throw VolumeError(specText, "blur must be positive");
  (void)syntheticSpacing(s);
  if (s.shape == "shell") (void)makeShell(s, spec.n, blur);
  return spec;
}

}  // namespace

glm::ivec3 syntheticDims(const std::string& spec) { return glm::ivec3(checkSpec(spec).n); }

OpenedVolume openSynthetic(const std::string& spec) {
  auto g = std::make_shared<Grid>(makeSynthetic(spec));
  OpenedVolume v;
  v.header.format = "synthetic";
  v.header.dims = g->dims;
  v.header.sampleType = "f32";
  v.header.encoding = "generated";
  v.header.spacing = g->spacing;
  v.header.origin = g->origin;
  v.header.suggestedIso = g->suggestedIso;
  v.header.orientationSource = "generated";
  v.header.readerBytes = g->voxelCount() * sizeof(float);
  v.slices = gridSource(g);
  v.prototype = g;
  return v;
}

Grid makeSynthetic(const std::string& specText) {
  const Spec checked = checkSpec(specText);
  const SyntheticSpec& spec = checked.parsed;
  const int n = checked.n;
  const double noise = spec.number("noise", 0.0), blur = spec.number("blur", spec.shape == "phantom" ? 0.75 : 1.0);
  const glm::dvec3 spacing = syntheticSpacing(spec);
  Grid g;
  g.dims = glm::ivec3(n);
  g.spacing = spacing;
  g.values.resize(g.voxelCount());
  const glm::dvec3 centre = 0.5 * (g.boxMax() - g.boxMin());
  const double halfExtent = std::min(centre.x, std::min(centre.y, centre.z));
  std::function<double(const glm::dvec3&)> sample;
  if (hasSyntheticSurface(spec.shape)) {
    g.truth = makeSyntheticShape(syntheticSurface(spec, n, spacing), blur * g.minSpacing());
  } else if (spec.shape == "shell") {
    g.truth = makeShell(spec, n, blur);
  } else if (spec.shape == "ml") {
    g.truth = std::make_shared<MarschnerLobb>(centre, halfExtent);
  }
  double noiseScale = 1.0;
  if (g.truth) {
    const Shape& shape = *g.truth;
    sample = [&shape](const glm::dvec3& p) { return shape.value(p); };
    g.nominalMin = 0.0;
    g.nominalMax = 1.0;
    g.suggestedIso = shape.isoValue();
  } else {  // phantom, in normalised [-1,1]^3 coordinates
    double blurNorm = blur / halfExtent * g.minSpacing();
    sample = [centre, halfExtent, blurNorm](const glm::dvec3& p) { return headPhantomHU((p - centre) / halfExtent, blurNorm); };
    // Contrast of the surface it is made for: soft tissue (0 HU) to bone (1000 HU); kappa and tau
    // are fractions of it (air at -1000 HU lies far outside either).
    g.nominalMin = 0.0;
    g.nominalMax = 1000.0;
    g.suggestedIso = kPhantomBoneIso;
    noiseScale = 2000.0;
  }
  tbb::parallel_for(0, n, [&](int k) {
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) g.values[g.index(i, j, k)] = float(sample(g.world(glm::dvec3(i, j, k))));
  });
  if (noise > 0) {
    std::mt19937_64 rng(syntheticSeed(spec));
    std::normal_distribution<double> gauss(0.0, noise * noiseScale);
    for (float& v : g.values) v = float(v + gauss(rng));
  }
  return g;
}

}  // namespace isopoint
