#include "core/slim_fit.h"

#include "core/slim_lod.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

#include <tbb/parallel_for.h>

namespace isopoint {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
const double kGolden = (std::sqrt(5.0) - 1.0) / 2.0;  // g of eq. 5

/// The monomials 1, s, t, s^2, s t, t^2, s^3, s^2 t, s t^2, t^3 (slim.h's coefficient order).
void monomials(double s, double t, double* m) {
  m[0] = 1.0, m[1] = s, m[2] = t;
  m[3] = s * s, m[4] = s * t, m[5] = t * t;
  m[6] = s * s * s, m[7] = s * s * t, m[8] = s * t * t, m[9] = t * t * t;
}

/// Total degree of each monomial, to undo the 1/r scaling of the fit.
constexpr int kMonomialDegree[kSlimMaxCoefficients] = {0, 1, 1, 2, 2, 2, 3, 3, 3, 3};

/// Solves the symmetric positive semi-definite m x m system a x = b (row-major, m <= 10) by
/// Cholesky with a Tikhonov shift of 1e-12 of the mean diagonal; Singular when a pivot falls
/// below 1e-10 of the largest diagonal entry (the shift keeps x finite even then).
FitStatus solveSymmetric(int m, const double* a, const double* b, double* x) {
  double l[kSlimMaxCoefficients][kSlimMaxCoefficients] = {};
  double trace = 0.0, largest = 0.0;
  for (int i = 0; i < m; ++i) trace += a[i * m + i], largest = std::max(largest, a[i * m + i]);
  if (!(largest > 0.0) || !std::isfinite(trace)) return FitStatus::Singular;
  const double shift = 1e-12 * trace / m;
  FitStatus status = FitStatus::Ok;
  for (int j = 0; j < m; ++j) {
    double d = a[j * m + j] + shift;
    for (int k = 0; k < j; ++k) d -= l[j][k] * l[j][k];
    if (d < 1e-10 * largest) status = FitStatus::Singular;
    d = std::max(d, shift);
    l[j][j] = std::sqrt(d);
    for (int i = j + 1; i < m; ++i) {
      double s = a[i * m + j];
      for (int k = 0; k < j; ++k) s -= l[i][k] * l[j][k];
      l[i][j] = s / l[j][j];
    }
  }
  double y[kSlimMaxCoefficients];
  for (int i = 0; i < m; ++i) {
    double s = b[i];
    for (int k = 0; k < i; ++k) s -= l[i][k] * y[k];
    y[i] = s / l[i][i];
  }
  for (int i = m - 1; i >= 0; --i) {
    double s = y[i];
    for (int k = i + 1; k < m; ++k) s -= l[k][i] * x[k];
    x[i] = s / l[i][i];
  }
  return status;
}

/// Smallest eigenvalue of a symmetric 3x3 matrix, closed form (Smith 1961).
double smallestEigenvalue(const glm::dmat3& a) {
  const double p1 = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
  if (p1 == 0.0) return std::min(a[0][0], std::min(a[1][1], a[2][2]));
  const double q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
  const double p2 = (a[0][0] - q) * (a[0][0] - q) + (a[1][1] - q) * (a[1][1] - q) + (a[2][2] - q) * (a[2][2] - q) + 2.0 * p1;
  const double p = std::sqrt(p2 / 6.0);
  const double r = std::clamp(glm::determinant((a - q * glm::dmat3(1.0)) / p) / 2.0, -1.0, 1.0);
  const double phi = std::acos(r) / 3.0;
  return q + 2.0 * p * std::cos(phi + 2.0 * std::acos(-1.0) / 3.0);
}

/// A right-handed orthonormal frame (u, v, n) around the unit normal n.
void frameAround(const glm::dvec3& n, glm::dvec3& u, glm::dvec3& v) {
  // Cross with the axis least aligned with n: never near-parallel, so u is well conditioned.
  const glm::dvec3 a = std::abs(n.x) <= std::abs(n.y) && std::abs(n.x) <= std::abs(n.z) ? glm::dvec3(1, 0, 0)
                       : std::abs(n.y) <= std::abs(n.z)                                 ? glm::dvec3(0, 1, 0)
                                                                                         : glm::dvec3(0, 0, 1);
  u = glm::normalize(glm::cross(a, n));
  v = glm::cross(n, u);
}

/// Brent's parabolic minimisation without derivatives (Numerical Recipes "brent") on [a, b]
/// started from the interior x with f(x) = fx, absolute tolerance tol. f may return +inf (a
/// radius too small to fit): the parabolic step then fails its tests and a golden step is taken.
template <class F>
double brentMinimise(const F& f, double a, double b, double x, double fx, double tol, int maxIterations) {
  constexpr double kCGold = 0.3819660112501051;
  double w = x, v = x, fw = fx, fv = fx, d = 0.0, e = 0.0;
  for (int it = 0; it < maxIterations; ++it) {
    const double xm = 0.5 * (a + b);
    if (std::abs(x - xm) <= 2.0 * tol - 0.5 * (b - a)) break;
    bool golden = true;
    if (std::abs(e) > tol) {
      const double r = (x - w) * (fx - fv);
      double q = (x - v) * (fx - fw);
      double p = (x - v) * q - (x - w) * r;
      q = 2.0 * (q - r);
      if (q > 0.0) p = -p;
      q = std::abs(q);
      const double previous = e;
      e = d;
      // Accept the parabola's vertex only inside (a, b) and moving less than half the step before last.
      if (std::abs(p) < std::abs(0.5 * q * previous) && p > q * (a - x) && p < q * (b - x)) {
        d = p / q;
        const double u = x + d;
        if (u - a < 2.0 * tol || b - u < 2.0 * tol) d = xm >= x ? tol : -tol;
        golden = false;
      }
    }
    if (golden) {
      e = x >= xm ? a - x : b - x;
      d = kCGold * e;
    }
    const double u = std::abs(d) >= tol ? x + d : x + (d >= 0.0 ? tol : -tol);
    const double fu = f(u);
    if (fu <= fx) {
      (u >= x ? a : b) = x;
      v = w, fv = fw, w = x, fw = fx, x = u, fx = fu;
    } else {
      (u < x ? a : b) = u;
      if (fu <= fw || w == x) {
        v = w, fv = fw, w = u, fw = fu;
      } else if (fu <= fv || v == x || v == w) {
        v = u, fv = fu;
      }
    }
  }
  return x;
}

/// What the level search decided for one centre.
struct CentreFit {
  SlimLocalFit fit;
  bool leaf = false;
};

/// What a build takes from the whole cloud, whether it runs at once or in slabs.
struct SlimGlobals {
  double diagonal = 0.0, r0 = 0.0, lambda = 0.0, tErr = 0.0;
};

SlimGlobals globalsOf(const Bounds& box, const SlimNeighbourhood& near, const SlimFitParams& params) {
  SlimGlobals g;
  g.diagonal = glm::length(box.hi - box.lo);
  g.r0 = g.diagonal / 10.0;  // paper 002 section 2: r0 = L / 10
  g.lambda = near.lambda;
  // Three spacings: the smallest T_err whose penalty outweighs the noise a fit of a few dozen
  // points absorbs (measured on noisy spheres), so E(r) has an essential minimum above the
  // sampling limit.
  g.tErr = params.tErr > 0.0 ? params.tErr : 3.0 * near.spacing;
  return g;
}

class Builder {
 public:
  /// A build over `cloud`; `own` (one flag a point, or null for all) holds the points whose
  /// coverage it answers for and among which it picks centres, the rest only lend their samples
  /// to the fits (a slab's overlap). Without `globals` they come from this cloud.
  /// `prior`: leaves already fitted (the previous slab's) whose coverage of these points counts.
  Builder(const PointCloud& cloud, const SlimFitParams& params, const SlimProgress& progress,
          const SlimGlobals* globals = nullptr, const std::vector<char>* own = nullptr,
          const std::vector<Surfel>* prior = nullptr)
      : cloud_(cloud), params_(params), progress_(progress), own_(own), prior_(prior), tree_(cloud.positions) {
    const SlimGlobals g = globals ? *globals : globalsOf(cloud.bounds(), slimNeighbourhood(cloud, tree_), params);
    diagonal_ = g.diagonal, r0_ = g.r0, lambda_ = g.lambda, tErr_ = g.tErr;
  }

