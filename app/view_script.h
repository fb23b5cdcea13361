// `isopoint view --script FILE`: actions replayed one per line, for tests and for making figures.
// The parser checks a whole script before any window opens; the runner then steps it against the
// viewer, one event-loop step at a time, so that the window keeps drawing while an action waits.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/camera.h"
#include "core/compositing.h"

namespace isopoint {

/// One scripted action. Kinds and their arguments:
///   camera [view=NAME,]azimuth=DEG,elevation=DEG,distance=F[,panx=F,pany=F]  (keys as `render --camera`)
///   surface iso=V[,colour=#rrggbb][,opacity=A]  (adds a surface, as `render --surface`) | surface clear
///   iso V | gradient T | method NAME (a registry name) | size WxH
///   wait (until the frame is fully refined) | screenshot PATH (the refined frame)
///   capture PATH (the whole window with the panel, for documentation) | quit
struct ViewAction {
  enum class Kind { Camera, Iso, Gradient, Method, Size, Wait, Screenshot, Capture, Quit, Surface, ClearSurfaces } kind;
  int line = 0;            ///< 1-based line in the script, for messages
  CameraSpec camera;       ///< Camera: the spec with the given keys changed (others as before)
  std::string cameraText;  ///< Camera: the key=value text as written
  SurfaceLayer surface;    ///< Surface: the layer added
  double value = 0;        ///< Iso, Gradient
  std::string text;        ///< Method name, Screenshot and Capture path
  int width = 0, height = 0;  ///< Size
};

/// Parses a script; throws std::invalid_argument naming the file, the line and the reason for an
/// unknown action, an unknown method (with the registry's names) or a bad argument. `#` starts a
/// comment; blank lines are skipped.
[[nodiscard]] std::vector<ViewAction> parseViewScript(const std::string& text, const std::string& fileName);

/// Reads and parses a script file; throws std::runtime_error naming the file when it cannot be read.
[[nodiscard]] std::vector<ViewAction> loadViewScript(const std::string& path);

/// What a script drives: the viewer implements it. Setters may throw std::exception with the
/// reason (a method that does not render the scene, an unwritable screenshot); the runner then
/// stops and names the script's line.
class ScriptTarget {
 public:
  virtual ~ScriptTarget() = default;
  /// True when the frame on screen is the refined one for the current settings (nothing pending).
  [[nodiscard]] virtual bool frameRefined() const = 0;
  /// Writes the refined frame to `path`.
  virtual void screenshot(const std::string& path) = 0;
  /// Asks for the whole window (panel and HUD included) to be written at the end of the next drawn frame.
  virtual void captureWindow(const std::string& path) = 0;
  /// True while a requested capture has not been written yet.
  [[nodiscard]] virtual bool capturePending() const = 0;
  virtual void setCamera(const CameraSpec& view) = 0;
  /// Adds a surface to the composite (`surface iso=V,...`), or removes them all (`surface clear`).
  virtual void addSurface(const SurfaceLayer& layer) = 0;
  virtual void clearSurfaces() = 0;
  virtual void setIso(double iso) = 0;
  virtual void setGradient(double threshold) = 0;
  virtual void setMethod(const std::string& name) = 0;
  /// Asks the window manager for a window size (in window pixels).
  virtual void requestWindowSize(int width, int height) = 0;
  /// The window's size now, after handling pending window events.
  [[nodiscard]] virtual glm::ivec2 windowSize() = 0;
  /// Re-allocates the frame targets for the window's framebuffer as it is.
  virtual void adoptWindowSize() = 0;
  /// Ends the session.
  virtual void quit() = 0;
};

/// Steps a parsed script against a target. wait, screenshot and capture block until the frame is
/// refined; size waits up to 5 s for the window manager; the end of a script ends the session.
class ScriptRunner {
 public:
  /// How long a size action waits for the window manager before it goes on regardless.
  static constexpr std::chrono::milliseconds kWindowManagerPatience{5000};

  /// `fileName` names the script in failure messages.
  ScriptRunner(std::vector<ViewAction> actions, std::string fileName);
  /// Runs actions until one has to wait for a later step (or the script ends or fails).
  void step(ScriptTarget& target);
  /// True when no action is left to run (at once for an empty script).
  [[nodiscard]] bool done() const { return next_ >= actions_.size() || stopped_; }
  /// Empty, or "FILE:LINE: reason" for the action that failed (the session then exits 1).
  [[nodiscard]] const std::string& failure() const { return failure_; }

 private:
  /// Runs one action; false when it has to wait for a later step.
  bool run(const ViewAction& action, ScriptTarget& target);

  std::vector<ViewAction> actions_;
  std::string fileName_;
  std::size_t next_ = 0;
  bool stopped_ = false;
  bool captureRequested_ = false, sizeRequested_ = false;
  std::chrono::steady_clock::time_point sizeRequestedAt_;
  std::string failure_;
};

}  // namespace isopoint
