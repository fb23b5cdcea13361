#include "gpu/slim_method.h"

#include "core/slim_lod.h"
#include "gpu/ball_sprite.h"
#include "gpu/point_rule.h"

#include "core/camera.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

namespace isopoint::gpu {

namespace {

// One leaf as slim_surfel.glsl's SlimSurfel (std430: seven vec4).
struct SurfelRecord {
  glm::vec4 centreRadius, u, v, n, a0, a1, a2;
};

// Whether any surfel has a cubic term: the shaders are compiled without the cubic's code otherwise.
bool hasCubicTerms(const SlimModel& model) {
  for (const Surfel& s : model.surfels)
    for (std::size_t k = 6; k < s.coefficients.size(); ++k)
      if (s.coefficients[k] != 0.0) return true;
  return false;
}

Program stageProgram(int stage, bool points, bool cubic) {
  return Program({{GL_VERTEX_SHADER, {"camera.glsl", "slim_surfel.glsl", "slim.vert"}},
                  {GL_FRAGMENT_SHADER, {"camera.glsl", "slim_surfel.glsl", "slim.frag"}}},
                 {{"SLIM_STAGE", std::to_string(stage)},
                  {"SLIM_POINTS", points ? "1" : "0"},
                  {"SLIM_CUBIC", cubic ? "1" : "0"},
                  {"PYRAMID_BLOCK", std::to_string(DepthPyramid::kBlock)}},
                 {"uAlpha", "uPyramidLevels", "uPyramidBase", "uCull", "uInstanceOffset", "uLegacyPoints"});
}

}  // namespace

SlimMethod::SlimMethod(const SlimModel& model, Counters counters, double lodPixels)
    : stage1_(stageProgram(1, false, hasCubicTerms(model))),
      stage2_(stageProgram(2, false, hasCubicTerms(model))),
      stage1Points_(stageProgram(1, true, hasCubicTerms(model))),
      stage2Points_(stageProgram(2, true, hasCubicTerms(model))),
      vao_(VertexArray::create()),
      surfels_(Buffer::create()),
      order_(Buffer::create()),
      counters_(std::move(counters)),
      lodPixels_(lodPixels) {
  // Every surfel with a surface (all but the root), in the model's order: parents before their
  // contiguous children, so children stay contiguous here.
  std::vector<int> uploaded(model.surfels.size(), -1);
  std::vector<SurfelRecord> records;
  records.reserve(model.surfels.size());
  const std::vector<double> deviations = slimCoverDeviations(model);
  for (std::size_t k = 0; k < model.surfels.size(); ++k) {
    const Surfel& s = model.surfels[k];
    if (std::int32_t(k) == model.root) continue;
    SurfelRecord r;
    r.centreRadius = glm::vec4(glm::vec3(s.centre), float(s.radius));
    r.u = glm::vec4(glm::vec3(s.u), 0.0f);
    r.v = glm::vec4(glm::vec3(s.v), 0.0f);
    r.n = glm::vec4(glm::vec3(s.n), 0.0f);
    const auto& a = s.coefficients;
    r.a0 = glm::vec4(float(a[0]), float(a[1]), float(a[2]), float(a[3]));
    r.a1 = glm::vec4(float(a[4]), float(a[5]), float(a[6]), float(a[7]));
    // The last two slots: the range of w of the surface inside the alpha-ball, for the footprint.
    const double R = model.alpha * s.radius;
    const glm::dvec2 range = glm::clamp(slimPolyRangeOverDisc(a, R), -R, R);
    r.a2 = glm::vec4(float(a[8]), float(a[9]), float(range.x), float(std::max(range.x, range.y)));
    uploaded[k] = int(records.size());
    records.push_back(r);
    Node node;
    node.centre = s.centre;
    node.radius = node.subtreeRadius = s.radius;
    node.leaf = s.leaf;
    node.cover = s.cover;
    node.deviation = deviations[k];
    nodes_.push_back(node);
  }
  for (std::size_t k = 0; k < model.surfels.size(); ++k) {
    const Surfel& s = model.surfels[k];
    const int self = uploaded[k];
    if (s.childCount > 0 && s.firstChild >= 0 && std::size_t(s.firstChild + s.childCount) <= model.surfels.size()) {
      const int first = uploaded[std::size_t(s.firstChild)];
      if (self >= 0 && first >= 0) nodes_[std::size_t(self)].firstChild = first, nodes_[std::size_t(self)].childCount = s.childCount;
    }
    if (self < 0) continue;
    const bool top = s.parent < 0 || s.parent == model.root;
    if (top) tops_.push_back(self);
  }
  // Bounding balls of the subtrees, children before parents (they come later in the order).
  for (std::size_t i = nodes_.size(); i-- > 0;) {
    Node& n = nodes_[i];
    for (int c = n.firstChild; c >= 0 && c < n.firstChild + n.childCount; ++c)
      n.subtreeRadius = std::max(n.subtreeRadius, glm::length(nodes_[std::size_t(c)].centre - n.centre) + nodes_[std::size_t(c)].subtreeRadius);
  }
  if (records.size() > std::size_t(std::numeric_limits<GLsizei>::max()))
    throw std::invalid_argument("too many surfels for one draw (" + std::to_string(records.size()) + ")");
  glNamedBufferData(surfels_.id(), GLsizeiptr(std::max<std::size_t>(1, records.size()) * sizeof(SurfelRecord)),
                    records.empty() ? nullptr : records.data(), GL_STATIC_DRAW);
  for (Program* p : {&stage1_, &stage2_, &stage1Points_, &stage2Points_}) p->set("uAlpha", float(model.alpha));
  alpha_ = model.alpha;
  checkGlError("slim upload");
}

namespace {

// Whether a ball can show in the camera's image: against the four side planes of the view
// frustum (perspective) or the frame's slab (orthographic), and in front of the eye.
bool ballInView(const Camera& camera, const glm::dvec3& centre, double radius) {
  const glm::dvec3 d = centre - camera.eye();
  const double z = glm::dot(d, camera.forward()), x = glm::dot(d, camera.right()), y = glm::dot(d, camera.up());
  const double aspect = double(camera.width()) / double(camera.height());
  if (camera.ortho()) {
    const double h = camera.orthoHalfHeight();
    return std::abs(x) <= h * aspect + radius && std::abs(y) <= h + radius && z >= -radius;
  }
  if (glm::length(d) <= radius) return true;
  if (z < -radius) return false;
  const double tx = camera.tanHalfFov() * aspect, ty = camera.tanHalfFov();
  // The plane x = tx z has unit normal (1, 0, -tx) / sqrt(1 + tx^2): the ball is outside when its
  // centre lies further than r beyond it.
  return std::abs(x) - tx * z <= radius * std::sqrt(1.0 + tx * tx) && std::abs(y) - ty * z <= radius * std::sqrt(1.0 + ty * ty);
}

}  // namespace

void SlimMethod::prepareFrame(const Camera& camera) {
  std::vector<int> stack(tops_.rbegin(), tops_.rend()), chosen;
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    const Node& n = nodes_[std::size_t(i)];
    if (!ballInView(camera, n.centre, n.subtreeRadius)) continue;
    // core/slim_lod.h's cut (the CPU reference draws the same), culled to the frustum.
    if (n.leaf || (n.cover && slimCoverStands(camera, n.centre, n.deviation, lodPixels_))) {
      if (ballInView(camera, n.centre, n.radius)) chosen.push_back(i);
      continue;
    }
    for (int c = n.firstChild + n.childCount; c-- > n.firstChild;) stack.push_back(c);
  }
  std::vector<std::pair<float, int>> depth(chosen.size());
  for (std::size_t k = 0; k < chosen.size(); ++k) depth[k] = {float(camera.depth(nodes_[std::size_t(chosen[k])].centre)), chosen[k]};
  std::sort(depth.begin(), depth.end());
  // Each of stage 1's runs (draw()) holds its points first, then its quads.
  std::vector<std::int32_t> order(std::max<std::size_t>(1, depth.size()), 0);
  for (std::size_t k = 0; k < depth.size(); ++k) order[k] = depth[k].second;
  for (int run = 0; run < kStageOneRuns; ++run) {
    Run& r = runs_[std::size_t(run)];
    r.first = GLsizei(std::int64_t(depth.size()) * run / kStageOneRuns);
    r.last = GLsizei(std::int64_t(depth.size()) * (run + 1) / kStageOneRuns);
    auto quads = std::stable_partition(order.begin() + r.first, order.begin() + r.last, [&](std::int32_t i) {
      const Node& n = nodes_[std::size_t(i)];
      return ballDrawsAsPoint(camera, n.centre, alpha_ * n.radius);  // slim.vert's points need it
    });
    r.split = GLsizei(quads - order.begin());
  }
  glNamedBufferData(order_.id(), GLsizeiptr(order.size() * sizeof(std::int32_t)), order.data(), GL_DYNAMIC_DRAW);
  count_ = GLsizei(depth.size());
  std::uint64_t points = 0;
  for (const Run& r : runs_) points += std::uint64_t(r.split - r.first);
  setCounter("drawn", depth.size());
  setCounter("drawn_points", points);
}

