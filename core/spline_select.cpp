#include "core/spline_select.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <tbb/parallel_for.h>

namespace isopoint {

SampleRegions sampleRegions(const PatchSet& set, const std::vector<PatchSamples>& samples) {
  const Bounds model = set.bounds();
  const double modelDiagonal = glm::length(model.hi - model.lo);
  SampleRegions out;
  out.first.assign(set.patches.size() + 1, 0);
  if (samples.empty()) return out;  // nothing pre-sampled (the uniform baseline): no regions
  if (samples.size() != set.patches.size()) throw std::invalid_argument("one sample list per patch is needed");
  for (std::size_t i = 0; i < set.patches.size(); ++i) {
    const BezierPatch& patch = set.patches[i];
    Bounds control;
    for (const glm::dvec3& c : patch.control) control.add(c);
    // A patch a tenth of the model across or more gets its own scale in up to 4 x 4 parts.
    const int side = modelDiagonal > 0.0
                         ? std::clamp(int(std::lround(glm::length(control.hi - control.lo) / (0.1 * modelDiagonal))), 1, 4)
                         : 1;
    const PatchSamples& ps = samples[i];
    // The box from a 9 x 9 grid per region misses the surface between grid points by about the
    // covering radius of as many samples: that is its margin.
    const double margin = ps.samples.size() >= 4 ? ps.prefixRadius(std::min<std::size_t>(ps.samples.size(), 64u * side * side)) : 0.0;
    const std::size_t base = out.regions.size();
    for (int a = 0; a < side; ++a)
      for (int b = 0; b < side; ++b) {
        SampleRegions::Region r;
        r.patch = std::uint32_t(i);
        for (int x = 0; x <= 8; ++x)
          for (int y = 0; y <= 8; ++y) r.box.add(evaluatePatch(patch, (a + x / 8.0) / side, (b + y / 8.0) / side));
        r.box.lo -= glm::dvec3(margin);
        r.box.hi += glm::dvec3(margin);
        r.centre = r.box.centre();
        r.radius = 0.5 * glm::length(r.box.hi - r.box.lo);
        out.regions.push_back(std::move(r));
      }
    for (std::size_t k = 0; k < ps.samples.size(); ++k) {
      const int a = std::min(side - 1, ps.samples[k].u * side / (kSampleGridMax + 1));
      const int b = std::min(side - 1, ps.samples[k].v * side / (kSampleGridMax + 1));
      SampleRegions::Region& r = out.regions[base + std::size_t(a * side + b)];
      r.samples.push_back(std::uint32_t(k));
      // the value prefixFor compares, so that both give the same prefix
      r.before.push_back(k < 4 ? std::numeric_limits<double>::infinity() : ps.prefixRadius(k));
    }
    const double whole = ps.samples.size() >= 4 ? ps.prefixRadius(ps.samples.size()) : 0.0;
    for (std::size_t r = base; r < out.regions.size(); ++r) out.regions[r].finalRadius = whole;
    out.first[i + 1] = out.regions.size();
  }
  return out;
}

SamplePoints samplePoints(const PatchSet& set, const std::vector<PatchSamples>& samples, const SampleRegions& regions) {
  SamplePoints out;
  out.offsets.assign(regions.regions.size() + 1, 0);
  for (std::size_t r = 0; r < regions.regions.size(); ++r) out.offsets[r + 1] = out.offsets[r] + regions.regions[r].samples.size();
  out.positions.resize(out.offsets.back());
  out.normals.resize(out.offsets.back());
  const PatchSeams seams(set);
  tbb::parallel_for(std::size_t(0), regions.regions.size(), [&](std::size_t r) {
    const SampleRegions::Region& region = regions.regions[r];
    for (std::size_t k = 0; k < region.samples.size(); ++k) {
      const PackedSample& s = samples[region.patch].samples[region.samples[k]];
      const double u = s.u / double(kSampleGridMax), v = s.v / double(kSampleGridMax);
      out.positions[out.offsets[r] + k] = glm::vec3(evaluatePatch(set.patches[region.patch], u, v));
      out.normals[out.offsets[r] + k] = glm::vec3(seams.normal(region.patch, u, v));
    }
  });
  return out;
}

namespace {

// The smallest g over a box: the nearest depth (clamped to the near plane) over the farthest
// distance, both over its corners. A lower bound because depth and distance are bounded separately.
double boxScaleBound(const Camera& camera, const Bounds& box) {
  if (camera.ortho()) return pixelScale(camera, box.centre());
  double nearest = std::numeric_limits<double>::max(), farthest = 0.0;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 p((c & 1) ? box.hi.x : box.lo.x, (c & 2) ? box.hi.y : box.lo.y, (c & 4) ? box.hi.z : box.lo.z);
    nearest = std::min(nearest, camera.depth(p));
    farthest = std::max(farthest, glm::length(p - camera.eye()));
  }
  const double depth = std::max(nearest, camera.nearPlane());
  const double focal = 0.5 * camera.height() / camera.tanHalfFov();
  return depth * depth / (focal * std::max(farthest, depth));
}

// Whether any of the box can be in the view: not wholly beyond one frustum plane (clip-space test
// of the corners).
bool boxInView(const glm::dmat4& viewProj, const Bounds& box) {
  int outside[6] = {0, 0, 0, 0, 0, 0};
  for (int c = 0; c < 8; ++c) {
    const glm::dvec4 q = viewProj * glm::dvec4((c & 1) ? box.hi.x : box.lo.x, (c & 2) ? box.hi.y : box.lo.y,
                                               (c & 4) ? box.hi.z : box.lo.z, 1.0);
    outside[0] += q.x < -q.w, outside[1] += q.x > q.w;
    outside[2] += q.y < -q.w, outside[3] += q.y > q.w;
    outside[4] += q.z < -q.w, outside[5] += q.z > q.w;
  }
  for (int k : outside)
    if (k == 8) return false;
  return true;
}

// The view as planes, for many bounding spheres a frame: each test is six dot products.
struct ViewPlanes {
  explicit ViewPlanes(const Camera& camera) : camera(camera), eye(camera.eye()), forward(camera.forward()) {
    const double aspect = double(camera.width()) / camera.height();
    if (camera.ortho()) {
      halfW = camera.orthoHalfHeight() * aspect, halfH = camera.orthoHalfHeight();
    } else {
      // the side planes through the eye: inward normals of the four faces of the pyramid
      const double tx = camera.tanHalfFov() * aspect, ty = camera.tanHalfFov();
      sides[0] = glm::normalize(camera.forward() * tx + camera.right());
      sides[1] = glm::normalize(camera.forward() * tx - camera.right());
      sides[2] = glm::normalize(camera.forward() * ty + camera.up());
      sides[3] = glm::normalize(camera.forward() * ty - camera.up());
    }
    focal = camera.ortho() ? 0.0 : 0.5 * camera.height() / camera.tanHalfFov();
  }
  /// Whether any of the sphere can be in the view.
  [[nodiscard]] bool sees(const glm::dvec3& c, double r) const {
    const double depth = glm::dot(c - eye, forward);
    if (depth + r < camera.nearPlane() || depth - r > camera.farPlane()) return false;
    if (camera.ortho()) {
      const glm::dvec3 d = c - eye;
      return std::abs(glm::dot(d, camera.right())) - r <= halfW && std::abs(glm::dot(d, camera.up())) - r <= halfH;
    }
    for (const glm::dvec3& n : sides)
      if (glm::dot(c - eye, n) < -r) return false;
    return true;
  }
  /// The smallest g over the sphere: its nearest depth (clamped to the near plane) over its farthest distance.
  [[nodiscard]] double scaleBound(const glm::dvec3& c, double r) const {
    if (camera.ortho()) return 2.0 * camera.orthoHalfHeight() / camera.height();
    const double depth = std::max(glm::dot(c - eye, forward) - r, camera.nearPlane());
    const double distance = std::max(glm::length(c - eye) + r, depth);
    return depth * depth / (focal * distance);
  }
  const Camera& camera;
  glm::dvec3 eye, forward, sides[4];
  double halfW = 0, halfH = 0, focal = 0;
};

}  // namespace

