// Ray tracing the point set surface of a point cloud (paper 001, section 5.2), in the kernel
// dialect: one source for the CPU reference (double) and the GPU pass (float). Where the paper
// spreads each step over render passes because it had no range query on the GPU, this runs them
// in one invocation per ray over a uniform grid uploaded as storage buffers (its "beyond the
// paper"): exact neighbour sets instead of discs of radius 2h.
//   1. Initial approximation (once per cloud): at each point p_i the normal of the weighted
//      covariance of its neighbours and the height quadric z = A x^2 + B y^2 + C x y + D over
//      that plane (paper 001 eq. 2 with t = 0).
//   2. Intersection: where the ray meets a point's quadric inside the ball of radius b around the
//      point (the paper's view-aligned discs, nearest by depth; the nearest ball is found by its
//      tangent plane here, see pointNearestPlane).
//   3. Projection, repeated: at the ray's point r the covariance of the neighbours within 2h
//      (Gaussian weights exp(-d^2/h^2)) gives n by inverse power, the quadric in the frame (r, n)
//      gives the projection r + D n; within epsilon r is the hit, else the ray's intersection
//      with that quadric is the next r, unless it leaves POINT_BALL_SLACK times the first ball:
//      the paper kills such a fragment, which leaves pinholes where a ray grazes a ball's rim;
//      here the first intersection is drawn instead (POINT_INITIAL, counted). Where the first
//      ball's quadric misses the ray too (past an outline inside the image), the ray goes on to
//      the balls behind it (pointProjectLayers).
// The covariance is taken about the neighbours' weighted mean, not about r as the paper's t = 0
// does: about r it gains W (m - r)(m - r)^T, which tilts n wherever r is off the surface.
// It needs a grid provider declared before it:
//   vec3 uPgOrigin; real uPgCell; ivec3 uPgDims;      the grid (world mm; cells of side uPgCell)
//   vec3 gridPoint(int slot)                         the points, sorted by cell
//   int gridCellStart(int cell)                      the first slot of a cell (cell + 1: its end)
//   int ballCellStart(int cell)                      a cell's first entry in the ball lists (cell + 1: its end)
//   int ballEntry(int k, OUT(vec3) centre)           an entry: the slot of a point whose ball of radius b
//                                                    touches the cell, and the point (stored with it:
//                                                    a cell's entries are read in sequence, not by slot)
//   bool pointPolynomialAt(int slot, OUT(LocalPolynomial) p)  step 1's fit, false where none

UNIFORM real uPointH;           // smoothing length h (mm)
UNIFORM real uPointBall;        // ball radius b (mm)
UNIFORM int uPointIterations;   // projections per ray (the paper's 2-3)

int pointCellIndex(ivec3 c) { return (c.z * uPgDims.y + c.y) * uPgDims.x + c.x; }

ivec3 pointCellOf(vec3 x) { return clamp(ivec3(floor((x - uPgOrigin) / uPgCell)), ivec3(0), uPgDims - 1); }

