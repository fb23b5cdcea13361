// Reading a volume in two steps: its header (what `isopoint info` prints and what the memory
// budget is checked against) and then its samples one z-slice at a time, so a crop or a
// downsample never holds the whole native grid (README "Memory budget").
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/grid.h"

namespace isopoint {

enum class SampleType;

/// What a file says about itself before any sample is read.
struct VolumeHeader {
  std::string format;        ///< "NRRD", "NIfTI-1", "NIfTI-2", "MetaImage", "raw", "VDB", "DICOM", "synthetic"
  glm::ivec3 dims{0};
  std::string sampleType;    ///< as stored: u8, i16, f32, ... (VDB: float, double, ...)
  std::string encoding = "raw";  ///< raw | gzip | zlib | sparse tree | DICOM transfer syntax
  glm::dvec3 spacing{1.0};
  glm::dvec3 origin{0.0};
  /// Columns: unit world directions of the index axes i, j, k (RAS when `space` is "RAS").
  glm::dmat3 directions{1.0};
  std::string space;         ///< "RAS" (patient space, as NIfTI), or "" when the file names none
  std::string orientationSource = "axis-aligned: the file gives no directions";  ///< where directions came from (qform, sform, space directions, ...)
  double slope = 1.0, intercept = 0.0;     ///< value = slope * stored + intercept (applied while reading)
  std::optional<double> suggestedIso;
  std::vector<std::string> notes;          ///< anything the user should know (ignored fields, ...)
  /// Extra bytes the reader holds besides the grid while reading (a VDB tree), for the budget.
  std::uint64_t readerBytes = 0;
};

/// A stream of sample bytes, read front to back. read() delivers exactly n bytes or throws a
/// VolumeError naming the file and saying it is truncated.
class ByteStream {
 public:
  virtual ~ByteStream() = default;
  virtual void read(std::uint8_t* out, std::size_t n) = 0;
  virtual void skip(std::uint64_t n);
};

/// `length` bytes of a file from `offset` (the size is checked against the file when opened).
[[nodiscard]] std::unique_ptr<ByteStream> openFileRegion(const std::string& path, std::uint64_t offset, std::uint64_t length);
/// A gzip or zlib stream starting at `offset` of a file, inflated only as far as it is read
/// (so a hostile stream cannot make the reader inflate more than the samples it needs).
[[nodiscard]] std::unique_ptr<ByteStream> openGzipRegion(const std::string& path, std::uint64_t offset);
/// Bytes in memory (fuzzers and tests); `name` is what errors call it.
[[nodiscard]] std::unique_ptr<ByteStream> openMemory(std::vector<std::uint8_t> bytes, std::string name);
/// One stream of a concatenation and how many of its bytes belong to the samples.
struct StreamPart {
  std::function<std::unique_ptr<ByteStream>()> open;  ///< called when the read reaches it (one file open at a time)
  std::uint64_t length = 0;
};
/// Streams one after the other (NRRD data file lists).
[[nodiscard]] std::unique_ptr<ByteStream> concatStreams(std::vector<StreamPart> parts);

/// The samples of a volume, delivered as float z-slices in order.
class SliceSource {
 public:
  virtual ~SliceSource() = default;
  /// The next z-slice, dims.x * dims.y values, x fastest.
  virtual void read(float* out) = 0;
  /// Passes over the next z-slice.
  virtual void skip();
  glm::ivec3 dims{0};
};

/// Slices decoded from a byte stream of `type` samples, scaled by slope and intercept.
[[nodiscard]] std::unique_ptr<SliceSource> decodingSource(std::unique_ptr<ByteStream> bytes, glm::ivec3 dims,
                                                          SampleType type, bool bigEndian, double slope, double intercept);
/// Slices of a grid already in memory (synthetic inputs, VDB).
[[nodiscard]] std::unique_ptr<SliceSource> gridSource(std::shared_ptr<const Grid> grid);

/// A header and the slices that follow it.
struct OpenedVolume {
  VolumeHeader header;
  std::unique_ptr<SliceSource> slices;
  /// Synthetic inputs: the generated grid (truth, nominal range), whose values the slices give.
  std::shared_ptr<const Grid> prototype;
};

/// Half-open voxel box [lo, hi) of the native grid.
struct VoxelBox {
  glm::ivec3 lo{0}, hi{0};
};

/// What part of a volume to keep: a crop, then an N x N x N box-average downsample.
struct Sampling {
  std::optional<VoxelBox> crop;
  int downsample = 1;
};

/// The crop box for `dims` (the whole grid without a crop); throws std::invalid_argument when the
/// crop is empty or leaves the grid.
[[nodiscard]] VoxelBox cropBox(const glm::ivec3& dims, const Sampling& sampling);
/// Dims of the grid `sampling` makes of a `dims` volume.
[[nodiscard]] glm::ivec3 sampledDims(const glm::ivec3& dims, const Sampling& sampling);
/// Bytes the reader holds while reading: one native slice of floats plus the accumulators.
[[nodiscard]] std::uint64_t readingBytes(const glm::ivec3& dims, const Sampling& sampling);

/// Reads the slices of `volume` into a grid, cropped and downsampled: each output voxel is the
/// mean of the finite samples of its N x N x N block (NaN when none is finite); spacing grows by N
/// and the origin moves to the centre of the first block. Slices past the crop are not read.
[[nodiscard]] Grid assembleGrid(OpenedVolume& volume, const Sampling& sampling);

}  // namespace isopoint