  /// The surfels of levels 1 and below, not yet linked into a tree.
  std::vector<Surfel> run();
  [[nodiscard]] double tErr() const { return tErr_; }

 private:
  double energy(const SlimLocalFit& f) const {
    return f.status == FitStatus::Ok ? slimEnergy(f.error, lambda_, tErr_, f.surfel.radius) : kInf;
  }
  CentreFit fitCentre(const glm::dvec3& c, int level) const;
  void addOverlap(const Surfel& s, std::vector<double>& overlap, std::vector<std::uint32_t>& scratch) const;

  const PointCloud& cloud_;
  const SlimFitParams& params_;
  const SlimProgress& progress_;
  const std::vector<char>* own_;
  const std::vector<Surfel>* prior_;
  KdTree tree_;
  double diagonal_ = 0.0, r0_ = 0.0, lambda_ = 0.0, tErr_ = 0.0;
};

CentreFit Builder::fitCentre(const glm::dvec3& c, int level) const {
  std::vector<std::uint32_t> scratch;
  auto fit = [&](double r) { return fitSlimSurfel(cloud_, tree_, c, r, params_.degree, scratch); };
  // Brent on E over [lo, hi] from (x, its fit, E(x)): the fit of the least E met.
  auto minimiseInside = [&](double lo, double hi, double x, SlimLocalFit best, double bestEnergy) {
    auto e = [&](double r) {
      SlimLocalFit f = fit(r);
      const double value = energy(f);
      if (value < bestEnergy) best = f, bestEnergy = value;
      return value;
    };
    brentMinimise(e, lo, hi, x, bestEnergy, 1e-3 * x, 40);
    return best;
  };
  // The triplet (r_l, r_m, r_r) = r0 (g^(k+1), g^k, g^(k-1)) of eq. 5.
  const double rr = r0_ * std::pow(kGolden, level - 1), rm = rr * kGolden, rl = rm * kGolden;
  const SlimLocalFit fl = fit(rl), fm = fit(rm), fr = fit(rr);
  const bool last = level >= params_.levels;
  if (fm.status == FitStatus::Ok && fr.status == FitStatus::Ok) {
    // Conditions (4). A ball at r_l too small to fit counts as E = +inf with no measurable error:
    // the sampling resolves nothing below it, so a minimum of E lies above r_l.
    const double el = energy(fl), em = energy(fm), er = energy(fr);
    const bool smallFits = fl.status == FitStatus::Ok;
    if (el > em && em < er && (!smallFits || fl.error < fm.error) && fm.error < fr.error) {
      return {minimiseInside(rl, rr, rm, fm, em), true};
    }
    if (em >= er) {
      // E still falls at r_r: the minimum lies above this triplet, and the finer triplets of the
      // next levels can never reach it (the paper's scheme would push the region down to the
      // sampling limit). Follow E upwards in golden steps to a bracket, then Brent inside it.
      double a = rm, mid = rr, midEnergy = er;
      SlimLocalFit best = fr;
      for (double r = rr / kGolden; r <= diagonal_; r /= kGolden) {
        SlimLocalFit f = fit(r);
        const double value = energy(f);
        if (!(value < midEnergy)) return {minimiseInside(a, r, mid, best, midEnergy), true};
        a = mid, mid = r, midEnergy = value, best = f;
      }
      return {best, true};
    }
    if (!last) return {fr, false};  // an internal surfel fitted with r = r0 g^(k-1)
  }
  // No essential minimum here and no finer level to look in (or the finer balls hold too few
  // points): a leaf at the triplet radius of least energy, or the first ball large enough to fit.
  const SlimLocalFit* best = nullptr;
  for (const SlimLocalFit* f : {&fl, &fm, &fr})
    if (f->status == FitStatus::Ok && (!best || energy(*f) < energy(*best))) best = f;
  if (best) return {*best, true};
  for (double r = rr / kGolden; r < 4.0 * diagonal_; r /= kGolden) {
    SlimLocalFit f = fit(r);
    if (f.status == FitStatus::Ok) return {f, true};
  }
  throw std::invalid_argument("SLIM fit: no ball around point (" + std::to_string(c.x) + ", " + std::to_string(c.y) + ", " +
                              std::to_string(c.z) + ") holds a fit of degree " + std::to_string(params_.degree) +
                              ": the points do not sample a surface");
}

void Builder::addOverlap(const Surfel& s, std::vector<double>& overlap, std::vector<std::uint32_t>& scratch) const {
  // o(x) = sum_j G(|x - c_j| / (alpha r_j)): the overlap measure of paper 002 section 2.
  const double support = kSlimAlpha * s.radius;
  tree_.radius(s.centre, support, scratch);
  for (std::uint32_t i : scratch) overlap[i] += slimWeight(glm::length(glm::dvec3(cloud_.positions[i]) - s.centre), support);
}

std::vector<Surfel> Builder::run() {
  const std::size_t n = cloud_.size();
  std::vector<Surfel> surfels;
  std::vector<double> leafOverlap(n, 0.0), levelOverlap(n, 0.0);
  std::vector<std::uint32_t> scratch, order;
  std::vector<std::uint32_t> blocked(n, 0);
  std::uint32_t batchStamp = 0;
  std::mt19937 rng(params_.seed);
  if (prior_)
    for (const Surfel& s : *prior_)
      if (s.leaf) addOverlap(s, leafOverlap, scratch);
  for (int level = 1; level <= params_.levels; ++level) {
    // Level k covers what the leaves of levels 1..k-1 left uncovered (section 2).
    order.clear();
    for (std::uint32_t i = 0; i < n; ++i)
      if (leafOverlap[i] < kSlimGamma && (!own_ || (*own_)[i])) order.push_back(i);
    if (order.empty()) break;
    std::shuffle(order.begin(), order.end(), rng);
    std::fill(levelOverlap.begin(), levelOverlap.end(), 0.0);
    const double rr = r0_ * std::pow(kGolden, level - 1);
    auto covered = [&](std::uint32_t i) { return leafOverlap[i] + levelOverlap[i] >= kSlimGamma; };
    for (;;) {
      // A batch: uncovered points in random order, each at least r_r from the batch's earlier
      // picks. A surfel of radius r <= r_r covers only within alpha r < r_r, so fitting the batch
      // at once gives what fitting its centres one by one in this order would give (up to the
      // leaves that followed E above r_r).
      ++batchStamp;
      std::vector<std::uint32_t> batch;
      for (std::uint32_t i : order) {
        if (covered(i) || blocked[i] == batchStamp) continue;
        batch.push_back(i);
        tree_.radius(glm::dvec3(cloud_.positions[i]), rr, scratch);
        for (std::uint32_t j : scratch) blocked[j] = batchStamp;
      }
      if (batch.empty()) break;
      std::vector<CentreFit> fits(batch.size());
      tbb::parallel_for(std::size_t(0), batch.size(),
                        [&](std::size_t b) { fits[b] = fitCentre(glm::dvec3(cloud_.positions[batch[b]]), level); });
      for (CentreFit& f : fits) {
        Surfel s = f.fit.surfel;
        s.level = level;
        s.leaf = f.leaf;
        addOverlap(s, f.leaf ? leafOverlap : levelOverlap, scratch);
        surfels.push_back(s);
      }
      if (progress_) {
        std::size_t coveredCount = 0, counted = 0;
        for (std::size_t i = 0; i < n; ++i)
          if (!own_ || (*own_)[i]) coveredCount += leafOverlap[i] >= kSlimGamma, ++counted;
        progress_(double(coveredCount) / double(std::max<std::size_t>(counted, 1)));
      }
    }
  }
  return surfels;
}

/// A level of surfels with the leaves each stands for (indices into the leaves).
struct CoverLevel {
  std::vector<Surfel> surfels;
  std::vector<std::vector<std::uint32_t>> leaves;
};

/// One coarse cover above `below` (a level that covers the surface): greedy clusters of the
/// level's centres within kSlimCoverSpread of its median radius whose normals agree with the
/// cluster's first (so two sheets of a thin wall are never one surfel), in an order drawn from
/// `seed`. Each cluster's surfel is centred on its first member, with the least radius whose
/// alpha-ball holds every member's alpha-ball (drawn in their place it covers what they covered),
/// and its polynomial fitted by weighted least squares to the samples of the leaves it stands for
/// only. A cluster whose samples hold no fit keeps its members, copied, as covers of themselves.
CoverLevel coverAbove(const CoverLevel& below, const PointCloud& samples, int degree, unsigned seed) {
  const std::vector<Surfel>& b = below.surfels;
  std::vector<double> radii;
  std::vector<glm::dvec3> centres;
  for (const Surfel& x : b) radii.push_back(x.radius), centres.push_back(x.centre);
  std::nth_element(radii.begin(), radii.begin() + long(radii.size() / 2), radii.end());
  const double spread = kSlimCoverSpread * radii[radii.size() / 2];
  const KdTree tree(centres);
  std::vector<std::uint32_t> order(b.size());
  std::iota(order.begin(), order.end(), 0u);
  std::shuffle(order.begin(), order.end(), std::mt19937(seed));
  std::vector<char> taken(b.size(), 0);
  std::vector<std::vector<std::uint32_t>> clusters;
  std::vector<std::uint32_t> near;
  for (std::uint32_t i : order) {
    if (taken[i]) continue;
    tree.radius(b[i].centre, spread, near);
    clusters.push_back({i});
    taken[i] = 1;
    for (std::uint32_t j : near)
      if (!taken[j] && glm::dot(b[j].n, b[i].n) >= kSlimCoverNormalAgreement) taken[j] = 1, clusters.back().push_back(j);
  }
  std::vector<CoverLevel> parts(clusters.size());
  tbb::parallel_for(std::size_t(0), clusters.size(), [&](std::size_t k) {
    const std::vector<std::uint32_t>& members = clusters[k];
    const glm::dvec3 c = b[members[0]].centre;
    double r = 0.0;
    std::vector<std::uint32_t> leaves;
    for (std::uint32_t j : members) {
      r = std::max(r, glm::length(b[j].centre - c) / kSlimAlpha + b[j].radius);
      leaves.insert(leaves.end(), below.leaves[j].begin(), below.leaves[j].end());
    }
    PointCloud own;
    for (std::uint32_t leaf : leaves)
      for (std::uint32_t q = kSlimLeafSamples * leaf; q < kSlimLeafSamples * (leaf + 1); ++q) own.positions.push_back(samples.positions[q]), own.normals.push_back(samples.normals[q]);
    const KdTree ownTree(own.positions);
    std::vector<std::uint32_t> scratch;
    for (int grow = 0; grow < 4; ++grow, r /= kGolden) {
      SlimLocalFit f = fitSlimSurfel(own, ownTree, c, r, degree, scratch);
      if (f.status != FitStatus::Ok) continue;
      f.surfel.leaf = false;
      f.surfel.cover = true;
      parts[k].surfels = {f.surfel};
      parts[k].leaves = {std::move(leaves)};
      return;
    }
    for (std::uint32_t j : members) {  // no fit: the members stand for themselves
      Surfel copy = b[j];
      copy.leaf = false;
      copy.cover = true;
      parts[k].surfels.push_back(copy);
      parts[k].leaves.push_back(below.leaves[j]);
    }
  });
  CoverLevel out;
  for (CoverLevel& p : parts) {
    for (Surfel& x : p.surfels) out.surfels.push_back(x);
    for (auto& l : p.leaves) out.leaves.push_back(std::move(l));
  }
  return out;
}

/// The leaves of a build under coarse covers for level of detail (coverAbove, bottom-up from the
/// leaves), fitted to samples of the leaves' own surfaces. Covers stop at kSlimTopCover surfels,
/// or where a cover would not be a third smaller than the level below. Levels: the coarsest cover
/// 1, ..., the leaves last. The build's internal surfels (fits whose E(r) had no minimum in their
/// triplet) are not covers, and are dropped.
std::vector<Surfel> leavesUnderCovers(const std::vector<Surfel>& built, const SlimFitParams& params) {
  std::vector<CoverLevel> levels(1);  // finest first: the leaves
  PointCloud samples;
  for (const Surfel& x : built)
    if (x.leaf) {
      levels[0].leaves.push_back({std::uint32_t(levels[0].surfels.size())});
      levels[0].surfels.push_back(x);
      sampleSlimLeaf(x, samples);
    }
  while (levels.back().surfels.size() > kSlimTopCover) {
    CoverLevel cover = coverAbove(levels.back(), samples, params.degree, params.seed + unsigned(levels.size()));
    if (3 * cover.surfels.size() > 2 * levels.back().surfels.size()) break;
    levels.push_back(std::move(cover));
  }
  std::vector<Surfel> out;
  for (std::size_t k = levels.size(); k-- > 0;)
    for (Surfel& x : levels[k].surfels) {
      x.level = int(levels.size() - k);
      out.push_back(x);
    }
  return out;
}

/// Links levels 1.. of `s` into the model's tree under a root centred at `rootCentre`.
void linkTree(SlimModel& model, std::vector<Surfel> s, const glm::dvec3& rootCentre) {
  // The root: a ball around the box centre enclosing every surfel ball, with no surface of its own.
  Surfel root;
  root.centre = rootCentre;
  for (const Surfel& x : s) root.radius = std::max(root.radius, glm::length(x.centre - root.centre) + x.radius);
  root.level = 0;
  root.leaf = false;
  s.insert(s.begin(), root);
  // Parent of a level k+1 surfel: the level-k surfel whose weight G(|x - c| / (alpha r)) is the
  // largest at its centre (the cover whose alpha-ball holds it most deeply; its own cluster's
  // holds it), among the 8 nearest centres; the nearest where none weighs it.
  int maxLevel = 0;
  for (const Surfel& x : s) maxLevel = std::max(maxLevel, x.level);
  std::vector<std::int32_t> parentOf(s.size(), -1);
  for (int level = 1; level <= maxLevel; ++level) {
    std::vector<std::int32_t> parents;
    std::vector<glm::dvec3> centres;
    for (std::size_t i = 0; i < s.size(); ++i)
      if (s[i].level == level - 1 && !s[i].leaf) parents.push_back(std::int32_t(i)), centres.push_back(s[i].centre);
    const KdTree parentTree(centres);
    std::vector<std::uint32_t> nearest;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s[i].level != level) continue;
      parentTree.nearest(s[i].centre, 8, nearest);
      if (nearest.empty()) {
        parentOf[i] = 0;
        continue;
      }
      std::uint32_t best = nearest[0];
      double bestWeight = 0.0;
      for (std::uint32_t j : nearest) {
        const Surfel& p = s[std::size_t(parents[j])];
        const double w = slimWeight(glm::length(s[i].centre - p.centre), kSlimAlpha * p.radius);
        if (w > bestWeight) best = j, bestWeight = w;
      }
      parentOf[i] = parents[best];
    }
  }
  // Breadth-first order: each level after the one above, grouped by parent, so children are
  // contiguous and parents come first.
  std::vector<std::vector<std::int32_t>> children(s.size());
  for (std::size_t i = 1; i < s.size(); ++i) children[std::size_t(parentOf[i])].push_back(std::int32_t(i));
  std::vector<std::int32_t> order = {0}, newIndex(s.size(), -1);
  newIndex[0] = 0;
  for (std::size_t head = 0; head < order.size(); ++head)
    for (std::int32_t i : children[std::size_t(order[head])]) {
      newIndex[std::size_t(i)] = std::int32_t(order.size());
      order.push_back(i);
    }
  std::vector<Surfel> sorted(s.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    Surfel x = s[std::size_t(order[k])];
    x.parent = parentOf[std::size_t(order[k])] < 0 ? -1 : newIndex[std::size_t(parentOf[std::size_t(order[k])])];
    x.firstChild = -1, x.childCount = 0;
    sorted[k] = x;
  }
  for (std::size_t k = 1; k < sorted.size(); ++k) {
    Surfel& p = sorted[std::size_t(sorted[k].parent)];
    if (p.childCount++ == 0) p.firstChild = std::int32_t(k);
  }
  model.surfels = std::move(sorted);
  model.root = 0;
}

