#include "gpu/renderer.h"

#include <chrono>

namespace isopoint::gpu {

namespace {
double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

Renderer::Renderer(Context&, int width, int height) : targets_(width, height) {}

FrameResult Renderer::render(ExtractionMethod& method, const Camera& camera, const ProgressFn& progress) {
  FrameResult out;
  // Drivers compile shader variants at the first draw (llvmpipe: seconds for the PSS shader). A
  // draw scissored to one pixel triggers that outside the timed pass.
  auto tw = std::chrono::steady_clock::now();
  targets_.beginExtraction();
  glEnable(GL_SCISSOR_TEST);
  glScissor(0, 0, 1, 1);
  method.extract(targets_, camera, {});
  glDisable(GL_SCISSOR_TEST);
  out.compileMs = msSince(tw);
  auto t0 = std::chrono::steady_clock::now();
  targets_.beginExtraction();
  method.extract(targets_, camera, progress);
  out.extractMs = msSince(t0);
  auto t1 = std::chrono::steady_clock::now();
  shading_.run(targets_, camera);
  out.shadeMs = msSince(t1);
  out.hits = targets_.readHits();
  out.rgba = targets_.readColour();
  return out;
}

ExtractStats Renderer::countFragments(ExtractionMethod& method, const Camera& camera) {
  targets_.bindExtraction();  // the shading pass bound its own framebuffer since
  return method.countFragments(targets_, camera);
}

void Renderer::beginTiles() { targets_.beginExtraction(); }

double Renderer::extractTile(ExtractionMethod& method, const Camera& camera, int x0, int y0, int x1, int y1) {
  auto t0 = std::chrono::steady_clock::now();
  targets_.bindExtraction();
  glEnable(GL_SCISSOR_TEST);
  glScissor(x0, y0, x1 - x0, y1 - y0);
  method.extract(targets_, camera, {});
  glDisable(GL_SCISSOR_TEST);
  return msSince(t0);
}

double Renderer::shadeTiles(const Camera& camera) {
  auto t0 = std::chrono::steady_clock::now();
  shading_.run(targets_, camera);
  return msSince(t0);
}

}  // namespace isopoint::gpu
