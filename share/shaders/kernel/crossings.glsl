// Where the iso-value crosses a lattice edge, from the values along the edge's line (not in paper
// 001; README "Beyond the paper"): shared by the lattice kernel's fit points (pss_lattice.glsl)
// and tested on its own (tests/crossing_test.cpp, and GPU against CPU in tests/twins_test.cpp).
// Pure functions of their arguments: no uniforms.

// erf(x) by Abramowitz and Stegun 7.1.26 (|error| < 1.5e-7): the same arithmetic in GLSL and C++.
real erfApprox(real x) {
  real ax = abs(x);
  real k = 1.0 / (1.0 + 0.3275911 * ax);
  real poly = ((((1.061405429 * k - 1.453152027) * k + 1.421413741) * k - 0.284496736) * k + 0.254829592) * k;
  real y = 1.0 - poly * exp(-ax * ax);
  return x < 0.0 ? -y : y;
}

// erf^-1(x) for |x| < 1 by Giles's single-precision polynomials ("Approximating the erfinv function",
// GPU Computing Gems, 2011; |erf(erfinvApprox(x)) - x| < 5e-8).
real erfinvApprox(real x) {
  real w = -log((1.0 - x) * (1.0 + x));
  real p;
  if (w < 5.0) {
    w = w - 2.5;
    p = 2.81022636e-08;
    p = 3.43273939e-07 + p * w;
    p = -3.5233877e-06 + p * w;
    p = -4.39150654e-06 + p * w;
    p = 0.00021858087 + p * w;
    p = -0.00125372503 + p * w;
    p = -0.00417768164 + p * w;
    p = 0.246640727 + p * w;
    p = 1.50140941 + p * w;
  } else {
    w = sqrt(w) - 3.0;
    p = -0.000200214257;
    p = 0.000100950558 + p * w;
    p = 0.00134934322 + p * w;
    p = -0.00367342844 + p * w;
    p = 0.00573950773 + p * w;
    p = -0.0076224613 + p * w;
    p = 0.00943887047 + p * w;
    p = 1.00167406 + p * w;
    p = 2.83297682 + p * w;
  }
  return p * x;
}

real normalCdf(real z) { return 0.5 + 0.5 * erfApprox(z * 0.70710678118654752); }

// The crossing of a blurred step (not in paper 001). A CT or MR edge is a step seen through the
// scanner's roughly Gaussian blur: f(x) = A + B Phi((x - mu) / s) along any line across it. Its
// differences over the three unit intervals around the edge (fm..f0, f0..f1, f1..f2) are then the
// Gaussian f' seen through a unit box, so their logarithms lie on a parabola: its vertex is mu, its
// curvature -1 / (2 (s^2 + 1/12)). With mu and s from them, A and B from f0 and f1 (and the values
// two voxels out on both sides within PROFILE_MAX_RESIDUAL of the step's), the crossing is
// mu + s sqrt(2) erf^-1(2 (iso - A) / B - 1): exact for such a profile, where the quadratic
// (crossingAlongEdge) is still off by 0.018 voxel peak to peak at a 0.75-voxel blur and the straight
// line by 0.055 (README "Beyond the paper"). Returns -1 where the six values are not one blurred step
// centred within the middle four: the caller keeps the quadratic.
real profileCrossing(real fm2, real fm, real f0, real f1, real f2, real f3, real iso) {
  real sgn = f1 > f0 ? 1.0 : -1.0;
  real d0 = sgn * (f0 - fm), d1 = sgn * (f1 - f0), d2 = sgn * (f2 - f1);
  if (!(d0 > PROFILE_MIN_STEP * d1) || !(d2 > PROFILE_MIN_STEP * d1)) return -1.0;
  real l0 = log(d0), l1 = log(d1), l2 = log(d2);
  real a = 0.5 * (l0 - 2.0 * l1 + l2);  // log d = a x^2 + b x + c at x = -1/2, 1/2, 3/2
  if (!(a < 0.0)) return -1.0;
  real b = 0.5 * (l2 - l0) - a;
  real mu = -b / (2.0 * a);
  real s2 = -0.5 / a - 1.0 / 12.0;
  if (!(abs(mu - 0.5) <= PROFILE_MAX_CENTRE) || !(s2 > PROFILE_MIN_BLUR * PROFILE_MIN_BLUR)) return -1.0;
  real s = sqrt(s2);
  real p0 = normalCdf(-mu / s), p1 = normalCdf((1.0 - mu) / s);
  if (!(p1 - p0 > 1e-6)) return -1.0;
  // The values two voxels out must be the step's too: a shell or a plate thinner than five voxels,
  // or a ripple, bends away from it there.
  real B = (f1 - f0) / (p1 - p0), A = f0 - B * p0;
  real off = max(abs(A + B * normalCdf((-2.0 - mu) / s) - fm2), abs(A + B * normalCdf((3.0 - mu) / s) - f3));
  if (!(off <= PROFILE_MAX_RESIDUAL * abs(B))) return -1.0;
  real y = p0 + (p1 - p0) * (iso - f0) / (f1 - f0);  // Phi((t - mu) / s), linear in the value
  real e = clamp(2.0 * y - 1.0, -1.0 + 1e-6, 1.0 - 1e-6);
  return clamp(mu + s * 1.41421356237309505 * erfinvApprox(e), 0.0, 1.0);
}

