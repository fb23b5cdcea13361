// `isopoint view --script FILE`: actions replayed one per line, for tests and for making figures.
#pragma once

#include <string>
#include <vector>

#include "core/camera.h"

namespace isopoint {

/// One scripted action. Kinds and their arguments:
///   camera azimuth=DEG,elevation=DEG,distance=F[,panx=F,pany=F]  (keys as `render --camera`)
///   iso V | gradient T | method predictor|pss|raycast|mesh | size WxH
///   wait (until the frame is fully refined) | screenshot PATH (the refined frame)
///   capture PATH (the whole window with the panel, for documentation) | quit
struct ViewAction {
  enum class Kind { Camera, Iso, Gradient, Method, Size, Wait, Screenshot, Capture, Quit } kind;
  int line = 0;            ///< 1-based line in the script, for messages
  CameraSpec camera;       ///< Camera: the spec with the given keys changed (others as before)
  std::string cameraText;  ///< Camera: the key=value text as written
  double value = 0;        ///< Iso, Gradient
  std::string text;        ///< Method name, Screenshot path
  int width = 0, height = 0;  ///< Size
};

/// Parses a script; throws std::invalid_argument naming the file, the line and the reason for an
/// unknown action or a bad argument. `#` starts a comment; blank lines are skipped.
[[nodiscard]] std::vector<ViewAction> parseViewScript(const std::string& text, const std::string& fileName);

/// Reads and parses a script file; throws std::runtime_error naming the file when it cannot be read.
[[nodiscard]] std::vector<ViewAction> loadViewScript(const std::string& path);

}  // namespace isopoint
