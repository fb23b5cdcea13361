#include "gpu/lattice_probe.h"

#include <stdexcept>

#include "gpu/pss_program.h"

namespace isopoint::gpu {

namespace {
std::vector<std::string> files() {
  std::vector<std::string> f = pssKernelFiles();
  f.push_back("kernel/lattice_probe.comp");
  return f;
}
}  // namespace

LatticeProbe::LatticeProbe(const PssVolume& volume, const PssParams& params, TexturePrecision precision)
    : texture_(volume.grid, volume.gradient, volume.maxGradient, precision),
      program_({{GL_COMPUTE_SHADER, files()}}, pssDefines(params, pssConstants(params, volume.grid), volume.surface), pssUniformNames()),
      rays_(Buffer::create()),
      steps_(Buffer::create()) {
  setPssUniforms(program_, texture_, volume.grid, volume.surface, params, pssConstants(params, volume.grid));
}

std::vector<ProbedStep> LatticeProbe::run(const std::vector<glm::dvec3>& points, const std::vector<glm::dvec3>& directions) {
  if (points.size() != directions.size() || points.empty())
    throw std::invalid_argument("lattice probe: one direction per point, at least one point");
  std::vector<glm::vec4> rays;
  for (std::size_t i = 0; i < points.size(); ++i) {
    rays.emplace_back(glm::vec3(points[i]), 0.0f);
    rays.emplace_back(glm::vec3(directions[i]), 0.0f);
  }
  std::vector<glm::vec4> out(points.size() * 3, glm::vec4(0.0f));
  glNamedBufferData(rays_.id(), GLsizeiptr(rays.size() * sizeof(glm::vec4)), rays.data(), GL_STATIC_DRAW);
  glNamedBufferData(steps_.id(), GLsizeiptr(out.size() * sizeof(glm::vec4)), out.data(), GL_DYNAMIC_READ);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, rays_.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, steps_.id());
  glBindTextureUnit(0, texture_.texture().id());
  program_.validate();
  program_.use();
  glDispatchCompute(GLuint(points.size()), 1, 1);
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  glGetNamedBufferSubData(steps_.id(), 0, GLsizeiptr(out.size() * sizeof(glm::vec4)), out.data());
  checkGlError("lattice probe");
  std::vector<ProbedStep> steps;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const glm::vec4 a = out[3 * i], b = out[3 * i + 1], c = out[3 * i + 2];
    ProbedStep s;
    s.status = PssStatus(int(a.x));
    s.hit = glm::vec3(a.y, a.z, a.w);
    s.normal = glm::vec3(b);
    s.projections = int(b.w);
    s.worst.predictor = int(c.x);
    s.worst.corrector = int(c.y);
    s.worst.brentEvaluations = int(c.z);
    s.worst.events = int(c.w);
    steps.push_back(s);
  }
  return steps;
}

}  // namespace isopoint::gpu