// The six values' Lanczos-3 interpolant at t in [0, 1] of the edge (fm2 at -2 .. f3 at 3),
// sum L(t - i) f_i / sum L(t - i) with L(u) = sinc(u) sinc(u / 3) (Duchon 1979), normalised by its
// weights so that a constant stays constant. sin(pi (t - i)) = (-1)^i sin(pi t) is common to every
// weight and cancels, and sin(pi (t - i) / 3) is sin(pi t / 3) and cos(pi t / 3) turned by the
// constant i pi / 3: two sines for the six weights.
real lanczosValue(real fm2, real fm, real f0, real f1, real f2, real f3, real t) {
  if (t <= 1e-6) return f0;
  if (t >= 1.0 - 1e-6) return f1;
  real s = sin(1.04719755119659775 * t), c = cos(1.04719755119659775 * t);  // pi t / 3
  real h = 0.86602540378443865 * c;                                          // sqrt(3)/2 cos
  // (-1)^i sin(pi (t - i) / 3) / (t - i)^2 for i = -2 .. 3
  real w0 = (-0.5 * s + h) / ((t + 2.0) * (t + 2.0));
  real w1 = -(0.5 * s + h) / ((t + 1.0) * (t + 1.0));
  real w2 = s / (t * t);
  real w3 = -(0.5 * s - h) / ((t - 1.0) * (t - 1.0));
  real w4 = (-0.5 * s - h) / ((t - 2.0) * (t - 2.0));
  real w5 = s / ((t - 3.0) * (t - 3.0));
  return (w0 * fm2 + w1 * fm + w2 * f0 + w3 * f1 + w4 * f2 + w5 * f3) / (w0 + w1 + w2 + w3 + w4 + w5);
}

// Whether the six values bend: a second difference among them of at least LANCZOS_MIN_BEND of the
// edge's step. Where they do not (a plane, a wide distance field: a line to within that) the
// windowed sinc, which keeps constants but not lines, would move the crossing by up to 0.006
// voxel, and the quadratic is exact. (Making it keep lines, by interpolating what the straight
// line through f0 and f1 leaves, cost Marschner-Lobb 41^3 5 % and the thin walls up to 2x.)
bool sixValuesBend(real fm2, real fm, real f0, real f1, real f2, real f3) {
  real bend = max(max(abs(fm2 - 2.0 * fm + f0), abs(fm - 2.0 * f0 + f1)), max(abs(f0 - 2.0 * f1 + f2), abs(f1 - 2.0 * f2 + f3)));
  return bend >= LANCZOS_MIN_BEND * abs(f1 - f0);
}

// Whether b rises (or falls) from flat ground on both sides in one sample: its neighbours a and c
// equal the values beyond them (a2, c2) to within LANCZOS_FLAT of its step from each. A single
// voxel of a binary volume (a wire, a sheet) does; a blurred field's peak does not, its
// neighbours still rise towards it. No interpolant through the samples knows where such a spike's
// surface lies, and the straight line (the trilinear surface) stays.
bool isSpike(real a2, real a, real b, real c, real c2) {
  bool extreme = (b > a && b > c) || (b < a && b < c);
  return extreme && abs(a - a2) <= LANCZOS_FLAT * abs(b - a) && abs(c - c2) <= LANCZOS_FLAT * abs(b - c);
}

// One Illinois step on [a, b] with g(a) = ga, g(b) = gb of opposite signs; `side` remembers which end
// moved last, whose far end's value is halved when the same end moves again.
void illinoisStep(INOUT(real) a, INOUT(real) b, INOUT(real) ga, INOUT(real) gb, INOUT(int) side, INOUT(real) t, real fm2, real fm,
                  real f0, real f1, real f2, real f3, real iso) {
  if (ga == gb) return;
  t = clamp((a * gb - b * ga) / (gb - ga), 0.0, 1.0);
  real g = lanczosValue(fm2, fm, f0, f1, f2, f3, t) - iso;
  if (g * gb > 0.0) {
    b = t;
    gb = g;
    if (side == -1) ga *= 0.5;
    side = -1;
  } else if (g * ga > 0.0) {
    a = t;
    ga = g;
    if (side == 1) gb *= 0.5;
    side = 1;
  } else {
    ga = gb = g;  // a root: the steps after this one keep t
  }
}

