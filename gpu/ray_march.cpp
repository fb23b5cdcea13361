#include "gpu/ray_march.h"

namespace isopoint::gpu {

Texture brickTexture(const BrickOccupancy& occupancy) {
  Texture t = Texture::create(GL_TEXTURE_3D);
  // Each brick's distance to one the iso-value crosses (0: crossed), fetched texel by texel.
  const glm::ivec3 d = occupancy.brickDims();
  glTextureStorage3D(t.id(), 1, GL_R8UI, d.x, d.y, d.z);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTextureSubImage3D(t.id(), 0, 0, 0, 0, d.x, d.y, d.z, GL_RED_INTEGER, GL_UNSIGNED_BYTE, occupancy.emptyDistances().data());
  glTextureParameteri(t.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTextureParameteri(t.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  checkGlError("brick texture");
  return t;
}

void bindMarchPass(const VolumeTexture& texture, const Texture& bricks) {
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glBindTextureUnit(0, texture.texture().id());
  glBindTextureUnit(1, bricks.id());
}

std::vector<std::string> rayMarchUniformNames() {
  std::vector<std::string> u = VolumeTexture::uniformNames();
  for (const char* n : {"uIso", "uStep", "uBisections", "uBrickSize", "uBrickDims"}) u.emplace_back(n);
  return u;
}

void setRayMarchUniforms(Program& program, const VolumeTexture& texture, const Grid& grid, double iso,
                         const BrickOccupancy& occupancy, const RaycastParams& params) {
  texture.setUniforms(program, grid);
  program.set("uIso", float(iso));
  program.set("uStep", float(params.step * grid.minSpacing()));
  program.set("uBisections", params.bisections);
  program.set("uBrickSize", occupancy.brickSize());
  program.set("uBrickDims", occupancy.brickDims());
}

}  // namespace isopoint::gpu
