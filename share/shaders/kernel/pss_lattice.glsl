// The point-set-surface projection of paper 001 (sections 4 and 5.1) on the voxel lattice, in the
// kernel dialect: the GPU's per-fragment projection and, compiled as C++ in double, the CPU
// reference it is tested against. It needs a lattice provider declared before it:
//   ivec3 uDims; vec3 uOrigin, uSpacing; real uMaxGradient;   the grid (world mm)
//   bool kSurfaceGradient, kMethodCorrector;                  the variant
//   vec4 latticeTexel(ivec3 v)   value and gradient (world units) of a voxel
//   vec4 latticeSample(vec3 p)   trilinear value and gradient at a world point
// (share/shaders/kernel/lattice_texture.glsl on the GPU, core/pss_kernel.h on the CPU).

UNIFORM real uIso;          // iso-value v
UNIFORM real uThreshold;    // |v - f| <= it (iso) or |grad f|^2 / max^2 >= it (gradient)
UNIFORM real uKappa;        // g1 = exp(-(v - f)^2 / kappa)
UNIFORM real uH;            // smoothing length (mm)
UNIFORM real uB;            // slice spacing and the ball of re-intersection (mm)
UNIFORM real uEpsilon;      // acceptance ||P(r) - r|| <= epsilon (mm)
UNIFORM real uGuard;        // hit consistency |f(r) - v| / |grad f(r)| <= guard (mm)
UNIFORM real uBand;         // candidates need |v - f| / |grad f| <= band (mm; 0: off)
UNIFORM real uA1;           // corrector weights Q = a1 g + (1 - a1) g3
UNIFORM vec3 uWindowAxes;   // smooth window semi-axes along x, y, z (mm); 0: the box
UNIFORM real uMaxShift;     // bound on a projected voxel's shift (mm)
UNIFORM ivec3 uBoxHalf;     // the box's half widths in voxels along each axis
UNIFORM int uProjectVoxels; // fits see first-order projections of voxels (1) or their centres (0)
UNIFORM int uFitCrossings;  // iso-surfaces: fits see the iso-crossings of the lattice's edges instead
UNIFORM int uCrossingOrder;  // 1: crossings by linear interpolation along the edge; 2: by the quadratic the end derivatives give; 3: a blurred step where one fits
UNIFORM real uCrossingErrorScale;  // mm: a crossing's coarse-axis interpolation error this large halves its weight (0: off)
UNIFORM int uPredictorIterations;
UNIFORM int uCorrectorIterations;
UNIFORM int uCorrectorInnerIterations;
UNIFORM int uReintersections;
UNIFORM int uPolish;

// Work one projection did: tests assert that no loop ran past its bound.
struct KernelCounts {
  int predictor;         // t / normal iterations of the predictor
  int corrector;         // inner iterations over all corrector passes
  int brentEvaluations;  // energy evaluations over all Brent minimisations
  int events;            // EVENT_* bits
};

void countsInit(OUT(KernelCounts) c) {
  c.predictor = 0;
  c.corrector = 0;
  c.brentEvaluations = 0;
  c.events = 0;
}

void countsTakeMax(INOUT(KernelCounts) worst, IN(KernelCounts) c) {
  worst.predictor = max(worst.predictor, c.predictor);
  worst.corrector = max(worst.corrector, c.corrector);
  worst.brentEvaluations = max(worst.brentEvaluations, c.brentEvaluations);
  worst.events = worst.events | c.events;
}

// ---- the lattice as a neighbour provider ------------------------------------------------------

// g1 = exp(-(v - f)^2 / kappa) for iso-surfaces, g2 = |grad f|^2 / max |grad f|^2 for gradient
// surfaces (paper 001, section 4).
real featureWeight(vec4 texel) {
  if (kSurfaceGradient) {
    vec3 g = vec3(texel.y, texel.z, texel.w) / uMaxGradient;
    return dot(g, g);
  }
  real dv = uIso - texel.x;
  return exp(-dv * dv / uKappa);
}

