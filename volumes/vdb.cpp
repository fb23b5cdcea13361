// The only translation unit that includes OpenVDB (its headers take ~20 s to compile).
#include <openvdb/openvdb.h>

#include <fstream>

#include "volumes/formats.h"

namespace isopoint {

namespace {

// Slices of one scalar grid, read from the file when the first slice is asked for (so the
// memory budget is checked on the header before the tree is loaded).
template <class GridT>
class VdbSlices final : public SliceSource {
 public:
  VdbSlices(std::string path, std::string name, openvdb::Coord min, glm::ivec3 d) : path_(std::move(path)), name_(std::move(name)), min_(min) {
    dims = d;
  }
  void read(float* out) override {
    if (!grid_) load();
    typename GridT::ConstAccessor acc = grid_->getConstAccessor();
    const openvdb::Coord base = min_ + openvdb::Coord(0, 0, k_++);
    for (int j = 0; j < dims.y; ++j)
      for (int i = 0; i < dims.x; ++i)
        out[std::size_t(j) * std::size_t(dims.x) + std::size_t(i)] = float(acc.getValue(base + openvdb::Coord(i, j, 0)));
  }
  void skip() override { ++k_; }

 private:
  void load() {
    try {
      openvdb::io::File file(path_);
      file.open();
      grid_ = openvdb::gridPtrCast<GridT>(file.readGrid(name_));
      file.close();
    } catch (const openvdb::Exception& e) {
      throw VolumeError(path_, std::string("cannot read grid '") + name_ + "' (" + e.what() + ")");
    }
    if (!grid_) throw VolumeError(path_, "grid '" + name_ + "' changed type while reading");
  }
  std::string path_, name_;
  openvdb::Coord min_;
  typename GridT::Ptr grid_;
  int k_ = 0;
};

bool isScalarType(const std::string& t) {
  return t == "float" || t == "double" || t == "int32" || t == "int64" || t == "bool";
}

std::unique_ptr<SliceSource> slicesOf(const std::string& type, const std::string& path, const std::string& name,
                                      openvdb::Coord min, glm::ivec3 dims) {
  if (type == "float") return std::make_unique<VdbSlices<openvdb::FloatGrid>>(path, name, min, dims);
  if (type == "double") return std::make_unique<VdbSlices<openvdb::DoubleGrid>>(path, name, min, dims);
  if (type == "int32") return std::make_unique<VdbSlices<openvdb::Int32Grid>>(path, name, min, dims);
  if (type == "int64") return std::make_unique<VdbSlices<openvdb::Int64Grid>>(path, name, min, dims);
  if (type == "bool") return std::make_unique<VdbSlices<openvdb::BoolGrid>>(path, name, min, dims);
  throw VolumeError(path, "grid '" + name + "' holds " + type + " values, which isopoint does not read");
}

// OpenVDB trusts the length fields of a file: a truncated or corrupt file can make it allocate a
// string of gigabytes before it fails. This walks the file's framing first (header, file
// metadata, grid descriptors with their offsets, each grid's metadata) and refuses any length
// or offset that runs past the end of the file. The layout is io::Archive's, file version >= 222.
class VdbFraming {
 public:
  VdbFraming(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) throw VolumeError(path, "cannot open file");
    in_.seekg(0, std::ios::end);
    size_ = std::uint64_t(std::max<std::streamoff>(0, in_.tellg()));
    in_.seekg(0);
  }
  void check() {
    if (size_ < 8 || u64() != 0x56444220ull) throw VolumeError(path_, "not a VDB file (no VDB magic number)");
    const std::uint32_t version = u32();
    if (version < 222) return;  // older layouts: left to OpenVDB
    (void)u32(), (void)u32();     // library version
    const bool offsets = byte() != 0;
    skip(36);                     // uuid
    metadata(size_);
    if (!offsets) return;
    const std::int32_t grids = i32();
    if (grids < 0 || grids > 100000) throw VolumeError(path_, "corrupt VDB file: " + std::to_string(grids) + " grids");
    for (std::int32_t g = 0; g < grids; ++g) {
      string(), string(), string();  // unique name, type, instance parent
      const std::uint64_t gridPos = u64(), blockPos = u64(), endPos = u64();
      if (!(gridPos <= blockPos && blockPos <= endPos && endPos <= size_))
        throw VolumeError(path_, "truncated: grid " + std::to_string(g) + " ends at byte " + std::to_string(endPos) +
                                     ", the file has " + std::to_string(size_));
      seek(gridPos);
      (void)u32();  // the grid's compression flags
      metadata(blockPos);
      seek(endPos);
    }
  }

