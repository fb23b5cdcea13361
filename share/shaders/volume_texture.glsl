// The volume as one 3D texture (gpu/volume_textures.h): RGBA, r the normalised value and gba the
// encoded gradient, or with VOLUME_VALUES_ONLY the value alone and the gradient computed here
// from it. decodeTexel turns an RGBA texel into world units; the uniforms are those
// VolumeTexture::setUniforms sets. The PSS kernel's lattice and the trilinear march read it.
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

#ifdef VOLUME_VALUES_ONLY
float voxelValue(ivec3 v) { return uValueMin + uValueScale * texelFetch(uVolume, clamp(v, ivec3(0), uDims - 1), 0).r; }

// 1 / (16 span spacing) of core/fields.cpp's Sobel along one axis: one-sided (span 1) on a border
// voxel, zero on an axis one voxel long.
float sobelScale(int i, int n, float spacing) {
  if (n == 1) return 0.0;
  return 1.0 / (16.0 * ((i == 0 || i == n - 1) ? 1.0 : 2.0) * spacing);
}

// One axis of the blend below, over the four voxels i0 - 1 .. i0 + 2 around the cell: the weight
// of each in the blended difference (d: [-1 0 1] about each corner, scaled) and in the blended
// smoothing ([1 2 1] about each corner).
void sobelAxisWeights(int i0, float f, int n, float spacing, out vec4 d, out vec4 s) {
  d = vec4(0.0);
  s = vec4(0.0);
  for (int c = 0; c < 2; ++c) {
    int v = min(i0 + c, n - 1);
    int o = v - i0 + 1;  // the corner's place among the four (a one-voxel axis folds both onto i0)
    float w = c == 1 ? f : 1.0 - f;
    float k = w * sobelScale(v, n, spacing);
    d[o - 1] -= k;
    d[o + 1] += k;
    s[o - 1] += w;
    s[o] += 2.0 * w;
    s[o + 1] += w;
  }
}

// A pair of neighbouring weights of one sign as one linear tap: where between the two voxels
// (0 to 1 from the first) and with what weight.
vec2 linearTap(float a, float b) {
  float w = a + b;
  return vec2(w != 0.0 ? b / w : 0.0, w);
}

// The filter texture() applies along one axis at block voxel i0 - 1 + x, as a texture coordinate.
float tapCoord(int i0, float x, int n) { return (float(i0 - 1) + x + 0.5) / float(n); }

// The trilinear blend of the Sobel gradient at the voxels around a fractional index, as
// core/grid.h trilinearAt blends sobelGradient (the index clamped into the grid, the lower corner
// at most n - 2): the gradient an RGBA texture's gba would hold, from the 4^3 values around the
// cell (clamped at the border as the CPU's rows clamp, and as CLAMP_TO_EDGE does). The blend of the
// separable kernels is separable: per axis, four difference and four smoothing weights, each pair
// of one sign, so each component is eight linear taps of the texture's own trilinear filter.
vec3 sobelGradientAtIndex(vec3 idx) {
  vec3 c = clamp(idx, vec3(0.0), vec3(uDims - 1));
  ivec3 i0 = min(ivec3(floor(c)), max(uDims - 2, ivec3(0)));
  vec3 f = c - vec3(i0);
  vec4 d[3], s[3];
  sobelAxisWeights(i0.x, f.x, uDims.x, uSpacing.x, d[0], s[0]);
  sobelAxisWeights(i0.y, f.y, uDims.y, uSpacing.y, d[1], s[1]);
  sobelAxisWeights(i0.z, f.z, uDims.z, uSpacing.z, d[2], s[2]);
  // Per axis the taps (coordinate, weight) of the difference and of the smoothing.
  vec2 dt[3][2], st[3][2];
  for (int a = 0; a < 3; ++a) {
    vec2 d01 = linearTap(d[a].x, d[a].y), d23 = linearTap(d[a].z, d[a].w);
    vec2 s01 = linearTap(s[a].x, s[a].y), s23 = linearTap(s[a].z, s[a].w);
    dt[a][0] = vec2(tapCoord(i0[a], d01.x, uDims[a]), d01.y);
    dt[a][1] = vec2(tapCoord(i0[a], 2.0 + d23.x, uDims[a]), d23.y);
    st[a][0] = vec2(tapCoord(i0[a], s01.x, uDims[a]), s01.y);
    st[a][1] = vec2(tapCoord(i0[a], 2.0 + s23.x, uDims[a]), s23.y);
  }
  vec3 g = vec3(0.0);
  for (int p = 0; p < 2; ++p)
    for (int q = 0; q < 2; ++q)
      for (int r = 0; r < 2; ++r) {
        g.x += dt[0][p].y * st[1][q].y * st[2][r].y * texture(uVolume, vec3(dt[0][p].x, st[1][q].x, st[2][r].x)).r;
        g.y += st[0][p].y * dt[1][q].y * st[2][r].y * texture(uVolume, vec3(st[0][p].x, dt[1][q].x, st[2][r].x)).r;
        g.z += st[0][p].y * st[1][q].y * dt[2][r].y * texture(uVolume, vec3(st[0][p].x, st[1][q].x, dt[2][r].x)).r;
      }
  // The taps blend the normalised texels; the weights sum to zero along the difference's axis,
  // so the offset uValueMin drops out.
  return uValueScale * g;
}
#endif
