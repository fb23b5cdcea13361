#include "app/view_command.h"

#include "core/cell_fits.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <vector>

// glad's GL header (through gpu/) is the only GL header; GLFW is here for the window and input.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "app/image_output.h"
#include "app/json.h"
#include "app/view_camera.h"
#include "app/view_panel.h"
#include "app/view_refiner.h"
#include "app/view_script.h"
#include "gpu/window_context.h"
#include "volumes/scenes.h"

namespace isopoint {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// The window's events, collected by GLFW callbacks (ImGui's chain to them) until the next step.
struct InputQueue {
  double scroll = 0;
  std::vector<unsigned> chars;
  bool escape = false;
  std::vector<std::string> dropped;
  bool resized = false;
};

RefinementSettings refinementSettings(const ViewSettings& s) {
  return {s.interactiveScale, s.interactiveTargetMs, s.tileSize, s.settleMs};
}

// Composes the window, the scene, the camera, the refiner, the panel and the script; each step
// of the event loop: input, script, scene rebuild, one refinement step, the window drawn.
class Viewer final : private ScriptTarget {
 public:
  Viewer(const ViewSettings& settings, std::vector<ViewAction> script)
      : settings_(settings),
        current_(settings.render),
        context_(settings.render.width, settings.render.height, "isopoint"),
        camera_(settings.render.camera),
        refiner_(refinementSettings(settings)),
        script_(std::move(script), settings.script) {
    current_.backend = "gpu";
    current_.progress = false;
    installCallbacks();
    panel_ = std::make_unique<ViewPanel>(context_.window(), current_.input);  // after ours: ImGui chains to them
    openInput(current_.input);
    adoptWindowSize();
  }

  int run() {
    GLFWwindow* w = context_.window();
    while (!glfwWindowShouldClose(w) && !quit_) {
      if (refiner_.phase() == ProgressiveRefiner::Phase::Refined && script_.done()) glfwWaitEventsTimeout(0.1);
      else glfwPollEvents();
      handleInput();
      script_.step(*this);
      if (quit_) break;
      if (rebuild_) rebuildScene();
      refiner_.step(camera_.spec(), pointerHeld());
      apply(drawWindow());
    }
    if (!settings_.report.empty()) writeFileAtomically(settings_.report, reportJson());
    if (!script_.failure().empty()) {
      std::fprintf(stderr, "isopoint view: %s\n", script_.failure().c_str());
      return 1;
    }
    return 0;
  }

 private:
  static InputQueue& queue(GLFWwindow* w) { return *static_cast<InputQueue*>(glfwGetWindowUserPointer(w)); }

  void installCallbacks() {
    GLFWwindow* w = context_.window();
    glfwSetWindowUserPointer(w, &input_);
    glfwSetScrollCallback(w, [](GLFWwindow* win, double, double dy) { queue(win).scroll += dy; });
    glfwSetCharCallback(w, [](GLFWwindow* win, unsigned c) { queue(win).chars.push_back(c); });
    glfwSetKeyCallback(w, [](GLFWwindow* win, int key, int, int action, int) {
      if (key == GLFW_KEY_ESCAPE && action == GLFW_PRESS) queue(win).escape = true;
    });
    glfwSetDropCallback(w, [](GLFWwindow* win, int count, const char** paths) {
      for (int i = 0; i < count; ++i) queue(win).dropped.emplace_back(paths[i]);
    });
    glfwSetFramebufferSizeCallback(w, [](GLFWwindow* win, int, int) { queue(win).resized = true; });
  }

  [[nodiscard]] SceneKind sceneKind() const { return source_ ? source_->kind() : SceneKind::Volume; }

  // ---- scene -------------------------------------------------------------------------------

  // A load error leaves the previous scene on screen; without one (the command line's input) it ends the session.
  void openInput(const std::string& input) {
    try {
      LoadOptions load = current_.load;
      load.bytesPerVoxel = renderBytesPerVoxel(current_);
      Scene scene = loadScene(input, load, renderBytesPerPoint(current_));
      if (const MethodEntry* asked = findMethod(current_.method); asked && !asked->accepts(scene.kind())) {
        if (!source_) (void)resolveMethod(current_.method, scene.kind());  // the command line's: throws, naming the methods that do
        current_.method.clear();  // a dropped file of another kind opens with its own default
      }
      PanelScene summary = summariseScene(scene);
      if (scene.kind() == SceneKind::Volume && !current_.iso && !current_.gradientThreshold) current_.iso = summary.defaultIso;
      panel_->setScene(std::move(summary));
      source_ = std::move(scene);
      current_.input = input;
      message_.clear();
      rebuild_ = true;
      newInput_ = true;
    } catch (const std::exception& e) {
      if (!source_) throw;
      message_ = e.what();
    }
  }

