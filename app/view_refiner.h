// Progressive refinement for the viewer: while the view changes, each frame is the scene's
// interactive method at a reduced resolution that adapts to a frame-time target; once input has
// settled, the full method refines at the framebuffer's resolution in tiles, a few per step of the
// event loop, so that events keep flowing during a refinement that takes seconds.
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "app/render_command.h"
#include "gpu/renderer.h"

namespace isopoint {

/// How refinement paces itself (from `isopoint view`'s options).
struct RefinementSettings {
  double interactiveScale = 0.25;    ///< largest interactive resolution per axis (--interactive-scale)
  double interactiveTargetMs = 100;  ///< the interactive scale adapts towards this frame time (--interactive-ms)
  int tileSize = 128;                ///< refinement tile edge in pixels (--tile)
  double settleMs = 150;             ///< input must have stopped this long before refinement starts
};

/// The frame times the HUD and `--report` show.
struct RefinementStats {
  int interactiveWidth = 0, interactiveHeight = 0;  ///< of the last interactive frame drawn
  double interactiveMs = 0, interactiveExtractMs = 0, interactiveShadeMs = 0;  ///< the last interactive frame
  double refinedMs = 0;                             ///< wall time of the last refinement, event loop included
  double refinedExtractMs = 0, refinedShadeMs = 0;  ///< the current (or last) refinement's stages
  double compileMs = 0;                             ///< the warm-up draws of the current methods
  std::vector<double> interactiveTimes, refinedTimes;  ///< every frame of the session, for medians
};

/// A further surface of the scene (a --surface after the first): drawn whole at the refined
/// resolution once the first surface's refinement ends, and composited with it by depth.
/// Shades a refined frame's hits again on the CPU (colour by value or label); empty: the GPU's shading stands.
using ColourPass = std::function<std::vector<std::uint8_t>(const HitImage&, const Camera&)>;

struct SurfaceLayerScene {
  std::shared_ptr<const PreparedScene> scene;
  std::unique_ptr<gpu::SceneMethod> method;
  ShadingOptions shading;
  double opacity = 1.0;
  ColourPass colour;
};

class ProgressiveRefiner {
 public:
  enum class Phase { Interactive, Refining, Refined };
  /// Extraction time one step of the event loop may spend on tiles (at least one tile is drawn).
  static constexpr double kStepBudgetMs = 30.0;

  explicit ProgressiveRefiner(const RefinementSettings& settings);

  /// Re-allocates the targets for a framebuffer size (nothing when it is unchanged) and restarts.
  void resize(int width, int height);
  /// The scene to draw and its methods, which may hold references into it (kept alive here as
  /// long as they are); interactive null: the refined method also draws while the view moves.
  /// Warms both methods up with a one-pixel draw, so that the frame times shown are frames, not
  /// the driver's shader compiles, then restarts.
  void setScene(std::shared_ptr<const PreparedScene> scene, std::unique_ptr<gpu::SceneMethod> refined,
                std::unique_ptr<gpu::SceneMethod> interactive, const CameraSpec& view);
  /// Surfaces drawn over (or under) the scene's in the refined frame; `firstOpacity` is the
  /// scene's own surface's. Empty: the scene's surface alone.
  void setLayers(std::vector<SurfaceLayerScene> layers, double firstOpacity);
  /// A second method drawn on the right half of refined frames (`view --compare`), with the
  /// same camera: the left half is the scene's method. Null: the whole frame is the scene's.
  void setCompare(std::unique_ptr<gpu::SceneMethod> method, ShadingOptions shading, ColourPass colour) {
    compare_ = std::move(method);
    compareShading_ = shading;
    compareColour_ = std::move(colour);
    restart();
  }
  /// The scene's own surface's colour pass (applied to refined frames only: while the view moves
  /// the interactive frame keeps the GPU's shading).
  void setColourPass(ColourPass pass) {
    firstColour_ = std::move(pass);
    restart();
  }
  /// The light and colour map of both renderers (applied to the frames from the next shading on).
  void setShading(const ShadingOptions& options);
  /// Shades the frames already drawn again (a light or colour-map change: no extraction).
  void reshade(const CameraSpec& view);
  /// Whether a refined frame ends with the counting pass.
  void setCounting(bool count) { counting_ = count; }
  /// Something changed: an interactive frame next, refinement once input has settled.
  void restart();
  /// One step, bounded in time: the interactive frame if not drawn yet, or refinement tiles.
  /// While `pointerHeld` (a drag in progress) refinement does not start.
  void step(const CameraSpec& view, bool pointerHeld);

