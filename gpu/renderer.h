// One frame: the methods' draws into the shared targets, the renderer's own passes (normalising
// what blends, resolving depth between composed methods), then the shading pass. The renderer
// owns the frame's lifecycle, the camera block and the stage times.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/camera.h"
#include "core/ray_extract.h"
#include "gpu/camera_block.h"
#include "gpu/frame_passes.h"
#include "gpu/frame_targets.h"
#include "gpu/scene_method.h"
#include "gpu/shading.h"

namespace isopoint::gpu {

/// What a frame produced, with wall-clock stage times around glFinish (llvmpipe's timer queries
/// report a fraction of a fragment-bound draw's wall time, README "Architecture").
struct FrameResult {
  HitImage hits;
  std::vector<std::uint8_t> rgba;  ///< shaded, top row first
  double prepareMs = 0;  ///< the methods' prepareFrame (CPU work and uploads)
  double compileMs = 0;  ///< warm-up draw scissored to one pixel: the driver's shader JIT
  double extractMs = 0;  ///< the methods' draws, with normalisation and depth resolve
  double shadeMs = 0;
};

class Renderer {
 public:
  Renderer(int width, int height);
  /// Renders one frame of one method and reads back hits and colour. With a progress callback
  /// the draw runs in horizontal bands, each finished before the next (the same image).
  [[nodiscard]] FrameResult render(SceneMethod& method, const Camera& camera, const ProgressFn& progress = {});
  /// Renders the methods into one image, each depth-tested against those drawn before it.
  [[nodiscard]] FrameResult render(const std::vector<SceneMethod*>& layers, const Camera& camera,
                                   const ProgressFn& progress = {});
  /// After render() with the same method and camera: its counts, from a second pass.
  [[nodiscard]] Counters countFragments(SceneMethod& method, const Camera& camera);

  // A frame in pieces, so that an interactive caller can poll its events between them: begin,
  // draw any number of scissored tiles (each pixel's result is independent of the others: the
  // same image as one render()), then finish. No warm-up draw: the caller's first frame pays it.
  /// Prepares the method for the camera and clears the targets; returns milliseconds.
  double beginTiles(SceneMethod& method, const Camera& camera);
  /// Draws the pixels x0 <= x < x1, y0 <= y < y1 (GL's bottom-up rows); returns milliseconds.
  double drawTile(SceneMethod& method, int x0, int y0, int x1, int y1);
  /// Normalises (for blending methods) and shades; returns milliseconds.
  double finishTiles(SceneMethod& method, const Camera& camera);
  /// Shades the targets again (a light or colour-map change); returns milliseconds.
  double reshade(const Camera& camera);
  [[nodiscard]] const FrameTargets& targets() const { return targets_; }
  void setShading(const ShadingOptions& options) { shading_.setOptions(options); }

 private:
  void clear(const std::vector<SceneMethod*>& layers);
  void beginLayer(const SceneMethod& method, bool first);
  void drawScissored(SceneMethod& method, int x0, int y0, int x1, int y1);
  void drawInBands(SceneMethod& method, const ProgressFn& progress, double done, double share);
  void finishLayer(SceneMethod& method, bool another);

  FrameTargets targets_;
  ShadingPass shading_;
  bool reflecting_ = false;  ///< the frame's methods traced mirror rays (the shading pass reads them)
  CameraUniforms camera_;
  std::unique_ptr<NormalisePass> normalise_;
  std::unique_ptr<DepthResolvePass> resolve_;
};

}  // namespace isopoint::gpu
