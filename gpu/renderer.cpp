#include "gpu/renderer.h"

#include <algorithm>
#include <chrono>

namespace isopoint::gpu {

namespace {
double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

Renderer::Renderer(int width, int height) : targets_(width, height) {}

FrameResult Renderer::render(SceneMethod& method, const Camera& camera, const ProgressFn& progress) {
  return render(std::vector<SceneMethod*>{&method}, camera, progress);
}

void Renderer::clear(const std::vector<SceneMethod*>& layers) {
  targets_.beginExtraction();
  // Mirror rays write their hits only where the primary ray hit; the rest must read as none.
  reflecting_ = std::any_of(layers.begin(), layers.end(), [](const SceneMethod* m) { return m->reflects(); });
  if (reflecting_ || std::any_of(layers.begin(), layers.end(), [](const SceneMethod* m) { return m->blends(); }))
    targets_.clearAccumulation();
}

void Renderer::beginLayer(const SceneMethod& method, bool first) {
  // A blending layer sums into the accumulation targets and its normalisation writes wherever
  // they hold anything, so an earlier layer's sums must not be there to be written again, mixed
  // with its own.
  if (!first && method.blends()) targets_.clearAccumulation();
}

void Renderer::drawScissored(SceneMethod& method, int x0, int y0, int x1, int y1) {
  camera_.bind();
  targets_.bindExtraction();
  glEnable(GL_SCISSOR_TEST);
  glScissor(x0, y0, x1 - x0, y1 - y0);
  method.draw(targets_);
  glDisable(GL_SCISSOR_TEST);
}

void Renderer::drawInBands(SceneMethod& method, const ProgressFn& progress, double done, double share) {
  const int bands = progress ? std::min(20, targets_.height()) : 1;
  for (int b = 0; b < bands; ++b) {
    const int y0 = targets_.height() * b / bands, y1 = targets_.height() * (b + 1) / bands;
    drawScissored(method, 0, y0, targets_.width(), y1);
    if (progress) {
      glFinish();
      progress(done + share * double(b + 1) / bands);
    }
  }
}

void Renderer::finishLayer(SceneMethod& method, bool another) {
  if (method.blends()) {
    if (!normalise_) normalise_ = std::make_unique<NormalisePass>();
    camera_.bind();
    normalise_->run(targets_);
  }
  if (another && !method.exactDepth()) {
    if (!resolve_) resolve_ = std::make_unique<DepthResolvePass>();
    camera_.bind();
    resolve_->run(targets_);
  }
}

FrameResult Renderer::render(const std::vector<SceneMethod*>& layers, const Camera& camera, const ProgressFn& progress) {
  FrameResult out;
  auto tp = std::chrono::steady_clock::now();
  camera_.update(camera);
  for (SceneMethod* m : layers) m->prepareFrame(camera);
  glFinish();
  out.prepareMs = msSince(tp);
  // Drivers compile shader variants at the first draw (llvmpipe: seconds for the PSS shader). A
  // draw scissored to one pixel triggers that outside the timed pass.
  auto tw = std::chrono::steady_clock::now();
  clear(layers);
  for (std::size_t i = 0; i < layers.size(); ++i) {
    beginLayer(*layers[i], i == 0);
    drawScissored(*layers[i], 0, 0, 1, 1);
    finishLayer(*layers[i], i + 1 < layers.size());
  }
  glFinish();
  out.compileMs = msSince(tw);
  auto t0 = std::chrono::steady_clock::now();
  clear(layers);
  for (std::size_t i = 0; i < layers.size(); ++i) {
    beginLayer(*layers[i], i == 0);
    drawInBands(*layers[i], progress, double(i) / layers.size(), 1.0 / layers.size());
    finishLayer(*layers[i], i + 1 < layers.size());
  }
  glFinish();
  out.extractMs = msSince(t0);
  checkGlError("frame extraction");
  out.shadeMs = reshade(camera);
  out.hits = targets_.readHits(reflecting_);
  out.rgba = targets_.readColour();
  return out;
}

Counters Renderer::countFragments(SceneMethod& method, const Camera& camera) {
  camera_.update(camera);
  targets_.bindExtraction();  // the shading pass bound its own framebuffer since
  return method.countFragments(targets_);
}

double Renderer::beginTiles(SceneMethod& method, const Camera& camera) {
  auto t0 = std::chrono::steady_clock::now();
  camera_.update(camera);
  method.prepareFrame(camera);
  clear({&method});
  return msSince(t0);
}

double Renderer::drawTile(SceneMethod& method, int x0, int y0, int x1, int y1) {
  auto t0 = std::chrono::steady_clock::now();
  drawScissored(method, x0, y0, x1, y1);
  glFinish();
  return msSince(t0);
}

double Renderer::finishTiles(SceneMethod& method, const Camera& camera) {
  auto t0 = std::chrono::steady_clock::now();
  finishLayer(method, false);
  double ms = msSince(t0);
  return ms + reshade(camera);
}

double Renderer::reshade(const Camera& camera) {
  auto t0 = std::chrono::steady_clock::now();
  camera_.update(camera);
  shading_.run(targets_, camera, reflecting_);
  return msSince(t0);
}

}  // namespace isopoint::gpu