// The crossing of the six values' Lanczos-3 interpolant on the edge (not in paper 001): where no
// blurred step fits them, a thin wall, a plate or a ripple, the samples of a field blurred by the
// scanner are still nearly band-limited, and the windowed sinc reconstructs it between them. On a
// two-voxel wall blurred by 0.75 voxel, cut at 70 % of its peak (a skull's bone), the crossing is off
// by 0.014 voxel peak to peak where the straight line is off by 0.55 (README "Beyond the paper"). The interpolant passes through f0 and f1, which bracket the
// iso-value: its root there by six steps of the Illinois variant of regula falsi.
real lanczosCrossing(real fm2, real fm, real f0, real f1, real f2, real f3, real iso) {
  real a = 0.0, b = 1.0, ga = f0 - iso, gb = f1 - iso;
  real t = ga / (ga - gb);
  int side = 0;
  // Written out, not a loop: llvmpipe ends every loop of a shader invocation after 65535
  // iterations in all (README, GL facts), and the radius-4 fits' crossings already come near that.
  // Six steps put the root within 2e-4 of the edge's step of the iso-value (a voxel's spike at
  // 90 %, the worst tested), far under the interpolant's own error.
  illinoisStep(a, b, ga, gb, side, t, fm2, fm, f0, f1, f2, f3, iso);
  illinoisStep(a, b, ga, gb, side, t, fm2, fm, f0, f1, f2, f3, iso);
  illinoisStep(a, b, ga, gb, side, t, fm2, fm, f0, f1, f2, f3, iso);
  illinoisStep(a, b, ga, gb, side, t, fm2, fm, f0, f1, f2, f3, iso);
  illinoisStep(a, b, ga, gb, side, t, fm2, fm, f0, f1, f2, f3, iso);
  illinoisStep(a, b, ga, gb, side, t, fm2, fm, f0, f1, f2, f3, iso);
  return t;
}

// Where the value passes the iso-value along an edge, t in [0, 1] (not in paper 001), from the four
// values fm, f0, f1, f2 along its line (tLinear: the straight line through f0 and f1). The straight
// line misplaces the crossing of a CT-like profile by a fraction of a voxel that depends on where the
// surface cuts the edge (0.055 voxel peak to peak at a 0.75-voxel blur): across a surface that moves
// slowly through the lattice the fits inherit it as rings. Where the four values rise (or fall)
// throughout, order 2 takes the root of the mean of the two parabolas through three of them,
// f0 + (f1 - f0) t + c t (t - 1) with c = (fm - f0 - f1 + f2) / 4 (0.018 voxel), and order 3 the
// blurred step (profileCrossing; 0.0002 voxel) where it fits within PROFILE_MAX_MOVE of that. Four
// values that do not rise throughout are a wall thinner than three voxels (a sheet, a shell, a
// wire), a ripple or noise: orders 2 and 3 keep the straight line there, as the ray caster's.
// Order 4 (the default) takes the blurred step wherever it fits and the Lanczos-3 interpolant's
// crossing everywhere else (lanczosCrossing): thin walls lose the rings the straight line gave
// them, and Marschner-Lobb's ripples are followed closer than by any of the others.
real crossingAlongEdge(real fm2, real fm, real f0, real f1, real f2, real f3, bool six, real iso, int order) {
  real df = f1 - f0;
  real tLinear = (iso - f0) / df;
  if (order < 2) return tLinear;
  bool rising = (f0 - fm) * df > 0.0 && (f2 - f1) * df > 0.0;
#if CROSSING_LANCZOS
  if (order >= 4 && six) {
    real tStep = rising ? profileCrossing(fm2, fm, f0, f1, f2, f3, iso) : -1.0;
    if (tStep >= 0.0) return tStep;
    if (sixValuesBend(fm2, fm, f0, f1, f2, f3) && !isSpike(fm2, fm, f0, f1, f2) && !isSpike(fm, f0, f1, f2, f3))
      return lanczosCrossing(fm2, fm, f0, f1, f2, f3, iso);
  }
#endif
  if (!rising) return tLinear;
  real c = clamp(0.25 * (fm - f0 - f1 + f2), -CROSSING_CURVATURE_CAP * abs(df), CROSSING_CURVATURE_CAP * abs(df));
  // c t^2 + (df - c) t + (f0 - iso) = 0, monotone on the edge while |c| < |df|: its root there in
  // the stable form.
  real b = df - c, e = f0 - iso;
  real disc = b * b - 4.0 * c * e;
  real q = -0.5 * (b + (b >= 0.0 ? sqrt(max(disc, 0.0)) : -sqrt(max(disc, 0.0))));
  real t = q != 0.0 ? clamp(e / q, 0.0, 1.0) : tLinear;
  if (order < 3 || !six) return t;
  real tp = profileCrossing(fm2, fm, f0, f1, f2, f3, iso);
  return tp >= 0.0 && abs(tp - t) <= PROFILE_MAX_MOVE ? tp : t;
}

