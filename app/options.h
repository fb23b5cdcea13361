// Parsers for the CLI's compound option values; each throws std::invalid_argument with the text.
#pragma once

#include <string>

#include <glm/glm.hpp>

#include "core/camera.h"
#include "core/compositing.h"
#include "volumes/source.h"

namespace isopoint {

/// "X,Y,Z" of positive integers.
[[nodiscard]] glm::ivec3 parseDims(const std::string& text);
/// "a,b,c" of positive numbers.
[[nodiscard]] glm::dvec3 parseSpacing(const std::string& text);
/// "LO,HI" with LO < HI.
[[nodiscard]] glm::dvec2 parseRange(const std::string& text);
/// "WxH" of positive integers up to 16384.
[[nodiscard]] glm::ivec2 parseSize(const std::string& text);
/// "AZ,EL" in degrees (--light).
[[nodiscard]] glm::dvec2 parseLight(const std::string& text);
/// "x0,y0,z0,x1,y1,z1": a half-open voxel box (x0 < x1 ...); bounds against the grid are checked
/// when the volume's dims are known.
[[nodiscard]] VoxelBox parseCrop(const std::string& text);

/// "iso=V[,colour=#rrggbb][,opacity=A]" (--surface; "color" is accepted too).
[[nodiscard]] SurfaceLayer parseSurface(const std::string& text);

/// "#rrggbb" or "rrggbb" -> linear 0..1 components.
[[nodiscard]] glm::vec3 parseHexColour(const std::string& text);

/// "azimuth=DEG,elevation=DEG,distance=F" (any subset, any order) applied over `camera`.
void parseCamera(const std::string& text, CameraSpec& camera);

}  // namespace isopoint
