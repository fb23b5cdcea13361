#include "gpu/frame_passes.h"

namespace isopoint::gpu {

NormalisePass::NormalisePass()
    : program_({{GL_VERTEX_SHADER, {"fullscreen.vert"}}, {GL_FRAGMENT_SHADER, {"camera.glsl", "normalise.frag"}}}, {}, {}),
      vao_(VertexArray::create()) {}

void NormalisePass::run(const FrameTargets& targets) {
  targets.bindExtraction();
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glBindTextureUnit(0, targets.accumulatedPosition().id());
  glBindTextureUnit(1, targets.accumulatedNormal().id());
  program_.use();
  glBindVertexArray(vao_.id());
  glDrawArrays(GL_TRIANGLES, 0, 3);
  checkGlError("normalisation pass");
}

DepthResolvePass::DepthResolvePass()
    : program_({{GL_VERTEX_SHADER, {"fullscreen.vert"}}, {GL_FRAGMENT_SHADER, {"camera.glsl", "depth_resolve.frag"}}}, {},
               {}),
      vao_(VertexArray::create()) {}

void DepthResolvePass::run(const FrameTargets& targets) {
  targets.bindDepthOnly();
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_ALWAYS);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glBindTextureUnit(0, targets.position().id());
  program_.use();
  glBindVertexArray(vao_.id());
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glDepthFunc(GL_LESS);
  targets.bindExtraction();
  checkGlError("depth resolve pass");
}

}  // namespace isopoint::gpu
