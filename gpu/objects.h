// One move-only RAII class per GL object type (DESIGN.md style rule 3): the destructor deletes,
// copies are deleted, moves are noexcept, and an empty object needs no context.
#pragma once

#include <utility>
#include <vector>

#include "gpu/gl.h"

namespace isopoint::gpu {

/// Owns one GL name; Traits provides create() and destroy(GLuint).
template <class Traits>
class GlObject {
 public:
  GlObject() = default;
  /// Creates a new object (needs a current context).
  static GlObject create() { return GlObject(Traits::create()); }
  ~GlObject() { reset(); }
  GlObject(const GlObject&) = delete;
  GlObject& operator=(const GlObject&) = delete;
  GlObject(GlObject&& o) noexcept : id_(std::exchange(o.id_, 0)) {}
  GlObject& operator=(GlObject&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, 0);
    }
    return *this;
  }
  [[nodiscard]] GLuint id() const { return id_; }
  [[nodiscard]] explicit operator bool() const { return id_ != 0; }
  void reset() {
    if (id_) Traits::destroy(id_);
    id_ = 0;
  }

 private:
  explicit GlObject(GLuint id) : id_(id) {}
  GLuint id_ = 0;
};

struct BufferTraits {
  static GLuint create();
  static void destroy(GLuint id);
};
struct VertexArrayTraits {
  static GLuint create();
  static void destroy(GLuint id);
};
struct FramebufferTraits {
  static GLuint create();
  static void destroy(GLuint id);
};
struct ShaderProgramTraits {
  static GLuint create();
  static void destroy(GLuint id);
};

using Buffer = GlObject<BufferTraits>;
using VertexArray = GlObject<VertexArrayTraits>;
using Framebuffer = GlObject<FramebufferTraits>;
using ProgramObject = GlObject<ShaderProgramTraits>;

/// A texture knows its target, so it has its own class.
class Texture {
 public:
  Texture() = default;
  /// Creates a texture of the given target (GL_TEXTURE_2D, GL_TEXTURE_3D).
  static Texture create(GLenum target);
  ~Texture() { reset(); }
  Texture(const Texture&) = delete;
  Texture& operator=(const Texture&) = delete;
  Texture(Texture&& o) noexcept : id_(std::exchange(o.id_, 0)), target_(o.target_) {}
  Texture& operator=(Texture&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, 0);
      target_ = o.target_;
    }
    return *this;
  }
  [[nodiscard]] GLuint id() const { return id_; }
  [[nodiscard]] GLenum target() const { return target_; }
  void reset();

 private:
  GLuint id_ = 0;
  GLenum target_ = 0;
};

/// A 2D render target of one level with nearest filtering (what every pass reads by texelFetch).
[[nodiscard]] Texture renderTarget2D(GLenum internalFormat, int width, int height);

/// Fills an immutable storage buffer with `data`; an empty vector still gets a small zeroed store,
/// so a shader that indexes it reads zeros rather than an unbound buffer.
template <class T>
void storeBuffer(const Buffer& buffer, const std::vector<T>& data) {
  static const T none[4] = {};
  const void* p = data.empty() ? static_cast<const void*>(none) : static_cast<const void*>(data.data());
  const GLsizeiptr bytes = data.empty() ? GLsizeiptr(sizeof none) : GLsizeiptr(data.size() * sizeof(T));
  glNamedBufferStorage(buffer.id(), bytes, p, 0);
}

/// Throws std::runtime_error naming `where` if GL has recorded an error.
void checkGlError(const char* where);

}  // namespace isopoint::gpu
