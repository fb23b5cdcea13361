// One quad per leaf surfel covering the projection of its surface inside its alpha-ball, in both
// stages (the instance's SlimSurfel in the SSBO, share/shaders/slim_surfel.glsl),
// drawn in the frame's front-to-back order. The quad lies at the depth of the ball's front, so
// every point inside is behind it: in stage 1 the conservative depth_greater hit depth lets the
// depth test reject hidden quads before their cubic is solved, and in stage 2 (no depth write) a
// ball whose front lies behind the first hit cannot hold it and is rejected the same way.
// SLIM_STAGE (1 or 2) is defined by the program (gpu/slim_method.cpp).
layout(std430, binding = 7) readonly buffer SlimOrder { int uOrder[]; };
// The surfel itself as flat varyings: read once per vertex, where each fragment reading it from
// the storage buffer cost 16 % of the tooth's frame on llvmpipe.
flat out vec4 vSurfelData[7];

void main() {
  SlimSurfel s = uSurfels[uOrder[gl_InstanceID]];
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
  if (uOrtho == 0 && dist <= 1.01 * R) {
    gl_Position = vec4(corner, -1.0, 1.0);  // the eye is inside the ball: the whole screen
    return;
  }
  // The tangent cone's trace on the plane through c facing the eye holds the ball's silhouette.
  vec3 axis = uOrtho != 0 ? uForward : toC / dist;
  vec3 a = normalize(cross(axis, abs(axis.y) < 0.9 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0)));
  vec3 b = cross(axis, a);
  float extent = uOrtho != 0 ? R : R * dist / sqrt(dist * dist - R * R);
  vec3 quadCorner = c + extent * (corner.x * a + corner.y * b);
  // Tighter where it can be: the surface inside the alpha-ball lies in the cylinder u^2 + v^2 <= R^2,
  // w in s.a2.zw. Seen from the eye (or along the view in orthographic) the cylinder's image is
  // that of its projection onto the plane through its middle parallel to the tangent plane: the
  // hull of its two end discs' projections, which are discs too. An oblique surfel covers far
  // fewer pixels so.
  float halfDepth = 0.5 * (s.a2.w - s.a2.z);
  vec3 mid = c + 0.5 * (s.a2.z + s.a2.w) * s.n.xyz;
  vec2 nearCentre = vec2(0.0), farCentre = vec2(0.0);
  float nearRadius = R, farRadius = R;
  bool planar = false;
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
    vec2 lo = min(nearCentre - nearRadius, farCentre - farRadius), hi = max(nearCentre + nearRadius, farCentre + farRadius);
    float reach = length(max(abs(lo), abs(hi))) + abs(dot(mid - c, s.n.xyz));
    // Kept where the rectangle stays in front of the near plane and is not a sliver much longer
    // than the ball (a surfel seen nearly edge-on, whose facing quad is then no larger).
    if (reach <= 4.0 * extent && (uOrtho != 0 || dot(toC, uForward) - reach > 1.01 * uNear)) {
      vec2 uv = mix(lo, hi, 0.5 * corner + 0.5);
      quadCorner = mid + uv.x * s.u.xyz + uv.y * s.v.xyz;
    }
  }
  gl_Position = uViewProj * vec4(quadCorner, 1.0);
  vec4 front = uViewProj * vec4(uEye + max(dot(toC, uForward) - frontRadius, uNear) * uForward, 1.0);
  gl_Position.z = clamp(front.z / front.w, -1.0, 1.0) * gl_Position.w;
}
