#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <random>

#include "core/pss.h"
#include "core/ray_extract.h"
#include "core/shapes.h"
#include "test_support.h"
#include "volumes/load.h"

using namespace isopoint;
using isopoint::test::VolumeFixture;

namespace {

bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Projects points within `band` voxels of the true surface and returns the worst distance of the
// projection to the surface and the worst normal angle (degrees).
std::pair<double, double> projectNearSurface(const VolumeFixture& fx, PssMethod method, double band, int count,
                                             unsigned seed) {
  const Shape& truth = *fx.grid.truth;
  PssParams params;
  params.method = method;
  PssConstants c = pssConstants(params, fx.grid);
  PssVolume vol = fx.volume();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worstDist = 0, worstAngle = 0;
  int tried = 0;
  while (tried < count) {
    glm::dvec3 p = fx.grid.boxMin() + glm::dvec3(u(rng), u(rng), u(rng)) * (fx.grid.boxMax() - fx.grid.boxMin());
    // Move p onto the surface along the normal, then off it by a random offset in the band.
    for (int i = 0; i < 30; ++i) p -= truth.signedField(p) * truth.normal(p);
    if (truth.distance(p) > 1e-6) continue;
    p += (2 * u(rng) - 1) * band * truth.normal(p);
    Projection pr = pssProject(vol, params, c, p);
    EXPECT_EQ(pr.status, PssStatus::Hit);
    EXPECT_TRUE(finite(pr.point));
    worstDist = std::max(worstDist, truth.distance(pr.point));
    double cosine = std::abs(glm::dot(pr.poly.n, truth.normal(pr.point)));
    worstAngle = std::max(worstAngle, std::acos(std::min(cosine, 1.0)) * 180 / M_PI);
    ++tried;
  }
  return {worstDist, worstAngle};
}

void expectWithinBounds(const RayStep& step, const PssParams& p) {
  EXPECT_LE(step.worst.predictor, p.predictorIterations);
  EXPECT_LE(step.worst.corrector, p.correctorIterations * p.correctorInnerIterations);
  EXPECT_LE(step.worst.brentEvaluations, step.worst.corrector * (kBrentIterations + 1));
  EXPECT_LE(step.projections, p.reintersections + 1 + (p.polish ? 1 : 0));
}

// What a pixel's ray does in the slice passes: candidates every b along the ray, the ray logic at
// each, the first hit wins. Returns the first hit's step, or the last step when none hit. A miss
// leaves hit and normal unwritten (zero), so only a hit's outputs are checked: finite, unit normal.
RayStep firstHitAlongRay(const VolumeFixture& fx, const PssParams& params, const glm::dvec3& origin,
                         const glm::dvec3& dir, double length, int* candidates = nullptr) {
  PssConstants c = pssConstants(params, fx.grid);
  PssVolume vol = fx.volume();
  RayStep last;
  last.status = PssStatus::NoWeight;
  for (double s = 0; s <= length; s += c.b) {
    glm::dvec3 r = origin + s * dir;
    if (!isCandidate(vol, c, r)) continue;
    if (candidates) ++*candidates;
    RayStep step = pssRayStep(vol, params, c, r, dir);
    expectWithinBounds(step, params);
    if (step.status == PssStatus::Hit) {
      EXPECT_TRUE(finite(step.hit) && finite(step.normal)) << "at s = " << s;
      EXPECT_NEAR(glm::length(step.normal), 1.0, 1e-9) << "at s = " << s;
      return step;
    }
    last = step;
  }
  return last;
}

// A grid of zeros with ones where `inside(i, j, k)`: iso 1 is exactly the voxel value, and the
// only voxels with weight are those ones (the rest weigh exp(-1 / kappa) ~ 1e-15).
Grid indicatorGrid(int n, const std::function<bool(int, int, int)>& inside) {
  Grid g = test::gridFrom({n, n, n}, glm::dvec3(1.0), [&](const glm::dvec3& p) {
    return inside(int(std::lround(p.x)), int(std::lround(p.y)), int(std::lround(p.z))) ? 1.0 : 0.0;
  });
  g.nominalMin = 0;
  g.nominalMax = 1;
  return g;
}

// The signed distance d at which ctProfile(d, blur) = Phi(-d / blur) equals `value`, from the
// normal CDF itself (bisection on erfc), not from the code under test.
double profileOffset(double value, double blur) {
  double lo = -10 * blur, hi = 10 * blur;
  for (int i = 0; i < 200; ++i) {
    double m = 0.5 * (lo + hi);
    (0.5 * std::erfc(m / (blur * std::sqrt(2.0))) > value ? lo : hi) = m;
  }
  return 0.5 * (lo + hi);
}

// Parameter of the first intersection of the ray o + s dir with the sphere |p - c| = R; nullopt if none.
std::optional<double> sphereEntry(const glm::dvec3& o, const glm::dvec3& dir, const glm::dvec3& c, double R) {
  glm::dvec3 oc = o - c;
  double b = glm::dot(oc, dir), disc = b * b - (glm::dot(oc, oc) - R * R);
  if (disc < 0) return std::nullopt;
  return -b - std::sqrt(disc);
}

// The shell of the thin-shell tests: |(|p - c| - 10)| - 0.6 through the CT profile of blur 0.6.
Grid thinShell(const glm::dvec3& centre) {
  return test::gridFrom({32, 32, 32}, glm::dvec3(1.0), [&](const glm::dvec3& p) {
    double d = std::abs(glm::length(p - centre) - 10.0) - 0.6;
    return ctProfile(d, 0.6);
  });
}

}  // namespace

