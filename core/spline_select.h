// Paper 000 section 4: the view-dependent choice of samples within a point budget. Per region of a
// patch the scale factor g (object length of one pixel, section 2.3), the prefix of the patch's
// pre-computed samples whose covering radius meets the patch's point size there, and one integer
// point size per patch, raised or lowered by one in round-robin order from the previous frame's
// until the budget holds (section 4.2's temporal-coherence algorithm), so that any two sizes
// differ by at most one.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/patch_sampling.h"
#include "core/patches.h"

namespace isopoint {

/// Where large patches get their own scale factors: a patch is cut into S x S regions of its domain
/// (S from its size against the model's), each region holding the patch's samples that fall in it,
/// in sample order. Section 4.1 does this with an octree of terminal cubes and sub-domains of the
/// patches that span cubes; fixed regions give the same effect (a scale per part of a patch, a
/// prefix per part) without an octree to keep from frame to frame.
struct SampleRegions {
  struct Region {
    std::uint32_t patch = 0;
    Bounds box;                          ///< the surface over the region's domain (+ a margin)
    glm::dvec3 centre{0.0};              ///< the sphere around the box that each frame's tests use
    double radius = 0;
    std::vector<std::uint32_t> samples;  ///< indices into the patch's samples, ascending
    /// Per sample in the region, the covering radius of the prefix just before it (infinite for the
    /// four corners, which every prefix holds): non-increasing, so the samples a radius rho needs
    /// are the leading ones whose entry exceeds rho - one search in a small array of the region's
    /// own, where searching the patch's list and then the region's touched twice the memory.
    std::vector<double> before;
    double finalRadius = 0;              ///< the patch's whole list's covering radius
  };
  std::vector<Region> regions;        ///< patch after patch
  std::vector<std::size_t> first;     ///< patch i's regions are [first[i], first[i + 1])
};
[[nodiscard]] SampleRegions sampleRegions(const PatchSet& set, const std::vector<PatchSamples>& samples);

/// The samples as drawn: positions F(u/255, v/255) and unit normals (blended across shared edges,
/// core/patches.h PatchSeams), region after region in sample order.
struct SamplePoints {
  std::vector<glm::vec3> positions, normals;
  std::vector<std::size_t> offsets;  ///< range r (a region, or a patch for the uniform baseline) is [offsets[r], offsets[r + 1])
};
[[nodiscard]] SamplePoints samplePoints(const PatchSet& set, const std::vector<PatchSamples>& samples,
                                        const SampleRegions& regions);

/// The baseline the paper's allocation is measured against: every patch in view gets the same k x k
/// grid of (u, v) samples, k as large as the budget allows, drawn at the size that closes the largest
/// cell of that grid in pixels (so it too has no holes); positions and normals are made per frame.
struct UniformFrame {
  SamplePoints points;          ///< one range per patch
  std::vector<int> pointSizes;  ///< per patch
  int gridSide = 0;             ///< k
};
/// The most points the uniform baseline makes a frame, whatever the budget (it builds them on the CPU).
constexpr std::uint64_t kMaxUniformPoints = std::uint64_t(1) << 22;
[[nodiscard]] UniformFrame uniformFrame(const PatchSet& set, const Camera& camera, std::uint64_t budget);

/// What one frame draws.
struct SplineFrame {
  std::vector<std::uint32_t> counts;  ///< per range (region): the samples drawn, a prefix of its list (0: outside the view)
  std::vector<int> pointSizes;        ///< per range: its patch's point size d in pixels
  std::vector<int> patchSizes;        ///< per patch: d
  std::uint64_t total = 0;            ///< points drawn, <= the budget
  int level = 0;                      ///< the round-robin state: sum over patches of (d - 1)
  int minSize = 1, maxSize = 1;       ///< over the ranges drawn
  bool budgetMet = true;              ///< false when even the largest point size needs more than the budget (the prefixes were cut)
};

/// The drawn prefixes' covering radius in pixels (D_n / g): the mean over the points and the max.
struct SplineBound {
  double meanPx = 0, maxPx = 0;
};

class BudgetSelector {
 public:
  /// The largest point size chosen (beyond it a frame cuts prefixes instead).
  static constexpr int kMaxPointSize = 64;
  BudgetSelector(const std::vector<PatchSamples>& samples, const SampleRegions& regions);
  /// The next frame's choice for `budget` points, starting from the previous frame's sizes.
  const SplineFrame& select(const Camera& camera, std::uint64_t budget);
  [[nodiscard]] const SplineFrame& frame() const { return frame_; }
  /// This frame's lower bound of the pixel scale over region r (0: outside the view).
  [[nodiscard]] double regionScale(std::size_t r) const { return scale_[r]; }
  /// The prefix of its patch's samples region r draws at point size d (its count is the samples of
  /// that prefix that lie in the region).
  [[nodiscard]] std::size_t regionPrefix(std::size_t r, int size) const;
  /// The last frame's covering radii in pixels (not part of select(): it searches the patches' lists).
  [[nodiscard]] SplineBound bound() const;
  /// The points this frame's scales need at a round-robin level (what select() walks over).
  [[nodiscard]] std::uint64_t totalAtLevel(int level) const;
  /// This frame's smallest size for patch i: where its whole sample list is too coarse for the
  /// view (the budget exceeds what was pre-sampled there), the size that list covers, up to
  /// kMaxPointSize; 1 elsewhere. Claim 3 (sizes within one) holds among the patches above their floor.
  [[nodiscard]] int patchFloor(std::size_t i) const { return floor_[i]; }

 private:
  [[nodiscard]] int sizeAt(std::size_t patch, int level) const;
  [[nodiscard]] std::uint32_t regionCount(std::size_t r, int size) const;

  [[nodiscard]] std::uint64_t patchCount(std::size_t patch, int size) const;
  const std::vector<PatchSamples>& samples_;
  const SampleRegions& regions_;
  std::vector<double> scale_;  ///< this frame's lower bound of g over each region; 0: culled
  std::vector<char> nearClipped_;  ///< this frame: the region's sphere reaches in front of the near plane (no scale bound)
  std::vector<int> floor_;         ///< this frame's smallest size per patch
  std::vector<std::uint64_t> patchTotals_;   ///< this frame's count per patch
  SplineFrame frame_;
};

}  // namespace isopoint