 private:
  void need(std::uint64_t n, std::uint64_t limit) {
    if (n > limit || limit - n < pos_) throw VolumeError(path_, "truncated or corrupt VDB file: a field runs past the end at byte " + std::to_string(pos_));
  }
  void read(void* out, std::size_t n) {
    need(n, size_);
    in_.read(static_cast<char*>(out), std::streamsize(n));
    if (!in_) throw VolumeError(path_, "truncated VDB file");
    pos_ += n;
  }
  void skip(std::uint64_t n, std::uint64_t limit = ~0ull) {
    need(n, std::min(limit, size_));
    seek(pos_ + n);
  }
  void seek(std::uint64_t p) {
    in_.seekg(std::streamoff(p));
    pos_ = p;
  }
  std::uint64_t u64() { std::uint64_t v; read(&v, 8); return v; }
  std::uint32_t u32() { std::uint32_t v; read(&v, 4); return v; }
  std::int32_t i32() { std::int32_t v; read(&v, 4); return v; }
  std::uint8_t byte() { std::uint8_t v; read(&v, 1); return v; }
  void string(std::uint64_t limit = ~0ull) {
    const std::uint32_t n = u32();
    if (n > (1u << 20)) throw VolumeError(path_, "corrupt VDB file: a name of " + std::to_string(n) + " bytes at byte " + std::to_string(pos_));
    skip(n, limit);
  }
  // MetaMap: count, then (name, type, size-prefixed value) entries, all before `limit`.
  void metadata(std::uint64_t limit) {
    const std::int32_t count = i32();
    if (count < 0 || count > 100000) throw VolumeError(path_, "corrupt VDB file: " + std::to_string(count) + " metadata entries");
    for (std::int32_t m = 0; m < count; ++m) {
      string(limit), string(limit);
      skip(u32(), limit);
    }
  }
  std::string path_;
  std::ifstream in_;
  std::uint64_t size_ = 0, pos_ = 0;
};

}  // namespace

