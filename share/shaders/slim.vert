// One quad per leaf surfel covering the projection of its surface inside its alpha-ball, in both
// stages (the instance's SlimSurfel in the SSBO, share/shaders/slim_surfel.glsl),
// drawn in the frame's front-to-back order. The quad lies at the depth of the ball's front, so
// every point inside is behind it: in stage 1 the conservative depth_greater hit depth lets a
// driver that honours it reject hidden quads before their cubic is solved (llvmpipe does not:
// gpu/slim_method.cpp), and in stage 2 (no depth write) a ball whose front lies behind the first
// hit cannot hold it and is rejected by the early depth test.
// SLIM_STAGE (1 or 2) is defined by the program (gpu/slim_method.cpp), and SLIM_POINTS: 1 draws
// each surfel as one point sprite over its footprint's pixel bounds instead of a quad (two
// triangles, four vertices). llvmpipe's cost per primitive follows its 4 x 4 pixel blocks, and a
// small quad's two triangles each touch most of its blocks; a point touches them once and runs
// the vertex shader once. Points are drawn only for surfels whose alpha-ball lies inside the
// window and projects small (gpu/ball_sprite.h): a point whose centre left the view would be
// clipped whole. Where the context has legacy points (uLegacyPoints) they cover the same pixels
// in a whole-pixel square, which llvmpipe rasterises as a rectangle (gpu/point_rule.h).
layout(std430, binding = 7) readonly buffer SlimOrder { int uOrder[]; };
// The surfel itself as flat varyings: read once per vertex, where each fragment reading it from
// the storage buffer cost 16 % of the tooth's frame on llvmpipe.
flat out vec4 vSurfelData[7];
layout(binding = 4) uniform sampler2D uPyramid;  // the farthest first hit per block (gpu/depth_pyramid.h)
uniform int uPyramidLevels;
uniform ivec2 uPyramidBase;  // level 0's texels per side (level L: max(1, base >> L))
const int kPyramidBlock = PYRAMID_BLOCK;  // gpu/depth_pyramid.h kBlock, defined by the program
uniform int uCull;            // 1: leave out quads wholly behind the pyramid's hits
uniform int uInstanceOffset;  // this draw's first instance in uOrder
uniform int uLegacyPoints;    // 1: points drawn by the legacy rule (gpu/point_rule.h), 0: sprites

// The window pixel of a world point (x, y from the left and bottom).
vec2 pixelOf(vec3 world, out bool behindEye) {
  vec4 clip = uViewProj * vec4(world, 1.0);
  behindEye = !(clip.w > 0.0);
  return (0.5 * clip.xy / clip.w + 0.5) * uViewportSize;
}

