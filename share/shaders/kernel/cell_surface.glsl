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

UNIFORM real uCellTolerance;  // mm: Newton stops when a step moves the point less across the surface
UNIFORM real uCellMaxShift;   // mm: how far across the surface from its trilinear crossing the hit may lie

struct CellBlend {
  real F;      // the blended field at x (mm)
  vec3 G;      // the blend of the fits' gradients (a continuous normal field)
  real W;      // the weight of the corners that hold a fit
};

// One of the eight cell centres around x, with trilinear weight w, into the blend.
void blendCorner(vec3 x, ivec3 cell, real w, INOUT(CellBlend) b) {
  LocalPolynomial p;
  if (!cellFitAt(cell, p) || !(w > 0.0)) return;
  vec3 o = x - p.q;
  real u = dot(o, p.u), v = dot(o, p.w), z = dot(o, p.n);
  real A = p.coeff.x, B = p.coeff.y, C = p.coeff.z, D = p.coeff.w;
  b.F += w * (z - (A * u * u + B * v * v + C * u * v + D));
  b.G += w * (p.n - (2.0 * A * u + C * v) * p.u - (2.0 * B * v + C * u) * p.w);
  b.W += w;
}

// The eight corners written out, not looped: every loop iteration counts against llvmpipe's cap of
// 65535 per fragment group (README, GL facts), and Newton evaluates the blend up to nine times.
CellBlend cellBlendAt(vec3 x) {
  CellBlend b;
  b.F = 0.0;
  b.G = vec3(0.0);
  b.W = 0.0;
  vec3 idx = (x - uOrigin) / uSpacing - 0.5;  // cell c's centre is at index c + 1/2
  ivec3 c = ivec3(floor(idx));
  vec3 f = idx - vec3(c);
  vec3 g = vec3(1.0) - f;
  blendCorner(x, c, g.x * g.y * g.z, b);
  blendCorner(x, c + ivec3(1, 0, 0), f.x * g.y * g.z, b);
  blendCorner(x, c + ivec3(0, 1, 0), g.x * f.y * g.z, b);
  blendCorner(x, c + ivec3(1, 1, 0), f.x * f.y * g.z, b);
  blendCorner(x, c + ivec3(0, 0, 1), g.x * g.y * f.z, b);
  blendCorner(x, c + ivec3(1, 0, 1), f.x * g.y * f.z, b);
  blendCorner(x, c + ivec3(0, 1, 1), g.x * f.y * f.z, b);
  blendCorner(x, c + ivec3(1, 1, 1), f.x * f.y * f.z, b);
  if (b.W > 0.0) {
    b.F /= b.W;
    b.G /= b.W;
  }
  return b;
}