// The MLS fit at x (paper 001 eq. 2 and section 5.1's height quadric): the covariance of the
// neighbours within POINT_NEIGHBOUR_RADIUS h gives the normal (started from `guess`), the quadric
// in the frame (x, n) the projection. Returns FIT_OK, FIT_TOO_FEW, or STATUS_BUDGET.
int pointLocalFit(vec3 x, vec3 guess, OUT(LocalPolynomial) poly, INOUT(int) budget) {
  real radius = POINT_NEIGHBOUR_RADIUS * uPointH;
  real r2 = radius * radius;
  real invH2 = 1.0 / (uPointH * uPointH);
  ivec3 lo = pointCellOf(x - vec3(radius));
  ivec3 hi = pointCellOf(x + vec3(radius));
  PlaneFit plane;
  planeFitInit(plane);
  QuadricFit quadric;
  quadricFitInit(quadric, x, guess, uPointH);  // set again once the normal is known
  // The first walk keeps what it found (up to POINT_STORED neighbours) for the quadric; only a
  // neighbourhood larger than that is walked again.
  vec4 stored[POINT_STORED];
  int kept = 0;
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      if (plane.count < POINT_MIN_NEIGHBOURS || planeFitFinalize(plane) != FIT_OK) return FIT_TOO_FEW;
      vec3 mean = plane.S1 / plane.W;
      vec3 n = smallestEigenvector(planeFitCovarianceAbout(plane, mean), guess);
      quadricFitInit(quadric, x, n, uPointH);
      if (plane.count <= POINT_STORED) {
        for (int i = 0; i < kept; ++i) {
          if (--budget <= 0) return STATUS_BUDGET;
          quadricFitAdd(quadric, vec3(stored[i]), stored[i].w);
        }
        break;
      }
    }
    // The cells of a row (x fastest) hold consecutive slots: one range a row.
    for (int z = lo.z; z <= hi.z; ++z)
      for (int y = lo.y; y <= hi.y; ++y) {
        int end = gridCellStart(pointCellIndex(ivec3(hi.x, y, z)) + 1);
        for (int s = gridCellStart(pointCellIndex(ivec3(lo.x, y, z))); s < end; ++s) {
          if (--budget <= 0) return STATUS_BUDGET;
          vec3 d = gridPoint(s) - x;
          real d2 = dot(d, d);
          if (d2 > r2) continue;
          real w = exp(-d2 * invH2);
          if (pass == 0) {
            planeFitAdd(plane, d, w);
            if (kept < POINT_STORED) {
              stored[kept] = vec4(d, w);
              ++kept;
            }
          } else {
            quadricFitAdd(quadric, d, w);
          }
        }
      }
  }
  quadricFitFinalize(quadric);  // a singular system keeps its regularised solution
  poly = quadric.poly;
  return FIT_OK;
}

// Slab test of the ray o + t d against the grid's box: false when it misses, else [t0, t1].
bool pointGridRange(vec3 o, vec3 d, OUT(real) t0, OUT(real) t1) {
  vec3 lo = uPgOrigin, hi = uPgOrigin + vec3(uPgDims) * uPgCell;
  t0 = 0.0;
  t1 = 1e30;
  for (int a = 0; a < 3; ++a) {
    if (abs(d[a]) < 1e-30) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    real ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    t0 = max(t0, min(ta, tb));
    t1 = min(t1, max(ta, tb));
  }
  return t0 <= t1;
}