  // The settings of one --surface (the command line's own surface when there are none).
  [[nodiscard]] RenderSettings layerSettings(std::size_t i) const {
    RenderSettings one = current_;
    if (current_.surfaces.empty()) return one;
    one.surfaces.clear();
    one.iso = current_.surfaces[i].iso;
    one.gradientThreshold.reset();
    one.shading.baseColour = current_.surfaces[i].colour;
    return one;
  }

  void rebuildScene() {
    rebuild_ = false;
    const auto t0 = Clock::now();
    try {
      RenderRun info;
      const RenderSettings first = layerSettings(0);
      std::shared_ptr<const PreparedScene> prepared = prepareScene(*source_, first, info);
      const MethodEntry& entry = resolveMethod(first.method, prepared->kind);
      auto refined = entry.makeGpu(*prepared, first, info);
      std::unique_ptr<gpu::SceneMethod> interactive;
      // The cell scheme draws a frame at about the ray caster's cost: it is its own interactive
      // method (a second table for the predictor would double the build).
      const bool cellScheme = entry.pssParameters && info.pss.scheme == PssScheme::Cells &&
                              prepared->volume && cellSchemeApplies(info.pss, prepared->volume->volume());
      const std::string& asked = settings_.interactiveMethod;
      const std::string fastName = !asked.empty() ? asked : cellScheme ? std::string() : entry.interactive;
      const MethodEntry* fastEntry = fastName.empty() ? nullptr : findMethod(fastName);
      if (!asked.empty() && !(fastEntry && fastEntry->accepts(prepared->kind)))
        throw UsageError("--interactive-method " + asked + " does not draw a " + sceneKindName(prepared->kind) + " scene");
      if (fastEntry && fastEntry->accepts(prepared->kind) && fastName != entry.name) {
        RenderSettings fast = first;
        fast.method = fastName;
        RenderRun fastInfo = info;
        interactive = resolveMethod(fast.method, prepared->kind).makeGpu(*prepared, fast, fastInfo);
        interactiveName_ = fastName;
      } else {
        interactiveName_ = entry.name;
      }
      // Colour by value or label: the CPU shades each refined layer's hits.
      const bool byValue = current_.shading.colourMap == ColourMap::Value || current_.shading.colourMap == ColourMap::Labels;
      const bool byCurvature = isSlimCurvatureMap(current_.shading.colourMap);
      if (byCurvature && entry.name != "slim") throw UsageError("--colour mean, gaussian and kmax show SLIM's blended curvature: use --method slim");
      auto source = std::make_shared<const ColourSource>(loadColourSource(current_));
      const auto colourPass = [&](std::shared_ptr<const PreparedScene> scene, const RenderSettings& one,
                                  std::shared_ptr<const SlimModel> model) -> ColourPass {
        if (byCurvature && model)
          return [scene, one, model](const HitImage& hits, const Camera& camera) {
            return shadeBySlimCurvature(hits, camera, *model, *scene, one);
          };
        if (!byValue) return {};
        return [scene, one, source](const HitImage& hits, const Camera& camera) { return shadeByValue(hits, camera, *scene, one, *source); };
      };
      // Further surfaces: each prepared and uploaded as the first, composited once refined.
      std::vector<SurfaceLayerScene> layers;
      for (std::size_t i = 1; i < current_.surfaces.size(); ++i) {
        if (prepared->kind != SceneKind::Volume) throw UsageError("surfaces apply to volume scenes");
        const RenderSettings one = layerSettings(i);
        RenderRun layerInfo;
        SurfaceLayerScene layer;
        layer.scene = prepareScene(*source_, one, layerInfo);
        layer.method = resolveMethod(one.method, layer.scene->kind).makeGpu(*layer.scene, one, layerInfo);
        layer.shading = shadingFor(one, *layer.scene);
        layer.opacity = current_.surfaces[i].opacity;
        layer.colour = colourPass(layer.scene, one, layerInfo.slimModel);
        layers.push_back(std::move(layer));
      }
      sceneMs_ = msSince(t0);
      if (newInput_) camera_.adopt(framedCamera(*prepared));
      newInput_ = false;
      refiner_.setShading(shadingFor(first, *prepared));
      refiner_.setScene(prepared, std::move(refined), std::move(interactive), camera_.spec());
      refiner_.setLayers(std::move(layers), current_.surfaces.empty() ? 1.0 : current_.surfaces[0].opacity);
      refiner_.setColourPass(colourPass(prepared, first, info.slimModel));
      if (!settings_.compareMethod.empty()) {
        const MethodEntry& other = resolveMethod(settings_.compareMethod, prepared->kind);  // throws naming those that do
        RenderSettings right = first;
        right.method = other.name;
        RenderRun rightInfo;
        auto method = other.makeGpu(*prepared, right, rightInfo);
        refiner_.setCompare(std::move(method), shadingFor(right, *prepared), colourPass(prepared, right, rightInfo.slimModel));
      }
      prepared_ = std::move(prepared);
      info_ = std::move(info);
      if (!info_.notes.empty()) message_ = info_.notes.front();
    } catch (const std::exception& e) {
      if (!prepared_) throw;  // nothing to show: the command line asked for what cannot be drawn
      sceneMs_ = msSince(t0);
      message_ = e.what();  // the previous scene stays on screen
      refiner_.restart();
    }
  }

