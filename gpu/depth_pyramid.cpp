#include "gpu/depth_pyramid.h"

#include <algorithm>
#include <string>

namespace isopoint::gpu {

DepthPyramid::DepthPyramid()
    : program_({{GL_COMPUTE_SHADER, {"camera.glsl", "depth_pyramid.comp"}}}, {{"PYRAMID_BLOCK", std::to_string(kBlock)}},
               {"uLevel", "uEmpty"}) {}

void DepthPyramid::build(const Texture& position, int width, int height, float empty) {
  if (width != width_ || height != height_) {
    const int baseWidth = std::max(1, width / kBlock), baseHeight = std::max(1, height / kBlock);
    levels_ = 1;
    while ((std::max(baseWidth, baseHeight) >> levels_) > 0) ++levels_;
    texture_ = Texture::create(GL_TEXTURE_2D);
    glTextureStorage2D(texture_.id(), levels_, GL_R32F, baseWidth, baseHeight);
    glTextureParameteri(texture_.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST_MIPMAP_NEAREST);
    glTextureParameteri(texture_.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    width_ = width, height_ = height;
  }
  program_.use();
  program_.set("uEmpty", empty);
  glBindTextureUnit(3, position.id());
  for (int level = 0; level < levels_; ++level) {
    program_.set("uLevel", level);
    program_.validate();
    glBindImageTexture(0, texture_.id(), std::max(level - 1, 0), GL_FALSE, 0, GL_READ_ONLY, GL_R32F);
    glBindImageTexture(1, texture_.id(), level, GL_FALSE, 0, GL_WRITE_ONLY, GL_R32F);
    const int w = std::max(1, (width / kBlock) >> level), h = std::max(1, (height / kBlock) >> level);
    glDispatchCompute(GLuint((w + 7) / 8), GLuint((h + 7) / 8), 1);
    glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT | GL_TEXTURE_FETCH_BARRIER_BIT);
  }
  checkGlError("depth pyramid");
}

}  // namespace isopoint::gpu
