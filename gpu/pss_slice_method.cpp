#include "gpu/pss_slice_method.h"

#include "gpu/pss_program.h"
#include "gpu/ray_march.h"

namespace isopoint::gpu {

namespace {

std::vector<std::pair<std::string, std::string>> shaderDefines(const PssParams& p, const PssConstants& c, const SurfaceSpec& s,
                                                               bool counting) {
  auto d = pssDefines(p, c, s);
  d.emplace_back("COUNT_FRAGMENTS", counting ? "1" : "0");
  return d;
}

std::vector<ShaderStage> stages() {
  std::vector<std::string> fragment = {"camera.glsl"};
  for (const std::string& f : pssKernelFiles()) fragment.push_back(f);
  fragment.push_back("pss_slice.frag");
  return {{GL_VERTEX_SHADER, {"camera.glsl", "slice.vert"}}, {GL_FRAGMENT_SHADER, fragment}};
}

// The counting pass's buffer, as pss_slice.frag declares it.
enum Counter {
  kFragments,
  kCandidates,
  kProjected,
  kProjections,
  kOutcomes,
  kEvents = kOutcomes + kernel::STATUS_COUNT,
  kCounterCount = kEvents + kernel::EVENT_COUNT
};

}  // namespace

PssSliceMethod::PssSliceMethod(const PssVolume& volume, const BrickOccupancy& occupancy,
                               const PssParams& params, TexturePrecision precision)
    : grid_(volume.grid),
      occupancy_(occupancy),
      params_(params),
      constants_(pssConstants(params, volume.grid)),
      surface_(volume.surface),
      volume_(volume.grid, volume.gradient, volume.maxGradient, precision, volume.uploadGivesBackValues),
      program_(stages(), shaderDefines(params, pssConstants(params, volume.grid), volume.surface, false), pssUniformNames()),
      vao_(VertexArray::create()),
      vertices_(Buffer::create()),
      counters_(Buffer::create()) {
  setStaticUniforms(program_);
  if (pssFallbackApplies(params, volume)) {
    bricks_ = brickTexture(occupancy);
    std::vector<std::string> uniforms = rayMarchUniformNames();
    uniforms.emplace_back("uFallbackSlack");
    fallback_ = std::make_unique<Program>(
        std::vector<ShaderStage>{{GL_VERTEX_SHADER, {"fullscreen.vert"}},
                                 {GL_FRAGMENT_SHADER, {"camera.glsl", "volume_texture.glsl", "raycast_march.glsl", "fallback.frag"}}},
        std::vector<std::pair<std::string, std::string>>{}, uniforms);
    setRayMarchUniforms(*fallback_, volume_, grid_, surface_.iso, occupancy, RaycastParams{});
    fallback_->set("uFallbackSlack", float(constants_.fallbackSlack));
  }
  glNamedBufferData(counters_.id(), kCounterCount * sizeof(GLuint), nullptr, GL_DYNAMIC_READ);
  glEnableVertexArrayAttrib(vao_.id(), 0);
  glVertexArrayAttribFormat(vao_.id(), 0, 3, GL_FLOAT, GL_FALSE, 0);
  glVertexArrayAttribBinding(vao_.id(), 0, 0);
  checkGlError("PSS slice method set-up");
}

const char* PssSliceMethod::name() const { return params_.method == PssMethod::Predictor ? "predictor" : "pss"; }

void PssSliceMethod::setStaticUniforms(Program& program) const {
  setPssUniforms(program, volume_, grid_, surface_, params_, constants_);
}

void PssSliceMethod::prepareFrame(const Camera& camera) {
  // The slices depend on the view only: tiles of one frame (and the counting pass) reuse them.
  const glm::dmat4 key = camera.projection() * camera.view();
  if (haveSlices_ && key == slicesFor_) return;
  slicesFor_ = key;
  haveSlices_ = true;
  SlicePlan plan = makeSlicePlan(camera, grid_, constants_.b);
  std::vector<glm::vec3> tris = sliceTriangles(plan, occupancy_);
  vertexCount_ = GLsizei(tris.size());
  glNamedBufferData(vertices_.id(), GLsizeiptr(tris.size() * sizeof(glm::vec3)), tris.data(), GL_STREAM_DRAW);
  glVertexArrayVertexBuffer(vao_.id(), 0, vertices_.id(), 0, sizeof(glm::vec3));
}

void PssSliceMethod::bindState(const Program& program) const {
  glBindTextureUnit(0, volume_.texture().id());
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);
  program.use();
  glBindVertexArray(vao_.id());
}

void PssSliceMethod::draw(const FrameTargets& targets) {
  program_.validate();
  bindState(program_);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glDrawArrays(GL_TRIANGLES, 0, vertexCount_);  // front to back, in the order of the slices
  checkGlError("PSS slice passes");
  if (fallback_) drawFallback(targets);
}

void PssSliceMethod::drawFallback(const FrameTargets& targets) {
  fallback_->validate();
  targets.bindAccumulation();
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glBindTextureUnit(0, volume_.texture().id());
  glBindTextureUnit(1, bricks_.id());
  glBindTextureUnit(2, targets.position().id());
  fallback_->use();
  glDrawArrays(GL_TRIANGLES, 0, 3);  // one triangle over the viewport (fullscreen.vert)
  glEnable(GL_DEPTH_TEST);
  targets.bindExtraction();
  checkGlError("PSS fallback pass");
}

Counters PssSliceMethod::countFragments(const FrameTargets&) {
  if (!countingProgram_) {
    countingProgram_ = std::make_unique<Program>(stages(), shaderDefines(params_, constants_, surface_, true), pssUniformNames());
    setStaticUniforms(*countingProgram_);
  }
  countingProgram_->validate();
  const GLuint zero[kCounterCount] = {};
  glNamedBufferSubData(counters_.id(), 0, sizeof zero, zero);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, counters_.id());
  bindState(*countingProgram_);
  glDepthFunc(GL_LEQUAL);  // the timed pass's hit fragment has exactly the final depth
  glDepthMask(GL_FALSE);
  glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
  glDrawArrays(GL_TRIANGLES, 0, vertexCount_);
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  glFinish();
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glDepthMask(GL_TRUE);
  checkGlError("PSS fragment counting pass");
  GLuint c[kCounterCount];
  glGetNamedBufferSubData(counters_.id(), 0, sizeof c, c);
  ExtractStats& stats = stats_;
  stats = ExtractStats{};
  stats.fragments = c[kFragments];
  stats.candidates = c[kCandidates];
  stats.projected = c[kProjected];
  stats.projections = c[kProjections];
  for (int i = 0; i < kernel::STATUS_COUNT; ++i) stats.outcomes[std::size_t(i)] = c[kOutcomes + i];
  for (int i = 0; i < kernel::EVENT_COUNT; ++i) stats.events[std::size_t(i)] = c[kEvents + i];
  stats.hits = stats.outcomes[kernel::STATUS_HIT];
  stats.guardRejected = stats.outcomes[kernel::STATUS_GUARD_REJECTED];
  return stats.named();
}

}  // namespace isopoint::gpu
