#include "gpu/volume_textures.h"

#include <stdexcept>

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

VolumeTexture::VolumeTexture(const Grid& grid, const std::vector<glm::vec3>& gradient, double maxGradient,
                             TexturePrecision precision) {
  GLint maxSize = 0;
  glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &maxSize);
  if (grid.dims.x > maxSize || grid.dims.y > maxSize || grid.dims.z > maxSize)
    throw std::runtime_error("volume is larger than GL_MAX_3D_TEXTURE_SIZE (" + std::to_string(maxSize) + ")");
  auto [lo, hi] = finiteRange(grid.values);
  encoding_.valueMin = float(lo);
  encoding_.valueScale = float(hi > lo ? hi - lo : 1.0);
  encoding_.maxGradient = float(maxGradient);
  const bool unorm = precision == TexturePrecision::U8;
  encoding_.gradScale = unorm ? 2.0f : 1.0f;
  encoding_.gradBias = unorm ? -1.0f : 0.0f;
  const float invValue = 1.0f / encoding_.valueScale;
  const float invGrad = maxGradient > 0 ? float(1.0 / maxGradient) : 0.0f;
  std::vector<glm::vec4> texels(grid.voxelCount());
  for (std::size_t i = 0; i < texels.size(); ++i) {
    glm::vec3 g = gradient[i] * invGrad;
    if (unorm) g = g * 0.5f + 0.5f;
    texels[i] = glm::vec4((grid.values[i] - encoding_.valueMin) * invValue, g);
  }
  GLenum internal = precision == TexturePrecision::U8 ? GL_RGBA8 : precision == TexturePrecision::F16 ? GL_RGBA16F : GL_RGBA32F;
  bytes_ = texels.size() * (precision == TexturePrecision::U8 ? 4 : precision == TexturePrecision::F16 ? 8 : 16);
  texture_ = Texture::create(GL_TEXTURE_3D);
  GLuint t = texture_.id();
  glTextureStorage3D(t, 1, internal, grid.dims.x, grid.dims.y, grid.dims.z);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glTextureSubImage3D(t, 0, 0, 0, 0, grid.dims.x, grid.dims.y, grid.dims.z, GL_RGBA, GL_FLOAT, texels.data());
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
