// Every pixel of a point gets its sample's position and normal (facing the viewer), so shading
// and the error against the tessellated reference see the points as drawn. Round points
// (ROUND_POINTS, a variant of its own: a shader that may discard loses llvmpipe's early depth test,
// which cost square points a fifth of their frame) keep the pixels within d/2 of the centre:
// exactly the disc the covering radius is measured against (a square of side d also reaches
// d/sqrt(2) along its diagonals, coverage the bound does not count).
flat in vec3 vWorld;
flat in vec3 vNormal;
uniform float uPointSize;
layout(location = 0) out vec4 outPosition;
layout(location = 1) out vec4 outNormal;
void main() {
#if ROUND_POINTS
  // pixel centres farther than d/2 from the point's centre are not covered
  vec2 offset = (gl_PointCoord - vec2(0.5)) * uPointSize;
  if (dot(offset, offset) > 0.25 * uPointSize * uPointSize) discard;
#endif
  outPosition = vec4(vWorld, 1.0);
  outNormal = vec4(vNormal, 0.0);
}
