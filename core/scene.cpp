#include "core/scene.h"

#include <stdexcept>
#include <utility>

#include "core/fields.h"
#include "core/shapes.h"

namespace isopoint {

static_assert(std::variant_size_v<std::variant<Grid, PointCloud>> == 2 && int(SceneKind::Volume) == 0 &&
                  int(SceneKind::Points) == 1,
              "SceneKind values are the variant's indices");

const char* sceneKindName(SceneKind kind) { return kind == SceneKind::Volume ? "volume" : "points"; }

Scene Scene::volume(Grid grid) { return Scene(std::move(grid)); }
Scene Scene::points(PointCloud cloud) { return Scene(std::move(cloud)); }

const Grid& Scene::grid() const {
  if (const Grid* g = std::get_if<Grid>(&content_)) return *g;
  throw std::logic_error("a point scene has no grid");
}
Grid& Scene::grid() { return const_cast<Grid&>(std::as_const(*this).grid()); }

const PointCloud& Scene::cloud() const {
  if (const PointCloud* c = std::get_if<PointCloud>(&content_)) return *c;
  throw std::logic_error("a volume scene has no point cloud");
}
PointCloud& Scene::cloud() { return const_cast<PointCloud&>(std::as_const(*this).cloud()); }

Bounds Scene::bounds() const {
  if (kind() == SceneKind::Volume) {
    Bounds b;
    b.add(grid().boxMin());
    b.add(grid().boxMax());
    return b;
  }
  return cloud().bounds();
}

const Shape* Scene::truth() const {
  return kind() == SceneKind::Volume ? grid().truth.get() : cloud().truth.get();
}

double Scene::memoryBytes() const {
  if (kind() == SceneKind::Volume) return double(grid().values.size()) * sizeof(float);
  return double(cloud().size()) * cloud().bytesPerPoint();
}

double Scene::lengthUnit() const { return kind() == SceneKind::Volume ? grid().minSpacing() : 1.0; }

SceneDefaults Scene::defaults() const {
  SceneDefaults d;
  if (kind() == SceneKind::Volume) d.iso = grid().suggestedIso ? *grid().suggestedIso : otsuThreshold(grid());
  else d.pointSpacing = meanPointSpacing(cloud());
  return d;
}

}  // namespace isopoint
