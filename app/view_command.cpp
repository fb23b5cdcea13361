#include "app/view_command.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <deque>
#include <filesystem>
#include <memory>

#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_stdlib.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#include "app/image_output.h"
#include "app/json.h"
#include "app/view_script.h"
#include "gpu/renderer.h"
#include "gpu/window_context.h"

namespace isopoint {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}


std::string cameraText(const CameraSpec& c) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "azimuth=%.1f,elevation=%.1f,distance=%.3f", c.azimuthDeg, c.elevationDeg, c.distance);
  std::string s = buf;
  if (c.panX != 0 || c.panY != 0) {
    std::snprintf(buf, sizeof buf, ",panx=%.3f,pany=%.3f", c.panX, c.panY);
    s += buf;
  }
  return s;
}

// The viewer's input events, collected by GLFW callbacks (chained with ImGui's).
struct InputQueue {
  double scroll = 0;
  std::deque<unsigned> chars;
  bool escape = false;
  std::vector<std::string> dropped;
  bool resized = false;
};

class Viewer {
 public:
  Viewer(const ViewSettings& settings, std::vector<ViewAction> script)
      : settings_(settings),
        current_(settings.render),
        context_(settings.render.width, settings.render.height, "isopoint") {
    scale_ = settings.interactiveScale;
    current_.backend = "gpu";
    current_.progress = false;
    initialCamera_ = current_.camera;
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
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini next to the user's files
    ImGui::StyleColorsDark();
    ImGui_ImplGlfw_InitForOpenGL(w, true);  // chains to the callbacks above
    ImGui_ImplOpenGL3_Init("#version 450 core");
    script_ = std::move(script);
    inputField_ = current_.input;
    openInput(current_.input);
    resizeTargets();
  }

  ~Viewer() {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
  }

  int run() {
    GLFWwindow* w = context_.window();
    while (!glfwWindowShouldClose(w) && !quit_) {
      if (phase_ == Phase::Refined && scriptDone()) glfwWaitEventsTimeout(0.1);
      else glfwPollEvents();
      handleInput();
      runScript();
      if (quit_) break;
      if (rebuild_) rebuildScene();
      step();
      drawWindow();
    }
    if (!settings_.report.empty()) writeFileAtomically(settings_.report, reportJson());
    return exitCode_;
  }

 private:
  enum class Phase { Interactive, Refining, Refined };

  static InputQueue& queue(GLFWwindow* w) { return *static_cast<InputQueue*>(glfwGetWindowUserPointer(w)); }

  // ---- scene -------------------------------------------------------------------------------

  void openInput(const std::string& input) {
    try {
      LoadOptions load = current_.load;
      load.bytesPerVoxel = renderBytesPerVoxel(current_);
      Grid grid = loadVolume(input, load);
      source_ = std::move(grid);
      current_.input = input;
      auto [lo, hi] = finiteRange(source_.values);
      valueLo_ = lo;
      valueHi_ = hi;
      histogram_.assign(128, 0.0f);
      for (float v : source_.values)
        if (std::isfinite(v) && hi > lo) histogram_[std::min(127, int((v - lo) / (hi - lo) * 128))] += 1;
      for (float& h : histogram_) h = std::log1p(h);  // CT histograms span decades
      if (!current_.iso && !current_.gradientThreshold) current_.iso = defaultIso(source_);
      message_.clear();
      rebuild_ = true;
    } catch (const std::exception& e) {
      message_ = e.what();  // the previous volume stays on screen
      if (source_.values.empty()) throw;
    }
  }

