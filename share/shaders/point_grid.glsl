// The grid provider of kernel/point_pss.glsl on the GPU: core/point_pss.h's PointGrid and the
// points' initial quadrics in storage buffers.
layout(std430, binding = 3) readonly buffer GridPoints { vec4 gridPoints[]; };
layout(std430, binding = 4) readonly buffer GridCellStart { int gridCellStarts[]; };
layout(std430, binding = 5) readonly buffer BallCellStart { int ballCellStarts[]; };
layout(std430, binding = 6) readonly buffer BallEntries { vec4 ballEntries[]; };  // xyz, w: the slot's bits
layout(std430, binding = 7) readonly buffer PointFits { vec4 pointFits[]; };
layout(std430, binding = 8) readonly buffer BallCellReach { int ballCellReaches[]; };
uniform vec3 uPgOrigin;
uniform float uPgCell;
uniform ivec3 uPgDims;

vec3 gridPoint(int slot) { return gridPoints[slot].xyz; }
int gridCellStart(int cell) { return gridCellStarts[cell]; }
int ballCellStart(int cell) { return ballCellStarts[cell]; }
int ballCellReach(int cell) { return ballCellReaches[cell]; }
int ballEntry(int k, out vec3 centre) {
  vec4 e = ballEntries[k];
  centre = e.xyz;
  return floatBitsToInt(e.w);
}

bool pointPolynomialAt(int slot, out LocalPolynomial p) {
  vec4 a = pointFits[3 * slot], bn = pointFits[3 * slot + 1], cu = pointFits[3 * slot + 2];
  p.q = a.xyz;
  p.n = bn.xyz;
  p.u = cu.xyz;
  p.w = cross(p.n, p.u);
  p.coeff = vec4(a.w, bn.w, cu.w, 0.0);
  return dot(p.n, p.n) > 0.0;
}
