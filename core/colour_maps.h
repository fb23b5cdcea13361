// Colour maps for colour by value, and label palettes for integer volumes (segmentations).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace isopoint {

/// viridis and magma (matplotlib's perceptually uniform maps), gray, and coolwarm (Moreland's
/// diverging map, its white at the middle of the range).
enum class ColourMapName { Viridis, Magma, Gray, CoolWarm };

[[nodiscard]] std::optional<ColourMapName> parseColourMapName(const std::string& name);
[[nodiscard]] const char* colourMapName(ColourMapName map);

/// The map's colour at t in [0, 1] (clamped; NaN gives the map's low end): linear between its
/// knots, which are the published maps' values at nine (coolwarm: seven) equal steps.
[[nodiscard]] glm::vec3 colourMapAt(ColourMapName map, double t);

/// A label's colour and name (a FreeSurfer / 3D Slicer colour table row).
struct LabelColour {
  std::string name;
  glm::vec3 rgb{1.0f};
};

/// Colours of the labels of an integer volume: the table's rows, and a default palette for labels
/// the table does not name (and for every label without a table). Label 0 is the background.
class LabelPalette {
 public:
  LabelPalette() = default;
  explicit LabelPalette(std::map<std::int64_t, LabelColour> table) : table_(std::move(table)) {}
  /// The table's colour, else the default palette's (12 distinct hues, by label modulo 12).
  [[nodiscard]] glm::vec3 colour(std::int64_t label) const;
  [[nodiscard]] std::size_t size() const { return table_.size(); }

 private:
  std::map<std::int64_t, LabelColour> table_;
};

}  // namespace isopoint
