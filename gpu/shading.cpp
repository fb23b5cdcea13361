#include "gpu/shading.h"

#include "core/shading.h"

#include <string>

namespace isopoint::gpu {

ShadingPass::ShadingPass() : vao_(VertexArray::create()) { (void)variant(0, false); }

Program& ShadingPass::variant(int colourMap, bool reflect) {
  const int key = 2 * colourMap + (reflect ? 1 : 0);
  auto it = variants_.find(key);
  if (it == variants_.end()) {
    Program p({{GL_VERTEX_SHADER, {"fullscreen.vert"}}, {GL_FRAGMENT_SHADER, {"camera.glsl", "shade.frag"}}},
              {{"SHADE_COLOUR_MAP", std::to_string(colourMap)}, {"SHADE_REFLECT", reflect ? "1" : "0"}},
              {"uBaseColour", "uBackground", "uLightDir", "uCurvatureScale", "uReflectivity"});
    p.set("uBackground", kBackground);
    it = variants_.emplace(key, std::move(p)).first;
  }
  return it->second;
}

void ShadingPass::run(const FrameTargets& targets, const Camera& camera, bool reflecting) {
  targets.beginShading();
  const int colourMap = options_.colourMap == ColourMap::Curvature ? 1 : options_.colourMap == ColourMap::Method ? 2 : 0;
  Program& program = variant(colourMap, reflecting && options_.reflectivity > 0.0);
  program.set("uBaseColour", options_.baseColour);
  program.set("uLightDir", lightDirection(options_, camera));
  program.set("uCurvatureScale", float(options_.curvatureScale));
  program.set("uReflectivity", float(options_.reflectivity));
  program.validate();
  glDisable(GL_DEPTH_TEST);
  glBindTextureUnit(0, targets.position().id());
  glBindTextureUnit(1, targets.normal().id());
  glBindTextureUnit(2, targets.reflectedPosition().id());
  glBindTextureUnit(3, targets.reflectedNormal().id());
  program.use();
  glBindVertexArray(vao_.id());
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glFinish();
  checkGlError("shading pass");
}

}  // namespace isopoint::gpu