void main() {
#if SLIM_POINTS
  int instance = gl_VertexID;
#else
  int instance = gl_InstanceID;
#endif
  SlimSurfel s = uSurfels[uOrder[uInstanceOffset + instance]];
  vSurfelData[0] = s.centreRadius;
  vSurfelData[1] = s.u;
  vSurfelData[2] = s.v;
  vSurfelData[3] = s.n;
  vSurfelData[4] = s.a0;
  vSurfelData[5] = s.a1;
  vSurfelData[6] = s.a2;
  vec3 c = s.centreRadius.xyz;
  // Both stages' fragments meet the surfel's surface inside its alpha-ball: stage 1 by definition,
  // stage 2 because its weight G(|q - c| / (alpha r)) is 0 beyond it. So both footprints cover
  // the alpha-ball's; stage 2's lies at the depth of a ball r / 4 larger, since the first hit it is
  // tested against lies up to r / 4 in front of its own intersection q (slim.frag).
  float R = uAlpha * s.centreRadius.w;
  float frontRadius = SLIM_STAGE == 1 ? R : R + 0.25 * s.centreRadius.w;
  vec3 toC = c - uEye;
  float dist = length(toC);
  vec2 corner = vec2((gl_VertexID & 1) != 0 ? 1.0 : -1.0, (gl_VertexID & 2) != 0 ? 1.0 : -1.0);
  if (SLIM_POINTS == 0 && uOrtho == 0 && dist <= 1.01 * R) {
    gl_Position = vec4(corner, -1.0, 1.0);  // the eye is inside the ball: the whole screen
    return;
  }
  // The tangent cone's trace on the plane through c facing the eye holds the ball's silhouette.
  vec3 axis = uOrtho != 0 ? uForward : toC / dist;
  vec3 a = normalize(cross(axis, abs(axis.y) < 0.9 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0)));
  vec3 b = cross(axis, a);
  float extent = uOrtho != 0 ? R : R * dist / sqrt(dist * dist - R * R);
  // The quad: origin + mix(lo, hi, (corner + 1) / 2) in the axes (axisU, axisV).
  vec3 origin = c, axisU = a, axisV = b;
  vec2 lo = vec2(-extent), hi = vec2(extent);
  // Tighter where it can be: the surface inside the alpha-ball lies in the cylinder u^2 + v^2 <= R^2,
  // w in s.a2.zw. Seen from the eye (or along the view in orthographic) the cylinder's image is
  // that of its projection onto the plane through its middle parallel to the tangent plane: the
  // hull of its two end discs' projections, which are discs too. An oblique surfel covers far
  // fewer pixels so.
  float halfDepth = 0.5 * (s.a2.w - s.a2.z);
  vec3 mid = c + 0.5 * (s.a2.z + s.a2.w) * s.n.xyz;
  vec2 nearCentre = vec2(0.0), farCentre = vec2(0.0);
  float nearRadius = R, farRadius = R;
  bool planar = false, tangentRectangle = false;
  if (uOrtho != 0) {
    float dn = dot(uForward, s.n.xyz);
    if (abs(dn) > 1e-3) {
      nearCentre = halfDepth * vec2(dot(uForward, s.u.xyz), dot(uForward, s.v.xyz)) / dn;
      farCentre = -nearCentre;
      planar = true;
    }
  } else {
    vec3 e = uEye - mid;
    float de = abs(dot(e, s.n.xyz));
    if (de > 2.0 * halfDepth) {
      // The end disc at w = mid +-halfDepth lands scaled by t about the eye's foot e:
      // t = de / (de + halfDepth) for the far one, de / (de - halfDepth) for the near one.
      vec2 eUV = vec2(dot(e, s.u.xyz), dot(e, s.v.xyz));
      float tNear = de / (de - halfDepth), tFar = de / (de + halfDepth);
      nearCentre = eUV * (1.0 - tNear), farCentre = eUV * (1.0 - tFar);
      nearRadius = tNear * R, farRadius = tFar * R;
      planar = true;
    }
  }
  if (planar) {
    // The two discs' bounding rectangle in (u, v). One quad: on llvmpipe each triangle costs its
    // partly covered 4 x 4 pixel blocks, so an octagon (six triangles) drew 40 % more of them.
    vec2 rectLo = min(nearCentre - nearRadius, farCentre - farRadius);
    vec2 rectHi = max(nearCentre + nearRadius, farCentre + farRadius);
    float reach = length(max(abs(rectLo), abs(rectHi))) + abs(dot(mid - c, s.n.xyz));
    // Kept where the rectangle stays in front of the near plane and is not a sliver much longer
    // than the ball (a surfel seen nearly edge-on, whose facing quad is then no larger).
    if (reach <= 4.0 * extent && (uOrtho != 0 || dot(toC, uForward) - reach > 1.01 * uNear)) {
      origin = mid, axisU = s.u.xyz, axisV = s.v.xyz, lo = rectLo, hi = rectHi;
      tangentRectangle = true;
    }
  }
  float frontDepth = max(dot(toC, uForward) - frontRadius, uNear);
  vec4 front = uViewProj * vec4(uEye + frontDepth * uForward, 1.0);
  float frontZ = clamp(front.z / front.w, -1.0, 1.0);
  vec2 pixelLo = vec2(1e30), pixelHi = vec2(-1e30);
  bool behindEye = false;
