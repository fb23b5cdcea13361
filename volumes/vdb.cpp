// The only translation unit that includes OpenVDB (its headers take ~20 s to compile).
#include <openvdb/openvdb.h>

#include "volumes/load.h"

namespace isopoint {

Grid readVdb(const std::string& path, const std::string& gridName) {
  openvdb::initialize();
  openvdb::FloatGrid::Ptr grid;
  try {
    openvdb::io::File file(path);
    file.open();
    openvdb::GridPtrVecPtr grids = file.getGrids();
    file.close();
    for (const openvdb::GridBase::Ptr& base : *grids) {
      if (!gridName.empty() && base->getName() != gridName) continue;
      grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
      if (grid || !gridName.empty()) break;
    }
  } catch (const openvdb::Exception& e) {
    throw VolumeError(path, std::string("cannot read VDB file (") + e.what() + ")");
  }
  if (!grid) {
    throw VolumeError(path, gridName.empty() ? std::string("holds no float grid")
                                             : "has no float grid named '" + gridName + "'");
  }
  openvdb::CoordBBox box = grid->evalActiveVoxelBoundingBox();
  if (box.empty()) throw VolumeError(path, "grid '" + grid->getName() + "' has no active voxels");
  openvdb::Coord dim = box.dim();
  if (dim.x() > 2048 || dim.y() > 2048 || dim.z() > 2048)
    throw VolumeError(path, "active bounding box is larger than 2048 voxels along an axis");
  openvdb::Vec3d voxel = grid->voxelSize();
  Grid g;
  g.dims = glm::ivec3(dim.x(), dim.y(), dim.z());
  g.spacing = glm::dvec3(voxel.x(), voxel.y(), voxel.z());
  openvdb::Vec3d o = grid->indexToWorld(box.min());
  g.origin = glm::dvec3(o.x(), o.y(), o.z());
  g.values.resize(g.voxelCount());
  openvdb::FloatGrid::ConstAccessor acc = grid->getConstAccessor();
  for (int k = 0; k < g.dims.z; ++k)
    for (int j = 0; j < g.dims.y; ++j)
      for (int i = 0; i < g.dims.x; ++i)
        g.values[g.index(i, j, k)] = acc.getValue(box.min() + openvdb::Coord(i, j, k));
  auto [lo, hi] = finiteRange(g.values);
  g.nominalMin = lo;
  g.nominalMax = hi;
  if (grid->getGridClass() == openvdb::GRID_LEVEL_SET) g.suggestedIso = 0.0;
  return g;
}

}  // namespace isopoint

// ---- the mesh baseline (here because this is the one translation unit that includes OpenVDB)
#include <openvdb/tools/VolumeToMesh.h>

#include "volumes/mesh.h"

namespace isopoint {

TriangleMesh extractIsoMesh(const Grid& g, double iso) {
  openvdb::initialize();
  // Outside the box counts as the grid's minimum (air for CT, empty space for the shapes), so
  // surfaces cut by the box are closed there, as a ray caster sees them.
  auto [lo, hi] = finiteRange(g.values);
  openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(float(std::min(lo, iso - 1.0)));
  openvdb::FloatGrid::Accessor acc = grid->getAccessor();
  for (int k = 0; k < g.dims.z; ++k)
    for (int j = 0; j < g.dims.y; ++j)
      for (int i = 0; i < g.dims.x; ++i) acc.setValue(openvdb::Coord(i, j, k), g.at(i, j, k));
  (void)hi;
  openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
  m.preScale(openvdb::Vec3d(g.spacing.x, g.spacing.y, g.spacing.z));
  m.postTranslate(openvdb::Vec3d(g.origin.x, g.origin.y, g.origin.z));
  grid->setTransform(openvdb::math::Transform::createLinearTransform(m));
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*grid, points, tris, quads, iso, 0.0);
  TriangleMesh mesh;
  mesh.positions.reserve(points.size());
  for (const openvdb::Vec3s& p : points) mesh.positions.emplace_back(p.x(), p.y(), p.z());
  for (const openvdb::Vec3I& t : tris) mesh.triangles.emplace_back(t.x(), t.y(), t.z());
  for (const openvdb::Vec4I& q : quads) {
    mesh.triangles.emplace_back(q.x(), q.y(), q.z());
    mesh.triangles.emplace_back(q.x(), q.z(), q.w());
  }
  return mesh;
}

}  // namespace isopoint
