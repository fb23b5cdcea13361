#include "app/view_camera.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace isopoint {

void CameraController::orbit(double dx, double dy) {
  spec_.azimuthDeg = std::fmod(spec_.azimuthDeg - kOrbitDegPerPixel * dx, 360.0);
  spec_.elevationDeg = std::clamp(spec_.elevationDeg + kOrbitDegPerPixel * dy, -kMaxElevationDeg, kMaxElevationDeg);
}

void CameraController::pan(double dx, double dy, int windowHeight) {
  // The framed height at the look-at depth is 2 d tan(fov / 2) bounding radii (core/camera.cpp).
  const double radiiPerPixel =
      2.0 * spec_.distance * std::tan(0.5 * spec_.fovDeg * M_PI / 180.0) / std::max(windowHeight, 1);
  spec_.panX -= dx * radiiPerPixel;
  spec_.panY += dy * radiiPerPixel;
}

void CameraController::zoom(double steps) {
  spec_.distance = std::clamp(spec_.distance * std::pow(kZoomPerStep, steps), kMinDistance, kMaxDistance);
}

void CameraController::setView(const CameraSpec& view) {
  if (view.view != ViewPreset::Auto) spec_.view = view.view;
  // A named view's angles not given look along its axis; the orbit's keep their defaults.
  const bool named = spec_.view != ViewPreset::Auto && spec_.view != ViewPreset::Orbit;
  spec_.azimuthDeg = view.azimuthGiven || !named ? view.azimuthDeg : 0.0;
  spec_.elevationDeg = view.elevationGiven || !named ? view.elevationDeg : 0.0;
  spec_.azimuthGiven = spec_.elevationGiven = true;
  if (view.fitDistance) {  // no distance named: the framing the scene opened with
    spec_.distance = initial_.distance;
    spec_.panX = initial_.panX;
    spec_.panY = initial_.panY;
  } else {
    spec_.distance = view.distance;
    spec_.panX = view.panX;
    spec_.panY = view.panY;
  }
}

void CameraController::reframe(const CameraSpec& framed) {
  const bool untouched = sameView(spec_, initial_);
  initial_ = framed;
  if (untouched) spec_ = framed;
}

bool CameraController::sameView(const CameraSpec& a, const CameraSpec& b) {
  return a.view == b.view && a.azimuthDeg == b.azimuthDeg && a.elevationDeg == b.elevationDeg && a.distance == b.distance &&
         a.panX == b.panX && a.panY == b.panY;
}

void CameraController::lookFrom(ViewPreset view) {
  spec_.view = view;
  spec_.azimuthDeg = spec_.elevationDeg = 0;
  spec_.azimuthGiven = spec_.elevationGiven = true;
  spec_.distance = initial_.distance;
  spec_.fitDistance = initial_.fitDistance;
  spec_.panX = initial_.panX;
  spec_.panY = initial_.panY;
}

bool CameraController::apply(const PointerInput& in) {
  bool moved = false;
  const bool dragged = in.dx != 0 || in.dy != 0;
  if ((in.middle || (in.left && in.shift)) && dragged) {
    pan(in.dx, in.dy, in.windowHeight);
    moved = true;
  } else if (in.left && dragged) {
    orbit(in.dx, in.dy);
    moved = true;
  }
  if (in.scroll != 0) {
    zoom(in.scroll);
    moved = true;
  }
  return moved;
}

std::string CameraController::text() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "azimuth=%.1f,elevation=%.1f,distance=%.3f", spec_.azimuthDeg, spec_.elevationDeg,
                spec_.distance);
  std::string s = buf;
  if (spec_.view != ViewPreset::Auto && spec_.view != ViewPreset::Orbit) s = "view=" + std::string(viewPresetName(spec_.view)) + "," + s;
  if (spec_.panX != 0 || spec_.panY != 0) {
    std::snprintf(buf, sizeof buf, ",panx=%.3f,pany=%.3f", spec_.panX, spec_.panY);
    s += buf;
  }
  return s;
}

}  // namespace isopoint
