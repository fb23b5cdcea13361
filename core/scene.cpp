#include "core/scene.h"

#include <stdexcept>
#include <string>
#include <utility>

#include "core/fields.h"
#include "core/shapes.h"

namespace isopoint {

static_assert(std::variant_size_v<std::variant<Grid, PointCloud, SlimModel>> == 3 && int(SceneKind::Volume) == 0 &&
                  int(SceneKind::Points) == 1 && int(SceneKind::Slim) == 2,
              "SceneKind values are the variant's indices");

const char* sceneKindName(SceneKind kind) {
  return kind == SceneKind::Volume ? "volume" : kind == SceneKind::Points ? "points" : "slim";
}

Scene Scene::volume(Grid grid) { return Scene(std::move(grid)); }
Scene Scene::points(PointCloud cloud) { return Scene(std::move(cloud)); }
Scene Scene::slim(SlimModel model) { return Scene(std::move(model)); }

const Grid& Scene::grid() const {
  if (const Grid* g = std::get_if<Grid>(&content_)) return *g;
  throw std::logic_error(std::string("a ") + sceneKindName(kind()) + " scene has no grid");
}
Grid& Scene::grid() { return const_cast<Grid&>(std::as_const(*this).grid()); }

const PointCloud& Scene::cloud() const {
  if (const PointCloud* c = std::get_if<PointCloud>(&content_)) return *c;
  throw std::logic_error(std::string("a ") + sceneKindName(kind()) + " scene has no point cloud");
}
PointCloud& Scene::cloud() { return const_cast<PointCloud&>(std::as_const(*this).cloud()); }

const SlimModel& Scene::model() const {
  if (const SlimModel* m = std::get_if<SlimModel>(&content_)) return *m;
  throw std::logic_error(std::string("a ") + sceneKindName(kind()) + " scene has no SLIM model");
}
SlimModel& Scene::model() { return const_cast<SlimModel&>(std::as_const(*this).model()); }

Bounds Scene::bounds() const {
  if (kind() == SceneKind::Volume) {
    Bounds b;
    b.add(grid().boxMin());
    b.add(grid().boxMax());
    return b;
  }
  return kind() == SceneKind::Points ? cloud().bounds() : model().bounds();
}

const Shape* Scene::truth() const {
  if (kind() == SceneKind::Slim) return nullptr;
  return kind() == SceneKind::Volume ? grid().truth.get() : cloud().truth.get();
}

double Scene::memoryBytes() const {
  if (kind() == SceneKind::Volume) return double(grid().values.size()) * sizeof(float);
  if (kind() == SceneKind::Slim) return double(model().size()) * sizeof(Surfel);
  return double(cloud().size()) * cloud().bytesPerPoint();
}

double Scene::lengthUnit() const { return kind() == SceneKind::Volume ? grid().minSpacing() : 1.0; }

SceneDefaults Scene::defaults() const {
  SceneDefaults d;
  if (kind() == SceneKind::Volume) {
    d.iso = grid().suggestedIso ? *grid().suggestedIso : otsuThreshold(grid());
  } else if (kind() == SceneKind::Points) {
    d.pointSpacing = meanPointSpacing(cloud());
  } else {
    double sum = 0;
    for (const Surfel& s : model().surfels) sum += s.leaf ? s.radius : 0.0;
    d.pointSpacing = model().leafCount() ? 0.25 * sum / double(model().leafCount()) : 0.0;
  }
  return d;
}

}  // namespace isopoint