void SlimMethod::setCounter(const std::string& name, std::uint64_t value) {
  for (auto& [n, v] : counters_)
    if (n == name) {
      v = value;
      return;
    }
  counters_.emplace_back(name, value);
}

void SlimMethod::drawRun(int stage, const Run& run, bool cull) {
  Program* programs[2] = {stage == 1 ? &stage1Points_ : &stage2Points_, stage == 1 ? &stage1_ : &stage2_};
  const GLsizei firsts[2] = {run.first, run.split}, counts[2] = {run.split - run.first, run.last - run.split};
  for (int k = 0; k < 2; ++k) {
    if (counts[k] == 0) continue;
    Program& p = *programs[k];
    p.use();
    p.set("uInstanceOffset", int(firsts[k]));
    p.set("uCull", cull ? 1 : 0);
    p.set("uPyramidLevels", pyramid_.levels());
    p.set("uPyramidBase", glm::ivec2(pyramid_.baseWidth(), pyramid_.baseHeight()));
    // Legacy points where the context has them (slim.vert sizes them in whole pixels): llvmpipe
    // rasterises them as rectangles (the tooth at 256^2: 15-20 % faster, the same image).
    const bool legacy = k == 0 && legacyPointsAvailable();
    p.set("uLegacyPoints", legacy ? 1 : 0);
    p.validate();
    if (k == 0) usePointRule(legacy ? PointRule::Legacy : PointRule::Sprite), glDrawArrays(GL_POINTS, 0, counts[k]);
    else glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, counts[k]);
  }
}