/// The build in slabs across the longest axis (buildSlim's contract).
SlimModel buildInSlabs(const PointCloud& cloud, const SlimFitParams& params, const SlimProgress& progress) {
  const Bounds box = cloud.bounds();
  const glm::dvec3 extent = box.hi - box.lo;
  const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : extent.y >= extent.z ? 1 : 2;
  const double lo = box.lo[axis], width = extent[axis] / params.slabs;
  const double overlap = glm::length(extent) / 10.0;  // r0: the triplets' largest ball
  auto slabOf = [&](double x) { return std::clamp(int((x - lo) / width), 0, params.slabs - 1); };
  // One slab's points: its own and those within the overlap of it, copied, flagged as own or not.
  auto cut = [&](int k, PointCloud& part, std::vector<char>& own) {
    part = PointCloud{};
    own = std::vector<char>{};
    const double a = lo + k * width - overlap, b = lo + (k + 1) * width + overlap;
    std::size_t count = 0;
    for (const glm::vec3& p : cloud.positions) count += p[axis] >= a && p[axis] <= b;
    part.positions.reserve(count), part.normals.reserve(count), own.reserve(count);  // no growth slack
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const double x = cloud.positions[i][axis];
      if (x < a || x > b) continue;
      part.positions.push_back(cloud.positions[i]);
      part.normals.push_back(cloud.normals[i]);
      own.push_back(char(slabOf(x) == k));
    }
  };
  // The whole cloud's lambda and spacing, each slab's own points' sums added in order.
  PointCloud part;
  std::vector<char> own;
  SlimNeighbourhood whole;
  double lambdaSum = 0.0, spacingSum = 0.0;
  for (int k = 0; k < params.slabs; ++k) {
    cut(k, part, own);
    if (part.size() < 11) continue;
    const SlimNeighbourhood near = slimNeighbourhood(part, KdTree(part.positions), &own);
    lambdaSum += near.lambda * double(near.points), spacingSum += near.spacing * double(near.points);
    whole.points += near.points;
  }
  if (whole.points == 0) throw std::invalid_argument("SLIM fit: no slab of " + std::to_string(params.slabs) +
                                                    " holds the 11 points lambda needs (fewer slabs)");
  whole.lambda = lambdaSum / double(whole.points);
  whole.spacing = spacingSum / double(whole.points);
  const SlimGlobals globals = globalsOf(box, whole, params);
  std::vector<Surfel> surfels, previous;
  for (int k = 0; k < params.slabs; ++k) {
    cut(k, part, own);
    if (std::find(own.begin(), own.end(), char(1)) == own.end()) continue;  // an empty slab
    SlimFitParams slabParams = params;
    slabParams.seed = params.seed + unsigned(k);
    const SlimProgress slabProgress = [&](double f) {
      if (progress) progress((double(k) + f) / double(params.slabs));
    };
    // The previous slab's leaves cover this one's points in the overlap, as one build would.
    std::vector<Surfel> mine = Builder(part, slabParams, slabProgress, &globals, &own, &previous).run();
    surfels.insert(surfels.end(), mine.begin(), mine.end());
    previous = std::move(mine);
  }
  SlimModel model;
  model.degree = params.degree;
  model.tErr = globals.tErr;
  model.alpha = kSlimAlpha;
  linkTree(model, leavesUnderCovers(surfels, params), box.centre());
  return model;
}

}  // namespace

