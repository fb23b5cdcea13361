// The volume on the GPU: one RGBA 3D texture, r = normalised value, gba = encoded gradient, at the
// chosen precision (u8 as in paper 001, f16, f32).
#pragma once

#include <string>
#include <utility>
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

/// What a texel holds: the value and the Sobel gradient (RGBA: the slice passes, whose lattice
/// reads the gradient at every voxel it projects with), or the value alone (R: the cell scheme and
/// the ray caster, which read the gradient at a hit only and compute it there from the 4^3 values
/// around it, volume_texture.glsl; a quarter of the RGBA texture's memory).
enum class TextureLayout { ValueAndGradient, ValueOnly };

/// A grid and its gradient uploaded as one 3D texture with linear filtering and edge clamping.
/// With giveBackValues the caller gives up grid.values: each slab's pages go back to the kernel
/// once no later slab's gradient reads them, so the upload's peak holds the texture and a slab,
/// not the texture and the whole grid (PssVolume::uploadGivesBackValues).
class VolumeTexture {
 public:
  VolumeTexture(const Grid& grid, GradientView gradient, double maxGradient, TexturePrecision precision,
                bool giveBackValues = false, TextureLayout layout = TextureLayout::ValueAndGradient);
  [[nodiscard]] TextureLayout layout() const { return layout_; }
  /// The #defines a program reading this layout compiles with (VOLUME_VALUES_ONLY).
  [[nodiscard]] static std::vector<std::pair<std::string, std::string>> shaderDefines(TextureLayout layout);
  /// Bytes a voxel of the texture.
  [[nodiscard]] static std::size_t texelBytes(TexturePrecision precision, TextureLayout layout);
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
  TextureLayout layout_ = TextureLayout::ValueAndGradient;
};

}  // namespace isopoint::gpu
