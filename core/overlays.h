// What exports can carry besides the surface: a colour bar of the value map with its range, and an
// orientation marker (the patient's R, A, S axes as the camera sees them). Drawn into RGBA8
// images (top row first) with a built-in 5x7 pixel font, so no font file is needed.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/camera.h"
#include "core/colour_maps.h"
#include "core/patient_space.h"

namespace isopoint {

/// An RGBA8 image to draw on.
struct Canvas {
  std::vector<std::uint8_t>& rgba;
  int width, height;
  void set(int x, int y, const glm::vec3& c) const;
};

/// Draws text (digits, '.', '-', '+', 'e', and the letters R A S L P I x y z) with its top left at
/// (x, y), each font pixel `scale` pixels wide; other characters are left blank.
void drawText(const Canvas& canvas, int x, int y, const std::string& text, const glm::vec3& colour, int scale);

/// The bar's geometry: a vertical strip near the right edge, the high end at the top.
struct ColourBarBox {
  int x0, y0, x1, y1;  ///< half-open pixel box
};
[[nodiscard]] ColourBarBox colourBarBox(int width, int height);

/// The map's colours from `range.y` (top) to `range.x` (bottom), the two ends written beside it.
void drawColourBar(const Canvas& canvas, ColourMapName map, const glm::dvec2& range);

/// Three axes from a point near the bottom left corner: R (red), A (green) and S (blue) of the
/// patient frame (x, y, z of the scene when `patient` is empty), each a line towards where that
/// direction points on screen with its letter at the tip; the axis nearest the viewer last.
void drawOrientationMarker(const Canvas& canvas, const Camera& camera, const std::optional<PatientFrame>& patient);

}  // namespace isopoint