SlimLocalFit fitSlimSurfel(const PointCloud& cloud, const KdTree& tree, const glm::dvec3& c, double r, int degree,
                           std::vector<std::uint32_t>& scratch) {
  SlimLocalFit out;
  out.surfel.centre = c;
  out.surfel.radius = r;
  tree.radius(c, r, scratch);
  // The normal at c: the weighted mean of the input normals in the ball (section 2).
  glm::dvec3 normalSum(0.0);
  double weightSum = 0.0;
  for (std::uint32_t i : scratch) {
    const double w = slimWeight(glm::length(glm::dvec3(cloud.positions[i]) - c), r);
    if (w <= 0.0) continue;
    normalSum += w * glm::dvec3(cloud.normals[i]);
    weightSum += w;
    ++out.points;
  }
  const int m = slimCoefficientCount(degree);
  if (out.points < 2 * m) return out;
  if (!(glm::length(normalSum) > 1e-3 * weightSum)) {
    out.status = FitStatus::Singular;
    return out;
  }
  Surfel& s = out.surfel;
  s.n = glm::normalize(normalSum);
  frameAround(s.n, s.u, s.v);
  // Weighted least squares of w = poly(u, v) in coordinates scaled by 1/r, so the normal
  // equations hold numbers near 1 whatever the radius.
  double a[kSlimMaxCoefficients * kSlimMaxCoefficients] = {}, b[kSlimMaxCoefficients] = {}, mono[kSlimMaxCoefficients];
  double zz = 0.0;
  for (std::uint32_t i : scratch) {
    const glm::dvec3 d = glm::dvec3(cloud.positions[i]) - c;
    const double w = slimWeight(glm::length(d), r);
    if (w <= 0.0) continue;
    const double z = glm::dot(d, s.n) / r;
    monomials(glm::dot(d, s.u) / r, glm::dot(d, s.v) / r, mono);
    for (int j = 0; j < m; ++j) {
      b[j] += w * mono[j] * z;
      for (int k = 0; k <= j; ++k) a[j * m + k] += w * mono[j] * mono[k];
    }
    zz += w * z * z;
  }
  for (int j = 0; j < m; ++j)
    for (int k = j + 1; k < m; ++k) a[j * m + k] = a[k * m + j];
  double x[kSlimMaxCoefficients] = {};
  out.status = solveSymmetric(m, a, b, x);
  // e(r)^2 = sum w (z - m.x)^2 / sum w = (zz - 2 x.b + x.A x) / sum w, in the scaled units.
  double residual = zz;
  for (int j = 0; j < m; ++j) {
    double ax = 0.0;
    for (int k = 0; k < m; ++k) ax += a[j * m + k] * x[k];
    residual += x[j] * (ax - 2.0 * b[j]);
  }
  out.error = r * std::sqrt(std::max(residual, 0.0) / weightSum);
  for (int j = 0; j < m; ++j) s.coefficients[std::size_t(j)] = x[j] * std::pow(r, 1 - kMonomialDegree[j]);
  return out;
}

