#include "gpu/raycast_method.h"

#include <stdexcept>

namespace isopoint::gpu {

namespace {
std::vector<std::string> uniforms() {
  std::vector<std::string> u = VolumeTexture::uniformNames();
  for (const char* n : {"uIso", "uStep", "uBisections", "uBrickSize", "uBrickDims"})
    u.emplace_back(n);
  return u;
}
}  // namespace

RaycastMethod::RaycastMethod(const PssVolume& volume, const BrickOccupancy& occupancy,
                             const RaycastParams& params, TexturePrecision precision)
    : volume_(volume.grid, volume.gradient, volume.maxGradient, precision),
      bricks_(Texture::create(GL_TEXTURE_3D)),
      program_({{GL_VERTEX_SHADER, {"fullscreen.vert"}}, {GL_FRAGMENT_SHADER, {"camera.glsl", "raycast.frag"}}}, {},
               uniforms()),
      vao_(VertexArray::create()) {
  if (volume.surface.kind != SurfaceKind::Iso) throw std::invalid_argument("the ray caster renders iso-surfaces only");
  const Grid& g = volume.grid;
  glm::ivec3 bd = occupancy.brickDims();
  glTextureStorage3D(bricks_.id(), 1, GL_R8UI, bd.x, bd.y, bd.z);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTextureSubImage3D(bricks_.id(), 0, 0, 0, 0, bd.x, bd.y, bd.z, GL_RED_INTEGER, GL_UNSIGNED_BYTE, occupancy.flags().data());
  glTextureParameteri(bricks_.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTextureParameteri(bricks_.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  volume_.setUniforms(program_, g);
  program_.set("uIso", float(volume.surface.iso));
  program_.set("uStep", float(params.step * g.minSpacing()));
  program_.set("uBisections", params.bisections);
  program_.set("uBrickSize", occupancy.brickSize());
  program_.set("uBrickDims", bd);
  checkGlError("ray-cast set-up");
}

void RaycastMethod::draw(const FrameTargets&) {
  program_.validate();
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glBindTextureUnit(0, volume_.texture().id());
  glBindTextureUnit(1, bricks_.id());
  program_.use();
  glBindVertexArray(vao_.id());
  glDrawArrays(GL_TRIANGLES, 0, 3);
  checkGlError("ray-cast pass");
}

}  // namespace isopoint::gpu
