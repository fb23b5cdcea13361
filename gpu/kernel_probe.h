// Runs the shared kernels (share/shaders/kernel/) on the GPU over a table of inputs, one compute
// invocation per row, so that their float build can be compared with the double C++ build.
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "gpu/objects.h"
#include "gpu/program.h"

namespace isopoint::gpu {

/// Which kernel a probe runs (share/shaders/kernel/probe.comp PROBE_*).
enum class ProbeKernel { Eigenvector = 0, Solve4 = 1, Brent = 2, RayPolynomial = 3, PlaneFit = 4, QuadricFit = 5, Crossing = 6 };

class KernelProbe {
 public:
  static constexpr int kInputsPerRow = 8;
  static constexpr int kOutputsPerRow = 4;
  KernelProbe();
  /// Runs `kernel` once per row of `inputs` (kInputsPerRow vec4s each); the fits read their
  /// points (xyz, weight) from `points`. Returns kOutputsPerRow vec4s per row.
  [[nodiscard]] std::vector<glm::vec4> run(ProbeKernel kernel, const std::vector<glm::vec4>& inputs,
                                           const std::vector<glm::vec4>& points = {});

 private:
  Program program_;
  Buffer inputs_, points_, outputs_;
};

}  // namespace isopoint::gpu