TEST(PssProjection, PointsNearASampledSphereLandOnIt) {
  VolumeFixture fx(makeSynthetic("synthetic:sphere,n=48"), 0.5);
  for (PssMethod m : {PssMethod::Predictor, PssMethod::PredictorCorrector}) {
    auto [dist, angle] = projectNearSurface(fx, m, 0.6, 60, 7);
    EXPECT_LT(dist, 0.1) << "method " << int(m);
    EXPECT_LT(angle, 4.0) << "method " << int(m);
  }
}

TEST(PssProjection, PointsNearASampledTorusLandOnIt) {
  VolumeFixture fx(makeSynthetic("synthetic:torus,n=64"), 0.5);
  for (PssMethod m : {PssMethod::Predictor, PssMethod::PredictorCorrector}) {
    auto [dist, angle] = projectNearSurface(fx, m, 0.6, 60, 11);
    EXPECT_LT(dist, 0.15) << "method " << int(m);
    EXPECT_LT(angle, 5.0) << "method " << int(m);
  }
}

TEST(PssProjection, AnisotropicSpacingIsHonoured) {
  // The same sphere (radius 12 mm) sampled at 1 x 1 x 2 mm, blurred over 2 mm as a 2 mm slice would be
  // (a 1 mm blur is not representable at 2 mm sampling: every variant then errs by 0.1 voxel).
  VolumeFixture fx(makeSynthetic("synthetic:sphere,n=40,radius=12,sz=2,blur=2"), 0.5);
  auto [dist, angle] = projectNearSurface(fx, PssMethod::PredictorCorrector, 0.5, 40, 3);
  EXPECT_LT(dist, 0.3);    // worst of 40; the isotropic 1 mm grid of the same sphere stays under 0.1
  EXPECT_LT(angle, 10.0);
}

TEST(PssRayStep, RayTowardsTheSphereHitsItsNearSide) {
  VolumeFixture fx(makeSynthetic("synthetic:sphere,n=48"), 0.5);
  PssParams params;
  PssConstants c = pssConstants(params, fx.grid);
  glm::dvec3 centre(23.5), dir = glm::normalize(glm::dvec3(0.2, 1.0, 0.1));
  double R = 16.0;
  // Start on the ray a third of a voxel before the true surface crossing.
  glm::dvec3 start = centre - dir * (R + 0.35);
  RayStep step = pssRayStep(fx.volume(), params, c, start, dir);
  ASSERT_EQ(step.status, PssStatus::Hit);
  EXPECT_LT(fx.grid.truth->distance(step.hit), 0.06);
  // Near side, not merely on the sphere: at the ray's first crossing centre - R dir, 0.35 along
  // the ray (measured 0.009 from it), and on the ray itself (the ray logic moves only along it).
  EXPECT_LT(glm::length(step.hit - (centre - R * dir)), 0.06);
  EXPECT_LT(glm::length(glm::cross(step.hit - start, dir)), 1e-9);
  EXPECT_GT(glm::dot(step.normal, -dir), 0.9);  // faces the viewer
}

TEST(PssHardCases, AxisAlignedPlaneHasDegenerateCovarianceAndStillProjects) {
  // f = Phi(-(z - 10.3)): an exact plane; the covariance of the weighted voxels has two equal
  // large eigenvalues and one near zero.
  Grid g = test::gridFrom({20, 20, 20}, glm::dvec3(1.0), [](const glm::dvec3& p) { return ctProfile(p.z - 10.3, 1.0); });
  VolumeFixture fx(std::move(g), 0.5);
  PssParams params;
  PssConstants c = pssConstants(params, fx.grid);
  for (glm::dvec3 r : {glm::dvec3(9.5, 9.5, 10.0), glm::dvec3(4.2, 12.7, 11.0), glm::dvec3(10, 10, 10.3)}) {
    Projection pr = pssProject(fx.volume(), params, c, r);
    ASSERT_EQ(pr.status, PssStatus::Hit);
    EXPECT_NEAR(pr.point.z, 10.3, 0.03);  // measured bias of the projected voxels: 0.021
    EXPECT_NEAR(std::abs(pr.poly.n.z), 1.0, 1e-4);
  }
}

TEST(PssHardCases, PlateauWithoutGradientIsACleanMiss) {
  Grid g = test::gridFrom({12, 12, 12}, glm::dvec3(1.0), [](const glm::dvec3&) { return 0.5; });
  VolumeFixture fx(std::move(g), 0.5);
  PssParams params;
  PssConstants c = pssConstants(params, fx.grid);
  // The Sobel gradient of a constant is exactly zero everywhere, so every start point, inside or
  // on the border, ends before any fit: no normal to start from, no projection made.
  for (glm::dvec3 r : {glm::dvec3(5.5), glm::dvec3(0.0), glm::dvec3(11.0, 3.2, 7.9)}) {
    RayStep step = pssRayStep(fx.volume(), params, c, r, glm::dvec3(0, 0, 1));
    EXPECT_EQ(step.status, PssStatus::ZeroGradient);
    EXPECT_EQ(step.projections, 0);
    EXPECT_EQ(step.worst.predictor, 0) << "a fit ran on a plateau";
  }
}