void SlimMethod::draw(const FrameTargets& targets) {
  if (count_ == 0) return;
  glDisable(GL_CULL_FACE);
  glDisable(GL_BLEND);
  glBindVertexArray(vao_.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 6, surfels_.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 7, order_.id());
  // Stage 1: the first intersection per pixel, by the depth test on the exact hit depth. The
  // surfels in kStageOneRuns runs, nearest first (each its points, then its quads); each run
  // after the first leaves out the quads wholly behind the hits under them (slim.vert), by the
  // pyramid of the runs before, where pixels without a hit are farther than anything. (The tooth
  // at 512^2: 2 runs drew 23 % fewer fragments than 1, 3 runs 7 % fewer again. With points and
  // the one-dispatch pyramid, 256^2: 2 runs 8 % and 1 run 24 % slower than 3, 6 no faster.)
  // llvmpipe runs no early depth test for a shader that writes gl_FragDepth, depth_greater or
  // not: stage 1's cost is its fragment invocations (a shader that discards at once costs the
  // same), so rejecting hidden fragments in the shader by the runs before gained nothing.
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glEnable(GL_PROGRAM_POINT_SIZE);
  for (int run = 0; run < kStageOneRuns; ++run) {
    if (runs_[std::size_t(run)].last == runs_[std::size_t(run)].first) continue;
    if (run > 0) {
      pyramid_.build(targets.position(), targets.width(), targets.height(), 3.0e38f);
      glBindTextureUnit(4, pyramid_.texture().id());
    }
    drawRun(1, runs_[std::size_t(run)], run > 0);
  }
  // Stage 2: every support ball holding the first hit adds its weighted intersection, but for the
  // quads wholly behind the farthest first hit under them, by the pyramid of stage 1's hits
  // where pixels without one are nearer than anything.
  pyramid_.build(targets.position(), targets.width(), targets.height(), -3.0e38f);
  targets.bindAccumulation();
  glBindTextureUnit(2, targets.position().id());
  glBindTextureUnit(4, pyramid_.texture().id());
  glDepthFunc(GL_LEQUAL);  // against the first hit's depth: a ball whose front is behind it cannot hold it
  glDepthMask(GL_FALSE);
  glEnable(GL_BLEND);
  glBlendFunc(GL_ONE, GL_ONE);
  for (const Run& run : runs_) drawRun(2, run, true);
  glDisable(GL_BLEND);
  glDisable(GL_PROGRAM_POINT_SIZE);
  glDepthMask(GL_TRUE);
  glDepthFunc(GL_LESS);
  targets.bindExtraction();
  checkGlError("slim stages");
}

}  // namespace isopoint::gpu
