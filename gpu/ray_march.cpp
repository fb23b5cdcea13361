#include "gpu/ray_march.h"

namespace isopoint::gpu {

Texture brickTexture(const BrickOccupancy& occupancy) {
  Texture t = Texture::create(GL_TEXTURE_3D);
  // The skip pyramid as mip levels (power-of-two sizes, so GL's level sizes are its own).
  const glm::ivec3 base = occupancy.levelDims(0);
  glTextureStorage3D(t.id(), occupancy.levelCount(), GL_R8UI, base.x, base.y, base.z);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  for (int L = 0; L < occupancy.levelCount(); ++L) {
    const glm::ivec3 d = occupancy.levelDims(L);
    glTextureSubImage3D(t.id(), L, 0, 0, 0, d.x, d.y, d.z, GL_RED_INTEGER, GL_UNSIGNED_BYTE, occupancy.level(L).data());
  }
  glTextureParameteri(t.id(), GL_TEXTURE_MAX_LEVEL, occupancy.levelCount() - 1);
  glTextureParameteri(t.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST_MIPMAP_NEAREST);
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
  for (const char* n : {"uIso", "uStep", "uBisections", "uBrickSize", "uBrickDims", "uBrickLevels"}) u.emplace_back(n);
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
  program.set("uBrickLevels", occupancy.levelCount());
}

}  // namespace isopoint::gpu
