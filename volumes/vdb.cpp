// The only translation unit that includes OpenVDB (its headers take ~20 s to compile).
//
// OpenVDB trusts its input: past isopoint's framing check (below, in the parent) a corrupt file
// can still crash it, abort it or make it allocate what a length field says. So everything
// OpenVDB reads of a file (the grid metadata, the tree, the dense slices) runs in a worker
// process (volumes/isolated_reader.h); the parent receives the header and then the slices.
#include <openvdb/openvdb.h>

#include <filesystem>
#include <fstream>

#include "volumes/input_file.h"
#include "volumes/formats.h"
#include "volumes/isolated_reader.h"
#include "volumes/reader_worker.h"
#include "volumes/worker_protocol.h"

namespace isopoint {

namespace {

constexpr std::uint64_t kMiB = std::uint64_t(1) << 20;

// The z-slices of one typed grid, densified one at a time by a serial accessor loop (no TBB in
// the worker); the tree is read from the file when the first slice is asked for, so the memory
// budget is checked on the header before the tree is loaded.
class GridSlices {
 public:
  virtual ~GridSlices() = default;
  virtual void read(int k, float* out) = 0;
};

template <class GridT>
class TypedGridSlices final : public GridSlices {
 public:
  TypedGridSlices(std::string path, std::string name, openvdb::Coord min, glm::ivec3 dims)
      : path_(std::move(path)), name_(std::move(name)), min_(min), dims_(dims) {}
  void read(int k, float* out) override {
    if (!grid_) load();
    try {  // delayed loading: a leaf is read from the file when a value of it is first asked for
      typename GridT::ConstAccessor acc = grid_->getConstAccessor();
      const openvdb::Coord base = min_ + openvdb::Coord(0, 0, k);
      for (int j = 0; j < dims_.y; ++j)
        for (int i = 0; i < dims_.x; ++i)
          out[std::size_t(j) * std::size_t(dims_.x) + std::size_t(i)] = float(acc.getValue(base + openvdb::Coord(i, j, 0)));
    } catch (const openvdb::Exception& e) {
      throw VolumeError(path_, "cannot read grid '" + name_ + "' at slice " + std::to_string(k) + " (" + e.what() + ")");
    }
  }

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
  glm::ivec3 dims_;
  typename GridT::Ptr grid_;
};

bool isScalarType(const std::string& t) {
  return t == "float" || t == "double" || t == "int32" || t == "int64" || t == "bool";
}

// Bytes per voxel of a dense tree of `type` values (leaf values and masks), for the allowance of a
// file that does not say how much memory its tree takes.
double denseTreeBytesPerVoxel(const std::string& type) { return type == "double" || type == "int64" ? 9.0 : type == "bool" ? 1.0 : 5.0; }

std::unique_ptr<GridSlices> slicesOf(const std::string& type, const std::string& path, const std::string& name,
                                     openvdb::Coord min, glm::ivec3 dims) {
  if (type == "float") return std::make_unique<TypedGridSlices<openvdb::FloatGrid>>(path, name, min, dims);
  if (type == "double") return std::make_unique<TypedGridSlices<openvdb::DoubleGrid>>(path, name, min, dims);
  if (type == "int32") return std::make_unique<TypedGridSlices<openvdb::Int32Grid>>(path, name, min, dims);
  if (type == "int64") return std::make_unique<TypedGridSlices<openvdb::Int64Grid>>(path, name, min, dims);
  if (type == "bool") return std::make_unique<TypedGridSlices<openvdb::BoolGrid>>(path, name, min, dims);
  throw VolumeError(path, "grid '" + name + "' holds " + type + " values, which isopoint does not read");
}

// A FIFO or a device would block or never end: refused before it is opened (volumes/input_file).
std::ifstream openRegularFile(const std::string& path) {
  requireRegularFile(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw VolumeError(path, "cannot open file");
  return in;
}

// OpenVDB trusts the length fields of a file: a truncated or corrupt file can make it allocate a
// string of gigabytes before it fails. This walks the file's framing first (header, file
// metadata, grid descriptors with their offsets, each grid's metadata) and refuses any length
// or offset that runs past the end of the file. The layout is io::Archive's, file version >= 222.
class VdbFraming {
 public:
  explicit VdbFraming(const std::string& path) : path_(path), in_(openRegularFile(path)) {
    in_.seekg(0, std::ios::end);
    size_ = std::uint64_t(std::max<std::streamoff>(0, in_.tellg()));
    in_.seekg(0);
  }
  [[nodiscard]] std::uint64_t fileSize() const { return size_; }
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

// What OpenVDB reads of a file, after the framing check: it runs in the worker only.
class VdbReader final : public TrustingReader {
 public:
  VdbReader(std::string path, std::string gridName, std::uint64_t fileSize)
      : path_(std::move(path)), gridName_(std::move(gridName)), fileSize_(fileSize) {}

  IsolatedHeader readHeader(WorkerLink& link) override {
    link.reading(path_);
    const std::string& path = path_;
    openvdb::GridPtrVecPtr metas;
    try {
      openvdb::io::File file(path);
      file.open(false);
      metas = file.readAllGridMetadata();
      file.close();
    } catch (const std::exception& e) {  // openvdb::Exception and the C++ runtime's alike
      throw VolumeError(path, std::string("cannot read VDB file (") + e.what() + ")");
    }
    std::string listing;
    openvdb::GridBase::Ptr meta;
    for (const openvdb::GridBase::Ptr& g : *metas) {
      listing += (listing.empty() ? "" : ", ") + g->getName() + " (" + g->valueType() + ")";
      if (meta) continue;
      if (!gridName_.empty() ? g->getName() == gridName_ : isScalarType(g->valueType())) meta = g;
    }
    if (metas->empty()) throw VolumeError(path, "holds no grids (empty or truncated?)");
    if (!meta) {
      if (!gridName_.empty()) throw VolumeError(path, "has no grid named '" + gridName_ + "' (grids: " + listing + ")");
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
      link.allowWholeBudget();             // what the tree takes is not known before reading it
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
    IsolatedHeader ih;
    VolumeHeader& h = ih.header;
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
    // The samples phase holds the tree (what the file says it takes in memory, or a dense tree
    // of the box when it does not say, with a quarter more for OpenVDB's node bookkeeping), the
    // file mapped for delayed loading, and a slice being densified and sent.
    const double voxels = double(dx) * double(dy) * double(dz);
    const double tree = h.readerBytes ? double(h.readerBytes) : voxels * denseTreeBytesPerVoxel(type);
    ih.sampleBytes = std::uint64_t(std::min(1.8e19, double(128 * kMiB) + 1.25 * tree + double(fileSize_) + 2.0 * double(dx * dy) * 4));
    ih.sampleCpuSeconds = 20 + voxels / 4e6;
    slices_ = slicesOf(type, path, meta->getName(), min, h.dims);
    return ih;
  }

  void readSlice(int k, float* out, WorkerLink&) override { slices_->read(k, out); }

 private:
  std::string path_, gridName_;
  std::uint64_t fileSize_;
  std::unique_ptr<GridSlices> slices_;
};

}  // namespace

namespace worker {

std::unique_ptr<TrustingReader> makeVdbReader(const std::string& arguments) {
  Unpacker u(arguments);
  const std::string path = u.str(), gridName = u.str();
  const std::uint64_t fileSize = u.u64();
  if (!u.done()) throw std::runtime_error("the VDB reader's arguments run on");
  openvdb::initialize();  // OpenVDB's type registries, in the reader program
  return std::make_unique<VdbReader>(path, gridName, fileSize);
}

}  // namespace worker

OpenedVolume openVdb(const std::string& path, const std::string& gridName, std::uint64_t budget) {
  VdbFraming framing(path);
  framing.check();
  IsolationSettings settings;
  settings.reader = "the VDB reader (OpenVDB)";
  settings.budget = budget;
  // The metadata OpenVDB reads lie within the file (the framing check has seen to that): a
  // few times the file, plus OpenVDB's and the C++ runtime's own buffers.
  settings.headerBytes = 128 * kMiB + 4 * framing.fileSize();
  settings.headerCpuSeconds = 20 + double(framing.fileSize()) / double(64 * kMiB);
  worker::Packer arguments;
  arguments.str(path);
  arguments.str(gridName);
  arguments.u64(framing.fileSize());
  return openIsolated(path, settings, ReaderRequest{"vdb", arguments.bytes()});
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
