#include "gpu/context.h"

#include <vector>

#include "gpu/gl.h"
// glad's header must come first; then stop GL/gl.h from being pulled in by osmesa.h.
#ifndef __gl_h_
#define __gl_h_
#endif
#include <GL/osmesa.h>
#ifdef ISOPOINT_HAVE_EGL
#include <EGL/egl.h>
#include <EGL/eglext.h>
#endif

namespace isopoint::gpu {

namespace {
void* (*g_loader)(const char*) = nullptr;  // only during gladLoadGL below
GLADapiproc loadThunk(const char* name) { return reinterpret_cast<GLADapiproc>(g_loader(name)); }
}  // namespace

void Context::loadFunctions(void* (*getProcAddress)(const char*), const char* what) {
  g_loader = getProcAddress;
  int version = gladLoadGL(loadThunk);
  g_loader = nullptr;
  if (version == 0) throw ContextError(std::string(what) + ": could not load OpenGL functions");
  if (GLAD_VERSION_MAJOR(version) * 10 + GLAD_VERSION_MINOR(version) < 45)
    throw ContextError(std::string(what) + ": OpenGL 4.5 core is needed, got " + std::to_string(GLAD_VERSION_MAJOR(version)) +
                       "." + std::to_string(GLAD_VERSION_MINOR(version)));
  auto str = [](GLenum e) {
    const GLubyte* s = glGetString(e);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("unknown");
  };
  renderer_ = str(GL_RENDERER);
  version_ = str(GL_VERSION);
}

void Context::finish() const { glFinish(); }

namespace {

class OsmesaContext final : public Context {
 public:
  OsmesaContext() {
    // A compatibility profile, for its legacy GL points (gpu/point_rule.h), else core: the renderers
    // use the core API alone either way.
    for (int profile : {OSMESA_COMPAT_PROFILE, OSMESA_CORE_PROFILE}) {
      const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_PROFILE, profile,
                             OSMESA_CONTEXT_MAJOR_VERSION, 4, OSMESA_CONTEXT_MINOR_VERSION, 5, 0};
      ctx_ = OSMesaCreateContextAttribs(attribs, nullptr);
      if (ctx_) break;
    }
    if (!ctx_) throw ContextError("OSMesa: cannot create an OpenGL 4.5 context");
    // Rendering goes to framebuffer objects; the context only needs some buffer to be current.
    buffer_.resize(16 * 16 * 4);
    if (!OSMesaMakeCurrent(ctx_, buffer_.data(), GL_UNSIGNED_BYTE, 16, 16)) {
      OSMesaDestroyContext(ctx_);
      throw ContextError("OSMesa: cannot make the context current");
    }
    try {
      loadFunctions([](const char* n) { return reinterpret_cast<void*>(OSMesaGetProcAddress(n)); }, "OSMesa");
    } catch (...) {
      OSMesaDestroyContext(ctx_);
      throw;
    }
  }
  ~OsmesaContext() override { OSMesaDestroyContext(ctx_); }
  const char* kindName() const override { return "osmesa"; }

 private:
  OSMesaContext ctx_ = nullptr;
  std::vector<unsigned char> buffer_;
};

#ifdef ISOPOINT_HAVE_EGL
class EglContext final : public Context {
 public:
  EglContext() {
    auto getPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (getPlatformDisplay) display_ = getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (display_ == EGL_NO_DISPLAY || !eglInitialize(display_, nullptr, nullptr)) {
      // NVIDIA's EGL offers devices rather than Mesa's surfaceless platform.
      display_ = EGL_NO_DISPLAY;
      auto queryDevices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
      EGLDeviceEXT devices[8];
      EGLint count = 0;
      if (getPlatformDisplay && queryDevices && queryDevices(8, devices, &count) && count > 0)
        display_ = getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[0], nullptr);
      if (display_ == EGL_NO_DISPLAY || !eglInitialize(display_, nullptr, nullptr))
        throw ContextError("EGL: no surfaceless or device display could be initialised");
    }
    if (!eglBindAPI(EGL_OPENGL_API)) fail("EGL: the OpenGL API is not available");
    // Surfaceless displays offer no window configs; a pbuffer-capable one (or none at all, with
    // EGL_KHR_no_config_context) serves, since rendering goes to framebuffer objects.
    const EGLint configAttribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint n = 0;
    if (!eglChooseConfig(display_, configAttribs, &config, 1, &n) || n == 0) config = nullptr;  // EGL_NO_CONFIG_KHR
    const EGLint ctxAttribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5, EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                 EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    ctx_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, ctxAttribs);
    if (ctx_ == EGL_NO_CONTEXT) fail("EGL: cannot create an OpenGL 4.5 core context");
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx_)) fail("EGL: cannot make the context current");
    try {
      loadFunctions([](const char* n) { return reinterpret_cast<void*>(eglGetProcAddress(n)); }, "EGL");
    } catch (...) {
      release();
      throw;
    }
  }
  ~EglContext() override { release(); }
  const char* kindName() const override { return "egl"; }

 private:
  [[noreturn]] void fail(const char* what) {
    release();
    throw ContextError(what);
  }
  void release() {
    if (display_ == EGL_NO_DISPLAY) return;
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (ctx_ != EGL_NO_CONTEXT) eglDestroyContext(display_, ctx_);
    eglTerminate(display_);
    display_ = EGL_NO_DISPLAY;
  }
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext ctx_ = EGL_NO_CONTEXT;
};
#endif

}  // namespace

std::unique_ptr<Context> createHeadlessContext(ContextKind kind) {
  if (kind == ContextKind::OSMesa) return std::make_unique<OsmesaContext>();
#ifdef ISOPOINT_HAVE_EGL
  return std::make_unique<EglContext>();
#else
  throw ContextError("EGL: isopoint was built without EGL (install libegl-dev)");
#endif
}

}  // namespace isopoint::gpu
