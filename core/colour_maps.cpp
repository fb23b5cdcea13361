#include "core/colour_maps.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace isopoint {

namespace {

glm::vec3 hex(std::uint32_t rgb) {
  return glm::vec3(float((rgb >> 16) & 0xff), float((rgb >> 8) & 0xff), float(rgb & 0xff)) / 255.0f;
}

// The maps' published values at equal steps (matplotlib's viridis and magma at nine steps;
// Moreland's cool-warm at seven).
constexpr std::array<std::uint32_t, 9> kViridis{0x440154, 0x472d7b, 0x3b528b, 0x2c728e, 0x21918c,
                                                0x28ae80, 0x5ec962, 0xaddc30, 0xfde725};
constexpr std::array<std::uint32_t, 9> kMagma{0x000004, 0x1c1044, 0x4f127b, 0x812581, 0xb5367a,
                                              0xe55064, 0xfb8761, 0xfec287, 0xfcfdbf};
constexpr std::array<std::uint32_t, 7> kCoolWarm{0x3b4cc0, 0x7396f5, 0xb0cbfc, 0xdddcdc, 0xf6bfa6, 0xea7b60, 0xb40426};
// A qualitative palette of 12 hues, bright enough to read under shading.
constexpr std::array<std::uint32_t, 12> kLabels{0xe6194b, 0x3cb44b, 0x4363d8, 0xffe119, 0xf58231, 0x911eb4,
                                                0x42d4f4, 0xf032e6, 0xbfef45, 0xfabed4, 0x469990, 0xdcbeff};

template <std::size_t N>
glm::vec3 knots(const std::array<std::uint32_t, N>& k, double t) {
  const double x = (std::isnan(t) ? 0.0 : std::clamp(t, 0.0, 1.0)) * double(N - 1);
  const std::size_t i = std::min(std::size_t(x), N - 2);
  return glm::mix(hex(k[i]), hex(k[i + 1]), float(x - double(i)));
}

struct Named {
  ColourMapName map;
  const char* name;
};
constexpr Named kNames[] = {{ColourMapName::Viridis, "viridis"},
                            {ColourMapName::Magma, "magma"},
                            {ColourMapName::Gray, "gray"},
                            {ColourMapName::CoolWarm, "coolwarm"}};

}  // namespace

std::optional<ColourMapName> parseColourMapName(const std::string& name) {
  for (const Named& n : kNames)
    if (name == n.name) return n.map;
  if (name == "grey") return ColourMapName::Gray;
  return std::nullopt;
}

const char* colourMapName(ColourMapName map) {
  for (const Named& n : kNames)
    if (n.map == map) return n.name;
  return "viridis";
}

glm::vec3 colourMapAt(ColourMapName map, double t) {
  switch (map) {
    case ColourMapName::Magma: return knots(kMagma, t);
    case ColourMapName::Gray: {
      const float g = float(std::isnan(t) ? 0.0 : std::clamp(t, 0.0, 1.0));
      return glm::vec3(g);
    }
    case ColourMapName::CoolWarm: return knots(kCoolWarm, t);
    case ColourMapName::Viridis: break;
  }
  return knots(kViridis, t);
}

glm::vec3 LabelPalette::colour(std::int64_t label) const {
  if (auto it = table_.find(label); it != table_.end()) return it->second.rgb;
  const std::int64_t m = ((label % 12) + 12) % 12;
  return hex(kLabels[std::size_t(m)]);
}

}  // namespace isopoint
