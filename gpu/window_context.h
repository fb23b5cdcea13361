// A desktop window with a current OpenGL 4.5 core context (GLFW), for `isopoint view`. The
// renderers do not know the difference: they take any gpu::Context.
#pragma once

#include <memory>
#include <string>

#include "gpu/context.h"

struct GLFWwindow;

namespace isopoint::gpu {

class WindowContext final : public Context {
 public:
  /// Opens a window of the given size; throws ContextError with a message for the user when no
  /// display is available (DISPLAY unset or unreachable) or GL 4.5 core is missing.
  WindowContext(int width, int height, const std::string& title, bool visible = true);
  ~WindowContext() override;
  [[nodiscard]] const char* kindName() const override { return "glfw"; }
  [[nodiscard]] GLFWwindow* window() const { return window_; }

 private:
  GLFWwindow* window_ = nullptr;
};

}  // namespace isopoint::gpu
