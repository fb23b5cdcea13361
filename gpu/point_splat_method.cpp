#include "gpu/point_splat_method.h"

#include <stdexcept>

namespace isopoint::gpu {

PointSplatMethod::PointSplatMethod(const PointCloud& cloud, double radius)
    : program_({{GL_VERTEX_SHADER, {"camera.glsl", "points.vert"}}, {GL_FRAGMENT_SHADER, {"camera.glsl", "points.frag"}}},
               {}, {"uRadius", "uOriented", "uDepthOffset", "uPass"}),
      vao_(VertexArray::create()),
      positions_(Buffer::create()),
      normals_(Buffer::create()),
      count_(GLsizei(cloud.size())),
      oriented_(cloud.hasNormals()),
      radius_(float(radius)) {
  if (cloud.size() > std::size_t(std::numeric_limits<GLsizei>::max()))
    throw std::invalid_argument("too many points for one draw (" + std::to_string(cloud.size()) + ")");
  if (!(radius > 0)) throw std::invalid_argument("the splat radius must be positive");
  glNamedBufferData(positions_.id(), GLsizeiptr(cloud.size() * sizeof(glm::vec3)), cloud.positions.data(), GL_STATIC_DRAW);
  glVertexArrayVertexBuffer(vao_.id(), 0, positions_.id(), 0, sizeof(glm::vec3));
  glEnableVertexArrayAttrib(vao_.id(), 0);
  glVertexArrayAttribFormat(vao_.id(), 0, 3, GL_FLOAT, GL_FALSE, 0);
  glVertexArrayAttribBinding(vao_.id(), 0, 0);
  glVertexArrayBindingDivisor(vao_.id(), 0, 1);
  if (oriented_) {
    glNamedBufferData(normals_.id(), GLsizeiptr(cloud.size() * sizeof(glm::vec3)), cloud.normals.data(), GL_STATIC_DRAW);
    glVertexArrayVertexBuffer(vao_.id(), 1, normals_.id(), 0, sizeof(glm::vec3));
    glEnableVertexArrayAttrib(vao_.id(), 1);
    glVertexArrayAttribFormat(vao_.id(), 1, 3, GL_FLOAT, GL_FALSE, 0);
    glVertexArrayAttribBinding(vao_.id(), 1, 1);
    glVertexArrayBindingDivisor(vao_.id(), 1, 1);
  }  // sprites never read aNormal
  program_.set("uRadius", radius_);
  program_.set("uOriented", oriented_ ? 1 : 0);
  checkGlError("point upload");
}

void PointSplatMethod::draw(const FrameTargets& targets) {
  glDisable(GL_CULL_FACE);
  glEnable(GL_DEPTH_TEST);
  program_.use();
  glBindVertexArray(vao_.id());
  if (!oriented_) {
    program_.set("uDepthOffset", 0.0f);
    program_.set("uPass", 2);
    program_.validate();
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
    glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, count_);
    checkGlError("point sprites");
    return;
  }
  // Visibility: depth only, pushed back by one radius, so splats of the front surface within it pass.
  program_.set("uDepthOffset", radius_);
  program_.set("uPass", 0);
  program_.validate();
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
  glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, count_);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  // Accumulation of the visible splats, additive in the float targets.
  targets.bindAccumulation();
  program_.set("uDepthOffset", 0.0f);
  program_.set("uPass", 1);
  glDepthFunc(GL_LEQUAL);
  glDepthMask(GL_FALSE);
  glEnable(GL_BLEND);
  glBlendFunc(GL_ONE, GL_ONE);
  glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, count_);
  glDisable(GL_BLEND);
  glDepthMask(GL_TRUE);
  glDepthFunc(GL_LESS);
  targets.bindExtraction();
  checkGlError("point splats");
}

}  // namespace isopoint::gpu
