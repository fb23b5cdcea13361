#include "gpu/point_pss_method.h"

#include <stdexcept>

namespace isopoint::gpu {

PointPssMethod::PointPssMethod(const PointPssModel& model, Counters counters, bool shadows, bool reflect,
                               const ShadingOptions& shading)
    : program_({{GL_VERTEX_SHADER, {"fullscreen.vert"}},
                {GL_FRAGMENT_SHADER,
                 {"camera.glsl", "kernel/dialect.glsl", "kernel/constants.glsl", "kernel/solvers.glsl", "kernel/fits.glsl",
                  "point_grid.glsl", "kernel/point_pss.glsl", "point_pss.frag"}}},
               {{"SHADOWS", shadows ? "1" : "0"}, {"REFLECT", reflect ? "1" : "0"}},
               {"uPgOrigin", "uPgCell", "uPgDims", "uPointH", "uPointBall", "uPointIterations", "uShadowLight"}),
      planes_({{GL_VERTEX_SHADER, {"camera.glsl", "point_plane.vert"}}, {GL_FRAGMENT_SHADER, {"point_plane.frag"}}}, {},
              {"uPointBall"}),
      vao_(VertexArray::create()),
      points_(Buffer::create()),
      cellStart_(Buffer::create()),
      ballStart_(Buffer::create()),
      balls_(Buffer::create()),
      fits_(Buffer::create()),
      reach_(Buffer::create()),
      counters_(std::move(counters)),
      shadows_(shadows),
      reflect_(reflect),
      shading_(shading) {
  program_.set("uShadowLight", glm::vec3(0.0f));
  // Float positions on the GPU: the grid's origin and cell as the CPU has them.
  program_.set("uPgOrigin", glm::vec3(model.grid.origin));
  program_.set("uPgCell", float(model.grid.cell));
  program_.set("uPgDims", model.grid.dims);
  program_.set("uPointH", float(model.params.h));
  program_.set("uPointBall", float(model.params.ballRadius));
  program_.set("uPointIterations", model.params.iterations);
  planes_.set("uPointBall", float(model.params.ballRadius));
  pointCount_ = GLsizei(model.grid.points.size());
  storeBuffer(points_, model.grid.points);
  storeBuffer(cellStart_, model.grid.cellStart);
  storeBuffer(ballStart_, model.grid.ballStart);
  storeBuffer(balls_, model.grid.balls);
  storeBuffer(fits_, model.fits);
  storeBuffer(reach_, model.grid.ballReach);
  checkGlError("point PSS set-up");
}

void PointPssMethod::prepareFrame(const Camera& camera) {
  program_.set("uShadowLight", shadows_ ? lightDirection(shading_, camera) : glm::vec3(0.0f));
}

void PointPssMethod::drawPlanes(const FrameTargets& targets) {
  if (targets.width() != planeWidth_ || targets.height() != planeHeight_) {
    planeSlots_ = renderTarget2D(GL_R32I, targets.width(), targets.height());
    planeDepth_ = renderTarget2D(GL_DEPTH_COMPONENT32F, targets.width(), targets.height());
    planeTarget_ = Framebuffer::create();
    glNamedFramebufferTexture(planeTarget_.id(), GL_COLOR_ATTACHMENT0, planeSlots_.id(), 0);
    glNamedFramebufferTexture(planeTarget_.id(), GL_DEPTH_ATTACHMENT, planeDepth_.id(), 0);
    if (glCheckNamedFramebufferStatus(planeTarget_.id(), GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error("point PSS plane targets are incomplete");
    planeWidth_ = targets.width();
    planeHeight_ = targets.height();
  }
  glBindFramebuffer(GL_FRAMEBUFFER, planeTarget_.id());
  const GLint none[4] = {-1, -1, -1, -1};
  glClearNamedFramebufferiv(planeTarget_.id(), GL_COLOR, 0, none);
  const float far = 1.0f;
  glClearNamedFramebufferfv(planeTarget_.id(), GL_DEPTH, 0, &far);
  glDisable(GL_CULL_FACE);  // the walk takes a plane whichever way it faces
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  planes_.use();
  planes_.validate();
  glBindVertexArray(vao_.id());
  glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, pointCount_);
  checkGlError("point PSS planes");
}

std::vector<std::int32_t> PointPssMethod::nearestBallSlots() const {
  std::vector<std::int32_t> slots(std::size_t(planeWidth_) * std::size_t(planeHeight_), -1);
  if (slots.empty()) return slots;
  glGetTextureImage(planeSlots_.id(), 0, GL_RED_INTEGER, GL_INT, GLsizei(slots.size() * sizeof(std::int32_t)), slots.data());
  checkGlError("point PSS plane read-back");
  return slots;
}

void PointPssMethod::draw(const FrameTargets& targets) {
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, points_.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 7, fits_.id());
  if (pointCount_ > 0) drawPlanes(targets);
  targets.bindExtraction();
  if (reflect_) targets.bindExtractionWithReflection();  // the renderer bound the two-target one
  program_.validate();
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, points_.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, cellStart_.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 5, ballStart_.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 6, balls_.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 7, fits_.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 8, reach_.id());
  program_.use();
  glBindVertexArray(vao_.id());
  glBindTextureUnit(0, planeSlots_.id());
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glBindTextureUnit(0, 0);
  checkGlError("point PSS pass");
}

}  // namespace isopoint::gpu
