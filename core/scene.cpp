#include "core/scene.h"

#include <stdexcept>
#include <string>
#include <utility>

#include "core/fields.h"
#include "core/shapes.h"

namespace isopoint {

static_assert(std::variant_size_v<std::variant<Grid, PointCloud, SlimModel, PatchSet>> == 4 && int(SceneKind::Volume) == 0 &&
                  int(SceneKind::Points) == 1 && int(SceneKind::Slim) == 2 && int(SceneKind::Patches) == 3,
              "SceneKind values are the variant's indices");

const char* sceneKindName(SceneKind kind) {
  switch (kind) {
    case SceneKind::Volume: return "volume";
    case SceneKind::Points: return "points";
    case SceneKind::Slim: return "slim";
    case SceneKind::Patches: return "patches";
  }
  return "?";
}

Scene Scene::volume(Grid grid) { return Scene(std::move(grid)); }
Scene Scene::points(PointCloud cloud) { return Scene(std::move(cloud)); }
Scene Scene::slim(SlimModel model) { return Scene(std::move(model)); }
Scene Scene::patches(PatchSet set) { return Scene(std::move(set)); }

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

const PatchSet& Scene::patchSet() const {
  if (const PatchSet* p = std::get_if<PatchSet>(&content_)) return *p;
  throw std::logic_error(std::string("a ") + sceneKindName(kind()) + " scene has no patches");
}
PatchSet& Scene::patchSet() { return const_cast<PatchSet&>(std::as_const(*this).patchSet()); }

namespace {
// The surface's box from a 17 x 17 grid per patch (the control points' box can be far larger).
Bounds surfaceBounds(const PatchSet& set) {
  Bounds b;
  for (const BezierPatch& p : set.patches)
    for (int a = 0; a <= 16; ++a)
      for (int c = 0; c <= 16; ++c) b.add(evaluatePatch(p, a / 16.0, c / 16.0));
  return b;
}
}  // namespace

Bounds Scene::bounds() const {
  if (kind() == SceneKind::Patches) return surfaceBounds(patchSet());
  if (kind() == SceneKind::Volume) {
    Bounds b;
    b.add(grid().boxMin());
    b.add(grid().boxMax());
    return b;
  }
  return kind() == SceneKind::Points ? cloud().bounds() : model().bounds();
}

const Shape* Scene::truth() const {
  if (kind() == SceneKind::Slim || kind() == SceneKind::Patches) return nullptr;
  return kind() == SceneKind::Volume ? grid().truth.get() : cloud().truth.get();
}

double Scene::memoryBytes() const {
  if (kind() == SceneKind::Volume) return double(grid().values.size()) * sizeof(float);
  if (kind() == SceneKind::Slim) return double(model().size()) * sizeof(Surfel);
  if (kind() == SceneKind::Patches) return patchSet().memoryBytes();
  return double(cloud().size()) * cloud().bytesPerPoint();
}

double Scene::lengthUnit() const { return kind() == SceneKind::Volume ? grid().minSpacing() : 1.0; }

SceneDefaults Scene::defaults() const {
  SceneDefaults d;
  if (kind() == SceneKind::Volume) {
    d.iso = grid().suggestedIso ? *grid().suggestedIso : otsuThreshold(grid());
  } else if (kind() == SceneKind::Points) {
    d.pointSpacing = meanPointSpacing(cloud());
  } else if (kind() == SceneKind::Slim) {
    double sum = 0;
    for (const Surfel& s : model().surfels) sum += s.leaf ? s.radius : 0.0;
    d.pointSpacing = model().leafCount() ? 0.25 * sum / double(model().leafCount()) : 0.0;
  }
  return d;
}

}  // namespace isopoint
