#include "app/view_refiner.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace isopoint {

namespace {
double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

ProgressiveRefiner::ProgressiveRefiner(const RefinementSettings& settings)
    : settings_(settings), scale_(settings.interactiveScale) {}

void ProgressiveRefiner::resize(int width, int height) {
  width = std::max(width, 1);
  height = std::max(height, 1);
  if (refinedRenderer_ && width == width_ && height == height_) return;
  width_ = width;
  height_ = height;
  refinedRenderer_ = std::make_unique<gpu::Renderer>(width, height);
  makeInteractiveRenderer();
  restart();
}

void ProgressiveRefiner::makeInteractiveRenderer() {
  const int w = std::max(1, int(std::lround(width_ * scale_)));
  const int h = std::max(1, int(std::lround(height_ * scale_)));
  interactiveRenderer_ = std::make_unique<gpu::Renderer>(w, h);
  applyShading();
}

void ProgressiveRefiner::setScene(std::shared_ptr<const PreparedScene> scene, std::unique_ptr<gpu::SceneMethod> refined,
                                  std::unique_ptr<gpu::SceneMethod> interactive, const CameraSpec& view) {
  // The old methods go before the scene they may refer into.
  refinedMethod_ = std::move(refined);
  interactiveMethod_ = std::move(interactive);
  compare_.reset();  // it may refer into the old scene too; setCompare gives the new one its own
  scene_ = std::move(scene);
  // Drivers compile a program at its first draw (llvmpipe: seconds for the PSS shader).
  const auto t0 = Clock::now();
  for (auto [renderer, method] : {std::pair{interactiveRenderer_.get(), interactiveMethod_.get()},
                                  std::pair{refinedRenderer_.get(), refinedMethod_.get()}}) {
    if (!method || !renderer) continue;
    (void)renderer->beginTiles(*method, cameraFor(view, renderer->targets()));
    (void)renderer->drawTile(*method, 0, 0, 1, 1);
  }
  stats_.compileMs = msSince(t0);
  restart();
}

void ProgressiveRefiner::setLayers(std::vector<SurfaceLayerScene> layers, double firstOpacity) {
  layers_ = std::move(layers);
  firstOpacity_ = firstOpacity;
  restart();
}

// Each further surface drawn whole with its own renderer and shading, then all blended front to
// back (core/compositing.h) into the refined frame's colour: `render --surface`'s image.
void ProgressiveRefiner::compositeLayers(const Camera& camera) {
  if (layers_.empty() && !firstColour_) return;
  const gpu::FrameTargets& t = refinedRenderer_->targets();
  std::vector<HitImage> hits{t.readHits()};
  std::vector<std::vector<std::uint8_t>> colours{firstColour_ ? firstColour_(hits[0], camera) : t.readColour()};
  if (layers_.empty()) {
    t.writeColour(std::move(colours[0]));
    return;
  }
  for (SurfaceLayerScene& layer : layers_) {
    gpu::Renderer r(t.width(), t.height());
    r.setShading(layer.shading);
    gpu::FrameResult f = r.render(*layer.method, camera);
    if (layer.colour) f.rgba = layer.colour(f.hits, camera);
    hits.push_back(std::move(f.hits));
    colours.push_back(std::move(f.rgba));
  }
  std::vector<SurfaceImage> images;
  for (std::size_t i = 0; i < hits.size(); ++i) images.push_back({&hits[i], &colours[i], i == 0 ? firstOpacity_ : layers_[i - 1].opacity});
  t.writeColour(compositeSurfaces(images, camera, kBackground).rgba);
}

// The compare method's frame, whole, then its right half (from the middle column on) over the
// refined frame's, with a one-pixel divider at the middle.
void ProgressiveRefiner::spliceCompare(const Camera& camera) {
  if (!compare_) return;
  const gpu::FrameTargets& t = refinedRenderer_->targets();
  gpu::Renderer r(t.width(), t.height());
  r.setShading(compareShading_);
  gpu::FrameResult f = r.render(*compare_, camera);
  if (compareColour_) f.rgba = compareColour_(f.hits, camera);
  std::vector<std::uint8_t> out = t.readColour();
  const int w = t.width(), middle = w / 2;
  for (int y = 0; y < t.height(); ++y)
    for (int x = middle; x < w; ++x)
      for (int c = 0; c < 4; ++c) {
        const std::size_t i = (std::size_t(y) * w + x) * 4 + c;
        out[i] = x == middle ? (c == 3 ? 255 : 200) : f.rgba[i];
      }
  t.writeColour(std::move(out));
}

void ProgressiveRefiner::setShading(const ShadingOptions& options) {
  shading_ = options;
  applyShading();
}

void ProgressiveRefiner::applyShading() {
  if (!shading_) return;
  if (refinedRenderer_) refinedRenderer_->setShading(*shading_);
  if (interactiveRenderer_) interactiveRenderer_->setShading(*shading_);
}

void ProgressiveRefiner::reshade(const CameraSpec& view) {
  if (!scene_) return;
  if (!layers_.empty() || firstColour_ || compare_) {  // the composite needs every layer shaded again: refine anew
    restart();
    return;
  }
  if (haveRefined_) refinedRenderer_->reshade(cameraFor(view, refinedRenderer_->targets()));
  if (interactiveDrawn_) interactiveRenderer_->reshade(cameraFor(view, interactiveRenderer_->targets()));
}

void ProgressiveRefiner::restart() {
  phase_ = Phase::Interactive;
  lastChange_ = Clock::now();
  interactiveDrawn_ = false;
  haveRefined_ = false;
}

void ProgressiveRefiner::step(const CameraSpec& view, bool pointerHeld) {
  if (!hasScene() || !refinedRenderer_) return;
  if (phase_ == Phase::Interactive) {
    if (!interactiveDrawn_) drawInteractiveFrame(view);
    if (!pointerHeld && msSince(lastChange_) >= settings_.settleMs) beginRefinement(view);
  } else if (phase_ == Phase::Refining) {
    refineTiles(view);
  }
}

void ProgressiveRefiner::drawInteractiveFrame(const CameraSpec& view) {
  gpu::Renderer& r = *interactiveRenderer_;
  gpu::SceneMethod& method = interactiveMethod();
  const Camera camera = cameraFor(view, r.targets());
  const auto t0 = Clock::now();
  const double prepareMs = r.beginTiles(method, camera);
  stats_.interactiveExtractMs = prepareMs + r.drawTile(method, 0, 0, r.targets().width(), r.targets().height());
  stats_.interactiveShadeMs = r.finishTiles(method, camera);
  stats_.interactiveMs = msSince(t0);
  stats_.interactiveWidth = r.targets().width();
  stats_.interactiveHeight = r.targets().height();
  stats_.interactiveTimes.push_back(stats_.interactiveMs);
  interactiveDrawn_ = true;
  adaptInteractiveScale();  // for the next interactive frame; this one stays on screen
}

// The area, and so the time, goes with the square of the scale; a dead band around the target
// keeps the resolution from flickering between frames of similar cost.
void ProgressiveRefiner::adaptInteractiveScale() {
  const double target = settings_.interactiveTargetMs, ms = std::max(stats_.interactiveMs, 1.0);
  if (ms < 1.5 * target && (ms > 0.5 * target || scale_ >= settings_.interactiveScale)) return;
  const double next = std::clamp(scale_ * std::sqrt(target / ms), 0.05, settings_.interactiveScale);
  if (std::abs(next - scale_) < 0.1 * scale_) return;
  scale_ = next;
  makeInteractiveRenderer();
}

void ProgressiveRefiner::beginRefinement(const CameraSpec& view) {
  phase_ = Phase::Refining;
  refineStart_ = Clock::now();
  tiles_.clear();
  const int ts = std::max(16, settings_.tileSize);
  for (int y = 0; y < height_; y += ts)
    for (int x = 0; x < width_; x += ts) tiles_.push_back({x, y, std::min(x + ts, width_), std::min(y + ts, height_)});
  nextTile_ = 0;
  stats_.refinedExtractMs = refinedRenderer_->beginTiles(*refinedMethod_, cameraFor(view, refinedRenderer_->targets()));
}

void ProgressiveRefiner::refineTiles(const CameraSpec& view) {
  const auto t0 = Clock::now();
  gpu::Renderer& r = *refinedRenderer_;
  do {
    const Tile& t = tiles_[nextTile_++];
    stats_.refinedExtractMs += r.drawTile(*refinedMethod_, t.x0, t.y0, t.x1, t.y1);
  } while (nextTile_ < tiles_.size() && msSince(t0) < kStepBudgetMs);
  if (nextTile_ < tiles_.size()) return;
  const Camera camera = cameraFor(view, r.targets());
  stats_.refinedShadeMs = r.finishTiles(*refinedMethod_, camera);
  compositeLayers(camera);
  spliceCompare(camera);
  stats_.refinedMs = msSince(refineStart_);
  stats_.refinedTimes.push_back(stats_.refinedExtractMs + stats_.refinedShadeMs);
  if (counting_) counters_ = r.countFragments(*refinedMethod_, camera);
  phase_ = Phase::Refined;
  haveRefined_ = true;
}

const char* ProgressiveRefiner::phaseName() const {
  return phase_ == Phase::Interactive ? "interactive" : phase_ == Phase::Refining ? "refining" : "refined";
}

const gpu::FrameTargets* ProgressiveRefiner::shownTargets() const {
  if (haveRefined_) return &refinedRenderer_->targets();
  if (interactiveDrawn_) return &interactiveRenderer_->targets();
  return nullptr;
}

Camera ProgressiveRefiner::refinedCamera(const CameraSpec& view) const { return cameraFor(view, refinedRenderer_->targets()); }

glm::ivec2 ProgressiveRefiner::interactiveSize() const {
  if (!interactiveRenderer_) return {0, 0};
  return {interactiveRenderer_->targets().width(), interactiveRenderer_->targets().height()};
}

double ProgressiveRefiner::progress() const {
  return double(nextTile_) / double(std::max<std::size_t>(tiles_.size(), 1));
}

Camera ProgressiveRefiner::cameraFor(const CameraSpec& view, const gpu::FrameTargets& targets) const {
  return scene_->camera(view, targets.width(), targets.height());
}

gpu::SceneMethod& ProgressiveRefiner::interactiveMethod() const {
  return interactiveMethod_ ? *interactiveMethod_ : *refinedMethod_;
}

}  // namespace isopoint
