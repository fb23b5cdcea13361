// The one table of rendering methods: the CLI, the viewer's panel, view scripts, bench and the
// report all read it. Adding a method is one entry here and one gpu::SceneMethod class.
#pragma once

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/ray_extract.h"
#include "core/scene.h"
#include "core/slim.h"
#include "gpu/scene_method.h"

namespace isopoint {

struct RenderSettings;
struct RenderRun;
struct PreparedScene;

/// A request the user can fix by changing the command line: the CLI exits 2.
class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct MethodEntry {
  std::string name;
  std::string summary;            ///< one line for --help, the panel's tooltip and the README
  std::vector<SceneKind> kinds;   ///< the scene kinds it renders
  std::vector<std::string> counters;  ///< the names of the counts it reports (the report's "fragments")
  /// What the viewer draws while the camera moves (empty: the method itself).
  std::string interactive;
  bool pssParameters = false;     ///< the PSS parameters apply (h, k, window, corrector passes)
  bool isoOnly = false;           ///< renders iso-surfaces only, not gradient surfaces
  /// Uploads and builds the GPU method (the GL context is current).
  std::function<std::unique_ptr<gpu::SceneMethod>(const PreparedScene&, const RenderSettings&, RenderRun&)> makeGpu;
  /// The double-precision CPU twin (`--backend cpu`), filling the run's counters; empty when none.
  std::function<HitImage(const PreparedScene&, const RenderSettings&, const Camera&, RenderRun&, const ProgressFn&)> runCpu;

  [[nodiscard]] bool accepts(SceneKind kind) const;
  [[nodiscard]] bool hasCpuTwin() const { return bool(runCpu); }
};

/// The oriented points a SLIM is fitted to: a cloud's own, its normals estimated where it has none
/// (core/normal_estimation.h; the run's notes say how many could not be oriented), or a volume's
/// PSS samples, one per surface-crossing cell (core/slim_sampler.h).
[[nodiscard]] PointCloud slimInputPoints(const PreparedScene& p, RenderRun& run, const std::string& input);
/// The slabs a SLIM build of `points` oriented points runs in: --slabs, or (0) what the memory
/// budget leaves once the points are held (core/slim_fit.h slimSlabsFor).
[[nodiscard]] int slimSlabs(const RenderSettings& s, std::size_t points);
/// The SLIM model of a prepared scene for --method slim and `slim build` (its oriented points:
/// the cloud's, or a volume's PSS samples), timed as the "build" stage with its counts.
[[nodiscard]] SlimModel buildSlimModel(const PreparedScene& p, const RenderSettings& s, RenderRun& run);

/// Every method, in the order the CLI and the panel list them.
[[nodiscard]] const std::vector<MethodEntry>& methodRegistry();
/// The entry of that name, or null.
[[nodiscard]] const MethodEntry* findMethod(const std::string& name);
/// The method a scene kind uses without --method.
[[nodiscard]] const std::string& defaultMethod(SceneKind kind);
/// The names of the methods that render a scene kind.
[[nodiscard]] std::vector<std::string> methodsFor(SceneKind kind);
/// All method names, for the CLI's check.
[[nodiscard]] std::vector<std::string> methodNames();
/// The entry `name` names for a scene kind ("" : its default); throws UsageError naming the
/// methods that do render the kind when this one does not.
[[nodiscard]] const MethodEntry& resolveMethod(const std::string& name, SceneKind kind);

}  // namespace isopoint