TEST(PssHardCases, CentreOfASphereHasZeroGradient) {
  VolumeFixture fx(makeSynthetic("synthetic:sphere,n=33"), 0.5);
  PssParams params;
  PssConstants c = pssConstants(params, fx.grid);
  // n = 33 puts a voxel on the centre (16, 16, 16) with mirror-symmetric neighbours, so its
  // Sobel gradient is exactly zero and the projection has no initial normal.
  const glm::vec3 g = fx.gradient[fx.grid.index(16, 16, 16)];
  EXPECT_EQ(g, glm::vec3(0.0f));
  Projection pr = pssProject(fx.volume(), params, c, glm::dvec3(16.0));
  EXPECT_EQ(pr.status, PssStatus::ZeroGradient);
  EXPECT_EQ(pr.counts.predictor, 0);
}

TEST(PssHardCases, FarFromAnySurfaceAllWeightsUnderflow) {
  // A step far away; at the query point every neighbour is 0.0 with iso 0.5 and a tiny kappa.
  Grid g = test::gridFrom({24, 24, 24}, glm::dvec3(1.0), [](const glm::dvec3& p) { return ctProfile(p.x - 20.0, 0.5) + 1e-3 * p.y; });
  VolumeFixture fx(std::move(g), 0.5);
  PssParams params;
  params.kappa = 1e-6;
  PssConstants c = pssConstants(params, fx.grid);
  Projection pr = pssProject(fx.volume(), params, c, glm::dvec3(3.0, 12.0, 12.0));
  EXPECT_EQ(pr.status, PssStatus::NoWeight);
}

TEST(PssHardCases, ThinShellGivesAHitOnTheNearSurface) {
  // A spherical shell 1.2 voxels thick: iso 0.3 crosses its profile at radii 10.6 + d and 9.4 - d
  // with Phi(-d / 0.6) = 0.3 (d = 0.315), two walls 1.83 voxels apart, closer than 2h.
  const glm::dvec3 centre(15.5);
  const double d = profileOffset(0.3, 0.6), outer = 10.6 + d, inner = 9.4 - d;
  VolumeFixture fx(thinShell(centre), 0.3);
  PssParams params;
  // A ray along +y from outside meets the outer wall first, at y = 15.5 - outer (4.585).
  const glm::dvec3 origin(15.5, 2.0, 15.5), dir(0, 1, 0);
  RayStep step = firstHitAlongRay(fx, params, origin, dir, 6.0);
  ASSERT_EQ(step.status, PssStatus::Hit);
  const double radius = glm::length(step.hit - centre);
  EXPECT_LT(std::abs(radius - outer), std::abs(radius - inner)) << "hit the inner wall, at radius " << radius;
  // Measured 0.114 voxel inside the outer wall (a lone sphere: under 0.06): the inner wall, inside
  // the same neighbourhood, pulls the fit towards it.
  EXPECT_NEAR(step.hit.y, centre.y - outer, 0.15) << "hit at radius " << radius;
  EXPECT_LT(glm::length(glm::cross(step.hit - origin, dir)), 1e-9);
  EXPECT_GT(glm::dot(step.normal, -dir), 0.9);
}

