// The volume as one RGBA 3D texture (gpu/volume_textures.h: r the normalised value, gba the
// encoded gradient) and the uniforms VolumeTexture::setUniforms sets; decodeTexel turns a texel
// into world units. The PSS kernel's lattice and the trilinear march both read it.
layout(binding = 0) uniform sampler3D uVolume;
uniform ivec3 uDims;
uniform vec3 uOrigin;
uniform vec3 uSpacing;
uniform float uValueMin;
uniform float uValueScale;
uniform float uGradScale;
uniform float uGradBias;
uniform float uMaxGradient;

vec4 decodeTexel(vec4 t) { return vec4(uValueMin + uValueScale * t.r, uMaxGradient * (t.gba * uGradScale + uGradBias)); }
