// The viewer's orbit camera, driven by the pointer: left drag orbits, middle (or shift + left)
// drag pans, the wheel zooms. It edits the CameraSpec that `render --camera` takes, so the view
// on screen is always one command line away.
#pragma once

#include <string>

#include "core/camera.h"

namespace isopoint {

/// The pointer during one step of the event loop: its movement since the last step (window
/// pixels, y down), the buttons held and the wheel steps.
struct PointerInput {
  double dx = 0, dy = 0;
  bool left = false, middle = false, shift = false;
  double scroll = 0;      ///< wheel steps, positive away from the user
  int windowHeight = 1;   ///< window pixels, which pan scales with
};

class CameraController {
 public:
  /// Degrees of azimuth and elevation per pixel of drag.
  static constexpr double kOrbitDegPerPixel = 0.4;
  /// Elevation stops short of the poles, where the view's up vector would flip.
  static constexpr double kMaxElevationDeg = 89.0;
  /// Each wheel step away from the user brings the eye this factor closer.
  static constexpr double kZoomPerStep = 0.9;
  /// Eye distance limits in bounding radii: just outside the bounding sphere, and far.
  static constexpr double kMinDistance = 1.05, kMaxDistance = 50.0;

  /// Starts at `initial`, which reset() returns to.
  explicit CameraController(const CameraSpec& initial) : initial_(initial), spec_(initial) {}

  /// A drag of (dx, dy) pixels: azimuth turns by -0.4 deg per pixel right, elevation by +0.4 deg per
  /// pixel down, clamped to +-89 deg.
  void orbit(double dx, double dy);
  /// A drag of (dx, dy) pixels: the scene follows the pointer at the look-at depth (a drag across
  /// the window height moves the look-at point by the framed height).
  void pan(double dx, double dy, int windowHeight);
  /// Wheel steps: the distance scales by 0.9 per step, within [1.05, 50] bounding radii.
  void zoom(double steps);
  /// Back to the initial view.
  void reset() { spec_ = initial_; }
  /// A scene was opened: its resolved view (the named view and the fitted distance filled in)
  /// becomes the initial one and the current one.
  void adopt(const CameraSpec& resolved) { initial_ = spec_ = resolved; }
  /// The window changed size: the framing for it becomes the initial view, and the current one
  /// when the user had not moved away from the initial view.
  void reframe(const CameraSpec& framed);
  /// Looks along an anatomical axis (the keys 1-6): the view's angles zeroed, the initial framing.
  void lookFrom(ViewPreset view);
  /// Takes another view's angles, distance and pan (a script's camera); the field of view and
  /// the projection stay as the command line set them. A named view (view=left) looks along its
  /// axis unless angles are given; without a distance the initial framing's distance and pan hold.
  void setView(const CameraSpec& view);
  /// Applies one step of pointer input (pan wins over orbit when both apply); true when the view moved.
  bool apply(const PointerInput& input);

  [[nodiscard]] const CameraSpec& spec() const { return spec_; }
  /// The `--camera` text that reproduces this view: azimuth, elevation, distance, and the pan when set.
  [[nodiscard]] std::string text() const;

 private:
  static bool sameView(const CameraSpec& a, const CameraSpec& b);
  CameraSpec initial_, spec_;
};

}  // namespace isopoint
