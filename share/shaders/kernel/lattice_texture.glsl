// The lattice provider of kernel/pss_lattice.glsl on the GPU: the volume as one RGBA 3D texture
// (r: normalised value, gba: encoded gradient; gpu/volume_textures.h), decoded to world units.
// Defines SURFACE_GRADIENT and METHOD_CORRECTOR choose the variant.
layout(binding = 0) uniform sampler3D uVolume;
uniform ivec3 uDims;
uniform vec3 uOrigin;
uniform vec3 uSpacing;
uniform float uValueMin;
uniform float uValueScale;
uniform float uGradScale;
uniform float uGradBias;
uniform float uMaxGradient;

const bool kSurfaceGradient = SURFACE_GRADIENT != 0;
const bool kMethodCorrector = METHOD_CORRECTOR != 0;

vec4 decodeTexel(vec4 t) { return vec4(uValueMin + uValueScale * t.r, uMaxGradient * (t.gba * uGradScale + uGradBias)); }

vec4 latticeTexel(ivec3 v) { return decodeTexel(texelFetch(uVolume, v, 0)); }

// Hardware trilinear filtering with the texel centres at the voxel positions, clamped at the
// border (the CPU twin clamps the same way).
vec4 latticeSample(vec3 p) {
  vec3 tc = ((p - uOrigin) / uSpacing + 0.5) / vec3(uDims);
  return decodeTexel(texture(uVolume, tc));
}