  void rebuildScene() {
    rebuild_ = false;
    auto t0 = Clock::now();
    try {
      RenderRun info;
      auto prepared = prepareScene(Scene::volume(source_), current_, info);
      const MethodEntry& entry = resolveMethod(current_.method, prepared->kind);
      auto refined = entry.makeGpu(*prepared, current_, info);
      std::unique_ptr<gpu::SceneMethod> interactive;
      if (!entry.interactive.empty() && entry.interactive != entry.name) {
        RenderSettings fast = current_;
        fast.method = entry.interactive;
        RenderRun fastInfo = info;
        interactive = resolveMethod(fast.method, prepared->kind).makeGpu(*prepared, fast, fastInfo);
      }
      refinedMethod_ = std::move(refined);
      interactiveMethod_ = std::move(interactive);
      prepared_ = std::move(prepared);
      info_ = std::move(info);
      if (!info_.notes.empty()) message_ = info_.notes.front();
    } catch (const std::exception& e) {
      message_ = e.what();
    }
    sceneMs_ = msSince(t0);
    applyShading();
    warmUp();
    restart();
  }

  // Drivers compile a program at its first draw (llvmpipe: seconds for the PSS shader): a draw
  // scissored to one pixel per method, so that the frame times shown are frames, not compiles.
  void warmUp() {
    if (!prepared_ || !refinedMethod_ || !refinedRenderer_) return;
    auto t0 = Clock::now();
    for (auto [renderer, method] : {std::pair{interactiveRenderer_.get(), interactiveMethod_.get()},
                                    std::pair{refinedRenderer_.get(), refinedMethod_.get()}}) {
      if (!method) continue;
      (void)renderer->beginTiles(*method, cameraFor(renderer->targets().width(), renderer->targets().height()));
      (void)renderer->drawTile(*method, 0, 0, 1, 1);
    }
    compileMs_ = msSince(t0);
  }

  void resizeTargets() {
    int fw = 0, fh = 0;
    glfwGetFramebufferSize(context_.window(), &fw, &fh);
    fw = std::max(fw, 1);
    fh = std::max(fh, 1);
    if (refinedRenderer_ && fw == fbWidth_ && fh == fbHeight_) return;
    fbWidth_ = fw;
    fbHeight_ = fh;
    refinedRenderer_ = std::make_unique<gpu::Renderer>(fw, fh);
    makeInteractiveRenderer();
    restart();
  }

  void makeInteractiveRenderer() {
    int iw = std::max(1, int(std::lround(fbWidth_ * scale_)));
    int ih = std::max(1, int(std::lround(fbHeight_ * scale_)));
    interactiveRenderer_ = std::make_unique<gpu::Renderer>(iw, ih);
    applyShading();
  }

  // Dynamic resolution: steer the interactive scale towards the frame-time target (the area, and
  // so the time, goes with the square of the scale), never above --interactive-scale.
  void adaptInteractiveScale() {
    const double target = settings_.interactiveTargetMs, ms = std::max(lastInteractiveMs_, 1.0);
    if (ms < 1.5 * target && (ms > 0.5 * target || scale_ >= settings_.interactiveScale)) return;
    double next = std::clamp(scale_ * std::sqrt(target / ms), 0.05, settings_.interactiveScale);
    if (std::abs(next - scale_) < 0.1 * scale_) return;
    scale_ = next;
    makeInteractiveRenderer();
  }

  // Light and colour map: only the shading pass reruns, on whatever frames are there.
  void applyShading() {
    if (!prepared_ || !refinedRenderer_) return;
    ShadingOptions o = shadingFor(current_, *prepared_);
    refinedRenderer_->setShading(o);
    interactiveRenderer_->setShading(o);
  }

  void reshade() {
    applyShading();
    if (!prepared_) return;
    if (haveRefined_) refinedRenderer_->reshade(cameraFor(fbWidth_, fbHeight_));
    if (interactiveDrawn_) {
      const gpu::FrameTargets& t = interactiveRenderer_->targets();
      interactiveRenderer_->reshade(cameraFor(t.width(), t.height()));
    }
  }

  // Something changed: show an interactive frame now, refine once input settles.
  void restart() {
    phase_ = Phase::Interactive;
    lastChange_ = Clock::now();
    interactiveDrawn_ = false;
    haveRefined_ = false;
  }

