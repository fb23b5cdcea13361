// One level of gpu/depth_pyramid.h's chain per dispatch. Level 0: the largest view depth of the
// hits of the position target over a block of PYRAMID_BLOCK x PYRAMID_BLOCK pixels (uEmpty where
// none); level L: the largest of the level below's texels that this texel covers - 2 x 2, and
// what is left over along the last row and column, so that pixel x belongs to texel
// min((x / PYRAMID_BLOCK) >> L, size - 1) at every level.
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 3) uniform sampler2D uPosition;
layout(r32f, binding = 0) readonly uniform image2D uBelow;
layout(r32f, binding = 1) writeonly uniform image2D uLevelImage;
uniform int uLevel;
uniform float uEmpty;
void main() {
  ivec2 size = imageSize(uLevelImage);
  ivec2 at = ivec2(gl_GlobalInvocationID.xy);
  if (any(greaterThanEqual(at, size))) return;
  float farthest;
  if (uLevel == 0) {
    ivec2 pixels = textureSize(uPosition, 0);
    ivec2 lo = PYRAMID_BLOCK * at;
    ivec2 hi = ivec2(at.x == size.x - 1 ? pixels.x - 1 : lo.x + PYRAMID_BLOCK - 1,
                     at.y == size.y - 1 ? pixels.y - 1 : lo.y + PYRAMID_BLOCK - 1);
    hi = min(hi, pixels - 1);
    farthest = -3.0e38;
    for (int y = lo.y; y <= hi.y; ++y)
      for (int x = lo.x; x <= hi.x; ++x) {
        vec4 p = texelFetch(uPosition, ivec2(x, y), 0);
        farthest = max(farthest, p.w > 0.5 ? dot(p.xyz - uEye, uForward) : uEmpty);
      }
  } else {
    ivec2 below = imageSize(uBelow);
    ivec2 lo = 2 * at;
    ivec2 hi = ivec2(at.x == size.x - 1 ? below.x - 1 : lo.x + 1, at.y == size.y - 1 ? below.y - 1 : lo.y + 1);
    hi = min(hi, below - 1);
    farthest = -3.0e38;
    for (int y = lo.y; y <= hi.y; ++y)
      for (int x = lo.x; x <= hi.x; ++x) farthest = max(farthest, imageLoad(uBelow, ivec2(x, y)).r);
  }
  imageStore(uLevelImage, at, vec4(farthest));
}
