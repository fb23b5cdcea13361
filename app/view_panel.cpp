#include "app/view_panel.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <utility>

#include <imgui.h>
#include <imgui_stdlib.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#include "app/method_registry.h"

namespace isopoint {

PanelScene summariseScene(const Scene& scene) {
  PanelScene out;
  out.kind = scene.kind();
  if (scene.kind() != SceneKind::Volume) return out;
  const Grid& grid = scene.grid();
  auto [lo, hi] = finiteRange(grid.values);
  out.valueLo = lo;
  out.valueHi = hi;
  const int bins = 128;
  out.logHistogram.assign(bins, 0.0f);
  for (float v : grid.values)
    if (std::isfinite(v) && hi > lo) out.logHistogram[std::min(bins - 1, int((v - lo) / (hi - lo) * bins))] += 1;
  for (float& h : out.logHistogram) h = std::log1p(h);
  out.defaultIso = defaultIso(grid);
  return out;
}

ViewPanel::ViewPanel(GLFWwindow* window, std::string inputField) : inputField_(std::move(inputField)) {
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini next to the user's files
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForOpenGL(window, true);
  ImGui_ImplOpenGL3_Init("#version 450 core");
}

ViewPanel::~ViewPanel() {
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
}

bool ViewPanel::wantsPointer() const { return ImGui::GetIO().WantCaptureMouse; }
bool ViewPanel::wantsKeyboard() const { return ImGui::GetIO().WantCaptureKeyboard; }

PanelRequests ViewPanel::keys(const std::vector<unsigned>& typed) {
  PanelRequests out;
  for (unsigned c : typed) {
    if (c == 's' || c == 'S') out.screenshot = true;
    if (c == 'r' || c == 'R') out.resetView = true;
    if (c == 'p' || c == 'P') out.method = "predictor";
    if (c == 'c' || c == 'C') out.method = "pss";
    if (c == '?') showHelp_ = !showHelp_;
    constexpr ViewPreset kKeyViews[] = {ViewPreset::Anterior, ViewPreset::Posterior, ViewPreset::Left,
                                        ViewPreset::Right,    ViewPreset::Superior,  ViewPreset::Inferior};
    if (c >= '1' && c <= '6') out.view = kKeyViews[c - '1'];
  }
  return out;
}

PanelRequests ViewPanel::draw(const RenderSettings& settings, const ViewStatus& status, const ProgressiveRefiner& refiner) {
  PanelRequests out;
  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
  drawControls(settings, status, out);
  drawHud(status, refiner);
  drawOrientationMarker(status);
  if (showHelp_) drawHelp();
  ImGui::Render();
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  return out;
}

void ViewPanel::drawControls(const RenderSettings& settings, const ViewStatus& status, PanelRequests& out) {
  ImGui::SetNextWindowPos(ImVec2(10, 10), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(330, 0), ImGuiCond_FirstUseEver);
  ImGui::Begin("isopoint");
  ImGui::InputText("file", &inputField_);
  ImGui::SameLine();
  if (ImGui::Button("open")) out.openInput = inputField_;
  RenderSettings edited = settings;
  bool changed = false;
  if (scene_.kind == SceneKind::Volume) drawVolumeControls(edited, changed);
  const std::vector<std::string> methods = methodsFor(scene_.kind);
  if (ImGui::BeginCombo("method", status.method.c_str())) {
    for (const std::string& name : methods) {
      if (ImGui::Selectable(name.c_str(), name == status.method) && name != status.method) out.method = name;
      if (const MethodEntry* e = findMethod(name); e && ImGui::IsItemHovered()) ImGui::SetTooltip("%s", e->summary.c_str());
    }
    ImGui::EndCombo();
  }
  const MethodEntry* entry = findMethod(status.method);
  if (entry && ImGui::IsItemHovered()) ImGui::SetTooltip("%s", entry->summary.c_str());
  if (entry && entry->accepts(SceneKind::Volume)) changed |= ImGui::Checkbox("smooth (3x3x3 binomial)", &edited.smooth);
  if (entry && entry->pssParameters) {
    changed |= ImGui::SliderInt("corrector its", &edited.pss.correctorIterations, 1, 4);
    float h = float(edited.pss.h), k = float(edited.pss.k);
    if (ImGui::SliderFloat("h (voxels)", &h, 0.5f, 3.0f)) edited.pss.h = h, changed = true;
    if (ImGui::SliderFloat("k (b = k h)", &k, 0.5f, 1.0f)) edited.pss.k = k, changed = true;
    int win = edited.autoWindow ? 0 : edited.pss.window == NeighbourWindow::Smooth ? 1 : 2;
    const char* windows[] = {"auto", "smooth", "box"};
    if (ImGui::Combo("window", &win, windows, 3)) {
      edited.autoWindow = win == 0;
      edited.pss.window = win == 2 ? NeighbourWindow::Box : NeighbourWindow::Smooth;
      changed = true;
    }
    int fitSmooth = int(edited.fitSmooth);  // FitSmooth's order: auto, on, off
    const char* fitSmooths[] = {"auto", "on", "off"};
    if (ImGui::Combo("fit smooth", &fitSmooth, fitSmooths, 3)) edited.fitSmooth = FitSmooth(fitSmooth), changed = true;
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("the cell fits on the binomially smoothed volume, the shrink undone (auto: noisy or sharp profiles)");
  }
  if (scene_.kind == SceneKind::Volume) {
    int prec = int(edited.precision);
    const char* precisions[] = {"u8", "f16", "f32"};
    if (ImGui::Combo("precision", &prec, precisions, 3)) edited.precision = gpu::TexturePrecision(prec), changed = true;
  } else if (scene_.kind == SceneKind::Patches) {
    int budget = int(std::min<std::uint64_t>(edited.budget, 1u << 24));
    if (ImGui::SliderInt("point budget", &budget, 1000, 2000000, "%d points", ImGuiSliderFlags_Logarithmic))
      edited.budget = std::uint64_t(std::max(budget, 1)), changed = true;
  } else {
    float radius = float(edited.pointRadius);
    if (ImGui::SliderFloat("point radius", &radius, 0.1f, 20.0f, "%.2f spacings", ImGuiSliderFlags_Logarithmic))
      edited.pointRadius = radius, changed = true;
  }
  if (ImGui::Checkbox("count fragments", &countFragments_)) out.countFragments = countFragments_;
  float lightAz = float(edited.shading.lightAzimuthDeg), lightEl = float(edited.shading.lightElevationDeg);
  bool shadingChanged = ImGui::SliderFloat("light azimuth", &lightAz, -90.0f, 90.0f, "%.0f deg");
  shadingChanged |= ImGui::SliderFloat("light elevation", &lightEl, -90.0f, 90.0f, "%.0f deg");
  int colour = edited.shading.colourMap == ColourMap::Curvature ? 1 : 0;
  const char* colours[] = {"none", "curvature"};
  shadingChanged |= ImGui::Combo("colour map", &colour, colours, 2);
  if (shadingChanged) {
    edited.shading.lightAzimuthDeg = lightAz;
    edited.shading.lightElevationDeg = lightEl;
    edited.shading.colourMap = colour == 1 ? ColourMap::Curvature : ColourMap::None;
  }
  if (changed || shadingChanged) out.edited = std::move(edited);
  out.rebuildScene = changed;
  out.reshade = shadingChanged && !changed;
  ImGui::Separator();
  ImGui::TextWrapped("--camera %s", status.cameraText.c_str());
  if (ImGui::Button("reset view (R)")) out.resetView = true;
  ImGui::SameLine();
  if (ImGui::Button("screenshot (S)")) out.screenshot = true;
  if (!status.message.empty()) ImGui::TextWrapped("%s", status.message.c_str());
  ImGui::End();
}

void ViewPanel::drawVolumeControls(RenderSettings& edited, bool& changed) const {
  int surface = edited.gradientThreshold ? 1 : 0;
  if (ImGui::RadioButton("iso", &surface, 0) && edited.gradientThreshold) {
    edited.gradientThreshold.reset();
    edited.iso = scene_.defaultIso;
    changed = true;
  }
  ImGui::SameLine();
  if (ImGui::RadioButton("gradient", &surface, 1) && !edited.gradientThreshold) {
    edited.gradientThreshold = 0.1;
    changed = true;
  }
  if (!edited.gradientThreshold) drawSurfaceList(edited, changed);
  if (!edited.gradientThreshold && edited.surfaces.empty()) {
    double iso = edited.iso.value_or(0.0);
    float isoF = float(iso);
    if (ImGui::SliderFloat("iso value", &isoF, float(scene_.valueLo), float(scene_.valueHi))) iso = isoF, changed = true;
    if (ImGui::InputDouble("exact", &iso, 0, 0, "%.6g", ImGuiInputTextFlags_EnterReturnsTrue)) changed = true;
    ImGui::PlotHistogram("##histogram", scene_.logHistogram.data(), int(scene_.logHistogram.size()), 0, "log histogram",
                         0.0f, FLT_MAX, ImVec2(ImGui::CalcItemWidth(), 50));
    if (changed) edited.iso = iso;
  } else {
    float t = float(*edited.gradientThreshold);
    if (ImGui::SliderFloat("threshold", &t, 0.001f, 1.0f, "%.3f", ImGuiSliderFlags_Logarithmic))
      edited.gradientThreshold = t, changed = true;
  }
}

// Several iso-surfaces composited by depth (render --surface): each with its iso-value, opacity
// and colour, applied when an edit is done (not while a control is dragged: each change prepares
// the scene again).
void ViewPanel::drawSurfaceList(RenderSettings& edited, bool& changed) const {
  if (!ImGui::TreeNode("surfaces")) return;
  if (edited.surfaces.empty()) {
    if (ImGui::Button("layer this surface")) {
      edited.surfaces.push_back({edited.iso.value_or(scene_.defaultIso), kBaseColour, 1.0});
      changed = true;
    }
  }
  for (std::size_t i = 0; i < edited.surfaces.size(); ++i) {
    ImGui::PushID(int(i));
    SurfaceLayer& l = edited.surfaces[i];
    ImGui::Separator();
    double iso = l.iso;
    if (ImGui::InputDouble("iso", &iso, 0, 0, "%.6g", ImGuiInputTextFlags_EnterReturnsTrue)) l.iso = iso, changed = true;
    float opacity = float(l.opacity);
    ImGui::SliderFloat("opacity", &opacity, 0.0f, 1.0f, "%.2f");
    if (ImGui::IsItemDeactivatedAfterEdit()) l.opacity = opacity, changed = true;
    float c[3] = {l.colour.r, l.colour.g, l.colour.b};
    ImGui::ColorEdit3("colour", c);
    if (ImGui::IsItemDeactivatedAfterEdit()) l.colour = glm::vec3(c[0], c[1], c[2]), changed = true;
    const bool remove = edited.surfaces.size() > 1 && ImGui::Button("remove");
    ImGui::PopID();
    if (remove) {
      edited.surfaces.erase(edited.surfaces.begin() + long(i));
      changed = true;
      break;
    }
  }
  if (!edited.surfaces.empty() && ImGui::Button("add surface")) {
    edited.surfaces.push_back({edited.surfaces.back().iso, kBaseColour, 1.0});
    changed = true;
  }
  ImGui::TreePop();
}

void ViewPanel::drawOrientationMarker(const ViewStatus& status) const {
  if (status.marker.empty()) return;
  ImDrawList* draw = ImGui::GetForegroundDrawList();
  const ImGuiIO& io = ImGui::GetIO();
  const float radius = 36.0f;
  const ImVec2 centre(io.DisplaySize.x - radius - 24.0f, io.DisplaySize.y - radius - 24.0f);
  const ImU32 colours[3] = {IM_COL32(230, 64, 51, 255), IM_COL32(77, 204, 77, 255), IM_COL32(77, 128, 242, 255)};
  const char* letters[3] = {status.patientSpace ? "R" : "x", status.patientSpace ? "A" : "y", status.patientSpace ? "S" : "z"};
  for (const MarkerAxis& a : status.marker) {  // drawn far to near
    const ImVec2 tip(centre.x + radius * float(a.screenX), centre.y + radius * float(a.screenY));
    draw->AddLine(centre, tip, colours[a.axis], 3.0f);
    draw->AddText(ImVec2(centre.x + (radius + 9.0f) * float(a.screenX) - 4.0f, centre.y + (radius + 9.0f) * float(a.screenY) - 7.0f),
                  colours[a.axis], letters[a.axis]);
  }
}

void ViewPanel::drawHud(const ViewStatus& status, const ProgressiveRefiner& refiner) const {
  ImGuiIO& io = ImGui::GetIO();
  ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x - 10, 10), ImGuiCond_Always, ImVec2(1, 0));
  ImGui::SetNextWindowBgAlpha(0.6f);
  ImGui::Begin("hud", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoInputs);
  const RefinementStats& st = refiner.stats();
  ImGui::Text("%s  %s", status.method.c_str(), refiner.phaseName());
  const glm::ivec2 interactive = refiner.interactiveSize();
  ImGui::Text("interactive %dx%d: %.0f ms (extract %.0f, shade %.0f)", interactive.x, interactive.y, st.interactiveMs,
              st.interactiveExtractMs, st.interactiveShadeMs);
  if (refiner.phase() == ProgressiveRefiner::Phase::Refining) {
    ImGui::ProgressBar(float(refiner.progress()), ImVec2(260, 0));
  } else if (refiner.refinedTargets()) {
    ImGui::Text("refined %dx%d: %.0f ms (extract %.0f, shade %.0f), %zu tiles", refiner.width(), refiner.height(),
                st.refinedMs, st.refinedExtractMs, st.refinedShadeMs, refiner.tileCount());
  }
  if (scene_.kind == SceneKind::Volume)
    ImGui::Text("scene %.0f ms, shader compile %.0f ms; bricks %zu of %zu occupied", status.sceneMs, st.compileMs,
                status.occupiedBricks, status.bricks);
  else if (scene_.kind == SceneKind::Patches)
    ImGui::Text("scene %.0f ms, shader compile %.0f ms; budget %llu points a frame, %.0f fps while moving", status.sceneMs,
                st.compileMs, static_cast<unsigned long long>(status.budget), st.interactiveMs > 0 ? 1000.0 / st.interactiveMs : 0.0);
  else
    ImGui::Text("scene %.0f ms, shader compile %.0f ms; %zu points", status.sceneMs, st.compileMs, status.points);
  const gpu::Counters& counters = refiner.counters();
  if (countFragments_ && refiner.refinedTargets() && !counters.empty()) {
    std::string text;
    for (std::size_t i = 0; i < counters.size() && i < 5; ++i)
      text += (i ? ", " : "") + counters[i].first + " " + std::to_string(counters[i].second);
    ImGui::TextWrapped("%s", text.c_str());
  }
  ImGui::TextDisabled("press ? for keys");
  ImGui::End();
}

void ViewPanel::drawHelp() {
  ImGui::SetNextWindowPos(ImVec2(ImGui::GetIO().DisplaySize.x * 0.5f, ImGui::GetIO().DisplaySize.y * 0.5f),
                          ImGuiCond_Always, ImVec2(0.5f, 0.5f));
  ImGui::Begin("keys", &showHelp_, ImGuiWindowFlags_AlwaysAutoResize);
  ImGui::Text("left drag      orbit");
  ImGui::Text("middle drag    pan (or shift + left drag)");
  ImGui::Text("wheel          zoom");
  ImGui::Text("S              screenshot (PNG next to the input)");
  ImGui::Text("R              reset the view");
  ImGui::Text("1 ... 6        anterior, posterior, left, right, superior, inferior view");
  ImGui::Text("P / C          predictor / predictor-corrector");
  ImGui::Text("?              this list");
  ImGui::Text("Esc            quit");
  ImGui::Text("drop a file on the window to open it");
  ImGui::End();
}

}  // namespace isopoint
