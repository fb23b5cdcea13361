// `isopoint view`: the desktop viewer for volumes and point clouds. A GLFW window on the same GL
// backend, scene preparation and registry methods as `render`, composed from one module per job:
// view_camera (the pointer's orbit camera), view_refiner (the method's interactive method at
// reduced resolution while the user moves, then the full method in tiles between events),
// view_panel (the Dear ImGui panel and HUD) and view_script (scripted replays).
#pragma once

#include <string>

#include "app/render_command.h"

namespace isopoint {

struct ViewSettings {
  RenderSettings render;            ///< input, surface, method, parameters, camera; width/height: window size
  std::string script;               ///< --script FILE: replay actions and exit
  std::string screenshotDir;        ///< --screenshot-dir: where `S` writes (default: next to the input)
  std::string report;               ///< --report FILE: JSON of interactive and refined frame times on exit
  double interactiveScale = 0.25;   ///< largest resolution of the interactive frames, per axis
  double interactiveTargetMs = 100; ///< the interactive scale adapts towards this frame time
  int tileSize = 128;               ///< refinement tile edge in pixels
  double settleMs = 150;            ///< input must have stopped this long before refinement starts
  /// --interactive-method NAME: what draws while the view moves, in place of the registry's
  /// choice (slim: the volume's SLIM, fitted once, while moving; the method refines at rest).
  std::string interactiveMethod;
  /// --compare NAME: the right half of refined frames drawn by this method (same scene, camera and
  /// surface), the left half by the scene's: e.g. a point cloud's PSS beside its SLIM.
  std::string compareMethod;
};

/// Runs the viewer until the window closes (or the script quits). Returns the exit code; prints
/// a clear message and returns 1 when no display is available.
int runView(const ViewSettings& settings);

}  // namespace isopoint