UniformFrame uniformFrame(const PatchSet& set, const Camera& camera, std::uint64_t budget) {
  const glm::dmat4 viewProj = camera.projection() * camera.view();
  std::vector<char> visible(set.patches.size());
  std::vector<double> scale(set.patches.size());
  std::size_t inView = 0;
  for (std::size_t i = 0; i < set.patches.size(); ++i) {
    Bounds box;
    for (const glm::dvec3& c : set.patches[i].control) box.add(c);
    visible[i] = boxInView(viewProj, box);
    scale[i] = boxScaleBound(camera, box);
    inView += visible[i] != 0;
  }
  UniformFrame f;
  budget = std::min(budget, kMaxUniformPoints);
  f.gridSide = inView ? std::max(2, int(std::floor(std::sqrt(double(budget) / double(inView))))) : 0;
  if (inView && std::uint64_t(f.gridSide) * std::uint64_t(f.gridSide) * inView > budget) f.gridSide = 0;  // under 4 points a patch
  const int k = f.gridSide;
  SamplePoints& out = f.points;
  out.offsets.assign(set.patches.size() + 1, 0);
  for (std::size_t i = 0; i < set.patches.size(); ++i) out.offsets[i + 1] = out.offsets[i] + (visible[i] && k ? std::size_t(k) * k : 0);
  out.positions.resize(out.offsets.back());
  out.normals.resize(out.offsets.back());
  f.pointSizes.assign(set.patches.size(), 1);
  tbb::parallel_for(std::size_t(0), set.patches.size(), [&](std::size_t i) {
    if (out.offsets[i + 1] == out.offsets[i]) return;
    std::vector<glm::dvec3> grid(std::size_t(k) * k);
    for (int a = 0; a < k; ++a)
      for (int b = 0; b < k; ++b) {
        const double u = double(a) / (k - 1), v = double(b) / (k - 1);
        grid[std::size_t(a) * k + b] = evaluatePatch(set.patches[i], u, v);
        out.positions[out.offsets[i] + std::size_t(a) * k + b] = glm::vec3(grid[std::size_t(a) * k + b]);
        out.normals[out.offsets[i] + std::size_t(a) * k + b] = glm::vec3(patchNormal(set.patches[i], u, v));
      }
    // A square of side d covers the disc of radius d / 2: the longest cell diagonal closes every cell.
    double longest = 0.0;
    for (int a = 0; a + 1 < k; ++a)
      for (int b = 0; b + 1 < k; ++b) {
        const glm::dvec3& p00 = grid[std::size_t(a) * k + b];
        longest = std::max({longest, glm::length(grid[std::size_t(a + 1) * k + b + 1] - p00),
                            glm::length(grid[std::size_t(a + 1) * k + b] - grid[std::size_t(a) * k + b + 1])});
      }
    f.pointSizes[i] = std::clamp(int(std::ceil(longest / scale[i])), 1, BudgetSelector::kMaxPointSize);
  });
  return f;
}