  [[nodiscard]] Phase phase() const { return phase_; }
  /// "interactive" | "refining" | "refined"
  [[nodiscard]] const char* phaseName() const;
  /// The targets to show: the refined frame when there is one, else the interactive frame, else null.
  [[nodiscard]] const gpu::FrameTargets* shownTargets() const;
  /// True when shownTargets() is a reduced-resolution frame (shown stretched and filtered).
  [[nodiscard]] bool showingInteractive() const { return !haveRefined_ && interactiveDrawn_; }
  /// The refined frame's targets, or null before refinement has finished.
  [[nodiscard]] const gpu::FrameTargets* refinedTargets() const { return haveRefined_ ? &refinedRenderer_->targets() : nullptr; }
  /// The camera of a refined frame for the view.
  [[nodiscard]] Camera refinedCamera(const CameraSpec& view) const;
  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  /// The size the next interactive frame is drawn at.
  [[nodiscard]] glm::ivec2 interactiveSize() const;
  [[nodiscard]] std::size_t tileCount() const { return tiles_.size(); }
  /// Fraction of the current refinement's tiles drawn.
  [[nodiscard]] double progress() const;
  [[nodiscard]] const RefinementStats& stats() const { return stats_; }
  /// The counts of the last refined frame drawn with counting on (empty before).
  [[nodiscard]] const gpu::Counters& counters() const { return counters_; }

 private:
  struct Tile {
    int x0, y0, x1, y1;
  };
  using Clock = std::chrono::steady_clock;

  [[nodiscard]] bool hasScene() const { return scene_ && refinedMethod_; }
  void makeInteractiveRenderer();
  void adaptInteractiveScale();
  void applyShading();
  void drawInteractiveFrame(const CameraSpec& view);
  void beginRefinement(const CameraSpec& view);
  void refineTiles(const CameraSpec& view);
  void compositeLayers(const Camera& camera);
  [[nodiscard]] Camera cameraFor(const CameraSpec& view, const gpu::FrameTargets& targets) const;
  [[nodiscard]] gpu::SceneMethod& interactiveMethod() const;

  RefinementSettings settings_;
  // Declared before the methods, which may refer into it, so that it is destroyed after them.
  std::shared_ptr<const PreparedScene> scene_;
  std::unique_ptr<gpu::SceneMethod> refinedMethod_, interactiveMethod_;
  std::vector<SurfaceLayerScene> layers_;
  double firstOpacity_ = 1.0;
  ColourPass firstColour_;
  std::unique_ptr<gpu::SceneMethod> compare_;
  ShadingOptions compareShading_;
  ColourPass compareColour_;
  void spliceCompare(const Camera& camera);
  std::unique_ptr<gpu::Renderer> refinedRenderer_, interactiveRenderer_;
  std::optional<ShadingOptions> shading_;
  int width_ = 0, height_ = 0;
  double scale_;  ///< current interactive scale, adapted to the frame-time target
  Phase phase_ = Phase::Interactive;
  bool interactiveDrawn_ = false, haveRefined_ = false, counting_ = false;
  Clock::time_point lastChange_ = Clock::now(), refineStart_ = Clock::now();
  std::vector<Tile> tiles_;
  std::size_t nextTile_ = 0;
  RefinementStats stats_;
  gpu::Counters counters_;
};

}  // namespace isopoint