TEST(PssHardCases, ThinShellFromManyDirectionsHitsTheFirstWall) {
  // From outside, the first wall every ray meets is the outer one, so every first hit must be at
  // the ray's entry into the sphere of radius `outer` (issue 12: >= 99 % on the right wall). The
  // paper's fit (voxels projected along their gradients) sees both walls inside one window, fails
  // epsilon and goes on: measured on these 40 rays, 10 hit that entry, 14 an inner wall, 4 the far
  // outer wall and 12 nothing. The iso-crossings that face the current normal (the default) see
  // the near wall alone: measured 40 of 40 at the entry, worst 0.128 voxel from it.
  const glm::dvec3 centre(15.5);
  const double d = profileOffset(0.3, 0.6), outer = 10.6 + d, inner = 9.4 - d;
  VolumeFixture fx(thinShell(centre), 0.3);
  for (FitPoints fitPoints : {FitPoints::Crossings, FitPoints::Projected}) {
    PssParams params;
    params.fitPoints = fitPoints;
    int atEntry = 0, onInner = 0, elsewhereOnOuter = 0, misses = 0;
    double worstEntry = 0;
    const int rays = 40;
    for (int i = 0; i < rays; ++i) {
      // Directions on a Fibonacci sphere, each ray offset sideways by up to 8 voxels (all meet the shell).
      const double z = 1.0 - (2.0 * i + 1.0) / rays, phi = 2.399963229728653 * i;
      const glm::dvec3 dir(std::sqrt(1 - z * z) * std::cos(phi), std::sqrt(1 - z * z) * std::sin(phi), z);
      const glm::dvec3 side = glm::normalize(glm::cross(dir, glm::dvec3(0.3, 0.4, 0.5)));
      const glm::dvec3 origin = centre + 8.0 * ((i * 7) % 10) / 9.0 * side - 14.0 * dir;
      const std::optional<double> entry = sphereEntry(origin, dir, centre, outer);
      ASSERT_TRUE(entry) << "ray " << i << " misses the shell";
      RayStep step = firstHitAlongRay(fx, params, origin, dir, 28.0);
      if (step.status != PssStatus::Hit) {
        ++misses;
        continue;
      }
      const double radius = glm::length(step.hit - centre);
      ASSERT_LT(std::min(std::abs(radius - outer), std::abs(radius - inner)), 0.3) << "ray " << i << ": between the walls, radius " << radius;
      const double fromEntry = glm::length(step.hit - (origin + *entry * dir));
      if (fromEntry < 0.9) {  // the next wall along any ray is at least 1.83 voxels further
        ++atEntry;
        worstEntry = std::max(worstEntry, fromEntry);
      } else if (std::abs(radius - inner) < 0.3) {
        ++onInner;
      } else {
        ++elsewhereOnOuter;
      }
    }
    std::printf("thin shell, %s, %d rays: %d at the first wall (worst %.3f voxel from it), %d on an inner wall, %d on the far outer wall, %d misses\n",
                fitPointsName(fitPoints), rays, atEntry, worstEntry, onInner, elsewhereOnOuter, misses);
    if (fitPoints == FitPoints::Crossings) {
      EXPECT_EQ(atEntry, rays) << "a ray hit a wall behind the one it meets first, or nothing";
      EXPECT_LT(worstEntry, 0.2);
    } else {
      // The paper's scheme stays a variant; its floor (one ray of slack) keeps it from getting worse.
      EXPECT_GE(atEntry, 9);
      EXPECT_LT(worstEntry, 0.35);
    }
  }
}

TEST(PssHardCases, IsoExactlyOnVoxelValuesAndExtremeValuesStayFinite) {
  // u16-like CT values over -1024..3071 HU at 0.01 mm, a step between voxels 9 and 10 (x = 0.1),
  // with iso equal to the high voxel value: every plateau voxel sits exactly on the iso and weighs
  // fully (g1 = 1), the low ones weigh exp(-1 / 0.03); the gradients are 4095 / 0.02 mm.
  Grid g = test::gridFrom({20, 20, 20}, glm::dvec3(0.01), [](const glm::dvec3& p) { return p.x < 0.1 ? -1024.0 : 3071.0; });
  auto [lo, hi] = finiteRange(g.values);
  g.nominalMin = lo;
  g.nominalMax = hi;
  VolumeFixture fx(std::move(g), 3071.0);
  for (FitPoints fitPoints : {FitPoints::Crossings, FitPoints::Projected})
    for (PssMethod m : {PssMethod::Predictor, PssMethod::PredictorCorrector}) {
      PssParams params;
      params.fitPoints = fitPoints;
      params.method = m;
      PssConstants c = pssConstants(params, fx.grid);
      SCOPED_TRACE(fitPointsName(fitPoints));
      // Five voxels before the step and five into the plateau the Sobel stencil sees one value, so
      // the gradient is exactly zero: no normal, no fit.
      for (double x : {0.05, 0.15}) {
        const glm::dvec3 r(x, 0.095, 0.095);
        EXPECT_EQ(pssProject(fx.volume(), params, c, r).status, PssStatus::ZeroGradient) << x;
        RayStep step = pssRayStep(fx.volume(), params, c, r, glm::dvec3(1, 0, 0));
        EXPECT_EQ(step.status, PssStatus::ZeroGradient) << x;
        EXPECT_EQ(step.projections, 0) << x;
      }
      // Beside the step the fits run on the extreme values and must stay finite: the volume varies
      // along x only, so the normal is +-x and the projection moves r along x alone.
      for (double x : {0.095, 0.1, 0.105}) {
        const glm::dvec3 r(x, 0.095, 0.095);
        Projection pr = pssProject(fx.volume(), params, c, r);
        ASSERT_EQ(pr.status, PssStatus::Hit) << x;
        ASSERT_TRUE(finite(pr.point) && finite(pr.poly.n)) << x;
        EXPECT_NEAR(std::abs(pr.poly.n.x), 1.0, 1e-9) << x;
        EXPECT_NEAR(pr.point.y, 0.095, 1e-9) << x;
        EXPECT_NEAR(pr.point.z, 0.095, 1e-9) << x;
        RayStep step = pssRayStep(fx.volume(), params, c, r, glm::dvec3(1, 0, 0));
        if (fitPoints == FitPoints::Crossings) {
          // The surface wanted is the plateau's face x = 0.1, where every x-edge crossing lies
          // (t = 1 on the high voxel): the fit lands on it exactly and the ray hits it.
          EXPECT_NEAR(pr.point.x, 0.1, 1e-9) << x;
          ASSERT_EQ(step.status, PssStatus::Hit) << x;
          EXPECT_NEAR(step.hit.x, 0.1, 1e-9) << x;
        } else {
          // Known limitation of voxel fit points: the plateau voxels have no gradient to project
          // them onto the face and all weigh fully, so the fit settles on their centroid about one
          // voxel into the plateau (measured x = 0.1096 to 0.1113); from 0.095 and 0.1 the fit's
          // plane lies past the ball of radius b (0.0075 mm), and from 0.105 the restart lands
          // inside the plateau, where the gradient is zero: a clean miss.
          EXPECT_GT(pr.point.x, 0.1) << x;
          EXPECT_LT(pr.point.x, 0.115) << x;
          EXPECT_EQ(step.status, x < 0.103 ? PssStatus::LeftBall : PssStatus::ZeroGradient) << x;
          EXPECT_EQ(step.projections, 1) << x;
        }
      }
    }
}