  [[nodiscard]] Camera cameraFor(int w, int h) const {
    return prepared_->camera(current_.camera, w, h);
  }

  // One step of progressive refinement, bounded in time so events keep flowing.
  void step() {
    if (!prepared_ || !refinedMethod_) return;
    gpu::SceneMethod& fast = interactiveMethod_ ? *interactiveMethod_ : *refinedMethod_;
    if (phase_ == Phase::Interactive) {
      if (!interactiveDrawn_) {
        gpu::Renderer& r = *interactiveRenderer_;
        Camera cam = cameraFor(r.targets().width(), r.targets().height());
        auto t0 = Clock::now();
        double prepareMs = r.beginTiles(fast, cam);
        lastInteractiveExtractMs_ = prepareMs + r.drawTile(fast, 0, 0, r.targets().width(), r.targets().height());
        lastInteractiveShadeMs_ = r.finishTiles(fast, cam);
        lastInteractiveMs_ = msSince(t0);
        lastInteractiveWidth_ = r.targets().width();
        lastInteractiveHeight_ = r.targets().height();
        interactiveTimes_.push_back(lastInteractiveMs_);
        interactiveDrawn_ = true;
        adaptInteractiveScale();  // for the next interactive frame; this one stays on screen
      }
      bool buttonsHeld = glfwGetMouseButton(context_.window(), GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS ||
                         glfwGetMouseButton(context_.window(), GLFW_MOUSE_BUTTON_MIDDLE) == GLFW_PRESS;
      if (!buttonsHeld && msSince(lastChange_) >= settings_.settleMs) beginRefinement();
      return;
    }
    if (phase_ != Phase::Refining) return;
    auto t0 = Clock::now();
    gpu::Renderer& r = *refinedRenderer_;
    Camera cam = cameraFor(fbWidth_, fbHeight_);
    // At least one tile per step; more while the step stays under ~30 ms.
    do {
      const Tile& t = tiles_[nextTile_++];
      refineExtractMs_ += r.drawTile(*refinedMethod_, t.x0, t.y0, t.x1, t.y1);
    } while (nextTile_ < tiles_.size() && msSince(t0) < 30.0);
    if (nextTile_ == tiles_.size()) {
      refineShadeMs_ = r.finishTiles(*refinedMethod_, cam);
      lastRefinedMs_ = msSince(refineStart_);
      refinedTimes_.push_back(refineExtractMs_ + refineShadeMs_);
      if (countFragments_) counters_ = r.countFragments(*refinedMethod_, cam);
      phase_ = Phase::Refined;
      haveRefined_ = true;
    }
  }

  void beginRefinement() {
    phase_ = Phase::Refining;
    refineStart_ = Clock::now();
    refineExtractMs_ = 0;
    tiles_.clear();
    const int ts = std::max(16, settings_.tileSize);
    for (int y = 0; y < fbHeight_; y += ts)
      for (int x = 0; x < fbWidth_; x += ts) tiles_.push_back({x, y, std::min(x + ts, fbWidth_), std::min(y + ts, fbHeight_)});
    nextTile_ = 0;
    refineExtractMs_ = refinedRenderer_->beginTiles(*refinedMethod_, cameraFor(fbWidth_, fbHeight_));
  }

  // ---- input -------------------------------------------------------------------------------

  void handleInput() {
    GLFWwindow* w = context_.window();
    ImGuiIO& io = ImGui::GetIO();
    if (input_.resized) {
      input_.resized = false;
      resizeTargets();
    }
    for (const std::string& path : input_.dropped) {
      inputField_ = path;
      openInput(path);
    }
    input_.dropped.clear();
    if (input_.escape) quit_ = true;
    input_.escape = false;
    if (!io.WantCaptureKeyboard) {
      for (unsigned c : input_.chars) {
        if (c == 's' || c == 'S') screenshot(defaultScreenshotPath());
        if (c == 'r' || c == 'R') {
          current_.camera = initialCamera_;
          restart();
        }
        if (c == 'p' || c == 'P') changeMethod("predictor");
        if (c == 'c' || c == 'C') changeMethod("pss");
        if (c == '?') showHelp_ = !showHelp_;
      }
    }
    input_.chars.clear();
    double x, y;
    glfwGetCursorPos(w, &x, &y);
    const bool left = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
    const bool middle = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_MIDDLE) == GLFW_PRESS;
    const bool shift = glfwGetKey(w, GLFW_KEY_LEFT_SHIFT) == GLFW_PRESS || glfwGetKey(w, GLFW_KEY_RIGHT_SHIFT) == GLFW_PRESS;
    const double dx = x - lastX_, dy = y - lastY_;
    lastX_ = x;
    lastY_ = y;
    if (io.WantCaptureMouse) {
      input_.scroll = 0;
      return;
    }
    int ww, wh;
    glfwGetWindowSize(w, &ww, &wh);
    bool moved = false;
    if ((middle || (left && shift)) && (dx != 0 || dy != 0)) {
      // Pan: a drag across the window height moves the look-at point by the framed height.
      double scale = 2.0 * current_.camera.distance * std::tan(0.5 * current_.camera.fovDeg * M_PI / 180.0) / std::max(wh, 1);
      current_.camera.panX -= dx * scale;
      current_.camera.panY += dy * scale;
      moved = true;
    } else if (left && (dx != 0 || dy != 0)) {
      current_.camera.azimuthDeg = std::fmod(current_.camera.azimuthDeg - 0.4 * dx, 360.0);
      current_.camera.elevationDeg = std::clamp(current_.camera.elevationDeg + 0.4 * dy, -89.0, 89.0);
      moved = true;
    }
    if (input_.scroll != 0) {
      current_.camera.distance = std::clamp(current_.camera.distance * std::pow(0.9, input_.scroll), 1.05, 50.0);
      input_.scroll = 0;
      moved = true;
    }
    if (moved) restart();
  }