// Where a voxel enters the fits: its centre (paper 001), or, for iso-surfaces with projected
// voxels (not in the paper, the default), its first-order projection onto the iso-surface
// p - (f(p) - v) grad f / |grad f|^2, shifted at most uMaxShift: voxel centres lie in a band
// around the surface and the lattice shows through the fits as terraces; their projections lie on it.
vec3 fitPoint(vec3 p, vec4 texel) {
  if (kSurfaceGradient || uProjectVoxels == 0) return p;
  vec3 g = vec3(texel.y, texel.z, texel.w);
  real g2 = dot(g, g);
  // A voxel without a gradient has no projection. The floor matters in float: below it (v - f)/g2
  // overflowed to infinity and met a zero component of g (inf x 0 = NaN in the fits).
  real floor2 = (ZERO_GRADIENT * uMaxGradient) * (ZERO_GRADIENT * uMaxGradient);
  if (!(g2 > floor2)) return p;
  vec3 shift = (texel.x - uIso) / g2 * g;
  real len = length(shift);
  if (len > uMaxShift) shift *= uMaxShift / len;
  return p - shift;
}

// The voxels around `centre` (no spatial search, paper 001, section 5.1), in physical space: an
// anisotropic grid has fewer voxels along its coarse axis, not a window stretched along it. The
// paper's box is the voxels within uBoxHalf of the nearest voxel; it jumps as the centre crosses
// a voxel boundary, and so do the fits (contour rings in the shading). The smooth window (not in
// the paper, the default) takes every voxel within rho mm of the centre, weighted
// (1 - d^2/rho^2)^2, which vanishes where voxels enter or leave.
void neighbourRange(vec3 centre, OUT(ivec3) lo, OUT(ivec3) hi) {
  vec3 idx = (centre - uOrigin) / uSpacing;
  if (uWindowAxes.x > 0.0) {
    vec3 extent = uWindowAxes / uSpacing;
    lo = ivec3(ceil(idx - extent));
    hi = ivec3(floor(idx + extent));
  } else {
    ivec3 ci = ivec3(floor(idx + 0.5));
    lo = ci - uBoxHalf;
    hi = ci + uBoxHalf;
  }
  lo = max(lo, ivec3(0));
  hi = min(hi, uDims - 1);
}

real windowWeight(vec3 fromCentre) {
  if (!(uWindowAxes.x > 0.0)) return 1.0;
  vec3 e = fromCentre / uWindowAxes;
  real u = 1.0 - dot(e, e);
  return u > 0.0 ? u * u : 0.0;
}

// Loop iterations this ray step has run (kernel/constants.glsl LOOP_BUDGET).
int kernelWork;
bool workLeft() { return kernelWork < LOOP_BUDGET; }

// The neighbours stored for the corrector: positions relative to the gather origin, feature
// weight times window, window, and squared length.
vec3 nbD[NB_MAX];
real nbG[NB_MAX];
real nbW[NB_MAX];
real nbSqLen[NB_MAX];
int nbCount;

// One fit point: to the plane fit, the quadric, or the stored neighbours, as `what` asks.
void feedFitPoint(vec3 d, real g, real w, int what, INOUT(PlaneFit) plane, INOUT(QuadricFit) quadric) {
  if ((what & GATHER_PLANE) != 0) planeFitAdd(plane, d, g);
  if ((what & GATHER_QUADRIC) != 0) quadricFitAdd(quadric, d, g);
  if ((what & GATHER_STORE) != 0 && nbCount < NB_MAX) {
    nbD[nbCount] = d;
    nbG[nbCount] = g;
    nbW[nbCount] = w;
    nbCount += 1;
  }
}