TEST(PssHardCases, TenMillimetreSpacingWorksInWorldUnits) {
  VolumeFixture fx(makeSynthetic("synthetic:sphere,n=40,radius=130,sx=10,sy=10,sz=10"), 0.5);
  auto [dist, angle] = projectNearSurface(fx, PssMethod::PredictorCorrector, 5.0, 20, 5);
  EXPECT_LT(dist, 1.0);  // 0.1 voxel
  EXPECT_LT(angle, 4.0);
}

TEST(IntersectRayPolynomial, PlaneAndParaboloid) {
  LocalPolynomial flat;
  flat.D = 0.5;  // z = 0.5
  double s;
  ASSERT_TRUE(intersectRayPolynomial(flat, glm::dvec3(0, 0, -1), glm::dvec3(0, 0, 1), s));
  EXPECT_NEAR(s, 1.5, 1e-12);
  EXPECT_FALSE(intersectRayPolynomial(flat, glm::dvec3(0, 0, -1), glm::dvec3(1, 0, 0), s));  // parallel
  LocalPolynomial bowl;
  bowl.A = bowl.B = 1.0;  // z = x^2 + y^2
  ASSERT_TRUE(intersectRayPolynomial(bowl, glm::dvec3(-2, 0, 1), glm::dvec3(1, 0, 0), s));
  EXPECT_NEAR(s, 1.0, 1e-12);  // nearest root: x = -1
}

// ---- Hard cases of issue 3: each asserts a correct hit or a clean miss, finite outputs, and
// that no loop ran past its bound (firstHitAlongRay and expectWithinBounds above).

TEST(PssHardCases, CollinearNeighboursMakeThePolynomialSystemSingular) {
  // A wire of single voxels along x, iso 0.9: the wire's voxels weigh exp(-0.01 / 0.03) = 0.72 and
  // every other voxel exp(-0.81 / 0.03) ~ 2e-12, so the weighted neighbours lie on one line and
  // the 4x4 system of z = A x^2 + B y^2 + C x y + D is singular (rank 2) in any frame.
  VolumeFixture fx(indicatorGrid(20, [](int, int j, int k) { return j == 10 && k == 10; }), 0.9);
  PssParams params;
  params.band = 0;  // the band would skip most of these candidates: here the projection is on trial
  // The singular system is one of voxel fit points; the crossings of the tube (below) are not on one line.
  params.fitPoints = FitPoints::Projected;
  PssConstants c = pssConstants(params, fx.grid);
  // The true iso-surface is a tube about the wire: (1 - |dy|)(1 - |dz|) = 0.9, within 0.1 voxel
  // of its axis (y, z) = (10, 10).
  for (glm::dvec3 r : {glm::dvec3(7.0, 10.2, 10.1), glm::dvec3(9.3, 10.0, 10.3), glm::dvec3(12.0, 9.8, 10.0)}) {
    Projection pr = pssProject(fx.volume(), params, c, r);
    ASSERT_EQ(pr.status, PssStatus::Hit) << "the singular system still gives its small-norm solution";
    EXPECT_TRUE(pr.counts.events & kernel::EVENT_POLYNOMIAL_SINGULAR) << "the system was not singular";
    EXPECT_TRUE(finite(pr.point) && finite(pr.poly.n));
    EXPECT_LE(pr.counts.predictor, params.predictorIterations);
    EXPECT_LE(pr.counts.corrector, params.correctorInnerIterations);
    EXPECT_LT(std::hypot(pr.point.y - 10.0, pr.point.z - 10.0), 0.15) << "projected away from the wire";  // measured 0.005
    EXPECT_NEAR(pr.point.x, r.x, 1e-6) << "moved along the wire";
  }
  // Along rays the wire vanishes, a documented weak spot (README: structures thinner than h): the
  // fit merges both sides of the tube onto the ridge where the gradient vanishes. Each ray reaches
  // the degenerate neighbourhood (a candidate, the singular system seen) and ends in a clean miss.
  // Measured: 0 of 9 rays hit. Should a change make the wire visible, check that its hits lie on
  // the tube (within 0.15 of the axis) and update this.
  for (double y : {10.0, 10.2, 10.3})
    for (double x : {5.0, 8.3, 12.7}) {
      int candidates = 0;
      RayStep step = firstHitAlongRay(fx, params, glm::dvec3(x, y, 3.1), glm::dvec3(0, 0, 1), 14.0, &candidates);
      EXPECT_GT(candidates, 0) << x << "," << y;
      EXPECT_TRUE(step.worst.events & kernel::EVENT_POLYNOMIAL_SINGULAR) << x << "," << y;
      EXPECT_NE(step.status, PssStatus::Hit) << x << "," << y << ": hit at " << step.hit.y << "," << step.hit.z;
    }
  // With the default fit points (the tube's edge crossings) a ray either hits the tube or misses
  // cleanly; what it hits lies on the tube, within 0.15 voxel of its axis.
  PssParams crossings;
  crossings.band = 0;
  int tubeHits = 0;
  for (double y : {10.0, 10.05})
    for (double x : {5.0, 8.3, 12.7}) {
      RayStep step = firstHitAlongRay(fx, crossings, glm::dvec3(x, y, 3.1), glm::dvec3(0, 0, 1), 14.0);
      if (step.status != PssStatus::Hit) continue;
      ++tubeHits;
      EXPECT_TRUE(finite(step.hit) && finite(step.normal));
      EXPECT_LT(std::hypot(step.hit.y - 10.0, step.hit.z - 10.0), 0.15) << x << "," << y << ": off the tube";
    }
  std::printf("wire, crossings: %d of 6 rays hit the tube\n", tubeHits);
  EXPECT_EQ(tubeHits, 6) << "the wire's tube, hit by every ray with the crossings, vanished again";
}

