#include "gpu/pss_program.h"

#include <algorithm>

namespace isopoint::gpu {

std::vector<std::string> pssKernelFiles() {
  return {"kernel/dialect.glsl",         "kernel/constants.glsl",       "kernel/solvers.glsl",    "kernel/fits.glsl",
          "kernel/crossings.glsl",       "volume_texture.glsl",         "kernel/lattice_texture.glsl", "kernel/pss_lattice.glsl"};
}

std::vector<std::pair<std::string, std::string>> pssDefines(const PssParams& p, const PssConstants& c, const SurfaceSpec& s) {
  return {{"NB_RADIUS", std::to_string(c.neighbourRadius)},
          {"SURFACE_GRADIENT", s.kind == SurfaceKind::Gradient ? "1" : "0"},
          {"METHOD_CORRECTOR", p.method == PssMethod::PredictorCorrector ? "1" : "0"},
          {"CROSSING_LANCZOS", c.crossingOrder >= 4 ? "1" : "0"}};
}

std::vector<std::string> pssUniformNames() {
  std::vector<std::string> u = VolumeTexture::uniformNames();
  for (const char* n : {"uIso", "uThreshold", "uKappa", "uH", "uB", "uEpsilon", "uGuard", "uA1", "uBoxHalf",
                        "uPredictorIterations", "uCorrectorIterations", "uCorrectorInnerIterations", "uReintersections",
                        "uWindowAxes", "uProjectVoxels", "uFitCrossings", "uCrossingErrorScale", "uCrossingOrder", "uMaxShift", "uPolish", "uBand"})
    u.emplace_back(n);
  return u;
}

void setPssUniforms(Program& program, const VolumeTexture& texture, const Grid& grid, const SurfaceSpec& surface,
                    const PssParams& params, const PssConstants& c) {
  texture.setUniforms(program, grid);
  program.set("uIso", float(surface.iso));
  program.set("uThreshold", float(surface.threshold));
  program.set("uKappa", float(c.kappa));
  program.set("uH", float(c.h));
  program.set("uB", float(c.b));
  program.set("uEpsilon", float(c.epsilon));
  program.set("uGuard", float(c.guard));
  program.set("uA1", float(c.a1));
  program.set("uBoxHalf", c.boxHalf);
  program.set("uPredictorIterations", c.predictorIterations);
  program.set("uCorrectorIterations", std::max(params.correctorIterations, 0));
  program.set("uCorrectorInnerIterations", c.correctorInnerIterations);
  program.set("uReintersections", std::max(params.reintersections, 0));
  program.set("uWindowAxes", glm::vec3(c.windowAxes));
  program.set("uProjectVoxels", c.projectVoxels ? 1 : 0);
  program.set("uFitCrossings", c.fitCrossings ? 1 : 0);
  program.set("uCrossingErrorScale", float(c.crossingErrorScale));
  program.set("uCrossingOrder", c.crossingOrder);
  program.set("uMaxShift", float(c.maxShift));
  program.set("uPolish", params.polish ? 1 : 0);
  program.set("uBand", float(c.band));
}

}  // namespace isopoint::gpu
