// Deferred shading of the hit targets: Phong with a head light. GLSL twin of core/shading.h.
layout(binding = 0) uniform sampler2D uPosition;
layout(binding = 1) uniform sampler2D uNormal;
uniform vec3 uEye;
uniform vec3 uForward;
uniform int uOrtho;
uniform vec3 uBaseColour;
uniform vec3 uBackground;
layout(location = 0) out vec4 outColour;

vec3 phongHeadLight(vec3 p, vec3 n, vec3 eye, vec3 forward, bool ortho, vec3 base) {
  vec3 l = ortho ? -forward : normalize(eye - p);
  float diffuse = abs(dot(n, l));
  float specular = pow(diffuse, 48.0);
  return min(base * (0.12 + 0.78 * diffuse) + vec3(0.22 * specular), vec3(1.0));
}

void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  vec4 p = texelFetch(uPosition, px, 0);
  if (p.w < 0.5) {
    outColour = vec4(uBackground, 0.0);
    return;
  }
  vec3 n = texelFetch(uNormal, px, 0).xyz;
  outColour = vec4(phongHeadLight(p.xyz, n, uEye, uForward, uOrtho != 0, uBaseColour), 1.0);
}