TEST(PssHardCases, CoplanarNeighboursProjectOntoTheirPlane) {
  // A staircase 0 | 1 | 2 across the layer z = 10, iso 1: f rises linearly through the layer, so
  // the surface is the plane z = 10 with a real gradient; with a narrow value window (kappa) only
  // the layer's voxels weigh (the others exp(-1 / (0.003 * 4)) ~ 1e-36), so the weighted
  // neighbours are exactly coplanar and their covariance has a zero eigenvalue.
  Grid g = test::gridFrom({20, 20, 20}, glm::dvec3(1.0), [](const glm::dvec3& p) {
    return p.z < 9.5 ? 0.0 : p.z < 10.5 ? 1.0 : 2.0;
  });
  g.nominalMin = 0;
  g.nominalMax = 2;
  VolumeFixture fx(std::move(g), 1.0);
  PssParams params;
  params.kappa = 0.003;
  for (double x : {6.0, 9.5, 13.2}) {
    glm::dvec3 dir = glm::normalize(glm::dvec3(0.3, 0.2, 1.0));
    RayStep step = firstHitAlongRay(fx, params, glm::dvec3(x, 8.0, 3.0), dir, 14.0);
    ASSERT_EQ(step.status, PssStatus::Hit) << "x = " << x;
    EXPECT_NEAR(step.hit.z, 10.0, 0.06);
    EXPECT_NEAR(std::abs(step.normal.z), 1.0, 1e-3);
  }
}

TEST(PssHardCases, OneVoxelSheetThinnerThanHIsACleanMissOrItsNearFace) {
  // The same layer as ones in zeros, iso 0.9: two iso planes 0.2 voxel apart, at z = 9.9 and 10.1.
  // Voxel fit points merge them onto the ridge z = 10, where the gradient vanishes, so the restart
  // there has no normal: a clean miss, never a NaN (README, weak spots: structures thinner than h).
  // The crossings facing the normal see the near plane alone; the fit lands on it, but the Sobel
  // gradient across a one-voxel sheet is a tenth of the true one, so the guard may refuse the hit
  // (measured: it does, on all three rays; the renderer's fallback then shows the crossing). A hit,
  // if any, must be on the near plane.
  VolumeFixture fx(indicatorGrid(20, [](int, int, int k) { return k == 10; }), 0.9);
  for (FitPoints fitPoints : {FitPoints::Projected, FitPoints::Crossings}) {
    PssParams params;
    params.fitPoints = fitPoints;
    for (double x : {6.0, 9.5, 13.2}) {
      int candidates = 0;
      RayStep step = firstHitAlongRay(fx, params, glm::dvec3(x, 8.0, 3.0), glm::normalize(glm::dvec3(0.3, 0.2, 1.0)), 14.0,
                                      &candidates);
      EXPECT_GT(candidates, 0) << "the ray never reached the sheet, x = " << x;
      if (fitPoints == FitPoints::Projected) {
        EXPECT_EQ(step.status, PssStatus::ZeroGradient) << "x = " << x << ", status " << int(step.status);
      } else if (step.status == PssStatus::Hit) {
        EXPECT_NEAR(step.hit.z, 9.9, 0.05) << "x = " << x;
      } else {
        EXPECT_EQ(step.status, PssStatus::GuardRejected) << "x = " << x << ": neither the near face nor the guard's refusal";
      }
    }
  }
}

