#include "gpu/slim_method.h"

#include <algorithm>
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

Program stageProgram(int stage) {
  return Program({{GL_VERTEX_SHADER, {"camera.glsl", "slim_surfel.glsl", "slim.vert"}},
                  {GL_FRAGMENT_SHADER, {"camera.glsl", "slim_surfel.glsl", "slim.frag"}}},
                 {{"SLIM_STAGE", std::to_string(stage)}}, {"uAlpha"});
}

}  // namespace

SlimMethod::SlimMethod(const SlimModel& model, Counters counters)
    : stage1_(stageProgram(1)),
      stage2_(stageProgram(2)),
      vao_(VertexArray::create()),
      surfels_(Buffer::create()),
      order_(Buffer::create()),
      counters_(std::move(counters)) {
  std::vector<SurfelRecord> records;
  records.reserve(model.leafCount());
  for (const Surfel& s : model.surfels) {
    if (!s.leaf) continue;
    SurfelRecord r;
    r.centreRadius = glm::vec4(glm::vec3(s.centre), float(s.radius));
    r.u = glm::vec4(glm::vec3(s.u), 0.0f);
    r.v = glm::vec4(glm::vec3(s.v), 0.0f);
    r.n = glm::vec4(glm::vec3(s.n), 0.0f);
    const auto& a = s.coefficients;
    r.a0 = glm::vec4(float(a[0]), float(a[1]), float(a[2]), float(a[3]));
    r.a1 = glm::vec4(float(a[4]), float(a[5]), float(a[6]), float(a[7]));
    r.a2 = glm::vec4(float(a[8]), float(a[9]), 0.0f, 0.0f);
    records.push_back(r);
    centres_.emplace_back(s.centre);
  }
  if (records.size() > std::size_t(std::numeric_limits<GLsizei>::max()))
    throw std::invalid_argument("too many surfels for one draw (" + std::to_string(records.size()) + ")");
  count_ = GLsizei(records.size());
  glNamedBufferData(surfels_.id(), GLsizeiptr(std::max<std::size_t>(1, records.size()) * sizeof(SurfelRecord)),
                    records.empty() ? nullptr : records.data(), GL_STATIC_DRAW);
  stage1_.set("uAlpha", float(model.alpha));
  stage2_.set("uAlpha", float(model.alpha));
  checkGlError("slim upload");
}

void SlimMethod::prepareFrame(const Camera& camera) {
  std::vector<std::pair<float, int>> depth(centres_.size());
  for (std::size_t i = 0; i < centres_.size(); ++i) depth[i] = {float(camera.depth(glm::dvec3(centres_[i]))), int(i)};
  std::sort(depth.begin(), depth.end());
  std::vector<std::int32_t> order(std::max<std::size_t>(1, depth.size()), 0);
  for (std::size_t i = 0; i < depth.size(); ++i) order[i] = depth[i].second;
  glNamedBufferData(order_.id(), GLsizeiptr(order.size() * sizeof(std::int32_t)), order.data(), GL_DYNAMIC_DRAW);
}

void SlimMethod::draw(const FrameTargets& targets) {
  if (count_ == 0) return;
  glDisable(GL_CULL_FACE);
  glDisable(GL_BLEND);
  glBindVertexArray(vao_.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 6, surfels_.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 7, order_.id());
  // Stage 1: the first intersection per pixel, by the depth test on the exact hit depth.
  stage1_.use();
  stage1_.validate();
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, count_);
  // Stage 2: every support ball holding the first hit adds its weighted intersection.
  targets.bindAccumulation();
  glBindTextureUnit(2, targets.position().id());
  stage2_.use();
  stage2_.validate();
  glDepthFunc(GL_LEQUAL);  // against the first hit's depth: a ball whose front is behind it cannot hold it
  glDepthMask(GL_FALSE);
  glEnable(GL_BLEND);
  glBlendFunc(GL_ONE, GL_ONE);
  glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, count_);
  glDisable(GL_BLEND);
  glDepthMask(GL_TRUE);
  glDepthFunc(GL_LESS);
  targets.bindExtraction();
  checkGlError("slim stages");
}

}  // namespace isopoint::gpu