// How far a coarse axis's linear interpolation may misplace a crossing, as a weight (not in paper
// 001). Along an edge of length h the crossing is off by about f_aa h^2 t (1 - t) / (2 f_a), across
// the surface by f_aa h^2 t (1 - t) / (2 |grad f|) (f_a ~ |grad f| n_a), with f_aa h ~ the change of
// the Sobel derivative along the edge. An edge of the finest spacing would be off by (h_min / h)^2
// of that: only the excess counts, so an isotropic grid weighs every crossing alike. The weight
// 1 / (1 + (excess / uCrossingErrorScale)^2) lets the fine axes' crossings carry the fit where a
// coarse axis's step is wider than the surface's curvature allows (a 5 : 1 torus), and changes
// nothing where all crossings of the window are equally far off (a uniform factor).
real crossingErrorWeight(vec4 texel0, vec4 texel1, int axis, real t, real glen) {
  if (!(uCrossingErrorScale > 0.0) || !(glen > 0.0)) return 1.0;
  real finest = min(min(uSpacing.x, uSpacing.y), uSpacing.z);
  real fineRatio = finest / uSpacing[axis];
  real derivativeChange = abs(texel1[1 + axis] - texel0[1 + axis]);
  real excess = derivativeChange * uSpacing[axis] * t * (1.0 - t) / (2.0 * glen) * (1.0 - fineRatio * fineRatio);
  real e = excess / uCrossingErrorScale;
  return 1.0 / (1.0 + e * e);
}

// Where the iso-value crosses the edge from voxel v to v + 1 along `axis`, t in [0, 1], f0 and f1
// its ends' values (they straddle the iso-value): from the values along the edge's line
// (kernel/crossings.glsl), as far as the grid reaches.
real edgeCrossingParameter(ivec3 v, int axis, real f0, real f1) {
  ivec3 v1 = v;
  v1[axis] += 1;
  real t = (uIso - f0) / (f1 - f0);
  if (uCrossingOrder >= 2 && v[axis] > 0 && v1[axis] + 1 < uDims[axis]) {
    ivec3 vm = v, vp = v1;
    vm[axis] -= 1;
    vp[axis] += 1;
    // order 3 checks the step two voxels out on both sides (profileCrossing)
    bool six = uCrossingOrder >= 3 && vm[axis] > 0 && vp[axis] + 1 < uDims[axis];
    ivec3 vm2 = vm, vp2 = vp;
    vm2[axis] -= six ? 1 : 0;
    vp2[axis] += six ? 1 : 0;
    real fm2 = six ? latticeTexel(vm2).x : 0.0, f3 = six ? latticeTexel(vp2).x : 0.0;
    t = crossingAlongEdge(fm2, latticeTexel(vm).x, f0, f1, latticeTexel(vp).x, f3, six, uIso, uCrossingOrder);
  }
  return t;
}

// The iso-crossing on the edge from voxel v (at p, texel0) to v + 1 along `axis` (not in paper
// 001): where the value passes the iso-value between the two, by linear interpolation — a point of
// the trilinear iso-surface the ray caster shows, whatever the spacing, where a voxel's
// first-order projection needs a gradient that a coarse axis under-samples. It lies on the
// iso-surface, so its feature weight is one: it weighs its window weight times its facing. A
// crossing whose interpolated gradient turns away from `facing` (the current normal) belongs to
// another wall (a thin shell's inner side, the far side of a plate): its weight falls linearly
// from 1 at cos = CROSSING_FACING to 0 at 90 degrees, so close walls do not pull the fit between
// them, and no crossing switches on or off abruptly as the normal turns.
void feedCrossing(ivec3 v, vec3 p, vec4 texel0, int axis, vec3 centre, vec3 relativeTo, vec3 facing, int what,
                  INOUT(PlaneFit) plane, INOUT(QuadricFit) quadric) {
  ivec3 v1 = v;
  v1[axis] += 1;
  if (v1[axis] >= uDims[axis]) return;
  vec4 texel1 = latticeTexel(v1);
  real f0 = texel0.x, f1 = texel1.x;
  if ((f0 < uIso) == (f1 < uIso)) return;
  // the provider may hold the edge's crossing already (the CPU's table for the cell fits' build)
  real t = tabledEdgeCrossing(v, axis);
  if (t < 0.0) t = edgeCrossingParameter(v, axis, f0, f1);
  vec3 g = mix(vec3(texel0.y, texel0.z, texel0.w), vec3(texel1.y, texel1.z, texel1.w), t);
  real glen = length(g);
  real facingWeight = glen > 0.0 ? clamp(dot(g, facing) / (CROSSING_FACING * glen), 0.0, 1.0) : 1.0;
  if (!(facingWeight > 0.0)) return;
  vec3 c = p;
  c[axis] += t * uSpacing[axis];
  real w = windowWeight(c - centre) * facingWeight * crossingErrorWeight(texel0, texel1, axis, t, glen);
  if (w > 0.0) feedFitPoint(c - relativeTo, w, w, what, plane, quadric);
}