  // The command line's camera resolved for the scene (its named view, the fitted distance); on a
  // window wide enough the fit is for the part right of the panel, the model centred there.
  [[nodiscard]] CameraSpec framedCamera(const PreparedScene& p) const {
    const int w = std::max(refiner_.width(), 1), h = std::max(refiner_.height(), 1);
    const CameraSpec& given = settings_.render.camera;
    const int panel = w > 2 * kPanelRightPx ? kPanelRightPx : 0;
    CameraSpec r = p.resolvedSpec(given, w - panel, h);
    if (given.fitDistance && panel > 0) {
      // Off the image's axis the sphere's outline stretches a little: 5 % more distance holds it.
      r.distance *= 1.05;
      const double tanHalf = std::tan(0.5 * r.fovDeg * M_PI / 180.0);
      r.panX = given.panX - 0.5 * panel * 2.0 * r.distance * tanHalf / h;
    }
    return r;
  }

  // Throws, naming the methods that render the scene, or when the method cannot draw the surface.
  void changeMethod(const std::string& name) {
    const MethodEntry& entry = resolveMethod(name, sceneKind());
    if (entry.isoOnly && current_.gradientThreshold)
      throw UsageError("method " + name + " renders iso-surfaces only (not gradient surfaces)");
    current_.method = name;
    rebuild_ = true;
  }

  void applyShadingChange() {
    if (!prepared_) return;
    if (current_.surfaces.size() > 1) {  // each layer keeps its own shading: prepare them again
      rebuild_ = true;
      return;
    }
    refiner_.setShading(shadingFor(layerSettings(0), *prepared_));
    refiner_.reshade(camera_.spec());
  }

  // ---- input -------------------------------------------------------------------------------

  [[nodiscard]] bool pointerHeld() const {
    GLFWwindow* w = context_.window();
    return glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS ||
           glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_MIDDLE) == GLFW_PRESS;
  }

