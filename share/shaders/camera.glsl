// The camera every program sees: one uniform block at binding 0, written once per frame by
// gpu::Renderer (gpu/camera_block.h declares the same std140 layout).
layout(std140, binding = 0) uniform CameraBlock {
  mat4 uViewProj;
  vec3 uEye;
  float uTanHalf;     // tan(fov / 2)
  vec3 uForward;
  float uHalfHeight;  // half height of the orthographic frame (world mm)
  vec3 uRight;
  int uOrtho;
  vec3 uUp;
  float uAspect;      // width / height
  vec2 uViewportSize;
  float uNear;
  float uFar;
};

// Unit direction of the view ray through a world point.
vec3 viewRayThrough(vec3 world) { return uOrtho != 0 ? uForward : normalize(world - uEye); }

// The depth-buffer value of a world point (GL's default depth range [0, 1]).
float depthOf(vec3 world) {
  vec4 clip = uViewProj * vec4(world, 1.0);
  return 0.5 * clip.z / clip.w + 0.5;
}

// The ray through a window position (core/camera.cpp Camera::ray; gl_FragCoord rows count from the bottom).
void pixelRay(vec2 fragCoord, out vec3 origin, out vec3 dir) {
  float nx = 2.0 * fragCoord.x / uViewportSize.x - 1.0;
  float ny = 2.0 * fragCoord.y / uViewportSize.y - 1.0;
  if (uOrtho != 0) {
    origin = uEye + nx * uHalfHeight * uAspect * uRight + ny * uHalfHeight * uUp;
    dir = uForward;
  } else {
    origin = uEye;
    dir = normalize(uForward + nx * uTanHalf * uAspect * uRight + ny * uTanHalf * uUp);
  }
}

// The exact window-pixel bounds (x, y from the left and bottom) of a ball in front of the eye
// (view depth of its centre above R): in perspective, along each screen axis the
// two planes through the eye that hold the other axis and touch the ball, X = x / z with
// (x - X z)^2 = R^2 (1 + X^2) in the eye's frame (x along the axis, z along the view).
void ballPixelBounds(vec3 c, float R, out vec2 lo, out vec2 hi) {
  vec3 d = c - uEye;
  vec2 xy = vec2(dot(d, uRight), dot(d, uUp));
  vec2 halfExtent = uOrtho != 0 ? vec2(uHalfHeight * uAspect, uHalfHeight) : vec2(uTanHalf * uAspect, uTanHalf);
  vec2 a, b;
  if (uOrtho != 0) {
    a = xy - R, b = xy + R;
  } else {
    float z = dot(d, uForward), q = z * z - R * R;
    vec2 root = R * sqrt(max(xy * xy + q, 0.0));
    a = (xy * z - root) / q, b = (xy * z + root) / q;
  }
  lo = (0.5 * a / halfExtent + 0.5) * uViewportSize, hi = (0.5 * b / halfExtent + 0.5) * uViewportSize;
}