// A voxel's three forward edges, written out: a loop here would count against llvmpipe's
// 65535 loop iterations per shader invocation (README, GL facts).
void feedCrossings(ivec3 v, vec3 p, vec4 texel0, vec3 centre, vec3 relativeTo, vec3 facing, int what, INOUT(PlaneFit) plane,
                   INOUT(QuadricFit) quadric) {
  feedCrossing(v, p, texel0, 0, centre, relativeTo, facing, what, plane, quadric);
  feedCrossing(v, p, texel0, 1, centre, relativeTo, facing, what, plane, quadric);
  feedCrossing(v, p, texel0, 2, centre, relativeTo, facing, what, plane, quadric);
}

// The one loop over a lattice neighbourhood: every voxel of the window around `centre`, as a fit
// point relative to `relativeTo` with weight window x feature (or its edges' iso-crossings facing
// `facing`), fed to what `what` asks for.
void gatherLattice(vec3 centre, vec3 relativeTo, vec3 facing, int what, INOUT(PlaneFit) plane, INOUT(QuadricFit) quadric) {
  ivec3 lo, hi;
  neighbourRange(centre, lo, hi);
  if ((what & GATHER_STORE) != 0) nbCount = 0;
  for (int z = lo.z; z <= hi.z && workLeft(); ++z) {
    kernelWork += 1;
    for (int y = lo.y; y <= hi.y && workLeft(); ++y) {
      kernelWork += 1;
      for (int x = lo.x; x <= hi.x && workLeft(); ++x) {
        kernelWork += 1;
        ivec3 v = ivec3(x, y, z);
        vec3 p = uOrigin + vec3(v) * uSpacing;
        vec4 texel = latticeTexel(v);
        if (uFitCrossings != 0 && !kSurfaceGradient) {
          feedCrossings(v, p, texel, centre, relativeTo, facing, what, plane, quadric);
          continue;
        }
        real w = windowWeight(p - centre);
        if (!(w > 0.0)) continue;
        feedFitPoint(fitPoint(p, texel) - relativeTo, w * featureWeight(texel), w, what, plane, quadric);
      }
    }
  }
}

// ---- predictor ------------------------------------------------------------------------------

