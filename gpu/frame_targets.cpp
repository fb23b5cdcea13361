#include "gpu/frame_targets.h"

#include <stdexcept>

namespace isopoint::gpu {

namespace {
template <class T>
void flipRows(std::vector<T>& data, int width, int height, int perPixel) {
  std::size_t row = std::size_t(width) * perPixel;
  for (int y = 0; y < height / 2; ++y)
    std::swap_ranges(data.begin() + long(y * row), data.begin() + long((y + 1) * row), data.begin() + long((height - 1 - y) * row));
}
}  // namespace

FrameTargets::FrameTargets(int width, int height)
    : width_(width),
      height_(height),
      position_(renderTarget2D(GL_RGBA32F, width, height)),
      normal_(renderTarget2D(GL_RGBA32F, width, height)),
      depth_(renderTarget2D(GL_DEPTH_COMPONENT32F, width, height)),
      colour_(renderTarget2D(GL_RGBA8, width, height)),
      accumPosition_(renderTarget2D(GL_RGBA32F, width, height)),
      accumNormal_(renderTarget2D(GL_RGBA32F, width, height)),
      extract_(Framebuffer::create()),
      extractReflect_(Framebuffer::create()),
      shade_(Framebuffer::create()),
      accumulate_(Framebuffer::create()),
      depthOnly_(Framebuffer::create()) {
  glNamedFramebufferTexture(extract_.id(), GL_COLOR_ATTACHMENT0, position_.id(), 0);
  glNamedFramebufferTexture(extract_.id(), GL_COLOR_ATTACHMENT1, normal_.id(), 0);
  glNamedFramebufferTexture(extract_.id(), GL_DEPTH_ATTACHMENT, depth_.id(), 0);
  const GLenum bufs[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  glNamedFramebufferDrawBuffers(extract_.id(), 2, bufs);
  glNamedFramebufferTexture(extractReflect_.id(), GL_COLOR_ATTACHMENT0, position_.id(), 0);
  glNamedFramebufferTexture(extractReflect_.id(), GL_COLOR_ATTACHMENT1, normal_.id(), 0);
  glNamedFramebufferTexture(extractReflect_.id(), GL_COLOR_ATTACHMENT2, accumPosition_.id(), 0);
  glNamedFramebufferTexture(extractReflect_.id(), GL_COLOR_ATTACHMENT3, accumNormal_.id(), 0);
  glNamedFramebufferTexture(extractReflect_.id(), GL_DEPTH_ATTACHMENT, depth_.id(), 0);
  const GLenum four[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2, GL_COLOR_ATTACHMENT3};
  glNamedFramebufferDrawBuffers(extractReflect_.id(), 4, four);
  glNamedFramebufferTexture(shade_.id(), GL_COLOR_ATTACHMENT0, colour_.id(), 0);
  glNamedFramebufferDrawBuffer(shade_.id(), GL_COLOR_ATTACHMENT0);
  glNamedFramebufferTexture(accumulate_.id(), GL_COLOR_ATTACHMENT0, accumPosition_.id(), 0);
  glNamedFramebufferTexture(accumulate_.id(), GL_COLOR_ATTACHMENT1, accumNormal_.id(), 0);
  glNamedFramebufferTexture(accumulate_.id(), GL_DEPTH_ATTACHMENT, depth_.id(), 0);
  glNamedFramebufferDrawBuffers(accumulate_.id(), 2, bufs);
  glNamedFramebufferTexture(depthOnly_.id(), GL_DEPTH_ATTACHMENT, depth_.id(), 0);
  glNamedFramebufferDrawBuffer(depthOnly_.id(), GL_NONE);
  for (GLuint fb : {extract_.id(), extractReflect_.id(), shade_.id(), accumulate_.id(), depthOnly_.id()})
    if (glCheckNamedFramebufferStatus(fb, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error("render targets are incomplete (framebuffer status check failed)");
  checkGlError("render targets");
}

void FrameTargets::beginExtraction() const {
  bindExtraction();
  const float zero[4] = {0, 0, 0, 0};
  glClearNamedFramebufferfv(extract_.id(), GL_COLOR, 0, zero);
  glClearNamedFramebufferfv(extract_.id(), GL_COLOR, 1, zero);
  const float one = 1.0f;
  glClearNamedFramebufferfv(extract_.id(), GL_DEPTH, 0, &one);
}

void FrameTargets::bindExtraction() const {
  glBindFramebuffer(GL_FRAMEBUFFER, extract_.id());
  glViewport(0, 0, width_, height_);
}

void FrameTargets::bindExtractionWithReflection() const {
  glBindFramebuffer(GL_FRAMEBUFFER, extractReflect_.id());
  glViewport(0, 0, width_, height_);
}

void FrameTargets::beginShading() const {
  glBindFramebuffer(GL_FRAMEBUFFER, shade_.id());
  glViewport(0, 0, width_, height_);
}

void FrameTargets::clearAccumulation() const {
  const float zero[4] = {0, 0, 0, 0};
  glClearNamedFramebufferfv(accumulate_.id(), GL_COLOR, 0, zero);
  glClearNamedFramebufferfv(accumulate_.id(), GL_COLOR, 1, zero);
}

void FrameTargets::bindAccumulation() const {
  glBindFramebuffer(GL_FRAMEBUFFER, accumulate_.id());
  glViewport(0, 0, width_, height_);
}

void FrameTargets::bindDepthOnly() const {
  glBindFramebuffer(GL_FRAMEBUFFER, depthOnly_.id());
  glViewport(0, 0, width_, height_);
}

HitImage FrameTargets::readHits(bool withReflection) const {
  HitImage img;
  img.width = width_;
  img.height = height_;
  img.position.resize(std::size_t(width_) * height_);
  img.normal.resize(img.position.size());
  GLsizei bytes = GLsizei(img.position.size() * sizeof(glm::vec4));
  glGetTextureImage(position_.id(), 0, GL_RGBA, GL_FLOAT, bytes, img.position.data());
  glGetTextureImage(normal_.id(), 0, GL_RGBA, GL_FLOAT, bytes, img.normal.data());
  flipRows(img.position, width_, height_, 1);
  flipRows(img.normal, width_, height_, 1);
  if (withReflection) {
    img.reflectedPosition.resize(img.position.size());
    img.reflectedNormal.resize(img.position.size());
    glGetTextureImage(accumPosition_.id(), 0, GL_RGBA, GL_FLOAT, bytes, img.reflectedPosition.data());
    glGetTextureImage(accumNormal_.id(), 0, GL_RGBA, GL_FLOAT, bytes, img.reflectedNormal.data());
    flipRows(img.reflectedPosition, width_, height_, 1);
    flipRows(img.reflectedNormal, width_, height_, 1);
  }
  checkGlError("reading hit targets");
  return img;
}

std::vector<std::uint8_t> FrameTargets::readColour() const {
  std::vector<std::uint8_t> rgba(std::size_t(width_) * height_ * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glGetTextureImage(colour_.id(), 0, GL_RGBA, GL_UNSIGNED_BYTE, GLsizei(rgba.size()), rgba.data());
  flipRows(rgba, width_, height_, 4);
  checkGlError("reading colour target");
  return rgba;
}

void FrameTargets::writeColour(std::vector<std::uint8_t> rgba) const {
  if (rgba.size() != std::size_t(width_) * height_ * 4) throw std::invalid_argument("writeColour: the image is not the targets' size");
  flipRows(rgba, width_, height_, 4);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTextureSubImage2D(colour_.id(), 0, 0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  checkGlError("writing colour target");
}

}  // namespace isopoint::gpu