TEST(PssHardCases, IsotropicClusterHasNoUniqueNormalAndStaysFinite) {
  // A 3x3x3 block of ones: about its centre the weighted covariance is a multiple of the identity,
  // so the smallest eigenvalue is not unique and no normal is preferred.
  VolumeFixture fx(indicatorGrid(20, [](int i, int j, int k) {
                     return std::abs(i - 10) <= 1 && std::abs(j - 10) <= 1 && std::abs(k - 10) <= 1;
                   }),
                   0.9);
  PssParams params;
  PssConstants c = pssConstants(params, fx.grid);
  // At the block's centre the Sobel gradient vanishes by symmetry: no initial normal at all.
  Projection atCentre = pssProject(fx.volume(), params, c, glm::dvec3(10.0));
  EXPECT_EQ(atCentre.status, PssStatus::ZeroGradient);
  // Just off it the gradient gives a start and the fits run on a covariance that is (nearly) a
  // multiple of the identity: the outputs must be finite, the normal a unit vector.
  for (glm::dvec3 r : {glm::dvec3(10.05, 10.0, 10.0), glm::dvec3(10.2, 10.1, 9.9)}) {
    Projection pr = pssProject(fx.volume(), params, c, r);
    ASSERT_EQ(pr.status, PssStatus::Hit);
    EXPECT_GE(pr.counts.predictor, 1) << "no fit ran";
    EXPECT_LE(pr.counts.predictor, params.predictorIterations);
    EXPECT_TRUE(finite(pr.point) && finite(pr.poly.n));
    EXPECT_NEAR(glm::length(pr.poly.n), 1.0, 1e-9);
  }
  // The true surface is a box of half side 1.1 (trilinear iso 0.9). With voxel fit points the
  // window of radius 2.5 holds the whole block, the fit merges opposite faces and every ray ends
  // in a clean miss (measured: 0 of 3). The crossings that face the normal (the default) see the
  // near faces alone: every ray hits the box.
  for (FitPoints fitPoints : {FitPoints::Crossings, FitPoints::Projected}) {
    PssParams rays = params;
    rays.fitPoints = fitPoints;
    for (glm::dvec3 dir : {glm::dvec3(0, 0, 1), glm::normalize(glm::dvec3(1, 1, 1)), glm::normalize(glm::dvec3(0.2, -0.4, 1))}) {
      int candidates = 0;
      RayStep step = firstHitAlongRay(fx, rays, glm::dvec3(10.0) - 8.0 * dir, dir, 16.0, &candidates);
      EXPECT_GT(candidates, 0);
      if (fitPoints == FitPoints::Projected) {
        EXPECT_NE(step.status, PssStatus::Hit) << "hit at " << step.hit.x << "," << step.hit.y << "," << step.hit.z;
        continue;
      }
      ASSERT_EQ(step.status, PssStatus::Hit);
      // The trilinear iso-surface is the face at max |hit - 10| = 1.1 and, along the diagonal, the
      // corner (1 - u)^3 = 0.9 at 1.035; the smooth fit rounds that corner (measured 0.899).
      const glm::dvec3 e = glm::abs(step.hit - glm::dvec3(10.0));
      EXPECT_GT(std::max({e.x, e.y, e.z}), 0.85) << "inside the box: " << step.hit.x << "," << step.hit.y << "," << step.hit.z;
      EXPECT_LT(std::max({e.x, e.y, e.z}), 1.2) << "outside the box: " << step.hit.x << "," << step.hit.y << "," << step.hit.z;
    }
  }
}

TEST(PssHardCases, SharpCubeCornerIsRoundedByLessThanAVoxel) {
  VolumeFixture fx(makeSynthetic("synthetic:cube,n=32"), 0.5);
  const Shape& truth = *fx.grid.truth;
  PssParams params;
  // The cube spans 15.5 +- 8 on each axis; rays come in along the diagonal onto the corner at 23.5.
  const glm::dvec3 dir = -glm::normalize(glm::dvec3(1, 1, 1));
  double worstCorner = 0, worstFace = 0;
  int hits = 0;
  for (double u = -4.5; u <= 4.5; u += 1.5)
    for (double v = -4.5; v <= 4.5; v += 1.5) {
      glm::dvec3 side1 = glm::normalize(glm::dvec3(1, -1, 0)), side2 = glm::normalize(glm::cross(dir, side1));
      glm::dvec3 origin = glm::dvec3(23.5) - 6.0 * dir + u * side1 + v * side2;
      RayStep step = firstHitAlongRay(fx, params, origin, dir, 25.0);
      if (u == 0 && v == 0) {
        // The apex itself: the crossings that face the normal keep the fit on the corner's faces,
        // so it hits; voxel fit points round it 0.43 voxel inward, past the guard (0.5 voxel of
        // first-order distance): a clean miss, which --guard 0.75 turns into a hit (README, guard).
        ASSERT_EQ(step.status, PssStatus::Hit);
        EXPECT_LT(truth.distance(step.hit), 0.45);
        PssParams projected = params;
        projected.fitPoints = FitPoints::Projected;
        EXPECT_EQ(firstHitAlongRay(fx, projected, origin, dir, 25.0).status, PssStatus::GuardRejected);
        projected.guard = 0.75;
        RayStep again = firstHitAlongRay(fx, projected, origin, dir, 25.0);
        ASSERT_EQ(again.status, PssStatus::Hit);
        EXPECT_LT(truth.distance(again.hit), 0.45);
        continue;
      }
      ASSERT_EQ(step.status, PssStatus::Hit) << "u " << u << " v " << v;
      ++hits;
      // Distance to the nearest edge of the cube decides how much rounding is allowed.
      glm::dvec3 q = glm::abs(step.hit - glm::dvec3(15.5)) - glm::dvec3(8.0);
      double sorted[3] = {q.x, q.y, q.z};
      std::sort(sorted, sorted + 3);
      double edgeDistance = -sorted[1];  // second largest excess: how far in from an edge
      double& worst = edgeDistance > 3 ? worstFace : worstCorner;
      worst = std::max(worst, truth.distance(step.hit));
    }
  EXPECT_EQ(hits, 48);
  EXPECT_LT(worstFace, 0.08);    // flat faces away from edges: epsilon plus the plane bias
  EXPECT_LT(worstCorner, 0.3);   // the smooth fit rounds the corner (measured 0.199; voxel fit points 0.43)
  std::printf("cube: worst distance on faces %.3f, near edges %.3f voxel\n", worstFace, worstCorner);
}

