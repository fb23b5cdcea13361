// The fit provider of kernel/cell_surface.glsl on the GPU: core/cell_fits.h's table in three
// storage buffers (the brick index, the slots of the bricks with fits, three vec4 per fit).
layout(std430, binding = 3) readonly buffer CellBrickBase { int cellBrickBase[]; };
layout(std430, binding = 4) readonly buffer CellSlots { int cellSlots[]; };
layout(std430, binding = 5) readonly buffer CellFits { vec4 cellFits[]; };
uniform ivec3 uCellBricks;

// Every load takes an index inside its buffer, even for a cell without a fit (robust buffer
// access would make an outside load read zeros; here no lane of a fragment group relies on it).
bool cellFitAt(ivec3 c, out LocalPolynomial p) {
  bool inside = all(greaterThanEqual(c, ivec3(0))) && all(lessThan(c, uDims - 1));
  ivec3 cc = clamp(c, ivec3(0), max(uDims - 2, ivec3(0)));
  ivec3 b = cc / CELL_BRICK, l = cc - b * CELL_BRICK;
  int base = cellBrickBase[(b.z * uCellBricks.y + b.y) * uCellBricks.x + b.x];
  int s = cellSlots[max(base, 0) + (l.z * CELL_BRICK + l.y) * CELL_BRICK + l.x];
  int f = 3 * max(s, 0);
  vec4 a = cellFits[f], bn = cellFits[f + 1], cu = cellFits[f + 2];
  p.q = a.xyz;
  p.n = bn.xyz;
  p.u = cu.xyz;
  p.w = cross(p.n, p.u);
  p.coeff = vec4(a.w, bn.w, cu.w, 0.0);
  return inside && base >= 0 && s >= 0;
}
