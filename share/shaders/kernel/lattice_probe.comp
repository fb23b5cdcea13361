// Runs the PSS ray step (kernel/pss_lattice.glsl) at given points and directions on the GPU, one
// invocation each, so tests can compare it with the CPU build ray by ray (tests/twins_test.cpp).
layout(local_size_x = 1) in;
layout(std430, binding = 0) readonly buffer Rays { vec4 rays[]; };  // r, dir per ray
layout(std430, binding = 2) writeonly buffer Steps { vec4 steps[]; };  // (status, hit), (normal, projections), counts
void main() {
  uint i = gl_GlobalInvocationID.x;
  RayStepResult s = pssRayStep(rays[2u * i].xyz, rays[2u * i + 1u].xyz);
  steps[3u * i] = vec4(float(s.status), s.hit);
  steps[3u * i + 1u] = vec4(s.normal, float(s.projections));
  steps[3u * i + 2u] = vec4(float(s.worst.predictor), float(s.worst.corrector), float(s.worst.brentEvaluations), float(s.worst.events));
}