// The zero of F on x + s d between s = lo and hi, where F changes sign (F(lo) = fLo), by
// CELL_SCAN_BISECTIONS bisections: the offset s at the middle of the last bracket.
real bisectBlendSign(vec3 x, vec3 d, real lo, real hi, real fLo) {
  for (int i = 0; i < CELL_SCAN_BISECTIONS; ++i) {
    real mid = 0.5 * (lo + hi);
    CellBlend m = cellBlendAt(x + mid * d);
    if ((m.F < 0.0) == (fLo < 0.0)) {
      lo = mid;
      fLo = m.F;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

// Where Newton fails from the crossing (a ray grazing the blend at a silhouette, where F along the
// ray is nearly quadratic and a step overshoots, or a step that leaves the fits): the first sign
// change of F along the ray within the shift bounds around the crossing, sampled every
// CELL_SCAN_STEP of the largest shift and refined by bisection. A sign change across a jump of the
// blend (where corners without fits drop out) leaves |F| large at its end: no surface there. A ray
// that passes within CELL_GRAZE of the blend without crossing it (a silhouette) gets the surface
// point beside its closest approach.
int cellScanHit(vec3 seed, vec3 d, OUT(vec3) hit, OUT(vec3) normal) {
  CellBlend at = cellBlendAt(seed);
  real reach = CELL_MAX_ALONG * uCellMaxShift;
  if (at.W >= CELL_WEIGHT_FLOOR && length(at.G) > 0.0) {
    real cosine = abs(dot(at.G, d)) / length(at.G);
    if (cosine * reach > uCellMaxShift) reach = uCellMaxShift / cosine;
  }
  int steps = min(int(ceil(2.0 * reach / (CELL_SCAN_STEP * uCellMaxShift))), CELL_SCAN_STEPS);
  real step = 2.0 * reach / real(steps);
  bool have = false;
  real sPrev = 0.0, fPrev = 0.0;
  real sNear = 0.0, dNear = 1e30;
  for (int k = 0; k <= CELL_SCAN_STEPS; ++k) {
    if (k > steps) break;
    real s = -reach + real(k) * step;
    CellBlend b = cellBlendAt(seed + s * d);
    if (!(b.W >= CELL_WEIGHT_FLOOR)) {
      have = false;
      continue;
    }
    real gl = length(b.G);
    if (gl > 0.0 && abs(b.F) / gl < dNear) {
      dNear = abs(b.F) / gl;
      sNear = s;
    }
    if (have && ((fPrev < 0.0) != (b.F < 0.0))) {
      real sHit = bisectBlendSign(seed, d, sPrev, s, fPrev);
      CellBlend e = cellBlendAt(seed + sHit * d);
      if (e.W >= CELL_WEIGHT_FLOOR && length(e.G) > 0.0 && abs(e.F) <= CELL_SCAN_RESIDUAL * uCellMaxShift &&
          abs(sHit) * abs(dot(e.G, d)) / length(e.G) <= uCellMaxShift) {
        hit = seed + sHit * d;
        normal = normalize(e.G);
        if (dot(normal, d) > 0.0) normal = -normal;
        return CELL_HIT;
      }
    }
    have = true;
    sPrev = s;
    fPrev = b.F;
  }
  if (dNear <= CELL_GRAZE * uCellMaxShift) {
    // The closest approach, stepped onto the blend's surface across it: the pixel shows the
    // surface point beside the ray, not a point in the air.
    vec3 x = seed + sNear * d;
    CellBlend e = cellBlendAt(x);
    hit = x - (e.F / dot(e.G, e.G)) * e.G;
    normal = normalize(e.G);
    if (dot(normal, d) > 0.0) normal = -normal;
    return CELL_HIT;
  }
  return CELL_FAILED;
}

// The zero of F on the ray o + t d (d unit) nearest its trilinear crossing at tSeed, by Newton, and
// where Newton fails by a scan along the ray (cellScanHit): CELL_HIT with the hit and the unit
// normal facing the ray; CELL_NO_FITS where no fit covers the crossing itself (the fits hold no
// surface there: a noise blob the PSS smooths away); CELL_FAILED where F has no zero within
// uCellMaxShift of the crossing across the surface (and CELL_MAX_ALONG times that along the ray).
int cellSurfaceHit(vec3 o, vec3 d, real tSeed, OUT(vec3) hit, OUT(vec3) normal) {
  // Newton runs on the offset s from the crossing, not on t: t is the distance from the eye, and
  // in float at a metre from it a step of 1e-4 mm is below its resolution (the iteration then never
  // meets the tolerance on large volumes).
  vec3 seed = o + tSeed * d;
  hit = seed;
  normal = vec3(0.0);
  real s = 0.0;
  for (int it = 0; it < CELL_NEWTON_ITERATIONS; ++it) {
    CellBlend b = cellBlendAt(seed + s * d);
    if (!(b.W >= CELL_WEIGHT_FLOOR)) {
      if (it == 0) return CELL_NO_FITS;
      break;
    }
    real slope = dot(b.G, d);
    if (!(abs(slope) > CELL_MIN_SLOPE * length(b.G))) break;
    real ds = -b.F / slope;
    s += ds;
    // The shift is bounded across the surface, not along the ray: a ray that meets the surface at
    // a grazing angle runs far along it for a small offset between the two surfaces.
    real across = abs(s) * abs(slope) / length(b.G);
    if (!(across <= uCellMaxShift) || !(abs(s) <= CELL_MAX_ALONG * uCellMaxShift)) break;
    // Converged when the step moves the point less than the tolerance across the surface (at a
    // grazing angle float resolves the step along the ray no better than its noise / cos).
    // The normal is the blend's at the point before this last step: it moved less than the
    // tolerance (1e-4 h), which turns the normal by about that times the curvature, and a blend
    // there would be a quarter of the pass's Newton work.
    if (abs(ds) * abs(slope) / length(b.G) <= uCellTolerance) {
      hit = seed + s * d;
      normal = normalize(b.G);
      if (dot(normal, d) > 0.0) normal = -normal;
      return CELL_HIT;
    }
  }
  return cellScanHit(seed, d, hit, normal);
}

// Where a ray has no trilinear crossing, the fits' surface may still lie on it: the trilinear
// iso-surface of a smooth profile falls short of the truth at silhouettes (by a fraction of a pixel
// on isotropic voxels, more across coarse slices), and the fits, nearer the truth, reach past it.
// From the march's sample nearest the iso-value x, within uCellMaxShift of the trilinear surface
// (|f - iso| / |grad f|), F is sampled at five points from CELL_SILHOUETTE_REACH uCellMaxShift
// before x to as far after it along the ray, and the first sign change (the ray entering the
// blend's surface) is bisected. Only a real crossing counts (not the scan's closest approach: a ray
// that only passes near the blend here is a miss, or silhouettes would grow), and no Newton or
// scan runs: most such rays pass beside the surface, and they are many. Not in paper 001.
int cellSilhouetteHit(vec3 o, vec3 d, real tClosest, real across, OUT(vec3) hit, OUT(vec3) normal) {
  hit = o + tClosest * d;
  normal = vec3(0.0);
  if (!(across <= uCellMaxShift)) return CELL_FAILED;
  real reach = CELL_SILHOUETTE_REACH * uCellMaxShift;
  vec3 x = o + tClosest * d;
  // five samples from -reach to +reach: the first sign change between two with fits, in ray order
  real lo = 0.0, hi = 0.0, fLo = 0.0;
  bool found = false, have = false;
  real sPrev = 0.0, fPrev = 0.0;
  for (int k = 0; k < 5 && !found; ++k) {
    real sk = reach * (real(k) * 0.5 - 1.0);
    CellBlend b = cellBlendAt(x + sk * d);
    if (!(b.W >= CELL_WEIGHT_FLOOR)) {
      have = false;
      continue;
    }
    if (have && (fPrev < 0.0) != (b.F < 0.0)) {
      lo = sPrev;
      hi = sk;
      fLo = fPrev;
      found = true;
    }
    have = true;
    sPrev = sk;
    fPrev = b.F;
  }
  if (!found) return CELL_FAILED;
  real sHit = bisectBlendSign(x, d, lo, hi, fLo);
  CellBlend e = cellBlendAt(x + sHit * d);
  // a sign change across a jump of the blend (corners without fits dropping out) is no surface
  if (!(e.W >= CELL_WEIGHT_FLOOR) || !(length(e.G) > 0.0) || !(abs(e.F) <= CELL_SCAN_RESIDUAL * uCellMaxShift)) return CELL_FAILED;
  hit = x + sHit * d;
  normal = normalize(e.G);
  if (dot(normal, d) > 0.0) normal = -normal;
  return CELL_HIT;
}
