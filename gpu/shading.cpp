#include "gpu/shading.h"

#include "core/shading.h"

namespace isopoint::gpu {

ShadingPass::ShadingPass()
    : program_({{GL_VERTEX_SHADER, {"fullscreen.vert"}}, {GL_FRAGMENT_SHADER, {"camera.glsl", "shade.frag"}}}, {},
               {"uBaseColour", "uBackground", "uLightDir", "uColourMap", "uCurvatureScale", "uReflectivity"}),
      vao_(VertexArray::create()) {
  program_.set("uBackground", kBackground);
}

void ShadingPass::run(const FrameTargets& targets, const Camera& camera, bool reflecting) {
  targets.beginShading();
  program_.set("uBaseColour", options_.baseColour);
  program_.set("uLightDir", lightDirection(options_, camera));
  program_.set("uColourMap", options_.colourMap == ColourMap::Curvature ? 1 : options_.colourMap == ColourMap::Method ? 2 : 0);
  program_.set("uCurvatureScale", float(options_.curvatureScale));
  program_.set("uReflectivity", reflecting ? float(options_.reflectivity) : 0.0f);
  program_.validate();
  glDisable(GL_DEPTH_TEST);
  glBindTextureUnit(0, targets.position().id());
  glBindTextureUnit(1, targets.normal().id());
  glBindTextureUnit(2, targets.reflectedPosition().id());
  glBindTextureUnit(3, targets.reflectedNormal().id());
  program_.use();
  glBindVertexArray(vao_.id());
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glFinish();
  checkGlError("shading pass");
}

}  // namespace isopoint::gpu