  void changeMethod(const std::string& name) {
    current_.method = name;
    rebuild_ = true;
  }

  // ---- script ------------------------------------------------------------------------------

  [[nodiscard]] bool scriptDone() const { return nextAction_ >= script_.size(); }

  void runScript() {
    while (!scriptDone() && !quit_) {
      const ViewAction& a = script_[nextAction_];
      using K = ViewAction::Kind;
      if (a.kind == K::Wait || a.kind == K::Screenshot || a.kind == K::Capture) {
        if (rebuild_ || phase_ != Phase::Refined) return;  // blocks until the frame is refined
        if (a.kind == K::Capture) {
          if (capturePath_.empty() && !captured_) {
            capturePath_ = a.text;  // read back at the end of the next drawn frame
            return;
          }
          if (!capturePath_.empty()) return;
          captured_ = false;
        }
        if (a.kind == K::Screenshot && !screenshot(a.text)) {
          std::fprintf(stderr, "isopoint view: %s:%d: %s\n", settings_.script.c_str(), a.line, message_.c_str());
          exitCode_ = 1;
          quit_ = true;
          return;
        }
      } else if (a.kind == K::Size) {
        int fw, fh;
        glfwGetWindowSize(context_.window(), &fw, &fh);
        if (!sizeRequested_) {
          glfwSetWindowSize(context_.window(), a.width, a.height);
          sizeRequested_ = true;
          sizeRequestedAt_ = Clock::now();
          return;
        }
        glfwPollEvents();
        if ((fw != a.width || fh != a.height) && msSince(sizeRequestedAt_) < 5000) return;  // the window manager is slow
        sizeRequested_ = false;
        resizeTargets();
      } else if (a.kind == K::Camera) {
        current_.camera.azimuthDeg = a.camera.azimuthDeg;
        current_.camera.elevationDeg = a.camera.elevationDeg;
        current_.camera.distance = a.camera.distance;
        current_.camera.panX = a.camera.panX;
        current_.camera.panY = a.camera.panY;
        restart();
      } else if (a.kind == K::Iso) {
        current_.iso = a.value;
        current_.gradientThreshold.reset();
        rebuild_ = true;
      } else if (a.kind == K::Gradient) {
        current_.gradientThreshold = a.value;
        rebuild_ = true;
      } else if (a.kind == K::Method) {
        changeMethod(a.text);
      } else if (a.kind == K::Quit) {
        quit_ = true;
      }
      ++nextAction_;
    }
    if (scriptDone() && !script_.empty() && !quit_) quit_ = true;  // a script ends the session
  }

