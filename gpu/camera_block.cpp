#include "gpu/camera_block.h"

namespace isopoint::gpu {

CameraBlock cameraBlock(const Camera& c) {
  CameraBlock b{};
  b.viewProj = glm::mat4(c.projection() * c.view());
  b.eye = glm::vec3(c.eye());
  b.tanHalf = float(c.tanHalfFov());
  b.forward = glm::vec3(c.forward());
  b.halfHeight = float(c.orthoHalfHeight());
  b.right = glm::vec3(c.right());
  b.ortho = c.ortho() ? 1 : 0;
  b.up = glm::vec3(c.up());
  b.aspect = float(double(c.width()) / double(c.height()));
  b.viewportSize = glm::vec2(float(c.width()), float(c.height()));
  b.nearPlane = float(c.nearPlane());
  b.farPlane = float(c.farPlane());
  return b;
}

CameraUniforms::CameraUniforms() : buffer_(Buffer::create()) {
  glNamedBufferData(buffer_.id(), sizeof(CameraBlock), nullptr, GL_DYNAMIC_DRAW);
}

void CameraUniforms::update(const Camera& camera) {
  const CameraBlock b = cameraBlock(camera);
  glNamedBufferSubData(buffer_.id(), 0, sizeof b, &b);
  bind();
}

void CameraUniforms::bind() const { glBindBufferBase(GL_UNIFORM_BUFFER, kCameraBlockBinding, buffer_.id()); }

}  // namespace isopoint::gpu
