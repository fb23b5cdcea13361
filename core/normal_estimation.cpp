#include "core/normal_estimation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <queue>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/kd_tree.h"

namespace isopoint {

namespace {

// A second principal spread below either bound is no surface: below the first the points are
// collinear (or coincident) to double precision, below the second to the resolution of the float
// coordinates they came from (half an ulp of the largest coordinate, with a margin of 16).
constexpr double kRelativeSpread = 1e-6;
constexpr double kFloatResolution = 8.0 * double(std::numeric_limits<float>::epsilon());

// Jacobi on a 3x3 converges quadratically: a handful of sweeps; the cap only guards the loop.
constexpr int kMaxSweeps = 50;

glm::dvec3 awayFrom(const glm::dvec3& p, const glm::dvec3& centre) {
  const glm::dvec3 d = p - centre;
  const double length = glm::length(d);
  return length > 0.0 ? d / length : glm::dvec3(0.0, 0.0, 1.0);
}

}  // namespace

SymmetricEigen3 symmetricEigen(const glm::dmat3& m) {
  double a[3][3], v[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      a[i][j] = 0.5 * (m[i][j] + m[j][i]);
      v[i][j] = i == j ? 1.0 : 0.0;
    }
  for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    const double diagonal = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
    if (off <= 1e-32 * diagonal || off == 0.0) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (a[p][q] == 0.0) continue;
        // The rotation that zeroes a[p][q], by its smaller angle (Numerical Recipes 11.1): for a
        // huge theta t underflows to 0 and the rotation is the identity, never NaN.
        const double theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
        const double t = (theta >= 0.0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
        for (int k = 0; k < 3; ++k) {
          const double kp = a[k][p], kq = a[k][q];
          a[k][p] = c * kp - s * kq;
          a[k][q] = s * kp + c * kq;
        }
        for (int k = 0; k < 3; ++k) {
          const double pk = a[p][k], qk = a[q][k];
          a[p][k] = c * pk - s * qk;
          a[q][k] = s * pk + c * qk;
        }
        for (int k = 0; k < 3; ++k) {
          const double kp = v[k][p], kq = v[k][q];
          v[k][p] = c * kp - s * kq;
          v[k][q] = s * kp + c * kq;
        }
      }
  }
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int i, int j) { return a[i][i] < a[j][j]; });
  SymmetricEigen3 e;
  for (int i = 0; i < 3; ++i) {
    e.values[i] = a[order[i]][order[i]];
    e.vectors[i] = glm::normalize(glm::dvec3(v[0][order[i]], v[1][order[i]], v[2][order[i]]));
  }
  return e;
}

void PcaNormalFit::init() { *this = PcaNormalFit(); }

void PcaNormalFit::add(const glm::dvec3& p) {
  if (count_ == 0) origin_ = p;
  const glm::dvec3 d = p - origin_;
  sum_ += d;
  outer_ += glm::outerProduct(d, d);
  maxAbsCoordinate_ = std::max(maxAbsCoordinate_, std::max(std::abs(p.x), std::max(std::abs(p.y), std::abs(p.z))));
  ++count_;
}

FitStatus PcaNormalFit::finalize() {
  normal_ = glm::dvec3(0.0, 0.0, 1.0);
  if (count_ < 3) return FitStatus::TooFewNeighbours;
  const double inverse = 1.0 / double(count_);
  const glm::dvec3 mean = sum_ * inverse;
  const SymmetricEigen3 e = symmetricEigen(outer_ * inverse - glm::outerProduct(mean, mean));
  normal_ = e.vectors[0];
  const double spread = std::sqrt(std::max(e.values[1], 0.0));
  const double extent = std::sqrt(std::max(e.values[2], 0.0));
  if (spread <= std::max(kRelativeSpread * extent, kFloatResolution * maxAbsCoordinate_)) return FitStatus::Singular;
  return FitStatus::Ok;
}

