// A desktop window with a current OpenGL 4.5 core context (GLFW), for `isopoint view`. The
// renderers do not know the difference: they take any gpu::Context. What the viewer does with
// the window's own framebuffer (showing a frame, reading the window back) is here too, so that
// the viewer makes no GL call of its own.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "gpu/context.h"
#include "gpu/frame_targets.h"

struct GLFWwindow;

namespace isopoint::gpu {

/// The window's pixels as drawn: RGBA8, top row first, opaque.
struct WindowPixels {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;
};

class WindowContext final : public Context {
 public:
  /// Opens a window of the given size; throws ContextError with a message for the user when no
  /// display is available (DISPLAY unset or unreachable) or GL 4.5 core is missing.
  WindowContext(int width, int height, const std::string& title, bool visible = true);
  ~WindowContext() override;
  [[nodiscard]] const char* kindName() const override { return "glfw"; }
  [[nodiscard]] GLFWwindow* window() const { return window_; }
  /// The framebuffer's size in pixels (larger than the window's on HiDPI displays), at least 1x1.
  [[nodiscard]] glm::ivec2 framebufferSize() const;
  /// Clears the window's back buffer to the background and stretches a frame's shaded colour
  /// over it: `smooth` filters linearly (a reduced-resolution frame), else nearest (pixel for
  /// pixel). Null: the background alone.
  void present(const FrameTargets* shown, bool smooth) const;
  /// Reads the back buffer back (call after drawing, before swapping).
  [[nodiscard]] WindowPixels readWindow() const;
  /// Discards the GL errors code outside gpu/ left behind: ImGui 1.86's OpenGL3 backend leaves a
  /// GL_INVALID_VALUE on Mesa's 4.5 core context (its state save/restore), and checkGlError
  /// should report only isopoint's own.
  void drainErrors() const;

 private:
  GLFWwindow* window_ = nullptr;
};

}  // namespace isopoint::gpu
