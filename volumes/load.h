// Getting grids in: one entry point for every input isopoint reads.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/grid.h"
#include "volumes/source.h"

namespace isopoint {

/// A file or spec could not be read; what() names the input and the reason.
class VolumeError : public std::runtime_error {
 public:
  VolumeError(const std::string& input, const std::string& reason) : std::runtime_error(input + ": " + reason) {}
  /// An error whose message already names its input, passed on as it is (a reader's own error,
  /// relayed from the worker process it ran in).
  [[nodiscard]] static VolumeError relayed(const std::string& message) { return VolumeError(message); }

 private:
  explicit VolumeError(const std::string& message) : std::runtime_error(message) {}
};

/// How to read inputs that carry no header (raw) or hold several grids (VDB, DICOM folders), and
/// how much of them to keep.
struct LoadOptions {
  std::optional<glm::ivec3> dims;          ///< raw: X,Y,Z
  std::string type;                        ///< raw: u8 | i8 | u16 | i16 | u32 | i32 | f32 | f64
  std::string endian = "little";           ///< raw: little | big
  std::optional<glm::dvec3> spacing;       ///< raw: mm (overrides a header's spacing elsewhere)
  std::uint64_t rawOffset = 0;             ///< raw: bytes before the first sample
  std::string gridName;                    ///< vdb: grid to read (default: the first scalar grid)
  std::string series;                      ///< DICOM folder: SeriesInstanceUID (default: the only series)
  Sampling sampling;                       ///< --crop and --downsample
  /// --max-memory: the load is refused before anything is allocated when the grid it makes, times
  /// bytesPerVoxel, plus what reading holds, exceeds this (0: defaultMemoryBudget()).
  std::uint64_t maxMemory = 0;
  /// Bytes the caller will hold per voxel of the grid (render: grid, gradients, textures).
  double bytesPerVoxel = 4.0;
};

/// The default --max-memory: half the physical memory (README "Memory budget").
[[nodiscard]] std::uint64_t defaultMemoryBudget();
/// "512M", "4G", "1.5G", "100K", "2T" (binary units) or a byte count; throws std::invalid_argument.
[[nodiscard]] std::uint64_t parseMemorySize(const std::string& text);
/// "1.5 GiB", "300 MiB", ...
[[nodiscard]] std::string formatBytes(double bytes);

/// Reads `input`: `synthetic:NAME[,k=v...]`, a `.nrrd`/`.nhdr`, a NIfTI `.nii`/`.nii.gz`/`.hdr`,
/// a MetaImage `.mha`/`.mhd`, a `.vdb`, a folder of one DICOM series, or a raw file (which needs
/// dims and type). Crops and downsamples while reading, after checking the memory budget.
/// Throws VolumeError naming the input and the reason.
[[nodiscard]] Grid loadVolume(const std::string& input, const LoadOptions& options);

/// Opens `input` and reads its header only: what `isopoint info` prints before the samples.
[[nodiscard]] OpenedVolume openVolume(const std::string& input, const LoadOptions& options);
/// Name of the format loadVolume would read `input` as (by its extension, or a folder: DICOM).
[[nodiscard]] std::string formatOf(const std::string& input);

// Format readers: the header, and the slices after it. Each throws VolumeError.
[[nodiscard]] OpenedVolume openRaw(const std::string& path, const LoadOptions& options);
[[nodiscard]] OpenedVolume openNrrd(const std::string& path);
/// NIfTI-1 and NIfTI-2: .nii, .nii.gz, or a .hdr (+ .img or .img.gz) pair; either byte order.
[[nodiscard]] OpenedVolume openNifti(const std::string& path);
/// MetaImage: .mha (LOCAL data) or .mhd with its data file; raw or zlib-compressed.
[[nodiscard]] OpenedVolume openMetaImage(const std::string& path);
/// OpenVDB reads in a worker process (volumes/isolated_reader.h) whose allowances `budget` caps.
[[nodiscard]] OpenedVolume openVdb(const std::string& path, const std::string& gridName, std::uint64_t budget);
/// A folder holding one DICOM series (or `series` chosen among several); GDCM parses in a worker
/// process whose allowances `budget` caps.
[[nodiscard]] OpenedVolume openDicom(const std::string& folder, const std::string& series, std::uint64_t budget);
[[nodiscard]] OpenedVolume openSynthetic(const std::string& spec);
[[nodiscard]] Grid makeSynthetic(const std::string& spec);
/// Checks a synthetic spec and returns the dims it would generate, without generating it.
[[nodiscard]] glm::ivec3 syntheticDims(const std::string& spec);

/// Sample types the readers decode.
enum class SampleType { I8, U8, I16, U16, I32, U32, F32, F64 };
[[nodiscard]] std::size_t sampleSize(SampleType type);
[[nodiscard]] const char* sampleTypeName(SampleType type);
/// Decodes `count` samples of `type` from bytes in the given byte order into floats.
[[nodiscard]] std::vector<float> decodeSamples(const std::uint8_t* bytes, std::size_t count, SampleType type,
                                               bool bigEndian);
void decodeSamplesInto(const std::uint8_t* bytes, std::size_t count, SampleType type, bool bigEndian, float* out);
/// Reads a whole file; throws VolumeError if it cannot be opened or read.
[[nodiscard]] std::vector<std::uint8_t> readFileBytes(const std::string& path);
/// Reads at most `limit` bytes from the start of a file (headers).
[[nodiscard]] std::vector<std::uint8_t> readFilePrefix(const std::string& path, std::size_t limit);
/// Decompresses a gzip (or zlib) stream, at most `limit` bytes of output; throws VolumeError
/// naming `input` on corrupt data.
[[nodiscard]] std::vector<std::uint8_t> gunzip(const std::vector<std::uint8_t>& data, const std::string& input,
                                               std::size_t limit = std::size_t(-1));

}  // namespace isopoint