NormalEstimate estimateNormals(PointCloud& cloud, const NormalEstimationParams& params) {
  const std::size_t n = cloud.size();
  if (n < 3)
    throw std::invalid_argument("normal estimation needs at least 3 points, the cloud has " + std::to_string(n));
  if (params.k < 2) throw std::invalid_argument("normal estimation needs k >= 2 neighbours, got " + std::to_string(params.k));
  for (std::size_t i = 0; i < n; ++i) {
    const glm::vec3& p = cloud.positions[i];
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)))
      throw std::invalid_argument("normal estimation: point " + std::to_string(i) + " has a non-finite coordinate");
  }
  const std::size_t k = std::min<std::size_t>(std::size_t(params.k), n - 1);

  // PCA per point, in parallel; each point writes only its own slots, so the answer does not
  // depend on the schedule.
  const KdTree tree(cloud.positions);
  std::vector<std::uint32_t> neighbours(n * k);
  std::vector<glm::dvec3> normals(n);
  std::vector<std::uint8_t> planar(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const tbb::blocked_range<std::size_t>& range) {
    std::vector<std::uint32_t> found;
    PcaNormalFit fit;
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      tree.nearest(glm::dvec3(cloud.positions[i]), int(k + 1), found);
      fit.init();
      for (std::uint32_t j : found) fit.add(glm::dvec3(cloud.positions[j]));
      planar[i] = fit.finalize() == FitStatus::Ok;
      normals[i] = fit.normal();
      // The point is among its k + 1 nearest unless more than k duplicates of it crowd it out; the
      // graph keeps the k others either way.
      std::size_t m = 0;
      for (std::uint32_t j : found)
        if (j != i && m < k) neighbours[i * k + m++] = j;
    }
  });

  // The symmetric k-nearest-neighbour graph over the points with a plane (Hoppe 1992's
  // Riemannian graph without its EMST edges: a degenerate point has no normal to pass on), as
  // adjacency lists; an edge found from both ends is listed twice, which Prim's visited test absorbs.
  std::vector<std::size_t> start(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (planar[i])
      for (std::size_t m = 0; m < k; ++m)
        if (planar[neighbours[i * k + m]]) ++start[i + 1], ++start[neighbours[i * k + m] + 1];
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<std::uint32_t> adjacent(start[n]);
  std::vector<std::size_t> fill(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    if (planar[i])
      for (std::size_t m = 0; m < k; ++m) {
        const std::uint32_t j = neighbours[i * k + m];
        if (!planar[j]) continue;
        adjacent[fill[i]++] = j;
        adjacent[fill[j]++] = std::uint32_t(i);
      }

  NormalEstimate result;
  std::vector<std::uint8_t> reached(n, 0), oriented(n, 0);
  std::vector<std::uint32_t> component;
  // (cost, point to orient, its oriented neighbour); ties fall to the lower indices, so the order
  // is fixed.
  using Edge = std::tuple<double, std::uint32_t, std::uint32_t>;
  std::priority_queue<Edge, std::vector<Edge>, std::greater<Edge>> front;
  auto pushEdges = [&](std::uint32_t i) {
    for (std::size_t e = start[i]; e < start[i + 1]; ++e) {
      const std::uint32_t j = adjacent[e];
      if (!oriented[j]) front.emplace(1.0 - std::abs(glm::dot(normals[i], normals[j])), j, i);
    }
  };
  for (std::size_t first = 0; first < n; ++first) {
    if (!planar[first] || reached[first]) continue;
    component.assign(1, std::uint32_t(first));
    reached[first] = 1;
    for (std::size_t h = 0; h < component.size(); ++h)
      for (std::size_t e = start[component[h]]; e < start[component[h] + 1]; ++e)
        if (!reached[adjacent[e]]) reached[adjacent[e]] = 1, component.push_back(adjacent[e]);
    // A scrap smaller than one neighbourhood is no surface to orient (noise, or a fragment cut
    // off by degenerate points): it takes the fallback below.
    if (component.size() < k) continue;
    ++result.components;

    glm::dvec3 centroid(0.0);
    for (std::uint32_t i : component) centroid += glm::dvec3(cloud.positions[i]);
    centroid /= double(component.size());
    std::uint32_t seed = component[0];
    double farthest = -1.0;
    for (std::uint32_t i : component) {
      const glm::dvec3 d = glm::dvec3(cloud.positions[i]) - centroid;
      if (glm::dot(d, d) > farthest) farthest = glm::dot(d, d), seed = i;
    }
    // The point farthest from the centroid lies on the component's hull, where outward is away
    // from the centroid.
    if (glm::dot(normals[seed], glm::dvec3(cloud.positions[seed]) - centroid) < 0.0) normals[seed] = -normals[seed];

    // Prim's minimum spanning tree on the cost 1 - |n_i . n_j| (Hoppe 1992 section 3.3): the
    // orientation travels first between nearly parallel planes and crosses sharp bends last, so
    // one wrong flip cannot spread across a smooth region.
    oriented[seed] = 1;
    pushEdges(seed);
    while (!front.empty()) {
      const auto [cost, j, from] = front.top();
      front.pop();
      if (oriented[j]) continue;
      if (glm::dot(normals[from], normals[j]) < 0.0) normals[j] = -normals[j];
      oriented[j] = 1;
      pushEdges(j);
    }

    // The seed decides from one normal, which can be edge-on to the centroid (the tip of a thin
    // ear); the whole component votes instead: for outward normals of a closed surface the sum of
    // n . (p - c) approximates the integral 3 V > 0 (divergence theorem), and stays positive on
    // surfaces with holes. Where the two disagree the vote wins.
    double vote = 0.0;
    for (std::uint32_t i : component) vote += glm::dot(normals[i], glm::dvec3(cloud.positions[i]) - centroid);
    if (vote < 0.0)
      for (std::uint32_t i : component) normals[i] = -normals[i];
    result.oriented += component.size();
  }

  const glm::dvec3 centre = cloud.bounds().centre();
  for (std::size_t i = 0; i < n; ++i) {
    if (oriented[i]) continue;
    ++result.unoriented;
    const glm::dvec3 p(cloud.positions[i]);
    if (!planar[i]) {
      ++result.degenerate;
      normals[i] = awayFrom(p, centre);
    } else if (glm::dot(normals[i], p - centre) < 0.0) {
      normals[i] = -normals[i];
    }
  }
  cloud.normals.resize(n);
  for (std::size_t i = 0; i < n; ++i) cloud.normals[i] = glm::vec3(normals[i]);
  return result;
}

}  // namespace isopoint