// Step 2, the nearest ball: where the ray first meets a point's tangent plane inside the point's
// ball, walking the grid's cells front to back (3D DDA). A plane hit at t lies in the cell the
// walk is in at t, so the first cell whose exit lies beyond the best hit ends the walk. slotHit < 0
// when none. From a cell that lists no ball the walk crosses the cube of cells within its reach
// - 1 (none lists a ball: ballCellReach) in one step and enters the cell beyond the face it
// leaves by; the cells it lists are those the plain walk would meet. Planes, not the paper's quadrics: the same work in every lane (a division, where
// the quadric's root costs a square root and branches; 62 of them a ray on the bunny).
// Only hits beyond tMin count (0: in front of the eye; past a ball the ray has left: the layer
// behind it).
bool pointNearestPlaneBeyond(vec3 o, vec3 d, real tMin, OUT(real) tHit, OUT(int) slotHit, INOUT(int) budget) {
  tHit = 1e30;
  slotHit = -1;
  real t0, t1;
  if (!pointGridRange(o, d, t0, t1)) return false;
  t0 = max(t0, tMin);
  if (t0 > t1) return false;
  real b2 = uPointBall * uPointBall;
  ivec3 cell = pointCellOf(o + t0 * d);
  ivec3 stepDir = ivec3(d.x >= 0.0 ? 1 : -1, d.y >= 0.0 ? 1 : -1, d.z >= 0.0 ? 1 : -1);
  vec3 tNext, tDelta;
  for (int a = 0; a < 3; ++a) {
    if (abs(d[a]) < 1e-30) {
      tNext[a] = 1e30;
      tDelta[a] = 1e30;
      continue;
    }
    real edge = uPgOrigin[a] + real(cell[a] + (stepDir[a] > 0 ? 1 : 0)) * uPgCell;
    tNext[a] = (edge - o[a]) / d[a];
    tDelta[a] = uPgCell / abs(d[a]);
  }
  for (;;) {
    if (--budget <= 0) return false;
    int c = pointCellIndex(cell);
    int reach = ballCellReach(c);
    if (reach > 1) {
      real tCube = 1e30;
      int axis = 0;
      for (int a = 0; a < 3; ++a) {
        if (abs(d[a]) < 1e-30) continue;
        real face = uPgOrigin[a] + real(cell[a] + (stepDir[a] > 0 ? reach : 1 - reach)) * uPgCell;
        real ta = (face - o[a]) / d[a];
        if (ta < tCube) {
          tCube = ta;
          axis = a;
        }
      }
      if (slotHit >= 0 && tHit <= tCube) return true;
      if (tCube > t1) return slotHit >= 0;
      // The cell beyond the face: along the exit axis by reach, across it where the ray is then,
      // kept inside the cube (rounding) so no cell outside it is passed over.
      vec3 at = o + tCube * d;
      ivec3 next = cell;
      for (int a = 0; a < 3; ++a) {
        if (a == axis) {
          next[a] = cell[a] + stepDir[a] * reach;
        } else {
          int inside = int(floor((at[a] - uPgOrigin[a]) / uPgCell));
          next[a] = clamp(inside, cell[a] - (reach - 1), cell[a] + (reach - 1));
        }
      }
      if (next[axis] < 0 || next[axis] >= uPgDims[axis]) return slotHit >= 0;
      cell = clamp(next, ivec3(0), uPgDims - 1);
      for (int a = 0; a < 3; ++a) {
        if (abs(d[a]) < 1e-30) continue;
        real edge = uPgOrigin[a] + real(cell[a] + (stepDir[a] > 0 ? 1 : 0)) * uPgCell;
        tNext[a] = (edge - o[a]) / d[a];
      }
      continue;
    }
    int end = ballCellStart(c + 1);
    for (int k = ballCellStart(c); k < end; ++k) {
      if (--budget <= 0) return false;
      vec3 centre;
      int slot = ballEntry(k, centre);
      real tc = dot(centre - o, d);  // the ray's point nearest the ball's centre
      vec3 rc = o + tc * d;
      if (dot(rc - centre, rc - centre) > b2 || tc - uPointBall > tHit) continue;
      LocalPolynomial p;
      if (!pointPolynomialAt(slot, p)) continue;
      real dn = dot(d, p.n);
      real t = abs(dn) > POINT_GRAZING ? dot(p.q - o, p.n) / dn : tc;
      vec3 x = o + t * d;
      if (t > tMin && t < tHit && dot(x - centre, x - centre) <= b2) {
        tHit = t;
        slotHit = slot;
      }
    }
    real tExit = min(tNext.x, min(tNext.y, tNext.z));
    if (slotHit >= 0 && tHit <= tExit) return true;
    if (tExit > t1) return slotHit >= 0;
    int axis = tNext.x == tExit ? 0 : (tNext.y == tExit ? 1 : 2);
    cell[axis] += stepDir[axis];
    if (cell[axis] < 0 || cell[axis] >= uPgDims[axis]) return slotHit >= 0;
    tNext[axis] += tDelta[axis];
  }
}

bool pointNearestPlane(vec3 o, vec3 d, OUT(real) tHit, OUT(int) slotHit, INOUT(int) budget) {
  return pointNearestPlaneBeyond(o, d, 0.0, tHit, slotHit, budget);
}

// The ray's tangent-plane hit on a ball's plane: pointNearestPlane's t for that ball.
real pointPlaneHit(vec3 o, vec3 d, int slot) {
  LocalPolynomial p;
  pointPolynomialAt(slot, p);
  real dn = dot(d, p.n);
  return abs(dn) > POINT_GRAZING ? dot(p.q - o, p.n) / dn : dot(gridPoint(slot) - o, d);
}

// Step 2, the first intersection: the ray against the chosen ball's quadric from its plane hit at
// tHit. onQuadric is false where that root is missing or lies beyond POINT_BALL_SLACK balls (past
// a silhouette the plane reaches further than the surface): the plane hit then only seeds the
// projection, and is not drawn in its place.
void pointQuadricFromPlane(vec3 o, vec3 d, int slot, INOUT(real) tHit, OUT(bool) onQuadric) {
  onQuadric = false;
  LocalPolynomial p;
  if (!pointPolynomialAt(slot, p)) return;  // never: a ball is chosen only with its quadric
  vec3 centre = gridPoint(slot);
  real s;
  if (intersectRayPolynomial(p, o + tHit * d, d, s)) {
    vec3 x = o + (tHit + s) * d;
    onQuadric = tHit + s > 0.0 && dot(x - centre, x - centre) <= POINT_BALL_SLACK * POINT_BALL_SLACK * uPointBall * uPointBall;
    if (onQuadric) tHit += s;
  }
}