// Predictor (WLS), paper 001 section 5.1: t minimising eq. 3 with weights g_j about r (closed
// form), the normal from the covariance about q = r + t n (inverse power), iterated until t
// settles; then the height quadric with weights g_j at q.
int predictorProject(vec3 r, OUT(LocalPolynomial) poly, INOUT(KernelCounts) counts) {
  vec4 s = latticeSample(r);
  vec3 g = vec3(s.y, s.z, s.w);
  real glen = length(g);
  poly.q = r;
  poly.n = vec3(0.0, 0.0, 1.0);
  poly.u = vec3(1.0, 0.0, 0.0);
  poly.w = vec3(0.0, 1.0, 0.0);
  poly.coeff = vec4(0.0);
  if (!(uMaxGradient > 0.0) || !(glen > ZERO_GRADIENT * uMaxGradient)) return STATUS_ZERO_GRADIENT;
  vec3 n = g / glen;
  vec3 q = r;
  real t = 0.0;
  PlaneFit plane;
  QuadricFit quadric;
  int fit = FIT_NEED_ANOTHER_PASS;
  // The paper's box follows q to the nearest voxel and jumps with it: the iteration then swings
  // between two boxes and never settles (a quarter of the candidates on a sphere). The box stays
  // on r's voxel while t and n iterate; the smooth window moves with q (its weights do not jump).
  const bool box = !(uWindowAxes.x > 0.0);
  for (int it = 0; it < uPredictorIterations && fit == FIT_NEED_ANOTHER_PASS; ++it) {
    kernelWork += 1 + EIGENVECTOR_WORK;
    counts.predictor += 1;
    planeFitInit(plane);
    gatherLattice(box ? r : q, r, n, GATHER_PLANE, plane, quadric);
    if (planeFitFinalize(plane) != FIT_OK) return STATUS_NO_WEIGHT;
    real tNew = planeFitOffset(plane, n);
    vec3 nNew = smallestEigenvector(planeFitCovarianceAbout(plane, tNew * n), n);
    if (dot(nNew, n) < 0.0) nNew = -nNew;
    q = r + tNew * n;
    fit = abs(tNew - t) < SETTLE_TOLERANCE * uH ? FIT_OK : FIT_NEED_ANOTHER_PASS;
    t = tNew;
    n = nNew;
  }
  if (fit != FIT_OK) counts.events = counts.events | EVENT_PREDICTOR_UNSETTLED;
  quadricFitInit(quadric, q, n, uH);
  gatherLattice(q, q, n, GATHER_QUADRIC, plane, quadric);
  kernelWork += SOLVE4_WORK;
  int status = quadricFitFinalize(quadric);
  poly = quadric.poly;
  if (status == FIT_TOO_FEW) return STATUS_NO_WEIGHT;
  if (status == FIT_SINGULAR) counts.events = counts.events | EVENT_POLYNOMIAL_SINGULAR;
  return STATUS_HIT;
}

// ---- corrector ------------------------------------------------------------------------------

// Eq. 4 of paper 001 and its derivative in t: E(t) = sum Q_i(t) (<n, p_i - P> - t)^2 with
// Q_i = a1 g_i + a2 exp(-|p_i - (P + t n)|^2 / h^2), over the stored neighbours.
real correctorEnergy(real t, vec3 n, OUT(real) dE) {
  real invH2 = 1.0 / (uH * uH);
  real a2 = 1.0 - uA1;
  real E = 0.0;
  dE = 0.0;
  for (int i = 0; i < nbCount && workLeft(); ++i) {
    kernelWork += 1;
    real delta = dot(n, nbD[i]);
    real e = delta - t;
    real g3 = exp(-(nbSqLen[i] - 2.0 * t * delta + t * t) * invH2);
    real Q = uA1 * nbG[i] + a2 * nbW[i] * g3;
    real dQ = a2 * nbW[i] * g3 * 2.0 * e * invH2;
    E += Q * e * e;
    dE += dQ * e * e - 2.0 * Q * e;
  }
  return E;
}

