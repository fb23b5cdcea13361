#include "gpu/objects.h"

#include <stdexcept>
#include <string>

namespace isopoint::gpu {

GLuint BufferTraits::create() { GLuint id = 0; glCreateBuffers(1, &id); return id; }
void BufferTraits::destroy(GLuint id) { glDeleteBuffers(1, &id); }
GLuint VertexArrayTraits::create() { GLuint id = 0; glCreateVertexArrays(1, &id); return id; }
void VertexArrayTraits::destroy(GLuint id) { glDeleteVertexArrays(1, &id); }
GLuint FramebufferTraits::create() { GLuint id = 0; glCreateFramebuffers(1, &id); return id; }
void FramebufferTraits::destroy(GLuint id) { glDeleteFramebuffers(1, &id); }
GLuint ShaderProgramTraits::create() { return glCreateProgram(); }
void ShaderProgramTraits::destroy(GLuint id) { glDeleteProgram(id); }

Texture Texture::create(GLenum target) {
  Texture t;
  glCreateTextures(target, 1, &t.id_);
  t.target_ = target;
  return t;
}

Texture renderTarget2D(GLenum internalFormat, int width, int height) {
  Texture t = Texture::create(GL_TEXTURE_2D);
  glTextureStorage2D(t.id(), 1, internalFormat, width, height);
  glTextureParameteri(t.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTextureParameteri(t.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  return t;
}

void Texture::reset() {
  if (id_) glDeleteTextures(1, &id_);
  id_ = 0;
}

void checkGlError(const char* where) {
  GLenum e = glGetError();
  if (e == GL_NO_ERROR) return;
  while (glGetError() != GL_NO_ERROR) {
  }
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%04x", e);
  throw std::runtime_error(std::string("OpenGL error ") + buf + " in " + where);
}

}  // namespace isopoint::gpu