// Step 2 from the walk: the nearest ball, then its quadric; false when the ray meets no ball.
bool pointFirstIntersection(vec3 o, vec3 d, OUT(real) tHit, OUT(int) slotHit, OUT(bool) onQuadric, INOUT(int) budget) {
  onQuadric = false;
  if (!pointNearestPlane(o, d, tHit, slotHit, budget)) return false;
  pointQuadricFromPlane(o, d, slotHit, tHit, onQuadric);
  return true;
}

// Step 3 for one ray (d unit) from its first intersection at t on slot's ball: POINT_HIT,
// POINT_UNSETTLED or POINT_INITIAL with the hit and its unit normal facing the ray, or why there
// is none (POINT_MISSED, POINT_BUDGET).
int pointProjectRay(vec3 o, vec3 d, real t, int slot, bool onQuadric, INOUT(int) budget, OUT(vec3) hit, OUT(vec3) normal) {
  hit = vec3(0.0);
  normal = vec3(0.0);
  LocalPolynomial first;
  if (!pointPolynomialAt(slot, first)) return POINT_MISSED;  // never: a ball is chosen only with its quadric
  vec3 centre = gridPoint(slot);
  real b2 = uPointBall * uPointBall;
  vec3 r = o + t * d;
  vec3 guess = first.n;
  LocalPolynomial p = first;
  real tolerance = POINT_EPSILON * uPointH;
  vec3 r0 = r;
  bool drawInitial = false;
  for (int it = 0; it < uPointIterations; ++it) {
    int fit = pointLocalFit(r, guess, p, budget);
    if (fit == STATUS_BUDGET) return POINT_BUDGET;
    if (fit != FIT_OK) {
      drawInitial = true;
      break;
    }
    if (abs(p.coeff.w) < tolerance) {
      hit = r;
      normal = polynomialNormalAt(p, 0.0, 0.0);
      if (dot(normal, d) > 0.0) normal = -normal;
      return POINT_HIT;
    }
    real s;
    bool met = intersectRayPolynomial(p, r, d, s);
    vec3 next = r + s * d;
    if (!met || dot(next - centre, next - centre) > POINT_BALL_SLACK * POINT_BALL_SLACK * b2) {
      drawInitial = true;
      break;
    }
    r = next;
    guess = p.n;
  }
  if (drawInitial) {
    if (!onQuadric) return POINT_MISSED;  // no quadric holds the first point either: past a silhouette
    hit = r0;
    vec3 o1 = r0 - first.q;
    normal = polynomialNormalAt(first, dot(o1, first.u), dot(o1, first.w));
    if (dot(normal, d) > 0.0) normal = -normal;
    return POINT_INITIAL;
  }
  // The fixed number of passes ran out: the last intersection stands, as in the paper.
  hit = r;
  vec3 o2 = r - p.q;
  normal = polynomialNormalAt(p, dot(o2, p.u), dot(o2, p.w));
  if (dot(normal, d) > 0.0) normal = -normal;
  return POINT_UNSETTLED;
}