BudgetSelector::BudgetSelector(const std::vector<PatchSamples>& samples, const SampleRegions& regions)
    : samples_(samples), regions_(regions) {
  const std::size_t patches = regions.first.empty() ? 0 : regions.first.size() - 1;
  scale_.assign(regions.regions.size(), 0.0);
  nearClipped_.assign(regions.regions.size(), 0);
  floor_.assign(patches, 1);
  frame_.counts.assign(regions.regions.size(), 0);
  frame_.pointSizes.assign(regions.regions.size(), 1);
  frame_.patchSizes.assign(patches, 1);
}

// Patch i has size 1 + level / N, plus one when it is among the first level % N in round-robin
// order: raising the level by one raises exactly one patch's size (section 4.2, Claim 3) - or
// none, while that patch's floor holds it higher.
int BudgetSelector::sizeAt(std::size_t patch, int level) const {
  const int n = int(frame_.patchSizes.size());
  return std::max(floor_[patch], 1 + level / n + (int(patch) < level % n ? 1 : 0));
}

// A point of size d covers a disc of d/2 pixels, so the prefix's covering radius may be g d / 2.
std::size_t BudgetSelector::regionPrefix(std::size_t r, int size) const {
  if (scale_[r] <= 0.0) return 0;
  return samples_[regions_.regions[r].patch].prefixFor(0.5 * scale_[r] * size);
}

// The region's samples in the prefix that radius g d / 2 needs: those whose prefix before them
// is still coarser than it.
std::uint32_t BudgetSelector::regionCount(std::size_t r, int size) const {
  if (scale_[r] <= 0.0) return 0;
  const std::vector<double>& before = regions_.regions[r].before;
  const double radius = 0.5 * scale_[r] * size;
  return std::uint32_t(std::partition_point(before.begin(), before.end(), [radius](double b) { return b > radius; }) - before.begin());
}

std::uint64_t BudgetSelector::patchCount(std::size_t patch, int size) const {
  std::uint64_t n = 0;
  for (std::size_t r = regions_.first[patch]; r < regions_.first[patch + 1]; ++r) n += regionCount(r, size);
  return n;
}

std::uint64_t BudgetSelector::totalAtLevel(int level) const {
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < frame_.patchSizes.size(); ++i) total += patchCount(i, sizeAt(i, level));
  return total;
}

