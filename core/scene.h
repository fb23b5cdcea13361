// What an input becomes: a volume, a point cloud, a SLIM model or a set of Bezier patches. Every kind answers the same questions: its bounds (the
// camera frames any scene), its analytic truth if any (the error metrics), the memory it holds,
// and its default surface parameters.
#pragma once

#include <optional>
#include <variant>

#include "core/grid.h"
#include "core/patches.h"
#include "core/point_cloud.h"
#include "core/slim.h"

namespace isopoint {

enum class SceneKind { Volume, Points, Slim, Patches };

/// "volume" | "points" | "slim" | "patches"
[[nodiscard]] const char* sceneKindName(SceneKind kind);

/// The parameters a scene suggests when the user gives none.
struct SceneDefaults {
  std::optional<double> iso;  ///< volumes: the suggested iso-value, else Otsu's threshold
  double pointSpacing = 0;    ///< point clouds: mean nearest-neighbour distance (mm), the splat radius and h; SLIM models: a quarter of the mean leaf radius
};

class Scene {
 public:
  [[nodiscard]] static Scene volume(Grid grid);
  [[nodiscard]] static Scene points(PointCloud cloud);
  [[nodiscard]] static Scene slim(SlimModel model);
  [[nodiscard]] static Scene patches(PatchSet set);
  [[nodiscard]] SceneKind kind() const { return SceneKind(content_.index()); }
  /// The grid of a volume scene; throws std::logic_error for other kinds.
  [[nodiscard]] const Grid& grid() const;
  [[nodiscard]] Grid& grid();
  /// The cloud of a point scene; throws std::logic_error for other kinds.
  [[nodiscard]] const PointCloud& cloud() const;
  [[nodiscard]] PointCloud& cloud();
  /// The model of a SLIM scene; throws std::logic_error for other kinds.
  [[nodiscard]] const SlimModel& model() const;
  [[nodiscard]] SlimModel& model();
  /// The patches of a patch-set scene; throws std::logic_error for other kinds.
  [[nodiscard]] const PatchSet& patchSet() const;
  [[nodiscard]] PatchSet& patchSet();
  /// World box the camera frames: the voxel centres' box, the points' bounding box, the box of
  /// a SLIM model's leaf balls, or the box of the patches' surface.
  [[nodiscard]] Bounds bounds() const;
  /// The analytic surface the scene was sampled from (synthetic inputs), or null.
  [[nodiscard]] const Shape* truth() const;
  /// Bytes the scene holds in memory.
  [[nodiscard]] double memoryBytes() const;
  /// The length error metrics are counted in: the smallest voxel spacing, 1 mm for points and models.
  [[nodiscard]] double lengthUnit() const;
  /// Computed on demand (Otsu's threshold and the point spacing each take a pass over the data).
  [[nodiscard]] SceneDefaults defaults() const;

 private:
  explicit Scene(std::variant<Grid, PointCloud, SlimModel, PatchSet> content) : content_(std::move(content)) {}
  std::variant<Grid, PointCloud, SlimModel, PatchSet> content_;
};

}  // namespace isopoint
