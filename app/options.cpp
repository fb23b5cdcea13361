#include "app/options.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace isopoint {

namespace {

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, sep)) out.push_back(item);
  if (!text.empty() && text.back() == sep) out.emplace_back();
  return out;
}

double number(const std::string& s, const std::string& what) {
  char* end = nullptr;
  double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || !std::isfinite(v)) throw std::invalid_argument(what + ": '" + s + "' is not a number");
  return v;
}

}  // namespace

glm::ivec3 parseDims(const std::string& text) {
  auto parts = split(text, ',');
  if (parts.size() != 3) throw std::invalid_argument("--dims expects X,Y,Z, got '" + text + "'");
  glm::ivec3 d;
  for (int a = 0; a < 3; ++a) {
    double v = number(parts[a], "--dims");
    if (v < 1 || v != std::floor(v) || v > 65536) throw std::invalid_argument("--dims: '" + parts[a] + "' is not a positive integer");
    d[a] = int(v);
  }
  return d;
}

glm::dvec3 parseSpacing(const std::string& text) {
  auto parts = split(text, ',');
  if (parts.size() != 3) throw std::invalid_argument("--spacing expects a,b,c, got '" + text + "'");
  glm::dvec3 s;
  for (int a = 0; a < 3; ++a) {
    s[a] = number(parts[a], "--spacing");
    if (!(s[a] > 0)) throw std::invalid_argument("--spacing: '" + parts[a] + "' must be positive");
  }
  return s;
}

glm::dvec2 parseRange(const std::string& text) {
  auto parts = split(text, ',');
  if (parts.size() != 2) throw std::invalid_argument("--range expects LO,HI, got '" + text + "'");
  glm::dvec2 r(number(parts[0], "--range"), number(parts[1], "--range"));
  if (!(r.x < r.y)) throw std::invalid_argument("--range: LO must be below HI");
  return r;
}

glm::dvec2 parseLight(const std::string& text) {
  auto parts = split(text, ',');
  if (parts.size() != 2) throw std::invalid_argument("--light expects AZ,EL in degrees, got '" + text + "'");
  return {number(parts[0], "--light"), number(parts[1], "--light")};
}

glm::ivec2 parseSize(const std::string& text) {
  auto parts = split(text, 'x');
  if (parts.size() != 2) throw std::invalid_argument("--size expects WxH, got '" + text + "'");
  glm::ivec2 s;
  for (int a = 0; a < 2; ++a) {
    double v = number(parts[a], "--size");
    if (v < 1 || v > 16384 || v != std::floor(v)) throw std::invalid_argument("--size: '" + parts[a] + "' must be an integer in [1, 16384]");
    s[a] = int(v);
  }
  return s;
}

VoxelBox parseCrop(const std::string& text) {
  auto parts = split(text, ',');
  if (parts.size() != 6) throw std::invalid_argument("--crop expects x0,y0,z0,x1,y1,z1 (half-open voxel box), got '" + text + "'");
  int v[6];
  for (int a = 0; a < 6; ++a) {
    double d = number(parts[a], "--crop");
    if (d < 0 || d != std::floor(d) || d > double(1 << 20)) throw std::invalid_argument("--crop: '" + parts[a] + "' is not a voxel index");
    v[a] = int(d);
  }
  VoxelBox box{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
  for (int a = 0; a < 3; ++a)
    if (box.lo[a] >= box.hi[a]) throw std::invalid_argument("--crop: each x0 must be below x1 (half-open box), got '" + text + "'");
  return box;
}

glm::vec3 parseHexColour(const std::string& text) {
  std::string hex = !text.empty() && text[0] == '#' ? text.substr(1) : text;
  if (hex.size() != 6 || hex.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos)
    throw std::invalid_argument("colour '" + text + "' is not #rrggbb");
  const unsigned long v = std::stoul(hex, nullptr, 16);
  return glm::vec3(float((v >> 16) & 0xff), float((v >> 8) & 0xff), float(v & 0xff)) / 255.0f;
}

SurfaceLayer parseSurface(const std::string& text) {
  SurfaceLayer layer;
  bool iso = false;
  for (const std::string& item : split(text, ',')) {
    auto eq = item.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("--surface expects key=value items, got '" + item + "'");
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    if (key == "iso") layer.iso = number(value, "--surface iso"), iso = true;
    else if (key == "colour" || key == "color") layer.colour = parseHexColour(value);
    else if (key == "opacity") {
      layer.opacity = number(value, "--surface opacity");
      if (!(layer.opacity >= 0 && layer.opacity <= 1)) throw std::invalid_argument("--surface opacity must lie in [0, 1], got '" + value + "'");
    } else
      throw std::invalid_argument("--surface: unknown key '" + key + "' (iso, colour, opacity)");
  }
  if (!iso) throw std::invalid_argument("--surface needs iso=V, got '" + text + "'");
  return layer;
}

void parseCamera(const std::string& text, CameraSpec& camera) {
  for (const std::string& item : split(text, ',')) {
    auto eq = item.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("--camera expects key=value items, got '" + item + "'");
    std::string key = item.substr(0, eq);
    if (key == "view") {
      const auto view = parseViewPreset(item.substr(eq + 1));
      if (!view) throw std::invalid_argument("--camera view: '" + item.substr(eq + 1) + "' is not a view (anterior, posterior, left, right, superior, inferior, orbit, auto)");
      camera.view = *view;
      continue;
    }
    double v = number(item.substr(eq + 1), "--camera " + key);
    if (key == "azimuth") camera.azimuthDeg = v, camera.azimuthGiven = true;
    else if (key == "elevation") camera.elevationDeg = v, camera.elevationGiven = true;
    else if (key == "distance") {
      if (!(v > 0)) throw std::invalid_argument("--camera distance must be positive");
      camera.distance = v;
      camera.fitDistance = false;
    } else if (key == "panx") camera.panX = v;
    else if (key == "pany") camera.panY = v;
    else throw std::invalid_argument("--camera: unknown key '" + key + "' (view, azimuth, elevation, distance, panx, pany)");
  }
}

}  // namespace isopoint
