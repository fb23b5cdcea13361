#include "gpu/point_pss_method.h"

namespace isopoint::gpu {

PointPssMethod::PointPssMethod(const PointPssModel& model, Counters counters, bool shadows, bool reflect,
                               const ShadingOptions& shading)
    : program_({{GL_VERTEX_SHADER, {"fullscreen.vert"}},
                {GL_FRAGMENT_SHADER,
                 {"camera.glsl", "kernel/dialect.glsl", "kernel/constants.glsl", "kernel/solvers.glsl", "kernel/fits.glsl",
                  "point_grid.glsl", "kernel/point_pss.glsl", "point_pss.frag"}}},
               {}, {"uPgOrigin", "uPgCell", "uPgDims", "uPointH", "uPointBall", "uPointIterations", "uShadowLight", "uReflect"}),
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
  program_.set("uReflect", reflect_ ? 1 : 0);
  // Float positions on the GPU: the grid's origin and cell as the CPU has them.
  program_.set("uPgOrigin", glm::vec3(model.grid.origin));
  program_.set("uPgCell", float(model.grid.cell));
  program_.set("uPgDims", model.grid.dims);
  program_.set("uPointH", float(model.params.h));
  program_.set("uPointBall", float(model.params.ballRadius));
  program_.set("uPointIterations", model.params.iterations);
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

void PointPssMethod::draw(const FrameTargets& targets) {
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
  glDrawArrays(GL_TRIANGLES, 0, 3);
  checkGlError("point PSS pass");
}

}  // namespace isopoint::gpu
