#include "gpu/volume_textures.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include <glm/gtc/packing.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/huge_pages.h"

namespace isopoint::gpu {

TexturePrecision parsePrecision(const std::string& s) {
  if (s == "u8") return TexturePrecision::U8;
  if (s == "f16") return TexturePrecision::F16;
  if (s == "f32") return TexturePrecision::F32;
  throw std::invalid_argument("unknown precision '" + s + "' (expected u8, f16 or f32)");
}

const char* precisionName(TexturePrecision p) {
  return p == TexturePrecision::U8 ? "u8" : p == TexturePrecision::F16 ? "f16" : "f32";
}

std::size_t VolumeTexture::texelBytes(TexturePrecision precision, TextureLayout layout) {
  const std::size_t channel = precision == TexturePrecision::U8 ? 1 : precision == TexturePrecision::F16 ? 2 : 4;
  return layout == TextureLayout::ValueOnly ? channel : 4 * channel;
}

std::vector<std::pair<std::string, std::string>> VolumeTexture::shaderDefines(TextureLayout layout) {
  if (layout == TextureLayout::ValueOnly) return {{"VOLUME_VALUES_ONLY", "1"}};
  return {};
}

VolumeTexture::VolumeTexture(const Grid& grid, GradientView gradient, double maxGradient,
                             TexturePrecision precision, bool giveBackValues, TextureLayout layout)
    : layout_(layout) {
  GLint maxSize = 0;
  glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &maxSize);
  if (grid.dims.x > maxSize || grid.dims.y > maxSize || grid.dims.z > maxSize)
    throw std::runtime_error("volume is larger than GL_MAX_3D_TEXTURE_SIZE (" + std::to_string(maxSize) + ")");
  auto [lo, hi] = finiteRange(grid.values);
  encoding_.valueMin = float(lo);
  encoding_.valueScale = float(hi > lo ? hi - lo : 1.0);
  encoding_.maxGradient = float(maxGradient);
  const bool unorm = precision == TexturePrecision::U8;
  const bool valuesOnly = layout == TextureLayout::ValueOnly;
  encoding_.gradScale = unorm ? 2.0f : 1.0f;
  encoding_.gradBias = unorm ? -1.0f : 0.0f;
  const float invValue = 1.0f / encoding_.valueScale;
  const float invGrad = maxGradient > 0 ? float(1.0 / maxGradient) : 0.0f;
  const GLenum internal = valuesOnly ? (precision == TexturePrecision::U8 ? GL_R8 : precision == TexturePrecision::F16 ? GL_R16F : GL_R32F)
                                     : (precision == TexturePrecision::U8 ? GL_RGBA8 : precision == TexturePrecision::F16 ? GL_RGBA16F : GL_RGBA32F);
  const std::size_t texel = texelBytes(precision, layout);
  bytes_ = grid.voxelCount() * texel;
  // The storage is allocated and zeroed at once (llvmpipe holds it in host memory): the peak.
  if (giveBackValues) trimHeap();
  texture_ = Texture::create(GL_TEXTURE_3D);
  GLuint t = texture_.id();
  glTextureStorage3D(t, 1, internal, grid.dims.x, grid.dims.y, grid.dims.z);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  // Encoded in parallel, in the texture's own format (no conversion inside the driver), one slab
  // of z-slices at a time: the staging memory is a slab (~16 MB texels and their gradient), not a
  // copy of the volume.
  const std::size_t sliceVoxels = std::size_t(grid.dims.x) * grid.dims.y;
  const int slabSlices = std::max(1, int((std::size_t(16) << 20) / std::max<std::size_t>(1, sliceVoxels * texel)));
  std::vector<unsigned char> slab(std::size_t(std::min(slabSlices, grid.dims.z)) * sliceVoxels * texel);
  std::vector<glm::vec3> gradients(valuesOnly ? 0 : std::size_t(std::min(slabSlices, grid.dims.z)) * sliceVoxels);
  for (int z0 = 0; z0 < grid.dims.z; z0 += slabSlices) {
    const int slices = std::min(slabSlices, grid.dims.z - z0);
    const std::size_t first = std::size_t(z0) * sliceVoxels;
    // The slab's gradient whole (a released near-surface field computes it again from the grid).
    if (!valuesOnly) gradient.slab(grid, z0, z0 + slices, gradients.data());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, std::size_t(slices) * sliceVoxels, std::size_t(1) << 14),
                      [&](const tbb::blocked_range<std::size_t>& texels) {
      for (std::size_t i = texels.begin(); i != texels.end(); ++i) {
        const float value = (grid.values[first + i] - encoding_.valueMin) * invValue;
        if (valuesOnly) {
          if (precision == TexturePrecision::F32) {
            std::memcpy(&slab[i * 4], &value, 4);
          } else if (precision == TexturePrecision::F16) {
            const std::uint16_t half = std::uint16_t(glm::packHalf1x16(value));
            std::memcpy(&slab[i * 2], &half, 2);
          } else {
            slab[i] = std::uint8_t(glm::packUnorm1x8(value));
          }
          continue;
        }
        glm::vec3 g = gradients[i] * invGrad;
        if (unorm) g = g * 0.5f + 0.5f;
        const glm::vec4 texelValue(value, g);
        if (precision == TexturePrecision::F32) {
          std::memcpy(&slab[i * 16], &texelValue, 16);
        } else if (precision == TexturePrecision::F16) {
          const std::uint32_t halves[2] = {glm::packHalf2x16(glm::vec2(texelValue.x, texelValue.y)),
                                           glm::packHalf2x16(glm::vec2(texelValue.z, texelValue.w))};
          std::memcpy(&slab[i * 8], halves, 8);
        } else {
          const std::uint32_t bytes = glm::packUnorm4x8(texelValue);
          std::memcpy(&slab[i * 4], &bytes, 4);
        }
      }
    });
    const GLenum type = precision == TexturePrecision::F32 ? GL_FLOAT : precision == TexturePrecision::F16 ? GL_HALF_FLOAT : GL_UNSIGNED_BYTE;
    glTextureSubImage3D(t, 0, 0, 0, z0, grid.dims.x, grid.dims.y, slices, valuesOnly ? GL_RED : GL_RGBA, type, slab.data());
    // The next slab's Sobel rows read from its first slice minus one: everything before is done.
    const int done = z0 + slices < grid.dims.z ? z0 + slices - 1 : grid.dims.z;
    if (giveBackValues) releasePages(grid.values.data(), std::size_t(done) * sliceVoxels * sizeof(float));
  }
  glTextureParameteri(t, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(t, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  for (GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R}) glTextureParameteri(t, wrap, GL_CLAMP_TO_EDGE);
  checkGlError("volume texture upload");
}

void VolumeTexture::setUniforms(Program& program, const Grid& grid) const {
  program.set("uDims", grid.dims);
  program.set("uOrigin", glm::vec3(grid.origin));
  program.set("uSpacing", glm::vec3(grid.spacing));
  program.set("uValueMin", encoding_.valueMin);
  program.set("uValueScale", encoding_.valueScale);
  program.set("uGradScale", encoding_.gradScale);
  program.set("uGradBias", encoding_.gradBias);
  program.set("uMaxGradient", encoding_.maxGradient);
}

const std::vector<std::string>& VolumeTexture::uniformNames() {
  static const std::vector<std::string> names = {"uDims", "uOrigin", "uSpacing", "uValueMin", "uValueScale",
                                                 "uGradScale", "uGradBias", "uMaxGradient"};
  return names;
}

}  // namespace isopoint::gpu
