#include "gpu/raycast_method.h"

#include <stdexcept>

#include "gpu/ray_march.h"

namespace isopoint::gpu {

RaycastMethod::RaycastMethod(const PssVolume& volume, const BrickOccupancy& occupancy,
                             const RaycastParams& params, TexturePrecision precision)
    : volume_(volume.grid, volume.gradient, volume.maxGradient, precision, volume.uploadGivesBackValues,
              TextureLayout::ValueOnly),
      bricks_(brickTexture(occupancy)),
      program_({{GL_VERTEX_SHADER, {"fullscreen.vert"}},
                {GL_FRAGMENT_SHADER, {"camera.glsl", "volume_texture.glsl", "raycast_march.glsl", "raycast.frag"}}},
               VolumeTexture::shaderDefines(TextureLayout::ValueOnly), rayMarchUniformNames()),
      vao_(VertexArray::create()) {
  if (volume.surface.kind != SurfaceKind::Iso) throw std::invalid_argument("the ray caster renders iso-surfaces only");
  setRayMarchUniforms(program_, volume_, volume.grid, volume.surface.iso, occupancy, params);
  checkGlError("ray-cast set-up");
}

void RaycastMethod::draw(const FrameTargets&) {
  program_.validate();
  bindMarchPass(volume_, bricks_);
  program_.use();
  glBindVertexArray(vao_.id());
  glDrawArrays(GL_TRIANGLES, 0, 3);
  checkGlError("ray-cast pass");
}

}  // namespace isopoint::gpu
