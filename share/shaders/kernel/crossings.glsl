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

// Where the value passes the iso-value along an edge, t in [0, 1] (not in paper 001), from the four
// values fm, f0, f1, f2 along its line (tLinear: the straight line through f0 and f1). The straight
// line misplaces the crossing of a CT-like profile by a fraction of a voxel that depends on where the
// surface cuts the edge (0.055 voxel peak to peak at a 0.75-voxel blur): across a surface that moves
// slowly through the lattice the fits inherit it as rings. Where the four values rise (or fall)
// throughout, order 2 takes the root of the mean of the two parabolas through three of them,
// f0 + (f1 - f0) t + c t (t - 1) with c = (fm - f0 - f1 + f2) / 4 (0.018 voxel), and order 3 the
// blurred step (profileCrossing; 0.0002 voxel) where it fits within PROFILE_MAX_MOVE of that. Four
// values that do not rise throughout are a wall thinner than three voxels (a sheet, a shell, a
// wire), a ripple or noise: the straight line stays, as the ray caster's.
real crossingAlongEdge(real fm2, real fm, real f0, real f1, real f2, real f3, bool six, real iso, int order) {
  real df = f1 - f0;
  real tLinear = (iso - f0) / df;
  if (order < 2) return tLinear;
  if (!((f0 - fm) * df > 0.0) || !((f2 - f1) * df > 0.0)) return tLinear;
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

