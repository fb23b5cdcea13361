#include "core/overlays.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

namespace isopoint {

namespace {

struct Glyph {
  char c;
  std::array<std::uint8_t, 7> rows;  // 5 bits a row, the leftmost pixel in bit 4
};

constexpr Glyph kFont[] = {
    {'0', {0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e}}, {'1', {0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e}},
    {'2', {0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f}}, {'3', {0x1e, 0x01, 0x01, 0x0e, 0x01, 0x01, 0x1e}},
    {'4', {0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02}}, {'5', {0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e}},
    {'6', {0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e}}, {'7', {0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e}}, {'9', {0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c}},
    {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c}}, {'-', {0x00, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x00}},
    {'+', {0x00, 0x04, 0x04, 0x1f, 0x04, 0x04, 0x00}}, {'e', {0x00, 0x00, 0x0e, 0x11, 0x1f, 0x10, 0x0e}},
    {'R', {0x1e, 0x11, 0x11, 0x1e, 0x14, 0x12, 0x11}}, {'A', {0x0e, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11}},
    {'S', {0x0f, 0x10, 0x10, 0x0e, 0x01, 0x01, 0x1e}}, {'L', {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1f}},
    {'P', {0x1e, 0x11, 0x11, 0x1e, 0x10, 0x10, 0x10}}, {'I', {0x0e, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e}},
    {'x', {0x00, 0x00, 0x11, 0x0a, 0x04, 0x0a, 0x11}}, {'y', {0x00, 0x11, 0x11, 0x0f, 0x01, 0x11, 0x0e}},
    {'z', {0x00, 0x00, 0x1f, 0x02, 0x04, 0x08, 0x1f}},
};

const Glyph* glyph(char c) {
  for (const Glyph& g : kFont)
    if (g.c == c) return &g;
  return nullptr;
}

const glm::vec3 kLabelColour{0.92f, 0.92f, 0.92f};

int fontScale(int height) { return std::max(1, height / 256); }

// A line of the given width in pixels (a square brush stepped along it).
void drawLine(const Canvas& canvas, glm::dvec2 a, glm::dvec2 b, const glm::vec3& colour, int width) {
  const int steps = std::max(1, int(std::ceil(glm::length(b - a))));
  for (int s = 0; s <= steps; ++s) {
    const glm::dvec2 p = glm::mix(a, b, double(s) / steps);
    for (int dy = 0; dy < width; ++dy)
      for (int dx = 0; dx < width; ++dx) canvas.set(int(std::lround(p.x)) + dx - width / 2, int(std::lround(p.y)) + dy - width / 2, colour);
  }
}

std::string formatValue(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

}  // namespace

void Canvas::set(int x, int y, const glm::vec3& c) const {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  std::uint8_t* p = &rgba[(std::size_t(y) * width + x) * 4];
  for (int a = 0; a < 3; ++a) p[a] = std::uint8_t(std::lround(std::clamp(c[a], 0.0f, 1.0f) * 255.0f));
  p[3] = 255;
}

void drawText(const Canvas& canvas, int x, int y, const std::string& text, const glm::vec3& colour, int scale) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    const Glyph* g = glyph(text[i]);
    const int left = x + int(i) * 6 * scale;
    if (!g) continue;
    for (int row = 0; row < 7; ++row)
      for (int col = 0; col < 5; ++col)
        if (g->rows[row] >> (4 - col) & 1)
          for (int sy = 0; sy < scale; ++sy)
            for (int sx = 0; sx < scale; ++sx) canvas.set(left + col * scale + sx, y + row * scale + sy, colour);
  }
}

ColourBarBox colourBarBox(int width, int height) {
  const int barWidth = std::max(4, width / 40), margin = std::max(4, width / 32);
  return {width - margin - barWidth, height / 5, width - margin, height - height / 5};
}

void drawColourBar(const Canvas& canvas, ColourMapName map, const glm::dvec2& range) {
  const ColourBarBox b = colourBarBox(canvas.width, canvas.height);
  const int rows = std::max(1, b.y1 - b.y0 - 1);
  for (int y = b.y0; y < b.y1; ++y) {
    const glm::vec3 c = colourMapAt(map, 1.0 - double(y - b.y0) / rows);
    for (int x = b.x0; x < b.x1; ++x) canvas.set(x, y, c);
  }
  const int scale = fontScale(canvas.height);
  const std::string hi = formatValue(range.y), lo = formatValue(range.x);
  const int gap = 3 * scale;
  drawText(canvas, b.x0 - gap - int(hi.size()) * 6 * scale, b.y0, hi, kLabelColour, scale);
  drawText(canvas, b.x0 - gap - int(lo.size()) * 6 * scale, b.y1 - 7 * scale, lo, kLabelColour, scale);
}

void drawOrientationMarker(const Canvas& canvas, const Camera& camera, const std::optional<PatientFrame>& patient) {
  const int scale = fontScale(canvas.height);
  const double radius = std::max(12.0, canvas.height / 12.0);
  const glm::dvec2 centre(radius + 14.0 * scale, canvas.height - radius - 14.0 * scale);
  struct Axis {
    glm::dvec3 dir;
    const char* label;
    glm::vec3 colour;
  };
  std::array<Axis, 3> axes{{{{1, 0, 0}, patient ? "R" : "x", {0.90f, 0.25f, 0.20f}},
                            {{0, 1, 0}, patient ? "A" : "y", {0.30f, 0.80f, 0.30f}},
                            {{0, 0, 1}, patient ? "S" : "z", {0.30f, 0.50f, 0.95f}}}};
  for (Axis& a : axes)
    if (patient) a.dir = glm::transpose(patient->rotation) * a.dir;  // patient axis -> the scene's
  // The axis pointing furthest away is drawn first, so nearer ones cross over it.
  std::sort(axes.begin(), axes.end(), [&](const Axis& a, const Axis& b) {
    return glm::dot(a.dir, camera.forward()) > glm::dot(b.dir, camera.forward());
  });
  for (const Axis& a : axes) {
    const glm::dvec2 tip = centre + radius * glm::dvec2(glm::dot(a.dir, camera.right()), -glm::dot(a.dir, camera.up()));
    drawLine(canvas, centre, tip, a.colour, std::max(2, scale + 1));
    const glm::dvec2 at = centre + (radius + 7.0 * scale) * glm::dvec2(glm::dot(a.dir, camera.right()), -glm::dot(a.dir, camera.up()));
    drawText(canvas, int(std::lround(at.x)) - 2 * scale, int(std::lround(at.y)) - 3 * scale, a.label, a.colour, scale);
  }
}

}  // namespace isopoint
