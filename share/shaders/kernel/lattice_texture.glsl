// The lattice provider of kernel/pss_lattice.glsl on the GPU: the volume texture of
// volume_texture.glsl, decoded to world units. Defines SURFACE_GRADIENT and METHOD_CORRECTOR
// choose the variant.

const bool kSurfaceGradient = SURFACE_GRADIENT != 0;
const bool kMethodCorrector = METHOD_CORRECTOR != 0;


vec4 latticeTexel(ivec3 v) { return decodeTexel(texelFetch(uVolume, v, 0)); }

// The GPU holds no table of edge crossings: pss_lattice.glsl computes each where it meets it.
real tabledEdgeCrossing(ivec3 v, int axis) { return -1.0; }

// Hardware trilinear filtering with the texel centres at the voxel positions, clamped at the
// border (the CPU twin clamps the same way).
vec4 latticeSample(vec3 p) {
  vec3 tc = ((p - uOrigin) / uSpacing + 0.5) / vec3(uDims);
  return decodeTexel(texture(uVolume, tc));
}