#if SLIM_POINTS
  // The pixel bounds of the alpha-ball, and of the tangent rectangle where there is one: the
  // surface lies in both. The point's square holds them with half a pixel to spare each way.
  ballPixelBounds(c, R, pixelLo, pixelHi);
  if (tangentRectangle) {
    vec2 rectLo = vec2(1e30), rectHi = vec2(-1e30);
    for (int k = 0; k < 4; ++k) {
      bool behind;
      vec2 pixel = pixelOf(origin + mix(lo.x, hi.x, float(k & 1)) * axisU + mix(lo.y, hi.y, float((k >> 1) & 1)) * axisV, behind);
      rectLo = min(rectLo, pixel), rectHi = max(rectHi, pixel);
    }
    pixelLo = max(pixelLo, rectLo), pixelHi = min(pixelHi, rectHi);
    pixelHi = max(pixelHi, pixelLo);
  }
  if (uLegacyPoints != 0) {
    // The legacy rule (gpu/point_rule.h) covers a D x D block of whole pixels about the vertex's
    // pixel (odd D) or pixel corner (even D): D the pixels whose centres lie within half a pixel
    // of the bounds along the longer side, the block started at the first of them.
    vec2 first = floor(pixelLo), last = ceil(pixelHi) - 1.0;
    float side = max(max(last.x - first.x, last.y - first.y) + 1.0, 1.0);
    vec2 at = first + (mod(side, 2.0) == 1.0 ? vec2(0.5 * (side - 1.0) + 0.5) : vec2(0.5 * side + 0.25));
    gl_PointSize = side;
    gl_Position = vec4(2.0 * at / uViewportSize - 1.0, frontZ, 1.0);
  } else {
    gl_PointSize = max(pixelHi.x - pixelLo.x, pixelHi.y - pixelLo.y) + 1.0;
    gl_Position = vec4((pixelLo + pixelHi) / uViewportSize - 1.0, frontZ, 1.0);
  }
  if (uCull == 0) return;
#else
  vec2 uv = mix(lo, hi, 0.5 * corner + 0.5);
  gl_Position = uViewProj * vec4(origin + uv.x * axisU + uv.y * axisV, 1.0);
  gl_Position.z = frontZ * gl_Position.w;
  // A quad wholly behind the farthest hit under it draws nothing (the depth test rejects every
  // fragment: in stage 1 its hits lie behind its front, in stage 2 the first hit must not be in
  // front of it): leave it out before it is rasterised, by the depth pyramid of the hits drawn
  // so far (gpu/depth_pyramid.h) at the level where its pixel bounds span at most four texels
  // each way. Pixels without a hit count as infinitely far in stage 1 and near in stage 2, where
  // such a pixel takes nothing. Every vertex of the quad comes to the same answer.
  if (uCull == 0) return;
  for (int k = 0; k < 4; ++k) {
    vec2 other = mix(lo, hi, vec2(k & 1, (k >> 1) & 1));
    bool behind;
    vec2 pixel = pixelOf(origin + other.x * axisU + other.y * axisV, behind);
    behindEye = behindEye || behind;
    pixelLo = min(pixelLo, pixel), pixelHi = max(pixelHi, pixel);
  }
#endif
  if (!behindEye) {
    ivec2 size = ivec2(uViewportSize);
    ivec2 first = clamp(ivec2(floor(pixelLo - 0.5)), ivec2(0), size - 1);
    ivec2 last = clamp(ivec2(floor(pixelHi - 0.5)) + 1, ivec2(0), size - 1);
    // Level L's texels hold blocks of kPyramidBlock 2^L pixels (gpu/depth_pyramid.h).
    int span = max(last.x - first.x, last.y - first.y) + 1;
    int level = clamp(int(ceil(log2(float(span) / float(kPyramidBlock)))) - 1, 0, uPyramidLevels - 1);
    // The level's last texel from a uniform: llvmpipe answers textureSize with one lane's level for
    // every vertex of a batch, and vertices of different surfels choose different levels.
    ivec2 top = max((uPyramidBase >> level) - 1, ivec2(0));
    ivec2 a0 = min((first / kPyramidBlock) >> level, top), a1 = min((last / kPyramidBlock) >> level, top);
    float farthest = -3.0e38;
    if (a1.x - a0.x > 3 || a1.y - a0.y > 3) farthest = 3.0e38;  // wider than the level's 4 x 4: keep
    else
      for (int y = a0.y; y <= a1.y; ++y)
        for (int x = a0.x; x <= a1.x; ++x) farthest = max(farthest, texelFetch(uPyramid, ivec2(x, y), level).r);
    if (frontDepth > farthest * (1.0 + 1e-5) + 1e-6) gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
  }
}