  // ---- output ------------------------------------------------------------------------------

  [[nodiscard]] std::string defaultScreenshotPath() const {
    namespace fs = std::filesystem;
    fs::path dir = settings_.screenshotDir;
    if (dir.empty()) {
      fs::path in = current_.input;
      dir = current_.input.rfind("synthetic:", 0) == 0 || !in.has_parent_path() ? fs::current_path() : in.parent_path();
    }
    char stamp[32];
    std::time_t now = std::time(nullptr);
    std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
    return (dir / ("isopoint-" + std::string(stamp) + ".png")).string();
  }

  // Writes the refined frame (never the panel); false with message_ set when it cannot.
  bool screenshot(const std::string& path) {
    if (!haveRefined_) {
      message_ = "screenshot: the frame is not refined yet";
      return false;
    }
    try {
      const gpu::FrameTargets& t = refinedRenderer_->targets();
      writeImage(path, t.readColour(), t.readHits(), cameraFor(fbWidth_, fbHeight_));
      message_ = "saved " + path;
      return true;
    } catch (const std::exception& e) {
      message_ = e.what();
      return false;
    }
  }

  [[nodiscard]] std::string reportJson() const {
    JsonWriter j;
    j.beginObject();
    j.value("input", current_.input).value("method", methodName(current_)).value("renderer", context_.renderer());
    j.value("window_width", fbWidth_).value("window_height", fbHeight_);
    // The interactive resolution the frame-time target settled on (of the last frame drawn).
    j.value("interactive_width", lastInteractiveWidth_).value("interactive_height", lastInteractiveHeight_);
    j.value("interactive_frames", int(interactiveTimes_.size()));
    j.value("interactive_ms_median", median(interactiveTimes_));
    j.value("interactive_ms_last", interactiveTimes_.empty() ? 0.0 : interactiveTimes_.back());
    j.value("refined_frames", int(refinedTimes_.size()));
    j.value("refined_ms_median", median(refinedTimes_));
    j.value("tiles", int(tiles_.size()));
    j.value("scene_ms", sceneMs_).value("compile_ms", compileMs_);
    j.value("camera", cameraText(current_.camera));
    j.endObject();
    return j.str();
  }

  // ---- drawing -----------------------------------------------------------------------------

