#include "gpu/depth_pyramid.h"

#include <string>

namespace isopoint::gpu {

DepthPyramid::DepthPyramid()
    : program_({{GL_COMPUTE_SHADER, {"camera.glsl", "depth_pyramid.comp"}}},
               {{"PYRAMID_BLOCK", std::to_string(kBlock)}, {"PYRAMID_TILE", std::to_string(kTile)}, {"PYRAMID_LEVELS", std::to_string(kLevels)}},
               {"uEmpty"}) {}

void DepthPyramid::build(const Texture& position, int width, int height, float empty) {
  if (width != width_ || height != height_ || !texture_.id()) {
    width_ = width, height_ = height;
    texture_ = Texture::create(GL_TEXTURE_2D);
    glTextureStorage2D(texture_.id(), kLevels, GL_R32F, baseWidth(), baseHeight());
    glTextureParameteri(texture_.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST_MIPMAP_NEAREST);
    glTextureParameteri(texture_.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  }
  program_.use();
  program_.set("uEmpty", empty);
  program_.validate();
  glBindTextureUnit(3, position.id());
  for (int level = 0; level < kLevels; ++level)
    glBindImageTexture(GLuint(level), texture_.id(), level, GL_FALSE, 0, GL_WRITE_ONLY, GL_R32F);
  glDispatchCompute(GLuint(tiles(width)), GLuint(tiles(height)), 1);
  glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);
  checkGlError("depth pyramid");
}

}  // namespace isopoint::gpu
