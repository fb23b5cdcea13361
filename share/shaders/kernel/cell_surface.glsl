// The cell scheme's surface (not in paper 001), in the kernel dialect: every cell of the lattice
// that the iso-surface crosses holds the PSS fit of its centre (the predictor and corrector of
// kernel/pss_lattice.glsl, fitted once: they do not depend on the view), and the surface drawn is
// the zero set of their blend
//   F(x) = sum_c w_c(x) F_c(x) / sum_c w_c(x),   F_c(x) = z - (A x^2 + B y^2 + C x y + D)
// with (x, y, z) the coordinates of x in the frame (q_c; u_c, w_c, n_c) of cell c's polynomial
// (paper 001, section 5.1), and w_c the trilinear weights of the eight cell centres around x over
// the cells that hold a fit. A cell the surface crosses is always among the eight around its own
// points with weight >= 1/8, and the weights of corners that change between neighbouring
// octants vanish on their common face, so F is continuous wherever the surface runs. A ray
// finds F = 0 by Newton from its first crossing of the trilinear iso-surface.
// It needs a fit provider declared before it:
//   vec3 uOrigin, uSpacing; ivec3 uDims;                 the grid (world mm)
//   bool cellFitAt(ivec3 cell, OUT(LocalPolynomial) p)   the fit of a cell, false when it has none

UNIFORM real uCellTolerance;  // mm: Newton's stopping step
UNIFORM real uCellMaxShift;   // mm: how far along the ray from its trilinear crossing the hit may lie

struct CellBlend {
  real F;      // the blended field at x (mm)
  vec3 G;      // the blend of the fits' gradients (a continuous normal field)
  real W;      // the weight of the corners that hold a fit
};

CellBlend cellBlendAt(vec3 x) {
  CellBlend b;
  b.F = 0.0;
  b.G = vec3(0.0);
  b.W = 0.0;
  vec3 idx = (x - uOrigin) / uSpacing - 0.5;  // cell c's centre is at index c + 1/2
  ivec3 base = ivec3(floor(idx));
  vec3 f = idx - vec3(base);
  for (int k = 0; k < 8; ++k) {
    ivec3 corner = ivec3(k & 1, (k >> 1) & 1, (k >> 2) & 1);
    LocalPolynomial p;
    if (!cellFitAt(base + corner, p)) continue;
    real w = (corner.x != 0 ? f.x : 1.0 - f.x) * (corner.y != 0 ? f.y : 1.0 - f.y) * (corner.z != 0 ? f.z : 1.0 - f.z);
    if (!(w > 0.0)) continue;
    vec3 o = x - p.q;
    real u = dot(o, p.u), v = dot(o, p.w), z = dot(o, p.n);
    real A = p.coeff.x, B = p.coeff.y, C = p.coeff.z, D = p.coeff.w;
    b.F += w * (z - (A * u * u + B * v * v + C * u * v + D));
    b.G += w * (p.n - (2.0 * A * u + C * v) * p.u - (2.0 * B * v + C * u) * p.w);
    b.W += w;
  }
  if (b.W > 0.0) {
    b.F /= b.W;
    b.G /= b.W;
  }
  return b;
}

// The zero of F on the ray o + t d (d unit) nearest its trilinear crossing at tSeed, by Newton:
// CELL_HIT with the hit and the unit normal facing the ray; CELL_NO_FITS where no fit covers the
// crossing itself (the fits hold no surface there: a noise blob the PSS smooths away); CELL_FAILED
// where the ray grazes the blend, leaves the fits, or its zero lies further than uCellMaxShift from
// the crossing.
int cellSurfaceHit(vec3 o, vec3 d, real tSeed, OUT(vec3) hit, OUT(vec3) normal) {
  hit = o + tSeed * d;
  normal = vec3(0.0);
  real t = tSeed;
  for (int it = 0; it < CELL_NEWTON_ITERATIONS; ++it) {
    CellBlend b = cellBlendAt(o + t * d);
    if (!(b.W >= CELL_WEIGHT_FLOOR)) return it == 0 ? CELL_NO_FITS : CELL_FAILED;
    real slope = dot(b.G, d);
    if (!(abs(slope) > CELL_MIN_SLOPE * length(b.G))) return CELL_FAILED;
    real dt = -b.F / slope;
    t += dt;
    if (!(abs(t - tSeed) <= uCellMaxShift)) return CELL_FAILED;
    if (abs(dt) <= uCellTolerance) {
      CellBlend at = cellBlendAt(o + t * d);
      if (!(at.W >= CELL_WEIGHT_FLOOR) || !(length(at.G) > 0.0)) return CELL_FAILED;
      hit = o + t * d;
      normal = normalize(at.G);
      if (dot(normal, d) > 0.0) normal = -normal;
      return CELL_HIT;
    }
  }
  return CELL_FAILED;
}
