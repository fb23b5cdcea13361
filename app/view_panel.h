// The viewer's Dear ImGui layer: the settings panel, the HUD and the key help. It reads the
// method registry (the method list, its tooltips, which parameters apply) and the scene kind
// (volume controls or point controls), and it never acts on the viewer: each frame it returns
// what the user asked for, and the viewer decides what that means.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "app/render_command.h"
#include "app/view_refiner.h"
#include "core/scene.h"

struct GLFWwindow;

namespace isopoint {

/// What the panel shows of the scene on screen, computed once when it is opened.
struct PanelScene {
  SceneKind kind = SceneKind::Volume;
  double valueLo = 0, valueHi = 1;   ///< volumes: the finite value range (the iso slider's)
  std::vector<float> logHistogram;   ///< volumes: 128 bins of log(1 + count), CT histograms span decades
  double defaultIso = 0;             ///< volumes: the iso a switch back from a gradient surface starts at
};

/// The panel's summary of a loaded scene (a pass over a volume's values; nothing for points).
[[nodiscard]] PanelScene summariseScene(const Scene& scene);

/// What the panel and the HUD show besides the settings and the refiner's frame times.
/// The panel's default place: the left of the window up to here (the viewer frames the model in
/// the part right of it when the window is wide enough).
inline constexpr int kPanelRightPx = 350;

/// One axis of the orientation marker: where it points on screen (x right, y down, unit for an
/// axis in the image plane) and how much towards the viewer.
struct MarkerAxis {
  double screenX = 0, screenY = 0, towardViewer = 0;
  int axis = 0;  ///< 0 R (x), 1 A (y), 2 S (z)
};

struct ViewStatus {
  std::string method;      ///< the registry name on screen
  std::string cameraText;  ///< the `--camera` text of the view
  std::string message;     ///< the last message (saved, captured, a load error, a note)
  double sceneMs = 0;      ///< the last scene preparation
  std::size_t bricks = 0, occupiedBricks = 0;  ///< volumes
  std::size_t points = 0;                      ///< point scenes
  std::uint64_t budget = 0;                    ///< patch sets: points a frame (--budget)
  std::vector<MarkerAxis> marker;              ///< the orientation marker's axes
  bool patientSpace = false;                   ///< the marker's letters: R A S, else x y z
};

/// What the user asked for in one frame, by a control or a key.
struct PanelRequests {
  /// The settings as the controls left them, when a control changed any of them.
  std::optional<RenderSettings> edited;
  bool rebuildScene = false;            ///< a surface or method parameter changed: prepare the scene again
  bool reshade = false;                 ///< only the light or the colour map changed: shade again
  std::optional<std::string> openInput; ///< the file field's "open"
  std::optional<std::string> method;    ///< the method combo, P or C
  std::optional<bool> countFragments;   ///< the "count fragments" checkbox, when toggled
  bool screenshot = false;              ///< the button or S
  bool resetView = false;               ///< the button or R
  std::optional<ViewPreset> view;       ///< keys 1-6: anterior, posterior, left, right, superior, inferior
};

class ViewPanel {
 public:
  /// Creates the ImGui context and its GLFW and OpenGL3 backends for the window. ImGui's GLFW
  /// callbacks chain to those already installed, so the viewer installs its own first.
  ViewPanel(GLFWwindow* window, std::string inputField);
  ~ViewPanel();
  ViewPanel(const ViewPanel&) = delete;
  ViewPanel& operator=(const ViewPanel&) = delete;

  /// The scene the controls are for.
  void setScene(PanelScene scene) { scene_ = std::move(scene); }
  /// Shows a path in the file field (a file dropped on the window).
  void setInputField(const std::string& path) { inputField_ = path; }
  /// Whether ImGui takes the pointer or the keyboard this frame (the viewer then ignores them).
  [[nodiscard]] bool wantsPointer() const;
  [[nodiscard]] bool wantsKeyboard() const;

  /// Keys typed outside the panel: S screenshot, R reset the view, P predictor, C pss, ? help.
  [[nodiscard]] PanelRequests keys(const std::vector<unsigned>& typed);
  /// Draws one frame of the panel, the HUD and (when toggled) the key help into the window's
  /// back buffer, over whatever the viewer drew there.
  [[nodiscard]] PanelRequests draw(const RenderSettings& settings, const ViewStatus& status,
                                   const ProgressiveRefiner& refiner);

 private:
  void drawControls(const RenderSettings& settings, const ViewStatus& status, PanelRequests& out);
  void drawVolumeControls(RenderSettings& edited, bool& changed) const;
  void drawOrientationMarker(const ViewStatus& status) const;
  void drawSurfaceList(RenderSettings& edited, bool& changed) const;
  void drawHud(const ViewStatus& status, const ProgressiveRefiner& refiner) const;
  void drawHelp();

  PanelScene scene_;
  std::string inputField_;
  bool countFragments_ = false;
  bool showHelp_ = false;
};

}  // namespace isopoint
