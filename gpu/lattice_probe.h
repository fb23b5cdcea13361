// The GPU's PSS ray step at chosen points (share/shaders/kernel/lattice_probe.comp): the same
// kernel the slice passes run per fragment, for comparing with the CPU build ray by ray.
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "core/pss.h"
#include "gpu/objects.h"
#include "gpu/program.h"
#include "gpu/volume_textures.h"

namespace isopoint::gpu {

/// One ray step's outcome as the GPU computed it.
struct ProbedStep {
  PssStatus status;
  glm::vec3 hit, normal;
  int projections;
  IterationCounts worst;
};

class LatticeProbe {
 public:
  /// Uploads the volume and builds the program for this surface and these parameters.
  LatticeProbe(const PssVolume& volume, const PssParams& params, TexturePrecision precision);
  /// pssRayStep at each (point, unit direction).
  [[nodiscard]] std::vector<ProbedStep> run(const std::vector<glm::dvec3>& points, const std::vector<glm::dvec3>& directions);

 private:
  VolumeTexture texture_;
  Program program_;
  Buffer rays_, steps_;
};

}  // namespace isopoint::gpu
