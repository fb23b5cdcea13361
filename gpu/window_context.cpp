#include "gpu/window_context.h"

#include <algorithm>
#include <cstdlib>

#include "gpu/gl.h"
// glad's header comes first; GLFW must not include the system GL header after it.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

namespace isopoint::gpu {

namespace {
std::string g_lastGlfwError;
void recordGlfwError(int, const char* text) { g_lastGlfwError = text ? text : "unknown GLFW error"; }
}  // namespace

WindowContext::WindowContext(int width, int height, const std::string& title, bool visible) {
  glfwSetErrorCallback(recordGlfwError);
  if (!glfwInit()) {
    const char* display = std::getenv("DISPLAY");
    throw ContextError("no display available (" +
                       std::string(display && *display ? "DISPLAY=" + std::string(display) + " is unreachable"
                                                       : "DISPLAY is not set") +
                       ": " + g_lastGlfwError + "); use `isopoint render` for images without a display");
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
  // A compatibility profile, for its legacy GL points (gpu/point_rule.h), else core below.
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_COMPAT_PROFILE);
  glfwWindowHint(GLFW_SCALE_TO_MONITOR, GLFW_TRUE);  // HiDPI: the framebuffer may be larger than the window
  glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
  window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  if (!window_) {
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  }
  if (!window_) {
    std::string why = g_lastGlfwError;
    glfwTerminate();
    throw ContextError("cannot open an OpenGL 4.5 core window (" + why + "); use `isopoint render` instead");
  }
  glfwMakeContextCurrent(window_);
  glfwSwapInterval(0);  // the viewer paces itself; vsync would add latency to tiled refinement
  loadFunctions([](const char* name) { return reinterpret_cast<void*>(glfwGetProcAddress(name)); }, "GLFW");
}

WindowContext::~WindowContext() {
  if (window_) glfwDestroyWindow(window_);
  glfwTerminate();
}

glm::ivec2 WindowContext::framebufferSize() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  return {std::max(w, 1), std::max(h, 1)};
}

void WindowContext::present(const FrameTargets* shown, bool smooth) const {
  const glm::ivec2 size = framebufferSize();
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glViewport(0, 0, size.x, size.y);
  glClearColor(0.08f, 0.09f, 0.11f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  if (shown)
    glBlitNamedFramebuffer(shown->colourFramebuffer(), 0, 0, 0, shown->width(), shown->height(), 0, 0, size.x, size.y,
                           GL_COLOR_BUFFER_BIT, smooth ? GL_LINEAR : GL_NEAREST);
  checkGlError("showing the frame in the window");
}

WindowPixels WindowContext::readWindow() const {
  WindowPixels out;
  const glm::ivec2 size = framebufferSize();
  out.width = size.x;
  out.height = size.y;
  const std::size_t row = std::size_t(size.x) * 4;
  std::vector<std::uint8_t> bottomUp(row * std::size_t(size.y));
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, size.x, size.y, GL_RGBA, GL_UNSIGNED_BYTE, bottomUp.data());
  checkGlError("reading the window back");
  out.rgba.resize(bottomUp.size());
  for (int y = 0; y < size.y; ++y)
    std::copy_n(bottomUp.begin() + long(std::size_t(size.y - 1 - y) * row), row, out.rgba.begin() + long(std::size_t(y) * row));
  for (std::size_t i = 3; i < out.rgba.size(); i += 4) out.rgba[i] = 255;  // the window has no meaningful alpha
  return out;
}

void WindowContext::drainErrors() const {
  while (glGetError() != GL_NO_ERROR) {
  }
}

}  // namespace isopoint::gpu