  void drawWindow() {
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glViewport(0, 0, fbWidth_, fbHeight_);
    glClearColor(0.08f, 0.09f, 0.11f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    const gpu::Renderer* shown = haveRefined_ ? refinedRenderer_.get() : interactiveDrawn_ ? interactiveRenderer_.get() : nullptr;
    if (shown) {
      const gpu::FrameTargets& t = shown->targets();
      glBlitNamedFramebuffer(t.colourFramebuffer(), 0, 0, 0, t.width(), t.height(), 0, 0, fbWidth_, fbHeight_,
                             GL_COLOR_BUFFER_BIT, shown == refinedRenderer_.get() ? GL_NEAREST : GL_LINEAR);
    }
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    drawPanel();
    drawHud();
    if (showHelp_) drawHelp();
    ImGui::Render();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    // ImGui 1.86's OpenGL3 backend leaves a GL_INVALID_VALUE behind on Mesa's 4.5 core context
    // (its state save/restore); drain it here so our own checkGlError calls report only ours.
    while (glGetError() != GL_NO_ERROR) {
    }
    if (!capturePath_.empty()) captureWindow();
    glfwSwapBuffers(context_.window());
  }

  // The back buffer as drawn (image, panel and HUD) to a PNG.
  void captureWindow() {
    std::vector<std::uint8_t> rgba(std::size_t(fbWidth_) * fbHeight_ * 4);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadBuffer(GL_BACK);
    glReadPixels(0, 0, fbWidth_, fbHeight_, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    std::vector<std::uint8_t> flipped(rgba.size());
    const std::size_t row = std::size_t(fbWidth_) * 4;
    for (int y = 0; y < fbHeight_; ++y)
      std::copy_n(rgba.begin() + long(std::size_t(fbHeight_ - 1 - y) * row), row, flipped.begin() + long(std::size_t(y) * row));
    for (std::size_t i = 3; i < flipped.size(); i += 4) flipped[i] = 255;
    HitImage none;
    none.width = fbWidth_;
    none.height = fbHeight_;
    none.position.assign(std::size_t(fbWidth_) * fbHeight_, glm::vec4(0.0f));
    none.normal = none.position;
    try {
      writeImage(capturePath_, flipped, none, cameraFor(fbWidth_, fbHeight_));
      message_ = "captured " + capturePath_;
    } catch (const std::exception& e) {
      message_ = e.what();
    }
    capturePath_.clear();
    captured_ = true;
  }

  void drawPanel() {
    ImGui::SetNextWindowPos(ImVec2(10, 10), ImGuiCond_FirstUseEver);
    ImGui::SetNextWindowSize(ImVec2(330, 0), ImGuiCond_FirstUseEver);
    ImGui::Begin("isopoint");
    ImGui::InputText("file", &inputField_);
    ImGui::SameLine();
    if (ImGui::Button("open")) openInput(inputField_);
    int kind = current_.gradientThreshold ? 1 : 0;
    bool changed = false;
    if (ImGui::RadioButton("iso", &kind, 0) && current_.gradientThreshold) {
      current_.gradientThreshold.reset();
      current_.iso = defaultIso(source_);
      changed = true;
    }
    ImGui::SameLine();
    if (ImGui::RadioButton("gradient", &kind, 1) && !current_.gradientThreshold) {
      current_.gradientThreshold = 0.1;
      changed = true;
    }
    if (!current_.gradientThreshold) {
      double iso = current_.iso.value_or(0.0);
      float isoF = float(iso);
      if (ImGui::SliderFloat("iso value", &isoF, float(valueLo_), float(valueHi_))) iso = isoF, changed = true;
      if (ImGui::InputDouble("exact", &iso, 0, 0, "%.6g", ImGuiInputTextFlags_EnterReturnsTrue)) changed = true;
      ImGui::PlotHistogram("##histogram", histogram_.data(), int(histogram_.size()), 0, "log histogram", 0.0f, FLT_MAX,
                           ImVec2(ImGui::CalcItemWidth(), 50));
      if (changed) current_.iso = iso;
    } else {
      float t = float(*current_.gradientThreshold);
      if (ImGui::SliderFloat("threshold", &t, 0.001f, 1.0f, "%.3f", ImGuiSliderFlags_Logarithmic))
        current_.gradientThreshold = t, changed = true;
    }
    const std::vector<std::string> methods = methodsFor(prepared_ ? prepared_->kind : SceneKind::Volume);
    const std::string currentMethod = methodName(current_, prepared_ ? prepared_->kind : SceneKind::Volume);
    if (ImGui::BeginCombo("method", currentMethod.c_str())) {
      for (const std::string& name : methods)
        if (ImGui::Selectable(name.c_str(), name == currentMethod)) current_.method = name, changed = true;
      ImGui::EndCombo();
    }
    const MethodEntry* entry = findMethod(methodName(current_, prepared_ ? prepared_->kind : SceneKind::Volume));
    if (entry && ImGui::IsItemHovered()) ImGui::SetTooltip("%s", entry->summary.c_str());
    if (entry && entry->kinds.front() == SceneKind::Volume) changed |= ImGui::Checkbox("smooth (3x3x3 binomial)", &current_.smooth);
    if (entry && entry->pssParameters) {
      changed |= ImGui::SliderInt("corrector its", &current_.pss.correctorIterations, 1, 4);
      float h = float(current_.pss.h), k = float(current_.pss.k);
      if (ImGui::SliderFloat("h (voxels)", &h, 0.5f, 3.0f)) current_.pss.h = h, changed = true;
      if (ImGui::SliderFloat("k (b = k h)", &k, 0.5f, 1.0f)) current_.pss.k = k, changed = true;
      int win = current_.autoWindow ? 0 : current_.pss.window == NeighbourWindow::Smooth ? 1 : 2;
      const char* windows[] = {"auto", "smooth", "box"};
      if (ImGui::Combo("window", &win, windows, 3)) {
        current_.autoWindow = win == 0;
        current_.pss.window = win == 2 ? NeighbourWindow::Box : NeighbourWindow::Smooth;
        changed = true;
      }
    }
    int prec = int(current_.precision);
    const char* precisions[] = {"u8", "f16", "f32"};
    if (ImGui::Combo("precision", &prec, precisions, 3)) current_.precision = gpu::TexturePrecision(prec), changed = true;
    ImGui::Checkbox("count fragments", &countFragments_);
    float lightAz = float(current_.shading.lightAzimuthDeg), lightEl = float(current_.shading.lightElevationDeg);
    bool shadingChanged = ImGui::SliderFloat("light azimuth", &lightAz, -90.0f, 90.0f, "%.0f deg");
    shadingChanged |= ImGui::SliderFloat("light elevation", &lightEl, -90.0f, 90.0f, "%.0f deg");
    int colour = current_.shading.colourMap == ColourMap::Curvature ? 1 : 0;
    const char* colours[] = {"none", "curvature"};
    shadingChanged |= ImGui::Combo("colour map", &colour, colours, 2);
    if (shadingChanged) {
      current_.shading.lightAzimuthDeg = lightAz;
      current_.shading.lightElevationDeg = lightEl;
      current_.shading.colourMap = colour == 1 ? ColourMap::Curvature : ColourMap::None;
      reshade();
    }
    if (changed) rebuild_ = true;
    ImGui::Separator();
    std::string cam = cameraText(current_.camera);
    ImGui::TextWrapped("--camera %s", cam.c_str());
    if (ImGui::Button("reset view (R)")) {
      current_.camera = initialCamera_;
      restart();
    }
    ImGui::SameLine();
    if (ImGui::Button("screenshot (S)")) screenshot(defaultScreenshotPath());
    if (!message_.empty()) ImGui::TextWrapped("%s", message_.c_str());
    ImGui::End();
  }

  void drawHud() {
    ImGuiIO& io = ImGui::GetIO();
    ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x - 10, 10), ImGuiCond_Always, ImVec2(1, 0));
    ImGui::SetNextWindowBgAlpha(0.6f);
    ImGui::Begin("hud", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoInputs);
    const char* phase = phase_ == Phase::Interactive ? "interactive" : phase_ == Phase::Refining ? "refining" : "refined";
    ImGui::Text("%s  %s", methodName(current_).c_str(), phase);
    ImGui::Text("interactive %dx%d: %.0f ms (extract %.0f, shade %.0f)", interactiveRenderer_->targets().width(),
                interactiveRenderer_->targets().height(), lastInteractiveMs_, lastInteractiveExtractMs_, lastInteractiveShadeMs_);
    if (phase_ == Phase::Refining) {
      ImGui::ProgressBar(float(nextTile_) / float(std::max<std::size_t>(tiles_.size(), 1)), ImVec2(260, 0));
    } else if (haveRefined_) {
      ImGui::Text("refined %dx%d: %.0f ms (extract %.0f, shade %.0f), %zu tiles", fbWidth_, fbHeight_, lastRefinedMs_,
                  refineExtractMs_, refineShadeMs_, tiles_.size());
    }
    ImGui::Text("scene %.0f ms, shader compile %.0f ms; bricks %zu of %zu occupied", sceneMs_, compileMs_,
                info_.occupiedBricks, info_.bricks);
    if (countFragments_ && haveRefined_ && !counters_.empty()) {
      std::string text;
      for (std::size_t i = 0; i < counters_.size() && i < 5; ++i)
        text += (i ? ", " : "") + counters_[i].first + " " + std::to_string(counters_[i].second);
      ImGui::TextWrapped("%s", text.c_str());
    }
    ImGui::TextDisabled("press ? for keys");
    ImGui::End();
  }