int slimSlabsFor(std::size_t points, double bytesFree) {
  if (double(points) * kSlimBuildBytesPerPoint <= bytesFree) return 1;
  // A slab of K holds 1/K of the points and those within r0 = L / 10 on either side of it (at most
  // a fifth of the cloud's length), copied (24 bytes a point) with its own build's structures.
  const double share = bytesFree / (double(points) * (kSlimBuildBytesPerPoint + 24.0)) - 0.2;
  if (!(share > 0.0)) return 64;
  return std::clamp(int(std::ceil(1.0 / share)), 2, 64);
}

SlimNeighbourhood slimNeighbourhood(const PointCloud& cloud, const KdTree& tree, const std::vector<char>* counted) {
  const std::size_t n = cloud.size();
  std::vector<double> eigen(n, 0.0), spacing(n, 0.0);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    if (counted && !(*counted)[i]) return;
    std::vector<std::uint32_t> near;
    const glm::dvec3 p(cloud.positions[i]);
    tree.nearest(p, 11, near);  // the point and its ten nearest neighbours, nearest (itself) first
    for (std::size_t k = 1; k <= 6 && k < near.size(); ++k)
      spacing[i] += glm::length(glm::dvec3(cloud.positions[near[k]]) - p) / 6.0;
    glm::dvec3 mean(0.0);
    for (std::uint32_t j : near) mean += glm::dvec3(cloud.positions[j]);
    mean /= double(near.size());
    glm::dmat3 cov(0.0);
    for (std::uint32_t j : near) {
      const glm::dvec3 d = glm::dvec3(cloud.positions[j]) - mean;
      cov += glm::outerProduct(d, d);
    }
    eigen[i] = std::max(0.0, smallestEigenvalue(cov / double(near.size())));
  });
  // Summed in index order so the answer does not depend on the thread schedule.
  SlimNeighbourhood out;
  double lambdaSum = 0.0, spacingSum = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    if (!counted || (*counted)[i]) lambdaSum += eigen[i], spacingSum += spacing[i], ++out.points;
  if (out.points) {
    out.lambda = lambdaSum / double(out.points);
    out.spacing = spacingSum / double(out.points);
  }
  return out;
}

