// SLIM on the GL backend (paper 002 section 3): the leaf surfels in an SSBO, drawn over their
// surfaces' footprints (point sprites where small and inside the window, else quads) in two stages - the alpha-shrunk regions with the depth test (the
// first intersection per pixel), then each ball's weighted intersection near that hit, additive
// into the accumulation targets (the blended position and gradient), normalised by the renderer
// (share/shaders/slim.*). Quads wholly behind the hits drawn so far are left out before they are
// rasterised, by a depth pyramid (gpu/depth_pyramid.h). The CPU reference is core/slim_render.h.
#pragma once

#include <array>

#include "core/slim.h"
#include "gpu/depth_pyramid.h"
#include "gpu/program.h"
#include "gpu/scene_method.h"

namespace isopoint::gpu {

class SlimMethod final : public SceneMethod {
 public:
  /// Uploads the model's surfels (the root, which has no surface, aside); `counters` are reported
  /// as the frame's counts (the build's) with the frame's "drawn".
  /// `lodPixels`: a cover surfel whose deviation from its leaves projects to at most this many
  /// pixels stands for its subtree (core/slim_lod.h); 0 draws every leaf.
  SlimMethod(const SlimModel& model, Counters counters, double lodPixels = 0.0);
  [[nodiscard]] const char* name() const override { return "slim"; }
  /// Chooses the frame's surfels and sorts them front to back (the depth test then rejects hidden
  /// quads early): down the tree from the root's children, a subtree whose bounding ball misses
  /// the view frustum is skipped, a cover that projects small enough is drawn in place of its
  /// subtree (core/slim_lod.h), and a leaf is drawn where its ball meets the frustum. Culling
  /// changes no pixel (a ball outside the frustum draws no fragment).
  void prepareFrame(const Camera& camera) override;
  /// Surfels drawn by the last prepareFrame (its counters: "drawn", and "drawn_points" of them as
  /// point sprites, the rest as quads).
  [[nodiscard]] std::size_t drawnCount() const { return std::size_t(count_); }
  void draw(const FrameTargets& targets) override;
  [[nodiscard]] bool blends() const override { return true; }
  [[nodiscard]] Counters countFragments(const FrameTargets&) override { return counters_; }

 private:
  /// Stage 1's runs (draw()).
  static constexpr int kStageOneRuns = 3;
  /// A run of the frame's order: [first, split) drawn as point sprites, [split, last) as quads.
  struct Run {
    GLsizei first = 0, split = 0, last = 0;
  };
  /// One stage's draws of a run (its points, then its quads), with or without the pyramid's
  /// culling (the pyramid texture bound at unit 4 when `cull`).
  void drawRun(int stage, const Run& run, bool cull);
  void setCounter(const std::string& name, std::uint64_t value);
  Program stage1_, stage2_, stage1Points_, stage2Points_;
  DepthPyramid pyramid_;
  VertexArray vao_;
  Buffer surfels_, order_;
  struct Node {
    glm::dvec3 centre;
    double radius = 0, subtreeRadius = 0;  ///< the surfel's ball; the ball about centre holding every ball below
    double deviation = 0;                  ///< a cover's from its leaves (core/slim_lod.h)
    bool leaf = true, cover = false;
    int firstChild = -1, childCount = 0;   ///< into nodes_ (children are contiguous)
  };
  std::vector<Node> nodes_;   ///< as uploaded: surfels_[i] is nodes_[i]
  std::vector<int> tops_;     ///< the cut's start: the root's children, or every surfel of a flat model
  GLsizei count_ = 0;
  std::array<Run, kStageOneRuns> runs_{};  ///< stage 1's runs, nearest first
  double alpha_ = 2.0 / 3.0;
  Counters counters_;
  double lodPixels_;
};

}  // namespace isopoint::gpu
