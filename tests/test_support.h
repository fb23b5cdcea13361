// Helpers shared by the tests: grids from lambdas, the data folder, and a ready PSS volume.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/fields.h"
#include "core/grid.h"
#include "core/pss.h"
#include "gpu/context.h"

namespace isopoint::test {

/// The test binary's one headless GL context (OSMesa), made on first use.
inline gpu::Context& headlessContext() {
  static std::unique_ptr<gpu::Context> ctx = gpu::createHeadlessContext(gpu::ContextKind::OSMesa);
  return *ctx;
}

/// A grid whose value at world point p is f(p).
inline Grid gridFrom(glm::ivec3 dims, glm::dvec3 spacing, const std::function<double(const glm::dvec3&)>& f) {
  Grid g;
  g.dims = dims;
  g.spacing = spacing;
  g.values.resize(g.voxelCount());
  for (int k = 0; k < dims.z; ++k)
    for (int j = 0; j < dims.y; ++j)
      for (int i = 0; i < dims.x; ++i) g.values[g.index(i, j, k)] = float(f(g.world(glm::dvec3(i, j, k))));
  return g;
}

/// ../shared/data, or $ISOPOINT_DATA; empty when absent.
inline std::string dataDir() {
  const char* env = std::getenv("ISOPOINT_DATA");
  std::string dir = env && *env ? env : ISOPOINT_TEST_DATA;
  return std::filesystem::is_directory(dir) ? dir : std::string();
}

/// Owns what a PssVolume points at.
struct VolumeFixture {
  Grid grid;
  std::vector<glm::vec3> gradient;
  double maxGradient = 0;
  SurfaceSpec surface;
  VolumeFixture(Grid g, double iso, double tau = 0.35) : grid(std::move(g)) {
    gradient = sobelGradient(grid);
    maxGradient = maxGradientNorm(gradient);
    surface = {SurfaceKind::Iso, iso, tau * (grid.nominalRange() > 0 ? grid.nominalRange() : 1.0)};
  }
  [[nodiscard]] PssVolume volume() const { return {grid, gradient, maxGradient, surface}; }
};

}  // namespace isopoint::test
