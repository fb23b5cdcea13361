// `synthetic:NAME[,key=value...]`: analytic shapes sampled onto a grid, carrying their truth.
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

namespace isopoint {

namespace {

struct Spec {
  std::string name;
  std::map<std::string, double> values;
  int n = 0;
};

Spec parseSpec(const std::string& spec) {
  const std::string prefix = "synthetic:";
  Spec out;
  std::string rest = spec.substr(prefix.size());
  std::stringstream ss(rest);
  std::string item;
  bool first = true;
  while (std::getline(ss, item, ',')) {
    if (first) {
      out.name = item;
      first = false;
      continue;
    }
    std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) throw VolumeError(spec, "expected key=value, got '" + item + "'");
    std::string key = item.substr(0, eq), val = item.substr(eq + 1);
    char* end = nullptr;
    double v = std::strtod(val.c_str(), &end);
    if (val.empty() || *end != '\0' || !std::isfinite(v)) throw VolumeError(spec, "value of '" + key + "' is not a number: '" + val + "'");
    if (out.values.count(key)) throw VolumeError(spec, "key '" + key + "' given twice");
    out.values[key] = v;
  }
  if (out.name.empty()) throw VolumeError(spec, "missing shape name (sphere, torus, ml or phantom)");
  return out;
}

Spec checkSpec(const std::string& specText) {
  Spec spec = parseSpec(specText);
  static const std::map<std::string, std::set<std::string>> allowed = {
      {"sphere", {"n", "noise", "seed", "blur", "radius", "sx", "sy", "sz"}},
      {"torus", {"n", "noise", "seed", "blur", "R", "r", "sx", "sy", "sz"}},
      {"cube", {"n", "noise", "seed", "blur", "a", "sx", "sy", "sz"}},
      {"ml", {"n", "noise", "seed"}},
      {"phantom", {"n", "noise", "seed", "blur"}}};
  auto shapeKeys = allowed.find(spec.name);
  if (shapeKeys == allowed.end())
    throw VolumeError(specText, "unknown synthetic shape '" + spec.name + "' (expected sphere, torus, cube, ml or phantom)");
  for (const auto& [key, value] : spec.values)
    if (!shapeKeys->second.count(key)) throw VolumeError(specText, "unknown key '" + key + "' for synthetic:" + spec.name);
  auto get = [&](const std::string& key, double fallback) {
    auto it = spec.values.find(key);
    return it == spec.values.end() ? fallback : it->second;
  };
  const double nValue = get("n", spec.name == "ml" ? 41 : spec.name == "phantom" ? 128 : 64);
  if (!(nValue >= 4 && nValue <= 1024) || nValue != std::floor(nValue)) throw VolumeError(specText, "n must be a whole number in [4, 1024]");
  const int n = int(nValue);
  const double seed = get("seed", 1.0);
  if (!(seed >= 0 && seed < 1e18) || seed != std::floor(seed)) throw VolumeError(specText, "seed must be a whole number >= 0");
  const double noise = get("noise", 0.0), blur = get("blur", spec.name == "phantom" ? 0.75 : 1.0);
  if (noise < 0) throw VolumeError(specText, "noise must not be negative");
  if (!(blur > 0)) throw VolumeError(specText, "blur must be positive");
  glm::dvec3 spacing(get("sx", 1.0), get("sy", 1.0), get("sz", 1.0));
  if (!(spacing.x > 0 && spacing.y > 0 && spacing.z > 0)) throw VolumeError(specText, "spacing must be positive");
  spec.n = n;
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
  Spec spec = checkSpec(specText);
  auto get = [&](const std::string& key, double fallback) {
    auto it = spec.values.find(key);
    return it == spec.values.end() ? fallback : it->second;
  };
  const int n = spec.n;
  const double noise = get("noise", 0.0), blur = get("blur", spec.name == "phantom" ? 0.75 : 1.0);
  glm::dvec3 spacing(get("sx", 1.0), get("sy", 1.0), get("sz", 1.0));
  Grid g;
  g.dims = glm::ivec3(n);
  g.spacing = spacing;
  g.values.resize(g.voxelCount());
  const glm::dvec3 centre = 0.5 * (g.boxMax() - g.boxMin());
  const double halfExtent = std::min(centre.x, std::min(centre.y, centre.z));
  std::function<double(const glm::dvec3&)> sample;
  if (spec.name == "sphere") {
    double radius = get("radius", n / 3.0 * std::min(spacing.x, std::min(spacing.y, spacing.z)));
    if (!(radius > 0)) throw VolumeError(specText, "radius must be positive");
    g.truth = std::make_shared<Sphere>(centre, radius, blur * g.minSpacing());
  } else if (spec.name == "torus") {
    double unit = g.minSpacing();
    double R = get("R", n / 4.0 * unit), r = get("r", n / 10.0 * unit);
    if (!(R > 0 && r > 0)) throw VolumeError(specText, "R and r must be positive");
    g.truth = std::make_shared<Torus>(centre, R, r, blur * unit);
  } else if (spec.name == "cube") {
    double a = get("a", n / 4.0 * g.minSpacing());
    if (!(a > 0)) throw VolumeError(specText, "a (the half side) must be positive");
    g.truth = std::make_shared<Cube>(centre, a, blur * g.minSpacing());
  } else if (spec.name == "ml") {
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
    std::mt19937_64 rng(std::uint64_t(get("seed", 1.0)));
    std::normal_distribution<double> gauss(0.0, noise * noiseScale);
    for (float& v : g.values) v = float(v + gauss(rng));
  }
  return g;
}

}  // namespace isopoint
