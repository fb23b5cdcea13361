// Writes each hit's own depth (for methods whose fragments carry only a nearby depth, like the
// PSS slices), so that a method drawn next is depth-tested against the surface itself.
layout(binding = 0) uniform sampler2D uPosition;
void main() {
  vec4 p = texelFetch(uPosition, ivec2(gl_FragCoord.xy), 0);
  if (!(p.w > 0.5)) discard;
  gl_FragDepth = depthOf(p.xyz);
}