// Corrector (MLS), paper 001 section 5.1: t minimising eq. 4 by Brent with derivatives on
// [-b, b], the normal from the Q-weighted covariance about P(r) (as Amenta & Kil), iterated; the
// final height quadric with weights Q.
int correctorProject(INOUT(LocalPolynomial) poly, INOUT(KernelCounts) counts) {
  vec3 P = polynomialProjection(poly);
  vec3 n = poly.n;
  PlaneFit plane;
  QuadricFit quadric;
  gatherLattice(P, P, n, GATHER_STORE, plane, quadric);
  real invH2 = 1.0 / (uH * uH);
  real a2 = 1.0 - uA1;
  for (int i = 0; i < nbCount && workLeft(); ++i) {
    kernelWork += 1;
    nbSqLen[i] = dot(nbD[i], nbD[i]);
  }
  real t = 0.0;
  bool settled = false;
  for (int it = 0; it < uCorrectorInnerIterations && !settled; ++it) {
    kernelWork += 1 + EIGENVECTOR_WORK;
    counts.corrector += 1;
    BrentSearch search;
    real x0 = clamp(t, -uB, uB);
    real d0;
    real f0 = correctorEnergy(x0, n, d0);
    brentStart(search, -uB, uB, x0, f0, d0, BRENT_TOLERANCE * uH, BRENT_MAX_ITERATIONS);
    for (int k = 0; k < BRENT_MAX_ITERATIONS && workLeft(); ++k) {
      kernelWork += 1;
      if (!brentPropose(search)) break;
      real du;
      real fu = correctorEnergy(search.u, n, du);
      brentTell(search, fu, du);
    }
    counts.brentEvaluations += search.evaluations;
    if (!search.converged) counts.events = counts.events | EVENT_BRENT_UNCONVERGED;
    real tNew = search.x;
    planeFitInit(plane);
    for (int i = 0; i < nbCount && workLeft(); ++i) {
      kernelWork += 1;
      real delta = dot(n, nbD[i]);
      real Q = uA1 * nbG[i] + a2 * nbW[i] * exp(-(nbSqLen[i] - 2.0 * tNew * delta + tNew * tNew) * invH2);
      planeFitAdd(plane, nbD[i], Q);
    }
    if (planeFitFinalize(plane) != FIT_OK) return STATUS_NO_WEIGHT;
    vec3 nNew = smallestEigenvector(plane.S2, n);  // the covariance about P itself
    if (dot(nNew, n) < 0.0) nNew = -nNew;
    settled = abs(tNew - t) < SETTLE_TOLERANCE * uH;
    t = tNew;
    n = nNew;
  }
  if (!settled) counts.events = counts.events | EVENT_CORRECTOR_UNSETTLED;
  vec3 q = P + t * n;
  quadricFitInit(quadric, q, n, uH);
  for (int i = 0; i < nbCount && workLeft(); ++i) {
    kernelWork += 1;
    vec3 dq = nbD[i] - t * n;
    quadricFitAdd(quadric, dq, uA1 * nbG[i] + a2 * nbW[i] * exp(-dot(dq, dq) * invH2));
  }
  kernelWork += SOLVE4_WORK;
  int status = quadricFitFinalize(quadric);
  poly = quadric.poly;
  if (status == FIT_TOO_FEW) return STATUS_NO_WEIGHT;
  if (status == FIT_SINGULAR) counts.events = counts.events | EVENT_POLYNOMIAL_SINGULAR;
  return STATUS_HIT;
}

// The predictor, then the corrector's passes when the variant has them.
int pssProject(vec3 r, OUT(LocalPolynomial) poly, INOUT(KernelCounts) counts) {
  int status = predictorProject(r, poly, counts);
  if (kMethodCorrector)
    for (int i = 0; i < uCorrectorIterations && status == STATUS_HIT; ++i) {
      kernelWork += 1;
      status = correctorProject(poly, counts);
    }
  return workLeft() ? status : STATUS_BUDGET;  // loops cut short: the fit is not to be used
}

// ---- the ray ----------------------------------------------------------------------------------

