#include "gpu/spline_method.h"

#include "gpu/point_rule.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace isopoint::gpu {

SplineMethod::SplineMethod(std::shared_ptr<const PatchSet> set, std::vector<PatchSamples> samples, std::uint64_t budget,
                           int sizeOffset, Sampling sampling, bool round)
    : set_(std::move(set)),
      samples_(std::move(samples)),
      regions_(sampleRegions(*set_, samples_)),
      selector_(samples_, regions_),
      sampling_(sampling),
      budget_(budget),
      sizeOffset_(sizeOffset),
      round_(round),
      program_({{GL_VERTEX_SHADER, {"camera.glsl", "spline_points.vert"}}, {GL_FRAGMENT_SHADER, {"camera.glsl", "spline_points.frag"}}},
               {{"ROUND_POINTS", round ? "1" : "0"}}, {"uPointSize"}),
      vao_(VertexArray::create()),
      vertices_(Buffer::create()) {
  if (sampling_ == Sampling::Budget) {
    if (samples_.size() != set_->patches.size()) throw std::invalid_argument("the spline method needs the samples of every patch");
    upload(samplePoints(*set_, samples_, regions_));
  }
  for (const PatchSamples& p : samples_) sampleCount_ += p.samples.size();
}

void SplineMethod::upload(const SamplePoints& points) {
  if (points.positions.size() > std::size_t(std::numeric_limits<GLint>::max()))
    throw std::invalid_argument("too many samples for one buffer (" + std::to_string(points.positions.size()) + ")");
  offsets_.assign(points.offsets.begin(), points.offsets.end() - 1);
  std::vector<glm::vec3> interleaved;
  interleaved.reserve(2 * points.positions.size());
  for (std::size_t i = 0; i < points.positions.size(); ++i) {
    interleaved.push_back(points.positions[i]);
    interleaved.push_back(points.normals[i]);
  }
  glNamedBufferData(vertices_.id(), GLsizeiptr(interleaved.size() * sizeof(glm::vec3)), interleaved.data(), GL_DYNAMIC_DRAW);
  glVertexArrayVertexBuffer(vao_.id(), 0, vertices_.id(), 0, 2 * sizeof(glm::vec3));
  for (GLuint a = 0; a < 2; ++a) {
    glEnableVertexArrayAttrib(vao_.id(), a);
    glVertexArrayAttribFormat(vao_.id(), a, 3, GL_FLOAT, GL_FALSE, a * sizeof(glm::vec3));
    glVertexArrayAttribBinding(vao_.id(), a, 0);
  }
  checkGlError("spline sample upload");
}

void SplineMethod::prepareFrame(const Camera& camera) {
  const auto t0 = std::chrono::steady_clock::now();
  if (sampling_ == Sampling::Budget) {
    frame_ = selector_.select(camera, budget_);
    selectMs_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return;
  }
  const UniformFrame u = uniformFrame(*set_, camera, budget_);
  selectMs_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  upload(u.points);
  frame_ = SplineFrame{};
  frame_.pointSizes = u.pointSizes;
  frame_.patchSizes = u.pointSizes;
  frame_.counts.resize(set_->patches.size());
  frame_.minSize = BudgetSelector::kMaxPointSize, frame_.maxSize = 1;
  for (std::size_t i = 0; i < set_->patches.size(); ++i) {
    frame_.counts[i] = std::uint32_t(u.points.offsets[i + 1] - u.points.offsets[i]);
    frame_.total += frame_.counts[i];
    if (frame_.counts[i] == 0) continue;
    frame_.minSize = std::min(frame_.minSize, u.pointSizes[i]);
    frame_.maxSize = std::max(frame_.maxSize, u.pointSizes[i]);
  }
  frame_.minSize = std::min(frame_.minSize, frame_.maxSize);
}

void SplineMethod::draw(const FrameTargets&) {
  program_.use();
  glBindVertexArray(vao_.id());
  glEnable(GL_PROGRAM_POINT_SIZE);
  // Square points of an integer size d cover the same d x d pixels by either rule, and the legacy
  // one is cheaper on llvmpipe (gpu/point_rule.h); round points need the sprite's gl_PointCoord.
  usePointRule(round_ ? PointRule::Sprite : PointRule::Legacy);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  // The paper's allocation uses at most two sizes (|d_i - d_j| <= 1): one multi-draw of the
  // prefixes per size in use.
  std::vector<GLint> first;
  std::vector<GLsizei> count;
  for (int size = frame_.minSize; size <= frame_.maxSize; ++size) {
    first.clear(), count.clear();
    for (std::size_t i = 0; i < frame_.counts.size(); ++i)
      if (frame_.counts[i] > 0 && frame_.pointSizes[i] == size) first.push_back(offsets_[i]), count.push_back(GLsizei(frame_.counts[i]));
    if (first.empty()) continue;
    program_.set("uPointSize", float(std::max(1, size + sizeOffset_)));
    program_.validate();
    glMultiDrawArrays(GL_POINTS, first.data(), count.data(), GLsizei(first.size()));
  }
  glDisable(GL_PROGRAM_POINT_SIZE);
  checkGlError("spline points");
}

Counters SplineMethod::countFragments(const FrameTargets&) {
  return {{"patches", std::uint64_t(frame_.patchSizes.size())},
          {"samples", sampleCount_},
          {"points_drawn", frame_.total},
          {"point_size_min", std::uint64_t(std::max(1, frame_.minSize + sizeOffset_))},
          {"point_size_max", std::uint64_t(std::max(1, frame_.maxSize + sizeOffset_))}};
}

}  // namespace isopoint::gpu