SlimModel buildSlim(const PointCloud& cloud, const SlimFitParams& params, const SlimProgress& progress) {
  if (params.degree < 1 || params.degree > 3)
    throw std::invalid_argument("SLIM fit: degree " + std::to_string(params.degree) + " is not 1, 2 or 3");
  if (!(params.tErr >= 0.0) || !std::isfinite(params.tErr))
    throw std::invalid_argument("SLIM fit: T_err " + std::to_string(params.tErr) + " is not a finite length >= 0");
  if (params.levels < 1) throw std::invalid_argument("SLIM fit: levels " + std::to_string(params.levels) + " < 1");
  if (params.slabs > 64) throw std::invalid_argument("SLIM fit: " + std::to_string(params.slabs) + " slabs; at most 64");
  if (cloud.size() < 11)
    throw std::invalid_argument("SLIM fit: " + std::to_string(cloud.size()) +
                                " points; lambda of eq. 3 needs each point and ten neighbours (at least 11 points)");
  if (!cloud.hasNormals()) throw std::invalid_argument("SLIM fit: the points have no normals");
  validatePointCloud(cloud);
  const Bounds b = cloud.bounds();
  if (!(glm::length(b.hi - b.lo) > 0.0)) throw std::invalid_argument("SLIM fit: all points coincide (zero bounding box)");
  if (params.slabs > 1) return buildInSlabs(cloud, params, progress);
  Builder builder(cloud, params, progress);
  SlimModel model;
  model.degree = params.degree;
  model.tErr = builder.tErr();
  model.alpha = kSlimAlpha;
  linkTree(model, leavesUnderCovers(builder.run(), params), b.centre());
  return model;
}

}  // namespace isopoint
