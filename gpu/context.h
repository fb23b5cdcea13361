// GL contexts: OSMesa (headless, the default), EGL surfaceless (headless, also on NVIDIA servers).
// The desktop viewer's GLFW window context lives with the viewer. No GL state is global: code that
// draws takes a Context by reference.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

namespace isopoint::gpu {

/// A context could not be made; what() says which and why.
class ContextError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Which headless context to create.
enum class ContextKind { OSMesa, Egl };

/// A current OpenGL 4.5 core context with its function pointers loaded.
class Context {
 public:
  virtual ~Context() = default;
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  /// GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
  [[nodiscard]] const std::string& renderer() const { return renderer_; }
  /// GL_VERSION string.
  [[nodiscard]] const std::string& version() const { return version_; }
  /// "osmesa" or "egl".
  [[nodiscard]] virtual const char* kindName() const = 0;
  /// Waits until the GPU has finished all the work given to this context (glFinish).
  void finish() const;

 protected:
  Context() = default;
  /// Loads GL through the context's own GetProcAddress and records the strings; throws ContextError.
  void loadFunctions(void* (*getProcAddress)(const char*), const char* what);

 private:
  std::string renderer_, version_;
};

/// Creates a headless 4.5 core context of the given kind and makes it current; throws ContextError.
[[nodiscard]] std::unique_ptr<Context> createHeadlessContext(ContextKind kind);

}  // namespace isopoint::gpu
