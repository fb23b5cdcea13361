// gpu/depth_pyramid.h's chain in one dispatch: a workgroup per tile of PYRAMID_TILE x PYRAMID_TILE
// level-0 texels (PYRAMID_BLOCK x PYRAMID_BLOCK pixels each) writes the tile's texels of every
// level, reducing in shared memory. Level 0: the largest view depth of the position target's hits
// over the texel's block (uEmpty where none, and past the window's edge); level L: the largest of
// the 2 x 2 texels below. Pixel x belongs to texel (x / PYRAMID_BLOCK) >> L of level L.
// (One dispatch per level cost about 0.17 ms each on llvmpipe, a third of the tooth's pyramid.)
layout(local_size_x = PYRAMID_TILE, local_size_y = PYRAMID_TILE) in;
layout(binding = 3) uniform sampler2D uPosition;
layout(r32f, binding = 0) writeonly uniform image2D uLevel0;
layout(r32f, binding = 1) writeonly uniform image2D uLevel1;
layout(r32f, binding = 2) writeonly uniform image2D uLevel2;
layout(r32f, binding = 3) writeonly uniform image2D uLevel3;
layout(r32f, binding = 4) writeonly uniform image2D uLevel4;
uniform float uEmpty;
shared float sFarthest[PYRAMID_TILE][PYRAMID_TILE];

void storeLevel(int level, ivec2 at, float value) {
  if (level == 1) imageStore(uLevel1, at, vec4(value));
  else if (level == 2) imageStore(uLevel2, at, vec4(value));
  else if (level == 3) imageStore(uLevel3, at, vec4(value));
  else imageStore(uLevel4, at, vec4(value));
}

void main() {
  ivec2 local = ivec2(gl_LocalInvocationID.xy);
  ivec2 at = ivec2(gl_GlobalInvocationID.xy);
  ivec2 pixels = textureSize(uPosition, 0);
  float farthest = uEmpty;
  ivec2 lo = PYRAMID_BLOCK * at;
  for (int y = lo.y; y < min(lo.y + PYRAMID_BLOCK, pixels.y); ++y)
    for (int x = lo.x; x < min(lo.x + PYRAMID_BLOCK, pixels.x); ++x) {
      vec4 p = texelFetch(uPosition, ivec2(x, y), 0);
      farthest = max(farthest, p.w > 0.5 ? dot(p.xyz - uEye, uForward) : uEmpty);
    }
  // A block with no pixel in the window holds uEmpty; one with pixels but no hit, uEmpty too.
  imageStore(uLevel0, at, vec4(farthest));
  sFarthest[local.y][local.x] = farthest;
  ivec2 tile = ivec2(gl_WorkGroupID.xy);
  for (int level = 1, n = PYRAMID_TILE / 2; level < PYRAMID_LEVELS; ++level, n /= 2) {
    barrier();
    float v = 0.0;
    bool reducing = local.x < n && local.y < n;
    if (reducing) {
      ivec2 b = 2 * local;
      v = max(max(sFarthest[b.y][b.x], sFarthest[b.y][b.x + 1]), max(sFarthest[b.y + 1][b.x], sFarthest[b.y + 1][b.x + 1]));
    }
    barrier();
    if (reducing) {
      sFarthest[local.y][local.x] = v;
      storeLevel(level, tile * n + local, v);
    }
  }
}
