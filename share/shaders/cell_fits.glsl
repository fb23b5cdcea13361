// The fit provider of kernel/cell_surface.glsl on the GPU: core/cell_fits.h's table in three
// storage buffers (the brick index, the slots of the bricks with fits, three vec4 per fit).
layout(std430, binding = 3) readonly buffer CellBrickBase { int cellBrickBase[]; };
layout(std430, binding = 4) readonly buffer CellSlots { int cellSlots[]; };
layout(std430, binding = 5) readonly buffer CellFits { vec4 cellFits[]; };
uniform ivec3 uCellBricks;

bool cellFitAt(ivec3 c, out LocalPolynomial p) {
  if (any(lessThan(c, ivec3(0))) || any(greaterThanEqual(c, uDims - 1))) return false;
  ivec3 b = c / CELL_BRICK, l = c - b * CELL_BRICK;
  int base = cellBrickBase[(b.z * uCellBricks.y + b.y) * uCellBricks.x + b.x];
  if (base < 0) return false;
  int s = cellSlots[base + (l.z * CELL_BRICK + l.y) * CELL_BRICK + l.x];
  if (s < 0) return false;
  vec4 a = cellFits[3 * s], bn = cellFits[3 * s + 1], cu = cellFits[3 * s + 2];
  p.q = a.xyz;
  p.n = bn.xyz;
  p.u = cu.xyz;
  p.w = cross(p.n, p.u);
  p.coeff = vec4(a.w, bn.w, cu.w, 0.0);
  return true;
}