OpenedVolume openVdb(const std::string& path, const std::string& gridName) {
  openvdb::initialize();
  VdbFraming(path).check();
  openvdb::GridPtrVecPtr metas;
  try {
    openvdb::io::File file(path);
    file.open(false);
    metas = file.readAllGridMetadata();
    file.close();
  } catch (const openvdb::Exception& e) {
    throw VolumeError(path, std::string("cannot read VDB file (") + e.what() + ")");
  } catch (const std::exception& e) {
    throw VolumeError(path, std::string("cannot read VDB file (") + e.what() + ")");
  }
  std::string listing;
  openvdb::GridBase::Ptr meta;
  for (const openvdb::GridBase::Ptr& g : *metas) {
    listing += (listing.empty() ? "" : ", ") + g->getName() + " (" + g->valueType() + ")";
    if (meta) continue;
    if (!gridName.empty() ? g->getName() == gridName : isScalarType(g->valueType())) meta = g;
  }
  if (metas->empty()) throw VolumeError(path, "holds no grids (empty or truncated?)");
  if (!meta) {
    if (!gridName.empty()) throw VolumeError(path, "has no grid named '" + gridName + "' (grids: " + listing + ")");
    throw VolumeError(path, "holds no scalar grid (grids: " + listing + "); isopoint renders float, double, int32, int64 and bool grids");
  }
  const std::string type = meta->valueType();
  if (!isScalarType(type))
    throw VolumeError(path, "grid '" + meta->getName() + "' holds " + type +
                                " values; isopoint renders scalar grids (float, double, int32, int64, bool): choose one with --grid (grids: " +
                                listing + ")");
  if (!meta->transform().isLinear())
    throw VolumeError(path, "grid '" + meta->getName() + "' has a non-linear (frustum) transform, which isopoint does not resample");
  openvdb::Vec3i lo, hi;
  try {
    lo = meta->metaValue<openvdb::Vec3i>(openvdb::GridBase::META_FILE_BBOX_MIN);
    hi = meta->metaValue<openvdb::Vec3i>(openvdb::GridBase::META_FILE_BBOX_MAX);
  } catch (const openvdb::Exception&) {  // written without statistics: read the tree for its box
    try {
      openvdb::io::File file(path);
      file.open();
      openvdb::CoordBBox box = file.readGrid(meta->getName())->evalActiveVoxelBoundingBox();
      file.close();
      lo = box.min().asVec3i();
      hi = box.max().asVec3i();
    } catch (const openvdb::Exception& e) {
      throw VolumeError(path, std::string("cannot read grid '") + meta->getName() + "' (" + e.what() + ")");
    }
  }
  if (hi.x() < lo.x() || hi.y() < lo.y() || hi.z() < lo.z())
    throw VolumeError(path, "grid '" + meta->getName() + "' has no active voxels");
  OpenedVolume v;
  VolumeHeader& h = v.header;
  h.format = "VDB";
  h.encoding = "sparse tree";
  h.sampleType = type;
  const std::uint64_t dx = std::uint64_t(std::int64_t(hi.x()) - lo.x() + 1), dy = std::uint64_t(std::int64_t(hi.y()) - lo.y() + 1),
                      dz = std::uint64_t(std::int64_t(hi.z()) - lo.z() + 1);
  (void)checkedSampleBytes(path, dx, dy, dz, 4);
  h.dims = glm::ivec3(int(dx), int(dy), int(dz));
  const openvdb::Coord min(lo.x(), lo.y(), lo.z());
  const openvdb::math::Transform& xf = meta->transform();
  const openvdb::Vec3d o = xf.indexToWorld(min);
  h.origin = glm::dvec3(o.x(), o.y(), o.z());
  for (int a = 0; a < 3; ++a) {
    openvdb::Coord step = min;
    step[a] += 1;
    openvdb::Vec3d d = xf.indexToWorld(step) - o;
    const double len = d.length();
    if (!std::isfinite(len) || !(len > 0)) throw VolumeError(path, "grid '" + meta->getName() + "' has a degenerate transform");
    h.spacing[a] = len;
    h.directions[a] = glm::dvec3(d.x(), d.y(), d.z()) / len;
  }
  h.orientationSource = "transform";
  if (openvdb::StringMetadata::Ptr sp = meta->getMetadata<openvdb::StringMetadata>("isopoint_space")) h.space = sp->value();
  try {
    h.readerBytes = std::uint64_t(meta->metaValue<openvdb::Int64>(openvdb::GridBase::META_FILE_MEM_BYTES));
  } catch (const openvdb::Exception&) {
  }
  if (meta->getGridClass() == openvdb::GRID_LEVEL_SET) {
    h.suggestedIso = 0.0;
    h.notes.push_back("level set '" + meta->getName() + "': its surface is iso 0 (negative inside)");
  } else if (meta->getGridClass() == openvdb::GRID_FOG_VOLUME) {
    h.notes.push_back("fog volume '" + meta->getName() + "': densities 0 (outside) to 1");
  }
  if (metas->size() > 1) h.notes.push_back("grid '" + meta->getName() + "' of " + listing + " (choose with --grid)");
  v.slices = slicesOf(type, path, meta->getName(), min, h.dims);
  return v;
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

// ---- the VDB writer (here for the same reason)
#include <openvdb/tools/Prune.h>

#include "volumes/writers.h"

namespace isopoint {

void writeVdbFile(const Grid& g, const std::string& path, const std::string& gridName) {
  openvdb::initialize();
  auto [lo, hi] = finiteRange(g.values);
  (void)hi;
  openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(float(lo));
  grid->setName(gridName);
  grid->setGridClass(openvdb::GRID_UNKNOWN);
  // Every voxel active, so a reader sees the whole box (an inactive background voxel would
  // shrink the active bounding box and change the dims on the way back).
  {
    openvdb::FloatGrid::Accessor acc = grid->getAccessor();
    for (int k = 0; k < g.dims.z; ++k)
      for (int j = 0; j < g.dims.y; ++j)
        for (int i = 0; i < g.dims.x; ++i) acc.setValueOn(openvdb::Coord(i, j, k), g.at(i, j, k));
  }
  openvdb::tools::prune(grid->tree());  // constant active blocks become active tiles
  // OpenVDB maps with row vectors: world = index * M, row a = axis a's step, row 3 = origin.
  openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) m(a, b) = g.directions[a][b] * g.spacing[a];
  for (int b = 0; b < 3; ++b) m(3, b) = g.origin[b];
  grid->setTransform(openvdb::math::Transform::createLinearTransform(m));
  if (!g.space.empty()) grid->insertMeta("isopoint_space", openvdb::StringMetadata(g.space));
  grid->addStatsMetadata();
  try {
    openvdb::io::File file(path);
    file.write({grid});
    file.close();
  } catch (const openvdb::Exception& e) {
    throw std::runtime_error(path + ": cannot write VDB (" + std::string(e.what()) + ")");
  }
}

}  // namespace isopoint
