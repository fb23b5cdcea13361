#include "gpu/kernel_probe.h"

#include <stdexcept>

namespace isopoint::gpu {

KernelProbe::KernelProbe()
    : program_({{GL_COMPUTE_SHADER,
                 {"kernel/dialect.glsl", "kernel/constants.glsl", "kernel/solvers.glsl", "kernel/fits.glsl", "kernel/crossings.glsl", "kernel/probe.comp"}}},
               {}, {"uKernel"}),
      inputs_(Buffer::create()),
      points_(Buffer::create()),
      outputs_(Buffer::create()) {}

std::vector<glm::vec4> KernelProbe::run(ProbeKernel kernel, const std::vector<glm::vec4>& inputs,
                                        const std::vector<glm::vec4>& points) {
  if (inputs.empty() || inputs.size() % kInputsPerRow != 0)
    throw std::invalid_argument("kernel probe: inputs must be whole rows of " + std::to_string(kInputsPerRow) + " vec4s");
  const std::size_t rows = inputs.size() / kInputsPerRow;
  const std::vector<glm::vec4> noPoints(1, glm::vec4(0.0f));
  const std::vector<glm::vec4>& pts = points.empty() ? noPoints : points;
  glNamedBufferData(inputs_.id(), GLsizeiptr(inputs.size() * sizeof(glm::vec4)), inputs.data(), GL_STATIC_DRAW);
  glNamedBufferData(points_.id(), GLsizeiptr(pts.size() * sizeof(glm::vec4)), pts.data(), GL_STATIC_DRAW);
  std::vector<glm::vec4> out(rows * kOutputsPerRow, glm::vec4(0.0f));
  glNamedBufferData(outputs_.id(), GLsizeiptr(out.size() * sizeof(glm::vec4)), out.data(), GL_DYNAMIC_READ);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, inputs_.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, points_.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, outputs_.id());
  program_.set("uKernel", int(kernel));
  program_.validate();
  program_.use();
  glDispatchCompute(GLuint(rows), 1, 1);
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  glGetNamedBufferSubData(outputs_.id(), 0, GLsizeiptr(out.size() * sizeof(glm::vec4)), out.data());
  checkGlError("kernel probe");
  return out;
}

}  // namespace isopoint::gpu
