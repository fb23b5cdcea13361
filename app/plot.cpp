#include "app/plot.h"

#include "app/image_output.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

namespace isopoint {

namespace {

struct Canvas {
  int w, h;
  std::vector<float> rgb;
  Canvas(int width, int height) : w(width), h(height), rgb(std::size_t(width) * height * 3, 1.0f) {}
  void dot(int x, int y, const float* c) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    std::copy(c, c + 3, &rgb[(std::size_t(y) * w + x) * 3]);
  }
  void line(int x0, int y0, int x1, int y1, const float* c) {
    int n = std::max(std::abs(x1 - x0), std::abs(y1 - y0));
    for (int i = 0; i <= n; ++i) dot(x0 + (x1 - x0) * i / std::max(n, 1), y0 + (y1 - y0) * i / std::max(n, 1), c);
  }
  // Marker shapes: 0 disc, 1 square, 2 triangle, 3 cross, 4 diamond, 5 ring, 6 plus, 7 hollow square.
  void marker(int cx, int cy, int shape, const float* c) {
    const int r = 6;
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx) {
        bool on = false;
        double d = std::hypot(dx, dy);
        switch (shape % 8) {
          case 0: on = d <= r; break;
          case 1: on = std::abs(dx) <= r - 1 && std::abs(dy) <= r - 1; break;
          case 2: on = dy >= -r && dy <= r && std::abs(dx) <= (dy + r) / 2; break;
          case 3: on = std::abs(dx - dy) <= 1 || std::abs(dx + dy) <= 1; break;
          case 4: on = std::abs(dx) + std::abs(dy) <= r; break;
          case 5: on = d <= r && d >= r - 2; break;
          case 6: on = std::abs(dx) <= 1 || std::abs(dy) <= 1; break;
          case 7: on = std::max(std::abs(dx), std::abs(dy)) >= r - 2 && std::max(std::abs(dx), std::abs(dy)) <= r; break;
        }
        if (on) dot(cx + dx, cy + dy, c);
      }
  }
};

const float kColours[][3] = {{0.12f, 0.47f, 0.71f}, {1.0f, 0.5f, 0.05f}, {0.17f, 0.63f, 0.17f}, {0.84f, 0.15f, 0.16f},
                             {0.58f, 0.4f, 0.74f},  {0.55f, 0.34f, 0.29f}, {0.89f, 0.47f, 0.76f}, {0.5f, 0.5f, 0.5f},
                             {0.74f, 0.74f, 0.13f}, {0.09f, 0.75f, 0.81f}};

std::string fontPath() {
  for (const char* p : {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf"})
    if (std::filesystem::exists(p)) return p;
  return {};
}

}  // namespace

void writeScatterPlot(const std::string& path, const PlotSpec& spec, const std::vector<PlotPoint>& points) {
  Canvas cv(spec.width, spec.height);
  const int left = 90, right = 250, top = 70, bottom = 70;
  const int pw = spec.width - left - right, ph = spec.height - top - bottom;
  double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
  for (const PlotPoint& p : points) {
    if (!(p.x > 0 && p.y > 0) || !std::isfinite(p.x) || !std::isfinite(p.y)) continue;
    xmin = std::min(xmin, std::log10(p.x));
    xmax = std::max(xmax, std::log10(p.x));
    ymin = std::min(ymin, std::log10(p.y));
    ymax = std::max(ymax, std::log10(p.y));
  }
  if (!(xmin <= xmax)) xmin = 0, xmax = 1, ymin = -2, ymax = 0;
  xmin = std::floor(xmin), xmax = std::max(std::ceil(xmax), xmin + 1);
  ymin = std::floor(ymin), ymax = std::max(std::ceil(ymax), ymin + 1);
  auto px = [&](double x) { return left + int(std::lround((std::log10(x) - xmin) / (xmax - xmin) * pw)); };
  auto py = [&](double y) { return top + ph - int(std::lround((std::log10(y) - ymin) / (ymax - ymin) * ph)); };
  const float black[3] = {0, 0, 0}, grey[3] = {0.85f, 0.85f, 0.85f};
  // Grid at every decade and at 2x and 5x, frame.
  for (double e = xmin; e < xmax + 0.5; e += 1)
    for (double m : {1.0, 2.0, 5.0}) {
      double v = m * std::pow(10.0, e);
      if (std::log10(v) > xmax + 1e-9) continue;
      cv.line(px(v), top, px(v), top + ph, grey);
    }
  for (double e = ymin; e < ymax + 0.5; e += 1)
    for (double m : {1.0, 2.0, 5.0}) {
      double v = m * std::pow(10.0, e);
      if (std::log10(v) > ymax + 1e-9) continue;
      cv.line(left, py(v), left + pw, py(v), grey);
    }
  cv.line(left, top, left, top + ph, black);
  cv.line(left, top + ph, left + pw, top + ph, black);
  cv.line(left + pw, top, left + pw, top + ph, black);
  cv.line(left, top, left + pw, top, black);
  for (const PlotPoint& p : points) {
    if (!(p.x > 0 && p.y > 0) || !std::isfinite(p.x) || !std::isfinite(p.y)) continue;
    cv.marker(px(p.x), py(p.y), p.series, kColours[p.series % 10]);
  }
  for (std::size_t s = 0; s < spec.series.size(); ++s)
    cv.marker(left + pw + 25, top + 20 + int(s) * 24, int(s), kColours[s % 10]);

  OIIO::ImageSpec is(spec.width, spec.height, 3, OIIO::TypeDesc::FLOAT);
  OIIO::ImageBuf buf(is, cv.rgb.data());
  OIIO::ImageBuf image(is);
  image.copy_pixels(buf);
  std::string font = fontPath();
  if (!font.empty()) {
    const float ink[3] = {0, 0, 0};
    auto text = [&](int x, int y, const std::string& t, int size) {
      OIIO::ImageBufAlgo::render_text(image, x, y, t, size, font, ink);
    };
    text(left, 28, spec.title, 20);
    text(left + pw / 2 - 80, spec.height - 20, spec.xLabel, 16);
    text(10, top - 14, spec.yLabel, 16);
    for (double e = xmin; e < xmax + 0.5; e += 1) {
      char b[32];
      std::snprintf(b, sizeof b, "%g", std::pow(10.0, e));
      text(px(std::pow(10.0, e)) - 10, top + ph + 22, b, 14);
    }
    for (double e = ymin; e < ymax + 0.5; e += 1) {
      char b[32];
      std::snprintf(b, sizeof b, "%g", std::pow(10.0, e));
      text(18, py(std::pow(10.0, e)) + 5, b, 14);
    }
    for (std::size_t s = 0; s < spec.series.size(); ++s) text(left + pw + 40, top + 26 + int(s) * 24, spec.series[s], 15);
  }
  std::string tmp = temporarySiblingPath(path);
  if (!image.write(tmp, OIIO::TypeDesc::UINT8)) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error(path + ": cannot write plot (" + image.geterror() + ")");
  }
  commitTemporary(tmp, path);
}

}  // namespace isopoint