TEST(PssHardCases, BrentWithoutABracketEndsInsideItsIntervalAndStaysFinite) {
  // Start the corrector 3 voxels off the sphere: the minimum of eq. 4 lies beyond the search
  // interval [-b, b], so Brent cannot bracket it and must stop at the interval's end.
  VolumeFixture fx(makeSynthetic("synthetic:sphere,n=48"), 0.5);
  PssParams params;
  // Voxel fit points: 3 voxels out, the crossings facing the normal would still reach the sphere.
  params.fitPoints = FitPoints::Projected;
  PssConstants c = pssConstants(params, fx.grid);
  const Shape& truth = *fx.grid.truth;
  glm::dvec3 onSurface = glm::dvec3(23.5) + 16.0 * glm::normalize(glm::dvec3(0.3, 0.5, 0.8));
  Projection predicted = predictorProject(fx.volume(), c, onSurface);
  ASSERT_EQ(predicted.status, PssStatus::Hit);
  predicted.point = onSurface + 3.0 * truth.normal(onSurface);
  Projection corrected = correctorProject(fx.volume(), c, predicted);
  ASSERT_EQ(corrected.status, PssStatus::Hit);
  EXPECT_TRUE(finite(corrected.point) && finite(corrected.poly.n));
  // q = P + t n: inside the interval, and at its end (within Brent's tolerance, 1e-4 h), because
  // the minimum lies beyond it (measured |t| = 0.74992 for b = 0.75).
  const double t = glm::length(corrected.poly.q - predicted.point);
  EXPECT_LE(t, c.b + 1e-9);
  EXPECT_GE(t, c.b - 2 * kernel::BRENT_TOLERANCE * c.h) << "stopped inside the interval: the minimum was bracketed";
  EXPECT_LE(corrected.counts.corrector, c.correctorInnerIterations);
  EXPECT_LE(corrected.counts.brentEvaluations, corrected.counts.corrector * (kBrentIterations + 1));
  // The ray logic then refuses it: from 3 voxels out, P(r) is some 3 voxels from r (far past
  // epsilon) and the ray meets the fit near the sphere, outside the ball of radius b: one
  // projection, then a clean miss.
  RayStep step = pssRayStep(fx.volume(), params, c, predicted.point, -truth.normal(onSurface));
  expectWithinBounds(step, params);
  EXPECT_EQ(step.status, PssStatus::LeftBall);
  EXPECT_EQ(step.projections, 1);
}

TEST(PssHardCases, HundredthOfAMillimetreSpacingIsTheSameSurfaceScaled) {
  // Lengths are in voxels of the smallest spacing and kappa/tau in fractions of the range, so a
  // grid at 0.01 mm must give the unit-spacing answer scaled by 0.01 (no absolute epsilon hides).
  VolumeFixture unit(makeSynthetic("synthetic:sphere,n=40"), 0.5);
  VolumeFixture tiny(makeSynthetic("synthetic:sphere,n=40,sx=0.01,sy=0.01,sz=0.01"), 0.5);
  PssParams params;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 20; ++i) {
    glm::dvec3 dir = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)));
    glm::dvec3 origin = glm::dvec3(19.5) - 19.0 * dir + glm::dvec3(u(rng), u(rng), u(rng));
    RayStep a = firstHitAlongRay(unit, params, origin, dir, 30.0);
    RayStep b = firstHitAlongRay(tiny, params, 0.01 * origin, dir, 0.30);
    ASSERT_EQ(a.status, PssStatus::Hit);
    ASSERT_EQ(b.status, PssStatus::Hit);
    EXPECT_LT(unit.grid.truth->distance(a.hit), 0.06);
    EXPECT_LT(tiny.grid.truth->distance(b.hit) / 0.01, 0.06);
    EXPECT_LT(glm::length(b.hit / 0.01 - a.hit), 1e-3) << "ray " << i;
    EXPECT_GT(glm::dot(a.normal, b.normal), 1.0 - 1e-6);
  }
}