const SplineFrame& BudgetSelector::select(const Camera& camera, std::uint64_t budget) {
  const std::size_t n = frame_.patchSizes.size();
  if (n == 0) return frame_;
  const ViewPlanes view(camera);
  for (std::size_t r = 0; r < regions_.regions.size(); ++r) {
    const SampleRegions::Region& region = regions_.regions[r];
    scale_[r] = view.sees(region.centre, region.radius) ? view.scaleBound(region.centre, region.radius) : 0.0;
    nearClipped_[r] = camera.depth(region.centre) - region.radius < camera.nearPlane();
  }
  // A patch whose whole list is too coarse for a region at small sizes (the view is closer than the
  // pre-sampling's d0 serves) draws at least the size that list covers there, up to the largest.
  for (std::size_t i = 0; i < n; ++i) {
    floor_[i] = 1;
    for (std::size_t r = regions_.first[i]; r < regions_.first[i + 1]; ++r)
      if (scale_[r] > 0.0 && !nearClipped_[r])
        floor_[i] = std::max(floor_[i], int(std::min(double(kMaxPointSize), std::ceil(2.0 * regions_.regions[r].finalRadius / scale_[r]))));
  }
  // Each region's prefix and count at its patch's size, kept current as the sizes move.
  std::vector<std::uint32_t>& counts = frame_.counts;
  auto patchTotal = [&](std::size_t patch, int size) {
    std::uint64_t t = 0;
    for (std::size_t r = regions_.first[patch]; r < regions_.first[patch + 1]; ++r) t += counts[r] = regionCount(r, size);
    return t;
  };
  const int maxLevel = int(n) * (kMaxPointSize - 1);
  int level = std::clamp(frame_.level, 0, maxLevel);
  std::vector<std::uint64_t>& totals = patchTotals_;
  totals.resize(n);
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < n; ++i) total += totals[i] = patchTotal(i, sizeAt(i, level));
  // Raise sizes one patch at a time while over the budget, then lower them while the budget still holds.
  while (total > budget && level < maxLevel) {
    const std::size_t k = std::size_t(level % int(n));
    const std::uint64_t next = patchTotal(k, sizeAt(k, level + 1));
    total = total - totals[k] + next;
    totals[k] = next;
    ++level;
  }
  while (level > 0) {
    const std::size_t k = std::size_t((level - 1) % int(n));
    const std::uint64_t previous = patchCount(k, sizeAt(k, level - 1));
    if (total - totals[k] + previous > budget) break;
    total = total - totals[k] + patchTotal(k, sizeAt(k, level - 1));
    totals[k] = previous;
    --level;
  }
  frame_.level = level;
  total = 0;
  for (std::uint32_t c : counts) total += c;
  frame_.budgetMet = total <= budget;
  // Even the largest size may need more (more patches in view than the budget has points for their
  // corners): then every range is cut in proportion, the remainders carried from range to range so
  // that the whole budget is drawn (holes are then possible).
  const double keep = frame_.budgetMet ? 1.0 : double(budget) / double(total);
  double carried = 0.0;
  std::uint64_t handedOut = 0;
  frame_.total = 0;
  frame_.minSize = kMaxPointSize, frame_.maxSize = 1;
  for (std::size_t i = 0; i < n; ++i) {
    const int size = frame_.patchSizes[i] = sizeAt(i, level);
    for (std::size_t r = regions_.first[i]; r < regions_.first[i + 1]; ++r) {
      if (keep < 1.0) {
        carried += counts[r] * keep;
        const auto upTo = std::min<std::uint64_t>(budget, std::uint64_t(std::floor(carried + 1e-9)));
        counts[r] = std::uint32_t(upTo - handedOut);
        handedOut = upTo;
      }
      frame_.pointSizes[r] = size;
      frame_.total += counts[r];
      if (counts[r] == 0) continue;
      frame_.minSize = std::min(frame_.minSize, size);
      frame_.maxSize = std::max(frame_.maxSize, size);
    }
  }
  frame_.minSize = std::min(frame_.minSize, frame_.maxSize);
  return frame_;
}

SplineBound BudgetSelector::bound() const {
  SplineBound b;
  double sum = 0.0;
  for (std::size_t r = 0; r < regions_.regions.size(); ++r) {
    if (frame_.counts[r] == 0 || nearClipped_[r]) continue;  // no scale bound in front of the near plane
    const double px = samples_[regions_.regions[r].patch].prefixRadius(regionPrefix(r, frame_.pointSizes[r])) / scale_[r];
    sum += px * frame_.counts[r];
    b.maxPx = std::max(b.maxPx, px);
  }
  b.meanPx = frame_.total ? sum / double(frame_.total) : 0.0;
  return b;
}

}  // namespace isopoint