  void handleInput() {
    GLFWwindow* w = context_.window();
    if (input_.resized) {
      input_.resized = false;
      adoptWindowSize();
    }
    for (const std::string& path : input_.dropped) {
      panel_->setInputField(path);
      openInput(path);
    }
    input_.dropped.clear();
    if (input_.escape) quit_ = true;
    input_.escape = false;
    if (!panel_->wantsKeyboard()) apply(panel_->keys(input_.chars));
    input_.chars.clear();
    PointerInput pointer;
    double x, y;
    glfwGetCursorPos(w, &x, &y);
    pointer.dx = x - lastX_;
    pointer.dy = y - lastY_;
    lastX_ = x;
    lastY_ = y;
    pointer.scroll = input_.scroll;
    input_.scroll = 0;
    if (panel_->wantsPointer()) return;
    pointer.left = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
    pointer.middle = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_MIDDLE) == GLFW_PRESS;
    pointer.shift = glfwGetKey(w, GLFW_KEY_LEFT_SHIFT) == GLFW_PRESS || glfwGetKey(w, GLFW_KEY_RIGHT_SHIFT) == GLFW_PRESS;
    int ww, wh;
    glfwGetWindowSize(w, &ww, &wh);
    pointer.windowHeight = wh;
    if (camera_.apply(pointer)) refiner_.restart();
  }

  // What the panel or a key asked for.
  void apply(const PanelRequests& r) {
    if (r.edited) current_ = *r.edited;
    if (r.rebuildScene) rebuild_ = true;
    if (r.reshade) applyShadingChange();
    if (r.countFragments) refiner_.setCounting(*r.countFragments);
    if (r.method) {
      try {
        changeMethod(*r.method);
      } catch (const std::exception& e) {
        message_ = e.what();
      }
    }
    if (r.resetView) {
      camera_.reset();
      refiner_.restart();
    }
    if (r.view) {
      camera_.lookFrom(*r.view);
      refiner_.restart();
    }
    if (r.screenshot) {
      try {
        screenshot(defaultScreenshotPath());
      } catch (const std::exception& e) {
        message_ = e.what();
      }
    }
    if (r.openInput) openInput(*r.openInput);
  }

  // ---- what a script drives (ScriptTarget) -------------------------------------------------

  [[nodiscard]] bool frameRefined() const override {
    return !rebuild_ && refiner_.phase() == ProgressiveRefiner::Phase::Refined;
  }

  // The refined frame, never the panel.
  void screenshot(const std::string& path) override {
    const gpu::FrameTargets* t = refiner_.refinedTargets();
    if (!t) throw std::runtime_error("screenshot: the frame is not refined yet");
    writeImage(path, t->readColour(), t->readHits(), refiner_.refinedCamera(camera_.spec()));
    message_ = "saved " + path;
  }

  void captureWindow(const std::string& path) override { capturePath_ = path; }
  [[nodiscard]] bool capturePending() const override { return !capturePath_.empty(); }

  void setCamera(const CameraSpec& view) override {
    camera_.setView(view);
    refiner_.restart();
  }

  void addSurface(const SurfaceLayer& layer) override {
    requireVolume("surface");
    if (current_.surfaces.empty() && current_.gradientThreshold)
      throw UsageError("surface: the scene shows a gradient surface; surfaces are iso-surfaces");
    current_.surfaces.push_back(layer);
    rebuild_ = true;
  }

  void clearSurfaces() override {
    if (current_.surfaces.empty()) return;
    current_.iso = current_.surfaces.front().iso;  // the first surface stays, alone
    current_.surfaces.clear();
    rebuild_ = true;
  }

  void setIso(double iso) override {
    requireVolume("iso");
    current_.surfaces.clear();
    current_.iso = iso;
    current_.gradientThreshold.reset();
    rebuild_ = true;
  }

  void setGradient(double threshold) override {
    requireVolume("gradient");
    if (const MethodEntry& entry = resolveMethod(current_.method, sceneKind()); entry.isoOnly)
      throw UsageError("gradient: method " + entry.name + " renders iso-surfaces only");
    current_.gradientThreshold = threshold;
    current_.surfaces.clear();
    rebuild_ = true;
  }

  void setMethod(const std::string& name) override { changeMethod(name); }

  void requestWindowSize(int width, int height) override { glfwSetWindowSize(context_.window(), width, height); }

  [[nodiscard]] glm::ivec2 windowSize() override {
    glfwPollEvents();
    int w = 0, h = 0;
    glfwGetWindowSize(context_.window(), &w, &h);
    return {w, h};
  }

  void adoptWindowSize() override {
    const glm::ivec2 size = context_.framebufferSize();
    refiner_.resize(size.x, size.y);
    if (prepared_) camera_.reframe(framedCamera(*prepared_));
  }

  void quit() override { quit_ = true; }

  void requireVolume(const char* action) const {
    if (sceneKind() != SceneKind::Volume)
      throw std::invalid_argument(std::string(action) + " applies to volume scenes; this is a " + sceneKindName(sceneKind()) +
                                  " scene");
  }

  // ---- output ------------------------------------------------------------------------------

  [[nodiscard]] std::string defaultScreenshotPath() const {
    namespace fs = std::filesystem;
    fs::path dir = settings_.screenshotDir;
    if (dir.empty()) {
      const fs::path in = current_.input;
      const bool spec = current_.input.rfind("synthetic:", 0) == 0 || current_.input.rfind("synthetic-points:", 0) == 0;
      dir = spec || !in.has_parent_path() ? fs::current_path() : in.parent_path();
    }
    char stamp[32];
    std::time_t now = std::time(nullptr);
    std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
    return (dir / ("isopoint-" + std::string(stamp) + ".png")).string();
  }

  [[nodiscard]] ViewStatus status() const {
    ViewStatus s;
    s.method = methodName(current_, sceneKind());
    s.cameraText = camera_.text();
    s.message = message_;
    s.sceneMs = sceneMs_;
    s.bricks = info_.bricks;
    s.occupiedBricks = info_.occupiedBricks;
    s.points = info_.points;
    s.budget = current_.budget;
    if (prepared_) {
      const Camera cam = prepared_->camera(camera_.spec(), std::max(refiner_.width(), 1), std::max(refiner_.height(), 1));
      s.patientSpace = prepared_->patient.has_value();
      for (int a = 0; a < 3; ++a) {
        glm::dvec3 d(0.0);
        d[a] = 1.0;
        if (prepared_->patient) d = glm::transpose(prepared_->patient->rotation) * d;
        s.marker.push_back({glm::dot(d, cam.right()), -glm::dot(d, cam.up()), -glm::dot(d, cam.forward()), a});
      }
      std::sort(s.marker.begin(), s.marker.end(), [](const MarkerAxis& x, const MarkerAxis& y) { return x.towardViewer < y.towardViewer; });
    }
    return s;
  }

  [[nodiscard]] std::string reportJson() const {
    const RefinementStats& st = refiner_.stats();
    JsonWriter j;
    j.beginObject();
    j.value("input", current_.input).value("method", methodName(current_, sceneKind())).value("renderer", context_.renderer());
    j.value("window_width", refiner_.width()).value("window_height", refiner_.height());
    // The interactive resolution the frame-time target settled on (of the last frame drawn).
    j.value("interactive_width", st.interactiveWidth).value("interactive_height", st.interactiveHeight);
    j.value("interactive_frames", int(st.interactiveTimes.size()));
    j.value("interactive_ms_median", median(st.interactiveTimes));
    j.value("interactive_ms_last", st.interactiveTimes.empty() ? 0.0 : st.interactiveTimes.back());
    j.value("refined_frames", int(st.refinedTimes.size()));
    j.value("refined_ms_median", median(st.refinedTimes));
    j.value("tiles", int(refiner_.tileCount()));
    j.value("scene_ms", sceneMs_).value("compile_ms", st.compileMs);
    j.value("interactive_method", interactiveName_);
    j.value("camera", camera_.text());
    j.endObject();
    return j.str();
  }

  // ---- drawing -----------------------------------------------------------------------------

  // The frame, then the panel over it; returns what the panel's controls asked for.
  [[nodiscard]] PanelRequests drawWindow() {
    context_.present(refiner_.shownTargets(), refiner_.showingInteractive());
    PanelRequests requests = panel_->draw(current_, status(), refiner_);
    context_.drainErrors();
    if (!capturePath_.empty()) writeCapture();
    glfwSwapBuffers(context_.window());
    return requests;
  }

  // The back buffer as drawn (image, panel and HUD).
  void writeCapture() {
    gpu::WindowPixels pixels = context_.readWindow();
    HitImage none;
    none.width = pixels.width;
    none.height = pixels.height;
    none.position.assign(std::size_t(pixels.width) * pixels.height, glm::vec4(0.0f));
    none.normal = none.position;
    try {
      writeImage(capturePath_, pixels.rgba, none, refiner_.refinedCamera(camera_.spec()));
      message_ = "captured " + capturePath_;
    } catch (const std::exception& e) {
      message_ = e.what();
    }
    capturePath_.clear();
  }

  ViewSettings settings_;
  RenderSettings current_;
  gpu::WindowContext context_;
  InputQueue input_;
  CameraController camera_;
  std::optional<Scene> source_;
  std::shared_ptr<const PreparedScene> prepared_;
  RenderRun info_;
  ProgressiveRefiner refiner_;
  std::unique_ptr<ViewPanel> panel_;
  ScriptRunner script_;
  bool rebuild_ = false, quit_ = false, newInput_ = false;
  double sceneMs_ = 0;
  std::string message_, capturePath_, interactiveName_;
  double lastX_ = 0, lastY_ = 0;
};

}  // namespace

int runView(const ViewSettings& settings) {
  // A bad script fails before any window opens.
  std::vector<ViewAction> script = settings.script.empty() ? std::vector<ViewAction>{} : loadViewScript(settings.script);
  std::unique_ptr<Viewer> viewer;
  try {
    viewer = std::make_unique<Viewer>(settings, std::move(script));
  } catch (const gpu::ContextError& e) {
    std::fprintf(stderr, "isopoint view: %s\n", e.what());
    return 1;
  }
  return viewer->run();
}

}  // namespace isopoint
