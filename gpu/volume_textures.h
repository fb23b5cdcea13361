// The volume on the GPU: one RGBA 3D texture, r = normalised value, gba = encoded gradient, at the
// chosen precision (u8 as in paper 001, f16, f32).
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/fields.h"
#include "core/grid.h"
#include "gpu/objects.h"
#include "gpu/program.h"

namespace isopoint::gpu {

enum class TexturePrecision { U8, F16, F32 };
/// Parses "u8" | "f16" | "f32"; throws std::invalid_argument otherwise.
[[nodiscard]] TexturePrecision parsePrecision(const std::string& s);
[[nodiscard]] const char* precisionName(TexturePrecision p);

/// How texels decode: value = valueMin + valueScale r; gradient = maxGradient (gba gradScale + gradBias).
struct VolumeEncoding {
  float valueMin = 0, valueScale = 1, gradScale = 1, gradBias = 0, maxGradient = 0;
};

/// A grid and its gradient uploaded as one 3D texture with linear filtering and edge clamping.
/// With giveBackValues the caller gives up grid.values: each slab's pages go back to the kernel
/// once no later slab's gradient reads them, so the upload's peak holds the texture and a slab,
/// not the texture and the whole grid (PssVolume::uploadGivesBackValues).
class VolumeTexture {
 public:
  VolumeTexture(const Grid& grid, GradientView gradient, double maxGradient, TexturePrecision precision,
                bool giveBackValues = false);
  [[nodiscard]] const Texture& texture() const { return texture_; }
  [[nodiscard]] const VolumeEncoding& encoding() const { return encoding_; }
  [[nodiscard]] std::size_t bytes() const { return bytes_; }
  /// Sets the grid geometry and the decoding uniforms every volume shader declares
  /// (uDims, uOrigin, uSpacing, uValueMin, uValueScale, uGradScale, uGradBias, uMaxGradient).
  void setUniforms(Program& program, const Grid& grid) const;
  /// The names setUniforms() sets, for a program's declared interface.
  static const std::vector<std::string>& uniformNames();

 private:
  Texture texture_;
  VolumeEncoding encoding_;
  std::size_t bytes_ = 0;
};

}  // namespace isopoint::gpu