// The candidate test of the slice passes: the feature threshold of paper 001 (section 5.1) and,
// for iso-surfaces, the distance band |v - f(r)| / |grad f(r)| <= band (not in the paper: in flat
// regions whose values sit within tau of the iso it skips the projection).
bool pssIsCandidate(vec3 r) {
  vec4 s = latticeSample(r);
  vec3 g = vec3(s.y, s.z, s.w);
  if (kSurfaceGradient) {
    if (!(uMaxGradient > 0.0)) return false;
    vec3 gn = g / uMaxGradient;
    return dot(gn, gn) >= uThreshold;
  }
  real dv = abs(uIso - s.x);
  if (!(dv <= uThreshold)) return false;
  return !(uBand > 0.0) || dv <= uBand * length(g);
}

// The consistency guard (not in paper 001): a fit through a few noise voxels in empty space can
// pass epsilon, so the volume itself must agree that r is near the surface.
bool pssGuardAccepts(vec3 r) {
  vec4 s = latticeSample(r);
  vec3 g = vec3(s.y, s.z, s.w);
  if (kSurfaceGradient) {
    if (!(uMaxGradient > 0.0)) return false;
    vec3 gn = g / uMaxGradient;
    return dot(gn, gn) >= GUARD_GRADIENT_FRACTION * uThreshold;
  }
  return abs(s.x - uIso) <= uGuard * length(g);
}

struct RayStepResult {
  int status;
  vec3 hit;
  vec3 normal;       // unit, facing the ray
  int projections;   // projections that completed (restarts included)
  KernelCounts worst;  // the largest counts of any one projection; events of all of them
};

// The per-fragment ray logic of paper 001, section 5.1, at a candidate r on the ray with unit
// direction dir: accept r when ||P(r) - r|| <= epsilon, else restart from the ray-polynomial
// intersection while it stays inside the ball of radius b around r (bounded), then the guard.
RayStepResult pssRayStep(vec3 r, vec3 dir) {
  RayStepResult res;
  res.status = STATUS_EXHAUSTED;
  res.hit = vec3(0.0);
  res.normal = vec3(0.0);
  res.projections = 0;
  countsInit(res.worst);
  kernelWork = 0;
  for (int attempt = 0; attempt <= uReintersections; ++attempt) {
    kernelWork += 1;
    LocalPolynomial poly;
    KernelCounts counts;
    countsInit(counts);
    int status = pssProject(r, poly, counts);
    countsTakeMax(res.worst, counts);
    if (status != STATUS_HIT) {
      res.status = status;
      return res;
    }
    res.projections += 1;
    if (length(polynomialProjection(poly) - r) <= uEpsilon) {
      if (!pssGuardAccepts(r)) {
        res.status = STATUS_GUARD_REJECTED;
        return res;
      }
      // Polish (not in paper 001): the accepted r lies on a slice, and a fit depends a little on
      // where it started, so hits and normals taken at r follow the slice phase (contour rings in
      // the shading). Move r onto the ray-polynomial intersection and fit once more there.
      real sPolish;
      if (uPolish != 0 && intersectRayPolynomial(poly, r, dir, sPolish) && abs(sPolish) <= uEpsilon) {
        LocalPolynomial again;
        KernelCounts againCounts;
        countsInit(againCounts);
        int againStatus = pssProject(r + sPolish * dir, again, againCounts);
        countsTakeMax(res.worst, againCounts);
        if (againStatus == STATUS_HIT) {
          res.projections += 1;
          r += sPolish * dir;
          poly = again;
        }
      }
      vec3 o = r - poly.q;
      vec3 nrm = polynomialNormalAt(poly, dot(o, poly.u), dot(o, poly.w));
      res.normal = dot(nrm, dir) > 0.0 ? -nrm : nrm;
      res.hit = r;
      res.status = STATUS_HIT;
      return res;
    }
    real s;
    if (!intersectRayPolynomial(poly, r, dir, s)) {
      res.status = STATUS_NO_INTERSECTION;
      return res;
    }
    if (abs(s) > uB) {
      res.status = STATUS_LEFT_BALL;
      return res;
    }
    r += s * dir;
  }
  return res;
}