  void drawHelp() {
    ImGui::SetNextWindowPos(ImVec2(ImGui::GetIO().DisplaySize.x * 0.5f, ImGui::GetIO().DisplaySize.y * 0.5f),
                            ImGuiCond_Always, ImVec2(0.5f, 0.5f));
    ImGui::Begin("keys", &showHelp_, ImGuiWindowFlags_AlwaysAutoResize);
    ImGui::Text("left drag      orbit");
    ImGui::Text("middle drag    pan (or shift + left drag)");
    ImGui::Text("wheel          zoom");
    ImGui::Text("S              screenshot (PNG next to the input)");
    ImGui::Text("R              reset the view");
    ImGui::Text("P / C          predictor / predictor-corrector");
    ImGui::Text("?              this list");
    ImGui::Text("Esc            quit");
    ImGui::Text("drop a file on the window to open it");
    ImGui::End();
  }

  struct Tile {
    int x0, y0, x1, y1;
  };

  ViewSettings settings_;
  RenderSettings current_;
  CameraSpec initialCamera_;
  gpu::WindowContext context_;
  InputQueue input_;
  Grid source_;
  double valueLo_ = 0, valueHi_ = 1;
  std::vector<float> histogram_;
  std::unique_ptr<PreparedScene> prepared_;
  RenderRun info_;
  std::unique_ptr<gpu::SceneMethod> refinedMethod_, interactiveMethod_;
  std::unique_ptr<gpu::Renderer> refinedRenderer_, interactiveRenderer_;
  int fbWidth_ = 0, fbHeight_ = 0;
  double scale_ = 0.25;  // current interactive scale (adapted to the frame-time target)
  int lastInteractiveWidth_ = 0, lastInteractiveHeight_ = 0;
  Phase phase_ = Phase::Interactive;
  Clock::time_point lastChange_ = Clock::now(), refineStart_ = Clock::now(), sizeRequestedAt_ = Clock::now();
  bool interactiveDrawn_ = false, haveRefined_ = false, rebuild_ = false, quit_ = false, showHelp_ = false;
  bool countFragments_ = false, sizeRequested_ = false;
  std::vector<Tile> tiles_;
  std::size_t nextTile_ = 0;
  double lastInteractiveMs_ = 0, lastInteractiveExtractMs_ = 0, lastInteractiveShadeMs_ = 0;
  double refineExtractMs_ = 0, refineShadeMs_ = 0, lastRefinedMs_ = 0, sceneMs_ = 0, compileMs_ = 0;
  std::vector<double> interactiveTimes_, refinedTimes_;
  gpu::Counters counters_;
  std::vector<ViewAction> script_;
  std::size_t nextAction_ = 0;
  std::string message_, inputField_, capturePath_;
  bool captured_ = false;
  double lastX_ = 0, lastY_ = 0;
  int exitCode_ = 0;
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
