#include "gpu/window_context.h"

#include <cstdlib>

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
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_SCALE_TO_MONITOR, GLFW_TRUE);  // HiDPI: the framebuffer may be larger than the window
  glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
  window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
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

}  // namespace isopoint::gpu