// Step 3 from the first intersection on slot's ball, and where that ball's surface lies past a
// silhouette (POINT_MISSED: an ear's rim before the body), again from the next ball the ray meets
// beyond the one it leaves, up to POINT_LAYERS balls: the paper kills such a fragment, which
// leaves a crack along every silhouette inside the image.
int pointProjectLayers(vec3 o, vec3 d, real t, int slot, bool onQuadric, INOUT(int) budget, OUT(vec3) hit, OUT(vec3) normal) {
  // One loop with the projection inlined once: on llvmpipe every copy of a branch's code costs
  // every pixel, taken or not. Behind a failed ball only a ball whose own quadric the ray meets is
  // projected from; the rest (the near sheet's rim, which the ray grazes ball after ball) are
  // walked past, up to POINT_RIM_SKIPS of them.
  int outcome = POINT_MISSED;
  int skips = 0;
  for (int layer = 0; layer < POINT_LAYERS; ++layer) {
    if (layer > 0) {
      for (;;) {
        vec3 centre = gridPoint(slot);
        real tc = dot(centre - o, d);
        vec3 rc = o + tc * d;
        real tExit = tc + sqrt(max(uPointBall * uPointBall - dot(rc - centre, rc - centre), 0.0));
        if (!pointNearestPlaneBeyond(o, d, max(tExit, t), t, slot, budget)) return budget <= 0 ? POINT_BUDGET : POINT_MISSED;
        pointQuadricFromPlane(o, d, slot, t, onQuadric);
        if (onQuadric) break;
        if (++skips > POINT_RIM_SKIPS) return POINT_MISSED;
      }
    }
    outcome = pointProjectRay(o, d, t, slot, onQuadric, budget, hit, normal);
    if (outcome != POINT_MISSED) break;
  }
  return outcome;
}

// Steps 2 and 3 for one ray (d unit), the nearest ball found by the walk.
int pointSurfaceHit(vec3 o, vec3 d, OUT(vec3) hit, OUT(vec3) normal) {
  int budget = POINT_LOOP_BUDGET;
  hit = vec3(0.0);
  normal = vec3(0.0);
  real t;
  int slot;
  bool onQuadric;
  if (!pointFirstIntersection(o, d, t, slot, onQuadric, budget)) return budget <= 0 ? POINT_BUDGET : POINT_MISSED;
  return pointProjectLayers(o, d, t, slot, onQuadric, budget, hit, normal);
}

// Steps 2 and 3 for one ray (d unit) whose nearest ball is given (the rasterised planes of
// point_plane.vert, which find what pointNearestPlane does).
int pointSurfaceHitOnBall(vec3 o, vec3 d, int slot, OUT(vec3) hit, OUT(vec3) normal) {
  int budget = POINT_LOOP_BUDGET;
  real t = pointPlaneHit(o, d, slot);
  bool onQuadric;
  pointQuadricFromPlane(o, d, slot, t, onQuadric);
  return pointProjectLayers(o, d, t, slot, onQuadric, budget, hit, normal);
}

// Where a secondary ray from a hit (unit normal n) along the unit direction e (<e, n> > 0) starts:
// on that ray itself, far enough along it to stand POINT_SECONDARY_OFFSET balls off the surface, so
// the quadrics through the hit are not met again; moving the start along n instead would trace a
// parallel ray 2b to the side, which misplaces shadows and mirror images by as much. The distance
// is capped where e grazes the surface (<e, n> below 1/4).
vec3 secondaryOrigin(vec3 hit, vec3 n, vec3 e) {
  return hit + (POINT_SECONDARY_OFFSET * uPointBall / max(dot(e, n), 0.25)) * e;
}

// A hard shadow (beyond the paper, which cast shadow rays by brute force): whether the ray from a
// hit towards a directional light l (unit) meets the surface (starting at secondaryOrigin). A side
// turned away from the light is in its own shadow (unlit by Phong anyway).
bool pointInShadow(vec3 hit, vec3 n, vec3 l) {
  real facing = dot(n, l);
  if (!(facing > 0.0)) return true;
  int budget = POINT_LOOP_BUDGET;
  real t;
  int slot;
  bool onQuadric;
  return pointFirstIntersection(secondaryOrigin(hit, n, l), l, t, slot, onQuadric, budget) && onQuadric;
}

// One mirror bounce (beyond the paper, which traced none): the ray from a hit along the incoming
// direction d (unit) reflected about the hit's unit normal n (facing d's origin), r = d - 2<d, n> n,
// from secondaryOrigin. The reflected hit and its normal facing the mirror ray, or false where
// that ray leaves the surface.
bool pointMirrorHit(vec3 hit, vec3 n, vec3 d, OUT(vec3) reflected, OUT(vec3) reflectedNormal) {
  vec3 r = d - 2.0 * dot(d, n) * n;
  int outcome = pointSurfaceHit(secondaryOrigin(hit, n, r), r, reflected, reflectedNormal);
  return outcome != POINT_MISSED && outcome != POINT_BUDGET;
}
